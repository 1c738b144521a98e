"""``long-ar``: the long-memory AR baseline, its order chosen by a held-out multi-step score.

An information criterion scores the one-step fit; a forecast at 5-10 s needs the lags that carry a
wave group's memory, and AIC on a short window of a 1-Hz record stops short of them (or, at 0.1 s, goes
long for the one-step noise).  :func:`holdout_order` chooses the order as a forecaster is judged:

* the window x (n,) is split at n_f = (1 − ``holdout_frac``)·n; every candidate order is fitted by
  least squares on x[:n_f] (nested fits on the common sample t ≥ max order, from one triangular factor of
  the largest lag matrix, as :func:`shipcast.estimation.baselines.autoregression.information_criteria`);
* each is scored on the held-out part with a rolling origin: from every origin o ≥ n_f − 1 the m-step
  forecast (eq (1) of :mod:`.autoregression`, the parameters fixed from x[:n_f]) is compared with
  x[o + m], for the steps of ``score_horizons_s``; the score is the sum over the steps of the mean squared
  error over the held-out variance (1 per step for the mean alone);
* the chosen order is the lowest whose score is within ``tolerance`` (relative) of the best, and it is
  refitted on the whole window (:func:`shipcast.estimation.baselines.autoregression.fit_ar_order`).

The candidates are order 0 (the mean) and a geometric grid up to ``max_lag_s`` of lags (60 s by default:
five periods of a 12-s swell), capped at ``max_order`` samples (the factor's cost grows as P³ and the score's as n·P: at 0.1-s
sampling the cap of 240 samples, 24 s, binds).  Everything else (the fit window, refits, dropouts, gaps,
the estimate and the σ) is :class:`shipcast.estimation.baselines.ARPredictor`'s.
"""

from __future__ import annotations

import logging
from typing import Literal, Sequence

import numpy as np
import scipy.linalg as sla
from numpy.lib.stride_tricks import sliding_window_view

from ...conventions import ShipcastError
from .autoregression import TRENDS, ARFit, fit_ar_order, forecast_rows, lag_gram
from .estimators import ARPredictor
from ..protocol import EstimatorContext, EstimatorError, EstimatorInfo, positive_param

LOG = logging.getLogger(__name__)

__all__ = ["LongARPredictor", "holdout_order", "holdout_scores", "candidate_orders"]


def candidate_orders(max_order: int, n_grid: int = 14) -> np.ndarray:
    """Order 0 and a geometric grid 1 … ``max_order`` (about ``n_grid`` distinct orders), ascending."""
    if max_order < 1:
        return np.zeros(1, dtype=np.int64)
    grid = np.unique(np.rint(np.geomspace(1, max_order, n_grid)).astype(np.int64))
    return np.concatenate([[0], grid])


def holdout_scores(x: np.ndarray, *, orders: Sequence[int], steps: Sequence[int], holdout_frac: float = 0.3,
                   trend: Literal["c", "n"] = "c") -> np.ndarray:
    """Held-out score (len(orders),) of each AR order on ``x`` (n,) finite (see the module docstring):
    Σ over ``steps`` (samples ≥ 1) of MSE / Var of the held-out part, the parameters fitted on the rest."""
    x = np.asarray(x, float)
    orders = np.asarray(orders, dtype=np.int64)
    steps = np.asarray(steps, dtype=np.int64)
    if trend not in TRENDS:
        raise ShipcastError(f"trend must be one of {TRENDS}, got {trend!r}")
    if not 0.0 < holdout_frac < 1.0:
        raise ShipcastError(f"holdout_frac must lie in (0, 1), got {holdout_frac!r}")
    n = x.size
    P = int(orders.max())
    n_f = int(round((1.0 - holdout_frac) * n))
    m_max = int(steps.max())
    if n_f < 2 * (P + 2) or n - n_f < m_max + 10:
        raise ShipcastError(f"a held-out AR order search up to {P} with steps up to {m_max} needs more samples: "
                            f"{n} in the window, {n_f} to fit and {n - n_f} held out")
    c = int(trend == "c")
    nobs = n_f - P
    # the R factor of [X y] from its Gram matrix (:func:`lag_gram`, O(n P) without forming X, and a Cholesky);
    # a relative 1e-12 on the diagonal keeps an exactly periodic window factorisable
    gram = lag_gram(x[:n_f], P, const=bool(c))
    gram[np.diag_indices_from(gram)] += 1e-12 * np.trace(gram) / gram.shape[0]
    r = sla.cholesky(gram, lower=False)
    val = x[n_f:]
    var = float(np.var(val))
    if not var > 0:
        raise ShipcastError("a held-out AR order search: the held-out part of the window is constant")
    # states s_o = [x_o, x_{o−1}, …, x_{o−P+1}] for the origins o = n_f − 1 … n − 1 − min step
    first = n_f - 1
    states = sliding_window_view(x, max(P, 1))[first - max(P, 1) + 1:, ::-1]  # row i: origin first + i
    # every candidate's forecast rows, zero-padded to P, as the columns of one matrix: the forecasts of all
    # orders and steps from all origins are then one product, μ (1 − Σ r_m) + s_o · r_m (eq (1))
    width = max(P, 1)
    rows_all = np.zeros((width, orders.size, steps.size))
    offset = np.zeros((orders.size, steps.size))
    for q, p in enumerate(orders):
        k = c + int(p)
        coef = sla.solve_triangular(r[:k, :k], r[:k, -1]) if k else np.zeros(0)
        const = float(coef[0]) if c else 0.0
        phi = coef[c:]
        s1 = 1.0 - float(phi.sum())
        mu = const / s1 if c and abs(s1) > 1e-12 else (float(np.mean(x[:n_f])) if c else 0.0)
        fit = ARFit(order=int(p), const=const, phi=phi, mean=mu, sigma2=1.0, nobs=nobs, stationary=True)
        rows, _ = forecast_rows(fit, steps)  # (S, p)
        rows_all[:p, q] = rows.T
        offset[q] = mu * (1.0 - rows.sum(axis=1))
    pred = (states @ rows_all.reshape(width, -1)).reshape(states.shape[0], orders.size, steps.size) + offset
    target = first + steps[None, :] + np.arange(states.shape[0])[:, None]  # (origins, S): x[o + m]
    valid = target < n  # origins whose target is in the window
    err = np.where(valid[:, None, :], x[np.minimum(target, n - 1)][:, None, :] - pred, 0.0)
    scores = np.sum(np.sum(err * err, axis=0) / valid.sum(axis=0), axis=1) / var
    return scores


def holdout_order(x: np.ndarray, *, max_order: int, steps: Sequence[int], holdout_frac: float = 0.3,
                  trend: Literal["c", "n"] = "c", tolerance: float = 0.005) -> int:
    """The lowest candidate order (:func:`candidate_orders`) whose held-out score is within ``tolerance``
    (relative) of the best."""
    orders = candidate_orders(max_order)
    sc = holdout_scores(x, orders=orders, steps=steps, holdout_frac=holdout_frac, trend=trend)
    ok = np.flatnonzero(sc <= np.min(sc) * (1.0 + tolerance))
    return int(orders[ok[0]])


class LongARPredictor(ARPredictor):
    """An AR per measured channel with up to ``max_lag_s`` of lags, the order by the held-out score.

    Parameters
    ----------
    window_s : float, s (default 600)
        The fit window (and the wait before the first fit): 70 % fits the candidates, 30 % scores them.
    refit_every_s : float, s (default 300)
    max_lag_s : float, s (default 60)
        The longest lag searched (rounded to samples of ``dt_s``), capped at ``max_order``.
    max_order : int, samples (default 240)
    score_horizons_s : sequence of float, s (default (2, 5, 10))
        The horizons of the held-out score (rounded to whole samples, at least 1); one step is always added.
    holdout_frac : float (default 0.3)
    trend : "c" | "n" (default "c")
    first_fit_s : float, s (default ``window_s``) — as :class:`~shipcast.estimation.baselines.ARPredictor`'s.
    """

    name = "long-ar"

    def __init__(self, *, window_s: float = 600.0, refit_every_s: float = 300.0, max_lag_s: float = 60.0,
                 max_order: int = 240, score_horizons_s: Sequence[float] = (2.0, 5.0, 10.0),
                 holdout_frac: float = 0.3, trend: Literal["c", "n"] = "c", first_fit_s: float | None = None):
        super().__init__(window_s=window_s, refit_every_s=refit_every_s, max_order=max_order, trend=trend,
                         first_fit_s=first_fit_s)
        self.max_lag_s = positive_param(self.name, "max_lag_s", max_lag_s, "s")
        self._order_cap = max_order
        h = np.atleast_1d(np.asarray(score_horizons_s, dtype=float))
        if h.ndim != 1 or h.size == 0 or not np.all(np.isfinite(h)) or np.any(h <= 0):
            raise EstimatorError(f"estimator {self.name!r}: params.score_horizons_s must be positive times in s, "
                                 f"got {score_horizons_s!r}")
        self.score_horizons_s = h
        if not (isinstance(holdout_frac, (int, float)) and 0.05 <= holdout_frac <= 0.6):
            raise EstimatorError(f"estimator {self.name!r}: params.holdout_frac must lie in [0.05, 0.6], "
                                 f"got {holdout_frac!r}")
        self.holdout_frac = float(holdout_frac)

    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        """Set the order cap from ``ctx.dt_s`` and the score's steps, then start as :class:`ARPredictor`."""
        dt = float(ctx.dt_s)
        self.max_order = max(1, min(self._order_cap, int(round(self.max_lag_s / dt))))
        self._score_steps = np.unique(np.concatenate([[1], np.maximum(1, np.rint(self.score_horizons_s / dt))
                                                      ]).astype(np.int64))
        L = int(round(self.first_fit_s / dt))
        need = int(np.ceil(self._score_steps.max() + 10 + 2 * (self.max_order + 2) / (1 - self.holdout_frac)))
        if L < need:
            raise EstimatorError(f"estimator {self.name!r}: params.first_fit_s = {self.first_fit_s:g} s is {L} "
                                 f"samples at dt = {dt:g} s; a held-out search up to {self.max_order} lags with horizons up to "
                                 f"{self._score_steps.max()} samples needs at least {need}")
        info = super().start(ctx, rng=rng)
        notes = dict(info.notes) | {"max_lag_s": self.max_lag_s, "max_order": self.max_order,
                                    "order": "held-out multi-step score", "score_steps": self._score_steps.tolist(),
                                    "holdout_frac": self.holdout_frac}
        notes.pop("criterion", None)
        return EstimatorInfo(name=self.name, version=info.version, estimates=info.estimates, has_sigma=True,
                             ready_after_s=info.ready_after_s, notes=notes)

    def _fit_channel(self, x: np.ndarray) -> ARFit:
        """The AR of one channel's window: the held-out order, refitted on the whole window."""
        if not np.var(x) > 0:  # a constant (or still empty) channel: the mean alone
            return fit_ar_order(x, 0, trend=self.trend)
        p = holdout_order(x, max_order=self.max_order, steps=self._score_steps, holdout_frac=self.holdout_frac,
                          trend=self.trend)
        return fit_ar_order(x, p, trend=self.trend)
