"""Exact added-mass coupling for a free-floating MuJoCo body, through ``data.xfrc_applied``.

Why
---
A hull's added mass A is of the order of its rigid mass (DD-963 heave: A33 = 281 against
M = 214 ton·s²/ft).  Applying −A·v̇ with the previous step's acceleration is an explicit
feedback of gain A/M on the acceleration: it diverges as soon as A ≳ M.  MuJoCo has no
general (coupled, 6×6) added mass, so we make MuJoCo integrate the *desired* acceleration
exactly instead.

How (one physics step)
----------------------
1. ``mujoco.mj_step1(m, d)``: positions, velocities, the rigid-body mass matrix M_RB(q)
   (``mj_fullM``) and the bias forces b(q, v) (``qfrc_bias``: Coriolis, centrifugal,
   gyroscopic, gravity if enabled) are now those of this step.
2. Solve (M_RB + A) a = τ − b for the desired generalised acceleration a, where τ is the
   hydrodynamic generalised force (restoring, damping, excitation, …) of this step.
3. The generalised force that makes MuJoCo's own dynamics M_RB a + b = Q produce exactly
   that a is Q = M_RB a + b.  Convert Q to the Cartesian wrench at the body's centre of
   mass that ``xfrc_applied`` expects (below) and write it.
4. ``mujoco.mj_step2(m, d)``: MuJoCo computes qacc = M_RB⁻¹(Q − b) = a and integrates.
   Nothing is lagged: the acceleration is implicit in this step, as in the continuous
   equation (M_RB + A) v̇ = τ − b.

Free-joint coordinates → ``xfrc_applied``
-----------------------------------------
MuJoCo's free joint has qvel = [v_o (world frame, velocity of the body origin),
ω (body frame)].  ``xfrc_applied[body] = [f, t]`` is a force f and torque t, both in the
world frame, applied at the body's centre of mass ``xipos``.  Equating the power
f·v_com + t·ω_world with Qᵀ qvel, with v_com = v_o + ω_world × r, r = xipos − xpos and
ω_world = R ω, gives Q_lin = f, Q_rot = Rᵀ(t + r × f); the inverse used here is

    f = Q_lin,        t = R Q_rot − r × Q_lin.

``tests/test_truth_dynamics.py::test_wrench_conversion_matches_mujoco`` checks it against
MuJoCo's own ``mj_applyFT`` (``xfrc_to_generalized``) and checks that the resulting ``qacc``
equals ``a``.

Held DOFs
---------
``held`` lists free-joint DOFs (0..5 = x, y, z, rx, ry, rz) whose acceleration is prescribed
rather than solved for (the truth holds surge, and the DOFs of the other motion group).
Their rows of the system are replaced by a_h = ``held_acc``; the wrench still includes the
force that holds them, so MuJoCo's qacc equals the prescribed value there too.

A held row is s·a_h = s·held_acc, not a_h = held_acc: s (``held_scale``) is a power of two above
every entry the LU can meet in that column (:func:`held_pivot_scale`).  With s = 1 LAPACK's partial
pivoting takes a free row as the pivot of a held column (DD-963 surge: the pitch row's −9.8e6 kg·m
against the held row's 1), so the pitch equation is folded into every row and the free DOFs'
accelerations carry a rounding error ~ε·κ(M_RB + A) ≈ 1e-12 relative instead of ~1e-15: large
enough that one ulp of difference anywhere in a step (a product summed in another order) moved
heave and pitch acceleration by 2e-12 (tests/test_truth_multihull.py).  With s the held row is the
pivot and eliminates its column exactly (multipliers S_ih/s and the right-hand side s·a_h are exact
in binary floating point), i.e. the prescribed a_h is substituted exactly and the LU pivots only
among the free rows: the solve of the free block with the held accelerations moved to the
right-hand side, in one dgesv of the 6×6 system.

Added-mass frame
----------------
``frame="generalized"``: A is constant in MuJoCo's free-joint coordinates.
``frame="body"``: A is given in the body frame (translations along hull axes) and rotated
with the hull, A_q = P A Pᵀ with P = diag(R, I₃); this is the physical choice for a hull.
The two agree at zero attitude.  Added-mass Coriolis (Munk) terms are not modelled: the
report's linear theory has none, and the speed terms are already in the coefficients.

API (stable; the S-175 Cummins truth reuses it with A = A∞)
-----------------------------------------------------------
``AddedMassCoupling(model, data, *, body, added_mass, frame="body", held=())``
    ``.acceleration(tau, *, held_acc=None) -> (6,)``   solve only
    ``.apply(tau, *, held_acc=None) -> (6,)``           solve and write ``xfrc_applied``
    ``.apply_acceleration(a) -> None``                  write the wrench for a prescribed a
``generalized_to_xfrc(model, data, body, Q, out=None) -> (6,)``  the conversion above
``xfrc_to_generalized(model, data, body, wrench) -> (6,)``        its inverse (``mj_applyFT``)
"""

from __future__ import annotations

import logging
import math
from typing import Literal, Sequence

import mujoco
import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

__all__ = ["CouplingError", "AddedMassCoupling", "generalized_to_xfrc", "xfrc_to_generalized", "free_body_dofs",
           "held_pivot_scale"]

LOG = logging.getLogger(__name__)


class CouplingError(ValueError):
    """A body or matrix that the coupling cannot work with."""


def _body_id(model: mujoco.MjModel, body: str | int) -> int:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) if isinstance(body, str) else int(body)
    if bid < 1 or bid >= model.nbody:
        raise CouplingError(f"body {body!r} not found in the model (bodies: {model.nbody - 1} besides world)")
    return bid


def free_body_dofs(model: mujoco.MjModel, body: str | int) -> slice:
    """The qvel slice (length 6) of ``body``'s free joint; CouplingError if it has none."""
    bid = _body_id(model, body)
    if model.body_jntnum[bid] != 1 or model.jnt_type[model.body_jntadr[bid]] != mujoco.mjtJoint.mjJNT_FREE:
        raise CouplingError(f"body {body!r} must have exactly one free joint")
    adr = int(model.body_dofadr[bid])
    return slice(adr, adr + 6)


def held_pivot_scale(rigid_mass: np.ndarray, added_mass: np.ndarray) -> float:
    """The power of two s that scales a held row e_h of the 6×6 system (M_RB + A) a = rhs (module doc).

    ``rigid_mass`` M_RB and ``added_mass`` A, (6, 6) SI, at any attitude: their Frobenius norms do not
    change when the hull rotates (the rotation only rotates their 3×3 blocks), so ‖M_RB‖_F + ‖A‖_F
    bounds every entry of the system at every step.  Partial pivoting bounds the growth of an entry
    before its column's turn by 2^(n−1) = 32 for n = 6, so s = the power of two ≥ 64 (‖M_RB‖_F + ‖A‖_F)
    is always the pivot of its column.  A power of two, so s·a_h and S_ih / s are exact.
    """
    bound = 64.0 * (float(np.linalg.norm(rigid_mass)) + float(np.linalg.norm(added_mass)))
    if not (math.isfinite(bound) and bound > 0.0):
        raise CouplingError(f"the mass matrices must be finite and not both zero; their norm bound is {bound!r}")
    return math.ldexp(1.0, math.frexp(bound)[1])


def generalized_to_xfrc(model: mujoco.MjModel, data: mujoco.MjData, body: str | int, Q: np.ndarray,
                        out: np.ndarray | None = None) -> np.ndarray:
    """Cartesian wrench [f, t] (world frame, at the COM) equivalent to the free-joint generalised force ``Q`` (6,).

    Needs ``data.xpos``, ``xipos``, ``xmat`` of the current state (after ``mj_kinematics`` /
    ``mj_step1``).  Returns ``out`` (6,).
    """
    bid = _body_id(model, body)
    Q = np.asarray(Q, dtype=float)
    out = np.empty(6) if out is None else out
    R = data.xmat[bid].reshape(3, 3)
    r = data.xipos[bid] - data.xpos[bid]
    out[:3] = Q[:3]
    out[3:] = R @ Q[3:] - np.cross(r, Q[:3])
    return out


def xfrc_to_generalized(model: mujoco.MjModel, data: mujoco.MjData, body: str | int, wrench: np.ndarray) -> np.ndarray:
    """Generalised force (nv,) of a Cartesian wrench [f, t] at the COM, by MuJoCo's own ``mj_applyFT``."""
    bid = _body_id(model, body)
    wrench = np.asarray(wrench, dtype=float)
    qfrc = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, wrench[:3].copy(), wrench[3:].copy(), data.xipos[bid].copy(), bid, qfrc)
    return qfrc


class AddedMassCoupling:
    """Make MuJoCo integrate (M_RB(q) + A) v̇ = τ − b(q, v) exactly for one free body (see module doc).

    Parameters
    ----------
    model, data
        The MuJoCo model and the data it steps.  The body must be the model's only DOFs
        (nv == 6), have a free joint, and be free of contacts and other constraints.
    body
        Body name or id.
    added_mass : (6, 6) array
        A in free-joint DOF order (x, y, z, rx, ry, rz), SI (kg, kg·m, kg·m²).
    frame
        "body" (A rotates with the hull) or "generalized" (A fixed in free-joint coordinates).
    held
        DOF indices (0..5) whose acceleration is prescribed by ``held_acc`` (default 0).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, *, body: str | int, added_mass,
                 frame: Literal["body", "generalized"] = "body", held: Sequence[int] = ()):
        if model.nv != 6:
            raise CouplingError(f"the coupling handles one free body (nv = 6); this model has nv = {model.nv}")
        self.model, self.data = model, data
        self.body = _body_id(model, body)
        self.dofs = free_body_dofs(model, body)
        A = np.array(added_mass, dtype=float)
        if A.shape != (6, 6) or not np.all(np.isfinite(A)):
            raise CouplingError(f"added_mass must be a finite (6, 6) matrix, got shape {A.shape}")
        if frame not in ("body", "generalized"):
            raise CouplingError(f"frame must be 'body' or 'generalized', got {frame!r}")
        held = tuple(sorted(set(int(i) for i in held)))
        if any(i < 0 or i > 5 for i in held):
            raise CouplingError(f"held DOF indices must be in 0..5, got {held}")
        self.A = A
        self.frame = frame
        self.held = np.array(held, dtype=int)
        self.free = np.array([i for i in range(6) if i not in held], dtype=int)
        # preallocated work buffers; views into MjData stay valid for the data's lifetime
        self._M = np.zeros((6, 6))
        self._S = np.zeros((6, 6))
        self._rhs = np.zeros(6)
        self._a = np.zeros(6)
        self._Q = np.zeros(6)
        self._P = np.eye(6)
        self._bias = data.qfrc_bias[self.dofs]
        self._R = data.xmat[self.body].reshape(3, 3)
        self._xfrc = data.xfrc_applied[self.body]
        self._c = model.body_ipos[self.body].copy()  # COM in the body frame (r = R c)
        self._cl = tuple(float(v) for v in self._c)
        self._Rflat = data.xmat[self.body]
        # the held rows' scale s (module doc), from M_RB at the model's reference pose
        scratch = mujoco.MjData(model)
        mujoco.mj_forward(model, scratch)
        M0 = np.zeros((6, 6))
        mujoco.mj_fullM(model, scratch, M0)
        self.held_scale = held_pivot_scale(M0, A)
        # flat indices of the held rows of the 6x6 system and the values s·e_h they get
        self._held_flat = np.array([6 * i + j for i in held for j in range(6)], dtype=int)
        self._held_vals = np.array([self.held_scale if i == j else 0.0 for i in held for j in range(6)])

    # ------------------------------------------------------------------ pieces
    def mass_matrix(self) -> np.ndarray:
        """M_RB(q) (6, 6) of the current state, from ``mj_fullM`` (valid after ``mj_step1``)."""
        mujoco.mj_fullM(self.model, self.data, self._M)
        return self._M

    def added_mass_now(self) -> np.ndarray:
        """A in free-joint coordinates at the current attitude (6, 6)."""
        if self.frame == "generalized":
            return self.A
        R = self._R
        P = self._P
        P[:3, :3] = R
        return P @ self.A @ P.T

    def acceleration(self, tau, *, held_acc=None) -> np.ndarray:
        """Solve (M_RB + A) a = τ − b (held rows: a_h = held_acc); returns a (6,) (a work buffer)."""
        M = self.mass_matrix()
        S = self._S
        np.add(M, self.added_mass_now(), out=S)
        rhs = self._rhs
        np.subtract(tau, self._bias, out=rhs)
        if self._held_flat.size:
            # held rows -> s·e_h, right-hand side s·a_h (module doc); np.put with precomputed flat indices
            # is one call instead of two fancy-index assignments (speed; bench/bench_truth.py)
            np.put(S, self._held_flat, self._held_vals)
            np.put(rhs, self.held, 0.0 if held_acc is None else self.held_scale * np.asarray(held_acc, dtype=float))
        # LAPACK dgesv directly: the same LU solve as np.linalg.solve without its gufunc overhead
        # (~4 µs instead of ~6-17 µs for a 6x6; bench/bench_truth.py)
        lu, piv, x, info = _dgesv(S, rhs)
        if info != 0:
            raise CouplingError(f"(M_RB + A) is singular at this state (LAPACK dgesv info={info})")
        self._a[:] = x
        return self._a

    def apply_acceleration(self, a) -> None:
        """Write ``xfrc_applied`` so that MuJoCo's qacc of this step equals ``a`` (6,).

        Q = M_RB a + b, converted to a COM wrench (module doc).  Uses the mass matrix of the
        current state, so call :meth:`mass_matrix` (or :meth:`acceleration`) first in this step.

        The conversion f = Q_lin, t = R Q_rot − (R c) × Q_lin is written out in plain float
        arithmetic: for 3-vectors numpy's per-call overhead (np.cross alone is ~17 µs) is far
        above the ~40 flops; this is the largest per-step cost saved (bench/bench_truth.py).
        """
        Q = self._Q
        np.dot(self._M, a, out=Q)
        Q += self._bias
        q0, q1, q2, q3, q4, q5 = Q.tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._Rflat.tolist()
        c0, c1, c2 = self._cl
        rx = r00 * c0 + r01 * c1 + r02 * c2  # r = xipos − xpos = R c, world frame
        ry = r10 * c0 + r11 * c1 + r12 * c2
        rz = r20 * c0 + r21 * c1 + r22 * c2
        self._xfrc[:] = (q0, q1, q2,
                         r00 * q3 + r01 * q4 + r02 * q5 - (ry * q2 - rz * q1),
                         r10 * q3 + r11 * q4 + r12 * q5 - (rz * q0 - rx * q2),
                         r20 * q3 + r21 * q4 + r22 * q5 - (rx * q1 - ry * q0))

    def apply(self, tau, *, held_acc=None) -> np.ndarray:
        """:meth:`acceleration` then :meth:`apply_acceleration`; returns a (6,)."""
        a = self.acceleration(tau, held_acc=held_acc)
        self.apply_acceleration(a)
        return a
