"""The baselines beside the report's Kalman predictor on model-consistent records (notes/validation_baselines.md).

    PYTHONPATH=src .venv/bin/python bench/bench_baselines.py [--duration 3600] [--seed 1982] [--json FILE]

For each motion group at the report's nominal design point (heave-pitch: U = 21 ft/s, head seas; sway-roll-
yaw: U = 15.5 ft/s, waves at 45°; both sea state 5, H = 10 ft, ωm = 0.72 rad/s, the report's sensor noise),
one record of ``--duration`` s at 0.1 s is simulated from the model itself (``simulate_sampled``), and every
estimator sees the same measurements:

* ``report-kf`` — the steady discrete Kalman filter of that model and the predictor e^{Aτ}x̂ (optimal here);
* ``ar`` — :class:`shipcast.estimation.baselines.ARPredictor` with its default parameters;
* ``persistence``, ``zero`` — the zero-skill references.

Printed: the normalised RMS error (RMS error / truth RMS) of the estimate (0 s) and of the prediction at 2, 5,
10 s per DOF, the empirical horizon at 25 % (0–20 s grid at 0.5 s), and each estimator's difference to the KF
with its paired SE (``testbench.statistics.paired_difference``, from the measured paired series), scored after
the AR's first fit (``ready_after_s`` = 600 s).  Then the per-sample cost of ``update`` + ``predict`` (the
three scored horizons) and of the batch path, µs of process CPU time per sample (``time.process_time``, so
other load on a shared machine inflates it less than wall time), refits included.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from shipcast.estimation import Predictor, design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.baselines import ARPredictor, PersistenceEstimator, ZeroEstimator
from shipcast.estimation.protocol import EstimatorContext
from shipcast.models import build_model
from shipcast.measures import horizon_at
from shipcast.testbench.scoring.statistics import paired_difference

FT = 0.3048
DT = 0.1
CASES = {"heave-pitch": dict(speed=21 * FT, heading=0.0), "sway-roll-yaw": dict(speed=15.5 * FT, heading=math.radians(45))}
SCORED = (0.0, 2.0, 5.0, 10.0)
GRID = np.round(np.arange(0.0, 20.0 + 1e-9, 0.5), 6)


def _estimators():
    return {"ar": ARPredictor(), "persistence": PersistenceEstimator(), "zero": ZeroEstimator()}


def run_group(group: str, *, duration_s: float, seed: int) -> dict:
    model = build_model(group, hs=10 * FT, wm=0.72, **CASES[group])
    V = report_noise(group)
    ch = tuple(V)
    n = int(round(duration_s / DT))
    rec = simulate_sampled(model, dt=DT, n_steps=n, rng=np.random.default_rng(seed), measured=ch, V=V)
    y = rec.y[:, [model.output_names.index(c) for c in ch]]
    ctx = EstimatorContext(channels=ch, channel_units={c: "m" if c in ("heave", "sway") else "rad" for c in ch},
                           noise_variance={c: V[c] / DT for c in ch}, dt_s=DT, outputs=ch, group=group,
                           speed_m_s=CASES[group]["speed"])
    horizons = np.unique(np.r_[GRID, SCORED])
    preds, cost = {}, {}
    t0 = time.process_time()
    des = design_discrete(model, measured=ch, V=V, dt=DT)
    x = run_filter(des, rec.z, mode="steady").x
    preds["report-kf"] = Predictor(model, tau=horizons, outputs=ch).predict(x)  # (N, H, k)
    cost["report-kf"] = {"batch_us": (time.process_time() - t0) / n * 1e6}
    ready = 0.0
    for name, est in _estimators().items():
        info = est.start(ctx, rng=np.random.default_rng(0))
        ready = max(ready, info.ready_after_s)
        t0 = time.process_time()
        preds[name] = est.update_many(rec.t, rec.z, horizons).pred_mean
        cost[name] = {"batch_us": (time.process_time() - t0) / n * 1e6}
        # per-sample path on a stretch after the first fit (a fresh estimator fed the same record)
        est2 = type(est)()
        est2.start(ctx, rng=np.random.default_rng(0))
        k0 = int(round(info.ready_after_s / DT))
        est2.update_many(rec.t[:k0], rec.z[:k0], np.array(SCORED))
        m = min(3000, n - k0)
        t0 = time.process_time()
        for i in range(k0, k0 + m):
            est2.update(rec.t[i], rec.z[i])
            est2.predict(np.array(SCORED))
        cost[name]["per_sample_us"] = (time.process_time() - t0) / m * 1e6
    k0 = int(round(ready / DT))
    truth_rms = y[k0:].std(axis=0)
    out = {"n_scored": n - k0, "skip_s": ready, "estimators": {}, "paired_vs_kf": {}, "cost": cost}
    for name, p in preds.items():
        est_out = {"normalised_error": {}, "horizon_s": {}}
        curve = np.empty((len(horizons), len(ch)))
        for i, h in enumerate(horizons):
            m = int(round(h / DT))
            err = p[k0: n - m, i] - y[k0 + m:]
            curve[i] = np.sqrt(np.mean(err**2, axis=0)) / truth_rms
        for j, c in enumerate(ch):
            g = np.isin(horizons, GRID)
            est_out["horizon_s"][c] = horizon_at(horizons[g], curve[g, j], 0.25)
            est_out["normalised_error"][c] = {f"{h:g}s": float(curve[np.flatnonzero(horizons == h)[0], j])
                                              for h in SCORED}
        out["estimators"][name] = est_out
        if name == "report-kf":
            continue
        pair = {}
        for h in SCORED:
            i = int(np.flatnonzero(horizons == h)[0])
            m = int(round(h / DT))
            for j, c in enumerate(ch):
                pd = paired_difference(p[k0: n - m, i, j] - y[k0 + m:, j],
                                       preds["report-kf"][k0: n - m, i, j] - y[k0 + m:, j],
                                       normaliser=float(truth_rms[j]))
                pair.setdefault(f"{h:g}s", {})[c] = {"diff": pd.diff, "se": pd.se}
        out["paired_vs_kf"][name] = pair
    return out


def _print(group: str, r: dict) -> None:
    ests = list(r["estimators"])
    dofs = list(r["estimators"]["report-kf"]["normalised_error"])
    print(f"\n### {group}: {r['n_scored']} samples scored after {r['skip_s']:g} s\n")
    print("| estimator | DOF | " + " | ".join(f"{h:g} s" for h in SCORED) + " | horizon at 25 % (s) |")
    print("|---|---|" + "---|" * len(SCORED) + "---|")
    for e in ests:
        for c in dofs:
            cells = []
            for h in SCORED:
                v = r["estimators"][e]["normalised_error"][c][f"{h:g}s"]
                if e == "report-kf":
                    cells.append(f"{v:.3f}")
                else:
                    p = r["paired_vs_kf"][e][f"{h:g}s"][c]
                    cells.append(f"{v:.3f} ({p['diff']:+.3f} ± {p['se']:.3f})")
            hz = r["estimators"][e]["horizon_s"][c]
            print(f"| {e} | {c} | " + " | ".join(cells) + f" | {hz:.2f} |")
    print("\ncost, µs per sample: " + ", ".join(
        f"{e} batch {v['batch_us']:.1f}" + (f" / per-sample {v['per_sample_us']:.1f}" if "per_sample_us" in v else "")
        for e, v in r["cost"].items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="record length, s")
    ap.add_argument("--seed", type=int, default=1982)
    ap.add_argument("--json", help="write the results to this JSON file")
    a = ap.parse_args()
    res = {g: run_group(g, duration_s=a.duration, seed=a.seed) for g in CASES}
    for g, r in res.items():
        _print(g, r)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1, default=float)


if __name__ == "__main__":
    main()
