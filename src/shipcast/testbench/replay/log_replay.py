"""Replay a recorded motion log through any estimator and score its predictions against the log's own future.

The only truth a log has is its own later samples.  For a forecast issued at sample time t_i with
horizon h the target is the log at t_i + h: the sample there, or the linear interpolation between
the two samples around it when both are finite and at most 1.5 median steps apart (else that
forecast is not scored).  Scores over the forecasts issued at t ≥ ``score_from_s``:

* ``normalised_error``: RMS(target − forecast) / RMS(target − its mean), per horizon and channel;
* ``coverage95``: the share of targets inside forecast ± 1.96 √(σ² + R), the forecast's own σ combined
  with the sensor noise R (per sample, SI²; the log is a noisy measurement).  R is the context's
  ``noise_variance`` where given, else the estimator's own ``measurement_noise_variance`` where it has
  one, else 0 (and a warning).  With truth columns the targets are the truth and R = 0, as in ``run``;
* the error curve on a horizon grid and the horizon at 25 % of the RMS motion;
* ``nis``: the mean normalised innovation squared the estimator reports (``extras["nis"]``), and the
  mean number of channels it used (its expectation for a consistent filter).

Causal by construction: every forecast is read right after the update at its own sample.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ...estimation.analyses import PredictionCurve, horizon_at
from ...estimation.protocol import EstimatorContext, EstimatorError, EstimatorInfo
from ...io.logs import MotionLog
from ..run.series import TIME, SeriesKey

LOG = logging.getLogger(__name__)

__all__ = ["ReplayResult", "replay_log", "log_context", "future_targets", "horizon_label"]

Z95 = 1.959963984540054


def horizon_label(h: float) -> str:
    return f"{h:g}s"


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """``t`` (N,) s; ``channels``; ``z`` (N, k) the log; ``est`` / ``est_sigma`` (N, k); ``horizons_s``
    (H,); ``pred`` / ``pred_sigma`` (N, H, k); ``curve_tau`` (G,) and ``curve`` (G, k) normalised error;
    ``nis`` (N,); ``scores`` (JSON-able dict); ``info`` the estimator's :class:`EstimatorInfo`; ``truth``
    {channel: (N,)} the log's truth columns, where read."""

    t: np.ndarray
    channels: tuple[str, ...]
    z: np.ndarray
    est: np.ndarray
    est_sigma: np.ndarray
    horizons_s: np.ndarray
    pred: np.ndarray
    pred_sigma: np.ndarray
    curve_tau: np.ndarray
    curve: np.ndarray
    nis: np.ndarray
    scores: Mapping[str, Any]
    info: EstimatorInfo
    meta: Mapping[str, Any] = field(default_factory=dict)
    truth: Mapping[str, np.ndarray] = field(default_factory=dict)

    def recording_store(self) -> dict[SeriesKey, np.ndarray]:
        """The series on ``t`` under a run's typed keys, for a recording: measurements, estimates and σ,
        the log's truth columns (where read), ``nis``, and the predictions / σ at the time they predict
        (the forecast issued at t_i − H, interpolated linearly between issue times on an irregular log;
        NaN before the first)."""
        store: dict[SeriesKey, np.ndarray] = {TIME: self.t, SeriesKey("estimator", "nis"): self.nis}
        truth = self.truth
        for j, c in enumerate(self.channels):
            store[SeriesKey("meas", c)] = self.z[:, j]
            store[SeriesKey("est", c)] = self.est[:, j]
            store[SeriesKey("sigma", c)] = self.est_sigma[:, j]
            if c in truth:
                store[SeriesKey("truth", c)] = truth[c]
            for h, hs in enumerate(self.horizons_s):
                store[SeriesKey("pred", c, horizon_s=hs)] = np.interp(self.t, self.t + hs, self.pred[:, h, j],
                                                                      left=np.nan, right=np.nan)
                store[SeriesKey("pred_sigma", c, horizon_s=hs)] = np.interp(self.t, self.t + hs, self.pred_sigma[:, h, j],
                                                                            left=np.nan, right=np.nan)
        return store

    def prediction_curve(self) -> PredictionCurve:
        return PredictionCurve(tau=self.curve_tau, outputs=self.channels, sigma=self.curve,
                               rms=np.ones(len(self.channels)), label="replay")


def log_context(log: MotionLog, *, noise_variance: Mapping[str, float] | None = None,
                params: Mapping[str, Any] | None = None, speed_m_s: float = 0.0,
                group: str = "five-dof") -> EstimatorContext:
    """The :class:`EstimatorContext` of a log: its channels (also the outputs), SI units, median step."""
    dt = float(np.median(np.diff(log.t))) if log.t.size > 1 else 1.0
    return EstimatorContext(channels=log.names, channel_units=dict(log.units),
                            noise_variance=dict(noise_variance or {}), dt_s=dt, outputs=log.names, group=group,
                            speed_m_s=speed_m_s, params=dict(params or {}))


def future_targets(t: np.ndarray, y: np.ndarray, horizons_s: np.ndarray) -> np.ndarray:
    """y at t_i + h (N, H, k): the sample there or the interpolation between its finite neighbours when
    they are at most 1.5 median steps apart; NaN otherwise (beyond the end, in a gap)."""
    N, k = y.shape
    dt = float(np.median(np.diff(t)))
    out = np.full((N, horizons_s.size, k), np.nan)
    for h, hs in enumerate(horizons_s):
        tq = t + hs
        j = np.searchsorted(t, tq, side="left")
        exact = (j < N) & (np.abs(t[np.minimum(j, N - 1)] - tq) <= 1e-9 * max(1.0, abs(hs)))
        jj = np.minimum(j, N - 1)
        out[exact, h] = y[jj[exact]]
        lo = j - 1
        inter = ~exact & (lo >= 0) & (j < N)
        lo_i, hi_i = lo[inter], j[inter]
        gap = t[hi_i] - t[lo_i]
        w = ((tq[inter] - t[lo_i]) / gap)[:, None]
        vals = (1 - w) * y[lo_i] + w * y[hi_i]
        vals[gap > 1.5 * dt] = np.nan
        out[np.flatnonzero(inter), h] = vals
    return out


def replay_log(log: MotionLog, estimator, *, horizons_s, score_from_s: float = 0.0,
               ctx: EstimatorContext | None = None, truth_columns: bool = False, rng: np.random.Generator,
               curve_step_s: float = 0.5, curve_max_s: float | None = None) -> ReplayResult:
    """Run ``estimator`` over ``log`` sample by sample and score it (see the module docstring).

    ``horizons_s`` (H,) s scored; ``score_from_s`` (s, log time) the first forecast scored; ``ctx``
    (default :func:`log_context`); ``truth_columns``: score against ``log.truth`` (every channel must
    have one) instead of the log's noisy future; ``curve_step_s`` (rounded to a whole number of the log's
    median step) and ``curve_max_s`` (default 2 × the longest horizon) the error-curve grid.
    """
    H = np.atleast_1d(np.asarray(horizons_s, dtype=float))
    ctx = ctx or log_context(log)
    names = ctx.channels
    if truth_columns:
        missing = [c for c in names if c not in log.truth]
        if missing:
            raise EstimatorError(f"replay: --truth-columns gives no truth for {missing}")
    cmax = curve_max_s if curve_max_s is not None else 2.0 * float(H.max())
    # the curve's step is a whole number of the log's median step: a target interpolated between two
    # noisy samples averages their noise and would make the curve zigzag
    dt_log = float(np.median(np.diff(log.t))) if log.t.size > 1 else curve_step_s
    step = dt_log * max(1, int(round(curve_step_s / dt_log)))
    grid = np.arange(0.0, cmax + 0.5 * step, step)
    all_h = np.concatenate([H, grid])
    info = estimator.start(ctx, rng=rng)
    N, k = log.t.size, len(names)
    Z = log.matrix(names)
    est = np.full((N, k), np.nan)
    est_s = np.full((N, k), np.nan)
    pred = np.full((N, all_h.size, k), np.nan)
    pred_s = np.full((N, all_h.size, k), np.nan)
    nis = np.full(N, np.nan)
    for i in range(N):
        e = estimator.update(float(log.t[i]), Z[i])
        f = estimator.predict(all_h)
        est[i] = e.mean
        if e.sigma is not None:
            est_s[i] = e.sigma
        pred[i] = f.mean
        if f.sigma is not None:
            pred_s[i] = f.sigma
        if e.extras and "nis" in e.extras:
            nis[i] = e.extras["nis"]
    # the sensor noise added to the forecast σ for a band tested against the (noisy) log
    if truth_columns:
        R = np.zeros(k)
        target_y = np.column_stack([log.truth[c] for c in names])
    else:
        target_y = Z
        R = np.zeros(k)
        own = getattr(estimator, "measurement_noise_variance", None)
        for j, c in enumerate(names):
            if c in ctx.noise_variance:
                R[j] = float(ctx.noise_variance[c])
            elif own is not None and c in own:
                R[j] = float(own[c])
            else:
                LOG.warning("replay: no sensor-noise variance for %s: coverage95 uses the forecast σ alone", c)
    targets = future_targets(log.t, target_y, all_h)
    scored = log.t >= score_from_s
    scores: dict[str, Any] = {"prediction": {}, "horizon_at_25_s": {}, "score_from_s": score_from_s,
                              "n_scored_forecasts": int(scored.sum()),
                              "target": "truth columns" if truth_columns else "the log's own future",
                              "sensor_noise_variance": dict(zip(names, R.tolist()))}
    err = targets - pred
    curve = np.full((grid.size, k), np.nan)
    for j, c in enumerate(names):
        ok_all = scored & np.isfinite(target_y[:, j])
        rms = float(np.sqrt(np.var(target_y[ok_all, j]))) if ok_all.any() else float("nan")
        for h, hs in enumerate(all_h):
            e = err[scored, h, j]
            ok = np.isfinite(e)
            if not ok.any():
                continue
            nerr = float(np.sqrt(np.mean(e[ok] ** 2)) / rms)
            if h < H.size:
                s = pred_s[scored, h, j][ok]
                band = Z95 * np.sqrt(s ** 2 + R[j])
                cover = float(np.mean(np.abs(e[ok]) <= band)) if np.all(np.isfinite(s)) else None
                scores["prediction"].setdefault(horizon_label(hs), {})[c] = {
                    "normalised_error": nerr, "coverage95": cover, "n": int(ok.sum())}
            else:
                curve[h - H.size, j] = nerr
        fin = np.isfinite(curve[:, j])
        scores["horizon_at_25_s"][c] = horizon_at(grid[fin], curve[fin, j], 0.25) if fin.sum() > 1 else None
    n_used = np.isfinite(Z[scored]).sum(axis=1)
    ok = scored & np.isfinite(nis)
    scores["estimation"] = {"nis_mean": float(np.mean(nis[ok])) if ok.any() else None,
                            "nis_expected": float(np.mean(n_used[np.isfinite(nis[scored])])) if ok.any() else None}
    return ReplayResult(t=log.t, channels=names, z=Z, est=est, est_sigma=est_s, horizons_s=H, pred=pred[:, :H.size],
                        pred_sigma=pred_s[:, :H.size], curve_tau=grid, curve=curve, nis=nis, scores=scores, info=info,
                        meta=dict(log.meta), truth=dict(log.truth))
