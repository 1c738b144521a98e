"""The truth simulator: the DD-963 hull in MuJoCo, forced through ``xfrc_applied`` every step.

Equations integrated (free-joint coordinates: q = [v_o world, ω body], ξ = positions)

    (M_RB + A) v̇ = F(t) − B q − C ξ  [− B_q |p| p]                       (report eqs 14, 15)

with M_RB, A, B (speed terms included), C from ``shipcast.models.hydro.ship_matrices`` (SI)
and F(t) precomputed by :mod:`shipcast.truth.excitation`.  Added mass is coupled exactly
(:mod:`shipcast.truth.coupling`): MuJoCo's own qacc equals the solution of this equation in
the same step.

Two rigid-body treatments (``Physics.nonlinear_rigid_body``):

linear (model-consistent, or the switch off)
    a = (M_RB + A)⁻¹(F − Bq − Cξ) with the constant zero-attitude matrices and ξ_rot = ∫ω dt,
    so the truth is exactly the linear ship block, integrated by MuJoCo's semi-implicit
    Euler.  MuJoCo's orientation-dependent M_RB(q) and its bias forces are cancelled exactly
    by the wrench of Q = M_RB(q) a + b (``xfrc_applied``).
nonlinear
    (M_RB(q) + A) a = F − Bq − Cξ − b(q, q̇) with MuJoCo's M_RB(q) (``mj_fullM``) and bias b
    (``qfrc_bias``: gyroscopic and Coriolis terms) and the restoring acting on the ZYX Euler
    angles (roll, pitch, yaw) of MuJoCo's attitude.  A stays in the free-joint (equilibrium-
    frame) coordinates, like B and C: the switch removes the *rigid-body* linearisation only.
    Rotating A alone with the hull while B keeps its speed terms (−U·a22 … are the linearised
    Munk terms of the same A) is inconsistent, and it measurably drives sway and yaw, which
    have no restoring, into a second-order drift (yaw std +74 % instead of +4 % in 1500 s,
    notes/validation_truth.md); ``AddedMassCoupling(frame="body")`` remains available.

Surge and the DOFs of the other motion group
--------------------------------------------
The report omits surge (second order for a slender ship).  It is *held*: its acceleration
is prescribed, a = −ω_h² ξ − 2ω_h q (ω_h = 2 rad/s, which is exactly 0 from rest in the
linear case and only corrects second-order drift in the nonlinear one), and the wrench
contains the force that holds it — the propulsion/resistance balance of the steady
translating frame.  A run of one group holds the other group's DOFs the same way.

Performance: everything that does not depend on the state is precomputed; the loop only
does a few fixed-size (6 or 12) products per step, independent of the number of wave
components (``bench/bench_truth.py``).
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import asdict, dataclass
from typing import Callable, Iterable, Iterator

import mujoco
import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

from ...models import SIX_DOF, rigid_body_mass_matrix, ship_matrices, to_six_dof
from ...units import check_number
from ..config import GROUP_DOFS, Physics, TruthConfig
from ..coupling import AddedMassCoupling, CouplingError
from .excitation import build_excitation
from ..hull import HULL_BODY, build_hull_model
from ..record import TruthInterrupted, TruthRecord
from ..sensors import SensorStream, deck_point_signals, measure

__all__ = ["HullSimulator", "RawRun", "simulate", "simulate_segments", "quadratic_roll_damping", "NOMINAL_ROLL_SEA", "HOLD_OMEGA",
           "DEFAULT_CHUNK", "TruthInterrupted"]

LOG = logging.getLogger(__name__)

#: progress callback of the stepping loop: (physics steps done, steps in all)
Progress = Callable[[int, int], None]
#: physics steps per chunk of the loop: ~70 ms at ~8 µs a step, so progress and Ctrl-C are prompt and the
#: callback's cost (one call per chunk) is far below the loop's
DEFAULT_CHUNK = 8192


def _checked_blocks(blocks: Iterable[np.ndarray], chunk: int):
    """The force blocks of a lazy excitation, checked like an array (finite, (c, 6), c = chunk but the last)."""
    short = False
    for b in blocks:
        b = np.ascontiguousarray(b, dtype=float)
        if b.ndim != 2 or b.shape[1] != 6 or b.shape[0] > chunk or short or not np.all(np.isfinite(b)):
            raise ValueError(f"force blocks must be finite (≤ {chunk}, 6) arrays, full but the last; got {b.shape}")
        short = b.shape[0] < chunk
        yield b


def _kept_rows(base: int, rows: int, stride: int, origin: list[int] | None) -> tuple[slice, slice]:
    """(rows of a chunk's buffers, rows of the outputs) for the kept steps of a chunk of ``rows`` steps that
    starts at step ``base``: every ``stride``-th step; the outputs' rows start at kept row ``origin[0]``
    (a segment's first kept row; 0 for a whole record)."""
    b = base // stride - (origin[0] if origin else 0)
    return slice(0, rows, stride), slice(b, b + len(range(0, rows, stride)))


class _Stopped(Exception):
    """Internal: the loop was interrupted after ``done`` complete physics steps."""

    def __init__(self, done: int):
        super().__init__(done)
        self.done = int(done)


class _BlockStopped(Exception):
    """Internal: Ctrl-C inside a force block, after its first ``rows`` steps were complete."""

    def __init__(self, rows: int):
        super().__init__(rows)
        self.rows = int(rows)


def _block_loop(blocks, n: int, step_block, keep, progress: Progress | None, xfrc: np.ndarray):
    """The chunk loop both stepping loops share: for each force block, ``step_block(block)`` steps its rows
    (returning their number, or raising :class:`_BlockStopped` with the rows completed on Ctrl-C),
    ``keep(base, rows)`` writes the kept ones into the outputs, ``progress(done, n)`` is told, and the steps
    done are yielded (the caller may hand on a full segment).  Ctrl-C raises :class:`_Stopped` with the complete
    steps, their kept rows written; the hull's applied force ``xfrc`` is zeroed however the loop ends, leaving
    none behind for a later step1/step2 of the same data."""
    done = 0
    try:
        for Fblk in blocks:
            try:
                cn = step_block(Fblk)
            except _BlockStopped as part:
                keep(done, part.rows)  # rows < part.rows of this block are complete
                raise _Stopped(done + part.rows) from None
            keep(done, cn)
            done += cn
            if progress is not None:
                progress(done, n)
            yield done
    except KeyboardInterrupt:  # between blocks: the steps done are complete and kept
        raise _Stopped(done) from None
    finally:
        xfrc[:] = 0.0

HOLD_OMEGA = 2.0  #: rad/s, bandwidth of the hold on surge and the other group's DOFs
ROLL = SIX_DOF.index("roll")
#: the report's nominal sway-roll-yaw condition (U = 15.5 ft/s, φ = 45°, H = 10 ft, ωm = 0.72 rad/s), SI
NOMINAL_ROLL_SEA = {"speed": 15.5 * 0.3048, "heading": math.pi / 4, "hs": 10.0 * 0.3048, "wm": 0.72}


@functools.lru_cache(maxsize=1)
def quadratic_roll_damping() -> tuple[float, float, float]:
    """(B44 linear part N·m·s, B_q N·m·s², σ_p rad/s) of the quadratic roll damping.

    B_q |p| p is equivalent, by stochastic linearisation of a Gaussian roll rate of RMS σ_p,
    to a linear damping √(8/π) σ_p B_q.  B_q is set so that this equals the report's extra
    (FBV − 1)·B44⁰ in the report's nominal sea (:data:`NOMINAL_ROLL_SEA`) *as report physics
    sees it*: the exact Bretschneider spectrum over the component band [0.4 ωm, 6 ωm], forces
    at the wave frequency (eq 13), with σ_p the roll-rate RMS of the linear ship whose roll
    damping is B44⁰·FBV (the fixed point of the equivalent linearisation).  B_q is then a hull
    constant, used in every sea.

    The model's rational sea spectrum is *not* the reference: at the roll resonance
    (ωe = 0.484 rad/s, wave frequency 0.42 rad/s) it carries ~160× the exact encounter
    spectral density and it gives ~10× the exact spectrum's roll variance
    (notes/validation_truth.md), so a B_q calibrated on it gives an equivalent FBV of only
    ~1.6 in the real nominal sea.
    """
    from ...sea import spectra
    from ..config import SeaConfig
    from .excitation import linear_motion_rao

    nom = NOMINAL_ROLL_SEA
    mats = ship_matrices("sway-roll-yaw", speed=nom["speed"], heading=nom["heading"])
    b44, fbv = mats.extras["b44_potential"], mats.extras["roll_damping_factor"]
    cfg = TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=nom["speed"], heading=nom["heading"],
                      sea=SeaConfig(hs=nom["hs"], wm=nom["wm"]), sensors=None)
    w = np.linspace(0.4 * nom["wm"], 6.0 * nom["wm"], 20001)
    we, X = linear_motion_rao(cfg, w, force_at_wave_frequency=True)
    S = spectra.bretschneider(w, hs=nom["hs"], wm=nom["wm"])
    sigma_p = math.sqrt(float(np.trapezoid(S * np.abs(1j * we * X[:, mats.dofs.index("roll")]) ** 2, w)))
    bq = (fbv - 1.0) * b44 / (math.sqrt(8.0 / math.pi) * sigma_p)
    return float(b44), float(bq), float(sigma_p)


@dataclass(frozen=True)
class RawRun:
    """Per-step arrays of a hull run: ``xi`` (n, 6) positions (m, rad), ``vel``/``acc`` (n, 6), ``qpos`` (n, 7)."""

    xi: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    qpos: np.ndarray


class HullSimulator:
    """The hull body and its hydrodynamic forcing for one group, speed and heading.

    Parameters
    ----------
    group : str
        "heave-pitch", "sway-roll-yaw" or "five-dof".
    speed, heading : float
        m/s and rad; select the speed-dependent coefficients.
    dt : float
        Physics step, s.
    physics : Physics
        Only ``nonlinear_rigid_body`` and ``quadratic_roll_damping`` matter here.
    added_mass : (6, 6) array, optional
        Override of A (free-joint DOF order) — for the stress test.
    """

    def __init__(self, *, group: str, speed: float, heading: float, dt: float, physics: Physics,
                 added_mass: np.ndarray | None = None):
        self.group, self.dt, self.physics = group, float(dt), physics
        mats = ship_matrices(group, speed=speed, heading=heading)
        six = to_six_dof(mats)
        self.M6 = rigid_body_mass_matrix()
        self.A6 = six["A"] if added_mass is None else np.array(added_mass, dtype=float)
        self.B6 = six["B"].copy()
        self.C6 = six["C"].copy()
        self.free = np.array([SIX_DOF.index(d) for d in GROUP_DOFS[group]])
        self.held = np.array([i for i in range(6) if i not in self.free])
        self.bq = 0.0
        if physics.quadratic_roll_damping and ROLL in self.free:
            b44, self.bq, _ = quadratic_roll_damping()
            self.B6[ROLL, ROLL] = b44  # the linear (potential) part; the FBV excess becomes B_q |p| p
        self.model = build_hull_model(dt=self.dt)
        self.data = mujoco.MjData(self.model)
        self.coupling = AddedMassCoupling(self.model, self.data, body=HULL_BODY, added_mass=self.A6, frame="generalized",
                                          held=self.held)
        # hold law on the held DOFs, as rows acting on z = [ξ (6), q (6)]
        self.K_hold = np.zeros((6, 12))
        for i in self.held:
            self.K_hold[i, i] = -HOLD_OMEGA**2
            self.K_hold[i, 6 + i] = -2.0 * HOLD_OMEGA

    # ------------------------------------------------------------------ linear matrices
    def linear_gains(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K (6, 12), Minv (6, 6), kq (6,)) of the linear path: a = K z + Minv F + kq p|p|.

        z = [ξ (6), q (6)]; Minv has the inverse of (M_RB + A) on the free DOFs and zeros elsewhere.
        """
        f = self.free
        T = self.M6 + self.A6
        Minv = np.zeros((6, 6))
        Minv[np.ix_(f, f)] = np.linalg.inv(T[np.ix_(f, f)])
        K = -Minv @ np.hstack([self.C6, self.B6]) + self.K_hold
        kq = -self.bq * Minv[:, ROLL]
        return K, Minv, kq

    def nonlinear_rows(self) -> np.ndarray:
        """L (6, 18) of the nonlinear path's right-hand side rhs = L w + F, w = [ξ (6), q (6), b (6)].

        Free rows −[C B] z − b; held rows s·K_hold z, the hold law scaled by the coupling's power of two
        s (``AddedMassCoupling.held_scale``: the held rows of the system are s·e_h, see the coupling's
        module doc).  The K-hull loop (``shipcast.truth.multihull``) uses the same rows.
        """
        f, h = self.free, self.held
        L = np.zeros((6, 18))
        L[:, :12] = -np.hstack([self.C6, self.B6])
        L[f, 12 + f] = -1.0
        L[h, :] = 0.0
        L[h, :12] = self.coupling.held_scale * self.K_hold[h]
        return L

    # ------------------------------------------------------------------ stepping
    def reset(self, xi0=None, v0=None) -> None:
        """Zero state, or ξ0 (6: m, rad — rotation vector if linear, ZYX Euler angles if not) and q0 (6)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        xi0 = np.zeros(6) if xi0 is None else np.asarray(xi0, dtype=float)
        v0 = np.zeros(6) if v0 is None else np.asarray(v0, dtype=float)
        d.qpos[:3] = xi0[:3]
        quat = np.zeros(4)
        if self.physics.nonlinear_rigid_body:
            r, p, y = xi0[3:]
            qr = np.array([math.cos(r / 2), math.sin(r / 2), 0, 0])
            qp = np.array([math.cos(p / 2), 0, math.sin(p / 2), 0])
            qy = np.array([math.cos(y / 2), 0, 0, math.sin(y / 2)])
            tmp = np.zeros(4)
            mujoco.mju_mulQuat(tmp, qy, qp)
            mujoco.mju_mulQuat(quat, tmp, qr)
        else:
            mujoco.mju_axisAngle2Quat(quat, xi0[3:] / max(np.linalg.norm(xi0[3:]), 1e-300), np.linalg.norm(xi0[3:]))
        d.qpos[3:7] = quat
        d.qvel[:] = v0
        self._xi0 = xi0.copy()

    def run(self, forces: np.ndarray | Iterable[np.ndarray], *, xi0=None, v0=None, progress: Progress | None = None,
            keep_stride: int = 1, chunk: int = DEFAULT_CHUNK, n_steps: int | None = None) -> RawRun:
        """Step through ``forces`` (n, 6) N / N·m (one row per physics step); returns a :class:`RawRun`.

        ``forces`` may instead be an iterable of consecutive (c, 6) blocks of ``chunk`` rows each (the last
        may be shorter; ``chunk`` a multiple of ``keep_stride``) with ``n_steps`` their total: the forces of a
        lazy excitation, computed as the loop consumes them.

        The loop runs in chunks of about ``chunk`` physics steps; after each, ``progress(done, n)`` is
        called (steps done, steps in all).  ``keep_stride``: keep every ``keep_stride``-th step (0, s,
        2s, …) in the RawRun, so the memory kept grows at that rate and not at the physics rate (the
        per-step values of a chunk live in fixed chunk buffers).

        A KeyboardInterrupt during the loop raises :class:`TruthInterrupted` with ``raw`` the RawRun of
        the steps completed so far (``steps_done`` of ``steps_total``).

        The stepping loops (``_loop_linear``, ``_loop_nonlinear``) are generators that yield the steps done
        after each chunk, writing the kept rows from row ``origin[0]`` of the outputs on: here they are
        drained into whole-run outputs, :meth:`run_segments` hands the outputs on segment by segment.
        """
        check_number(keep_stride, name="keep_stride", kind="int", lo=1)
        check_number(chunk, name="chunk", kind="int", lo=1)
        s = int(keep_stride)
        c = s * -(-int(chunk) // s)  # a whole number of kept rows per chunk
        if isinstance(forces, np.ndarray) or n_steps is None:
            forces = np.ascontiguousarray(forces, dtype=float)
            if forces.ndim != 2 or forces.shape[1] != 6 or not np.all(np.isfinite(forces)):
                raise ValueError(f"forces must be a finite (n, 6) array, got shape {forces.shape}")
            n = forces.shape[0]
            blocks = (forces[k:k + c] for k in range(0, n, c))
        else:
            if c != chunk:
                raise ValueError(f"force blocks of {chunk} rows: chunk must be a multiple of keep_stride {s}")
            n = int(n_steps)
            blocks = _checked_blocks(forces, c)
        self.reset(xi0, v0)
        m = -(-n // s)
        Z = np.empty((m, 12))
        ACC = np.empty((m, 6))
        QP = np.empty((m, 7))
        loop = self._loop_nonlinear if self.physics.nonlinear_rigid_body else self._loop_linear
        try:
            for _ in loop(blocks, n, Z, ACC, QP, stride=s, chunk=c, progress=progress):
                pass
        except _Stopped as stop:
            k = -(-stop.done // s)
            raw = RawRun(xi=Z[:k, :6], vel=Z[:k, 6:], acc=ACC[:k], qpos=QP[:k])
            raise TruthInterrupted(steps_done=stop.done, steps_total=n, raw=raw) from None
        return RawRun(xi=Z[:, :6], vel=Z[:, 6:], acc=ACC, qpos=QP)

    def run_segments(self, blocks: Iterable[np.ndarray], *, n_steps: int, segment_steps: int, xi0=None, v0=None,
                     progress: Progress | None = None, keep_stride: int = 1,
                     chunk: int = DEFAULT_CHUNK) -> Iterator[tuple[int, int, RawRun]]:
        """:meth:`run` over consecutive force ``blocks`` of ``chunk`` rows (``n_steps`` in all), handing on the
        kept steps in segments of ``segment_steps`` physics steps (a multiple of ``chunk``): yields
        ``(first step, end step, RawRun of the kept steps in between)``.  One stepping loop runs throughout,
        so the segments put together are the same bits as :meth:`run`; only one segment's outputs are held.

        A KeyboardInterrupt during the loop raises :class:`TruthInterrupted` whose ``raw`` holds the kept
        steps of the unfinished segment (``segment_start`` its first step).
        """
        s = int(keep_stride)
        c = int(chunk)
        if c % s or segment_steps % c or segment_steps < c:
            raise ValueError(f"segment_steps {segment_steps} must be a multiple of chunk {c}, itself a multiple of "
                             f"keep_stride {s}")
        n = int(n_steps)
        rows = segment_steps // s
        Z, ACC, QP = np.empty((rows, 12)), np.empty((rows, 6)), np.empty((rows, 7))
        origin = [0]
        self.reset(xi0, v0)
        loop = self._loop_nonlinear if self.physics.nonlinear_rigid_body else self._loop_linear
        start = 0

        def piece(end: int) -> RawRun:
            k = -(-(end - start) // s)
            return RawRun(xi=Z[:k, :6].copy(), vel=Z[:k, 6:].copy(), acc=ACC[:k].copy(), qpos=QP[:k].copy())

        try:
            for done in loop(_checked_blocks(blocks, c), n, Z, ACC, QP, stride=s, chunk=c, progress=progress,
                             origin=origin):
                if done - start == segment_steps or done == n:
                    out = piece(done)
                    yield start, done, out
                    start, origin[0] = done, done // s
        except _Stopped as stop:
            raise TruthInterrupted(steps_done=stop.done, steps_total=n, raw=piece(stop.done),
                                   segment_start=start) from None

    def _loop_linear(self, blocks, n, Z, ACC, QP, *, stride: int, chunk: int, progress: Progress | None,
                     origin: list[int] | None = None):
        """The linear path: a = K z + (M+A)⁻¹F (+ k_q p|p|), written so that each step costs a few
        numpy calls on fixed-size buffers (bench/bench_truth.py has the per-call profile).

        z = [Σ_j q_j (6), q (6)]: MuJoCo's Euler integrator advances the free joint's translation
        as ξ_{k+1} = ξ_k + dt q_{k+1}, so ξ = ξ0 + dt Σq for the translations; the rotations use
        the same sum (ξ_rot = rotation-vector integral of ω, the linear kinematics).  One in-place
        add then updates every position; the translations recorded are MuJoCo's own qpos.

        The force that makes MuJoCo's qacc equal a is the generalised force Q = M_RB(q) a + b,
        applied as the equivalent centre-of-mass wrench in ``xfrc_applied`` (f = Q_lin,
        t = R Q_rot − (R c) × Q_lin; ``AddedMassCoupling.apply_acceleration``), written out in float
        arithmetic on the 6 + 9 numbers of Q and R (numpy's per-call cost on 3-vectors is far above the
        ~40 flops; bench/bench_truth.py).
        """
        m, d, dt = self.model, self.data, self.dt
        K, Minv, kq = self.linear_gains()
        K = K.copy()
        K[:, 0:6] *= dt  # positions = ξ0 + dt·Σq; the ξ0 part is folded into aF
        aF_offset = (K[:, 0:6] @ (self._xi0 / dt))[None, :]
        z = np.zeros(12)
        zs, zv = z[0:6], z[6:12]
        zv[:] = d.qvel
        a = np.zeros(6)
        Q = np.zeros(6)
        qpos, qvel, qacc, bias = d.qpos, d.qvel, d.qacc, d.qfrc_bias
        xfrc, R = d.xfrc_applied[self.coupling.body], d.xmat[self.coupling.body]
        c0, c1, c2 = self.coupling._cl  # COM in the body frame
        quad = self.bq != 0.0
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        fullM, Mbuf, dot = mujoco.mj_fullM, self.coupling._M, np.dot
        V = np.empty((chunk, 12))  # per-step buffers of one chunk
        QPb = np.empty((chunk, 7))
        ACCb = np.empty((chunk, 6))
        xi0_rot = self._xi0[3:]

        def keep(base: int, rows: int) -> None:  # the kept steps of this chunk into the outputs
            li, o = _kept_rows(base, rows, stride, origin)
            QP[o] = QPb[li]
            ACC[o] = ACCb[li]
            Z[o, 0:3] = QPb[li, 0:3]
            Z[o, 3:6] = V[li, 3:6] * dt + xi0_rot
            Z[o, 6:12] = V[li, 6:12]

        def step_block(Fblk) -> int:
            nonlocal a, Q, zs  # buffers updated in place (+=)
            cn = Fblk.shape[0]
            aF = Fblk @ Minv.T + aF_offset
            j = 0
            try:
                for j in range(cn):
                    V[j] = z
                    QPb[j] = qpos
                    step1(m, d)
                    dot(K, z, out=a)
                    a += aF[j]
                    if quad:
                        p = zv[3]
                        a += kq * (p * abs(p))
                    fullM(m, d, Mbuf)
                    dot(Mbuf, a, out=Q)  # Q = M_RB(q) a + b: MuJoCo's qacc = M_RB⁻¹(Q − b) = a
                    Q += bias
                    q0, q1, q2, q3, q4, q5 = Q.tolist()
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
                    rx = r00 * c0 + r01 * c1 + r02 * c2  # r = xipos − xpos = R c (world)
                    ry = r10 * c0 + r11 * c1 + r12 * c2
                    rz = r20 * c0 + r21 * c1 + r22 * c2
                    xfrc[:] = (q0, q1, q2, r00 * q3 + r01 * q4 + r02 * q5 - (ry * q2 - rz * q1),
                               r10 * q3 + r11 * q4 + r12 * q5 - (rz * q0 - rx * q2),
                               r20 * q3 + r21 * q4 + r22 * q5 - (rx * q1 - ry * q0))
                    step2(m, d)
                    ACCb[j] = qacc
                    zv[:] = qvel
                    zs += zv
            except KeyboardInterrupt:
                raise _BlockStopped(j) from None
            return cn

        yield from _block_loop(blocks, n, step_block, keep, progress, xfrc)
        LOG.debug("linear hull run: %d steps", n)

    def _loop_nonlinear(self, blocks, n, Z, ACC, QP, *, stride: int, chunk: int, progress: Progress | None,
                     origin: list[int] | None = None):
        """(M_RB(q) + A) a = F − [C B] z − b (+ quadratic roll damping), held rows s·a_h = s·K_hold z.

        The same system and the same LAPACK solve as ``AddedMassCoupling.apply`` (frame
        "generalized"), assembled with fewer numpy calls per step (bench/bench_truth.py):

        * w = [ξ (6), q (6), b (6)] and one product L w gives the whole right-hand side but F:
          free rows −[C B] z − b, held rows the hold law s·K_hold z (held rows of S are s·e_h, s the
          coupling's ``held_scale``: the held DOFs are substituted exactly, ``nonlinear_rows``);
        * F with its held columns zeroed (they are overwritten by the hold law in the coupling);
        * Q = M_RB(q) a + b is applied as its centre-of-mass wrench in ``xfrc_applied``, in float
          arithmetic on the R already read for the Euler angles (see _loop_linear).

        12.4 → 8.6 µs per step at 600 s (bench/bench_truth.py); equal to the coupling's solve to
        round-off (tests/test_truth_fast_paths.py::test_fast_loops_match_the_coupling).
        """
        m, d, c = self.model, self.data, self.coupling
        h = self.held
        L = self.nonlinear_rows()
        if c.frame != "generalized":  # HullSimulator builds it so; A is then constant
            raise RuntimeError("the nonlinear loop assumes the coupling's frame 'generalized' (A constant)")
        A = c.A
        held_flat, held_vals = c._held_flat, c._held_vals
        w = np.zeros(18)
        wp, we, wv, wb, z = w[0:3], w[3:6], w[6:12], w[12:18], w[0:12]
        rhs = np.zeros(6)
        S = np.zeros((6, 6))
        Mb = c._M
        qpos, qvel, qacc, bias = d.qpos, d.qvel, d.qacc, d.qfrc_bias
        xfrc = d.xfrc_applied[c.body]
        c0, c1, c2 = c._cl  # COM in the body frame
        if c1 != 0.0:
            raise RuntimeError("the nonlinear loop assumes the COM on the hull's centreline (y = 0)")
        Q = np.zeros(6)
        qpos3 = qpos[0:3]
        R = d.xmat[c.body]
        quad, bq = self.bq != 0.0, self.bq
        atan2, asin, dot, add = math.atan2, math.asin, np.dot, np.add
        step1, step2, fullM = mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_fullM
        put = S.put
        nheld = held_flat.size
        Zb = np.empty((chunk, 12))  # per-step buffers of one chunk
        QPb = np.empty((chunk, 7))
        ACCb = np.empty((chunk, 6))

        def keep(base: int, rows: int) -> None:  # the kept steps of this chunk into the outputs
            li, o = _kept_rows(base, rows, stride, origin)
            Z[o], QP[o], ACC[o] = Zb[li], QPb[li], ACCb[li]

        def step_block(Fblk) -> int:
            nonlocal rhs, Q  # buffers updated in place (+=)
            Fr = np.array(Fblk, dtype=float)  # a copy: the held columns are zeroed
            Fr[:, h] = 0.0
            j = 0
            try:
                for j, Fk in enumerate(Fr):
                    step1(m, d)
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
                    wp[:] = qpos3
                    # ZYX Euler angles; the clamp of asin's argument as a chained comparison (two builtin
                    # min/max calls cost ~0.12 µs a step, bench/bench_truth.py)
                    s20 = r20 if -1.0 <= r20 <= 1.0 else (1.0 if r20 > 1.0 else -1.0)
                    we[:] = (atan2(r21, r22), -asin(s20), atan2(r10, r00))
                    wv[:] = qvel
                    wb[:] = bias
                    Zb[j] = z
                    QPb[j] = qpos
                    dot(L, w, out=rhs)
                    rhs += Fk
                    if quad:
                        p = qvel[3]
                        rhs[ROLL] -= bq * p * abs(p)
                    fullM(m, d, Mb)
                    add(Mb, A, out=S)
                    if nheld:
                        put(held_flat, held_vals)
                    _, _, x, info = _dgesv(S, rhs)
                    if info != 0:
                        raise CouplingError(f"(M_RB + A) is singular at this state (LAPACK dgesv info={info})")
                    dot(Mb, x, out=Q)  # Q = M_RB(q) a + b: MuJoCo's qacc = M_RB⁻¹(Q − b) = a
                    Q += bias
                    q0, q1, q2, q3, q4, q5 = Q.tolist()
                    # t = R Q_rot − r × Q_lin with r = R c, c = (c0, 0, c2) for the hull (COM on the centreline)
                    rx = r00 * c0 + r02 * c2
                    ry = r10 * c0 + r12 * c2
                    rz = r20 * c0 + r22 * c2
                    xfrc[:] = (q0, q1, q2, r00 * q3 + r01 * q4 + r02 * q5 - ry * q2 + rz * q1,
                               r10 * q3 + r11 * q4 + r12 * q5 - rz * q0 + rx * q2,
                               r20 * q3 + r21 * q4 + r22 * q5 - rx * q1 + ry * q0)
                    step2(m, d)
                    ACCb[j] = qacc
            except KeyboardInterrupt:
                raise _BlockStopped(j) from None
            return Fr.shape[0]

        yield from _block_loop(blocks, n, step_block, keep, progress, xfrc)


def simulate(config: TruthConfig, rng: np.random.Generator, *, progress: Progress | None = None,
             keep: str = "physics", chunk: int = DEFAULT_CHUNK) -> TruthRecord:
    """Run ``config`` and return its :class:`TruthRecord`.

    ``rng`` is split (``rng.spawn``) into independent streams for the sea and the sensors, so
    changing the sensors does not change the sea.  Same seed, same bits.

    Parameters
    ----------
    progress : callable(done, total), optional
        Called from inside the stepping loop every ``chunk`` physics steps (steps done, steps in all).
    keep : "physics" or "sensor"
        "physics" (default): the record holds every physics step.  "sensor": only the sensor instants
        (every ``config.sensor_stride()`` steps, t = the sensor times), so the memory kept grows at the
        sensor rate; the values at those instants, and the measurements, are the same bits.
    chunk : int
        Physics steps per chunk of the loop (progress and Ctrl-C granularity; ~8 µs a step).

    Raises :class:`TruthInterrupted` on Ctrl-C (KeyboardInterrupt) during the stepping loop; its
    ``record`` holds the samples simulated so far (consistent lengths, measurements included).
    """
    if not isinstance(config, TruthConfig):
        raise TypeError(f"config must be a TruthConfig, got {type(config).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if keep not in ("physics", "sensor"):
        raise ValueError(f"keep must be 'physics' or 'sensor', got {keep!r}")
    if keep == "sensor" and config.sensors is None:
        raise ValueError("keep='sensor' needs a configuration with sensors")
    stride = config.sensor_stride() if keep == "sensor" else 1
    chunk = stride * -(-int(chunk) // stride)
    n = config.n_steps
    sea_rng, sensor_rng = rng.spawn(2)
    # keep="sensor": the excitation too is computed block by block as the loop consumes it, and only its
    # values at the kept steps are stored, so nothing is held at the physics rate
    exc = build_excitation(config, sea_rng, lazy=keep == "sensor")
    sim = HullSimulator(group=config.group, speed=config.speed, heading=config.heading, dt=config.dt,
                        physics=config.physics)
    if exc.forces is not None:
        source, kept_eta, kept_F = exc.forces, exc.eta[::stride], exc.forces[::stride]
    else:
        m = -(-n // stride)
        kept_eta, kept_F = np.empty(m), np.empty((m, 6))

        def source_blocks():
            for k, (F6, eta) in enumerate(exc.iter_blocks(chunk)):
                o = k * (chunk // stride)
                kept_eta[o:o + len(range(0, len(eta), stride))] = eta[::stride]
                kept_F[o:o + len(range(0, len(eta), stride))] = F6[::stride]
                yield F6

        source = source_blocks()
    try:
        raw = sim.run(source, xi0=exc.xi0, v0=exc.v0, progress=progress, keep_stride=stride, chunk=chunk, n_steps=n)
    except TruthInterrupted as stop:
        rec = _record(config, exc, sim, stop.raw, kept_eta, kept_F, steps=stop.steps_done, stride=stride,
                      sensor_rng=sensor_rng)
        LOG.info("truth run interrupted after %d of %d steps", stop.steps_done, stop.steps_total)
        raise TruthInterrupted(steps_done=stop.steps_done, steps_total=stop.steps_total, record=rec) from None
    return _record(config, exc, sim, raw, kept_eta, kept_F, steps=n, stride=stride, sensor_rng=sensor_rng)


def simulate_segments(config: TruthConfig, rng: np.random.Generator, *, segment_steps: int,
                      progress: Progress | None = None, chunk: int = DEFAULT_CHUNK) -> Iterator[TruthRecord]:
    """:func:`simulate` with ``keep="sensor"``, handed on in consecutive segments: yields the TruthRecord of
    each ``segment_steps`` physics steps (rounded up to whole chunks), its ``t`` continuing the last.  The
    hull, the excitation and the sensors (:class:`~shipcast.truth.sensors.SensorStream`) continue across
    segments, so the records put together are the same bits as ``simulate(config, rng, keep="sensor",
    chunk=chunk)``, and only one segment is held at a time.

    Raises :class:`TruthInterrupted` on Ctrl-C; its ``record`` holds the unfinished segment's samples, from
    physics step ``segment_start``.
    """
    if not isinstance(config, TruthConfig):
        raise TypeError(f"config must be a TruthConfig, got {type(config).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if config.sensors is None:
        raise ValueError("simulate_segments needs a configuration with sensors")
    check_number(segment_steps, name="segment_steps", kind="int", lo=1)
    stride = config.sensor_stride()
    chunk = stride * -(-int(chunk) // stride)
    seg = chunk * -(-int(segment_steps) // chunk)
    n = config.n_steps
    sea_rng, sensor_rng = rng.spawn(2)
    exc = build_excitation(config, sea_rng, lazy=True)
    sim = HullSimulator(group=config.group, speed=config.speed, heading=config.heading, dt=config.dt,
                        physics=config.physics)
    sens = config.sensors
    stream = SensorStream(sens, channels=sens.resolved_channels(config.group), n_total=len(range(0, n, stride)),
                          dt=config.dt * stride, rng=sensor_rng)
    rows = seg // stride
    kept_eta, kept_F = np.empty(rows), np.empty((rows, 6))
    seg_of_block = seg // chunk

    def source_blocks():  # the excitation at the kept steps, into the current segment's buffers
        for k, (F6, eta) in enumerate(exc.iter_blocks(chunk)):
            o = (k % seg_of_block) * (chunk // stride)
            r = len(range(0, len(eta), stride))
            kept_eta[o:o + r] = eta[::stride]
            kept_F[o:o + r] = F6[::stride]
            yield F6

    try:
        for start, end, raw in sim.run_segments(source_blocks(), n_steps=n, segment_steps=seg, xi0=exc.xi0,
                                                v0=exc.v0, progress=progress, keep_stride=stride, chunk=chunk):
            yield _record(config, exc, sim, raw, kept_eta, kept_F, steps=end, stride=stride, sensor_rng=None,
                          start=start, stream=stream)
    except TruthInterrupted as stop:
        rec = _record(config, exc, sim, stop.raw, kept_eta, kept_F, steps=stop.steps_done, stride=stride,
                      sensor_rng=None, start=stop.segment_start, stream=stream)
        LOG.info("segmented truth run interrupted after %d of %d steps", stop.steps_done, stop.steps_total)
        raise TruthInterrupted(steps_done=stop.steps_done, steps_total=stop.steps_total, record=rec,
                               segment_start=stop.segment_start) from None


def _record(config: TruthConfig, exc, sim: HullSimulator, raw: RawRun, kept_eta: np.ndarray,
            kept_F: np.ndarray, *, steps: int, stride: int, sensor_rng: np.random.Generator | None,
            start: int = 0, stream: SensorStream | None = None) -> TruthRecord:
    """The TruthRecord of physics steps ``start`` … ``steps`` − 1, kept every ``stride`` steps (``kept_eta``,
    ``kept_F``: the excitation at those kept steps); measured with ``sensor_rng`` (a whole record) or by the
    ``stream`` of a segmented run."""
    n = config.n_steps
    idx = np.arange(start, steps, stride)
    m = idx.size
    t = config.dt * idx
    truth: dict[str, np.ndarray] = {"eta": kept_eta[:m]}
    for dof in config.dofs:
        i = SIX_DOF.index(dof)
        truth[dof] = raw.xi[:, i]
        truth[f"{dof}.vel"] = raw.vel[:, i]
        truth[f"{dof}.acc"] = raw.acc[:, i]
        truth[f"F.{dof}"] = kept_F[:m, i]
    sens = config.sensors
    if sens is not None and sens.deck_point is not None:
        deck = deck_point_signals(point=sens.deck_point, xi=raw.xi, vel=raw.vel, acc=raw.acc, qpos=raw.qpos,
                                  linear=not config.physics.nonlinear_rigid_body)
        have = set(config.dofs)
        for k, v in deck.items():
            need = {"heave", "pitch"} if "vertical" in k else {"sway", "roll", "yaw"}
            if need <= have:
                truth[k] = v
    if sens is not None:
        sstride = config.sensor_stride()
        if stream is not None:
            measured = stream.take(truth)
        else:
            _, measured = measure(sens, channels=sens.resolved_channels(config.group), truth=truth,
                                  stride=sstride // stride, dt=config.dt * stride, rng=sensor_rng)
        t_meas = config.dt * np.arange(start, steps, sstride)  # the same bits as measure's own dt·idx at stride 1
    else:
        t_meas, measured = np.zeros(0), {}
    meta = {
        "config": asdict(config),
        "fidelity": config.fidelity.value,
        "physics_removed": config.physics.names_removed(),
        "held_dofs": tuple(SIX_DOF[i] for i in sim.held),
        "quadratic_roll_damping_Nms2": sim.bq,
        "excitation": dict(exc.meta),
        "mujoco_version": mujoco.__version__,
        "integrator": "MuJoCo Euler (semi-implicit), exact added-mass coupling via xfrc_applied",
        "record_stride": stride,
        "steps_done": int(steps),
        "steps_total": int(n),
        "segment_start": int(start),
    }
    LOG.info("truth run: %s %s, %d of %d steps, kept every %d", config.group, config.fidelity.value, steps, n, stride)
    return TruthRecord(t=t, truth=truth, t_meas=t_meas, measured=measured, qpos=raw.qpos, meta=meta,
                       sea_components=exc.components)
