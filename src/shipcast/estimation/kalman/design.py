"""Kalman filter design (report chapter 4).

Model (report eq 75ab): ẋ = A x + G w,  z = D H x + v,  E[w wᵀ] = W δ,  E[v vᵀ] = V δ,
with H the rows of the model's C for the measured outputs and D = diag(calibration).

* :func:`design_continuous` — steady-state continuous filter: P solves the CARE
  A P + P Aᵀ − P Hᵀ V⁻¹ H P + G W Gᵀ = 0, gain K = P Hᵀ V⁻¹, filter matrix A − K H
  (its eigenvalues are the report's Tables 4.2 and 4.5).
* :func:`design_discrete` — filter at sample period dt, discretised exactly:
  Φ = e^{AΔt}, Qd by Van Loan, Rd = V/dt (Appendix 3's V_k = V/δt). The first-order
  I + AΔt of Appendix 3 is deliberately not offered: it removes roll damping.
  The steady prior covariance solves the DARE; the steady posterior is its Joseph update
  (:func:`~shipcast.estimation.kalman.core.joseph_covariance`).

All quantities SI: V in m²·s for lengths, rad²·s for angles (a continuous intensity).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ...linear.statespace import StateSpace
from ...units import check_number
from .core import EstimationError, joseph_covariance

LOG = logging.getLogger(__name__)

__all__ = ["ContinuousFilter", "DiscreteFilter", "design_continuous", "design_discrete", "design_filter",
           "care_residual", "dare_residual"]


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
    return check_number(dt, name="dt", kind="positive", unit="s", error=EstimationError)


def _rms_by_output(filt, outputs: Sequence[str] | None) -> dict[str, float]:
    """{output: √(C P Cᵀ)_ii} for ``filt.error_covariance``, SI: the same for both filter forms."""
    names = filt.model.output_names if outputs is None else tuple(outputs)
    d = np.diag(filt.error_covariance(names))
    return {nm: float(np.sqrt(max(v, 0.0))) for nm, v in zip(names, d)}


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
        return _rms_by_output(self, outputs)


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
        return _rms_by_output(self, outputs)

    def steady_gain(self, used: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, P_post, S) from P_prior for the channel subset ``used`` (bool (p,)); cached by pattern."""
        key = bytes(np.asarray(used, dtype=bool))
        hit = self._gain_cache.get(key)
        if hit is None:
            Hs, Rs = self.H[used], self.Rd[np.ix_(used, used)]
            PHt = self.P_prior @ Hs.T
            S = Hs @ PHt + Rs
            K = sla.solve(S, PHt.T, assume_a="pos").T
            P = joseph_covariance(self.P_prior, K, Hs, Rs)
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
    P_post = joseph_covariance(P, K, H, Rd)
    X = model.stationary_covariance()
    return DiscreteFilter(model=model, measured=names, calibration=cal, H=H, V=Vm, dt=dt, Phi=Phi, Qd=Qd,
                          Rd=Rd, P_prior=P, K=K, P_post=0.5 * (P_post + P_post.T), X=X)


def design_filter(model: StateSpace, *, measured: Sequence[str], V, dt: float | None = None,
                  calibration=None) -> ContinuousFilter | DiscreteFilter:
    """:func:`design_continuous` when ``dt`` is None, else :func:`design_discrete`."""
    if dt is None:
        return design_continuous(model, measured=measured, V=V, calibration=calibration)
    return design_discrete(model, measured=measured, V=V, dt=dt, calibration=calibration)
