"""Baseline estimators beside the report's Kalman filter: an autoregressive predictor and two zero-skill
references.  Each satisfies the estimator protocol (:mod:`.protocol`) and has a batch ``update_many``
equal to its per-sample path (tests/test_estimation_baselines.py).

``ar`` — :class:`ARPredictor`
    The standard data-driven baseline of the ship-motion-prediction literature: one AR(p) per measured
    channel (univariate; no cross-channel terms), order by AIC or BIC, fitted causally on the last
    ``window_s`` of samples and refitted every ``refit_every_s`` (:mod:`.autoregression`).  It models
    the *measurement* z = y + v.  With v white and of known variance R (``ctx.noise_variance``, the
    sensors' datasheet figure), and e_t = z_t − ẑ_{t|t−1} the AR's innovation of variance σ²:

    * estimate ŷ_t = ẑ_{t|t−1} + g e_t, g = max(0, 1 − R/σ²) (E[v_t | e_t] = (R/σ²) e_t), with
      Var(y_t − ŷ_t) = (1 − g)² σ² − 2(1 − g) R + R (= R − R²/σ² when g > 0);
    * forecast ŷ_{t+m} = ẑ_{t+m|t} (v_{t+m} is independent of the past), variance σ² Σ_{j<m} ψ_j² − R.

    These σ are the AR's **model-based** σ (its own innovation variance and ψ-weights), not calibrated
    to the truth.  Horizons are rounded to whole samples of ``ctx.dt_s``; horizon 0 is the estimate.
    Outputs that are not measured channels (sway when only roll is measured, deck points) are NaN and
    not in ``EstimatorInfo.estimates`` (the testbench derives deck motion from the rigid-body ones).
    Dropouts (NaN in z): the estimate is the one-step forecast ẑ_{t|t−1}; the regressors and the fit
    window **hold the last value** (0 before the first one).  The AR is a model in samples of ``dt_s``:
    a sample that comes Δ after the previous one is round(Δ/dt_s) samples later, and the samples in
    between are dropouts (a real log's gaps, e.g. a buoy's file joins); a sample sooner than half a
    period after the previous one is an error.  A gap of ``max_order`` missing samples or more (longer than
    any lag the AR can hold: its memory) restarts the lag buffer and the fit window instead: the lags are
    set to the fitted mean μ, so the forecast is μ just after the gap and the lags refill with the new
    samples; until a channel has as many new samples as its order, the forecast's σ is at least the fit
    window's standard deviation (the AR's unconditional spread, less R), and the next refit waits for ``first_fit_s``
    of new samples (the fits in force are kept).  A 10-h gap costs one restart, not 10 h of dropouts.

``persistence`` — :class:`PersistenceEstimator`
    Last measurement held: the estimate of a measured output is its latest finite measurement (0, the
    mean motion, before the first), and the forecast at every horizon is that value.  A held value expires
    ``hold_s`` after it was measured (a dropout longer than that, or a sample after a long gap that is
    itself a dropout, gives 0, the mean motion, not a value from before the gap).

``zero`` — :class:`ZeroEstimator`
    The mean motion: estimate and forecast 0 for every output.  Its normalised error is 1 by
    construction (the truth RMS): the skill-less reference.

Neither reference gives a σ.
"""

from __future__ import annotations

import importlib
import logging
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .autoregression import CRITERIA, TRENDS, ARFit, fit_ar, forecast_rows
from ..protocol import BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast, positive_param

LOG = logging.getLogger(__name__)

__all__ = ["ARPredictor", "PersistenceEstimator", "ZeroEstimator", "steps_between", "compiled"]

VERSION = "1"


_COMPILED: dict[str, object] = {}


def compiled(name: str):
    """This package's compiled per-sample module ``name`` (numba: :mod:`.ar_step`, :mod:`.combination_step`),
    imported on first use: numba's import and the module's compilation, or its load from numba's cache, cost
    0.2-2.5 s once per process, which a replay (the batch paths) never pays.  None where numba cannot load:
    the numpy per-sample paths then give the same numbers, slower."""
    if name not in _COMPILED:
        try:
            _COMPILED[name] = importlib.import_module(f"{__package__}.{name}")
        except ImportError as exc:
            LOG.warning("the compiled per-sample path %s is unavailable (%s): using numpy", name, exc)
            _COMPILED[name] = None
    return _COMPILED[name]


def _horizon_steps(name: str, horizons_s, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(horizons (H,) s, steps (H,) whole samples) with a named error for a bad horizon."""
    h = np.atleast_1d(np.asarray(horizons_s, dtype=float))
    if h.ndim != 1 or not np.all(np.isfinite(h)) or np.any(h < 0):
        raise EstimatorError(f"estimator {name!r}: horizons must be a 1-D array of finite times >= 0 s, got {h!r}")
    return h, np.rint(h / dt_s).astype(np.int64)


def steps_between(name: str, t: np.ndarray, t_last: float | None, dt_s: float) -> np.ndarray:
    """(N,) whole samples of ``dt_s`` s from each time stamp of ``t`` (N,) s to its predecessor (the first's is
    ``t_last``, the last one seen; 1 when there is none): round(Δ/dt), so a gap of k missing samples is k + 1.
    Raises :class:`EstimatorError` naming the estimator for a step below half a period."""
    full = t if t_last is None else np.concatenate([[t_last], t])
    d = np.diff(full)
    bad = np.flatnonzero(~(d >= 0.5 * dt_s))
    if bad.size:
        j = int(bad[0])
        raise EstimatorError(f"estimator {name!r}: sample at t = {full[j + 1]:.6g} s comes {d[j]:.6g} s after the "
                             f"previous one, less than half the sample period dt_s = {dt_s:g} s")
    steps = np.rint(d / dt_s).astype(np.int64)
    return steps if t_last is not None else np.concatenate([[1], steps])


def _check_z(name: str, z, p: int, t_s: float) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    if z.shape != (p,):
        raise EstimatorError(f"estimator {name!r}: measurement at t = {t_s:.6g} s has shape {z.shape}, "
                             f"expected ({p},) (one value per channel)")
    return z


@dataclass(frozen=True, eq=False)
class _Rows:
    """Forecast rows of one fit for one set of horizons: per modelled channel (H, p_c) rows, the same
    zero-padded to the largest order (H, m, P), and (H, m) σ of the forecast of y, the mask of step-0 horizons
    (those return the estimate) and the horizons' steps (H,)."""

    rows: tuple[np.ndarray, ...]
    padded: np.ndarray  # (H, m, P)
    sigma: np.ndarray  # (H, m)
    zero: np.ndarray  # (H,) bool
    steps: np.ndarray  # (H,) samples
    any_zero: bool
    padded_m: np.ndarray  # (m, H, P) ``padded`` channel-major: one stacked matmul (cheaper than an einsum)
    zero_at: np.ndarray  # (H0,) the step-0 horizons' indices


class ARPredictor:
    """An AR(p) predictor per measured channel (see the module docstring).

    Parameters
    ----------
    window_s : float, s (default 600)
        Length of the sliding fit window and of the wait before the first fit (``ready_after_s``).
        600 s is about 70 encounter periods of the report's sea state 5: the AR's parameter error adds
        about p/N ≈ 80/6000 ≈ 1.3 % to the innovation variance at 0.1 s sampling.
    refit_every_s : float, s (default 120)
        The model is refitted on the latest window this often (a sea that changes within minutes).
        A refit costs O(n·P + P³) per channel for n samples and P = ``max_order`` (:mod:`.autoregression`).
    max_order : int, samples (default 80)
        The largest AR order searched: 8 s of lags at 0.1 s, about one wave period of sea state 5.
        At 0.1 s sampling AIC wants long lags: on the DD-963's model-consistent records it chose 35-40
        for heave, pitch, sway and roll with a cap of 40, and 50-80 with a cap of 80, which cut the roll
        error at 2 s from 0.54 to 0.43 of the roll RMS with the report's sensors.
    criterion : "aic" | "bic" (default "aic")
    trend : "c" | "n" (default "c")
        "c" fits each channel's mean (a static heel, a trim, a sensor offset); "n" forecasts about zero,
        which suits motions known to be zero-mean and saves the mean's sampling error on slow channels.
    first_fit_s : float, s (default: ``window_s``)
        The first fit (and ``ready_after_s``), on the samples so far; the window then grows to ``window_s``.
    """

    name = "ar"

    def __init__(self, *, window_s: float = 600.0, refit_every_s: float = 120.0, max_order: int = 80,
                 criterion: Literal["aic", "bic"] = "aic", trend: Literal["c", "n"] = "c",
                 first_fit_s: float | None = None):
        self.window_s = positive_param(self.name, "window_s", window_s)
        self.refit_every_s = positive_param(self.name, "refit_every_s", refit_every_s)
        self.first_fit_s = self.window_s if first_fit_s is None else positive_param(self.name, "first_fit_s",
                                                                                      first_fit_s, "s")
        if self.first_fit_s > self.window_s:
            raise EstimatorError(f"estimator {self.name!r}: params.first_fit_s = {self.first_fit_s:g} s exceeds "
                                 f"window_s = {self.window_s:g} s")
        if isinstance(max_order, bool) or not isinstance(max_order, int) or max_order < 1:
            raise EstimatorError(f"estimator 'ar': params.max_order must be an integer >= 1, got {max_order!r}")
        self.max_order = max_order
        if criterion not in CRITERIA:
            raise EstimatorError(f"estimator 'ar': params.criterion must be one of {CRITERIA}, got {criterion!r}")
        self.criterion = criterion
        if trend not in TRENDS:
            raise EstimatorError(f"estimator 'ar': params.trend must be one of {TRENDS}, got {trend!r}")
        self.trend = trend
        self._ctx: EstimatorContext | None = None

    # ------------------------------------------------------------------------------------------ protocol
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        """Set up the channel models; ``rng`` is unused (the AR is deterministic)."""
        dt = float(ctx.dt_s)
        L = int(round(self.window_s / dt))
        L0 = int(round(self.first_fit_s / dt))
        if L0 < 4 * (self.max_order + 2):
            what = "window_s" if self.first_fit_s == self.window_s else "first_fit_s"
            raise EstimatorError(f"estimator {self.name!r}: params.{what} = {L0 * dt:g} s is {L0} samples at dt = "
                                 f"{dt:g} s; an AR search up to max_order = {self.max_order} needs at least "
                                 f"{4 * (self.max_order + 2)} samples")
        self._ctx = ctx
        self._dt = dt
        self._L = L
        self._L0 = L0
        self._n_refit = max(1, int(round(self.refit_every_s / dt)))
        self._out_idx = np.array([j for j, o in enumerate(ctx.outputs) if o in ctx.channels], dtype=np.int64)
        modelled = tuple(ctx.outputs[j] for j in self._out_idx)
        self._ch_idx = np.array([ctx.channels.index(o) for o in modelled], dtype=np.int64)
        self._R = np.array([float(ctx.noise_variance.get(o, 0.0)) for o in modelled])
        m = len(modelled)
        self._k = len(ctx.outputs)
        self._p = len(ctx.channels)
        # every output a channel, in order: the per-sample path then needs no index into (k,) (a stream's
        # cost is its count of numpy calls, not their size)
        self._out_all = bool(np.array_equal(self._out_idx, np.arange(self._k)))
        self._ch_all = bool(np.array_equal(self._ch_idx, np.arange(self._p)))
        self._nan_k = np.full(self._k, np.nan)
        self._hist = np.zeros((m, 2 * L))  # double-written ring: the last L held values are always contiguous
        self._last = np.zeros(m)
        self._n = 0  # samples seen (on the regular grid: a gap's samples count)
        self._fresh = 0  # samples since the start or the last restart (a long gap)
        self._t_last: float | None = None
        self._fits: tuple[ARFit, ...] | None = None
        self._gain = np.zeros(m)
        self._est_sigma = np.full(m, np.nan)
        self._onestep_sigma = np.full(m, np.nan)
        self._stat_sigma = np.full(m, np.nan)
        self._mu = np.zeros(m)
        self._phi = np.zeros((m, 0))  # (m, P) the fits' φ zero-padded to the largest order P
        self._orders = np.zeros(m, dtype=np.int64)
        self._order_max = 0
        self._warned_low = False
        self._rows_cache: dict[bytes, _Rows] = {}
        self._h_cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self._mean = np.full(self._k, np.nan)
        self._sigma = np.full(self._k, np.nan)
        self.n_restarts = 0
        if m == 0:
            LOG.warning("estimator 'ar': none of the outputs %s is a measured channel %s: every output is NaN",
                        ctx.outputs, ctx.channels)
        return EstimatorInfo(name=self.name, version=VERSION, estimates=modelled, has_sigma=True,
                             ready_after_s=self.first_fit_s,
                             notes={"window_s": self.window_s, "refit_every_s": self.refit_every_s,
                                    "max_order": self.max_order, "criterion": self.criterion, "trend": self.trend,
                                    "sigma": "the AR's model-based σ (innovation variance and ψ-weights)"})

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        """Take one measurement vector (p,), NaN for a dropout; return the estimate (k,) and its σ."""
        self._require_started()
        z = _check_z(self.name, z, self._p, t_s)
        missing = self._missing_before(float(t_s))
        if missing >= self.max_order:
            self._restart(missing)
        elif missing:
            self._fill_gap(missing)
        self._t_last = float(t_s)
        zc = z if self._ch_all else z[self._ch_idx]
        L = self._L
        i = self._n % L
        if self._fits is not None and not self._refit_due(self._fresh + 1) and (k := compiled("ar_step")) is not None:
            self._n += 1
            self._fresh += 1
            est, sig = np.empty(self._last.size), np.empty(self._last.size)
            k.update(zc, self._last, self._hist, i, L, self._phi, self._mu, self._gain, self._est_sigma,
                     self._onestep_sigma, est, sig)
            return self._estimate_out(est, sig)
        fin = np.isfinite(zc)
        val = np.where(fin, zc, self._last)
        self._last = val
        self._hist[:, i] = val
        self._hist[:, i + L] = val
        self._n += 1
        self._fresh += 1
        if self._refit_due(self._fresh):
            self._refit(self._hist[:, i + 1: i + 1 + L][:, L - min(self._fresh, L):])
        if self._fits is None:
            mean, sigma = self._nan_k.copy(), self._nan_k.copy()
        else:
            P = self._phi.shape[1]
            prev = self._hist[:, i + L - P: i + L][:, ::-1] - self._mu[:, None]  # s_{t−1} − μ: z_{t−1} … z_{t−P}
            zhat = self._mu + np.einsum("mp,mp->m", self._phi, prev)
            est = np.where(fin, zhat + self._gain * (val - zhat), zhat)
            sig = np.where(fin, self._est_sigma, self._onestep_sigma)
            return self._estimate_out(est, sig)
        self._mean, self._sigma = mean, sigma
        return Estimate(mean=mean.copy(), sigma=sigma.copy())

    def _estimate_out(self, est: np.ndarray, sig: np.ndarray) -> Estimate:
        """The modelled channels' estimate and σ (m,) as the outputs' (k,), kept for horizon 0."""
        if self._out_all:
            mean, sigma = est, sig
        else:
            mean, sigma = self._nan_k.copy(), self._nan_k.copy()
            mean[self._out_idx], sigma[self._out_idx] = est, sig
        self._mean, self._sigma = mean, sigma
        return Estimate(mean=mean.copy(), sigma=sigma.copy())

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        """Forecast (H, k) and σ (H, k) at ``horizons_s`` (H,) s from now (rounded to whole samples)."""
        self._require_started()
        h, steps = self._horizons(horizons_s)
        if self._fits is None:
            return Forecast(mean=np.full((h.size, self._k), np.nan), sigma=np.full((h.size, self._k), np.nan))
        rw = self._rows_for(steps)
        i = (self._n - 1) % self._L
        P = self._phi.shape[1]
        if (k := compiled("ar_step")) is not None:
            pm = np.empty((h.size, self._phi.shape[0]))
            k.forecast(self._hist, i, self._L, rw.padded_m, self._mu, pm)
        else:
            s = self._hist[:, i + self._L + 1 - P: i + self._L + 1][:, ::-1] - self._mu[:, None]  # s_t − μ, newest first
            pm = self._mu + np.matmul(rw.padded_m, s[:, :, None])[..., 0].T  # (H, m)
        ps = self._refill_sigma(rw.sigma, self._fresh)  # (may be the cached rows' own σ: copied below)
        if self._out_all:
            mean, sigma = pm, ps.copy()
            if rw.any_zero:
                mean[rw.zero_at] = self._mean
                sigma[rw.zero_at] = self._sigma
            return Forecast(mean=mean, sigma=sigma)
        mean = np.full((h.size, self._k), np.nan)
        sigma = np.full((h.size, self._k), np.nan)
        mean[:, self._out_idx] = pm
        sigma[:, self._out_idx] = ps
        if rw.any_zero:
            mean[np.ix_(rw.zero, self._out_idx)] = self._mean[self._out_idx]
            sigma[np.ix_(rw.zero, self._out_idx)] = self._sigma[self._out_idx]
        return Forecast(mean=mean, sigma=sigma)

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` updates each followed by ``predict(horizons_s)``, vectorised between refits; the
        samples of a short gap are dropouts and a long gap restarts the lag buffer, as in :meth:`update`."""
        self._require_started()
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        N = t.size
        if Z.shape != (N, self._p):
            raise EstimatorError(f"estimator {self.name!r}: update_many needs Z of shape ({N}, {self._p}), "
                                 f"got {Z.shape}")
        if N == 0:
            return self._update_regular(t, Z, horizons_s)
        gaps = self._steps_between(t)  # (N,) samples since the previous one, 1 on a regular record
        if np.all(gaps == 1):
            return self._update_regular(t, Z, horizons_s)
        long = np.flatnonzero(gaps - 1 >= self.max_order)
        if long.size:  # pieces between the long gaps, each after its restart
            parts = []
            for a, b in zip(np.r_[0, long], np.r_[long, N]):
                if a == b:
                    continue
                if a in long:
                    self._restart(int(gaps[a]) - 1)
                    self._t_last = float(t[a]) - self._dt
                parts.append(self.update_many(t[a:b], Z[a:b], horizons_s))
            return BatchOutput(**{k: np.concatenate([getattr(o, k) for o in parts])
                                  for k in ("mean", "sigma", "pred_mean", "pred_sigma")})
        pos = np.cumsum(gaps) - 1  # each real sample's place on the regular grid
        t0 = t[0] - (gaps[0] - 1) * self._dt
        tf = t0 + self._dt * np.arange(pos[-1] + 1)
        tf[pos] = t
        Zf = np.full((tf.size, self._p), np.nan)
        Zf[pos] = Z
        out = self._update_regular(tf, Zf, horizons_s)
        self._t_last = float(t[-1])
        return BatchOutput(mean=out.mean[pos], sigma=out.sigma[pos], pred_mean=out.pred_mean[pos],
                           pred_sigma=out.pred_sigma[pos])

    def _update_regular(self, t: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """The batch path on samples every ``dt_s`` (the gaps already filled with dropouts)."""
        N = t.size
        h, steps = self._horizons(horizons_s)
        H, k, L = h.size, self._k, self._L
        out_mean = np.full((N, k), np.nan)
        out_sigma = np.full((N, k), np.nan)
        pred_mean = np.full((N, H, k), np.nan)
        pred_sigma = np.full((N, H, k), np.nan)
        if N == 0:
            return BatchOutput(mean=out_mean, sigma=out_sigma, pred_mean=pred_mean, pred_sigma=pred_sigma)
        zc = Z[:, self._ch_idx].T  # (m, N)
        fin = np.isfinite(zc)
        # hold the last value through dropouts: forward fill from the carried value
        idx = np.where(fin, np.arange(N)[None, :], -1)
        np.maximum.accumulate(idx, axis=1, out=idx)
        held = np.where(idx >= 0, np.take_along_axis(np.where(fin, zc, 0.0), np.maximum(idx, 0), axis=1),
                        self._last[:, None])
        n0, f0 = self._n, self._fresh
        prior = self._window_values(self._hist.shape[1] // 2)  # (m, L) chronological (older than f0: the restart's μ)
        ext = np.concatenate([prior, held], axis=1)
        off = prior.shape[1]
        fresh = f0 + 1 + np.arange(N)  # samples since the restart after each update
        refits = [int(b) for b in np.flatnonzero(self._refit_due_array(fresh))]
        bounds = refits + [N]
        seg_starts = [0] + refits
        for a, b in zip(seg_starts, bounds):
            if a == b:
                continue
            if a in refits:
                self._refit(ext[:, off + a + 1 - min(int(fresh[a]), L): off + a + 1])
            if self._fits is None:
                continue
            rw = self._rows_for(steps)
            cols = self._out_idx
            for c, f in enumerate(self._fits):
                p, j = f.order, cols[c]
                # s_i for i in [a−1, b): rows of the p newest held values, newest first
                if p:
                    win = sliding_window_view(ext[c, off + a - p: off + b], p)[:, ::-1] - f.mean  # (b − a + 1, p)
                else:
                    win = np.zeros((b - a + 1, 0))
                zhat = f.mean + win[:-1] @ f.phi  # ẑ_{i|i−1} for i in [a, b)
                zi, fi = zc[c, a:b], fin[c, a:b]
                est = np.where(fi, zhat + self._gain[c] * (np.where(fi, zi, 0.0) - zhat), zhat)
                out_mean[a:b, j] = est
                out_sigma[a:b, j] = np.where(fi, self._est_sigma[c], self._onestep_sigma[c])
                pm = f.mean + win[1:] @ rw.rows[c].T  # (b − a, H)
                pm[:, rw.zero] = est[:, None]
                pred_mean[a:b, :, j] = pm
                ps = np.broadcast_to(rw.sigma[:, c], (b - a, H)).copy()
                refill = fresh[a:b] < p
                if refill.any():
                    ps[refill] = self._refill_sigma(rw.sigma[:, c:c + 1], 0, channel=c)[:, 0]
                ps[:, rw.zero] = out_sigma[a:b, j][:, None]
                pred_sigma[a:b, :, j] = ps
        # carry the state as the per-sample path leaves it
        self._load_window(ext[:, max(0, ext.shape[1] - L):], n0 + N)
        self._fresh = f0 + N
        self._last = held[:, -1].copy()
        self._t_last = float(t[-1])
        self._mean, self._sigma = out_mean[-1].copy(), out_sigma[-1].copy()
        return BatchOutput(mean=out_mean, sigma=out_sigma, pred_mean=pred_mean, pred_sigma=pred_sigma)

    # ------------------------------------------------------------------------------------------ internals
    @property
    def fits(self) -> tuple[ARFit, ...] | None:
        """The AR fits in force, one per modelled channel (None before the first fit)."""
        return self._fits

    def _require_started(self) -> None:
        if self._ctx is None:
            raise EstimatorError(f"estimator {self.name!r}: start(ctx, rng=...) must be called before update/predict")

    def _horizons(self, horizons_s) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_horizon_steps` of the asked horizons, the last asked set kept (a replay asks the same each time)."""
        h = np.asarray(horizons_s, dtype=float)
        key = h.tobytes()
        hit = self._h_cache
        if hit is None or hit[0] != key:
            hit = (key, *_horizon_steps(self.name, h, self._dt))
            self._h_cache = hit
        return hit[1], hit[2]

    def _missing_before(self, t_s: float) -> int:
        """The dropouts between the previous sample and one at ``t_s`` s (round(Δ/dt) − 1), or an error for a
        sample sooner than half a period after the previous one."""
        if self._t_last is None:
            return 0
        d = t_s - self._t_last
        if d >= 0.5 * self._dt:
            return int(round(d / self._dt)) - 1
        return int(self._steps_between(np.array([t_s]))[0]) - 1  # raises the named error

    def _steps_between(self, t: np.ndarray) -> np.ndarray:
        return steps_between(self.name, t, self._t_last, self._dt)

    def _fill_gap(self, missing: int) -> None:
        """Advance through ``missing`` dropouts (the samples of a short gap), as ``missing`` updates with NaN."""
        t = self._t_last + self._dt * np.arange(1, missing + 1)
        self._update_regular(t, np.full((missing, self._p), np.nan), np.zeros(1))
        self._t_last = float(t[-1])

    def _restart(self, missing: int) -> None:
        """Restart after a gap of ``missing`` ≥ ``max_order`` samples: every lag and the fit window set to μ
        (the fits in force kept), the refit schedule from the next sample on."""
        self._hist[:] = self._mu[:, None] if self._fits is not None else 0.0
        self._last = self._hist[:, 0].copy()
        self._n += missing
        self._fresh = 0
        self.n_restarts += 1
        LOG.info("estimator %r: a gap of %d samples (at least max_order = %d): the lag buffer restarts",
                 self.name, missing, self.max_order)

    def _refit_due(self, n: int) -> bool:
        return n >= self._L0 and (n - self._L0) % self._n_refit == 0

    def _refit_due_array(self, n: np.ndarray) -> np.ndarray:
        return (n >= self._L0) & ((n - self._L0) % self._n_refit == 0)

    def _refit(self, window: np.ndarray) -> None:
        """Fit every channel on ``window`` (m, L) and precompute the estimate's gain and σ."""
        fits = tuple(self._fit_channel(window[c]) for c in range(window.shape[0]))
        s2 = np.array([f.sigma2 for f in fits])
        R = self._R
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.clip(np.where(s2 > 0, 1.0 - R / s2, 0.0), 0.0, 1.0)
        low = s2 < R
        if np.any(low) and not self._warned_low:
            self._warned_low = True
            LOG.warning("estimator 'ar': innovation variance below the sensors' noise variance for %s "
                        "(the AR cannot tell the motion from the noise, or the datasheet noise is overstated): the estimate "
                        "is the one-step forecast "
                        "(logged once per run)",
                        [self._ctx.outputs[j] for j in self._out_idx[low]])
        self._gain = g
        self._est_sigma = np.sqrt(np.maximum((1.0 - g) ** 2 * s2 - 2.0 * (1.0 - g) * R + R, 0.0))
        self._onestep_sigma = np.sqrt(np.maximum(s2 - R, 0.0))
        self._stat_sigma = np.sqrt(np.maximum(np.var(window, axis=1) - R, 0.0))
        self._fits = fits
        self._orders = np.array([f.order for f in fits], dtype=np.int64)
        P = int(self._orders.max()) if fits else 0
        self._order_max = P
        self._phi = np.zeros((len(fits), P))
        for c, f in enumerate(fits):
            self._phi[c, :f.order] = f.phi
        self._mu = np.array([f.mean for f in fits])
        self._rows_cache = {}
        LOG.debug("estimator 'ar': refit at sample %d: orders %s", self._n, [f.order for f in fits])

    def _refill_sigma(self, sigma: np.ndarray, fresh: int, channel: int | None = None) -> np.ndarray:
        """σ (H, m) of the forecast, or (H, 1) of ``channel``, with the fit window's σ where a channel has fewer
        than its order of new samples since a restart (``fresh``)."""
        if fresh >= self._order_max:  # every channel has its order of new samples (the steady case)
            return sigma
        sel = slice(None) if channel is None else slice(channel, channel + 1)
        refill = fresh < self._orders[sel]
        if not refill.any():
            return sigma
        return np.where(refill, np.maximum(sigma, self._stat_sigma[sel]), sigma)

    def _fit_channel(self, x: np.ndarray) -> ARFit:
        """The AR of one channel's window ``x`` (L,): order by the information criterion."""
        return fit_ar(x, max_order=self.max_order, criterion=self.criterion, trend=self.trend)

    def _rows_for(self, steps: np.ndarray) -> _Rows:
        key = steps.tobytes()
        rw = self._rows_cache.get(key)
        if rw is None:
            m, P = self._phi.shape
            rows, sig = [], np.empty((steps.size, m))
            padded = np.zeros((steps.size, m, P))
            for c, f in enumerate(self._fits):
                r, var = forecast_rows(f, steps)
                rows.append(r)
                padded[:, c, :f.order] = r
                sig[:, c] = np.sqrt(np.maximum(var - self._R[c], 0.0))
            rw = _Rows(rows=tuple(rows), padded=padded, sigma=sig, zero=steps == 0, steps=steps,
                       any_zero=bool(np.any(steps == 0)), padded_m=np.ascontiguousarray(padded.transpose(1, 0, 2)),
                       zero_at=np.flatnonzero(steps == 0))
            if len(self._rows_cache) > 16:
                self._rows_cache.clear()
            self._rows_cache[key] = rw
        return rw

    def _window_values(self, w: int | None = None) -> np.ndarray:
        """The last min(fresh, L) held values (m, ·), oldest first (the last ``w`` ≤ L of the ring with ``w``)."""
        n, L = self._n, self._L
        w = min(self._fresh, L) if w is None else w
        i = (n - 1) % L
        return self._hist[:, i + 1 + L - w: i + 1 + L].copy()

    def _load_window(self, values: np.ndarray, n: int) -> None:
        """Write ``values`` (m, w ≤ L; oldest first, the last at sample n − 1) into the ring."""
        L = self._L
        w = values.shape[1]
        pos = (np.arange(n - w, n)) % L
        self._hist[:, pos] = values
        self._hist[:, pos + L] = values
        self._n = n


class _HeldReference:
    """Shared plumbing of the two zero-skill references (no σ, no fit, ready at once)."""

    name = "reference"

    def __init__(self) -> None:
        self._ctx: EstimatorContext | None = None

    def _setup(self, ctx: EstimatorContext, estimates: tuple[str, ...]) -> EstimatorInfo:
        self._ctx = ctx
        self._k = len(ctx.outputs)
        self._p = len(ctx.channels)
        self._mean = np.full(self._k, np.nan)
        self._h_key: bytes | None = None
        return EstimatorInfo(name=self.name, version=VERSION, estimates=estimates, has_sigma=False, ready_after_s=0.0)

    def _require_started(self) -> None:
        if self._ctx is None:
            raise EstimatorError(f"estimator {self.name!r}: start(ctx, rng=...) must be called before update/predict")

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        """The held estimate at every horizon: (H, k)."""
        self._require_started()
        h = np.asarray(horizons_s, dtype=float)
        if self._h_key != h.tobytes():  # checked once per set of horizons (a replay asks the same each time)
            self._H = _horizon_steps(self.name, h, self._ctx.dt_s)[0].size
            self._h_key = h.tobytes()
        return Forecast(mean=np.repeat(self._mean[None], self._H, axis=0))  # one C call (broadcast_to is Python)


class PersistenceEstimator(_HeldReference):
    """Last measurement held (see the module docstring).

    Parameters
    ----------
    hold_s : float, s (default 10)
        How long a measurement is held through dropouts; after that the estimate is 0, the mean motion.  On
        every measured record and scenario of bench/bench_forecast.py persistence's 10-s forecast is already
        worse than the mean (normalised error 1.2-1.9 against 1), so a value older than that carries no skill.
    """

    name = "persistence"

    def __init__(self, *, hold_s: float = 10.0) -> None:
        super().__init__()
        self.hold_s = positive_param(self.name, "hold_s", hold_s, "s")

    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        self._out_idx = np.array([j for j, o in enumerate(ctx.outputs) if o in ctx.channels], dtype=np.int64)
        self._ch_idx = np.array([ctx.channels.index(ctx.outputs[j]) for j in self._out_idx], dtype=np.int64)
        info = self._setup(ctx, tuple(ctx.outputs[j] for j in self._out_idx))
        self._mean[self._out_idx] = 0.0
        self._t_held = np.full(self._out_idx.size, -np.inf)  # when each held value was measured (s)
        # outputs and channels the same, in order: the per-sample path runs on the few floats
        self._same = bool(np.array_equal(self._out_idx, np.arange(self._k))
                          and np.array_equal(self._ch_idx, np.arange(self._p)))
        return info

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        self._require_started()
        z = _check_z(self.name, z, self._p, t_s)
        if self._same:  # the same rule as below, channel by channel in floats (a few cost less so than as arrays)
            mean, held = self._mean.tolist(), self._t_held.tolist()
            for j, x in enumerate(z.tolist()):
                if math.isfinite(x):
                    mean[j], held[j] = x, t_s
                elif t_s - held[j] > self.hold_s:
                    mean[j] = 0.0
            self._mean, self._t_held = np.array(mean), np.array(held)
            return Estimate(mean=self._mean.copy())
        zc = z[self._ch_idx]
        fin = np.isfinite(zc)
        self._mean[self._out_idx[fin]] = zc[fin]
        self._t_held[fin] = t_s
        self._mean[self._out_idx[~fin & (t_s - self._t_held > self.hold_s)]] = 0.0
        return Estimate(mean=self._mean.copy())

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """The per-sample path over ``len(t_s)`` samples: a forward fill of each measured channel."""
        self._require_started()
        Z = np.asarray(Z, dtype=float)
        t = np.asarray(t_s, dtype=float).reshape(-1)
        N = t.size
        if Z.shape != (N, self._p):
            raise EstimatorError(f"estimator {self.name!r}: update_many needs Z of shape ({N}, {self._p}), "
                                 f"got {Z.shape}")
        h, _ = _horizon_steps(self.name, horizons_s, self._ctx.dt_s)
        mean = np.broadcast_to(self._mean, (N, self._k)).copy()
        if N:
            zc = Z[:, self._ch_idx]
            fin = np.isfinite(zc)
            idx = np.where(fin, np.arange(N)[:, None], -1)
            np.maximum.accumulate(idx, axis=0, out=idx)
            filled = np.take_along_axis(np.where(fin, zc, 0.0), np.maximum(idx, 0), axis=0)
            held_t = np.where(idx >= 0, t[np.maximum(idx, 0)], self._t_held[None, :])
            vals = np.where(idx >= 0, filled, self._mean[self._out_idx][None, :])
            mean[:, self._out_idx] = np.where(~fin & (t[:, None] - held_t > self.hold_s), 0.0, vals)
            self._t_held = held_t[-1].copy()
            self._mean = mean[-1].copy()
        return BatchOutput(mean=mean, sigma=None, pred_mean=np.repeat(mean[:, None, :], h.size, axis=1),
                           pred_sigma=None)


class ZeroEstimator(_HeldReference):
    """The mean motion, 0, for every output at every horizon; takes no parameters."""

    name = "zero"

    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        info = self._setup(ctx, tuple(ctx.outputs))
        self._mean[:] = 0.0
        return info

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        self._require_started()
        _check_z(self.name, z, self._p, t_s)
        return Estimate(mean=self._mean.copy())

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """Zeros of the batch's shapes (the per-sample path's output)."""
        self._require_started()
        N = np.asarray(t_s).reshape(-1).size
        if np.shape(Z) != (N, self._p):
            raise EstimatorError(f"estimator {self.name!r}: update_many needs Z of shape ({N}, {self._p}), "
                                 f"got {np.shape(Z)}")
        h, _ = _horizon_steps(self.name, horizons_s, self._ctx.dt_s)
        return BatchOutput(mean=np.zeros((N, self._k)), sigma=None, pred_mean=np.zeros((N, h.size, self._k)),
                           pred_sigma=None)
