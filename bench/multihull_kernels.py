"""Which per-step kernel moves the report-physics accelerations of the K-hull truth away from the single hull.

    python bench/multihull_kernels.py [--seconds 20]

The single hull's nonlinear step (``HullSimulator._loop_nonlinear``) written out once more with five
switches, each selecting the single loop's kernel or the K-hull loop's (``shipcast.truth.multihull``):

* ``euler``  : ``math.atan2``/``math.asin`` or numpy's ``arctan2``/``arcsin`` for the ZYX Euler angles;
* ``rhs``    : the right-hand side as L (6, 18) · w (18,) or as w (1, 18) · Lᵀ (18, 6);
* ``solve``  : scipy's LAPACK ``dgesv`` or numpy's batched ``linalg.solve`` on a (1, 6, 6) stack;
* ``Q``      : Q = M_RB a + b as a dense product with ``mj_fullM``'s matrix or MuJoCo's ``mj_mulM``;
* ``wrench`` : the single loop's float expression or the K-hull wrench (``_WrenchBuffers.write``, K = 1).

Each variant swaps one kernel and runs the DD-963 five-dof case of tests/test_truth_multihull.py (report
physics, seed 20) through the same forces; it prints the largest relative difference of each DOF's
acceleration from the all-single-kernels run, once with the held rows of the 6×6 system as unit rows e_h
(s = 1, the system before) and once as s·e_h (``AddedMassCoupling.held_scale``, the system now).  With
all five single kernels and s = held_scale the script checks that it gives ``HullSimulator.run``'s bits.
"""

from __future__ import annotations

import argparse
import math
import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from scipy.linalg.lapack import dgesv  # noqa: E402

from shipcast.models import SIX_DOF  # noqa: E402
from shipcast.truth import Physics, SeaConfig, TruthConfig  # noqa: E402
from shipcast.truth.dd963.excitation import build_excitation  # noqa: E402
from shipcast.truth.dd963.multihull import MultiHullSimulator, sparse_mass  # noqa: E402
from shipcast.truth.dd963.simulator import ROLL, HullSimulator  # noqa: E402

SINGLE = {"euler": "math", "rhs": "L.w", "solve": "dgesv", "Q": "dense", "wrench": "float"}
K_HULL = {"euler": "numpy", "rhs": "w.LT", "solve": "numpy", "Q": "mj_mulM", "wrench": "K-hull"}


def run(sim: HullSimulator, multi: MultiHullSimulator, forces: np.ndarray, xi0, v0, kernels: dict[str, str],
        s: float) -> np.ndarray:
    """The accelerations (n, 6) of the nonlinear single-hull step with ``kernels`` and held rows s·e_h, stepped
    on the one-hull K-hull model ``multi`` (the same body as the single hull's)."""
    m, d = multi.model, multi.data
    multi._reset(np.zeros((1, 6)) if xi0 is None else xi0[None], np.zeros((1, 6)) if v0 is None else v0[None])
    f, h = sim.free, sim.held
    L = np.zeros((6, 18))
    L[:, :12] = -np.hstack([sim.C6, sim.B6])
    L[f, 12 + f] = -1.0
    L[h, :] = 0.0
    L[h, :12] = s * sim.K_hold[h]
    LT = np.ascontiguousarray(L.T)
    A = sim.coupling.A
    Fr = np.array(forces, dtype=float)
    Fr[:, h] = 0.0
    c0, c1, c2 = multi.c
    wb = multi._wrench_buffers()
    R = d.xmat[1]
    w = np.zeros(18)
    M = np.zeros((6, 6))
    Q = np.zeros(6)
    n = Fr.shape[0]
    acc = np.empty((n, 6))
    midx = multi._midx[0]
    try:
        for k in range(n):
            mujoco.mj_step1(m, d)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
            w[0:3] = d.qpos[0:3]
            if kernels["euler"] == "math":
                s20 = r20 if -1.0 <= r20 <= 1.0 else (1.0 if r20 > 1.0 else -1.0)
                w[3:6] = (math.atan2(r21, r22), -math.asin(s20), math.atan2(r10, r00))
            else:
                RT = R.reshape(9, 1)
                w[3:6] = (np.arctan2(RT[7], RT[8])[0], -np.arcsin(np.clip(RT[6], -1.0, 1.0))[0],
                          np.arctan2(RT[3], RT[0])[0])
            w[6:12] = d.qvel
            w[12:18] = d.qfrc_bias
            rhs = L @ w if kernels["rhs"] == "L.w" else (w[None, :] @ LT)[0]
            rhs = rhs + Fr[k]
            p = d.qvel[3]
            rhs[ROLL] -= sim.bq * p * abs(p)
            M[:] = np.take(sparse_mass(d), midx)  # = mj_fullM's matrix (tests/test_truth_multihull.py)
            S = M + A
            S[h, :] = 0.0
            S[h, h] = s
            if kernels["solve"] == "dgesv":
                x = dgesv(S, rhs)[2]
            else:
                x = np.linalg.solve(S[None], rhs[None, :, None])[0, :, 0]
            if kernels["Q"] == "dense":
                Q[:] = M @ x
            else:
                mujoco.mj_mulM(m, d, Q, np.ascontiguousarray(x))
            Q += d.qfrc_bias
            if kernels["wrench"] == "float":
                q0, q1, q2, q3, q4, q5 = Q.tolist()
                rx, ry, rz = r00 * c0 + r02 * c2, r10 * c0 + r12 * c2, r20 * c0 + r22 * c2
                d.xfrc_applied[1] = (q0, q1, q2, r00 * q3 + r01 * q4 + r02 * q5 - ry * q2 + rz * q1,
                                     r10 * q3 + r11 * q4 + r12 * q5 - rz * q0 + rx * q2,
                                     r20 * q3 + r21 * q4 + r22 * q5 - rx * q1 + ry * q0)
            else:
                wb.write(Q[None, :])
            mujoco.mj_step2(m, d)
            acc[k] = d.qacc
    finally:
        d.xfrc_applied[:] = 0.0
    return acc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="sea time, s")
    a = ap.parse_args()
    cfg = TruthConfig(group="five-dof", fidelity="report-physics", speed=3.0, heading=0.5,
                      sea=SeaConfig(hs=2.0, wm=0.8), duration=a.seconds, dt=0.01, physics=Physics(), sensors=None)
    exc = build_excitation(cfg, np.random.default_rng(20).spawn(2)[0])
    sim = HullSimulator(group=cfg.group, speed=cfg.speed, heading=cfg.heading, dt=cfg.dt, physics=cfg.physics)
    multi = MultiHullSimulator([sim])
    dofs = [SIX_DOF.index(x) for x in cfg.dofs]
    ref_now = run(sim, multi, exc.forces, exc.xi0, exc.v0, SINGLE, sim.coupling.held_scale)
    same = np.array_equal(ref_now, sim.run(exc.forces, xi0=exc.xi0, v0=exc.v0).acc)
    print(f"five-dof report physics, {a.seconds:g} s; all single kernels, held rows s·e_h: "
          f"HullSimulator.run's bits: {same}")
    print("max |acc - all-single-kernels acc| / max |acc| per DOF (" + ", ".join(cfg.dofs) + ")")
    s_now = sim.coupling.held_scale
    for label, s in (("held rows e_h (s = 1, before)", 1.0),
                     (f"held rows s·e_h (s = 2^{math.log2(s_now):.0f}, now)", s_now)):
        ref = ref_now if s != 1.0 else run(sim, multi, exc.forces, exc.xi0, exc.v0, SINGLE, s)
        print(label)
        variants = [(f"{key} = {K_HULL[key]}", {**SINGLE, key: K_HULL[key]}) for key in SINGLE]
        variants.append(("all five K-hull kernels", K_HULL))
        for name, kernels in variants:
            acc = run(sim, multi, exc.forces, exc.xi0, exc.v0, kernels, s)
            err = np.abs(acc - ref)[:, dofs].max(axis=0) / np.abs(ref)[:, dofs].max(axis=0)
            print(f"  {name:28s} " + "  ".join(f"{e:.1e}" for e in err))


if __name__ == "__main__":
    main()
