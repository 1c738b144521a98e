"""Sample-at-a-time estimation and prediction: :class:`OnlinePredictor` wraps any protocol estimator.

Push one sample at a time (time s, measurement vector SI with NaN for a dropout); get back the
estimate and the forecasts at the horizons asked for, with σ where the estimator gives one, the
age of the newest sample used (s: 0 when the pushed sample held a value, else the time since the
last one that did) and the estimator's integrity flag where it has one (``Estimate.extras["integrity"]``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .protocol import Estimate, Estimator, EstimatorContext, EstimatorError, EstimatorInfo, Forecast

LOG = logging.getLogger(__name__)

__all__ = ["OnlinePredictor", "OnlineOutput"]


@dataclass(frozen=True, eq=False)
class OnlineOutput:
    """One pushed sample's result: ``t_s``; ``estimate`` (means (k,), σ); ``forecast`` at the horizons
    (mean (H, k), σ (H, k) or None); ``age_s``; ``integrity`` (None where the estimator has none)."""

    t_s: float
    estimate: Estimate
    forecast: Forecast
    age_s: float
    integrity: float | None


class OnlinePredictor:
    """Run an estimator one sample at a time.

    Parameters
    ----------
    estimator : any object with ``start``/``update``/``predict`` (:class:`shipcast.estimation.protocol.Estimator`).
    ctx : the :class:`EstimatorContext` it is started with.
    horizons_s : (H,) prediction horizons, s, ≥ 0.
    rng : numpy Generator passed to ``start``.
    """

    def __init__(self, estimator: Estimator, ctx: EstimatorContext, *, horizons_s, rng: np.random.Generator):
        h = np.atleast_1d(np.asarray(horizons_s, dtype=float))
        if h.ndim != 1 or h.size == 0 or not np.all(np.isfinite(h)) or np.any(h < 0):
            raise EstimatorError(f"horizons must be a non-empty list of finite times >= 0 s, got {horizons_s!r}")
        self.estimator = estimator
        self.ctx = ctx
        self.horizons_s = h
        self.info: EstimatorInfo = estimator.start(ctx, rng=rng)
        self._p = len(ctx.channels)
        self._t_prev: float | None = None
        self._t_data: float | None = None

    def push(self, t_s: float, z) -> OnlineOutput:
        """One sample: time ``t_s`` (s, after the previous one), ``z`` (p,) SI in ``ctx.channels`` order."""
        t_s = float(t_s)
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (self._p,):
            raise EstimatorError(f"sample at t = {t_s:.6g} s has {z.size} values, the channels are {self._p}")
        if self._t_prev is not None and not t_s > self._t_prev:
            raise EstimatorError(f"sample at t = {t_s!r} s is not after the previous one ({self._t_prev!r} s)")
        est = self.estimator.update(t_s, z)
        fc = self.estimator.predict(self.horizons_s)
        self._t_prev = t_s
        if not np.isnan(z).all():
            self._t_data = t_s
        age = float("nan") if self._t_data is None else t_s - self._t_data
        integ = est.extras.get("integrity") if est.extras else None
        return OnlineOutput(t_s=t_s, estimate=est, forecast=fc, age_s=age,
                            integrity=None if integ is None else float(integ))
