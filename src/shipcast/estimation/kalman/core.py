"""The pure Kalman core (report chapter 4, Appendix 3): one prediction, one measurement update in Joseph
form, and the consistency scores.  Every filter in shipcast updates through :func:`kf_update` or, where it
already holds the gain, :func:`joseph_covariance`.

* :func:`kf_predict`, :func:`kf_update` — pure functions; a NaN in a channel skips that channel's update only.
* :func:`joseph_covariance` — (I − K H) P (I − K H)ᵀ + K R Kᵀ: the posterior covariance for any gain K,
  symmetric and positive semi-definite by construction.
* :func:`nees`, :func:`chi2_mean_band` — consistency scores.
* :func:`prior_after_s` — the gap after which the exact prediction of a stable model is its prior (x = 0, the
  stationary covariance X): a filter resets to it there instead of predicting over the gap.
* :func:`check_state` — the state and covariance must stay finite: a filter never carries a NaN or ±inf
  forward (:class:`FilterStateError`, naming the sample, instead of NaN outputs for the rest of a record).

All quantities SI.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ...measures import chi2_mean_band  # the one definition; re-exported here

__all__ = ["EstimationError", "FilterStateError", "check_state", "prior_after_s", "PRIOR_DECAYS", "FilterMode",
           "UpdateResult", "kf_predict", "kf_update", "joseph_covariance", "nees",
           "chi2_mean_band"]

_LOG2PI = math.log(2.0 * math.pi)

class EstimationError(ValueError):
    """Bad input to a filter, predictor or covariance analysis."""


class FilterStateError(EstimationError):
    """A filter's state or covariance became non-finite (an overflow, or a non-finite input that got through)."""


def check_state(x: np.ndarray, P: np.ndarray | None, *, where: str) -> None:
    """Raise :class:`FilterStateError` naming ``where`` (e.g. ``"sample 12"``) unless the state ``x`` (n,) — or
    a block of states (N, n) — and the covariance ``P`` (n, n) (or None) are finite."""
    if not np.isfinite(x).all() or (P is not None and not np.isfinite(P).all()):
        what = "state" if not np.isfinite(x).all() else "covariance"
        raise FilterStateError(f"Kalman filter: the {what} became non-finite at {where} (a measurement too "
                               "large for the model, or a non-finite input); the filter cannot go on from it")


#: a gap of more than this many times the slowest decay time 1 / min(−Re λ(A)) leaves e^{AΔt} below
#: e^{−36} ≈ 2e-16, under double round-off: the exact prediction over it is the prior (x = 0, P = X)
PRIOR_DECAYS = 36.0


def prior_after_s(A: np.ndarray) -> float:
    """The gap (s) after which the prediction of the model ẋ = A x + w (A (n, n), 1/s) from any state is its prior
    to round-off: :data:`PRIOR_DECAYS` slowest decay times; inf where A does not decay."""
    decay = -float(np.max(np.linalg.eigvals(A).real))
    return PRIOR_DECAYS / decay if decay > 0 else math.inf


class FilterMode(str, enum.Enum):
    """How :func:`run_filter` propagates the covariance."""

    TIME_VARYING = "time-varying"  #: covariance propagated every step (initial P0 -> DARE)
    STEADY = "steady"  #: constant steady-state gain from the DARE


def kf_predict(x: np.ndarray, P: np.ndarray, Phi: np.ndarray, Qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One prediction step: (Φ x, Φ P Φᵀ + Qd). Shapes x (n,), P (n, n). Inputs are not modified."""
    return Phi @ x, Phi @ P @ Phi.T + Qd


@dataclass(frozen=True)
class UpdateResult:
    """Result of :func:`kf_update`. ``innovation`` (p,) and ``S`` (p, p) carry NaN for skipped channels;
    ``K`` (n, k) is the gain of the k channels used (None when none was)."""

    x: np.ndarray
    P: np.ndarray
    innovation: np.ndarray
    S: np.ndarray
    nis: float
    loglik: float
    used: np.ndarray
    K: np.ndarray | None = None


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
    P_new = joseph_covariance(P, K, Hs, Rs)
    check_state(x_new, P_new, where="an update")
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
    return UpdateResult(x_new, P_new, innov, S_full, nis, ll, used, K)


def joseph_covariance(P: np.ndarray, K: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The Joseph-form posterior covariance (I − K H) P (I − K H)ᵀ + K R Kᵀ (n, n) of the prior ``P`` (n, n)
    updated with gain ``K`` (n, p) through ``H`` (p, n) and measurement noise ``R`` (p, p).  Valid for any K
    (the optimal one gives the usual (I − K H) P), and symmetric positive semi-definite by construction."""
    IKH = -(K @ H)
    IKH.flat[::IKH.shape[0] + 1] += 1.0  # I − K H without building I: the same bits, 1 − v = 1 + (−v)
    return IKH @ P @ IKH.T + K @ R @ K.T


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


