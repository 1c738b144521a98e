"""K hulls in one MuJoCo model: independent free bodies stepped together, forces for all K in numpy.

Why
---
Stepping one small body costs MuJoCo a fixed overhead per ``mj_step`` that dwarfs its arithmetic, and
the single-hull loop (:class:`shipcast.truth.simulator.HullSimulator`) pays a dozen numpy calls a step
on 6-vectors.  Put K hulls in one ``MjModel`` and both costs are shared: one ``mj_step1``/``mj_step2``
for all K, and one numpy call per operation on (K, 6) arrays.  The hulls do not interact: no geoms
collide (contacts are disabled, as for one hull), each has its own free joint, and each is forced
through its own row of ``xfrc_applied``.

What each hull integrates is exactly the single-hull truth (the same equations, the same coefficient
matrices from :class:`HullSimulator`, the same excitation from :func:`shipcast.truth.excitation.
build_excitation` with the same split of the seed, the same sensors): per hull

linear (model-consistent)
    a = K z + (M+A)⁻¹F (+ k_q p|p|), z = [Σq, q]; Q = M_RB(q) a + b; the centre-of-mass wrench of Q;
nonlinear (report physics)
    (M_RB(q) + A) a = F − [C B] z − b (held rows s·a_h = s·K_hold z), solved for all K at once
    (``numpy.linalg.solve`` on the (K, 6, 6) stack: LAPACK dgesv per hull, as the single loop).

Per step, for all K at once: the linear path forms Q = M_RB(q) a + b with ``mujoco.mj_mulM`` (MuJoCo's
sparse product over every hull, one C call); the nonlinear path needs M_RB(q) itself for the solve and
gathers every hull's 6×6 block in one ``numpy.take`` from MuJoCo's sparse inertia (each free body's
block is dense in it; the gather index is found once by running ``mj_fullM`` on an index-valued copy, so
it follows MuJoCo's layout whatever it is).  The centre-of-mass wrench f = Q_lin, t = R Q_rot − (R c) ×
Q_lin is linear in 36 products of R and Q, summed by one product with fixed coefficients (``_wrench_buffers``).

Equality (tests/test_truth_multihull.py): each hull's record equals :func:`shipcast.truth.simulate` of its
config and seed to round-off, not to the bit: a few products are summed in other orders than the single
loop's (the right-hand side as one (K, ·) product, ``mj_mulM``, the rearranged wrench; numpy's arctan2 and
arcsin against libm's).  The nonlinear solve uses the same system as the single loop, held rows s·e_h
included (``HullSimulator.nonlinear_rows``, :mod:`shipcast.truth.coupling`), so those ulps stay ulps.
Measured: ≤ 2e-14 relative on every signal in both fidelities, accelerations included.

Per hull, every physics step is recorded by default; ``record_stride`` keeps every n-th step only
(memory: 25 doubles per hull-step, 2.3 GB for 64 hulls × 1800 s at 0.01 s unstrided).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from ...models import rigid_body_mass_matrix
from ...units import check_number
from ..config import TruthConfig
from .excitation import build_excitation
from ..hull import rigid_body_parameters
from ..record import TruthRecord
from .simulator import ROLL, HullSimulator, RawRun, _record

__all__ = ["MultiHullError", "build_multihull_model", "sparse_mass", "MultiHullSimulator", "simulate_many", "hull_body_name"]

LOG = logging.getLogger(__name__)


def _hull_views(d, K: int):
    """Per-hull views of MuJoCo's data of K free hulls (bodies 1 … K): qpos (K, 7), qvel, qacc and
    qfrc_bias (K, 6), and the rotation matrices xmat (K, 9); views, so they follow every mj_step."""
    return (d.qpos.reshape(K, 7), d.qvel.reshape(K, 6), d.qacc.reshape(K, 6), d.qfrc_bias.reshape(K, 6),
            d.xmat[1:K + 1])


class MultiHullError(ValueError):
    """Configurations that cannot share one K-hull model (different step, duration or physics)."""


_D = mujoco.mjtDisableBit
#: the pipeline stages the hulls have nothing for (no joint springs or dampers, actuators, sensors or
#: constraints, so Euler's implicit damping has nothing to do): MuJoCo skips them instead of computing
#: zeros, which saves ~2 µs of the ~31 µs forced step at K = 64 and changes no bit of the result
#: (tests/test_truth_multihull.py::test_unused_stages_change_no_bit)
UNUSED_STAGES = int(_D.mjDSBL_SPRING | _D.mjDSBL_DAMPER | _D.mjDSBL_ACTUATION | _D.mjDSBL_SENSOR
                    | _D.mjDSBL_CONSTRAINT | _D.mjDSBL_WARMSTART | _D.mjDSBL_EULERDAMP)


#: physics steps per block of the linear loop's precomputed accelerations aF (64 hulls: 200 kB a block)
FORCE_BLOCK = 64


def hull_body_name(i: int) -> str:
    return f"hull{i}"


def build_multihull_model(*, k: int, dt: float = 0.01) -> mujoco.MjModel:
    """An ``MjModel`` of ``k`` DD-963 hull bodies (free joints, the single hull's mass properties), no geoms.

    Options as the single hull (:func:`shipcast.truth.hull.build_hull_spec`): gravity 0, Euler integrator,
    contacts disabled, and the stages of :data:`UNUSED_STAGES` skipped; ``dt`` the physics step, s.  The
    bodies carry no geoms (the visual hull is for rendering, and :func:`shipcast.truth.build_hull_model`
    renders any one hull's ``qpos``).
    """
    k = check_number(k, name="k (the number of hulls)", kind="int", lo=1, error=MultiHullError)
    m, c, Ig = rigid_body_parameters(rigid_body_mass_matrix())
    spec = mujoco.MjSpec()
    spec.modelname = f"shipcast_hulls_{k}"
    spec.option.timestep = float(dt)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | UNUSED_STAGES
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    for i in range(k):
        body = spec.worldbody.add_body()
        body.name = hull_body_name(i)
        body.pos = [0.0, 0.0, 0.0]
        body.explicitinertial = True
        body.mass = m
        body.ipos = c.tolist()
        body.fullinertia = [Ig[0, 0], Ig[1, 1], Ig[2, 2], Ig[0, 1], Ig[0, 2], Ig[1, 2]]
        body.add_freejoint().name = f"{hull_body_name(i)}_free"
    return spec.compile()


def sparse_mass(data: mujoco.MjData) -> np.ndarray:
    """The sparse joint-space inertia that ``mj_fullM`` reads: ``MjData.M`` (MuJoCo ≥ 3.3's CSR layout) or
    ``MjData.qM`` (older MuJoCo)."""
    return data.M if hasattr(data, "M") else data.qM


def _mass_gather_index(model: mujoco.MjModel, data: mujoco.MjData, k: int) -> np.ndarray:
    """Flat indices (k, 6, 6) into :func:`sparse_mass` of each hull's 6×6 block of the joint-space mass matrix."""
    sparse = sparse_mass(data)
    saved = sparse.copy()
    sparse[:] = np.arange(sparse.size, dtype=float)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    sparse[:] = saved
    idx = np.empty((k, 6, 6), dtype=np.intp)
    for i in range(k):
        blk = dense[6 * i:6 * i + 6, 6 * i:6 * i + 6]
        idx[i] = np.rint(blk).astype(np.intp)
    off = dense.copy()
    for i in range(k):
        off[6 * i:6 * i + 6, 6 * i:6 * i + 6] = 0.0
    if np.any(off != 0.0):  # pragma: no cover - the bodies are independent trees
        raise MultiHullError("the hulls' mass matrix has off-diagonal blocks: the bodies are not independent")
    return idx


@dataclass(frozen=True)
class _WrenchBuffers:
    """Work arrays of the K hulls' wrench (``MultiHullSimulator._wrench_buffers``), component-major (·, K).

    ``R`` (K, 9) MuJoCo's xmat rows of the hulls, ``RT`` (9, K) their copy, row 3i + j = R_ij; ``QT`` (6, K)
    Qᵀ, whose rows 3-5 (``t``) receive the torques; ``P`` (36, K) the products, ``P_lin`` (9, 3, K) =
    R_aj q_b and ``P_rot`` (3, 3, K) = R_aj q_{3+j} views of it, ``RT_lin``/``QT_lin``/``RT3``/``QT_rot``
    the broadcast views that make them; ``T`` (3, 36) the coefficients; ``xfrc`` (K, 6) the hulls' rows.
    """

    R: np.ndarray
    RT: np.ndarray
    QT: np.ndarray
    P: np.ndarray
    T: np.ndarray
    xfrc: np.ndarray
    RT_lin: np.ndarray
    QT_lin: np.ndarray
    P_lin: np.ndarray
    RT3: np.ndarray
    QT_rot: np.ndarray
    P_rot: np.ndarray
    t: np.ndarray

    def write(self, Q: np.ndarray, *, copy_R: bool = True) -> None:
        """xfrc_applied of every hull from Q (K, 6) (M_RB a + b); ``copy_R=False`` when ``RT`` is already this
        step's R.  The loops inline these lines."""
        if copy_R:
            self.RT[:] = self.R.T
        self.QT[:] = Q.T
        np.multiply(self.RT_lin, self.QT_lin, self.P_lin)
        np.multiply(self.RT3, self.QT_rot, self.P_rot)
        np.dot(self.T, self.P, self.t)  # Q_rot is no longer needed: t takes its rows
        self.xfrc[:] = self.QT.T


class MultiHullSimulator:
    """K hulls, each with the matrices of its own :class:`HullSimulator` (group, speed, heading), stepped together.

    Parameters
    ----------
    hulls : sequence of HullSimulator
        One per hull (they supply the linear gains or the nonlinear system; their own MuJoCo data is not
        stepped).  All must have the same ``dt`` and physics treatment.
    """

    def __init__(self, hulls: Sequence[HullSimulator]):
        hulls = list(hulls)
        if not hulls:
            raise MultiHullError("need at least one hull")
        dt, nl = hulls[0].dt, hulls[0].physics.nonlinear_rigid_body
        for h in hulls:
            if h.dt != dt or h.physics.nonlinear_rigid_body != nl:
                raise MultiHullError(f"every hull needs the same dt and rigid-body treatment; got dt {h.dt} s / "
                                     f"nonlinear {h.physics.nonlinear_rigid_body} against {dt} s / {nl}")
        self.hulls = hulls
        self.k = len(hulls)
        self.dt = dt
        self.nonlinear = nl
        self.model = build_multihull_model(k=self.k, dt=dt)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self._midx = _mass_gather_index(self.model, self.data, self.k)
        c = hulls[0].coupling._c
        if not np.allclose(self.model.body_ipos[1:], c, rtol=0, atol=0):
            raise MultiHullError("the K-hull model's centre of mass differs from the single hull's")  # pragma: no cover
        self.c = tuple(float(v) for v in c)

    # ------------------------------------------------------------------ state
    def _reset(self, xi0: np.ndarray, v0: np.ndarray) -> None:
        """Every hull's initial pose and velocity as :meth:`HullSimulator.reset` sets them."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        qpos = d.qpos.reshape(self.k, 7)
        qvel = d.qvel.reshape(self.k, 6)
        for i, h in enumerate(self.hulls):
            h.reset(xi0[i], v0[i])  # the single hull's own conversion of ξ0 to a quaternion
            qpos[i] = h.data.qpos
            qvel[i] = h.data.qvel

    def run(self, forces: np.ndarray, *, xi0: np.ndarray | None = None, v0: np.ndarray | None = None,
            record_stride: int = 1) -> list[RawRun]:
        """Step all hulls through ``forces`` (K, n, 6) N / N·m; returns one :class:`RawRun` per hull.

        ``xi0``, ``v0`` (K, 6) initial positions and velocities (None = rest); ``record_stride``: keep every
        n-th step (1 = all, as the single hull).
        """
        F = np.asarray(forces, dtype=float)
        K = self.k
        if F.ndim != 3 or F.shape[0] != K or F.shape[2] != 6 or not np.all(np.isfinite(F)):
            raise MultiHullError(f"forces must be a finite (K={K}, n, 6) array, got shape {F.shape}")
        record_stride = check_number(record_stride, name="record_stride", kind="int", lo=1, error=MultiHullError)
        xi0 = np.zeros((K, 6)) if xi0 is None else np.array(xi0, dtype=float).reshape(K, 6)
        v0 = np.zeros((K, 6)) if v0 is None else np.array(v0, dtype=float).reshape(K, 6)
        self._reset(xi0, v0)
        n = F.shape[1]
        nrec = -(-n // record_stride)
        Z = np.empty((nrec, K, 12))
        ACC = np.empty((nrec, K, 6))
        QP = np.empty((nrec, K, 7))
        if self.nonlinear:
            self._loop_nonlinear(F, Z, ACC, QP, record_stride)
        else:
            self._loop_linear(F, xi0, Z, ACC, QP, record_stride)
        return [RawRun(xi=Z[:, i, :6].copy(), vel=Z[:, i, 6:].copy(), acc=ACC[:, i].copy(), qpos=QP[:, i].copy())
                for i in range(K)]

    # ------------------------------------------------------------------ the wrench
    def _wrench_buffers(self) -> "_WrenchBuffers":
        """Buffers and coefficients of every hull's xfrc row [f, t]: f = Q_lin, t = R Q_rot − (R c) × Q_lin.

        t is linear in the 36 products R_aj q_b (a, j, b = 0..2) and R_aj q_{3+j}: both sets come from one
        broadcast multiply each on component-major rows of K, and one (3, 36) × (36, K) product with fixed
        coefficients (1 for R Q_rot; −ε_iab c_j for −(R c) × Q_lin) sums them; t lands in the rotation
        rows of Qᵀ, so one transposed assignment writes [f, t] for every hull.  With R copied component-
        major, six numpy calls at any K (:meth:`_WrenchBuffers.write`; the loops inline them, a Python call
        costing ~0.2 µs a step): numpy's cost here is per call (~0.5-1 µs at K = 64), not per flop, so the
        fewest calls win (bench/bench_multihull.py --breakdown; notes/scaling.md).  Round-off differs from the
        single loop's float expression (≤ 1e-15 relative per step).
        """
        K = self.k
        c = self.c
        eps = np.zeros((3, 3, 3))  # Levi-Civita: (r × q)_i = Σ ε_iab r_a q_b
        eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1.0
        eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1.0
        # coefficients of t_i on the products: column 9a + 3j + b ↔ R_aj q_b, column 27 + 3a + j ↔ R_aj q_{3+j}
        T = np.zeros((3, 36))
        for i in range(3):
            for a in range(3):
                for j in range(3):
                    # −(R c) × Q_lin, with r_a = Σ_j R_aj c_j
                    T[i, 9 * a + 3 * j:9 * a + 3 * j + 3] -= eps[i, a, :] * c[j]
            T[i, 27 + 3 * i:27 + 3 * i + 3] = 1.0  # (R Q_rot)_i
        RT = np.zeros((9, K))
        QT = np.zeros((6, K))
        P = np.zeros((36, K))
        return _WrenchBuffers(R=self.data.xmat[1:K + 1], RT=RT, QT=QT, P=P, T=T, xfrc=self.data.xfrc_applied[1:K + 1],
                              RT_lin=RT[:, None, :], QT_lin=QT[None, 0:3, :], P_lin=P[0:27].reshape(9, 3, K),
                              RT3=RT.reshape(3, 3, K), QT_rot=QT[None, 3:6, :], P_rot=P[27:36].reshape(3, 3, K),
                              t=QT[3:6])

    # ------------------------------------------------------------------ loops
    def _loop_linear(self, F, xi0, Z, ACC, QP, stride) -> None:
        """All K single-hull linear loops in one (see HullSimulator._loop_linear for the per-hull algebra).

        Per step: a = K z + aF_k as two (K, 6) @ (6, 6) products when every hull has the same gains (the
        seeds of one case), else one stacked (K, 6, 12) product; Q = M_RB(q) a + b by ``mj_mulM`` (MuJoCo's
        sparse product over all hulls: one C call instead of gathering K blocks and a stacked product); the
        wrench of every hull in six numpy calls (``_wrench_buffers``, inlined).  aF = (M+A)⁻¹F + K_pos ξ0/dt
        is formed per block of :data:`FORCE_BLOCK` steps (one stacked product, step-major), so it is computed
        while it is in cache and never held for the whole run (37 MB for 64 hulls × 120 s).
        """
        m, d, dt, K = self.model, self.data, self.dt, self.k
        n = F.shape[1]
        Kg = np.empty((K, 6, 12))
        MinvT = np.empty((K, 6, 6))
        kq = np.empty((K, 6))
        off = np.empty((K, 6))
        for i, h in enumerate(self.hulls):
            Ki, Mi, kqi = h.linear_gains()
            Ki = Ki.copy()
            Ki[:, 0:6] *= dt
            Kg[i], MinvT[i], kq[i] = Ki, Mi.T, kqi
            off[i] = Ki[:, 0:6] @ (xi0[i] / dt)  # the ξ0 part of K_pos (ξ0 + dt Σq), folded into aF
        shared = bool(np.all(Kg == Kg[0]))
        KsT = np.ascontiguousarray(Kg[0][:, 0:6].T)
        KvT = np.ascontiguousarray(Kg[0][:, 6:12].T)
        quad = bool(np.any(kq != 0.0))
        B = stride * -(-FORCE_BLOCK // stride)  # steps per force block: whole kept rows
        aFh = np.empty((K, B, 6))  # one block of aF, hull-major as the product gives it
        aF = np.empty((B, K, 6))  # the same, step-major: a step reads one contiguous (K, 6) row
        # z = [Σq, q] per hull, as two contiguous (K, 6) blocks: Σq in zs, and q is MuJoCo's own qvel (a
        # contiguous (K, 6) view); numpy on strided (K, 6) views of a (K, 12) array costs several µs a call
        # at K = 64.  The stacked product of unshared gains needs them side by side in z.
        zs = np.zeros((K, 6))
        z = np.zeros((K, 12))
        qpos, qvel, qacc, bias, R = _hull_views(d, K)
        a3 = np.empty((K, 6, 1))
        a = a3[:, :, 0]
        a_flat = a.reshape(-1)
        av = np.empty((K, 6))
        Q = np.empty((K, 6))
        Q_flat = Q.reshape(-1)
        z3 = z[:, :, None]
        # positional out= arguments: numpy parses them faster than keywords (~0.1 µs a call)
        dot, matmul, add, mul, mulM = np.dot, np.matmul, np.add, np.multiply, mujoco.mj_mulM
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        wb = self._wrench_buffers()
        RT, QT, P, T, t, xfrc = wb.RT, wb.QT, wb.P, wb.T, wb.t, wb.xfrc
        RT_lin, QT_lin, P_lin, RT3, QT_rot, P_rot = wb.RT_lin, wb.QT_lin, wb.P_lin, wb.RT3, wb.QT_rot, wb.P_rot
        S = np.empty((Z.shape[0], K, 6))  # Σq at the kept steps (positions: ξ0 + dt Σq)
        pr = np.empty(K)
        j = 0
        try:
            for b0 in range(0, n, B):
                nb = min(B, n - b0)
                matmul(F[:, b0:b0 + nb], MinvT, aFh[:, :nb])
                add(aFh[:, :nb].transpose(1, 0, 2), off, aF[:nb])
                # one pass per kept row: the row, then its `stride` steps (ACC keeps the first one's qacc)
                for r0 in range(0, nb, stride):
                    S[j] = zs
                    Z[j, :, 6:12] = qvel
                    QP[j] = qpos
                    for k in range(r0, min(r0 + stride, nb)):
                        step1(m, d)
                        if shared:
                            dot(zs, KsT, a)
                            dot(qvel, KvT, av)
                            add(a, av, a)
                        else:
                            z[:, 0:6] = zs
                            z[:, 6:12] = qvel
                            matmul(Kg, z3, a3)
                        add(a, aF[k], a)
                        if quad:
                            p = qvel[:, 3]
                            mul(p, np.abs(p), pr)
                            a += kq * pr[:, None]
                        mulM(m, d, Q_flat, a_flat)  # Q = M_RB(q) a + b: MuJoCo's qacc = M_RB⁻¹(Q − b) = a
                        add(Q, bias, Q)
                        RT[:] = R.T  # the wrench (_WrenchBuffers.write, inlined)
                        QT[:] = Q.T
                        mul(RT_lin, QT_lin, P_lin)
                        mul(RT3, QT_rot, P_rot)
                        dot(T, P, t)
                        xfrc[:] = QT.T
                        step2(m, d)
                        if k == r0:
                            ACC[j] = qacc
                        add(zs, qvel, zs)
                    j += 1
        finally:
            d.xfrc_applied[:] = 0.0
        Z[:, :, 0:3] = QP[:, :, 0:3]
        Z[:, :, 3:6] = S[:, :, 3:6] * dt + xi0[None, :, 3:]
        LOG.debug("K-hull linear run: %d hulls x %d steps (shared gains: %s)", K, n, shared)

    def _loop_nonlinear(self, F, Z, ACC, QP, stride) -> None:
        """All K single-hull nonlinear loops in one (HullSimulator._loop_nonlinear per hull).

        The batched ``numpy.linalg.solve`` of the K 6×6 systems is the largest single cost of this loop (about
        a third of a step at K = 64: the gufunc's per-matrix LAPACK call; notes/scaling.md); it is kept, rather
        than a hand-written elimination, for LAPACK's pivoting, which with the held rows s·e_h pivots among
        the free rows only and gives scipy's ``dgesv`` bits on these systems (bench/multihull_kernels.py).
        """
        m, d, K = self.model, self.data, self.k
        n = F.shape[1]
        L = np.zeros((K, 6, 18))
        A = np.empty((K, 6, 6))
        held_mask = np.zeros((K, 6), dtype=bool)
        bq = np.zeros(K)
        held_S = np.zeros((K, 6, 6))  # the held rows' s·e_h (HullSimulator.nonlinear_rows, the coupling's doc)
        for i, h in enumerate(self.hulls):
            hd = h.held
            L[i] = h.nonlinear_rows()
            A[i] = h.coupling.A
            held_mask[i, hd] = True
            held_S[i, hd, hd] = h.coupling.held_scale
            bq[i] = h.bq
        # the forces step-major with the held columns zeroed, one block of FORCE_BLOCK steps at a time (a copy of
        # the whole run would be 37 MB for 64 hulls × 120 s)
        B = FORCE_BLOCK
        Fb = np.empty((B, K, 6))
        held_b = np.broadcast_to(held_mask, (B, K, 6))
        shared = bool(np.all(L == L[0]))
        LT = np.ascontiguousarray(L[0].T)
        hrow = np.broadcast_to(held_mask[:, :, None], (K, 6, 6))
        quad = bool(np.any(bq != 0.0))
        w = np.zeros((K, 18))
        wp, we, wv, wb, z = w[:, 0:3], w[:, 3:6], w[:, 6:12], w[:, 12:18], w[:, 0:12]
        qpos, qvel, qacc, bias, R = _hull_views(d, K)
        rhs3 = np.empty((K, 6, 1))
        rhs = rhs3[:, :, 0]
        S = np.empty((K, 6, 6))
        Mb = np.empty((K, 6, 6))
        Q = np.empty((K, 6))
        midx, qM = self._midx, sparse_mass(d)
        w3 = w[:, :, None]
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        wbuf = self._wrench_buffers()
        RT, wrench = wbuf.RT, wbuf.write  # RT: R component-major, contiguous rows of K (the wrench reads it too)
        solve, matmul, take, dot, mulM = np.linalg.solve, np.matmul, np.take, np.dot, mujoco.mj_mulM
        arctan2, arcsin, clip = np.arctan2, np.arcsin, np.clip
        eT = np.empty((3, K))
        Q_flat = Q.reshape(-1)
        tq = np.empty(K)
        ta = np.empty(K)
        try:
            for k in range(n):
                kb = k % B
                if kb == 0:
                    nb = min(B, n - k)
                    Fb[:nb] = F[:, k:k + nb].transpose(1, 0, 2)
                    np.copyto(Fb[:nb], 0.0, where=held_b[:nb])
                step1(m, d)
                wp[:] = qpos[:, 0:3]
                RT[:] = R.T
                clip(RT[6], -1.0, 1.0, out=eT[1])
                arcsin(eT[1], out=eT[1])
                np.negative(eT[1], out=eT[1])
                arctan2(RT[7], RT[8], out=eT[0])
                arctan2(RT[3], RT[0], out=eT[2])
                we[:] = eT.T  # ZYX Euler angles (roll, pitch, yaw)
                wv[:] = qvel
                wb[:] = bias
                if k % stride == 0:
                    Z[k // stride] = z
                    QP[k // stride] = qpos
                if shared:
                    dot(w, LT, out=rhs)
                else:
                    matmul(L, w3, out=rhs3)
                rhs += Fb[kb]
                if quad:  # (b_q p)|p| in the single loop's order, on preallocated rows
                    p = qvel[:, 3]
                    np.multiply(bq, p, out=tq)
                    np.abs(p, out=ta)
                    np.multiply(tq, ta, out=tq)
                    np.subtract(rhs[:, ROLL], tq, out=rhs[:, ROLL])
                take(qM, midx, out=Mb)
                np.add(Mb, A, out=S)
                np.copyto(S, held_S, where=hrow)
                mulM(m, d, Q_flat, solve(S, rhs3).reshape(-1))  # Q = M_RB(q) a + b (solve's result is contiguous)
                Q += bias
                wrench(Q, copy_R=False)  # RT is this step's R (the Euler angles' copy)
                step2(m, d)
                if k % stride == 0:
                    ACC[k // stride] = qacc
        finally:
            d.xfrc_applied[:] = 0.0
        LOG.debug("K-hull nonlinear run: %d hulls x %d steps", K, n)


def simulate_many(configs: Sequence[TruthConfig], rngs: Sequence[np.random.Generator], *,
                  keep: str = "physics") -> list[TruthRecord]:
    """:func:`shipcast.truth.simulate` of every (config, rng) pair, the hulls stepped together in one model.

    The configs may differ in group, speed, heading, sea and sensors, but need the same ``dt``, duration
    and rigid-body treatment.  Each ``rng`` is split like :func:`simulate` splits it, and each record is
    assembled by the simulator's own ``_record``, so hull i's record equals
    ``simulate(configs[i], rngs[i], keep=keep)`` to round-off.  ``keep``: "physics" (every step) or
    "sensor" (the sensor instants only, every ``sensor_stride()`` steps; the same stride for every config).
    """
    configs, rngs = list(configs), list(rngs)
    if len(configs) != len(rngs) or not configs:
        raise MultiHullError(f"need one rng per config, got {len(configs)} configs and {len(rngs)} rngs")
    for i, (c, r) in enumerate(zip(configs, rngs)):
        if not isinstance(c, TruthConfig):
            raise TypeError(f"configs[{i}] must be a TruthConfig, got {type(c).__name__}")
        if not isinstance(r, np.random.Generator):
            raise TypeError(f"rngs[{i}] must be a numpy.random.Generator, got {type(r).__name__}")
    n = configs[0].n_steps
    for i, c in enumerate(configs):
        if c.n_steps != n or c.dt != configs[0].dt:
            raise MultiHullError(f"configs[{i}]: every hull needs the same dt and duration; got dt {c.dt} s, "
                                 f"{c.n_steps} steps against {configs[0].dt} s, {n} steps")
    if keep not in ("physics", "sensor"):
        raise MultiHullError(f"keep must be 'physics' or 'sensor', got {keep!r}")
    stride = 1
    if keep == "sensor":
        strides = {None if c.sensors is None else c.sensor_stride() for c in configs}
        if len(strides) != 1 or None in strides:
            raise MultiHullError(f"keep='sensor' needs sensors with one stride for every hull, got {strides}")
        stride = strides.pop()
    streams = [r.spawn(2) for r in rngs]
    excs = [build_excitation(c, s[0]) for c, s in zip(configs, streams)]
    sims = [HullSimulator(group=c.group, speed=c.speed, heading=c.heading, dt=c.dt, physics=c.physics)
            for c in configs]
    multi = MultiHullSimulator(sims)
    K = len(configs)
    F = np.stack([e.forces for e in excs])
    xi0 = np.stack([np.zeros(6) if e.xi0 is None else e.xi0 for e in excs])
    v0 = np.stack([np.zeros(6) if e.v0 is None else e.v0 for e in excs])
    raws = multi.run(F, xi0=xi0, v0=v0, record_stride=stride)
    LOG.info("K-hull truth: %d hulls, %d steps, kept every %d", K, n, stride)
    return [_record(c, e, s, r, e.eta[::stride], e.forces[::stride], steps=n, stride=stride, sensor_rng=st[1])
            for c, e, s, r, st in zip(configs, excs, sims, raws, streams)]


def aggregate_real_time_factor(*, k: int, n_steps: int, dt: float, seconds: float) -> float:
    """Sea time simulated by all hulls per wall-clock second: k · n · dt / seconds."""
    return k * n_steps * dt / seconds if seconds > 0 else math.inf
