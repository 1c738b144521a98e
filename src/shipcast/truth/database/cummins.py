"""Cummins-equation truth in MuJoCo for a vessel database (Fossen & Smogeli 2004, eqs 72–76).

    (MRB + A∞) ν̇ + C_RB(ν) ν + μ + G η + Bv ν = τ_exc(t)          (eq 74, nonlinear kinematics by MuJoCo)
    χ̇ = A_r χ + B_r ν,   μ = C_r χ + D_r ν                          (eqs 75–76)

* The hull is the truth engineer's MuJoCo body (``truth.hull.build_hull_spec``), mass and
  inertia from the database's MRB about the CG; A∞ enters through their exact added-mass
  coupling (``truth.coupling.AddedMassCoupling``, frame "body") so MuJoCo integrates
  (MRB + A∞) ν̇ = τ − b without lag.
* Axes: the database is in Fossen's b axes (x fwd, y stbd, z down); the MuJoCo hull is
  x fwd, y port, z up.  Both are related by R_x(π): P = diag(1, −1, −1) on translations
  and rotations alike.
* The radiation states χ are advanced exactly (ZOH, matrix exponential) with the velocity
  MuJoCo uses over the step (semi-implicit Euler: q_{k+1} = q_k + Δt v_{k+1}), so the
  memory force μ is that of the piecewise-constant velocity the positions integrate.
* Restoring −G η with η = (n, e, d, φ, θ, ψ) of the database point (the hull body's
  origin, MuJoCo ``xpos``; *not* the CG ``xipos``, which differs when r_cg ≠ 0) relative to
  its rest pose (zyx Euler angles from MuJoCo's attitude), viscous −Bv ν with Bv taken at ``viscous_omega``.
* Excitation: τ_exc(t) = Σ_k Re{F(ω_k, β_k) a_k e^{i(ω_k t + ε_k)}} from the force RAOs.

Only this file of ``truth/`` is the vessel-database engineer's; it reuses hull.py and
coupling.py unchanged.
"""

from __future__ import annotations

import contextlib
import logging
import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from ...hydro.database import VesselDatabase
from ...hydro.frequency_domain import resonances
from ...hydro.radiation import RadiationModel, build_radiation_model
from ...units import check_number
from ..coupling import AddedMassCoupling
from ..hull import HULL_BODY, build_hull_spec

LOG = logging.getLogger(__name__)

__all__ = ["CumminsModel", "CumminsTruth", "regular_wave_forces", "irregular_wave_forces", "steady_state_phasor",
           "spreading_weights", "SweepResult", "regular_wave_sweep", "multisine_phasors", "FreeDecay", "free_decay",
           "decay_metrics"]

_P6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])  # b axes <-> MuJoCo hull axes (R_x(π))
_P3 = np.diag([1.0, -1.0, -1.0])


def truth_bv(db: VesselDatabase, *, speed: float = 0.0, viscous_omega: float | None = None) -> np.ndarray:
    """The database's viscous damping Bv (6, 6) at ``viscous_omega`` rad/s (default its lowest frequency):
    the constant Bv of the Cummins truth."""
    w_v = db.freqs[0] if viscous_omega is None else float(viscous_omega)
    return db.matrices(omega=[w_v], speed=speed)["Bv"][0]


#: the truth's radiation fit tolerances tried in turn (``build_radiation_model``'s ``tol``), and the largest miss of
#: its linear motions against the frequency-domain solve of the data (amplitude relative, phase rad) that a
#: tighter fit is tried for: ``vessel validate``'s gate (3 %, 3°) less what the time stepping adds (≤ 0.5 %
#: measured).  The MSS tanker's beam-sea pitch at 0.47 rad/s, driven by the heave through A_35, missed by
#: 3.9 % at tol 0.005 (the fit's A_35 2 % off the data's interpolation there) and by 2.2 % at 0.002
TRUTH_FIT_TOLS = (0.005, 0.002, 0.001)
TRUTH_RESPONSE_TOL = (0.025, math.radians(2.5))


def truth_response_miss(db: VesselDatabase, radiation: RadiationModel, *, Bv: np.ndarray, speed: float = 0.0,
                        band: tuple[float, float] = (0.3, 1.5)) -> tuple[float, float]:
    """The largest (amplitude relative, phase rad) difference between the linear Cummins model's heave, roll and
    pitch per unit wave and the frequency-domain solve of ``db`` (:func:`shipcast.hydro.frequency_domain.solve_rao`
    with this ``Bv``), by ``vessel validate``'s rules: at its sweep frequencies in ``band`` (``gate_frequencies``:
    the data's, thinned, and three about each lightly damped resonance), at every database heading whose wave
    force on the DOF is at least 1e-3 of the DOF's largest, where the motion is at least 10 % of its largest
    there; (0, 0) without exciting forces."""
    if db.force_rao is None:
        return 0.0, 0.0
    from ...hydro.frequency_domain import compare, gate_frequencies, solve_rao, solve_with
    w = gate_frequencies(db, lo=band[0], hi=band[1], peaks=resonances(db, Bv=Bv, speed=speed))
    iu = db.speed_index(speed)
    # the linear model's steady state (CumminsModel.steady_state, at every frequency at once): A∞ and D_p(iω) + Bv
    A = np.broadcast_to(radiation.A_inf, (w.size, 6, 6))
    B = radiation.freq_response(w) + Bv[None]
    fmax = np.abs(db.force_rao[iu]).max(axis=(0, 1))  # (6,) each DOF's largest wave force
    amp = pha = 0.0
    for beta in db.headings:
        F = db.rao("force", omega=w, heading=float(beta), speed=speed)
        X = solve_rao(db, omega=w, heading=float(beta), speed=speed, Bv=Bv)
        L = solve_with(omega=w, M=db.mrb, A=A, B=B, C=db.restoring[iu], F=F)
        for k in (2, 3, 4):
            if np.abs(F[:, k]).max() >= 1e-3 * fmax[k] > 0:
                c = compare(L[:, k], X[:, k])
                amp, pha = max(amp, c.amp_rel_err), max(pha, math.radians(c.phase_err_deg))
    return amp, pha


class _ShortfallFilter(logging.Filter):
    """Drops ``fit_retardation``'s "best stable model … > tol" warnings: a tightened truth fit is judged by its
    motions (:func:`truth_response_miss`), not by each entry reaching the tighter ``tol``."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith("K_%d%d: best stable model")


@contextlib.contextmanager
def _quiet_shortfall(on: bool):
    log, f = logging.getLogger("shipcast.hydro.radiation"), _ShortfallFilter()
    if on:
        log.addFilter(f)
    try:
        yield
    finally:
        log.removeFilter(f)


def fit_truth_radiation(db: VesselDatabase, *, Bv: np.ndarray | None = None, speed: float = 0.0,
                        a_inf_band: tuple[float, float] = (0.3, 1.5), **fit_kw) -> RadiationModel:
    """The Cummins truth's radiation memory of ``db``: :func:`build_radiation_model` fitted where it matters,
    at the database's lightly damped resonances (``frequency_domain.resonances`` with this ``Bv``): there the
    fit must hold the damping, and A∞ the data's added mass; and refitted to the data's A(ω) and B(ω) at the
    data frequencies (``refit``: the model's added mass is the database's where it has data).  The one recipe,
    used by :meth:`CumminsModel.from_database` and by the on-disk cache (``shipcast.models.radiation_cache``).

    Without a ``tol`` given: where the first fit's linear motions miss the frequency-domain solve by more than
    :data:`TRUTH_RESPONSE_TOL` (:func:`truth_response_miss`), the tighter tolerances of :data:`TRUTH_FIT_TOLS`
    are tried in turn and the first that meets it is kept; if none does, the first fit is (what a tighter fit
    cannot mend, e.g. data that are not causal, it should not be paid for in states)."""
    iu = db.speed_index(speed)
    Bv = truth_bv(db, speed=speed) if Bv is None else Bv
    kw = {"max_order": 24, "resonances": resonances(db, Bv=Bv, speed=speed), "refit": True, **fit_kw}
    tols = (kw.pop("tol"),) if "tol" in kw else TRUTH_FIT_TOLS
    first = None
    for tol in tols:
        with _quiet_shortfall(first is not None):
            rad = build_radiation_model(db.freqs, db.added_mass[iu], db.damping[iu], a_inf_band=a_inf_band, tol=tol,
                                        **kw)
        first = first or rad
        if len(tols) == 1:
            return rad
        amp, pha = truth_response_miss(db, rad, Bv=Bv, speed=speed, band=a_inf_band)
        if amp <= TRUTH_RESPONSE_TOL[0] and pha <= TRUTH_RESPONSE_TOL[1]:
            return rad
        LOG.info("truth radiation fit at tol %g misses the frequency-domain motions by %.3g %% / %.3g deg",
                 tol, 100 * amp, math.degrees(pha))
    return first


@dataclass(frozen=True)
class CumminsModel:
    """The linear data of eq (74) for one vessel at one speed (b axes, about the database point).

    ``M`` MRB (6, 6); ``A_inf`` (6, 6); ``C`` (6, 6); ``Bv`` (6, 6); ``radiation`` the fitted
    memory; ``particulars`` Lpp, B, T, Cb (m, -) for the MuJoCo hull's visual form.
    """

    M: np.ndarray
    A_inf: np.ndarray
    C: np.ndarray
    Bv: np.ndarray
    radiation: RadiationModel
    particulars: dict

    @classmethod
    def from_database(cls, db: VesselDatabase, *, speed: float = 0.0, viscous_omega: float | None = None,
                      radiation: RadiationModel | None = None, a_inf_band: tuple[float, float] = (0.3, 1.5),
                      **fit_kw) -> "CumminsModel":
        """Build from ``db`` at ``speed`` (m/s; 0 only: eq 79 assumes zero speed).

        ``viscous_omega`` (rad/s): frequency at which the database's Bv(ω) is taken (default
        the lowest data frequency).  ``radiation``: a ready model, else ``build_radiation_model``
        with the database's lightly damped resonances (``frequency_domain.resonances``, with this Bv).
        """
        if speed != 0.0:
            raise ValueError(f"speed must be 0 m/s for the zero-speed Cummins model (eq 79), got {speed!r}")
        db.require("added_mass", "damping", "restoring")
        iu = db.speed_index(speed)
        Bv = truth_bv(db, speed=speed, viscous_omega=viscous_omega)
        if radiation is None:
            radiation = fit_truth_radiation(db, Bv=Bv, speed=speed, a_inf_band=a_inf_band, **fit_kw)
        main = db.main
        part = {"length": float(main.get("Lpp", 100.0)), "beam": float(main.get("B", 15.0)),
                "draft": float(main.get("T", 5.0)), "block_coefficient": float(main.get("C_B", 0.6))}
        return cls(M=np.array(db.mrb), A_inf=np.array(radiation.A_inf), C=np.array(db.restoring[iu]), Bv=np.array(Bv),
                   radiation=radiation, particulars=part)

    def with_viscous(self, Bv: np.ndarray) -> "CumminsModel":
        """The same model with another Bv (6, 6)."""
        return CumminsModel(M=self.M, A_inf=self.A_inf, C=self.C, Bv=np.array(Bv), radiation=self.radiation,
                            particulars=self.particulars)

    def steady_state(self, omega: float, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear steady state of eqs (74)–(76) under F e^{iωt}: (η̂ (6,), χ̂ (n,)) complex.

        [−ω²(M + A∞) + iω(D_p(iω) + Bv) + C] η̂ = F and χ̂ = (iωI − A_r)⁻¹ B_r iω η̂.
        """
        Dp = self.radiation.freq_response(np.array([omega]))[0]
        H = -omega ** 2 * (self.M + self.A_inf) + 1j * omega * (Dp + self.Bv) + self.C
        eta = np.linalg.solve(H, np.asarray(F, dtype=complex))
        n = self.radiation.n_states
        chi = np.linalg.solve(1j * omega * np.eye(n) - self.radiation.A_r, self.radiation.B_r @ (1j * omega * eta))
        return eta, chi


def regular_wave_forces(F: np.ndarray, *, omega: float, t: np.ndarray, amplitude: float = 1.0) -> np.ndarray:
    """τ_exc(t) = Re{F a e^{iωt}} (n_t, 6) for a force RAO ``F`` (6,) N/m, ``omega`` rad/s, ``t`` (n_t,) s."""
    return np.real(np.outer(np.exp(1j * omega * np.asarray(t)), np.asarray(F) * amplitude))


def spreading_weights(headings: np.ndarray, *, mean: float, exponent: float) -> np.ndarray:
    """Directional weights ∝ cos^exponent(β − mean) for |β − mean| < π/2, normalised to sum 1."""
    d = np.angle(np.exp(1j * (np.asarray(headings) - mean)))
    w = np.where(np.abs(d) < np.pi / 2, np.cos(d) ** exponent, 0.0)
    if not w.sum() > 0:
        raise ValueError("no heading within ±90° of the mean direction")
    return w / w.sum()


def irregular_wave_forces(db: VesselDatabase, *, spectrum, omega: np.ndarray, mean_heading: float,
                          spreading_exponent: float | None, n_headings: int, t: np.ndarray,
                          rng: np.random.Generator, speed: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Excitation (n_t, 6) and wave elevation at the CG (n_t,) of a directional sea, component by component.

    ``spectrum(omega) -> S(ω)`` one-sided m² s/rad (e.g. ``partial(jonswap, hs=5, wp=0.56)``);
    ``omega`` (nω,) equally spaced component frequencies, rad/s; headings spread
    cos^s around ``mean_heading`` (rad) on ``n_headings`` directions (``spreading_exponent``
    None = long-crested); phases uniform from ``rng``.  Amplitude a = √(2 S Δω D).
    """
    omega = np.asarray(omega, dtype=float)
    dw = float(np.mean(np.diff(omega))) if omega.size > 1 else 1.0
    if spreading_exponent is None or n_headings == 1:
        heads, wts = np.array([mean_heading]), np.array([1.0])
    else:
        heads = mean_heading + np.linspace(-np.pi / 2, np.pi / 2, n_headings + 2)[1:-1]
        wts = spreading_weights(heads, mean=mean_heading, exponent=spreading_exponent)
    S = np.asarray(spectrum(omega), dtype=float)
    t = np.asarray(t, dtype=float)
    tau = np.zeros((t.size, 6))
    eta = np.zeros(t.size)
    for h, wh in zip(heads, wts):
        a = np.sqrt(2.0 * S * dw * wh)
        eps = rng.uniform(0.0, 2 * np.pi, omega.size)
        F = db.rao("force", omega=omega, heading=float(np.mod(h, 2 * np.pi)), speed=speed)  # (nω, 6)
        E = np.exp(1j * (np.outer(t, omega) + eps))  # (n_t, nω)
        tau += np.real(E @ (F * a[:, None]))
        eta += np.real(E @ a)
    return tau, eta


def steady_state_phasor(t: np.ndarray, x: np.ndarray, *, omega: float) -> np.ndarray:
    """Least-squares X with x(t) ≈ Re{X e^{iωt}} + c over the samples given; x (n_t, k) -> (k,) complex."""
    t = np.asarray(t)
    G = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(G, np.asarray(x), rcond=None)
    return coef[0] - 1j * coef[1]


class CumminsTruth:
    """MuJoCo stepping of eq (74) for a ``CumminsModel`` (see the module docstring).

    ``dt`` physics step, s.  ``run`` returns time (n,), η (n, 6) and ν (n, 6) in b axes.
    """

    def __init__(self, model: CumminsModel, *, dt: float = 0.01):
        check_number(dt, name="dt", kind="positive", unit="s")
        self.model = model
        self.dt = float(dt)
        M6_mj = _P6[:, None] * model.M * _P6[None, :]
        p = model.particulars
        spec = build_hull_spec(M6=M6_mj, length=p["length"], beam=p["beam"], draft=p["draft"],
                               block_coefficient=min(max(p["block_coefficient"], 0.35), 0.95), dt=dt)
        self.mj_model = spec.compile()
        self.mj_data = mujoco.MjData(self.mj_model)
        A_mj = _P6[:, None] * model.A_inf * _P6[None, :]
        self.coupling = AddedMassCoupling(self.mj_model, self.mj_data, body=HULL_BODY, added_mass=A_mj, frame="body")
        self.body = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, HULL_BODY)
        self.Phi, self.Gam = model.radiation.discretize(dt)
        self.chi = np.zeros(model.radiation.n_states)
        #: χ of the last step :meth:`run` took (None after a reset): where ``run(..., resume=True)`` goes on
        self._chi_last: np.ndarray | None = None

    def reset(self, *, eta0=None, nu0=None, chi0=None) -> None:
        """Rest pose plus small initial η0 (6,) (m, rad; b axes), ν0 (6,), radiation states χ0."""
        d = self.mj_data
        mujoco.mj_resetData(self.mj_model, d)
        eta0 = np.zeros(6) if eta0 is None else np.asarray(eta0, dtype=float)
        nu0 = np.zeros(6) if nu0 is None else np.asarray(nu0, dtype=float)
        d.qpos[:3] = _P3 @ eta0[:3]
        phi, th, psi = eta0[3:]
        R_nb = _rot_zyx(phi, th, psi)
        R_mj = _P3 @ R_nb @ _P3
        mujoco.mju_mat2Quat(d.qpos[3:7], R_mj.ravel())
        mujoco.mj_forward(self.mj_model, d)
        nu_mj = _P6 * nu0
        d.qvel[:3] = R_mj @ nu_mj[:3]
        d.qvel[3:] = nu_mj[3:]
        self.chi = np.zeros(self.model.radiation.n_states) if chi0 is None else np.array(chi0, dtype=float)
        self._chi_last = None

    def _state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.mj_data
        R = d.xmat[self.body].reshape(3, 3)
        nu = np.empty(6)
        nu[:3] = R.T @ d.qvel[:3]
        nu[3:] = d.qvel[3:]
        nu *= _P6
        R_nb = _P3 @ R @ _P3
        eta = np.empty(6)
        eta[:3] = _P3 @ d.xpos[self.body]  # the body origin = the database point (not the CG, xipos)
        eta[3] = np.arctan2(R_nb[2, 1], R_nb[2, 2])
        eta[4] = -np.arcsin(np.clip(R_nb[2, 0], -1.0, 1.0))
        eta[5] = np.arctan2(R_nb[1, 0], R_nb[0, 0])
        return eta, nu

    def _check_tau(self, tau_exc) -> np.ndarray:
        tau_exc = np.asarray(tau_exc, dtype=float)
        if tau_exc.ndim != 2 or tau_exc.shape[1] != 6 or not np.all(np.isfinite(tau_exc)):
            raise ValueError(f"tau_exc must be a finite (n_steps, 6) array, got shape {tau_exc.shape}")
        return tau_exc

    def _fast_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(W0, W1) of the fast loop (``run``'s docstring), built once per truth and dt.

        M_b = M_RB(q = rest) from MuJoCo's own ``mj_fullM`` (a free body's M_RB(q) = P M_b Pᵀ,
        P = diag(R, I₃), checked to 4e-16 relative on the S-175); K = M_b + A∞ (MuJoCo hull axes).
        """
        cached = getattr(self, "_fast", None)
        if cached is not None:
            return cached
        m = self.mj_model
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        Mb = np.zeros((6, 6))
        mujoco.mj_fullM(m, d, Mb)
        K = Mb + self.coupling.A
        if not np.isfinite(np.linalg.cond(K)) or np.linalg.cond(K) > 1e12:
            raise ValueError("M_RB + A_inf is singular")
        H = Mb @ np.linalg.solve(K, np.eye(6))  # f_b = M_b a_b = H (P τ_b − b_b)
        rad = self.model.radiation
        n = rad.n_states
        HP = H * _P6[None, :]
        Lchi = -HP @ rad.C_r
        Leta = -HP @ self.model.C
        Lnu = -HP @ (self.model.Bv + rad.D_r)
        # columns [χ (n), η (6), ν (6), b_b (6), τ_exc (6)]; rows [χ' (n), f_b (6)]
        W1 = np.zeros((n + 6, n + 24))
        W1[:n, :n] = self.Phi
        W1[:n, n + 6:n + 12] = self.Gam
        W1[n:, :n] = Lchi @ self.Phi  # C_r χ_k = C_r (Φ χ_{k−1} + Γ ν_k)
        W1[n:, n:n + 6] = Leta
        W1[n:, n + 6:n + 12] = Lnu + Lchi @ self.Gam
        W1[n:, n + 12:n + 18] = -H
        W1[n:, n + 18:] = HP
        W0 = np.zeros((n + 6, n + 24))  # first step: χ_0 given, passed through
        W0[:n, :n] = np.eye(n)
        W0[n:, :n] = Lchi
        W0[n:, n:n + 6] = Leta
        W0[n:, n + 6:n + 12] = Lnu
        W0[n:, n + 12:n + 18] = -H
        W0[n:, n + 18:] = HP
        self._fast = (W0, W1)
        return self._fast

    def run(self, tau_exc: np.ndarray, *, resume: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step once per row of ``tau_exc`` (n, 6) (N, N·m in b axes at each step's start time).

        Returns (t (n+1,), η (n+1, 6), ν (n+1, 6)) including the initial state; t counts from this call's
        first step.  Every row, the last included, is read with the same float arithmetic, so the last row
        of one call is the same bits as the first row of the next.

        ``resume``: go on from where the last ``run`` ended (after no :meth:`reset`), exactly as one run of
        the two calls' rows would: the radiation update continues from the last step's χ_{k−1} (the
        general step W1) instead of passing a given χ through (W0).  So a record run in pieces is the
        same bits as one run (tests/test_cummins_segments.py).  Without a previous run it is a fresh run.

        The same equations as :meth:`_run_reference` (the plain loop on
        ``AddedMassCoupling.apply``), rearranged so that a step is mj_step1, one float-math
        state read, one matrix-vector product, a 6-float write and mj_step2
        (33.0 → 9.1 µs/step at dt = 0.01 s, RTF 303 → 1093, bench/bench_cummins.py; equal to the
        reference to round-off, tests/test_cummins_fast_path.py):

        * A free body's M_RB(q) = P M_b Pᵀ (P = diag(R, I₃), qvel = [v_world, ω_body]) with M_b
          constant, and the coupling's A_q = P A Pᵀ, so (M_RB + A_q) a = P τ − b is
          (M_b + A) a_b = τ − Pᵀ b with a = P a_b: a *constant* 6×6 system, inverted once
          (no mj_fullM, no 6×6 triple product, no dgesv per step).
        * Q = M_RB a + b = P M_b a_b + b is applied as its centre-of-mass wrench in
          ``xfrc_applied`` (f = Q_lin, t = R Q_rot − (R c) × Q_lin, c the COM in the body frame; the
          cross term vanishes when the database point is the CG, as for the S-175), in float
          arithmetic, like the DD-963 loops in simulator.py.
        * f_b = M_b a_b and the radiation update are one product of W (n+6, n+24) with
          w = [χ_{k−1}, η_k, ν_k, Pᵀb_k, τ_exc_k]: rows χ_k = Φ χ_{k−1} + Γ ν_k and
          f_b = H P6 (τ_exc − C η − (Bv + D_r) ν − C_r χ_k) − H Pᵀb with H = M_b (M_b + A)⁻¹,
          where C_r χ_k = C_r Φ χ_{k−1} + C_r Γ ν_k; τ_exc_k rides in w (columns H P6).
          One 150×168 product (2.3–3.2 µs) against the 144×144 update alone (3.9 µs with its
          temporaries) plus the force's products.  The block structure (Φ block-diagonal over the
          14 SISO fits: W has 4183 of 25200 entries non-zero) does not pay here: W as scipy CSR
          (``csr_matvec`` called directly) takes 2.5 µs against 2.3 µs dense, its call and
          zero-fill overhead outweighing the 6× fewer flops; a Python loop over 14 blocks is worse.
        * η, ν and Pᵀb from ``xmat.tolist()`` etc. in plain float math: for 3-vectors numpy's
          per-call overhead is far above the flops (``_state`` 10.6 µs, this read 2.0 µs).
        * The state is read after mj_step1 of the next step (the same kinematics the reference's
          extra mj_kinematics computed), so there is one mj_kinematics after the loop only.
        """
        tau_exc = self._check_tau(tau_exc)
        m, d = self.mj_model, self.mj_data
        W0, W1 = self._fast_matrices()
        nx = self.chi.size
        n = tau_exc.shape[0]
        taus = tau_exc.tolist()
        hist = np.empty((n + 1, 12))
        wa = np.zeros(nx + 24)
        wb = np.zeros(nx + 24)
        W = W0
        if resume and self._chi_last is not None:
            wa[:nx] = self._chi_last
            W = W1
        else:
            wa[:nx] = self.chi
        R = d.xmat[self.body]
        xpos = d.xpos[self.body]
        qvel, bias = d.qvel, d.qfrc_bias
        xfrc = d.xfrc_applied[self.body]
        d.xfrc_applied[:] = 0.0  # a reference run leaves its last wrench there
        d.qfrc_applied[:] = 0.0
        c0, c1, c2 = (float(v) for v in m.body_ipos[self.body])  # COM in the body frame
        offset = (c0, c1, c2) != (0.0, 0.0, 0.0)
        atan2, asin, dot = math.atan2, math.asin, np.dot
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        wc, wn = wa, wb
        try:
            for k in range(n):
                step1(m, d)
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = R.tolist()
                x0, x1, x2 = xpos.tolist()
                v0, v1, v2, w0, w1, w2 = qvel.tolist()
                b0, b1, b2, b3, b4, b5 = bias.tolist()
                # state in b axes: η = (P3 xpos, ZYX angles of P3 R P3), ν = P6 [Rᵀ v, ω]; Pᵀb (MuJoCo axes)
                s20 = -r20 if -1.0 <= r20 <= 1.0 else (-1.0 if r20 > 1.0 else 1.0)  # clamp without min/max calls
                st = (x0, -x1, -x2,
                      atan2(r21, r22), -asin(s20), atan2(-r10, r00),
                      r00 * v0 + r10 * v1 + r20 * v2, -(r01 * v0 + r11 * v1 + r21 * v2),
                      -(r02 * v0 + r12 * v1 + r22 * v2), w0, -w1, -w2,
                      r00 * b0 + r10 * b1 + r20 * b2, r01 * b0 + r11 * b1 + r21 * b2,
                      r02 * b0 + r12 * b1 + r22 * b2, b3, b4, b5, *taus[k])
                wc[nx:] = st
                hist[k] = st[:12]
                out = wn[:nx + 6]
                dot(W, wc, out=out)  # [χ_k, f_b]
                f0, f1, f2, f3, f4, f5 = out[nx:].tolist()
                q0 = r00 * f0 + r01 * f1 + r02 * f2 + b0  # Q_lin (world)
                q1 = r10 * f0 + r11 * f1 + r12 * f2 + b1
                q2 = r20 * f0 + r21 * f1 + r22 * f2 + b2
                q3, q4, q5 = f3 + b3, f4 + b4, f5 + b5  # Q_rot (body)
                t0 = r00 * q3 + r01 * q4 + r02 * q5
                t1 = r10 * q3 + r11 * q4 + r12 * q5
                t2 = r20 * q3 + r21 * q4 + r22 * q5
                if offset:  # t −= r × Q_lin, r = R c
                    rx = r00 * c0 + r01 * c1 + r02 * c2
                    ry = r10 * c0 + r11 * c1 + r12 * c2
                    rz = r20 * c0 + r21 * c1 + r22 * c2
                    t0 -= ry * q2 - rz * q1
                    t1 -= rz * q0 - rx * q2
                    t2 -= rx * q1 - ry * q0
                xfrc[:] = (q0, q1, q2, t0, t1, t2)
                step2(m, d)
                W = W1
                wc, wn = wn, wc
            mujoco.mj_kinematics(m, d)
        finally:
            xfrc[:] = 0.0
        # the last state with the loop's own float arithmetic: the bits mj_step1 of a resumed run reads
        # (mj_step1 computes the same kinematics of the same qpos; qvel is unchanged)
        hist[n] = _state_row(R.tolist(), xpos.tolist(), qvel.tolist())
        nu = hist[n, 6:]
        if n:
            self._chi_last = wc[:nx].copy()
            self.chi = self.Phi @ wc[:nx] + self.Gam @ nu  # exact ZOH over the last step
        return np.arange(n + 1) * self.dt, hist[:, :6].copy(), hist[:, 6:].copy()

    def _run_reference(self, tau_exc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The plain loop ``run`` replaced (kept as its test reference): ``AddedMassCoupling.apply``
        (mj_fullM, dgesv, ``xfrc_applied`` wrench), ``_state`` and the 144×144 ZOH update per step."""
        tau_exc = self._check_tau(tau_exc)
        m, d = self.mj_model, self.mj_data
        mod = self.model
        Cr, Dr, Phi, Gam = mod.radiation.C_r, mod.radiation.D_r, self.Phi, self.Gam
        n = tau_exc.shape[0]
        eta_h = np.empty((n + 1, 6))
        nu_h = np.empty((n + 1, 6))
        d.qfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        eta_h[0], nu_h[0] = self._state()
        Q = np.empty(6)
        chi = self.chi
        R = d.xmat[self.body].reshape(3, 3)
        for k in range(n):
            mujoco.mj_step1(m, d)
            eta, nu = eta_h[k], nu_h[k]  # the state mj_step1 sees is the one recorded at the end of the last step
            tau = tau_exc[k] - mod.C @ eta - (mod.Bv + Dr) @ nu - Cr @ chi  # eq (74), b axes
            tau *= _P6  # -> MuJoCo hull axes
            Q[:3] = R @ tau[:3]  # free joint: force in world, torque in body
            Q[3:] = tau[3:]
            self.coupling.apply(Q)
            mujoco.mj_step2(m, d)
            mujoco.mj_kinematics(m, d)
            eta_h[k + 1], nu_h[k + 1] = self._state()
            chi = Phi @ chi + Gam @ nu_h[k + 1]  # exact ZOH over the step just integrated
        self.chi = chi
        self._chi_last = None  # the reference loop keeps no χ_{k−1}: a resumed fast run starts afresh
        return np.arange(n + 1) * self.dt, eta_h, nu_h


def _state_row(R: list, xpos: list, qvel: list) -> tuple:
    """(η (6), ν (6)) in b axes from MuJoCo's ``xmat`` (9), ``xpos`` (3) and ``qvel`` (6) as float lists: the
    expressions of :meth:`CumminsTruth.run`'s loop, term for term (the same bits)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    x0, x1, x2 = xpos
    v0, v1, v2, w0, w1, w2 = qvel
    s20 = -r20 if -1.0 <= r20 <= 1.0 else (-1.0 if r20 > 1.0 else 1.0)
    return (x0, -x1, -x2,
            math.atan2(r21, r22), -math.asin(s20), math.atan2(-r10, r00),
            r00 * v0 + r10 * v1 + r20 * v2, -(r01 * v0 + r11 * v1 + r21 * v2),
            -(r02 * v0 + r12 * v1 + r22 * v2), w0, -w1, -w2)


def multisine_phasors(t: np.ndarray, x: np.ndarray, *, omega: np.ndarray) -> np.ndarray:
    """Least-squares X_k with x(t) ≈ Σ_k Re{X_k e^{iω_k t}} + c + d·t; x (n_t, m) -> (n_ω, m) complex.

    The linear trend absorbs the slow drift of DOFs without restoring (surge, sway, yaw).
    """
    t = np.asarray(t, dtype=float)
    omega = np.asarray(omega, dtype=float)
    wt = np.outer(t, omega)
    G = np.column_stack([np.cos(wt), np.sin(wt), np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(G, np.asarray(x, dtype=float), rcond=None)
    n = omega.size
    return coef[:n] - 1j * coef[n:2 * n]


@dataclass(frozen=True)
class SweepResult:
    """Steady-state phasors of a regular-wave sweep at one heading, per unit wave amplitude.

    ``omega`` (n,) rad/s; ``heading`` rad; ``td`` complex (n, 6): MuJoCo Cummins truth
    (m/m, rad/m, b axes about the database point); ``linear`` complex (n, 6): the exact
    steady state of the same linear Cummins model (``CumminsModel.steady_state``).
    """

    omega: np.ndarray
    heading: float
    td: np.ndarray
    linear: np.ndarray
    dt: float
    settle_s: float
    window_s: float
    amplitude: float


def regular_wave_sweep(truth: "CumminsTruth", db: VesselDatabase, *, omega, heading: float, speed: float = 0.0,
                       amplitude: float | None = None, settle_s: float = 60.0, window_s: float | None = None,
                       start: Literal["steady", "rest"] = "steady", max_angle_deg: float = 0.25) -> SweepResult:
    """Regular waves at all ``omega`` (n,) rad/s at once (a multi-sine of ``amplitude`` m each) in ``truth``.

    Why one run: the responses are small (linear superposition holds to O(amplitude²) in
    MuJoCo's nonlinear kinematics) and one run of ``settle_s + window_s`` s replaces n runs.
    With ``start="steady"`` the run starts from the linear steady state (so the transient is
    only the TD-vs-linear mismatch); ``"rest"`` starts from rest (then ``settle_s`` must cover
    the slowest decay).  It waits ``settle_s`` s and fits all phasors over ``window_s`` s
    (default the larger of 200 s and 6π/min Δω, so neighbouring frequencies are resolved).

    ``amplitude`` None (default): the largest wave amplitude ≤ 0.05 m for which the linear
    roll and pitch, summed over all components (a bound on the multi-sine's peak), stay within
    ``max_angle_deg``.  Why: a hull without viscous roll damping (a Capytaine box: roll RAO
    3.7 rad/m at its resonance) rolls ~9° in 0.05 m waves; the O(angle²) kinematics then couple
    roll into heave/pitch and sway/yaw drift (beam-sea heave 24 % off).  Even at 1° the
    second-order products of the components (surge velocity × pitch in the body-axis heave
    velocity, …) fall at ω_i ± ω_j, which on an equally spaced grid are sweep frequencies
    again: box head-sea heave 1.3 % off the linear model at 1°, 0.09 % at 0.02°; the error is
    O(amplitude), so 0.25° keeps it a few 0.1 %.  Results are per metre of wave amplitude.
    """
    if start not in ("steady", "rest"):
        raise ValueError(f"start must be 'steady' or 'rest', got {start!r}")
    omega = np.sort(np.asarray(omega, dtype=float).reshape(-1))
    if omega.size == 0 or np.any(omega <= 0):
        raise ValueError(f"omega must be positive frequencies in rad/s, got {omega.tolist()}")
    if amplitude is not None:
        check_number(amplitude, name="amplitude (of the wave)", kind="positive", unit="m")
    check_number(max_angle_deg, name="max_angle_deg", kind="positive", unit="deg")
    if omega.size > 1 and np.min(np.diff(omega)) <= 0:
        raise ValueError(f"omega values must be distinct, got {omega.tolist()}")
    if window_s is None:
        window_s = 200.0 if omega.size == 1 else max(200.0, 6 * np.pi / float(np.min(np.diff(omega))))
    F = db.rao("force", omega=omega, heading=heading, speed=speed)  # (n, 6) N/m
    mod = truth.model
    lin = np.empty((omega.size, 6), dtype=complex)
    chis = np.empty((omega.size, mod.radiation.n_states), dtype=complex)
    for k, (w, Fk) in enumerate(zip(omega, F)):
        lin[k], chis[k] = mod.steady_state(float(w), Fk)
    if amplitude is None:
        peak = float(np.abs(lin[:, 3:5]).sum(axis=0).max())  # rad per m of wave amplitude
        amplitude = min(0.05, np.radians(max_angle_deg) / peak) if peak > 0 else 0.05
    a = float(amplitude)
    if start == "steady":
        truth.reset(eta0=np.real(lin.sum(axis=0)) * a, nu0=np.real((1j * omega[:, None] * lin).sum(axis=0)) * a,
                    chi0=np.real(chis.sum(axis=0)) * a)
    else:
        truth.reset()
    n = int(round((settle_s + window_s) / truth.dt))
    t = np.arange(n) * truth.dt
    tau = np.real(np.exp(1j * np.outer(t, omega)) @ (F * a))
    tt, eta, _ = truth.run(tau)
    sel = tt >= settle_s
    td = multisine_phasors(tt[sel], eta[sel], omega=omega) / a
    return SweepResult(omega=omega, heading=float(heading), td=td, linear=lin, dt=truth.dt, settle_s=float(settle_s),
                       window_s=float(window_s), amplitude=a)


@dataclass(frozen=True)
class FreeDecay:
    """Free decay of one DOF: ``t`` (n,) s and ``x`` (n,) m or rad, with its period and log-decrement."""

    t: np.ndarray
    x: np.ndarray
    period_s: float
    log_decrement: float
    n_peaks: int


def decay_metrics(t: np.ndarray, x: np.ndarray, *, min_rel: float = 0.02) -> tuple[float, float, int]:
    """(mean period s, mean log-decrement, number of extrema used) of a decaying oscillation.

    Extrema (both signs) above ``min_rel``·max|x| are located with parabolic refinement;
    the period is twice the mean spacing of successive extrema, the log-decrement the mean
    of ln|x_k / x_{k+2}| over extrema one period apart.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    ax = np.abs(x)
    k = np.flatnonzero((ax[1:-1] >= ax[:-2]) & (ax[1:-1] > ax[2:]) & (ax[1:-1] > min_rel * ax.max())) + 1
    if k.size < 3:
        raise ValueError(f"free decay has only {k.size} extrema above {min_rel:g} of the maximum: cannot measure")
    y0, y1, y2 = x[k - 1], x[k], x[k + 1]
    den = y0 - 2 * y1 + y2
    off = np.where(den != 0, 0.5 * (y0 - y2) / np.where(den != 0, den, 1.0), 0.0)
    tk = t[k] + off * (t[1] - t[0])
    xk = y1 - 0.25 * (y0 - y2) * off
    period = 2.0 * float(np.mean(np.diff(tk)))
    logdec = float(np.mean(np.log(np.abs(xk[:-2] / xk[2:]))))
    return period, logdec, int(k.size)


def free_decay(truth: "CumminsTruth", *, dof: int, x0: float, duration_s: float = 120.0) -> FreeDecay:
    """Release the hull from rest with DOF ``dof`` (0..5) displaced by ``x0`` (m or rad); no waves."""
    if not 0 <= dof <= 5:
        raise ValueError(f"dof must be 0..5, got {dof!r}")
    eta0 = np.zeros(6)
    eta0[dof] = x0
    truth.reset(eta0=eta0)
    n = int(round(duration_s / truth.dt))
    tt, eta, _ = truth.run(np.zeros((n, 6)))
    x = eta[:, dof]
    period, logdec, npk = decay_metrics(tt, x)
    return FreeDecay(t=tt, x=x, period_s=period, log_decrement=logdec, n_peaks=npk)


def _rot_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n(Θ) of eq (22) (zyx convention)."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    Rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1.0]])
    Ry = np.array([[ct, 0, st], [0, 1.0, 0], [-st, 0, ct]])
    Rx = np.array([[1.0, 0, 0], [0, cf, -sf], [0, sf, cf]])
    return Rz @ Ry @ Rx
