"""Kalman filter design and the pure-function filter core (report chapter 4).

Model (report eq 75ab): ẋ = A x + G w,  z = D H x + v,  E[w wᵀ] = W δ,  E[v vᵀ] = V δ,
with H the rows of the model's C for the measured outputs and D = diag(calibration).

* :func:`design_continuous` — steady-state continuous filter: P solves the CARE
  A P + P Aᵀ − P Hᵀ V⁻¹ H P + G W Gᵀ = 0, gain K = P Hᵀ V⁻¹, filter matrix A − K H
  (its eigenvalues are the report's Tables 4.2 and 4.5).
* :func:`design_discrete` — filter at sample period dt, discretised exactly:
  Φ = e^{AΔt}, Qd by Van Loan, Rd = V/dt (Appendix 3's V_k = V/δt). The first-order
  I + AΔt of Appendix 3 is deliberately not offered: it removes roll damping.
  The steady prior covariance solves the DARE.
* :func:`kf_predict`, :func:`kf_update` — pure functions; a NaN in a channel skips that
  channel's update only.  :func:`run_filter` runs a whole record, time-varying or with
  the steady gain (vectorised when no sample is missing), and keeps innovations, S,
  NIS and the log-likelihood.

All quantities SI: V in m²·s for lengths, rad²·s for angles (a continuous intensity).
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla
from scipy.linalg.lapack import dpotrf as _dpotrf, dpotrs as _dpotrs

from ..statespace import StateSpace
from .recurrence import linear_recurrence

LOG = logging.getLogger(__name__)

__all__ = [
    "EstimationError", "FilterMode", "ContinuousFilter", "DiscreteFilter", "UpdateResult", "FilterRun",
    "design_continuous", "design_discrete", "design_filter", "kf_predict", "kf_update", "run_filter",
    "care_residual", "dare_residual", "nees", "chi2_mean_band",
]

_LOG2PI = math.log(2.0 * math.pi)


class EstimationError(ValueError):
    """Bad input to a filter, predictor or covariance analysis."""


class FilterMode(str, enum.Enum):
    """How :func:`run_filter` propagates the covariance."""

    TIME_VARYING = "time-varying"  #: covariance propagated every step (initial P0 -> DARE)
    STEADY = "steady"  #: constant steady-state gain from the DARE


# ---------------------------------------------------------------------------- validation
def _measured_names(model: StateSpace, measured: Sequence[str]) -> tuple[str, ...]:
    if isinstance(measured, str):
        measured = (measured,)
    names = tuple(measured)
    if not names:
        raise EstimationError("measured must name at least one output, got an empty list")
    for nm in names:
        if nm not in model.output_names:
            raise EstimationError(f"measured output {nm!r} is not an output of the model; "
                                  f"outputs: {', '.join(model.output_names)}")
    if len(set(names)) != len(names):
        raise EstimationError(f"measured lists an output twice: {names}")
    return names


def _per_channel(name: str, value, measured: tuple[str, ...], default: float | None) -> np.ndarray:
    """A per-channel vector from None, a scalar, a sequence or a {channel: value} mapping."""
    p = len(measured)
    if value is None:
        if default is None:
            raise EstimationError(f"{name} is required")
        return np.full(p, float(default))
    if isinstance(value, Mapping):
        unknown = set(value) - set(measured)
        if unknown:
            raise EstimationError(f"{name} names channels that are not measured: {sorted(unknown)}; "
                                  f"measured: {list(measured)}")
        if default is None and set(value) != set(measured):
            raise EstimationError(f"{name} must give every measured channel {list(measured)}, got {sorted(value)}")
        return np.array([float(value.get(nm, default)) for nm in measured])
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.shape != (p,):
        raise EstimationError(f"{name} must have one value per measured channel ({p}), got shape {arr.shape}")
    return arr.copy()


def _noise_intensity(V, measured: tuple[str, ...]) -> np.ndarray:
    """V as a (p, p) symmetric positive-definite matrix (diagonal given as vector or mapping)."""
    p = len(measured)
    if isinstance(V, Mapping) or np.ndim(V) <= 1:
        v = _per_channel("V", V, measured, None)
        Vm = np.diag(v)
    else:
        Vm = np.array(V, dtype=float)
        if Vm.shape != (p, p):
            raise EstimationError(f"V must be ({p}, {p}) for measured {list(measured)}, got shape {Vm.shape}")
    if not np.all(np.isfinite(Vm)):
        raise EstimationError(f"V has non-finite entries: {Vm.tolist()}")
    if not np.allclose(Vm, Vm.T, rtol=1e-12, atol=0.0):
        raise EstimationError(f"V must be symmetric, got {Vm.tolist()}")
    ev = np.linalg.eigvalsh(Vm)
    if ev.min() <= 0.0:
        raise EstimationError(f"V (measurement-noise intensity) must be positive definite; eigenvalues {ev.tolist()}")
    return 0.5 * (Vm + Vm.T)


def _check_dt(dt) -> float:
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise EstimationError(f"dt must be a positive time step in s, got {dt!r}") from None
    if not (math.isfinite(dt) and dt > 0.0):
        raise EstimationError(f"dt must be a positive finite time step in s, got {dt!r}")
    return dt


def care_residual(A: np.ndarray, H: np.ndarray, Qc: np.ndarray, V: np.ndarray, P: np.ndarray) -> float:
    """‖A P + P Aᵀ − P Hᵀ V⁻¹ H P + Qc‖_F (the filter CARE)."""
    R = A @ P + P @ A.T - P @ H.T @ np.linalg.solve(V, H @ P) + Qc
    return float(np.linalg.norm(R))


def dare_residual(Phi: np.ndarray, H: np.ndarray, Qd: np.ndarray, Rd: np.ndarray, P: np.ndarray) -> float:
    """‖Φ P Φᵀ − Φ P Hᵀ (H P Hᵀ + Rd)⁻¹ H P Φᵀ + Qd − P‖_F (the filter DARE, P = prior)."""
    S = H @ P @ H.T + Rd
    R = Phi @ P @ Phi.T - Phi @ P @ H.T @ np.linalg.solve(S, H @ P @ Phi.T) + Qd - P
    return float(np.linalg.norm(R))


# ---------------------------------------------------------------------------- designs
@dataclass(frozen=True, eq=False)
class ContinuousFilter:
    """Steady-state continuous Kalman filter x̂̇ = A x̂ + K (z − H x̂).

    Attributes: ``model``; ``measured`` (channel names); ``calibration`` (p,) the sensor gains
    the filter assumes (z = D H x + v); ``H`` (p, n) = D · rows of C; ``V`` (p, p) intensity (SI);
    ``P`` (n, n) CARE solution, the estimation-error covariance; ``K`` (n, p) gain.
    """

    model: StateSpace
    measured: tuple[str, ...]
    calibration: np.ndarray
    H: np.ndarray
    V: np.ndarray
    P: np.ndarray
    K: np.ndarray

    @property
    def A_filter(self) -> np.ndarray:
        """A − K H (n, n): the filter's dynamics matrix."""
        return self.model.A - self.K @ self.H

    def poles(self) -> np.ndarray:
        """Eigenvalues of A − K H, 1/s, sorted like :meth:`StateSpace.poles`."""
        ev = np.linalg.eigvals(self.A_filter)
        return ev[np.lexsort((ev.real, -np.abs(ev.imag)))]

    def care_residual(self) -> float:
        return care_residual(self.model.A, self.H, self.model.Qc, self.V, self.P)

    def error_covariance(self, outputs: Sequence[str] | None = None) -> np.ndarray:
        """C P Cᵀ for the named outputs (default: all model outputs), SI."""
        C = self.model.C if outputs is None else self.model.output_rows(outputs)
        return C @ self.P @ C.T

    def error_rms(self, outputs: Sequence[str] | None = None) -> dict[str, float]:
        names = self.model.output_names if outputs is None else tuple(outputs)
        d = np.diag(self.error_covariance(names))
        return {nm: float(np.sqrt(max(v, 0.0))) for nm, v in zip(names, d)}


@dataclass(frozen=True, eq=False)
class DiscreteFilter:
    """Kalman filter at sample period ``dt`` (s), exact discretisation of the model.

    Attributes: ``Phi`` (n, n) = e^{AΔt}; ``Qd`` (n, n) Van Loan; ``Rd`` (p, p) = V/dt;
    ``P_prior`` (n, n) DARE solution (covariance before an update); ``K`` (n, p) steady gain;
    ``P_post`` (n, n) steady covariance after an update; ``X`` (n, n) stationary state covariance
    (the default initial covariance with x̂₀ = 0).
    """

    model: StateSpace
    measured: tuple[str, ...]
    calibration: np.ndarray
    H: np.ndarray
    V: np.ndarray
    dt: float
    Phi: np.ndarray
    Qd: np.ndarray
    Rd: np.ndarray
    P_prior: np.ndarray
    K: np.ndarray
    P_post: np.ndarray
    X: np.ndarray
    _gain_cache: dict = field(default_factory=dict, repr=False)

    @property
    def F(self) -> np.ndarray:
        """(I − K H) Φ: the steady posterior recursion x̂_k = F x̂_{k−1} + K z_k."""
        return (np.eye(self.model.n_states) - self.K @ self.H) @ self.Phi

    def poles(self) -> np.ndarray:
        """Continuous-equivalent filter poles log(eig(F))/dt, 1/s (compare with Table 4.5)."""
        ev = np.log(np.linalg.eigvals(self.F).astype(complex)) / self.dt
        return ev[np.lexsort((ev.real, -np.abs(ev.imag)))]

    def dare_residual(self) -> float:
        return dare_residual(self.Phi, self.H, self.Qd, self.Rd, self.P_prior)

    def error_covariance(self, outputs: Sequence[str] | None = None) -> np.ndarray:
        """C P_post Cᵀ for the named outputs (default all), SI."""
        C = self.model.C if outputs is None else self.model.output_rows(outputs)
        return C @ self.P_post @ C.T

    def error_rms(self, outputs: Sequence[str] | None = None) -> dict[str, float]:
        names = self.model.output_names if outputs is None else tuple(outputs)
        d = np.diag(self.error_covariance(names))
        return {nm: float(np.sqrt(max(v, 0.0))) for nm, v in zip(names, d)}

    def steady_gain(self, used: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, P_post, S) from P_prior for the channel subset ``used`` (bool (p,)); cached by pattern."""
        key = bytes(np.asarray(used, dtype=bool))
        hit = self._gain_cache.get(key)
        if hit is None:
            Hs, Rs = self.H[used], self.Rd[np.ix_(used, used)]
            PHt = self.P_prior @ Hs.T
            S = Hs @ PHt + Rs
            K = sla.solve(S, PHt.T, assume_a="pos").T
            IKH = np.eye(self.model.n_states) - K @ Hs
            P = IKH @ self.P_prior @ IKH.T + K @ Rs @ K.T
            hit = (K, P, S)
            self._gain_cache[key] = hit
        return hit


def _design_common(model: StateSpace, measured, V, calibration):
    if not isinstance(model, StateSpace):
        raise EstimationError(f"model must be a shipcast StateSpace, got {type(model).__name__}")
    names = _measured_names(model, measured)
    Vm = _noise_intensity(V, names)
    cal = _per_channel("calibration", calibration, names, 1.0)
    if not np.all(np.isfinite(cal)):
        raise EstimationError(f"calibration must be finite, got {cal.tolist()}")
    H = cal[:, None] * model.output_rows(names)
    return names, Vm, cal, H


def design_continuous(model: StateSpace, *, measured: Sequence[str], V, calibration=None) -> ContinuousFilter:
    """Steady-state continuous Kalman filter (CARE).

    Parameters
    ----------
    model : StateSpace
        The design model (its C rows give H).
    measured : sequence of str
        Output names that are measured, e.g. ``("sway", "roll", "yaw")``.
    V : (p, p) or (p,) array or {name: value}
        Continuous measurement-noise intensity, SI (m²·s, rad²·s). Positive definite.
    calibration : (p,) array or {name: c}, optional
        Sensor gains the filter assumes, z = c·y + v (default 1).
    """
    names, Vm, cal, H = _design_common(model, measured, V, calibration)
    Qc = model.Qc
    # filter CARE is the dual of the control CARE: (A, B, Q, R) -> (Aᵀ, Hᵀ, Qc, V)
    P = sla.solve_continuous_are(model.A.T, H.T, Qc, Vm)
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(Vm, H @ P).T  # K = P Hᵀ V⁻¹
    filt = ContinuousFilter(model=model, measured=names, calibration=cal, H=H, V=Vm, P=P, K=K)
    LOG.debug("continuous filter: CARE residual %.3g (|P| %.3g)", filt.care_residual(), np.linalg.norm(P))
    return filt


def design_discrete(model: StateSpace, *, measured: Sequence[str], V, dt: float,
                    calibration=None) -> DiscreteFilter:
    """Discrete Kalman filter at sample period ``dt`` (s): Φ = e^{AΔt}, Qd (Van Loan), Rd = V/dt, DARE.

    Parameters as :func:`design_continuous`; ``dt`` in s, > 0.
    """
    dt = _check_dt(dt)
    names, Vm, cal, H = _design_common(model, measured, V, calibration)
    Phi, Qd = model.discretize(dt)
    Rd = Vm / dt
    P = sla.solve_discrete_are(Phi.T, H.T, Qd, Rd)
    P = 0.5 * (P + P.T)
    S = H @ P @ H.T + Rd
    K = sla.solve(S, H @ P, assume_a="pos").T
    IKH = np.eye(model.n_states) - K @ H
    P_post = IKH @ P @ IKH.T + K @ Rd @ K.T
    X = model.stationary_covariance()
    return DiscreteFilter(model=model, measured=names, calibration=cal, H=H, V=Vm, dt=dt, Phi=Phi, Qd=Qd,
                          Rd=Rd, P_prior=P, K=K, P_post=0.5 * (P_post + P_post.T), X=X)


def design_filter(model: StateSpace, *, measured: Sequence[str], V, dt: float | None = None,
                  calibration=None) -> ContinuousFilter | DiscreteFilter:
    """:func:`design_continuous` when ``dt`` is None, else :func:`design_discrete`."""
    if dt is None:
        return design_continuous(model, measured=measured, V=V, calibration=calibration)
    return design_discrete(model, measured=measured, V=V, dt=dt, calibration=calibration)


# ---------------------------------------------------------------------------- pure core
def kf_predict(x: np.ndarray, P: np.ndarray, Phi: np.ndarray, Qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One prediction step: (Φ x, Φ P Φᵀ + Qd). Shapes x (n,), P (n, n). Inputs are not modified."""
    return Phi @ x, Phi @ P @ Phi.T + Qd


@dataclass(frozen=True)
class UpdateResult:
    """Result of :func:`kf_update`. ``innovation`` (p,) and ``S`` (p, p) carry NaN for skipped channels."""

    x: np.ndarray
    P: np.ndarray
    innovation: np.ndarray
    S: np.ndarray
    nis: float
    loglik: float
    used: np.ndarray


def kf_update(x: np.ndarray, P: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray) -> UpdateResult:
    """Measurement update with NaN-channel skipping, Joseph form (as filterpy's ``update``).

    Parameters
    ----------
    x : (n,) prior state;  P : (n, n) prior covariance
    z : (p,) measurement; NaN marks a missing channel (skipped); ±inf is an error
    H : (p, n) measurement matrix;  R : (p, p) measurement-noise covariance (discrete)
    """
    z = np.asarray(z, dtype=float)
    p = H.shape[0]
    if z.shape != (p,):
        raise EstimationError(f"z must have shape ({p},), got {z.shape}")
    if np.any(np.isinf(z)):
        raise EstimationError(f"z has an infinite entry: {z.tolist()} (use NaN for a missing sample)")
    used = ~np.isnan(z)
    n_used = int(used.sum())
    if n_used == 0:
        return UpdateResult(x.copy(), P.copy(), np.full(p, np.nan), np.full((p, p), np.nan), float("nan"), 0.0, used)
    if n_used == p:  # common case: no fancy indexing
        Hs, Rs, zs = H, R, z
    else:
        Hs, Rs, zs = H[used], R[np.ix_(used, used)], z[used]
    nu = zs - Hs @ x
    PHt = P @ Hs.T
    S = Hs @ PHt + Rs
    # small dense matrices: numpy's LAPACK calls have less overhead than scipy's wrappers here
    Lc = np.linalg.cholesky(S)  # raises LinAlgError if S is not positive definite
    Sinv = np.linalg.inv(S)
    K = PHt @ Sinv
    x_new = x + K @ nu
    IKH = np.eye(P.shape[0]) - K @ Hs
    P_new = IKH @ P @ IKH.T + K @ Rs @ K.T
    nis = float(nu @ Sinv @ nu)
    logdet = 2.0 * float(np.log(np.diag(Lc)).sum())
    ll = -0.5 * (nis + logdet + n_used * _LOG2PI)
    if n_used == p:
        innov, S_full = nu, S
    else:
        innov = np.full(p, np.nan)
        S_full = np.full((p, p), np.nan)
        innov[used] = nu
        S_full[np.ix_(used, used)] = S
    return UpdateResult(x_new, P_new, innov, S_full, nis, ll, used)


# ---------------------------------------------------------------------------- whole records
@dataclass(frozen=True, eq=False)
class FilterRun:
    """A filtered record.

    Attributes
    ----------
    x : (N, n) posterior state estimates x̂_k.
    P_diag : (N, n) diagonal of the posterior covariance.
    P : (N, n, n) or None, the full posterior covariance when ``store_P=True``.
    output_var : (N, n_outputs) diag(C P_k Cᵀ) for every output of the model.
    innovations : (N, p) z_k − H x̂_k⁻ (NaN where a channel was missing).
    S : (N, p, p) innovation covariance (NaN rows/columns where missing).
    nis : (N,) normalised innovation squared (NaN where nothing was measured).
    n_used : (N,) channels used per step (the NIS's degrees of freedom).
    loglik : (N,) Gaussian log-likelihood of each step's innovation.
    """

    design: DiscreteFilter
    mode: FilterMode
    x: np.ndarray
    P_diag: np.ndarray
    P: np.ndarray | None
    output_var: np.ndarray
    innovations: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    n_used: np.ndarray
    loglik: np.ndarray

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.design.model.state_names

    @property
    def total_loglik(self) -> float:
        return float(np.sum(self.loglik))

    def outputs(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Estimated outputs C x̂ (N, k) for the named outputs (default all)."""
        C = self.design.model.C if names is None else self.design.model.output_rows(names)
        return self.x @ C.T

    def output_sigma(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Filter σ of the named outputs per step (N, k), SI."""
        names = self.design.model.output_names if names is None else tuple(names)
        idx = [self.design.model.output_index(nm) for nm in names]
        return np.sqrt(np.maximum(self.output_var[:, idx], 0.0))


def _check_record(z, p: int) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    if z.ndim == 1 and p == 1:
        z = z[:, None]
    if z.ndim != 2 or z.shape[1] != p:
        raise EstimationError(f"measurements must have shape (n_samples, {p}), got {z.shape}")
    if np.any(np.isinf(z)):
        k, j = np.argwhere(np.isinf(z))[0]
        raise EstimationError(f"measurements have an infinite value at sample {k}, channel {j}: {z[k, j]} "
                              f"(use NaN to mark a missing sample)")
    return z


def run_filter(design: DiscreteFilter, z, *, mode: FilterMode | str = FilterMode.TIME_VARYING,
               x0=None, P0=None, store_P: bool = False, block: int = 64, vectorised: bool = True) -> FilterRun:
    """Filter a whole record sampled every ``design.dt`` s.

    Parameters
    ----------
    design : DiscreteFilter
    z : (N, p) array
        Measurements (SI) of ``design.measured`` at t_k = k·dt; NaN = missing sample.
    mode : FilterMode or "time-varying" | "steady"
        Time-varying: P propagated from P0. Steady: constant DARE gain; a step with a missing
        channel uses the gain of the observed subset computed from the steady prior. With no
        missing samples the steady path is vectorised (:func:`linear_recurrence`).
    x0 : (n,) prior mean at t_0 (default 0, the stationary mean).
    P0 : (n, n) prior covariance at t_0 (default the stationary covariance X; steady mode ignores it).
    store_P : keep the full (N, n, n) covariance.
    block : block length of the vectorised steady path.
    vectorised : False forces the per-step loop in steady mode (the reference the fast path is tested against).
    """
    if not isinstance(design, DiscreteFilter):
        raise EstimationError(f"run_filter needs a DiscreteFilter (design_discrete), got {type(design).__name__}")
    try:
        mode = FilterMode(mode)
    except ValueError:
        raise EstimationError(f"mode must be one of {[m.value for m in FilterMode]}, got {mode!r}") from None
    model = design.model
    n, p = model.n_states, design.H.shape[0]
    z = _check_record(z, p)
    N = z.shape[0]
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise EstimationError(f"x0 must be a finite vector of shape ({n},), got shape {x0.shape}")
    if P0 is None:
        P0 = design.X
    P0 = np.asarray(P0, dtype=float)
    if P0.shape != (n, n) or not np.all(np.isfinite(P0)):
        raise EstimationError(f"P0 must be a finite ({n}, {n}) matrix, got shape {P0.shape}")
    missing = np.isnan(z)
    if mode is FilterMode.STEADY and vectorised and not missing.any():
        return _run_steady_fast(design, z, x0, store_P, block)

    C = model.C
    xs = np.empty((N, n))
    Pd = np.empty((N, n))
    Pfull = np.empty((N, n, n)) if store_P else None
    ovar = np.empty((N, model.n_outputs))
    innov = np.empty((N, p))
    S_all = np.empty((N, p, p))
    nis = np.empty(N)
    nused = np.empty(N, dtype=int)
    ll = np.empty(N)
    x, P = x0.copy(), P0.copy()
    # C-contiguous copies: a small mat-vec with a transposed-layout operand costs twice as much
    Phi, Qd, H, Rd = (np.ascontiguousarray(a) for a in (design.Phi, design.Qd, design.H, design.Rd))
    PhiT, HT, eye = Phi.T.copy(), H.T.copy(), np.eye(n)
    complete = ~missing.any(axis=1)
    # P_k goes to a chunk buffer; its diagonal and diag(C P Cᵀ) are taken per chunk, not per step
    chunk = 256
    Pbuf = None if store_P else np.empty((min(chunk, max(N, 1)), n, n))
    if mode is FilterMode.STEADY:
        K_ss, P_ss, S_ss = design.steady_gain(np.ones(p, dtype=bool))
        K_ss = np.ascontiguousarray(K_ss)
    for k in range(N):
        if mode is FilterMode.TIME_VARYING:
            if k > 0:
                x, P = Phi @ x, Phi @ P @ PhiT + Qd  # kf_predict, inlined
            if complete[k]:
                # kf_update for a complete sample, inlined (speed, see bench/bench_filter.py): the same
                # Joseph-form arithmetic, with LAPACK's Cholesky called directly instead of cholesky + inv
                # (numpy's wrappers cost ~5 µs each at p <= 3, more than the arithmetic)
                PHt = P @ HT
                S = H @ PHt + Rd
                L, info = _dpotrf(S, lower=1, clean=0)
                if info != 0:
                    raise EstimationError(f"innovation covariance is not positive definite at sample {k}")
                Kt, _ = _dpotrs(L, PHt.T, lower=1)
                K = Kt.T
                nu = z[k] - H @ x
                x = x + K @ nu
                IKH = eye - K @ H
                P = IKH @ P @ IKH.T + K @ Rd @ K.T
                innov[k], S_all[k], nused[k] = nu, S, p  # NIS and log-likelihood: batched after the loop
            else:
                r = kf_update(x, P, z[k], H, Rd)
                x, P = r.x, r.P
                innov[k], S_all[k], nis[k], ll[k] = r.innovation, r.S, r.nis, r.loglik
                nused[k] = np.count_nonzero(r.used)
        elif complete[k]:  # steady gain, complete sample: the DARE gain; NIS batched after the loop
            if k > 0:
                x = Phi @ x
            nu = z[k] - H @ x
            x = x + K_ss @ nu
            innov[k], S_all[k], nused[k] = nu, S_ss, p
            P = P_ss
        else:  # steady gain for the observed subset
            if k > 0:
                x = Phi @ x
            used = ~missing[k]
            innov[k] = np.nan
            S_all[k] = np.nan
            nused[k] = used.sum()
            if used.any():
                K, P, S = design.steady_gain(used)
                nu = z[k, used] - H[used] @ x
                x = x + K @ nu
                w = np.linalg.solve(S, nu)
                nis[k] = nu @ w
                ll[k] = -0.5 * (nis[k] + np.linalg.slogdet(S)[1] + used.sum() * _LOG2PI)
                innov[k, used] = nu
                S_all[k][np.ix_(used, used)] = S
            else:
                P = design.P_prior
                nis[k], ll[k] = np.nan, 0.0
        xs[k] = x
        if store_P:
            Pfull[k] = P
        else:
            Pbuf[k % chunk] = P
            if k % chunk == chunk - 1 or k == N - 1:
                lo = k - k % chunk
                _covariance_summaries(Pbuf[:k - lo + 1], C, Pd[lo:k + 1], ovar[lo:k + 1])
    if store_P:
        for lo in range(0, N, chunk):
            _covariance_summaries(Pfull[lo:lo + chunk], C, Pd[lo:lo + chunk], ovar[lo:lo + chunk])
    if complete.any():
        nu, S = innov[complete], S_all[complete]
        Lc = np.linalg.cholesky(S)  # batched; each S was factorised in the loop already
        q = np.einsum("ij,ij->i", nu, np.linalg.solve(S, nu[:, :, None])[:, :, 0])
        nis[complete] = q
        ll[complete] = -0.5 * (q + 2.0 * np.log(np.diagonal(Lc, axis1=1, axis2=2)).sum(axis=1) + p * _LOG2PI)
    return FilterRun(design=design, mode=mode, x=xs, P_diag=Pd, P=Pfull, output_var=ovar, innovations=innov,
                     S=S_all, nis=nis, n_used=nused, loglik=ll)


def _covariance_summaries(Ps: np.ndarray, C: np.ndarray, diag_out: np.ndarray, ovar_out: np.ndarray) -> None:
    """diag(P_k) and diag(C P_k Cᵀ) for a block of covariances Ps (b, n, n), written into the outputs."""
    diag_out[:] = np.diagonal(Ps, axis1=1, axis2=2)
    ovar_out[:] = np.einsum("bkn,kn->bk", C @ Ps, C)  # (a 3-operand einsum is ~50x slower here)


def _run_steady_fast(design: DiscreteFilter, z: np.ndarray, x0: np.ndarray, store_P: bool, block: int) -> FilterRun:
    """Vectorised steady-gain filter over a complete record (no NaN)."""
    model = design.model
    n, p = model.n_states, design.H.shape[0]
    N = z.shape[0]
    H, K, Phi = design.H, design.K, design.Phi
    xs = np.empty((N, n))
    if N:
        xs[0] = x0 + K @ (z[0] - H @ x0)
        if N > 1:
            xs[1:] = linear_recurrence(F=design.F, B=K, u=z[1:], x_init=xs[0], block=block)
    prior = np.empty((N, n))
    if N:
        prior[0] = x0
        prior[1:] = xs[:-1] @ Phi.T
    innov = z - prior @ H.T
    S = H @ design.P_prior @ H.T + design.Rd
    cf = sla.cho_factor(S)
    Sinv = sla.cho_solve(cf, np.eye(p))  # one constant S: invert once, then a (N, p) product
    nis = np.einsum("ij,ij->i", innov @ Sinv, innov)
    logdet = 2.0 * float(np.sum(np.log(np.diag(cf[0]))))
    ll = -0.5 * (nis + logdet + p * _LOG2PI)
    P = design.P_post
    ovar = np.broadcast_to(np.einsum("ij,jk,ik->i", model.C, P, model.C), (N, model.n_outputs))
    return FilterRun(design=design, mode=FilterMode.STEADY, x=xs,
                     P_diag=np.broadcast_to(np.diag(P), (N, n)),
                     P=np.broadcast_to(P, (N, n, n)) if store_P else None, output_var=ovar,
                     innovations=innov, S=np.broadcast_to(S, (N, p, p)), nis=nis,
                     n_used=np.full(N, p), loglik=ll)


# ---------------------------------------------------------------------------- consistency scores
def nees(x_true: np.ndarray, x_hat: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Normalised estimation error squared e_kᵀ P_k⁻¹ e_k per step.

    x_true, x_hat : (N, n); P : (n, n) (steady) or (N, n, n). Returns (N,).
    """
    x_true = np.asarray(x_true, dtype=float)
    x_hat = np.asarray(x_hat, dtype=float)
    if x_true.shape != x_hat.shape or x_true.ndim != 2:
        raise EstimationError(f"x_true and x_hat must both be (N, n), got {x_true.shape} and {x_hat.shape}")
    e = x_true - x_hat
    P = np.asarray(P, dtype=float)
    if P.ndim == 2:
        cf = sla.cho_factor(P)
        return np.einsum("ij,ij->i", e, sla.cho_solve(cf, e.T).T)
    if P.shape != (e.shape[0], e.shape[1], e.shape[1]):
        raise EstimationError(f"P must be (n, n) or (N, n, n) = {(e.shape[0], e.shape[1], e.shape[1])}, got {P.shape}")
    return np.einsum("ij,ij->i", e, np.linalg.solve(P, e[:, :, None])[:, :, 0])


def chi2_mean_band(*, dof: int, n_samples: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided band for the mean of ``n_samples`` independent χ²(dof) values.

    N·mean ~ χ²(N·dof), so the band is χ²⁻¹((1∓c)/2; N·dof)/N. For correlated samples use
    the number of independent samples (record length / correlation time) for ``n_samples``.
    """
    from scipy.stats import chi2
    if dof < 1 or n_samples < 1:
        raise EstimationError(f"dof and n_samples must be >= 1, got dof={dof}, n_samples={n_samples}")
    a = (1.0 - confidence) / 2.0
    k = dof * n_samples
    return float(chi2.ppf(a, k) / n_samples), float(chi2.ppf(1.0 - a, k) / n_samples)
