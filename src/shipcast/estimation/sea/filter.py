"""The one Kalman filter of ``adaptive-kf``: :class:`SeaFilter`, steady or time-varying, with :meth:`~SeaFilter.update`
(one sample) and :meth:`~SeaFilter.run` (a block of complete samples in steady state), which the per-sample path and
the batch path of :class:`~shipcast.estimation.sea.estimator.AdaptiveKF` both call: one state machine.

* Steady state, complete sample: the design's constant gain, x̂ = Φx̂ + K(z − HΦx̂).
* A missing channel (NaN) leaves the steady gain: the covariance restarts from the steady posterior and is
  propagated and updated by the pure core (:func:`~shipcast.estimation.kalman.core.kf_update`, Joseph form) over
  the channels measured; it returns to the steady gain when it has converged back to the steady one.
* :meth:`~SeaFilter.run` is the steady recursion in its posterior form x̂_k = F x̂_{k−1} + K z_k (F = (I − KH)Φ), one
  16×16 mat-vec a sample; the innovations and NIS are then one matrix product each.
* :meth:`~SeaFilter.bad_values` marks the values that are not measurements (±inf, or beyond
  :data:`OUTLIER_SIGMAS` of the channel's stationary σ): the estimator takes them as missing, so that no such value
  reaches the state; a state that still becomes non-finite raises
  :class:`~shipcast.estimation.kalman.core.FilterStateError` (:func:`~shipcast.estimation.kalman.core.check_state`).
* :meth:`~SeaFilter.redesign` re-filters the last samples with a new design's steady gain, so that the state is the
  new model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...linear.statespace import StateSpace
from ..kalman import DiscreteFilter, check_state, design_discrete, kf_update, prior_after_s
from .model import SeaTheta

__all__ = ["SteadyDesign", "SeaFilter", "OUTLIER_SIGMAS"]

#: a channel's value beyond this many of its stationary σ (√(H X Hᵀ + R), the model's whole motion plus the noise)
#: is no measurement: P(|N(0, 1)| > 10⁶) is 0 in double precision, and a sea, drift or offset that large against
#: the model (a sea 10⁶ times the filter's Hs) is no sea; what gives it is a sensor's overflow code, a corrupted row
#: or a value in the wrong unit.  Far above any model mismatch the filter is meant to follow (σ ratios of a few to
#: a few hundred), far below the values whose squares overflow (~1e154).
OUTLIER_SIGMAS = 1.0e6


@dataclass(frozen=True, eq=False)
class SteadyDesign:
    """One steady-state filter at a sea θ (SI): the model, its discrete filter, and the precomputed products the
    per-sample step needs."""

    theta: SeaTheta
    model: StateSpace
    filt: DiscreteFilter
    F: np.ndarray  # (I − K H) Φ
    Sinv: np.ndarray
    Sdiag_inv: np.ndarray  # 1 / diag(S)
    C_out: np.ndarray  # (k_dofs, n) output rows of the estimated DOFs
    out_var: np.ndarray  # (k_dofs,) diag(C P_post Cᵀ)
    amp: np.ndarray  # (p,) S_cc / (H P⁻ Hᵀ)_cc: an innovation ratio r means a prior error 1 + (r − 1)·amp larger
    z_limit: np.ndarray  # (p,) SI: OUTLIER_SIGMAS × the channel's stationary σ √(H X Hᵀ + R)_cc
    prior_after_s: float  # s: the model's memory, past which the prediction is the prior (kalman.prior_after_s)

    @classmethod
    def build(cls, theta: SeaTheta, model: StateSpace, *, channels: Sequence[str], dofs: Sequence[str],
              noise_variance: np.ndarray, dt_s: float) -> "SteadyDesign":
        """The steady filter of ``model`` (the sea model at ``theta``) measuring ``channels`` with discrete noise
        variances ``noise_variance`` (p,) SI² at the sample period ``dt_s`` s; ``dofs`` the estimated motions."""
        filt = design_discrete(model, measured=tuple(channels), V=np.diag(noise_variance * dt_s), dt=dt_s)
        K, Pp, S = filt.steady_gain(np.ones(len(channels), dtype=bool))
        C_out = model.output_rows(tuple(dofs))
        return cls(theta=theta, model=model, filt=filt, F=np.ascontiguousarray(filt.F), Sinv=np.linalg.inv(S),
                   Sdiag_inv=1.0 / np.diag(S), C_out=C_out,
                   out_var=np.einsum("kn,nm,km->k", C_out, filt.P_post, C_out),
                   amp=np.diag(S) / np.maximum(np.diag(S) - np.diag(filt.Rd), 1e-300 * np.diag(S)),
                   z_limit=OUTLIER_SIGMAS * np.sqrt(np.einsum("pn,nm,pm->p", filt.H, filt.X, filt.H)
                                                    + np.diag(filt.Rd)),
                   prior_after_s=prior_after_s(model.A))


class SeaFilter:
    """The filter's state: x̂ (n,), P (n, n) and whether the steady gain is in use, for the current
    :class:`SteadyDesign` (replaced by :meth:`redesign`).  Starts at x̂ = 0 with the stationary covariance (the
    prior, which the first sample updates without a prediction), as after :meth:`reset`."""

    def __init__(self, design: SteadyDesign):
        self.design = design
        self.n_seen = 0
        self.reset()

    def reset(self) -> None:
        """Back to the prior: x̂ = 0 and the stationary covariance X, the next sample updating it directly."""
        self.x = np.zeros(self.design.model.n_states)
        self._P = self.design.filt.X.copy()
        self.steady = False
        self._at_prior = True

    @property
    def P(self) -> np.ndarray:
        """The posterior covariance (n, n): the design's steady one in steady state (read-only: not a copy)."""
        return self.design.filt.P_post if self.steady else self._P

    def bad_values(self, Z: np.ndarray) -> np.ndarray:
        """The values of ``Z`` (…, p) SI that are not measurements, bool (…, p): ±inf, or beyond the design's
        ``z_limit`` (:data:`OUTLIER_SIGMAS`); NaN (missing) is not bad."""
        with np.errstate(invalid="ignore"):
            return np.abs(Z) > self.design.z_limit

    def update(self, z: np.ndarray, complete: bool):
        """One measurement vector ``z`` (p,) SI (NaN = missing; ``complete``: none is).  Returns (nis, used,
        row, u2): the NIS (NaN when nothing was measured), the used-channel mask (p,) bool, the sample to keep
        for the sea fit (the missing channels imputed with the prediction) and, on the steady gain, ν²/S per
        channel (p,) (else None)."""
        d = self.design
        f = d.filt
        x_prior = self.x if self._at_prior else f.Phi @ self.x
        zp = f.H @ x_prior
        nis = math.nan
        u2 = None
        if self.steady and complete:
            nu = z - zp
            self.x = x_prior + f.K @ nu
            nis = float(nu @ d.Sinv @ nu)
            u2 = nu * nu * d.Sdiag_inv
            used, row = None, z
        else:
            used = ~np.isnan(z)
            if self.steady:  # leaving the steady gain: the covariance restarts from the steady one
                self._P = f.P_post.copy()
                self.steady = False
            P = self._P if self._at_prior else f.Phi @ self._P @ f.Phi.T + f.Qd
            if used.any():
                r = kf_update(x_prior, P, z, f.H, f.Rd)
                self.x, Pn, nis = r.x, r.P, r.nis
            else:
                self.x, Pn = x_prior, P
            self._P = 0.5 * (Pn + Pn.T)
            if complete and np.linalg.norm(self._P - f.P_post) <= 1e-6 * np.linalg.norm(f.P_post):
                self.steady = True
            row = np.where(used, z, zp)
        if not math.isfinite(float(self.x.sum())):
            check_state(self.x, None, where=f"sample {self.n_seen}")
        self.n_seen += 1
        self._at_prior = False
        return nis, used, row, u2

    def run(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """L complete samples ``Z`` (L, p) on the steady gain (the filter must be steady, past its first sample):
        the posterior states X (L, n), the NIS (L,) and ν²/S per channel (L, p), as L calls of :meth:`update`
        give them to round-off (F x + K z against Φx + K(z − HΦx))."""
        d = self.design
        f = d.filt
        L = Z.shape[0]
        KZ = Z @ f.K.T
        X = np.empty((L, f.K.shape[0]))
        x = self.x
        F = d.F
        for k in range(L):
            x = F @ x + KZ[k]
            X[k] = x
        if not np.isfinite(x).all():  # a non-finite state stays so under the recursion: the last one tells
            k = int(np.flatnonzero(~np.isfinite(X).all(axis=1))[0])
            check_state(X[k], None, where=f"sample {self.n_seen + k}")
        Xprev = np.vstack([self.x[None], X[:-1]])
        nu = Z - (Xprev @ f.Phi.T) @ f.H.T
        nis = np.einsum("lp,pq,lq->l", nu, d.Sinv, nu)
        self.x = x
        self.n_seen += L
        return X, nis, nu * nu * d.Sdiag_inv[None]

    def redesign(self, design: SteadyDesign, Z: np.ndarray) -> tuple[np.ndarray, int] | None:
        """Switch to ``design`` and re-filter the last samples ``Z`` (m, p, complete: imputed) with its steady
        gain, so that the state is the new model's: a short loop (the block recurrence's set-up costs more than it
        saves at a few hundred steps).  Returns the new design's mean ν²/S per channel (p,) over the second half
        of ``Z`` and its number of samples (the first half is the state's transient from x̂ = K z₀), or None
        when ``Z`` is too short."""
        self.design = design
        f = design.filt
        F, K = design.F, f.K
        KZ = Z @ K.T
        X = np.empty((Z.shape[0], F.shape[0]))
        x = X[0] = KZ[0]
        for k in range(1, Z.shape[0]):
            x = X[k] = F @ x + KZ[k]
        self.x = x
        self._P = f.P_post.copy()
        self.steady = True
        self._at_prior = False
        h = Z.shape[0] // 2
        if h < 2:
            return None
        nu = Z[h:] - X[h - 1:-1] @ (f.H @ f.Phi).T
        return np.mean(nu * nu * design.Sdiag_inv[None], axis=0), Z.shape[0] - h
