"""Real-time factor of the S-175 Cummins truth at dt = 0.01 s, beside bare mj_step, same run.

    .venv/bin/python bench/bench_cummins.py [--duration 300] [--dt 0.01]

Same process, same compiled S-175 hull model: bare ``mj_step`` (no forcing) and the Cummins
loop (``CumminsTruth.run``: restoring, viscous and memory forces, exact added-mass coupling,
exact ZOH radiation states) on precomputed excitation of the seed's sea (JONSWAP Hs = 5 m,
ωp = 0.56 rad/s, beam seas, cos-spreading exponent 4).  Excitation synthesis is timed
separately.  RTF = sea time / wall time, one core.
"""

from __future__ import annotations

import argparse
import time
import timeit
from functools import partial

import mujoco
import numpy as np

from shipcast.paths import model_file
from shipcast.sea.spectra import jonswap
from shipcast.truth.cummins import CumminsModel, CumminsTruth, irregular_wave_forces
from shipcast.vessel import load_mss_mat


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="sea time, s")
    ap.add_argument("--dt", type=float, default=0.01, help="physics step, s")
    args = ap.parse_args(argv)
    db = load_mss_mat(model_file("s175", "s175.mat"))
    t0 = time.perf_counter()
    model = CumminsModel.from_database(db)
    t_build = time.perf_counter() - t0
    truth = CumminsTruth(model, dt=args.dt)
    n = int(round(args.duration / args.dt))
    t = np.arange(n) * args.dt
    t0 = time.perf_counter()
    tau, _ = irregular_wave_forces(db, spectrum=partial(jonswap, hs=5.0, wp=0.56), omega=np.linspace(0.25, 1.6, 100),
                                   mean_heading=np.pi / 2, spreading_exponent=4, n_headings=9, t=t,
                                   rng=np.random.default_rng(1))
    t_exc = time.perf_counter() - t0

    m = truth.mj_model
    d = mujoco.MjData(m)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    t_bare = time.perf_counter() - t0

    truth.reset()
    t0 = time.perf_counter()
    _, eta, _ = truth.run(tau)
    t_loop = time.perf_counter() - t0

    print(f"S-175 Cummins truth, dt = {args.dt} s, {args.duration:.0f} s sea time, {model.radiation.n_states} "
          f"radiation states, mujoco {mujoco.__version__}")
    print(f"  model build (K(t), A-inf, state-space fits): {t_build:.2f} s (once per vessel)")
    print(f"  excitation synthesis (100 freqs x 9 headings): {t_exc:.2f} s  (RTF {args.duration / t_exc:.0f})")
    print(f"  bare mj_step:        RTF {args.duration / t_bare:9.0f}   ({t_bare / n * 1e6:6.1f} us/step)")
    print(f"  Cummins truth loop:  RTF {args.duration / t_loop:9.0f}   ({t_loop / n * 1e6:6.1f} us/step)")
    print(f"  ratio loop / bare mj_step: {t_loop / t_bare:.1f}x slower")
    print(f"  max |roll| {np.degrees(np.abs(eta[:, 3]).max()):.2f} deg, max |heave| {np.abs(eta[:, 2]).max():.2f} m")
    c = truth.coupling
    mujoco.mj_forward(m, truth.mj_data)
    x = np.zeros(model.radiation.n_states)
    v = np.zeros(6)
    items = {
        "mj_step1": lambda: mujoco.mj_step1(m, truth.mj_data),
        "mj_step2": lambda: mujoco.mj_step2(m, truth.mj_data),
        "coupling.apply (6x6 solve + wrench)": lambda: c.apply(v),
        "state read (_state)": truth._state,
        f"radiation ZOH update ({x.size} states)": lambda: truth.Phi @ x + truth.Gam @ v,
    }
    k = 20000
    print("  per call:")
    for name, f in items.items():
        print(f"    {name:<40s} {timeit.timeit(f, number=k) / k * 1e6:7.2f} us")


if __name__ == "__main__":
    main()
