"""A thin stateful Kalman filter for sample-by-sample (real-time) use.

The time-varying form is the pure core's :func:`~shipcast.estimation.kalman.core.kf_predict` and
:func:`~shipcast.estimation.kalman.core.kf_update` (with the exact Φ, Qd, Rd of a
:class:`~shipcast.estimation.kalman.DiscreteFilter`; a missing channel is skipped); filterpy's
``KalmanFilter`` is its cross-check in the tests. The steady form holds the constant DARE gain. For
whole records use :func:`~shipcast.estimation.kalman.run_filter`, whose steady path is vectorised.
"""

from __future__ import annotations

import logging

import numpy as np
from .core import EstimationError, FilterMode, kf_predict, kf_update
from .design import DiscreteFilter

LOG = logging.getLogger(__name__)

__all__ = ["OnlineKalmanFilter"]


class OnlineKalmanFilter:
    """Stateful filter: call :meth:`step` with each measurement vector.

    Parameters
    ----------
    design : DiscreteFilter
        From :func:`design_discrete`.
    mode : FilterMode or str
        ``"time-varying"`` (:func:`kf_predict` + :func:`kf_update`) or ``"steady"`` (constant gain).
    x0 : (n,) initial prior mean (default 0).
    P0 : (n, n) initial prior covariance (default the stationary covariance X).

    After each :meth:`step`: ``x`` (n,) posterior, ``P`` (n, n), ``innovation`` (p,) with NaN for
    skipped channels, ``S`` (k, k) for the k used channels, ``nis``, ``loglik``.
    """

    def __init__(self, design: DiscreteFilter, *, mode: FilterMode | str = FilterMode.TIME_VARYING,
                 x0=None, P0=None):
        if not isinstance(design, DiscreteFilter):
            raise EstimationError(f"design must be a DiscreteFilter, got {type(design).__name__}")
        self.design = design
        self.mode = FilterMode(mode)
        n, p = design.model.n_states, design.H.shape[0]
        self._n, self._p = n, p
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        if x0.shape != (n,):
            raise EstimationError(f"x0 must have shape ({n},), got {x0.shape}")
        P0 = design.X if P0 is None else np.asarray(P0, dtype=float)
        if P0.shape != (n, n):
            raise EstimationError(f"P0 must have shape ({n}, {n}), got {P0.shape}")
        self._x = x0.copy()
        self._P = P0.copy() if self.mode is FilterMode.TIME_VARYING else design.P_prior.copy()
        self.k = 0
        self.innovation = np.full(p, np.nan)
        self.S = np.empty((0, 0))
        self.nis = float("nan")
        self.loglik = 0.0

    @property
    def x(self) -> np.ndarray:
        return self._x.copy()

    @property
    def P(self) -> np.ndarray:
        return self._P.copy()

    def step(self, z) -> np.ndarray:
        """Process one sample z (p,) (NaN = missing channel); returns the posterior x̂ (n,)."""
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self._p,):
            raise EstimationError(f"z must have shape ({self._p},), got {z.shape}")
        if np.any(np.isinf(z)):
            raise EstimationError(f"z has an infinite entry at sample {self.k}: {z.tolist()} (NaN marks a missing sample)")
        d = self.design
        if self.k > 0:
            if self.mode is FilterMode.TIME_VARYING:
                self._x, self._P = kf_predict(self._x, self._P, d.Phi, d.Qd)
            else:
                self._x = d.Phi @ self._x
        used = ~np.isnan(z)
        self.innovation = np.full(self._p, np.nan)
        if used.any():
            if self.mode is FilterMode.TIME_VARYING:
                r = kf_update(self._x, self._P, z, d.H, d.Rd)
                self._x, self._P = r.x, r.P
                nu, S = r.innovation[used], r.S[np.ix_(used, used)]
            else:
                K, P, S = d.steady_gain(used)
                nu = z[used] - d.H[used] @ self._x
                self._x = self._x + K @ nu
                self._P = P.copy()
            self.innovation[used] = nu
            self.S = np.array(S)
            self.nis = float(nu @ np.linalg.solve(S, nu))
            self.loglik = float(-0.5 * (self.nis + np.linalg.slogdet(S)[1] + used.sum() * np.log(2 * np.pi)))
        else:
            self.S, self.nis, self.loglik = np.empty((0, 0)), float("nan"), 0.0
            if self.mode is FilterMode.STEADY:
                self._P = d.P_prior.copy()
        self.k += 1
        return self.x

    def run(self, z) -> np.ndarray:
        """Step through a record z (N, p); returns the posterior states (N, n) (preallocated)."""
        z = np.asarray(z, dtype=float)
        if z.ndim != 2 or z.shape[1] != self._p:
            raise EstimationError(f"z must have shape (N, {self._p}), got {z.shape}")
        out = np.empty((z.shape[0], self._n))
        for k in range(z.shape[0]):
            out[k] = self.step(z[k])
        return out
