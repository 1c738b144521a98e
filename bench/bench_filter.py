"""Per-step time of shipcast's discrete Kalman filter against filterpy's ``KalmanFilter``, same data.

For each motion group (the report's heave-pitch and sway-roll-yaw filters at their chapter-4 design
points, dt = 0.1 s) one record is simulated from the model itself (seeded), then filtered by

* time-varying (covariance propagated every step):
    shipcast ``run_filter(mode="time-varying")`` (pure kf_predict / kf_update, Joseph form)
    vs filterpy ``KalmanFilter.predict()`` + ``update(z)`` in a Python loop;
* steady-state gain:
    shipcast ``run_filter(mode="steady")`` (vectorised block recurrence, no Python loop per step)
    vs filterpy ``predict_steadystate()`` + ``update_steadystate(z)`` with the DARE gain.
    The shipcast per-step loop (``vectorised=False``) is shown too.

Times are the best of ``--repeat`` interleaved runs (µs per step); the ratio filterpy / shipcast is measured in
the same run, so it does not depend on the machine's speed. Each pair is checked to agree
(max |Δx̂| relative to max |x̂|) before it is timed.

    .venv/bin/python bench/bench_filter.py [--steps 20000] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from filterpy.kalman import KalmanFilter

from shipcast.estimation import design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.report.tables import HP_MEASURED, HP_NOMINAL, SRY_MEASURED, SRY_NOMINAL
from shipcast.models import heave_pitch, sway_roll_yaw

DT = 0.1  # s


def _filterpy(design, P0, *, steady: bool) -> KalmanFilter:
    n, p = design.Phi.shape[0], design.H.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=p)
    kf.F, kf.Q, kf.H, kf.R = design.Phi.copy(), design.Qd.copy(), design.H.copy(), design.Rd.copy()
    kf.x = np.zeros((n, 1))
    kf.P = (design.P_prior if steady else P0).copy()
    if steady:
        kf.K = design.K.copy()
    return kf


def filterpy_time_varying(design, z):
    kf = _filterpy(design, design.X, steady=False)
    out = np.empty((len(z), design.Phi.shape[0]))
    for k, zk in enumerate(z):
        if k:
            kf.predict()
        kf.update(zk.reshape(-1, 1))
        out[k] = kf.x[:, 0]
    return out


def filterpy_steady(design, z):
    kf = _filterpy(design, None, steady=True)
    out = np.empty((len(z), design.Phi.shape[0]))
    for k, zk in enumerate(z):
        if k:
            kf.predict_steadystate()
        kf.update_steadystate(zk.reshape(-1, 1))
        out[k] = kf.x[:, 0]
    return out


def _best(fn, repeat: int) -> tuple[float, np.ndarray]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_group(name, model, measured, *, steps: int, repeat: int, seed: int) -> list[dict]:
    V = report_noise(name)
    design = design_discrete(model, measured=measured, V=V, dt=DT)
    rec = simulate_sampled(model, dt=DT, n_steps=steps, rng=np.random.default_rng(seed), measured=measured, V=V)
    z = rec.z
    pairs = [
        ("time-varying", lambda: run_filter(design, z, mode="time-varying").x, lambda: filterpy_time_varying(design, z)),
        ("steady (vectorised)", lambda: run_filter(design, z, mode="steady").x, lambda: filterpy_steady(design, z)),
        ("steady (per-step loop)", lambda: run_filter(design, z, mode="steady", vectorised=False).x,
         lambda: filterpy_steady(design, z)),
    ]
    rows = []
    for path, ours_fn, fp_fn in pairs:
        # interleaved, so that a burst of load on a shared machine hits both sides alike
        t_ours = t_fp = np.inf
        for _ in range(repeat):
            t, x_ours = _best(ours_fn, 1)
            t_ours = min(t_ours, t)
            t, x_fp = _best(fp_fn, 1)
            t_fp = min(t_fp, t)
        agree = float(np.max(np.abs(x_ours - x_fp)) / np.max(np.abs(x_fp)))
        rows.append(dict(group=name, n_states=model.n_states, n_meas=len(measured), path=path, steps=steps,
                         shipcast_us=1e6 * t_ours / steps, filterpy_us=1e6 * t_fp / steps,
                         speedup=t_fp / t_ours, max_rel_diff=agree))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000, help="samples per record (default 20000)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per path, best kept (default 3)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    args = ap.parse_args(argv)
    if args.steps < 2 or args.repeat < 1:
        ap.error(f"--steps must be >= 2 and --repeat >= 1, got {args.steps}, {args.repeat}")
    rows = []
    rows += bench_group("heave-pitch", heave_pitch(**HP_NOMINAL), HP_MEASURED, steps=args.steps, repeat=args.repeat,
                        seed=args.seed)
    rows += bench_group("sway-roll-yaw", sway_roll_yaw(**SRY_NOMINAL), SRY_MEASURED, steps=args.steps,
                        repeat=args.repeat, seed=args.seed + 1)
    if args.json:
        print(json.dumps({"dt_s": DT, "rows": rows}))
        return 0
    print(f"Kalman filter per-step time, dt = {DT} s, {args.steps} steps, best of {args.repeat} "
          "(filterpy / shipcast measured in the same run)")
    head = f"{'group':<14s} {'n':>3s} {'p':>2s}  {'path':<24s} {'shipcast us':>12s} {'filterpy us':>12s} " \
           f"{'filterpy/shipcast':>18s} {'max rel diff':>13s}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['group']:<14s} {r['n_states']:>3d} {r['n_meas']:>2d}  {r['path']:<24s} {r['shipcast_us']:>12.2f} "
              f"{r['filterpy_us']:>12.2f} {r['speedup']:>17.2f}x {r['max_rel_diff']:>13.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
