"""Drive any estimator (:mod:`shipcast.estimation.protocol`) over a record, segment by segment, and keep what
the scores need as running sums.

:class:`Driver` is fed consecutive segments of the record (``feed``: times, measurements, truth, the scored
mask) and filters each in blocks, by the estimator's ``update_many`` where it has one (else ``update`` +
``predict`` per sample).  It writes each block's series to a :class:`~shipcast.testbench.run.sink.SeriesSink` and
keeps no array of the record's length:

* the estimate and σ of every output (``est`` / ``sigma``) and the estimator's named extras;
* the prediction (and σ) at each *scored* horizon, aligned to the time it predicts (``pred`` / ``pred_sigma``);
* for the error curve, the sum of squared prediction errors and their count per (horizon, output) against
  the truth ``lag`` samples later, over the scored issue times.  A prediction whose target lies in a later
  segment waits in a tail of the last max-lag issue times (``(L, T, k)``) until that truth arrives; the
  scored horizons' σ (for the bound) likewise;
* the estimation error sums per output (RMS error, RMS σ, the truth's moments where the error is finite);
* for a deck point, the landing-window flag issued at each sample at each σ margin (internal series);
* the forecast issued at one sample (the prediction fan), with its own horizons;
* where ``band_var`` is given, the share of targets inside forecast ± z₀.₉₇₅ √(σ² + R) at each scored horizon
  (the coverage of the 95 % band, with R the variance of a noisy target: a replayed log's own future).

:meth:`Driver.step` runs the same estimator calls and checks on one sample, with no record and no sums:
the online path of ``shipcast stream``.

Every measurement is screened first (:mod:`shipcast.testbench.run.samples`): a non-finite or implausible value
is a dropout (counted, warned about) or refused with one line naming the channel, time and value
(``bad_samples``); a whole record fed at once with a constant channel is refused before filtering.

Every output is checked: shape, a negative or infinite σ, and NaN after ``ready_after_s`` in an output the estimator says it
estimates — an :class:`~shipcast.estimation.protocol.EstimatorError` naming the estimator and the sample
time.  An exception inside the estimator becomes the same error.  A ``KeyboardInterrupt`` propagates after
the last complete block was written (``Driver.done`` samples).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ...estimation.plugin_guard import printable
from ...estimation.protocol import BatchOutput, Estimate, EstimatorError, EstimatorInfo, Forecast
from .samples import BadSamplePolicy, SampleScreen, check_not_constant
from .series import SeriesKey
from .sink import SeriesSink
from ..scoring.running import Moments
from ..scoring.statistics import Z95

__all__ = ["Driver", "deck_flag_key", "Z95"]


def deck_flag_key(margin: float) -> str:
    """The internal (unwritten) sink key of the landing-window flags at a σ margin."""
    return f"deck_flags@{margin:g}"


def _err(name, t, what):
    return EstimatorError(printable(f"estimator {name!r}: {what} at t = {t:.6g} s", limit=1000))



@dataclass
class Driver:
    """Feed an estimator a record in segments (module doc).

    ``est``, ``info``: the started estimator; ``outputs`` (k,) the scored output names; ``n_total``: samples
    of the whole record (the planned length: predictions whose target lies beyond it are not kept);
    ``scored_horizons_s`` (S,) the scored horizons as the scenario gives them (s), ``scored_lags`` (S,) / ``curve_lags`` (T,) horizons in samples of ``dt`` (s), every scored lag also a
    curve lag; ``sink`` receives the series.  ``deck_lags`` W > 0 flags the landing window of
    ``deck_output`` over lags 0 … W−1 against ``deck_threshold`` (m) at each of ``deck_margins`` (σ; margin 0
    only where the forecast has no σ); ``deck_rows``: {deck output: (k,) row} to derive a deck output the
    estimator leaves NaN from its rigid-body estimates; ``fan_index`` / ``fan_tau``: the sample after which
    the fan is issued and its horizons (s); ``chunk``: block length (samples); ``per_sample`` forces the
    per-sample path even where ``update_many`` exists; ``on_block(i0, mean, sigma, cov, truth)``: called after
    each block (the runner's per-sample NEES); ``on_forecast(i0, mean, sigma)``: called after each block with
    the forecasts at the scored horizons at their issue times, (n, S, k) and σ or None (a replay's arrays);
    ``band_var`` (k,) SI², or a callable giving it, called once when the first scored block is reached (an
    estimator that learns its sensor noise knows it by then): count the coverage of the 95 % band widened by
    this target variance.  ``channels`` (p,) / ``channel_units`` {channel: SI unit}: the measured channels (the
    estimator context's), for the screen's plausibility limits and messages; ``bad_samples``: the
    :class:`~shipcast.testbench.run.samples.BadSamplePolicy` (``screen.summary()`` counts the dropouts).
    """

    est: object
    info: EstimatorInfo
    outputs: tuple[str, ...]
    n_total: int
    scored_horizons_s: tuple[float, ...]
    scored_lags: np.ndarray
    curve_lags: np.ndarray
    dt: float
    sink: SeriesSink
    deck_lags: int = 0
    deck_output: str | None = None
    deck_rows: dict = field(default_factory=dict)
    deck_threshold: float = 0.0
    deck_margins: tuple[float, ...] = (0.0,)
    fan_index: int | None = None
    fan_tau: np.ndarray | None = None
    chunk: int = 4096
    progress: Callable[[str, int, int], None] | None = None
    per_sample: bool = False
    on_block: Callable | None = None
    on_forecast: Callable | None = None
    band_var: np.ndarray | Callable | None = None
    channels: tuple[str, ...] = ()
    channel_units: dict = field(default_factory=dict)
    bad_samples: BadSamplePolicy | str = BadSamplePolicy.DROPOUT
    # ---- what the driver kept (read these after the last feed)
    done: int = 0
    cost_s: float = 0.0
    deck_has_sigma: bool = True
    fan: Forecast | None = None
    has_cov: bool = False

    def __post_init__(self):
        k = len(self.outputs)
        self.scored_lags = np.asarray(self.scored_lags, int)
        self.curve_lags = np.asarray(self.curve_lags, int)
        all_lags = np.union1d(np.union1d(self.scored_lags, self.curve_lags), np.arange(self.deck_lags))
        self.horizons = all_lags * self.dt
        self.H = all_lags.size
        self._pos_scored = np.searchsorted(all_lags, self.scored_lags)
        self._pos_curve = np.searchsorted(all_lags, self.curve_lags)
        self._pos_deck = np.searchsorted(all_lags, np.arange(self.deck_lags))
        self._scored_in_curve = np.searchsorted(self.curve_lags, self.scored_lags)
        if not np.array_equal(self.curve_lags[self._scored_in_curve], self.scored_lags):
            raise ValueError("Driver: every scored lag must also be a curve lag")
        self.est_mask = np.array([o in self.info.estimates for o in self.outputs])
        self._derived = [(self.outputs.index(o), row) for o, row in self.deck_rows.items()
                         if o in self.outputs and not self.est_mask[self.outputs.index(o)]]
        self._dof_cols = np.array([not o.startswith("deck.") for o in self.outputs])
        self._j_deck = self.outputs.index(self.deck_output) if self.deck_output in self.outputs else None
        self._batch = None if self.per_sample else getattr(self.est, "update_many", None)
        T, S = self.curve_lags.size, self.scored_lags.size
        self.curve_sse, self.curve_n = np.zeros((T, k)), np.zeros((T, k))
        self.bound_ss, self.bound_n = np.zeros((S, k)), np.zeros((S, k))
        self.bound_finite = np.ones((S, k), bool)
        # coverage of the 95 % band at the scored lags: targets inside, finite errors, σ finite wherever scored
        self.cover_in, self.cover_n = np.zeros((S, k)), np.zeros((S, k))
        self.cover_sigma_ok = np.ones((S, k), bool)
        # estimation sums over the scored samples where the error is finite
        self.est_n, self.est_se, self.est_ss = np.zeros(k), np.zeros(k), np.zeros(k)
        self.est_truth = Moments(k)
        L = int(self.curve_lags.max()) if T else 0
        self._L = L
        # the tail: predictions (curve lags) and σ (scored lags) of the last L issue times, NaN before the start
        self._tail_pm = np.full((L, T, k), np.nan)
        self._tail_ps = np.full((L, S, k), np.nan)
        self._tail_valid = np.zeros(L, bool)
        self._s0 = None  # first scored issue time
        self.screen = SampleScreen(self.channels, self.channel_units, self.bad_samples)
        # the truth a replay scores against is the log itself: its bad values are no target (never refused)
        self._truth_screen = SampleScreen(self.outputs, self.channel_units, BadSamplePolicy.DROPOUT, warn=False)

    # ------------------------------------------------------------------------------------------ feeding
    def feed(self, t: np.ndarray, Z: np.ndarray, truth: np.ndarray, valid: np.ndarray) -> None:
        """Filter the next segment: ``t`` (n,) s, ``Z`` (n, p) measurements, ``truth`` (n, k) true outputs,
        ``valid`` (n,) the scored issue times (a suffix of the record: t ≥ skip)."""
        n0 = self.done
        n = len(t)
        if n0 == 0 and n >= 2 and n == self.n_total:  # the whole record at once (a replay): refuse a dead channel
            check_not_constant(Z, self.channels, units=self.channel_units)
        Z = self.screen.apply(t, Z)
        truth = self._truth_screen.apply(t, truth)
        if valid.any() and self._s0 is None:
            self._s0 = n0 + int(np.argmax(valid))
        if self._s0 is not None and not valid[max(0, self._s0 - n0):].all():
            raise ValueError("Driver: the scored samples must be a suffix of the record (t ≥ skip)")
        c = max(1, self.chunk)  # blocks end at whole multiples of chunk of the record, whatever the segments
        cuts = {0, n} | {b - n0 for b in range(-(-n0 // c) * c, n0 + n, c)}
        if self.fan_index is not None and 0 < self.fan_index + 1 - n0 < n:
            cuts.add(self.fan_index + 1 - n0)  # end a block right after the fan's issue sample
        bounds = sorted(cuts)
        for a, b in zip(bounds[:-1], bounds[1:]):
            self._block(n0 + a, t[a:b], Z[a:b], truth[a:b], valid[a:b])
            self.done = n0 + b
            if self.fan_index is not None and self.done == self.fan_index + 1:
                self._issue_fan(t[b - 1])
            if self.progress is not None:
                self.progress("filter", self.done, self.n_total)

    def clean_truth(self, t: np.ndarray, truth: np.ndarray) -> np.ndarray:
        """``truth`` (n, k) with the values the screen would refuse as NaN (no target), as :meth:`feed` scores it."""
        return self._truth_screen.apply(t, truth)

    @classmethod
    def online(cls, est, info: EstimatorInfo, outputs: tuple[str, ...], *, channels: tuple[str, ...] = (),
               channel_units: dict | None = None,
               bad_samples: BadSamplePolicy | str = BadSamplePolicy.DROPOUT) -> "Driver":
        """A driver for :meth:`step` alone: no record, no sink, no scores (the screen as in :meth:`feed`)."""
        none = np.zeros(0, int)
        return cls(est, info, outputs=tuple(outputs), n_total=0, scored_horizons_s=(), scored_lags=none,
                   curve_lags=none, dt=1.0, sink=None, per_sample=True, channels=tuple(channels),
                   channel_units=dict(channel_units or {}), bad_samples=bad_samples)

    def step(self, t: float, z: np.ndarray, horizons_s: np.ndarray):
        """One sample through the estimator with the checks of :meth:`feed`: ``t`` s, ``z`` (p,), forecasts at
        ``horizons_s`` (H,) s.  Returns (mean (k,), σ (k,) or None, forecast (H, k), its σ or None, extras)."""
        tt = np.array([float(t)])
        Z = self.screen.apply(tt, np.asarray(z, float).reshape(1, -1))
        mean, sig, pm, ps, extras, _ = self._run_estimator(self.done, tt, Z, horizons_s)
        self._check(tt, mean, sig, pm, ps, H=len(horizons_s))
        self.done += 1
        return (mean[0], None if sig is None else sig[0], pm[0], None if ps is None else ps[0],
                {kk: vv[0] for kk, vv in extras.items()})

    def _run_estimator(self, i0, t, Z, horizons=None):
        horizons = self.horizons if horizons is None else horizons
        name, k, H = self.info.name, len(self.outputs), len(horizons)
        cur = i0
        cov = None
        try:
            if self._batch is not None:
                out: BatchOutput = self._batch(t, Z, horizons)
                mean = np.asarray(out.mean, float)
                sig = None if out.sigma is None else np.asarray(out.sigma, float)
                pm = np.asarray(out.pred_mean, float)
                ps = None if out.pred_sigma is None else np.asarray(out.pred_sigma, float)
                extras = {kk: np.asarray(vv, float) for kk, vv in (out.extras or {}).items()}
                cov = getattr(out, "cov", None)
                return mean, sig, pm, ps, extras, cov
            n = len(t)
            mean, sig, pm, ps, extras = np.full((n, k), np.nan), None, np.full((n, H, k), np.nan), None, {}
            for j in range(n):
                cur = i0 + j
                e: Estimate = self.est.update(float(t[j]), Z[j])
                f: Forecast = self.est.predict(horizons)
                em, fm = np.asarray(e.mean, float), np.asarray(f.mean, float)
                if em.shape != (k,):
                    raise _err(name, t[j], f"estimate of shape {em.shape}, expected ({k},) for outputs {self.outputs}")
                if fm.shape != (H, k):
                    raise _err(name, t[j], f"forecast of shape {fm.shape}, expected ({H}, {k})")
                mean[j], pm[j] = em, fm
                if e.cov is not None:
                    if cov is None:
                        cov = np.full((n, k, k), np.nan)
                    cov[j] = e.cov
                es = e.sigma if e.sigma is not None else (np.sqrt(np.diag(e.cov)) if e.cov is not None else None)
                if es is not None:
                    if sig is None:
                        sig = np.full((n, k), np.nan)
                    sig[j] = es
                if f.sigma is not None:
                    if ps is None:
                        ps = np.full((n, H, k), np.nan)
                    ps[j] = f.sigma
                for kk, vv in (e.extras or {}).items():
                    if kk not in extras:
                        extras[kk] = np.full(n, np.nan)
                    extras[kk][j] = vv
            return mean, sig, pm, ps, extras, cov
        except (EstimatorError, KeyboardInterrupt):
            raise
        except Exception as exc:  # noqa: BLE001 - an estimator's failure is reported as the estimator's
            raise _err(name, t[cur - i0], f"raised {type(exc).__name__}: {exc}") from exc

    def _check(self, t, mean, sig, pm, ps=None, H=None):
        name, k, H = self.info.name, len(self.outputs), self.H if H is None else H
        if mean.shape != (len(mean), k):
            raise _err(name, t[0], f"estimate of shape {mean.shape[1:]}, expected ({k},) for outputs {self.outputs}")
        if pm.shape[1:] != (H, k):
            raise _err(name, t[0], f"forecast of shape {pm.shape[1:]}, expected ({H}, {k})")
        if sig is not None and sig.shape != mean.shape:
            raise _err(name, t[0], f"sigma of shape {sig.shape[1:]}, expected ({k},)")
        for what, s in (("sigma", sig), ("forecast sigma", ps)):
            bad = None if s is None else ((s < 0) | np.isinf(s)).reshape(len(s), -1)
            if bad is not None and bad.any():
                i = int(np.argmax(bad.any(axis=1)))
                value = s.reshape(len(s), -1)[i][bad[i]][0]
                raise _err(name, t[i], f"{what} {value:g}: a σ must be ≥ 0 and finite (NaN for none)")
        lo = int(np.searchsorted(t, self.info.ready_after_s, side="left"))
        if lo < len(mean):
            m = self.est_mask
            bad = ~np.isfinite(mean[lo:, m]).all(axis=1) | ~np.isfinite(pm[lo:][:, :, m]).all(axis=(1, 2))
            if bad.any():
                raise _err(name, t[lo + int(np.argmax(bad))], "non-finite estimate or forecast after it declared "
                                                              f"itself ready (ready_after_s = {self.info.ready_after_s:g} s)")

    def _block(self, i0, t, Z, truth, valid) -> None:
        t0 = time.perf_counter()
        mean, sig, pm, ps, extras, cov = self._run_estimator(i0, t, Z)
        self.cost_s += time.perf_counter() - t0
        self._check(t, mean, sig, pm, ps)
        n, k = len(mean), len(self.outputs)
        if self._derived:
            mean, pm = mean.copy(), pm.copy()
            for j, row in self._derived:
                mean[:, j] = mean[:, self._dof_cols] @ row[self._dof_cols]
                pm[:, :, j] = pm[:, :, self._dof_cols] @ row[self._dof_cols]
        sigma = np.full((n, k), np.nan) if sig is None else sig
        psb = None if ps is None else np.broadcast_to(ps, pm.shape)
        sink, N = self.sink, self.n_total
        for j, o in enumerate(self.outputs):
            sink.write(SeriesKey("est", o), i0, mean[:, j])
            sink.write(SeriesKey("sigma", o), i0, sigma[:, j])
        for name, v in extras.items():  # the estimator's own per-sample extras, under its names
            sink.write(SeriesKey("estimator", name), i0, v.astype(int) if name == "nis_dof" else v)
        # predictions at the scored horizons, at the time they predict (issue i → row i + lag, kept below N)
        # (the first lag rows predict nothing: the sink fills that gap with NaN)
        for h, lag, p in zip(self.scored_horizons_s, self.scored_lags, self._pos_scored):
            a0, rows = i0 + lag, min(n, max(0, N - i0 - lag))
            if rows <= 0:
                continue
            for j, o in enumerate(self.outputs):
                yp = pm[:rows, p, j]
                sv = np.full(rows, np.nan) if psb is None else psb[:rows, p, j]
                sink.write(SeriesKey("pred", o, horizon_s=h), a0, yp)
                sink.write(SeriesKey("pred_sigma", o, horizon_s=h), a0, np.where(np.isnan(yp), np.nan, sv))
        if self.deck_lags:
            z = np.abs(pm[:, self._pos_deck, self._j_deck])  # (n, W)
            s_ = None if psb is None else psb[:, self._pos_deck, self._j_deck]
            if s_ is None or not np.isfinite(s_).all():
                self.deck_has_sigma = False
            for margin in self.deck_margins:
                if margin == 0.0:
                    flags = np.all(z < self.deck_threshold, axis=1)
                elif self.deck_has_sigma:
                    flags = np.all(z + margin * s_ < self.deck_threshold, axis=1)
                else:
                    flags = np.zeros(n, bool)
                sink.write(deck_flag_key(margin), i0, flags)
        # estimation sums over the scored samples where the error is finite
        err = mean - truth
        ok = np.isfinite(err) & valid[:, None]
        self.est_n += ok.sum(axis=0)
        self.est_se += np.square(np.where(ok, err, 0.0)).sum(axis=0)
        self.est_ss += np.square(np.where(ok, sigma, 0.0)).sum(axis=0)
        self.est_truth.add(truth, ok)
        self._score_predictions(i0, n, pm, psb, truth)
        if cov is not None:
            self.has_cov = True
        if self.on_block is not None:
            self.on_block(i0, mean, sigma, cov, truth)
        if self.on_forecast is not None:
            self.on_forecast(i0, pm[:, self._pos_scored], None if psb is None else psb[:, self._pos_scored])

    def _score_predictions(self, i0, n, pm, psb, truth) -> None:
        """Add the errors of every prediction whose target falls in this block (issued here or in the tail)."""
        L, s0 = self._L, self._s0
        if s0 is None:
            s0 = self.n_total  # nothing scored yet
        elif callable(self.band_var):
            self.band_var = np.asarray(self.band_var(), float)
        Pc = pm[:, self._pos_curve]                     # (n, T, k)
        Ps = None if psb is None else psb[:, self._pos_scored]
        for c, lag in enumerate(self.curve_lags):
            # issue times i with target i + lag in [i0, i0 + n) and i ≥ s0: from the tail (i < i0) and this block
            lo = max(i0 - lag, s0)
            for src, a, b, base in (("tail", lo, min(i0, i0 + n - lag), i0 - L), ("block", max(lo, i0), i0 + n - lag, i0)):
                if b <= a:
                    continue
                P = self._tail_pm if src == "tail" else Pc
                e = P[a - base: b - base, c] - truth[a + lag - i0: b + lag - i0]
                fin = np.isfinite(e)
                self.curve_sse[c] += np.square(np.where(fin, e, 0.0)).sum(axis=0)
                self.curve_n[c] += fin.sum(axis=0)
        for s, lag in enumerate(self.scored_lags):
            lo = max(i0 - lag, s0)
            for src, a, b, base in (("tail", lo, min(i0, i0 + n - lag), i0 - L), ("block", max(lo, i0), i0 + n - lag, i0)):
                if b <= a:
                    continue
                if src == "tail":
                    sv = self._tail_ps[a - base: b - base, s]
                else:
                    sv = np.full((b - a, len(self.outputs)), np.nan) if Ps is None else Ps[a - base: b - base, s]
                self.bound_finite[s] &= np.isfinite(sv).all(axis=0)
                self.bound_ss[s] += (sv ** 2).sum(axis=0)
                self.bound_n[s] += b - a
                if self.band_var is not None:
                    P = self._tail_pm if src == "tail" else Pc
                    e = P[a - base: b - base, self._scored_in_curve[s]] - truth[a + lag - i0: b + lag - i0]
                    fin = np.isfinite(e)
                    with np.errstate(invalid="ignore"):
                        inside = np.abs(e) <= Z95 * np.sqrt(sv ** 2 + self.band_var)
                    self.cover_in[s] += (inside & fin).sum(axis=0)
                    self.cover_n[s] += fin.sum(axis=0)
                    self.cover_sigma_ok[s] &= (np.isfinite(sv) | ~fin).all(axis=0)
        if L:  # the tail: the last L issue times
            if n >= L:
                self._tail_pm[:] = Pc[n - L:]
                if Ps is not None:
                    self._tail_ps[:] = Ps[n - L:]
                else:
                    self._tail_ps[:] = np.nan
            else:
                self._tail_pm[:-n] = self._tail_pm[n:]
                self._tail_pm[-n:] = Pc
                self._tail_ps[:-n] = self._tail_ps[n:]
                self._tail_ps[-n:] = np.nan if Ps is None else Ps

    def _issue_fan(self, t_last: float) -> None:
        t0 = time.perf_counter()
        try:
            fan = self.est.predict(np.asarray(self.fan_tau, float))
            fm = np.array(fan.mean, float)
            for j, row in self._derived:
                fm[:, j] = fm[:, self._dof_cols] @ row[self._dof_cols]
            self.fan = Forecast(mean=fm, sigma=fan.sigma)
        except Exception as exc:  # noqa: BLE001
            raise _err(self.info.name, t_last, f"raised {type(exc).__name__} in predict: {exc}") from exc
        self.cost_s += time.perf_counter() - t0
