"""adaptive-kf in a sea that changes: does the estimate follow each change within 5 minutes?

    PYTHONPATH=src python bench/bench_adaptive_follow.py [--seeds 6] [--only ramp,steps,steady] [--param KEY=VALUE ...]

Two causes of a lag are measured apart (notes/validation_adaptive.md, *Changing sea*):

* ``ramp``   the estimator's own tracking lag, where the model is right: a **model-consistent** changing
             sea (:func:`shipcast.estimation.kalman.simulate.simulate_piecewise`: the report's model at the sea of
             each 10-s block), the sea of ``dd963_sry_changing_sea`` (ωm 0.72 → 0.5 rad/s and Hs 3 → 5 m over
             10–40 min, a turn 45° → 90° at 20–25 min), 60 min.  The truth's sea is the reference: at every
             minute t from 12 min on, the estimate follows where it lies within the truth's values over
             [t − 5 min, t] widened by ``Z`` × its own reported σ (the Cramér–Rao bound of its fit).
* ``steady`` (not run by default) steady model-consistent hours: the short test's ratio at every refit and
             the changes it declares (its false-alarm rate).
* ``steps``  model-consistent steps at 20 min (ωm 0.72 → 0.5; Hs 3 → 5 m; |φ| 45° → 90°), 40 min: the
             estimate 5 min after the step (and at every minute after that) within ``Z`` σ of the new value.

adaptive-kf runs with its change tracking on (``short_test_s = 240``, opt-in in the estimator) unless
``--param short_test_s=none`` says otherwise.  Every row: the fraction of the checks met per parameter (ωm, Hs, |φ|), the largest miss in units of σ,
and the motions' error/σ and NEES over the record after 10 min.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from bench_adaptive import DOFS, DT, U, changing_sea, run_adaptive, scores
from shipcast.estimation import report_noise
from shipcast.estimation.kalman.simulate import simulate_piecewise
from shipcast.models import build_model
from shipcast.truth.config import SeaConfig

GROUP = "sway-roll-yaw"
BLOCK_S = 10.0
#: tolerance in the estimate's own σ: 3 leaves 0.27 % per check to a two-sided sampling error
Z = 3.0
LAG_S = 300.0


def mc_changing_record(sea: SeaConfig, heading0: float, minutes: float, seed: int):
    """A model-consistent record of a changing sea: the report's model at the sea of each 10-s block
    (its midpoint).  Returns z (N, p), the true motions (N, k) and the truth's (ωm, Hs, |φ|) (N, 3)."""
    n = int(minutes * 60 / DT)
    nb = int(BLOCK_S / DT)
    tm = (np.arange(-(-n // nb)) + 0.5) * BLOCK_S
    hs, wm = (np.ravel(v) for v in sea.state_at(tm))
    ph = np.ravel(sea.heading_at(tm, heading0))
    models = [build_model(GROUP, speed=U[GROUP], heading=float(p), hs=float(h), wm=float(w))
              for h, w, p in zip(hs, wm, ph)]
    rec = simulate_piecewise(models, block_steps=nb, dt=DT, n_steps=n, rng=np.random.default_rng(seed),
                             measured=DOFS[GROUP], V=report_noise(GROUP))
    blk = np.minimum(np.arange(n) // nb, len(models) - 1)
    truth = np.column_stack([wm[blk], hs[blk], np.abs(ph[blk])])
    return rec.z, rec.truth(list(DOFS[GROUP])), truth


def estimates(extras, k):
    x = extras[k]
    return (np.array([x["sea.wm"], x["sea.hs"], x["sea.heading"]]),
            np.array([x["sea.wm.sigma"], x["sea.hs.sigma"], x["sea.heading.sigma"]]))


def follow_checks(extras, truth, times_s, lag_s=LAG_S):
    """Per check time t: the miss of the estimate outside [min, max] of the truth over [t − lag, t], in
    units of its σ (≤ Z: met).  Returns (len(times), 3)."""
    out = np.empty((len(times_s), 3))
    for r, t in enumerate(times_s):
        k = int(round(t / DT))
        k0 = max(int(round((t - lag_s) / DT)), 0)
        lo, hi = truth[k0:k + 1].min(0), truth[k0:k + 1].max(0)
        e, s = estimates(extras, k)
        miss = np.maximum(lo - e, 0.0) + np.maximum(e - hi, 0.0)
        out[r] = np.where(np.isfinite(e), miss / s, np.inf)
    return out


def step_sea(kind: str) -> tuple[SeaConfig, float]:
    """A step at 20 min (a 1-s ramp) of one parameter; the heading step is a 1-s turn."""
    from shipcast.truth.config import SeaChange
    if kind == "wm":
        return SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(1200.0, 1201.0, 3.0, 0.5),)), math.radians(45)
    if kind == "hs":
        return SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(1200.0, 1201.0, 5.0, 0.72),)), math.radians(45)
    return (SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(1200.0, 1201.0, 3.0, 0.72, heading=math.radians(90)),)),
            math.radians(45))


def _row(label, r, y, checks, dt_wall):
    met = np.mean(checks <= Z, axis=0)
    worst = np.max(np.where(np.isfinite(checks), checks, 1e9), axis=0)
    sa = scores(r["mean"], r["cov"], y)
    return (f"| {label} | {met[0]:.2f}, {met[1]:.2f}, {met[2]:.2f} | {worst[0]:.1f}, {worst[1]:.1f}, {worst[2]:.1f} | "
            f"{sa['err_sigma'][0]:.3f}, {sa['err_sigma'][1]:.3f}, {sa['err_sigma'][2]:.3f} | {sa['nees']:.2f} | "
            f"{r['est'].n_resets} | {dt_wall:.0f} |"), met, worst, sa


HEAD = ("| case, seed | met ωm, Hs, |φ| | worst miss / σ | error/σ | NEES (3) | changes detected | wall s |\n"
        "|---|---|---|---|---|---|---|")


def section_ramp(args, params, out):
    sea = changing_sea()
    times = np.arange(12, 60) * 60.0
    print(f"\n### model-consistent changing sea (the sea of dd963_sry_changing_sea), 60 min, params {params}: "
          f"estimate within the truth over [t − 5 min, t] ± {Z:g} σ, every minute from 12 min\n")
    print(HEAD)
    res = []
    for s in range(args.seeds):
        t0 = time.perf_counter()
        z, y, truth = mc_changing_record(sea, math.radians(45), 60, 3000 + s)
        r = run_adaptive(GROUP, z, **params)
        checks = follow_checks(r["extras"], truth, times)
        line, met, worst, sa = _row(f"ramp {3000 + s}", r, y, checks, time.perf_counter() - t0)
        print(line, flush=True)
        res.append(dict(seed=3000 + s, met=met.tolist(), worst=worst.tolist(), nees=sa["nees"],
                        err_sigma=sa["err_sigma"].tolist(), checks=checks.tolist()))
        if args.trace:
            for m in range(5, 60, 5):
                e, sg = estimates(r["extras"], int(m * 600))
                print(f"    t {m:2d} min: truth {truth[int(m*600)].round(3)}  est {e.round(3)} ± {sg.round(3)}")
    M = np.array([x["met"] for x in res])
    print(f"\nall seeds: met {M.mean(0).round(3).tolist()} (fraction of {len(times)} checks × {args.seeds} seeds); "
          f"seeds with every check met: {', '.join(str(int(v)) for v in (M >= 1.0).sum(0))} of {args.seeds}")
    out["ramp"] = res


def section_steps(args, params, out):
    times = np.arange(25, 40) * 60.0  # from 5 min after the step at 20 min
    print(f"\n### model-consistent steps at 20 min, 40 min, params {params}: estimate within {Z:g} σ of the new "
          f"value at every minute from 5 min after the step\n")
    print(HEAD)
    res = {}
    for kind in ("wm", "hs", "heading"):
        sea, h0 = step_sea(kind)
        rows = []
        for s in range(args.seeds):
            t0 = time.perf_counter()
            z, y, truth = mc_changing_record(sea, h0, 40, 4000 + s)
            r = run_adaptive(GROUP, z, **params)
            checks = follow_checks(r["extras"], truth, times, lag_s=0.0)
            line, met, worst, sa = _row(f"step {kind} {4000 + s}", r, y, checks, time.perf_counter() - t0)
            print(line, flush=True)
            rows.append(dict(seed=4000 + s, met=met.tolist(), worst=worst.tolist(), first=checks[0].tolist()))
            if args.trace:
                for m in (19, 21, 22, 23, 24, 25, 26, 28, 30, 35):
                    e, sg = estimates(r["extras"], int(m * 600))
                    print(f"    t {m:2d} min: truth {truth[int(m*600)].round(3)}  est {e.round(3)} ± {sg.round(3)}")
        res[kind] = rows
        first = np.array([r["first"] for r in rows])
        print(f"\nstep {kind}: 5 min after the step within {Z:g} σ of the new value in "
              f"{', '.join(f'{int(v)}/{len(rows)}' for v in (first <= Z).sum(0))} seeds (ωm, Hs, |φ|)\n")
    out["steps"] = res


def section_steady(args, params, out):
    """The short test's false alarms: steady model-consistent hours (sway-roll-yaw 45°, 0.72 rad/s, Hs 3.05 m,
    seeds 1000+k), the ratio of every refit at which it ran, and the changes declared."""
    from bench_adaptive import model_record
    print(f"\n### steady model-consistent hours, params {params}: the short test's ratio at every refit\n")
    print("| seed | refits tested | median | 99th percentile | largest | > 6 | > 8 | changes declared |")
    print("|---|---|---|---|---|---|---|---|")
    allr, changes = [], 0
    for s in range(args.seeds):
        z, _ = model_record(GROUP, heading=math.radians(45), wm=0.72, minutes=60, seed=1000 + s)
        r = run_adaptive(GROUP, z, **params)
        g = np.array([h[2] for h in r["est"].identifier.memory.history], dtype=float)
        g = g[np.isfinite(g)]
        allr.append(g)
        changes += r["est"].n_resets
        print(f"| {1000 + s} | {g.size} | {np.median(g):.2f} | {np.percentile(g, 99):.2f} | {g.max():.2f} | "
              f"{int((g > 6).sum())} | {int((g > 8).sum())} | {r['est'].n_resets} |", flush=True)
    g = np.concatenate(allr)
    print(f"\nall: {g.size} refits, median {np.median(g):.2f}, 99th percentile {np.percentile(g, 99):.2f}, "
          f"P(> 6) = {np.mean(g > 6):.4f}, P(> 8) = {np.mean(g > 8):.4f}; {changes} changes declared in "
          f"{args.seeds} h")
    out["steady"] = dict(ratios=g.tolist(), changes=changes)


SECTIONS = {"ramp": section_ramp, "steps": section_steps, "steady": section_steady}


def _value(v: str):
    try:
        return float(v) if any(c in v for c in ".e") else int(v)
    except ValueError:
        return {"true": True, "false": False, "none": None}.get(v.lower(), v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--only", default="ramp,steps")
    ap.add_argument("--param", action="append", default=[], help="adaptive-kf param KEY=VALUE")
    ap.add_argument("--trace", action="store_true", help="print the estimates every 5 min")
    args = ap.parse_args()
    # the change tracking is opt-in in adaptive-kf (short_test_s); this bench measures it unless told otherwise
    params = {"short_test_s": 240.0, **{k: _value(v) for k, v in (p.split("=", 1) for p in args.param)}}
    out = {}
    for name in args.only.split(","):
        SECTIONS[name](args, params, out)


if __name__ == "__main__":
    main()
