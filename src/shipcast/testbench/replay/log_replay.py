"""Replay a recorded motion log through any estimator, on the run's own driver and scoring, and score its
predictions against the log's own future (or its truth columns).

The log is put on its clock first (:func:`log_clock`): the median step dt, each sample in the step slot
nearest its time (within a quarter step), an empty slot a dropout (a row of NaN at the slot's time, which
the estimator sees as a sample with nothing measured).  The record then goes through
:class:`~shipcast.testbench.run.drive.Driver`, as a run's does: the same estimator calls, shape checks,
the NaN-after-ready check and the one error naming the estimator and the sample time.  A forecast issued at
slot i with horizon h = lag·dt is scored against slot i + lag: the log's own (noisy) sample there, or the
truth column.  Horizons must therefore be whole numbers of the log's step.

Scores (typed, :class:`~shipcast.testbench.scoring.typed.Scores`; ``to_dict()`` is summary.json's form),
over the forecasts issued at t ≥ ``score_from_s``:

* ``prediction.<H>s.<channel>``: the run's :class:`PredictionScore` (RMS error, the RMS σ claimed, the error
  normalised by the target's RMS about its mean) with ``coverage95``, the share of targets inside forecast
  ± 1.96 √(σ² + R), and ``n``, the forecasts scored.  R is the sensor noise of a noisy target (per sample,
  SI²): the context's ``noise_variance`` where given, else the estimator's own ``measurement_noise_variance``
  where it has one when scoring starts, else 0 (and a warning).  With truth columns the targets are the truth and R = 0;
* ``horizon_s.<channel>.empirical``: the horizon where the normalised error curve reaches 25 %
  (:func:`shipcast.measures.horizon_at`: inf when it stays below on the grid);
* ``consistency.nis``: the χ² summary of the normalised innovation squared the estimator reports
  (``extras["nis"]``) with its dof (``extras["nis_dof"]``, else the channels measured in the sample), as
  for a run;
* ``estimation.<channel>`` against the truth columns only (against a noisy log it would score the noise).

Causal by construction: every forecast is read right after the update at its own sample.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence

import numpy as np

from ...conventions import ShipcastError
from ...estimation.report.analyses import PredictionCurve
from ...estimation.protocol import EstimatorContext, EstimatorError, EstimatorInfo
from ...measures import horizon_at
from ..run.drive import Driver
from ..run.samples import bad_sample_counts, check_not_constant
from ..run.series import TIME, SeriesKey
from ..run.sink import gap_block
from ..scoring.running import Moments, chi2_summary_stream
from ..scoring.typed import ConsistencyScore, EstimationScore, HorizonScore, PredictionScore, Scores

LOG = logging.getLogger(__name__)

__all__ = ["ReplayError", "ReplayResult", "MotionRecord", "replay_log", "log_context", "log_clock", "check_scored_window"]

#: the horizon threshold of the replay's error curve (a fraction of the target's RMS)
THRESHOLD = 0.25


class ReplayError(ShipcastError):
    """A log the replay cannot put on one clock, or a horizon off that clock: the message names the log
    (or option), the value and the problem."""


class MotionRecord(Protocol):
    """What the replay reads from a log (:class:`shipcast.io.logs.MotionLog` is one): ``t`` (N,) s increasing;
    ``names`` the channels; ``matrix(names)`` (N, p) SI, NaN = dropout; ``truth`` {channel: (N,)}; ``units``
    {channel: SI unit}; ``meta`` (file, header, …)."""

    t: np.ndarray
    truth: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    meta: Mapping[str, Any]

    @property
    def names(self) -> tuple[str, ...]: ...

    def matrix(self, names: Sequence[str] | None = None) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """``t`` (N,) s the log's clock (empty slots at their slot time); ``channels``; ``z`` (N, k) the log;
    ``est`` / ``est_sigma`` (N, k); ``horizons_s`` (H,); ``pred`` / ``pred_sigma`` (N, H, k) the forecasts at
    their issue time; ``curve_tau`` (G,) s and ``curve`` (G, k) the normalised error; ``nis`` (N,);
    ``scores`` the typed :class:`Scores` (``to_dict()``: the JSON form); ``info`` the estimator's
    :class:`EstimatorInfo`; ``truth`` {channel: (N,)} the log's truth columns, where read; ``meta`` the log's
    and ``clock`` {dt_s, empty_slots}; ``target`` (N, k) what the forecasts are scored against (the log or its
    truth columns), ``score_from_index`` the first scored slot, ``errors`` (N, H, k) SI forecast − target at
    the issue time where the replay kept no series (else :meth:`prediction_errors` forms them from ``pred``),
    ``error_sigma`` (N, H, k) SI their σ, likewise (else :meth:`prediction_sigma` reads ``pred_sigma``),
    ``cost_s`` the estimator's time, ``bad_samples`` what the driver's screen met
    (:func:`~shipcast.testbench.run.samples.bad_sample_counts`: the policy, the bad samples taken as dropouts
    per channel)."""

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
    scores: Scores
    info: EstimatorInfo
    meta: Mapping[str, Any] = field(default_factory=dict)
    truth: Mapping[str, np.ndarray] = field(default_factory=dict)
    clock: Mapping[str, Any] = field(default_factory=dict)
    target: np.ndarray | None = None
    score_from_index: int = 0
    cost_s: float = 0.0
    errors: np.ndarray | None = None
    error_sigma: np.ndarray | None = None
    bad_samples: Mapping[str, Any] = field(default_factory=dict)

    def prediction_errors(self, horizon_s: float, channel: str | None = None) -> np.ndarray:
        """(N, k) SI, or (N,) of ``channel`` alone: the forecast issued at slot i at ``horizon_s`` minus its
        target (slot i + lag: the log's own sample, or its truth column), NaN for an issue before scoring
        starts or a target past the end or missing.  Aligned by issue time, so two estimators replayed on one
        log pair sample by sample."""
        h = int(np.flatnonzero(np.isclose(self.horizons_s, horizon_s))[0])
        cols = slice(None) if channel is None else self.channels.index(channel)
        if self.errors is not None:  # a replay without series kept its errors alone
            return self.errors[:, h, cols]
        lag = int(round(float(self.horizons_s[h]) / float(self.clock["dt_s"])))
        n = self.t.size
        e = np.full((n, len(self.channels)) if channel is None else n, np.nan)
        if lag < n:
            e[: n - lag] = self.pred[: n - lag, h, cols] - self.target[lag:, cols]
        e[: self.score_from_index] = np.nan
        return e

    def prediction_sigma(self, horizon_s: float) -> np.ndarray:
        """(N, k) SI: the σ of the forecast issued at slot i at ``horizon_s``, aligned as
        :meth:`prediction_errors` (NaN where the forecast gives none)."""
        h = int(np.flatnonzero(np.isclose(self.horizons_s, horizon_s))[0])
        if self.error_sigma is not None:
            return self.error_sigma[:, h]
        if self.pred_sigma.shape[0] == self.t.size:
            return self.pred_sigma[:, h]
        return np.full((self.t.size, len(self.channels)), np.nan)  # kept no series and gives no σ

    def normaliser(self) -> np.ndarray:
        """(k,) SI: the target's RMS about its mean over the scored samples (what ``normalised_error`` divides by)."""
        return _target_rms(self.target, np.arange(self.t.size) >= self.score_from_index)

    @property
    def cost_us_per_sample(self) -> float:
        """The estimator's time per sample (µs), as the driver measured it."""
        return 1e6 * self.cost_s / max(self.t.size, 1)

    def to_dict(self) -> dict:
        """The scores in summary.json's form."""
        return self.scores.to_dict()

    def recording_store(self) -> dict[SeriesKey, np.ndarray]:
        """The series on ``t`` under a run's typed keys, for a recording: measurements, estimates and σ,
        the log's truth columns (where read), ``nis``, and the predictions / σ at the time they predict
        (the forecast issued ``lag`` slots earlier; NaN before the first)."""
        store: dict[SeriesKey, np.ndarray] = {TIME: self.t, SeriesKey("estimator", "nis"): self.nis}
        dt = float(self.clock.get("dt_s", 1.0))
        n = self.t.size
        for j, c in enumerate(self.channels):
            store[SeriesKey("meas", c)] = self.z[:, j]
            store[SeriesKey("est", c)] = self.est[:, j]
            store[SeriesKey("sigma", c)] = self.est_sigma[:, j]
            if c in self.truth:
                store[SeriesKey("truth", c)] = self.truth[c]
            for h, hs in enumerate(self.horizons_s):
                lag = int(round(hs / dt))
                for kind, a in (("pred", self.pred), ("pred_sigma", self.pred_sigma)):
                    v = np.full(n, np.nan)
                    v[lag:] = a[: n - lag, h, j]
                    store[SeriesKey(kind, c, horizon_s=hs)] = v
        return store

    def prediction_curve(self) -> PredictionCurve:
        return PredictionCurve(tau=self.curve_tau, outputs=self.channels, sigma=self.curve,
                               rms=np.ones(len(self.channels)), label="replay")


def log_context(log: MotionRecord, *, noise_variance: Mapping[str, float] | None = None,
                params: Mapping[str, Any] | None = None, speed_m_s: float = 0.0,
                group: str = "five-dof") -> EstimatorContext:
    """The :class:`EstimatorContext` of a log: its channels (also the outputs), SI units, median step."""
    dt = float(np.median(np.diff(log.t))) if log.t.size > 1 else 1.0
    return EstimatorContext(channels=log.names, channel_units=dict(log.units),
                            noise_variance=dict(noise_variance or {}), dt_s=dt, outputs=log.names, group=group,
                            speed_m_s=speed_m_s, params=dict(params or {}))


def log_clock(t: np.ndarray, *, name: str = "log") -> tuple[float, np.ndarray, int]:
    """(dt s, slot (N,) int, slots) of sample times ``t`` (N,) s: the median step, each sample's step slot
    from the first, and the number of slots.  Raises :class:`ReplayError` for a sample more than a quarter
    step off its slot or two samples in one slot."""
    t = np.asarray(t, float)
    if t.size < 2:
        raise ReplayError(f"{name}: {t.size} sample(s); a replay needs at least 2")
    dt = float(np.median(np.diff(t)))
    k = np.rint((t - t[0]) / dt).astype(np.int64)
    off = np.abs(t - t[0] - k * dt)
    bad = np.flatnonzero(off > 0.25 * dt)
    if bad.size:
        i = int(bad[0])
        raise ReplayError(f"{name}: the sample at t = {t[i]:.9g} s is {off[i]:.3g} s off the log's clock "
                          f"(median step {dt:.6g} s from t = {t[0]:.9g} s); the replay needs one clock")
    dup = np.flatnonzero(np.diff(k) == 0)
    if dup.size:
        i = int(dup[0]) + 1
        raise ReplayError(f"{name}: the samples at t = {t[i - 1]:.9g} s and {t[i]:.9g} s fall in one step of the "
                          f"log's clock (median step {dt:.6g} s)")
    return dt, k, int(k[-1]) + 1


def horizons_on_clock(log: MotionRecord, horizons_s) -> tuple[np.ndarray, str | None]:
    """The scored horizons ``horizons_s`` (H,) s moved to the nearest whole number (≥ 1) of the log's step, and a
    one-line note naming the moved ones (None when none moved).  A replay scores the log's own samples, never
    an interpolation between two (which is smoother than the motion and would flatter the band), so a 2-s
    horizon on a 1.28-Hz buoy is scored at 3 steps, 2.34 s."""
    h = np.atleast_1d(np.asarray(horizons_s, float))
    dt, _, _ = log_clock(log.t, name=str(log.meta.get("file", "log")))
    steps = np.maximum(1, np.rint(h / dt)).astype(np.int64)
    on = steps * dt
    moved = [f"{a:g} s -> {b:.4g} s" for a, b in zip(h, on) if abs(a - b) > 1e-6 * dt]
    note = None if not moved else (f"horizons moved to whole steps of the log's {dt:.6g} s clock: "
                                   + ", ".join(moved))
    uniq, idx = np.unique(on, return_index=True)
    return on[np.sort(idx)], note


def _on_clock(log: MotionRecord, names, slot, n, dt) -> tuple[np.ndarray, np.ndarray, dict]:
    """(t (n,), Z (n, k), truth {c: (n,)}) with every sample in its slot and NaN in the empty ones; a log
    without an empty slot is on its clock already (its own ``t`` and truth arrays, not copies)."""
    if n == log.t.size:
        return log.t, log.matrix(names), dict(log.truth)
    t = log.t[0] + dt * np.arange(n)
    t[slot] = log.t  # a sample keeps its own time stamp
    Z = np.full((n, len(names)), np.nan)
    Z[slot] = log.matrix(names)
    truth = {}
    for c, v in log.truth.items():
        a = np.full(n, np.nan)
        a[slot] = v
        truth[c] = a
    return t, Z, truth


def _lags(horizons_s: np.ndarray, dt: float, *, name: str) -> np.ndarray:
    lags = np.rint(horizons_s / dt).astype(np.int64)
    off = np.abs(lags * dt - horizons_s)
    for h, o, lag in zip(horizons_s, off, lags):
        if o > 1e-6 * dt or lag < 1:
            raise ReplayError(f"{name}: horizon {h:g} s is not a whole number (≥ 1) of the log's step {dt:.6g} s")
    return lags


def _sensor_noise(estimator, ctx: EstimatorContext, names, truth_columns: bool, *, warn: bool = True) -> np.ndarray:
    R = np.zeros(len(names))
    if truth_columns:
        return R
    own = getattr(estimator, "measurement_noise_variance", None)
    for j, c in enumerate(names):
        if c in ctx.noise_variance:
            R[j] = float(ctx.noise_variance[c])
        elif own is not None and c in own:
            R[j] = float(own[c])
        elif warn:
            LOG.warning("replay: no sensor-noise variance for %s: coverage95 uses the forecast σ alone", c)
    return R


def check_scored_window(log: MotionRecord, *, horizons_s, score_from_s: float, why: str = "") -> None:
    """Raise :class:`ReplayError` when no forecast issued at t ≥ ``score_from_s`` (s, log time) can reach a
    target inside the log at the longest of ``horizons_s`` (s): a replay that would score nothing.  ``why``
    says where ``score_from_s`` came from (it ends the message)."""
    where = str(log.meta.get("file", "log"))
    t0, t1 = float(log.t[0]), float(log.t[-1])
    hmax = float(np.max(horizons_s))
    if score_from_s + hmax > t1:
        raise ReplayError(f"{where}: nothing to score: the log runs from t = {t0:.6g} s to {t1:.6g} s "
                          f"({t1 - t0:.6g} s), scoring starts at t = {score_from_s:.6g} s{why} and the longest "
                          f"horizon is {hmax:g} s; score earlier (--score-from, a shorter fit) or give a longer log")


#: samples fed to the driver per segment (its own blocks are shorter): the replay's working memory
SEGMENT = 1 << 16


def replay_log(log: MotionRecord, estimator, *, horizons_s, score_from_s: float = 0.0,
               ctx: EstimatorContext | None = None, truth_columns: bool = False, rng: np.random.Generator,
               curve_step_s: float = 0.5, curve_max_s: float | None = None,
               bad_samples: str = "dropout", progress: Callable[[str, int, int], None] | None = None,
               series: bool = True) -> ReplayResult:
    """Run ``estimator`` over ``log`` through the run's driver and score it (see the module docstring).

    ``horizons_s`` (H,) s scored, whole numbers of the log's step; ``score_from_s`` (s, log time) the first
    forecast scored; ``ctx`` (default :func:`log_context`); ``truth_columns``: score against ``log.truth``
    (every channel must have one) instead of the log's noisy future; ``curve_step_s`` (rounded to a whole
    number of the log's step) and ``curve_max_s`` (default 2 × the longest horizon) the error-curve grid;
    ``bad_samples`` ``"dropout"`` | ``"refuse"``: a non-finite or implausible sample (the driver's screen).
    ``progress(stage, done, total)`` is told after each of the driver's blocks; ``series=False`` keeps the
    scores and the forecast errors alone (``est``, ``est_sigma``, ``pred`` and ``pred_sigma`` then have no
    rows, and the NIS series is kept for its score only): a baseline row of a comparison.

    The error curve's 2 × 151 horizons live only in the driver's running sums and its tail of the last
    max-lag issue times; what is kept per sample is the log on its clock, the estimate and σ, and the forecasts
    at the scored horizons.  A replay that scores nothing (the scored window shorter than the longest horizon,
    or no finite forecast in it) is a :class:`ReplayError` saying why.
    """
    H = np.atleast_1d(np.asarray(horizons_s, dtype=float))
    ctx = ctx or log_context(log)
    names = tuple(ctx.channels)
    where = str(log.meta.get("file", "log"))
    if truth_columns:
        missing = [c for c in names if c not in log.truth]
        if missing:
            raise EstimatorError(f"replay: --truth-columns gives no truth for {missing}")
    check_scored_window(log, horizons_s=H, score_from_s=score_from_s)
    dt, slot, n = log_clock(log.t, name=where)
    t, Z, truth = _on_clock(log, names, slot, n, dt)
    scored_lags = _lags(H, dt, name="horizons")
    cmax = curve_max_s if curve_max_s is not None else 2.0 * float(H.max())
    step = max(1, int(round(curve_step_s / dt)))
    # the curve's step is a whole number of the log's step: a target between two noisy samples would average
    # their noise and make the curve zigzag
    grid = step * np.arange(int(math.floor(cmax / (step * dt) + 0.5)) + 1)
    curve_lags = np.union1d(grid, scored_lags)
    target = np.column_stack([truth[c] for c in names]) if truth_columns else Z
    info = estimator.start(ctx, rng=rng)
    valid = t >= score_from_s
    k = len(names)
    shape = (n if series else 0, H.size, k)
    pred, pred_s = np.full(shape, np.nan), np.full(shape, np.nan)
    # without series, the issue-time errors alone (NaN before scoring and past the end); with series they are
    # formed from ``pred`` when asked for
    errors = None if series else np.full((n, H.size, k), np.nan)
    # and their σ where the estimator gives one (a baseline without a band keeps none: memory at 1M rows)
    errors_s = None if series or not info.has_sigma else np.full((n, H.size, k), np.nan)
    s0 = int(np.argmax(valid)) if valid.any() else n

    def keep(i0, pm, ps):
        m = len(pm)
        if series:
            pred[i0: i0 + m] = pm
            if ps is not None:
                pred_s[i0: i0 + m] = ps
        for h, lag in enumerate(scored_lags if errors is not None else ()):
            a, b = max(i0, s0), min(i0 + m, n - lag)
            if b > a:
                errors[a:b, h] = pm[a - i0: b - i0, h] - target[a + lag: b + lag]
                if ps is not None and errors_s is not None:
                    errors_s[a:b, h] = ps[a - i0: b - i0, h]

    noise = []  # R, read from the estimator when scoring starts (one that fits its model knows it by then)

    def band_var():
        noise.append(_sensor_noise(estimator, ctx, names, truth_columns, warn=series))  # a baseline row: quiet
        return noise[0]

    sink = _ReplaySink(n, names, series=series)
    d = Driver(estimator, info, outputs=names, n_total=n, scored_horizons_s=tuple(float(h) for h in H),
               scored_lags=scored_lags, curve_lags=curve_lags, dt=dt, sink=sink, on_forecast=keep, band_var=band_var,
               channels=names, channel_units=dict(ctx.channel_units), bad_samples=bad_samples, progress=progress)
    target = d.clean_truth(t, target)  # a bad sample of the log is no target either
    # a dead channel of the whole log, refused before filtering (the driver sees one segment at a time)
    check_not_constant(Z, names, units=dict(ctx.channel_units))
    for a in range(0, n, SEGMENT):  # the log streams through the driver segment by segment
        d.feed(t[a: a + SEGMENT], Z[a: a + SEGMENT], target[a: a + SEGMENT], valid[a: a + SEGMENT])
    if d.screen.summary():
        LOG.warning("%s", d.screen.summary())
    if not d.curve_n[d._scored_in_curve].any():  # no finite error at any scored horizon and channel
        raise ReplayError(f"{where}: nothing scored: estimator {info.name!r} gave no finite forecast with a "
                          f"target in the scored window (t ≥ {score_from_s:.6g} s, ready after "
                          f"{info.ready_after_s:g} s)")
    R = noise[0] if noise else np.zeros(len(names))
    scores = _scores(d, sink, names, H, t, d.clean_truth(t, Z), target, valid, score_from_s=score_from_s, dt=dt,
                     truth_columns=truth_columns, R=R)
    curve = _curve(d, target, valid)
    nis_key = SeriesKey("estimator", "nis")
    nis = sink.read(nis_key) if nis_key in sink else np.full(n, np.nan)
    est, est_s = sink.est, sink.sigma
    return ReplayResult(t=t, channels=names, z=Z, est=est, est_sigma=est_s, horizons_s=H, pred=pred,
                        pred_sigma=pred_s, curve_tau=curve_lags * dt, curve=curve, nis=nis, scores=scores, info=info,
                        meta=dict(log.meta), truth=truth, clock={"dt_s": dt, "empty_slots": int(n - log.t.size)},
                        target=target, score_from_index=s0, cost_s=d.cost_s, errors=errors,
                        error_sigma=errors_s, bad_samples=bad_sample_counts(d.screen))


class _ReplaySink:
    """The replay's sink, in arrays of the log's ``n`` slots allocated once: the estimate and σ of the ``k``
    outputs as (n, k) (``series`` only; written in place, never joined from blocks) and the estimator's NIS and
    its dof (for the score).  The driver's forecasts at the time they predict (``pred`` / ``pred_sigma``) are
    not kept, because the replay keeps the same numbers at their issue time (``ReplayResult.pred``); nor are
    the estimator's other extras."""

    def __init__(self, n: int, outputs: Sequence[str], *, series: bool = True):
        self.n, self.series = n, series
        self._col = {o: j for j, o in enumerate(outputs)}
        self.est = np.full((n if series else 0, len(outputs)), np.nan)
        self.sigma = np.full_like(self.est, np.nan)
        self._kept: dict[SeriesKey, np.ndarray] = {}

    def write(self, key, start: int, block: np.ndarray) -> None:
        if not isinstance(key, SeriesKey):
            return
        stop = start + len(block)
        if key.kind in ("est", "sigma") and self.series:
            (self.est if key.kind == "est" else self.sigma)[start:stop, self._col[key.name]] = block
        elif key.kind == "estimator" and key.name in ("nis", "nis_dof"):
            block = np.asarray(block)
            if key not in self._kept:
                self._kept[key] = gap_block(self.n, block)
            self._kept[key][start:stop] = block

    def __contains__(self, key) -> bool:
        return key in self._kept

    def read(self, key) -> np.ndarray:
        return self._kept[key]


def _target_rms(target: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(k,) RMS of each target about its mean over the scored samples where it is finite."""
    m = Moments(target.shape[1], skip_nan=True)
    m.add(target, valid)
    return m.std()


def _curve(d: Driver, target: np.ndarray, valid: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        curve = np.sqrt(d.curve_sse / d.curve_n) / _target_rms(target, valid)
    curve[d.curve_n == 0] = np.nan
    return curve


def _scores(d: Driver, sink: _ReplaySink, names, H, t, Z, target, valid, *, score_from_s, dt, truth_columns,
            R) -> Scores:
    rms = _target_rms(target, valid)
    curve = _curve(d, target, valid)
    prediction: dict[float, dict[str, PredictionScore]] = {}
    for s, h in enumerate(H):
        c = int(d._scored_in_curve[s])
        entry = {}
        for j, o in enumerate(names):
            n_ok = int(d.cover_n[s, j])
            if n_ok == 0:
                continue
            err = float(np.sqrt(d.curve_sse[c, j] / d.curve_n[c, j]))
            ok = d.bound_finite[s, j] and d.bound_n[s, j] > 0
            bound = float(np.sqrt(d.bound_ss[s, j] / d.bound_n[s, j])) if ok else math.nan
            cover = float(d.cover_in[s, j] / n_ok) if d.cover_sigma_ok[s, j] else None
            entry[o] = PredictionScore(rms_error=err, bound=bound, ratio=err / bound if bound > 0 else math.nan,
                                       normalised_error=err / float(rms[j]), normalised_bound=bound / float(rms[j]),
                                       coverage95=cover, n=n_ok)
        prediction[float(h)] = entry
    tau = d.curve_lags * dt
    horizon = {o: HorizonScore(empirical=horizon_at(tau, curve[:, j], THRESHOLD), theory=math.nan,
                               perfect_state_theory=math.nan, threshold=THRESHOLD)
               for j, o in enumerate(names) if np.isfinite(curve[:, j]).sum() > 1}
    estimation = {}
    if truth_columns:
        tr = d.est_truth.std()
        for j, o in enumerate(names):
            k = d.est_n[j]
            if not k:
                continue
            e, sg = float(np.sqrt(d.est_se[j] / k)), float(np.sqrt(d.est_ss[j] / k))
            estimation[o] = EstimationScore(rms_error=e, sigma=sg, ratio=e / sg if sg > 0 else math.nan,
                                            truth_rms=float(tr[j]))
    n_scored = int(valid.sum())
    return Scores(estimation=estimation, prediction=prediction, horizon=horizon, nees=None,
                  nis=_nis(sink, Z, valid), deck=None,
                  scoring_window={"skip_s": float(score_from_s), "n_samples": n_scored,
                                  "duration_s": float(n_scored * dt)},
                  extra={"target": "truth columns" if truth_columns else "the log's own future",
                         "sensor_noise_variance": dict(zip(names, R.tolist()))})


def _nis(sink: _ReplaySink, Z: np.ndarray, valid: np.ndarray) -> ConsistencyScore | None:
    """The χ² summary of the estimator's NIS over the scored samples; its dof the estimator's ``nis_dof``, else
    the channels measured in each sample."""
    key, dof_key = SeriesKey("estimator", "nis"), SeriesKey("estimator", "nis_dof")
    if key not in sink or not np.isfinite(sink.read(key)[valid]).any():
        return None
    a = int(np.argmax(valid))
    v = sink.read(key)[a:]
    dof = sink.read(dof_key)[a:] if dof_key in sink else np.isfinite(Z[a:]).sum(axis=1)
    return ConsistencyScore.from_dict(chi2_summary_stream(lambda: iter([(v, dof)])))
