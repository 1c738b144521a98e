"""adaptive-kf against the matched report filter: accuracy, consistency, sea estimates, integrity, cost.

    PYTHONPATH=src python bench/bench_adaptive.py [--seeds 8] [--minutes 60] [--only cost,seeds,...] [--forces fitted]

Sections (each prints a markdown table; notes/validation_adaptive.md holds the figures):

* ``cost``      CPU µs per measurement (predict at 3 horizons), amortised over a 1-h sway-roll-yaw
                record, for ``update_many`` (the testbench's path) and ``update`` + ``predict`` per sample,
                with the path alone and the model builds; a 16×16 mat-vec is timed alongside so a loaded
                machine can be recognised.
* ``seeds``     model-consistent sway-roll-yaw 45° and heave-pitch 0°: the sea estimates at 10 and 60 min
                over seeds against their Cramér–Rao bounds; RMS against the matched filter; NEES; error/σ.
* ``mismatch``  the ωm-mismatch scenarios (0.52 rad/s sea, fixed filter at 0.72): share of the gap closed.
* ``physics``   MuJoCo truth: report physics (sway-roll-yaw 45°, heave-pitch 0°) and the short-crested
                swell realistic sea, against the report filter at the nominal design.
* ``integrity`` false alarms on good records; detection delay of a roll sensor reading noise from 10 min.
* ``seam``      the testbench's own scoring (``run_scenario``) of adaptive-kf by import path.
* ``farprior``  dd963_sry_far_prior: the report filter and adaptive-kf started far from the sea.
* ``change``    the changing sea (ωm 0.72 → 0.5 rad/s, Hs 3 → 5 m over 30 min, a turn 45° → 90°).
* ``compare``   adaptive-kf's rows of notes/validation_estimators.md (its scenarios, scored over t ≥ 1800 s).
* ``physics_seeds`` the ``physics`` cases over ``--seeds`` seeds, adaptive-kf with each of ``--forces-list``
                (report, fitted: :mod:`shipcast.estimation.sea.forces`).
* ``mc_forces`` model-consistent sway-roll-yaw 45° / heave-pitch 0°: adaptive-kf with each of ``--forces-list``
                against the matched filter (``fitted`` is a mismatch there: the truth's forces are the report's).
* ``compare_forces`` adaptive-kf forces "fitted" (row ``adaptive-kf+fitted``) beside report-kf and adaptive-kf in
                the report-physics and short-crested scenarios of notes/validation_estimators.md (t ≥ 1800 s).
* ``follow``    the changing sea's estimates against adaptive-kf's on steady records of the sea at t and
                at t − 5 min (the lag test under report physics, where the fit is the model's best fit).
* ``swell``     the second wave system (``second_system = true``): model-consistent two-system records (a wind
                sea plus a swell simulated from the combined model; ``--seeds`` × ``--minutes``) against the
                matched two-system filter, and the MuJoCo realistic seas (the short-crested swell, a swell from
                130° and a spread sea without swell, ``--seeds`` × 30 min), adaptive-kf with and without it.

``--adaptive-params JSON`` adds params to every adaptive-kf the sections build (e.g. '{"second_system": true}'
to rerun ``seeds``, ``mismatch``, ``physics_seeds`` or ``cost`` with the second system).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from shipcast.estimation import design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.sea.estimator import AdaptiveKF
from shipcast.estimation.protocol import EstimatorContext, Schedule
from shipcast.estimation.sea.likelihood.systems import combine_systems
from shipcast.models import build_model
from shipcast.truth import simulate
from shipcast.truth.config import SeaChange, SeaConfig, SensorConfig, TruthConfig
from shipcast.vessel.dd963 import DD963Vessel

DT = 0.1
HS = 10 * 0.3048
U = {"sway-roll-yaw": 15.5 * 0.3048, "heave-pitch": 21 * 0.3048}
DOFS = {"sway-roll-yaw": ("sway", "roll", "yaw"), "heave-pitch": ("heave", "pitch")}
HORIZONS = np.array([2.0, 5.0, 10.0])
#: params added to every adaptive-kf of this run (``--adaptive-params``; set once by main)
ADAPTIVE_PARAMS: dict = {}


class CountingVessel(DD963Vessel):
    """The DD-963 vessel, timing every filter_model build (the Vessel interface's method; with forces
    "fitted" the force fits themselves are timed by the cache, ``est.sea_estimate()["force_model"]``)."""

    def __init__(self):
        self.n = 0
        self.seconds = 0.0

    def filter_model(self, group, **kw):
        t = time.perf_counter()
        m = super().filter_model(group, **kw)
        self.seconds += time.perf_counter() - t
        self.n += 1
        return m


def ctx_for(group, vessel, schedule=None):
    dofs = DOFS[group]
    V = report_noise(group)
    return EstimatorContext(channels=dofs, channel_units={}, noise_variance={c: V[c] / DT for c in dofs}, dt_s=DT,
                            outputs=dofs, group=group, speed_m_s=U[group], vessel_object=vessel, schedule=schedule)


def run_adaptive(group, z, *, predict=False, schedule=None, **params):
    vessel = CountingVessel()
    est = AdaptiveKF(**(ADAPTIVE_PARAMS | params))
    est.start(ctx_for(group, vessel, schedule), rng=np.random.default_rng(0))
    N, k = z.shape[0], len(DOFS[group])
    mean, cov = np.empty((N, k)), np.empty((N, k, k))
    extras = []
    t0 = time.perf_counter()
    for i in range(N):
        e = est.update(i * DT, z[i])
        if predict:
            est.predict(HORIZONS)
        mean[i], cov[i] = e.mean, e.cov
        extras.append(e.extras)
    wall = time.perf_counter() - t0
    return dict(est=est, mean=mean, cov=cov, extras=extras, wall=wall, vessel=vessel)


def fixed_filter(group, z, *, heading, wm, hs=HS):
    m = build_model(group, speed=U[group], heading=heading, hs=hs, wm=wm)
    f = design_discrete(m, measured=DOFS[group], V=report_noise(group), dt=DT)
    r = run_filter(f, z, mode="steady")
    C = m.output_rows(DOFS[group])
    return r.outputs(DOFS[group]), C @ f.P_post @ C.T


def scores(mean, cov, y, skip_s=600.0):
    sl = slice(int(skip_s / DT), None)
    e = mean[sl] - y[sl]
    cov = cov if cov.ndim == 2 else cov[sl]
    if cov.ndim == 2:
        cov = np.broadcast_to(cov, (e.shape[0],) + cov.shape)
    sig = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
    nees = np.einsum("ni,ni->n", e, np.linalg.solve(cov, e[:, :, None])[:, :, 0])
    return dict(rms=np.sqrt((e**2).mean(0)), err_sigma=np.sqrt(((e / sig) ** 2).mean(0)), nees=float(nees.mean()))


def model_record(group, *, heading, wm, minutes, seed, calibration=None):
    m = build_model(group, speed=U[group], heading=heading, hs=HS, wm=wm)
    rec = simulate_sampled(m, dt=DT, n_steps=int(minutes * 60 / DT), rng=np.random.default_rng(seed),
                           measured=DOFS[group], V=report_noise(group), calibration=calibration)
    return rec.z, rec.y[:, [m.output_index(d) for d in DOFS[group]]]


def truth_record(group, *, fidelity, heading, minutes, seed, sea=None):
    dofs = DOFS[group]
    cfg = TruthConfig(group=group, fidelity=fidelity, speed=U[group], heading=heading,
                      sea=sea or SeaConfig(hs=HS, wm=0.72), duration=minutes * 60.0, dt=0.01,
                      sensors=SensorConfig(channels=dofs, dt=DT, noise_intensity=report_noise(group)))
    rec = simulate(cfg, np.random.default_rng(seed))
    return np.column_stack([rec.measured[d] for d in dofs]), np.column_stack([rec.truth[d][::10] for d in dofs])


def fmt(a, p=3):
    return "[" + ", ".join(f"{v:.{p}f}" for v in np.atleast_1d(a)) + "]"


def matvec_us():
    A, x = np.random.default_rng(0).random((16, 16)), np.ones(16)
    t = time.perf_counter()
    for _ in range(20000):
        A @ x
    return (time.perf_counter() - t) / 20000 * 1e6


# ---------------------------------------------------------------------------- sections
def _cost_once(z, *, batch, params):
    """CPU seconds (process time: the machine is shared) of one pass of adaptive-kf over ``z``:
    ``update`` + ``predict`` per sample, or ``update_many`` in blocks of 4096 (the testbench's chunk)."""
    vessel = CountingVessel()
    est = AdaptiveKF(**(ADAPTIVE_PARAMS | params))
    est.start(ctx_for("sway-roll-yaw", vessel), rng=np.random.default_rng(0))
    N = z.shape[0]
    t = np.arange(N) * DT
    c = time.process_time()
    if batch:
        for i0 in range(0, N, 4096):
            est.update_many(t[i0:i0 + 4096], z[i0:i0 + 4096], HORIZONS)
    else:
        for i in range(N):
            est.update(t[i], z[i])
            est.predict(HORIZONS)
    cpu = time.process_time() - c
    # the path alone: the same estimator, no further fits or stored windows
    est.identifier.next_fit = est.identifier.next_segment = math.inf
    M = 5000
    t2 = (N + np.arange(M)) * DT
    c = time.process_time()
    if batch:
        est.update_many(t2, z[:M], HORIZONS)
    else:
        for i in range(M):
            est.update(t2[i], z[i])
            est.predict(HORIZONS)
    path = (time.process_time() - c) / M
    return dict(us=cpu / N * 1e6, path_us=path * 1e6, builds=vessel.n, build_us=vessel.seconds / N * 1e6,
                fits=est.n_fits, redesigns=est.n_redesigns, short_nodes=est.identifier.memory.short_evaluated)


def section_cost(args, out):
    """Amortised CPU µs per measurement over a 1-h sway-roll-yaw record (0.1 s), both paths, ``--repeats``
    times each (the spread is the shared machine's); run with OPENBLAS_NUM_THREADS=1 for one core."""
    if args.cost_record == "two-system":  # the first TWO_SYSTEM_SEAS sea (where a second system is kept)
        m = _two_system_model(next(iter(TWO_SYSTEM_SEAS.values())))
        z = simulate_sampled(m, dt=DT, n_steps=36000, rng=np.random.default_rng(1), measured=DOFS["sway-roll-yaw"],
                             V=report_noise("sway-roll-yaw")).z
    else:
        z, y = model_record("sway-roll-yaw", heading=math.radians(45), wm=0.72, minutes=60, seed=1)
    params = ({} if args.refit_s is None else {"refit_s": args.refit_s}) | {"forces": args.forces}
    rows = {}
    for batch in (True, False):
        runs = [_cost_once(z, batch=batch, params=params) for _ in range(args.repeats)]
        rows["update_many" if batch else "update+predict"] = runs
    mv = matvec_us()
    out["cost"] = dict(rows, matvec_us=mv)
    refit = ("" if args.refit_s is None else f", refit_s = {args.refit_s:g} s") + f", forces {args.forces!r}" + (
        f", {args.cost_record} record" if args.cost_record != "one-system" else "") + (
        f", params {ADAPTIVE_PARAMS}" if ADAPTIVE_PARAMS else "")
    print(f"\n### cost (sway-roll-yaw, 1 h at 0.1 s, predict at 2/5/10 s{refit}; CPU µs per measurement, "
          f"{args.repeats} runs: min – max)\n")
    print("| path | amortised | the path alone (no fits) | model builds (count, µs/sample) | fits | redesigns |")
    print("|---|---|---|---|---|---|")
    for name, runs in rows.items():
        us = [r["us"] for r in runs]
        path = [r["path_us"] for r in runs]
        b = [r["build_us"] for r in runs]
        print(f"| {name} | {min(us):.1f} – {max(us):.1f} | {min(path):.1f} – {max(path):.1f} | {runs[0]['builds']}, "
              f"{min(b):.1f} – {max(b):.1f} | {runs[0]['fits']} | {runs[0]['redesigns']} |")
    print(f"\n16×16 mat-vec {mv:.2f} µs")


def _second_line(runs) -> str:
    """With ``second_system`` on: how many of ``runs`` (run_adaptive results) ever kept a second system, and the
    largest log-likelihood ratio of its search; '' otherwise."""
    if not ADAPTIVE_PARAMS.get("second_system"):
        return ""
    ever = sum(any(math.isfinite(x["sea2.wm"]) for x in r["extras"]) for r in runs)
    lr = max(max(x["sea2.loglik_ratio"] for x in r["extras"]) for r in runs)
    th = runs[0]["est"].sea_estimate()["second_system"]["threshold"]
    return f"Second system: kept at some sample in {ever} of {len(runs)} records; largest ratio {lr:.2f} (threshold {th:.2f})."


def section_seeds(args, out):
    res = {}
    for group, heading in (("sway-roll-yaw", math.radians(45)), ("heave-pitch", 0.0)):
        rows, runs = [], []
        for seed in range(args.seeds):
            z, y = model_record(group, heading=heading, wm=0.72, minutes=args.minutes, seed=1000 + seed)
            r = run_adaptive(group, z)
            runs.append(dict(extras=r["extras"], est=r["est"]))
            mm, Pm = fixed_filter(group, z, heading=heading, wm=0.72)
            sa, sm = scores(r["mean"], r["cov"], y), scores(mm, Pm, y)
            at = {}
            for label, tt in (("10min", 600.0), ("end", args.minutes * 60.0 - DT)):
                x = r["extras"][int(tt / DT)]
                at[label] = {k: x[f"sea.{k}"] for k in ("wm", "hs", "heading")}
                at[label].update({f"{k}_sigma": x[f"sea.{k}.sigma"] for k in ("wm", "hs", "heading")})
            rows.append(dict(seed=1000 + seed, rms_ratio=(sa["rms"] / sm["rms"]).tolist(), nees=sa["nees"],
                             nees_matched=sm["nees"], err_sigma=sa["err_sigma"].tolist(), sea=at,
                             interval=r["est"].sea_estimate()["heading_interval_rad"],
                             integrity=float(np.mean([x["integrity"] for x in r["extras"]]))))
        res[group] = rows
        print(f"\n### model-consistent {group}, {math.degrees(heading):.0f} deg, wm 0.72 rad/s, Hs 10 ft, "
              f"{args.seeds} seeds x {args.minutes} min (scored after 10 min)\n")
        R = np.array([r["rms_ratio"] for r in rows])
        ES = np.array([r["err_sigma"] for r in rows])
        print("| | " + " | ".join(DOFS[group]) + " |")
        print("|---|" + "---|" * len(DOFS[group]))
        print("| RMS / matched, mean (max) | " + " | ".join(f"{m:.4f} ({x:.4f})" for m, x in zip(R.mean(0), R.max(0))) + " |")
        print("| error/σ, mean (min–max) | " + " | ".join(f"{m:.3f} ({a:.3f}–{b:.3f})" for m, a, b in
                                                         zip(ES.mean(0), ES.min(0), ES.max(0))) + " |")
        nees = np.array([r["nees"] for r in rows]); nm = np.array([r["nees_matched"] for r in rows])
        print(f"\nNEES mean over seeds {nees.mean():.3f} (min {nees.min():.3f}, max {nees.max():.3f}); matched filter "
              f"{nm.mean():.3f}; dof {len(DOFS[group])}.  Integrity flag raised {np.mean([r['integrity'] for r in rows]):.4f} "
              f"of the samples.  {_second_line(runs)}\n")
        print("| at | ωm mean ± spread (mean CRB) rad/s | Hs mean ± spread (mean CRB) m | |φ| mean ± spread (mean CRB) deg |")
        print("|---|---|---|---|")
        for label in ("10min", "end"):
            W = np.array([r["sea"][label]["wm"] for r in rows]); Ws = np.array([r["sea"][label]["wm_sigma"] for r in rows])
            H = np.array([r["sea"][label]["hs"] for r in rows]); Hs_ = np.array([r["sea"][label]["hs_sigma"] for r in rows])
            P = np.degrees([r["sea"][label]["heading"] for r in rows])
            Ps = np.degrees([r["sea"][label]["heading_sigma"] for r in rows])
            pstr = (f"{np.nanmean(P):.1f} ± {np.nanstd(P):.1f} ({np.nanmean(Ps):.1f})" if np.isfinite(P).any()
                    else f"not reported (bound {np.mean(Ps):.1f})")
            print(f"| {label} | {W.mean():.4f} ± {W.std():.4f} ({Ws.mean():.4f}) | {H.mean():.3f} ± {H.std():.3f} "
                  f"({Hs_.mean():.3f}) | {pstr} |")
        if group == "heave-pitch":
            inside = np.mean([r["interval"][0] == 0.0 for r in rows])
            print(f"\nhead seas inside the 95 % likelihood interval of |φ| at the end: {inside:.2f} of the seeds")
    out["seeds"] = res


def section_mismatch(args, out):
    res = {}
    print("\n### ωm mismatch: sea 0.52 rad/s, fixed filter at 0.72 rad/s, 60 min model-consistent, scored after 10 min\n")
    print("| scenario | RMS fixed | RMS matched | RMS adaptive | gap closed |")
    print("|---|---|---|---|---|")
    runs_m = []
    for group, heading, seed in (("sway-roll-yaw", math.radians(45), 1982), ("heave-pitch", 0.0, 1963)):
        z, y = model_record(group, heading=heading, wm=0.52, minutes=60, seed=seed)
        r = run_adaptive(group, z)
        wrong = scores(*fixed_filter(group, z, heading=heading, wm=0.72), y)["rms"]
        right = scores(*fixed_filter(group, z, heading=heading, wm=0.52), y)["rms"]
        ad = scores(r["mean"], r["cov"], y)["rms"]
        closed = (wrong - ad) / (wrong - right)
        runs_m.append(r)
        res[group] = dict(fixed=wrong.tolist(), matched=right.tolist(), adaptive=ad.tolist(), closed=closed.tolist())
        print(f"| {group} | {fmt(wrong, 5)} | {fmt(right, 5)} | {fmt(ad, 5)} | {fmt(closed, 3)} |")
    if _second_line(runs_m):
        print("\n" + _second_line(runs_m))
    out["mismatch"] = res


def section_physics(args, out):
    res = {}
    print("\n### MuJoCo truth (60 min, scored after 10 min): adaptive-kf against the report filter at the nominal design\n")
    print("| case | filter | RMS | error/σ | NEES (dof) | final ωm, Hs, |φ| |")
    print("|---|---|---|---|---|---|")
    cases = [("sry report physics", "sway-roll-yaw", "report-physics", math.radians(45), 1983, None),
             ("hp report physics", "heave-pitch", "report-physics", 0.0, 1964, None),
             ("sry short-crested swell", "sway-roll-yaw", "realistic-sea", math.radians(45), 2,
              SeaConfig(spectrum="two-peak", hs=HS, wm=0.72, swell_hs=6 * 0.3048, swell_wm=0.40,
                        swell_heading=math.radians(80), spreading_s=4.0, n_components=256,
                        changes=(SeaChange(900.0, 1200.0, 12 * 0.3048, 0.62),)))]
    for label, group, fid, heading, seed, sea in cases:
        z, y = truth_record(group, fidelity=fid, heading=heading, minutes=60 if sea is None else 30, seed=seed, sea=sea)
        r = run_adaptive(group, z)
        sa = scores(r["mean"], r["cov"], y)
        sf = scores(*fixed_filter(group, z, heading=heading, wm=0.72), y)
        fe = r["est"].sea_estimate()
        head = "—" if fe["heading_rad"] is None else f"{math.degrees(fe['heading_rad']):.1f}"
        res[label] = dict(adaptive={k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in sa.items()},
                          report_kf={k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in sf.items()},
                          sea=fe)
        print(f"| {label} | report-kf (nominal) | {fmt(sf['rms'], 4)} | {fmt(sf['err_sigma'])} | {sf['nees']:.2f} "
              f"({len(DOFS[group])}) | — |")
        print(f"| {label} | adaptive-kf | {fmt(sa['rms'], 4)} | {fmt(sa['err_sigma'])} | {sa['nees']:.2f} "
              f"({len(DOFS[group])}) | {fe['wm_rad_s']:.3f}, {fe['hs_m']:.2f}, {head} |")
    out["physics"] = res


def section_integrity(args, out):
    print("\n### integrity: roll sensor reading noise only (calibration 0) from t = 10 min, model-consistent 30 min\n")
    print("| seed | false alarms before the failure (fraction of samples) | first alarm after the failure (s) | flagged after it (fraction) |")
    print("|---|---|---|---|")
    res = []
    for seed in range(args.seeds):
        z, y = model_record("sway-roll-yaw", heading=math.radians(45), wm=0.72, minutes=30, seed=2000 + seed)
        z0, _ = model_record("sway-roll-yaw", heading=math.radians(45), wm=0.72, minutes=30, seed=2000 + seed,
                             calibration={"roll": 0.0})
        k0 = int(600 / DT)
        z = z.copy()
        z[k0:, 1] = z0[k0:, 1]
        r = run_adaptive("sway-roll-yaw", z)
        f = np.array([x["integrity"] for x in r["extras"]])
        fired = np.flatnonzero(f[k0:])
        delay = fired[0] * DT if fired.size else math.inf
        res.append(dict(seed=2000 + seed, false_alarm=float(f[:k0].mean()), delay_s=delay,
                        after=float(f[k0 + (fired[0] if fired.size else 0):].mean())))
        print(f"| {2000 + seed} | {f[:k0].mean():.4f} | {delay:.0f} | {res[-1]['after']:.3f} |")
    out["integrity"] = res


def section_change(args, out):
    print("\n### changing sea: report physics, sway-roll-yaw, ωm 0.72 → 0.5 rad/s and Hs 3 → 5 m over 30 min "
          "(from 10 min), relative heading 45° → 90° (a turn from 20 to 25 min), 60 min\n")
    # Hs and ωm ramp linearly from 10 to 40 min; the turn (20 to 25 min) is its own change, since changes may
    # not overlap: the ramp is split at its ends with the values of the straight line (as the scenario file)
    hs_at = lambda t: 3.0 + 2.0 * (t - 600.0) / 1800.0  # noqa: E731
    wm_at = lambda t: 0.72 - 0.22 * (t - 600.0) / 1800.0  # noqa: E731
    sea = SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(600.0, 1200.0, hs_at(1200.0), wm_at(1200.0)),
                                              SeaChange(1200.0, 1500.0, hs_at(1500.0), wm_at(1500.0),
                                                        heading=math.radians(90.0)),
                                              SeaChange(1500.0, 2400.0, 5.0, 0.5)))
    z, y = truth_record("sway-roll-yaw", fidelity="report-physics", heading=math.radians(45), minutes=60, seed=7, sea=sea)
    r = run_adaptive("sway-roll-yaw", z, schedule=turn_schedule(sea, math.radians(45), 3600.0), forces=args.forces)
    print(f"adaptive-kf forces = {args.forces!r}\n")
    t = np.arange(z.shape[0]) * DT
    hs_t, wm_t = sea.state_at(t)
    ph_t = sea.heading_at(t, math.radians(45))
    ex = r["extras"]
    print("| t (min) | true ωm, Hs, |φ| | estimated ωm, Hs, |φ| (±CRB) |")
    print("|---|---|---|")
    rows = []
    for m in (5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 59.9):
        k = int(m * 600)
        x = ex[k]
        rows.append(dict(t_min=m, true=[float(wm_t[k]), float(hs_t[k]), float(ph_t[k])],
                         est=[x["sea.wm"], x["sea.hs"], x["sea.heading"]]))
        print(f"| {m:g} | {wm_t[k]:.3f}, {hs_t[k]:.2f}, {math.degrees(ph_t[k]):.0f} | {x['sea.wm']:.3f} ± "
              f"{x['sea.wm.sigma']:.3f}, {x['sea.hs']:.2f} ± {x['sea.hs.sigma']:.2f}, "
              f"{math.degrees(x['sea.heading']):.1f} ± {math.degrees(x['sea.heading.sigma']):.1f} |")
    sa = scores(r["mean"], r["cov"], y)
    print(f"\nerror/σ {fmt(sa['err_sigma'])}, NEES {sa['nees']:.2f} (dof 3); sea changes detected "
          f"{r['est'].n_resets}; integrity flagged {np.mean([x['integrity'] for x in ex]):.3f} of the samples")
    out["change"] = dict(rows=rows, err_sigma=sa["err_sigma"].tolist(), nees=sa["nees"], resets=r["est"].n_resets)


def changing_sea():
    """The changing sea of ``dd963_sry_changing_sea`` (as section ``change``)."""
    hs_at = lambda t: 3.0 + 2.0 * (t - 600.0) / 1800.0  # noqa: E731
    wm_at = lambda t: 0.72 - 0.22 * (t - 600.0) / 1800.0  # noqa: E731
    return SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(600.0, 1200.0, hs_at(1200.0), wm_at(1200.0)),
                                               SeaChange(1200.0, 1500.0, hs_at(1500.0), wm_at(1500.0),
                                                         heading=math.radians(90.0)),
                                               SeaChange(1500.0, 2400.0, 5.0, 0.5)))


def section_follow(args, out):
    """Does the changing sea's estimate follow within 5 min?  Under report physics the fitted sea is the
    model family's best fit, not the truth's sea (section ``physics``), so the reference at each time t is
    what adaptive-kf reads on a steady record of the sea at t (report physics, 30 min, seed 7): the
    estimate follows within 5 min where est(t) is nearer ref(t) than ref(t − 5 min) (coarse), or where it
    lies within [ref(t − 5 min), ref(t)] widened by 3 × the larger of its σ and the references' (column
    "within")."""
    sea = changing_sea()
    z, y = truth_record("sway-roll-yaw", fidelity="report-physics", heading=math.radians(45), minutes=60, seed=7, sea=sea)
    r = run_adaptive("sway-roll-yaw", z, schedule=turn_schedule(sea, math.radians(45), 3600.0))
    marks = (15, 20, 25, 30, 35, 40, 45, 50)
    ref = {}
    for m in marks:
        t = m * 60.0
        hs, wm = (float(np.ravel(v)[0]) for v in sea.state_at(np.array([t])))
        ph = float(sea.heading_at(np.array([t]), math.radians(45))[0])
        if any(abs(hs - ref[k]["sea"][1]) < 1e-9 and abs(wm - ref[k]["sea"][0]) < 1e-9 and abs(ph - ref[k]["sea"][2]) < 1e-9
               for k in ref):
            ref[m] = next(ref[k] for k in ref if ref[k]["sea"] == (wm, hs, ph))
            continue
        zs, _ = truth_record("sway-roll-yaw", fidelity="report-physics", heading=ph, minutes=30, seed=7,
                             sea=SeaConfig(hs=hs, wm=wm))
        x = run_adaptive("sway-roll-yaw", zs)["extras"][-1]
        ref[m] = dict(sea=(wm, hs, ph), est=(x["sea.wm"], x["sea.hs"], x["sea.heading"]),
                      crb=(x["sea.wm.sigma"], x["sea.hs.sigma"], x["sea.heading.sigma"]))
    print("\n### changing sea: the estimate at t against adaptive-kf on a steady record of the sea at t and at t − 5 min "
          "(report physics, steady records 30 min, seed 7)\n")
    print("| t (min) | sea at t: ωm, Hs, |φ| | estimate at t (± CRB) | steady at t (± CRB) | steady at t − 5 min | "
          "nearer t? ωm, Hs, |φ| | within? ωm, Hs, |φ| |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for m in marks[1:]:
        x = r["extras"][int(m * 600)]
        est = np.array([x["sea.wm"], x["sea.hs"], x["sea.heading"]])
        sig = np.array([x["sea.wm.sigma"], x["sea.hs.sigma"], x["sea.heading.sigma"]])
        a, b = np.array(ref[m]["est"]), np.array(ref[m - 5]["est"])
        tol = 3.0 * np.maximum(sig, np.maximum(np.array(ref[m]["crb"]), np.array(ref[m - 5]["crb"])))
        inside = (est >= np.minimum(a, b) - tol) & (est <= np.maximum(a, b) + tol)
        within = ", ".join("yes" if v else "no" for v in inside)
        near = np.abs(est - a) < np.abs(est - b)
        same = np.isclose(a, b)
        tag = ", ".join("—" if s_ else ("yes" if n else "no") for n, s_ in zip(near, same))
        wm, hs, ph = ref[m]["sea"]
        c = ref[m]["crb"]
        print(f"| {m} | {wm:.3f}, {hs:.2f}, {math.degrees(ph):.0f} | {est[0]:.3f} ± {sig[0]:.3f}, {est[1]:.2f} ± "
              f"{sig[1]:.2f}, {math.degrees(est[2]):.1f} ± {math.degrees(sig[2]):.1f} | "
              f"{a[0]:.3f} ± {c[0]:.3f}, {a[1]:.2f} ± {c[1]:.2f}, {math.degrees(a[2]):.1f} ± {math.degrees(c[2]):.1f} | "
              f"{b[0]:.3f}, {b[1]:.2f}, {math.degrees(b[2]):.1f} | {tag} | {within} |")
        rows.append(dict(t_min=m, est=est.tolist(), ref=list(a), ref_5min_before=list(b), nearer=near.tolist(),
                         within=inside.tolist()))
    out["follow"] = rows


def turn_schedule(sea, heading0, duration_s):
    """The ship's course while the sea's relative heading turns, as the runner gives it
    (``shipcast.testbench.run.setup.course_schedule``): the waves' direction is fixed, so
    course(t) − course(0) = −(φ(t) − φ(0)); speed constant."""
    knots = sorted({0.0, duration_s} | {c.t_start for c in sea.changes if c.heading is not None}
                   | {c.t_end for c in sea.changes if c.heading is not None})
    t = np.array(knots)
    phi = sea.heading_at(t, heading0)
    return Schedule(t_s=t, speed_m_s=np.full(t.shape, U["sway-roll-yaw"]), course_rad=-(phi - phi[0]))


def section_farprior(args, out):
    print("\n### far prior (dd963_sry_far_prior): sea Hs 6 m, ωm 0.45 rad/s, 120°, model-consistent 60 min; "
          "report filter at Hs 2 m, ωm 1.0 rad/s, 120°; adaptive-kf from its default guess and from the report filter's\n")
    z, y = model_record_sea("sway-roll-yaw", heading=math.radians(120), wm=0.45, hs=6.0, minutes=60, seed=2013)
    far = scores(*fixed_filter("sway-roll-yaw", z, heading=math.radians(120), wm=1.0, hs=2.0), y)
    right = scores(*fixed_filter("sway-roll-yaw", z, heading=math.radians(120), wm=0.45, hs=6.0), y)
    print("| filter | RMS | error/σ | NEES (3) | final ωm, Hs, |φ| |")
    print("|---|---|---|---|---|")
    print(f"| report-kf at the far prior | {fmt(far['rms'], 4)} | {fmt(far['err_sigma'])} | {far['nees']:.2f} | — |")
    print(f"| report-kf at the true sea | {fmt(right['rms'], 4)} | {fmt(right['err_sigma'])} | {right['nees']:.2f} | — |")
    res = dict(far=far, matched=right)
    for label, params in (("default guess", {}), ("the far prior", dict(wm0_rad_s=1.0, hs0_m=2.0, heading0_rad=0.35))):
        r = run_adaptive("sway-roll-yaw", z, **params)
        sa = scores(r["mean"], r["cov"], y)
        fe = r["est"].sea_estimate()
        head = "—" if fe["heading_rad"] is None else f"{math.degrees(fe['heading_rad']):.1f}"
        print(f"| adaptive-kf from {label} | {fmt(sa['rms'], 4)} | {fmt(sa['err_sigma'])} | {sa['nees']:.2f} | "
              f"{fe['wm_rad_s']:.3f}, {fe['hs_m']:.2f}, {head} |")
        res[label] = sa
    out["farprior"] = {k: {kk: (vv.tolist() if hasattr(vv, "tolist") else vv) for kk, vv in v.items()}
                       for k, v in res.items()}


def model_record_sea(group, *, heading, wm, hs, minutes, seed):
    m = build_model(group, speed=U[group], heading=heading, hs=hs, wm=wm)
    rec = simulate_sampled(m, dt=DT, n_steps=int(minutes * 60 / DT), rng=np.random.default_rng(seed),
                           measured=DOFS[group], V=report_noise(group))
    return rec.z, rec.y[:, [m.output_index(d) for d in DOFS[group]]]


def section_seam(args, out):
    """The testbench's own scoring (run_scenario through DD963Vessel), ωm mismatch, 20 min linear engine."""
    import dataclasses

    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import load_scenario, scenarios_dir

    scn = load_scenario(scenarios_dir() / "dd963_sry_wm_mismatch.toml")
    scn = scn.with_(truth=dataclasses.replace(scn.truth, duration_s=1200.0),
                    scoring=dataclasses.replace(scn.scoring, skip_s=600.0))
    print("\n### through the testbench: dd963_sry_wm_mismatch, 20 min (engine linear), scored after 10 min\n")
    print("| estimator | RMS sway, roll, yaw | error/σ | NEES [band] | wall s |")
    print("|---|---|---|---|---|")
    res = {}
    for est in ("report-kf", "shipcast.estimation.sea.estimator:AdaptiveKF"):
        t = time.perf_counter()
        r = run_scenario(scn, engine="linear", estimator=est)
        wall = time.perf_counter() - t
        d = r.scores.to_dict() if hasattr(r.scores, "to_dict") else r.scores
        e = d["estimation"]
        n = d["consistency"]["nees"]
        print(f"| {est} | {fmt([e[k]['rms_error'] for k in ('sway', 'roll', 'yaw')], 5)} | "
              f"{fmt([e[k]['ratio'] for k in ('sway', 'roll', 'yaw')])} | {n['mean']:.3f} {fmt(n['band'])} | {wall:.1f} |")
        res[est] = dict(estimation=e, nees=n)
    out["seam"] = res


def section_compare(args, out):
    """adaptive-kf's rows of notes/validation_estimators.md: ``bench/compare_estimators.py``'s scenarios and
    settings, with report-kf (and oracle where that script runs it) beside it, scored over t ≥ 1800 s, the
    common window of that page (set there by the ``identified`` estimator's ``ready_after_s``)."""
    from dataclasses import replace

    from compare_estimators import MRU, SCENARIOS, mru_variant
    from shipcast.cli.runs.compare import table
    from shipcast.testbench.campaign.compare import compare_scenario
    from shipcast.testbench.scenario.schema import load_scenario

    for name in SCENARIOS + [f"{m}_mru" for m in MRU]:
        scn = mru_variant(name[:-4]) if name.endswith("_mru") else load_scenario(name)
        scn = replace(scn, truth=replace(scn.truth, duration_s=3600.0),
                      scoring=replace(scn.scoring, skip_s=max(scn.scoring.skip_s, 1800.0)))
        names = ["report-kf", "adaptive-kf"]
        if scn.truth.fidelity == "model-consistent":
            names = ["report-kf", "oracle", "adaptive-kf"] if "wm_mismatch" not in name else names + ["oracle"]
        print(table(compare_scenario(scn, names)), flush=True)


def section_compare_forces(args, out):
    """adaptive-kf with forces "fitted" beside report-kf and adaptive-kf (report forces) in
    notes/validation_estimators.md's report-physics and realistic-sea scenarios, through the testbench
    (``compare_scenario``, row ``adaptive-kf+fitted``), scored over t ≥ 1800 s as section ``compare``."""
    from dataclasses import replace

    from compare_estimators import mru_variant
    from shipcast.cli.runs.compare import table
    from shipcast.testbench.campaign.compare import compare_scenario
    from shipcast.testbench.scenario.schema import load_scenario

    names = ["dd963_sry_ss5_physics", "dd963_hp_ss5_physics", "dd963_sry_shortcrested_swell",
             "dd963_sry_ss5_physics_mru", "dd963_hp_ss5_physics_mru"]
    only = set(args.cases.split(",")) if args.cases else None
    for name in names:
        if only and name not in only:
            continue
        scn = mru_variant(name[:-4]) if name.endswith("_mru") else load_scenario(name)
        scn = replace(scn, truth=replace(scn.truth, duration_s=3600.0),
                      scoring=replace(scn.scoring, skip_s=max(scn.scoring.skip_s, 1800.0)))
        rows = ["report-kf", "adaptive-kf", "adaptive-kf+fitted"]
        print(table(compare_scenario(scn, rows, params={"adaptive-kf+fitted": {"forces": "fitted"}},
                                     kinds={"adaptive-kf+fitted": "adaptive-kf"})), flush=True)


def _agg(rows):
    """mean (min–max) strings of NEES and of each DOF's error/σ over seeds."""
    nees = np.array([r["nees"] for r in rows])
    es = np.array([r["err_sigma"] for r in rows])
    e = ", ".join(f"{es[:, j].mean():.3f} ({es[:, j].min():.3f}–{es[:, j].max():.3f})" for j in range(es.shape[1]))
    return f"{nees.mean():.3f} ({nees.min():.3f}–{nees.max():.3f})", e


def section_physics_seeds(args, out):
    """Report physics (sway-roll-yaw 45° seeds 1983+k, heave-pitch 0° seeds 1964+k, 60 min) and the short-crested
    swell (30 min, seeds 2+k), ``--seeds`` each, adaptive-kf from its default guess with each of ``--forces-list``."""
    forces_list = args.forces_list.split(",")
    print(f"\n### MuJoCo truth, {args.seeds} seeds (scored after 10 min): adaptive-kf, forces {forces_list}; "
          "mean over seeds (min–max)\n")
    print("| case | forces | NEES (dof) | error/σ per DOF | RMS (mean) | final ωm, Hs, |φ| (mean over seeds) | wall s |")
    print("|---|---|---|---|---|---|---|")
    res = {}
    swell = SeaConfig(spectrum="two-peak", hs=HS, wm=0.72, swell_hs=6 * 0.3048, swell_wm=0.40,
                      swell_heading=math.radians(80), spreading_s=4.0, n_components=256,
                      changes=(SeaChange(900.0, 1200.0, 12 * 0.3048, 0.62),))
    cases = [("sry report physics", "sway-roll-yaw", "report-physics", math.radians(45), 1983, None, args.minutes),
             ("hp report physics", "heave-pitch", "report-physics", 0.0, 1964, None, args.minutes),
             ("sry short-crested swell", "sway-roll-yaw", "realistic-sea", math.radians(45), 2, swell,
              min(args.minutes, 30.0))]
    only = set(args.cases.split(",")) if args.cases else None
    for label, group, fid, heading, seed0, sea, minutes in cases:
        if only and label not in only:
            continue
        recs = [truth_record(group, fidelity=fid, heading=heading, minutes=minutes, seed=seed0 + k, sea=sea)
                for k in range(args.seeds)]
        for forces in forces_list:
            rows, t0 = [], time.perf_counter()
            for z, y in recs:
                r = run_adaptive(group, z, forces=forces)
                sa = scores(r["mean"], r["cov"], y)
                fe = r["est"].sea_estimate()
                rows.append(dict(nees=sa["nees"], err_sigma=sa["err_sigma"].tolist(), rms=sa["rms"].tolist(),
                                 sea=[fe["wm_rad_s"], fe["hs_m"], fe["heading_rad"]], force_model=fe["force_model"]))
            wall = time.perf_counter() - t0
            n, e = _agg(rows)
            sea_m = np.array([[r["sea"][0], r["sea"][1]] for r in rows]).mean(0)
            hd = [r["sea"][2] for r in rows if r["sea"][2] is not None]
            hd_s = f"{math.degrees(np.mean(hd)):.1f} ({len(hd)}/{len(rows)} resolved)" if hd else "— (unresolved)"
            rms = np.mean([r["rms"] for r in rows], axis=0)
            print(f"| {label} | {forces} | {n} ({len(DOFS[group])}) | {e} | {fmt(rms, 4)} | {sea_m[0]:.3f}, "
                  f"{sea_m[1]:.2f}, {hd_s} | {wall:.0f} |", flush=True)
            res[f"{label} / {forces}"] = rows
    out["physics_seeds"] = res


def section_mc_forces(args, out):
    """Model-consistent truth (the report's model: sway-roll-yaw 45°, heave-pitch 0°, ωm 0.72, 60 min, seeds
    1000+k): adaptive-kf with each of ``--forces-list`` against the matched filter."""
    forces_list = args.forces_list.split(",")
    print(f"\n### model-consistent, {args.seeds} seeds × {args.minutes:g} min: adaptive-kf forces {forces_list} "
          "against the matched filter (scored after 10 min); mean (min–max) over seeds\n")
    print("| group | forces | RMS / matched per DOF, max over seeds | NEES (dof) | error/σ per DOF |")
    print("|---|---|---|---|---|")
    res = {}
    for group, heading in (("sway-roll-yaw", math.radians(45)), ("heave-pitch", 0.0)):
        recs = [model_record(group, heading=heading, wm=0.72, minutes=args.minutes, seed=1000 + k)
                for k in range(args.seeds)]
        matched = [scores(*fixed_filter(group, z, heading=heading, wm=0.72), y) for z, y in recs]
        for forces in forces_list:
            rows = []
            for (z, y), sm in zip(recs, matched):
                r = run_adaptive(group, z, forces=forces)
                sa = scores(r["mean"], r["cov"], y)
                rows.append(dict(nees=sa["nees"], err_sigma=sa["err_sigma"].tolist(),
                                 rms_ratio=(sa["rms"] / sm["rms"]).tolist()))
            n, e = _agg(rows)
            ratio = np.max([r["rms_ratio"] for r in rows], axis=0)
            print(f"| {group} | {forces} | {fmt(ratio, 4)} | {n} ({len(DOFS[group])}) | {e} |", flush=True)
            res[f"{group} / {forces}"] = rows
    out["mc_forces"] = res


SWELL_SEAS = {  # the MuJoCo realistic seas of the swell section (sway-roll-yaw 45°, 30 min, seeds 2+k)
    "short-crested swell (bench case)": SeaConfig(spectrum="two-peak", hs=HS, wm=0.72, swell_hs=6 * 0.3048,
                                                  swell_wm=0.40, swell_heading=math.radians(80), spreading_s=4.0,
                                                  n_components=256, changes=(SeaChange(900.0, 1200.0, 12 * 0.3048, 0.62),)),
    "swell from 130° (not tuned on)": SeaConfig(spectrum="two-peak", hs=HS, wm=0.80, swell_hs=5 * 0.3048, swell_wm=0.50,
                                                swell_heading=math.radians(130), spreading_s=4.0, n_components=256),
    "spread only, no swell (not tuned on)": SeaConfig(spectrum="bretschneider", hs=HS, wm=0.72, spreading_s=4.0,
                                                      n_components=256),
}
#: model-consistent two-system seas (ωm rad/s, φ deg, Hs m) × 2: the first is the one the tests use
TWO_SYSTEM_SEAS = {"wind 0.72/45°/3 m + swell 0.40/110°/2 m": ((0.72, 45.0, 3.0), (0.40, 110.0, 2.0)),
                   "wind 0.85/30°/2.5 m + swell 0.45/135°/2 m (not tuned on)": ((0.85, 30.0, 2.5), (0.45, 135.0, 2.0)),
                   "wind 0.60/75°/3.5 m + swell 0.35/20°/1.5 m (not tuned on)": ((0.60, 75.0, 3.5), (0.35, 20.0, 1.5))}


def _two_system_model(sea):
    (w1, p1, h1), (w2, p2, h2) = sea
    g = "sway-roll-yaw"
    return combine_systems(build_model(g, speed=U[g], heading=math.radians(p1), hs=h1, wm=w1),
                           build_model(g, speed=U[g], heading=math.radians(p2), hs=h2, wm=w2))


def section_swell(args, out):
    """The second wave system: model-consistent two-system records against the matched two-system filter, and the
    MuJoCo realistic seas; adaptive-kf from its default guess, without and with ``second_system``."""
    g = "sway-roll-yaw"
    res = {}
    print(f"\n### two wave systems, model-consistent ({args.seeds} seeds × {args.minutes:g} min, seeds 3000+k, scored "
          "after 10 min): adaptive-kf one system / second_system against the matched two-system filter\n")
    print("| sea | filter | RMS / matched, max over seeds | NEES (3), mean (min–max) | error/σ, mean (max) | kept | "
          "final sea (mean over seeds): primary; secondary |")
    print("|---|---|---|---|---|---|---|")
    for label, sea in TWO_SYSTEM_SEAS.items():
        m = _two_system_model(sea)
        f = design_discrete(m, measured=DOFS[g], V=report_noise(g), dt=DT)
        C = m.output_rows(DOFS[g])
        recs = []
        for k in range(args.seeds):
            rec = simulate_sampled(m, dt=DT, n_steps=int(args.minutes * 600), rng=np.random.default_rng(3000 + k),
                                   measured=DOFS[g], V=report_noise(g))
            recs.append((rec.z, rec.y[:, [m.output_index(d) for d in DOFS[g]]]))
        matched = [scores(run_filter(f, z, mode="steady").outputs(DOFS[g]), C @ f.P_post @ C.T, y) for z, y in recs]
        nm = np.array([s_["nees"] for s_ in matched])
        print(f"| {label} | matched (the truth's model) | 1 | {nm.mean():.3f} ({nm.min():.3f}–{nm.max():.3f}) | "
              f"{fmt(np.mean([s_['err_sigma'] for s_ in matched], axis=0))} | — | — |")
        for name, params in (("adaptive-kf", {}), ("adaptive-kf second_system", {"second_system": True})):
            rows = []
            for (z, y), sm in zip(recs, matched):
                r = run_adaptive(g, z, **params)
                sa = scores(r["mean"], r["cov"], y)
                fe = r["est"].sea_estimate()
                sec = fe.get("second_system") or {}
                rows.append(dict(nees=sa["nees"], err_sigma=sa["err_sigma"].tolist(),
                                 rms_ratio=(sa["rms"] / sm["rms"]).tolist(), kept=bool(sec.get("kept")),
                                 sea=[fe["wm_rad_s"], fe["hs_m"], fe["heading_rad"]],
                                 sec=[sec.get("wm_rad_s"), sec.get("hs_m"), sec.get("heading_rad")]))
            res[f"{label} / {name}"] = rows
            nees = np.array([r_["nees"] for r_ in rows]); es = np.array([r_["err_sigma"] for r_ in rows])
            prim = np.array([r_["sea"] for r_ in rows], dtype=float)
            kept = [r_ for r_ in rows if r_["kept"]]
            secs = np.array([r_["sec"] for r_ in kept], dtype=float) if kept else None
            ps = (f"{prim[:, 0].mean():.3f}, {np.degrees(np.nanmean(prim[:, 2])):.1f}°, {prim[:, 1].mean():.2f} m; "
                  + (f"{secs[:, 0].mean():.3f}, {np.degrees(secs[:, 2].mean()):.1f}°, {secs[:, 1].mean():.2f} m"
                     if kept else "—"))
            print(f"| {label} | {name} | {fmt(np.max([r_['rms_ratio'] for r_ in rows], axis=0), 4)} | {nees.mean():.3f} "
                  f"({nees.min():.3f}–{nees.max():.3f}) | {fmt(es.mean(0))} ({fmt(es.max(0))}) | {len(kept)}/{len(rows)} "
                  f"| {ps} |", flush=True)
    print(f"\n### MuJoCo realistic seas (sway-roll-yaw 45°, {args.seeds} seeds × 30 min, seeds 2+k, scored after 10 min)\n")
    print("| sea | filter | NEES (3), mean (min–max) | error/σ, mean (min–max) per DOF | RMS (mean) | kept | "
          "largest second-system ratio (threshold) |")
    print("|---|---|---|---|---|---|---|")
    for label, sea in SWELL_SEAS.items():
        recs = [truth_record(g, fidelity="realistic-sea", heading=math.radians(45), minutes=30, seed=2 + k, sea=sea)
                for k in range(args.seeds)]
        for name, params in (("adaptive-kf", {}), ("adaptive-kf second_system", {"second_system": True})):
            rows = []
            for z, y in recs:
                r = run_adaptive(g, z, **params)
                sa = scores(r["mean"], r["cov"], y)
                sec = r["est"].sea_estimate().get("second_system") or {}
                lr = max((x.get("sea2.loglik_ratio", 0.0) for x in r["extras"]), default=0.0)
                rows.append(dict(nees=sa["nees"], err_sigma=sa["err_sigma"].tolist(), rms=sa["rms"].tolist(),
                                 kept=bool(sec.get("kept")), lr_max=float(lr), threshold=sec.get("threshold")))
            res[f"mujoco {label} / {name}"] = rows
            n, e = _agg(rows)
            lr = (f"{max(r_['lr_max'] for r_ in rows):.1f} ({rows[0]['threshold']:.1f})" if rows[0]["threshold"]
                  else "—")
            print(f"| {label} | {name} | {n} | {e} | {fmt(np.mean([r_['rms'] for r_ in rows], axis=0), 4)} | "
                  f"{sum(r_['kept'] for r_ in rows)}/{len(rows)} | {lr} |", flush=True)
    out["swell"] = res


#: the realistic seas of the spreading section: the swell section's, and two spreads not tuned on
SPREAD_SEAS = {**SWELL_SEAS,
               "spread only, s = 2 (not tuned on)": SeaConfig(spectrum="bretschneider", hs=HS, wm=0.72, spreading_s=2.0,
                                                              n_components=256),
               "spread only, s = 10 (not tuned on)": SeaConfig(spectrum="bretschneider", hs=HS, wm=0.72,
                                                               spreading_s=10.0, n_components=256)}
SPREAD_FILTERS = (("adaptive-kf", {}), ("spreading_s = 4", {"spreading_s": 4.0}),
                  ("spreading_s = 4, forces = fitted", {"spreading_s": 4.0, "forces": "fitted"}))


def section_spreading(args, out):
    """A short-crested sea in the filter's model (``spreading_s``): the MuJoCo realistic seas and, as checks of
    what the option costs where the sea is long-crested, the long-crested report-physics sea and a
    model-consistent one (sway-roll-yaw 45°, 30 min, seeds 2+k, scored after 10 min)."""
    g = "sway-roll-yaw"
    print(f"\n### A short-crested sea in the filter model ({args.seeds} seeds × 30 min, seeds 2+k, scored after 10 min)\n")
    print("| sea | filter | NEES (3), mean (min–max) | error/σ, mean (min–max) per DOF | RMS (mean) | "
          "final ωm, Hs, \\|φ\\| (mean) | CPU µs/sample (update) |")
    print("|---|---|---|---|---|---|---|")
    res = {}
    cases = {f"MuJoCo {k}": v for k, v in SPREAD_SEAS.items()}
    cases["MuJoCo long-crested report physics"] = "report-physics"
    cases["model-consistent long-crested"] = "model"
    want = [c for c in args.cases.split(";") if c] if args.cases else list(cases)  # ";": labels hold commas
    for label in want:
        sea = cases[label]
        recs = []
        for k in range(args.seeds):
            if sea == "model":
                recs.append(model_record(g, heading=math.radians(45), wm=0.72, minutes=30, seed=2 + k))
            elif sea == "report-physics":
                recs.append(truth_record(g, fidelity="report-physics", heading=math.radians(45), minutes=30, seed=2 + k))
            else:
                recs.append(truth_record(g, fidelity="realistic-sea", heading=math.radians(45), minutes=30, seed=2 + k,
                                         sea=sea))
        for name, params in SPREAD_FILTERS:
            rows = []
            for z, y in recs:
                c = time.process_time()
                r = run_adaptive(g, z, **params)
                cpu = (time.process_time() - c) / z.shape[0] * 1e6
                sa = scores(r["mean"], r["cov"], y)
                fe = r["est"].sea_estimate()
                rows.append(dict(nees=sa["nees"], err_sigma=sa["err_sigma"].tolist(), rms=sa["rms"].tolist(),
                                 sea=[fe["wm_rad_s"], fe["hs_m"], fe["heading_rad"]], cpu_us=cpu))
            res[f"{label} / {name}"] = rows
            n, e = _agg(rows)
            sea_m = np.array([r_["sea"] for r_ in rows], dtype=float)
            print(f"| {label} | {name} | {n} | {e} | {fmt(np.mean([r_['rms'] for r_ in rows], axis=0), 4)} | "
                  f"{sea_m[:, 0].mean():.3f}, {sea_m[:, 1].mean():.2f} m, {np.degrees(np.nanmean(sea_m[:, 2])):.1f}° | "
                  f"{np.median([r_['cpu_us'] for r_ in rows]):.0f} |", flush=True)
    out["spreading"] = res


SECTIONS = {"swell": section_swell, "spreading": section_spreading, "compare_forces": section_compare_forces, "physics_seeds": section_physics_seeds, "mc_forces": section_mc_forces, "compare": section_compare, "follow": section_follow, "seam": section_seam, "farprior": section_farprior, "cost": section_cost, "seeds": section_seeds, "mismatch": section_mismatch, "physics": section_physics,
            "integrity": section_integrity, "change": section_change}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--only", default=",".join(SECTIONS))
    ap.add_argument("--json", default=None, help="write the figures to this JSON file")
    ap.add_argument("--refit-s", type=float, default=None, help="the cost section's refit period (s; default the estimator's)")
    ap.add_argument("--repeats", type=int, default=3, help="the cost section's runs per path")
    ap.add_argument("--forces", default="report", help="adaptive-kf's forces in the cost and change sections")
    ap.add_argument("--forces-list", default="report,fitted", help="the forces compared by physics_seeds, mc_forces")
    ap.add_argument("--cases", default="", help="physics_seeds: only these case labels (comma-separated)")
    ap.add_argument("--adaptive-params", default="{}", help="JSON params added to every adaptive-kf of the run")
    ap.add_argument("--cost-record", default="one-system", choices=("one-system", "two-system"),
                    help="the cost section's record: model-consistent one-system (45°, 0.72 rad/s) or the first "
                         "two-system sea of the swell section")
    args = ap.parse_args()
    ADAPTIVE_PARAMS.update(json.loads(args.adaptive_params))
    out = {}
    for name in args.only.split(","):
        SECTIONS[name](args, out)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
