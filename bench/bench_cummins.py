"""Real-time factor of the S-175 Cummins truth at dt = 0.01 s, beside bare mj_step, same run.

    .venv/bin/python bench/bench_cummins.py [--duration 300] [--dt 0.01]

Same process, same compiled S-175 hull model: bare ``mj_step`` (no forcing), the plain
reference loop (``CumminsTruth._run_reference``: ``AddedMassCoupling.apply``, ``_state``, the
144x144 ZOH update) and the Cummins loop (``CumminsTruth.run``: the same restoring, viscous and
memory forces, exact added-mass coupling and exact ZOH radiation states, rearranged into one
product per step) on precomputed excitation of the seed's sea (JONSWAP Hs = 5 m,
ωp = 0.56 rad/s, beam seas, cos-spreading exponent 4).  Excitation synthesis is timed
separately.  RTF = sea time / wall time, one core.
"""

from __future__ import annotations

import argparse
import math
import time
import timeit
from functools import partial

import mujoco
import numpy as np

from shipcast.paths import model_file
from shipcast.sea.spectra import jonswap
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, irregular_wave_forces
from shipcast.hydro import load_mss_mat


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
    _, eta_ref, _ = truth._run_reference(tau)
    t_ref = time.perf_counter() - t0

    truth.reset()
    t0 = time.perf_counter()
    _, eta, _ = truth.run(tau)
    t_loop = time.perf_counter() - t0

    print(f"S-175 Cummins truth, dt = {args.dt} s, {args.duration:.0f} s sea time, {model.radiation.n_states} "
          f"radiation states, mujoco {mujoco.__version__}")
    print(f"  model build (K(t), A-inf, state-space fits): {t_build:.2f} s (once per vessel)")
    print(f"  excitation synthesis (100 freqs x 9 headings): {t_exc:.2f} s  (RTF {args.duration / t_exc:.0f})")
    print(f"  bare mj_step:        RTF {args.duration / t_bare:9.0f}   ({t_bare / n * 1e6:6.1f} us/step)")
    print(f"  reference loop:      RTF {args.duration / t_ref:9.0f}   ({t_ref / n * 1e6:6.1f} us/step)"
          f"   (_run_reference: coupling.apply, _state, 144x144 ZOH)")
    print(f"  Cummins truth loop:  RTF {args.duration / t_loop:9.0f}   ({t_loop / n * 1e6:6.1f} us/step)   (run)")
    print(f"  ratio loop / bare mj_step: {t_loop / t_bare:.1f}x slower (reference {t_ref / t_bare:.1f}x); "
          f"speed-up {t_ref / t_loop:.2f}x; max |run - reference| / max|eta| = "
          f"{np.abs(eta - eta_ref).max() / np.abs(eta_ref).max():.1e}")
    print(f"  max |roll| {np.degrees(np.abs(eta[:, 3]).max()):.2f} deg, max |heave| {np.abs(eta[:, 2]).max():.2f} m")
    d = truth.mj_data
    c = truth.coupling
    mujoco.mj_forward(m, d)
    W0, W1 = truth._fast_matrices()
    nx = model.radiation.n_states
    w = np.zeros(W1.shape[1])
    out = np.zeros(W1.shape[0])
    R, xpos, qvel, bias = d.xmat[truth.body], d.xpos[truth.body], d.qvel, d.qfrc_bias
    xfrc = d.xfrc_applied[truth.body]
    tk = [0.0] * 6

    def state_read():  # the loop's float-math read of eta, nu, P^T b into w
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
        x0, x1, x2 = xpos.tolist()
        v0, v1, v2, w0, w1, w2 = qvel.tolist()
        b0, b1, b2, b3, b4, b5 = bias.tolist()
        w[nx:] = (x0, -x1, -x2, math.atan2(r21, r22), -math.asin(max(-1.0, min(1.0, -r20))), math.atan2(-r10, r00),
                  r00 * v0 + r10 * v1 + r20 * v2, -(r01 * v0 + r11 * v1 + r21 * v2), -(r02 * v0 + r12 * v1 + r22 * v2),
                  w0, -w1, -w2, r00 * b0 + r10 * b1 + r20 * b2, r01 * b0 + r11 * b1 + r21 * b2,
                  r02 * b0 + r12 * b1 + r22 * b2, b3, b4, b5, *tk)

    def xfrc_write():  # Q = P f_b + b as the COM wrench in xfrc_applied (the S-175's COM is its origin)
        f0, f1, f2, f3, f4, f5 = out[nx:].tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
        b0, b1, b2, b3, b4, b5 = bias.tolist()
        q3, q4, q5 = f3 + b3, f4 + b4, f5 + b5
        xfrc[:] = (r00 * f0 + r01 * f1 + r02 * f2 + b0, r10 * f0 + r11 * f1 + r12 * f2 + b1,
                   r20 * f0 + r21 * f1 + r22 * f2 + b2, r00 * q3 + r01 * q4 + r02 * q5,
                   r10 * q3 + r11 * q4 + r12 * q5, r20 * q3 + r21 * q4 + r22 * q5)

    x = np.zeros(nx)
    v = np.zeros(6)
    items = {
        "mj_step1": lambda: mujoco.mj_step1(m, d),
        "mj_step2": lambda: mujoco.mj_step2(m, d),
        "state read (float math into w)": state_read,
        f"fused product W ({W1.shape[0]}x{W1.shape[1]}) @ w": lambda: np.dot(W1, w, out=out),
        "xfrc_applied wrench write (re-reads R, b)": xfrc_write,
    }
    replaced = {
        "coupling.apply (6x6 solve + wrench)": lambda: c.apply(v),
        "_state (numpy state read)": truth._state,
        f"radiation ZOH update ({nx} states)": lambda: truth.Phi @ x + truth.Gam @ v,
    }
    k = 20000
    print("  per call, pieces of run's step:")
    for name, f in items.items():
        print(f"    {name:<46s} {timeit.timeit(f, number=k) / k * 1e6:7.2f} us")
    print("  per call, pieces of the reference step that run no longer calls:")
    for name, f in replaced.items():
        print(f"    {name:<46s} {timeit.timeit(f, number=k) / k * 1e6:7.2f} us")
    xfrc[:] = 0.0


if __name__ == "__main__":
    main()
