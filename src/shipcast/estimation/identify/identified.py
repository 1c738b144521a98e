"""``identified``: an estimator that needs no vessel model. It identifies one from the measured motions.

It buffers the samples of the fitting window [t₀, t₀ + ``fit_until``) (t₀ the first sample's time),
identifies a model from them and from then on filters and predicts with it.  Two structures:

* ``"arx"`` (the default): the joint ARX model of :func:`shipcast.estimation.identify.arx.identify_arx` (every
  channel's lags, exogenous ``inputs`` as regressors; ridge least squares, the lags and ridge by a held-out
  forecast score, every candidate from one factorisation), run by :class:`~.model_filter.ARXFilter` on the
  model's clock: a missing channel or a gap is missing data, and the forecast at τ is C Tᵐ x̂ (m = τ / Δ slots)
  with σ²(τ) = diag C (X − Tᵐ(X − P)Tᵐᵀ) Cᵀ;
* ``"modes"``: a reduced-order stochastic model (:func:`shipcast.estimation.identify.identify_modes`: modes
  driven by shaped noise, maximum likelihood, order by a held-out score or AIC), run by
  :class:`~.model_filter.ModelFilter`: the Kalman filter with the covariance propagated every step, the
  predictor e^{Aτ} x̂ with σ²(τ) = diag C (X − e^{Aτ}(X − P)e^{Aᵀτ}) Cᵀ (report eqs 76–80).

Online refits (structure ``"arx"``, on by default): after the first fit the model is refitted at every point of a
schedule fixed on the record's clock (t₀ the first sample), on every sample before that point (an expanding
window), from the normal equations accumulated as the samples arrive (:mod:`.online`: a refit costs the new
block's rows and the candidates' held-out forecasts of the last period, not the record's length); the candidates
(lags, λ) are weighted again at each refit by their held-out score on the period since the previous point, fitted
on the samples before it.  The schedule's points are t₀ + g_k with g₀ = :data:`REFIT_FIRST_S` (60 s) and
g_{k+1} = g_k + min(``refit_growth`` g_k, ``refit_every``): the window grows by a quarter (``refit_growth`` =
0.25) between refits while it is short, and once a quarter of it reaches ``refit_every`` (1800 s by default, so
from 7200 s on) the points are ``refit_every`` apart.  Why dense early: an expanding window's estimate improves as
the window grows by a fixed fraction, not by a fixed time, so the early refits are the ones that pay; and the
schedule depends on the clock only, not on ``fit_until``, so two runs that differ only in their first fit hold
the same model from the first point after both first fits (the normal equations at each point are the same
sums whichever run accumulated them), and a dense early schedule makes that stretch short.  ``refit_growth`` =
0 (or None) gives the uniform clock t₀ + k ``refit_every``, the schedule of the sliding window and the modal
structure.  With ``fit_window`` the refit uses the last ``fit_window`` seconds before the point instead (a
sliding window, fitted directly; the modal structure refits so, and only when given ``refit_every``).  After a
refit the filter is re-run over the last four lag spans before the point (the window when sliding) to restart
from the new model's state: one complete lag window makes it exact.

Causal: the estimate and forecast returned at time t use the samples up to t only; the first fit
happens at the first sample at or after t₀ + fit_until (the first forecast) and uses the samples before it — on
the expanding ARX window's growing schedule (``refit_growth`` > 0, the default), those before the schedule's last
point at or before t₀ + fit_until (at least 1 / (1 + ``refit_growth``) of the window: 80 %), so that every model
is the fit at a point whatever ``fit_until`` (the 500-s and 600-s fits of a record hold the same model from 600 s
on); a refit at the point s of the schedule happens at the first sample at or after s and uses the samples
before s.

Model swap (``swap_after``, s): a (re)fit is *requested* at sample k (the first at or after its time) and
uses the samples up to k.  With ``swap_after = 0`` (the default) it runs there and then, in the caller, and
the new model serves sample k on.  With ``swap_after > 0`` it runs in a worker thread (``fit_worker =
"thread"``) while the stream keeps serving from the current model (NaN before the first model), and the new
model takes effect at the first sample at or after t_k + swap_after: it is re-run through the samples
(k, k_swap] and serves k_swap on.  The swap sample is fixed by the time stamps, not by when the worker
finishes: if the fit is not done by then, that sample waits for it.  So a given input gives the same
output bits on any machine, fast or slow, threaded or inline (``fit_worker = "inline"`` runs the fit at
k in the caller and swaps at k_swap: the reference the thread is tested against).  A point of the schedule
passed while a fit is pending is skipped: the next refit is at the last point passed (the early steps of the
growing schedule can be shorter than ``swap_after``).

Irregular time stamps: the modal filter uses the exact discretisation Φ = e^{AΔt}, Qd (Van Loan) of each
step's Δt, cached by Δt rounded to 1 µs (a 1 µs change of Δt changes Φ by ~‖A‖·1e-6 ≲ 1e-6, below any
sensor's resolution); the ARX filter rounds each step to whole slots of its clock (a gap of m slots is m
steps without a sample).  The identified outputs are the measured channels themselves: ``estimates`` is
the outputs the context asks for that are also channels and not inputs (NaN for the others).

Batch path: ``update_many`` is the per-sample path, except that a run of samples the steady state serves (a
model in effect, no fit pending or due, every channel finite, one Δt) is served at once — a linear recurrence
(:func:`shipcast.linear.recurrence.linear_recurrence`) for the modal filter, the lag windows of the samples for the ARX
filter — and its estimates and forecasts matrix products of the states; equal to the per-sample path to
round-off (tests/test_estimation_identified.py, tests/test_estimation_identified_arx.py).
"""

from __future__ import annotations

import logging
import math
import threading
import time
import warnings
from dataclasses import replace
from typing import Any, Callable

import numpy as np

from ...units import parse_duration
from .arx import MAX_REGRESSORS, RIDGES, ARXModel, identify_arx
from .online import NormalEquations, refit_arx
from .model_filter import ARXFilter, ModelFilter
from .modes import IdentifiedModel, identify_modes
from ..protocol import BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast

LOG = logging.getLogger(__name__)

__all__ = ["IdentifiedEstimator", "ModelFilter", "holdout_identify", "holdout_score"]

#: the fewest samples a held-out order search fits on (below, the window is not split)
MIN_HOLDOUT_FIT = 100
_FIT_WORKERS = ("thread", "inline")
_REFIT_ORDERS = ("keep", "grow")
_STRUCTURES = ("arx", "modes")
#: the ARX structure's default longest refit step (s): half an hour, the time scale over which a sea state is taken
#: as stationary; a refit costs about one first fit (the held-out re-weighting, the factorisations and the
#: stationary covariance of the model's ~150 states on the buoy), which this step spreads over ~2300 samples at
#: 1.28 Hz once the window is long
ARX_REFIT_EVERY_S = 1800.0
#: the refit schedule's first point after t₀ (s): short, so that the points near any first fit are close together;
#: the points before the first fit are only where the normal equations are cut for the held-out scores
REFIT_FIRST_S = 60.0
#: the expanding ARX window's default growth between refits (fraction): a refit where the window has grown by a
#: quarter, until a quarter of it reaches ``refit_every``; ~5 refits per doubling of the window while it is short
ARX_REFIT_GROWTH = 0.25
_AUTO = "auto"


def _duration(value, name: str, *, allow_none: bool = False, allow_zero: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, str) and value.strip().lower() in ("none", "off", "") and allow_none:
        return None
    try:
        out = parse_duration(value, name=name)
    except ValueError as exc:
        raise EstimatorError(f"estimator 'identified': {exc}") from None
    if allow_zero and out == 0:
        return 0.0
    if not out > 0:
        raise EstimatorError(f"estimator 'identified': {name} must be {'>=' if allow_zero else '>'} 0 s, got {value!r}")
    return out


class RefitSchedule:
    """The refit points t₀ + g_k (module docstring): g₀ = min(``first_s``, ``every_s``), g_{k+1} = g_k +
    min(``growth`` g_k, ``every_s``); ``growth`` = 0 is the uniform clock g_k = (k + 1) ``every_s``.  All in s.

    The offsets before the steps reach ``every_s`` are listed once (a few tens at most: they grow geometrically);
    the later ones are ``every_s`` apart, so :meth:`index` and :meth:`offset` cost O(log k) for any k.
    """

    def __init__(self, *, every_s: float, growth: float, first_s: float = REFIT_FIRST_S):
        self.every_s, self.growth = float(every_s), float(growth)
        g = [self.every_s if self.growth == 0 else min(float(first_s), self.every_s)]
        while self.growth > 0 and self.growth * g[-1] < self.every_s:
            g.append(g[-1] * (1.0 + self.growth))
        self.head = np.array(g)
        self._tol = 1e-9 * self.every_s  # a time within round-off of a point is at it (as floor(x / R + 1e-9))

    def offset(self, k: int) -> float:
        """The k-th point's offset from t₀ (s); k = −1 is t₀ itself (before every point: no sample)."""
        if k < 0:
            return 0.0
        n = self.head.size
        return float(self.head[k]) if k < n else float(self.head[-1] + (k - n + 1) * self.every_s)

    def index(self, x_s: float) -> int:
        """The index of the last point at or before the offset ``x_s`` (s) from t₀; −1 where there is none."""
        x = x_s + self._tol
        if x < self.head[-1]:
            return int(np.searchsorted(self.head, x, side="right")) - 1
        return self.head.size - 1 + int(math.floor((x - self.head[-1]) / self.every_s))

    def first_at_or_after(self, x_s: float) -> int:
        """The index of the first point at or after the offset ``x_s`` (s) from t₀."""
        return self.index(x_s - 2.0 * self._tol) + 1


class _FitJob:
    """One (re)fit requested at ``t_request_s`` (s) and due to take effect at ``swap_at_s`` (s).

    ``work()`` runs in a daemon worker thread (``threaded``) or at once in the caller; :meth:`result`
    waits for it (the wait, s of wall clock, is kept in ``wait_s``; the work's own CPU time in ``cpu_s``)
    and re-raises its error.
    """

    def __init__(self, work: Callable[[], "ModelFilter"], *, t_request_s: float, swap_at_s: float, threaded: bool):
        self.t_request_s, self.swap_at_s = t_request_s, swap_at_s
        self._result: ModelFilter | None = None
        self._error: BaseException | None = None
        self.wait_s = 0.0
        self.cpu_s = 0.0
        self._thread = None
        if threaded:
            self._thread = threading.Thread(target=self._run, args=(work,), name="shipcast-identified-fit", daemon=True)
            self._thread.start()
        else:
            self._run(work)

    def _run(self, work) -> None:
        c0 = time.thread_time()
        try:
            self._result = work()
        except BaseException as exc:  # handed to the caller at the swap
            self._error = exc
        self.cpu_s = time.thread_time() - c0

    def result(self) -> "ModelFilter":
        if self._thread is not None:
            t0 = time.perf_counter()
            self._thread.join()
            self.wait_s = time.perf_counter() - t0
        if self._error is not None:
            raise self._error
        return self._result


class IdentifiedEstimator:
    """The ``identified`` estimator (see the module docstring).

    Parameters (``[estimator] params``; durations as seconds or strings such as ``"30min"``)
    ----------
    fit_until : duration after the first sample at which the first model comes into effect, s (default 1800 s):
        fitted on the samples before it, or (the growing schedule) before the schedule's last point at or before it.
    refit_every : the longest step of the refit schedule, s (default ``"auto"``: 1800 s for structure ``"arx"``,
        online on an expanding window; fit once and freeze for ``"modes"``; None or ``"off"``: freeze).
    refit_growth : the window's growth between refits while the steps are shorter than ``refit_every`` (fraction;
        default ``"auto"``: 0.25 for the expanding ARX window, 0 otherwise); the points t₀ + g_k, g₀ = 60 s,
        g_{k+1} = g_k + min(``refit_growth`` g_k, ``refit_every``) (module docstring); 0 or None: the uniform clock
        t₀ + k ``refit_every``.  A given ``model`` is refitted from the first point at or after ``refit_every``.
    fit_window : length of a sliding refit window, s (default: every past sample for ``"arx"``, ``fit_until``
        for ``"modes"``).
    structure : ``"arx"`` (the default: the joint ARX model of :func:`~shipcast.estimation.identify.arx.identify_arx`,
        least squares with a ridge, its lags by the held-out score) or ``"modes"`` (the continuous-time modal model
        of :func:`identify_modes`, maximum Whittle likelihood).  A given ``model`` sets it.
    inputs : the exogenous channels (structure ``"arx"``): regressors of the outputs' equations, forecast by their
        own AR inside the model and never estimated or forecast for the caller (NaN).
    max_lag : the longest lag searched (structure ``"arx"``; default 40 s); ``lags`` a fixed number of lags or ``"all"``
        (every lag to ``max_lag``; no search); ``ridge`` the λ searched (default 1e-5 … 1e-2),
        ``average`` (default true), ``se_rule`` (default 1), ``lag_decay``, ``cross``: passed to
        :func:`~shipcast.estimation.identify.arx.identify_arx`.
    max_modes : (structure ``"modes"``) the largest number of modes tried (default 6); ``n_noises``, ``criterion``
        (``"holdout"``, the default: the order by :func:`holdout_identify`'s held-out forecast score, which on
        measured records chose models that forecast better and moved less with the window than AIC's; or
        ``"bic"``, ``"aic"``),
        ``maxiter``, ``n_starts`` (starts per new mode, default 1): passed to :func:`identify_modes`.
    refit_order : ``"keep"`` (default: a refit keeps the current order) or ``"grow"`` (a refit also tries one
        mode more, kept where the criterion prefers it: a growing window, ``fit_window`` longer than the log,
        gathers the information for modes the first window could not afford).
    model : an :class:`IdentifiedModel` to use instead of fitting one (no buffering; ready at once).
    swap_after : delay from a fit's request to the sample at which its model takes effect (default 0:
        fitted inline, in effect at once; > 0: fitted in the background, see the module docstring).
    fit_worker : ``"thread"`` (default) or ``"inline"``: where a fit with ``swap_after > 0`` runs; the
        outputs are the same bits either way.
    """

    name = "identified"
    version = "6"  # 2: AIC counts the identifiable parameters; 3: the order by a held-out score; 4: the ARX structure;
    # 5: online ARX refits on an expanding window, on the clock's schedule; 6: the schedule dense early (refit_growth)

    def __init__(self, *, fit_until: Any = 1800.0, refit_every: Any = _AUTO, refit_growth: Any = _AUTO,
                 fit_window: Any = None,
                 max_modes: int | None = None, n_noises: int | None = None, criterion: str | None = None,
                 maxiter: int | None = None, n_starts: int | None = None, refit_order: str = "keep",
                 model: IdentifiedModel | ARXModel | None = None, swap_after: Any = 0.0, fit_worker: str = "thread",
                 structure: str = "arx", inputs: Any = (), max_lag: Any = 40.0, ridge: Any = RIDGES,
                 se_rule: float = 1.0, lags: int | None = None, lag_decay: float = 0.0, cross: float = 1.0,
                 average: bool = True):
        if model is not None:
            structure = "arx" if isinstance(model, ARXModel) else "modes"
        if structure not in _STRUCTURES:
            raise EstimatorError(f"estimator 'identified': structure must be 'arx' or 'modes', got {structure!r}")
        self.structure = structure
        modal = {k: v for k, v in (("max_modes", max_modes), ("n_noises", n_noises), ("criterion", criterion),
                                   ("maxiter", maxiter), ("n_starts", n_starts)) if v is not None}
        if modal and structure != "modes":
            raise EstimatorError(f"estimator 'identified': {', '.join(modal)} are for structure 'modes' (the modal "
                                 f"model), not {structure!r}; give structure='modes' with them")
        max_modes = 6 if max_modes is None else max_modes
        criterion = "holdout" if criterion is None else criterion
        maxiter = 400 if maxiter is None else maxiter
        n_starts = 1 if n_starts is None else n_starts
        if isinstance(inputs, str):
            inputs = [c.strip() for c in inputs.split(",") if c.strip()]
        self.inputs = tuple(inputs)
        if self.inputs and structure != "arx":
            raise EstimatorError(f"estimator 'identified': inputs {list(self.inputs)} need structure 'arx', "
                                 f"got {structure!r}")
        try:
            ridges = np.atleast_1d(np.asarray(ridge, dtype=float)) if np.ndim(ridge) <= 1 else np.array([np.nan])
        except (TypeError, ValueError):
            ridges = np.array([np.nan])
        if ridges.size == 0 or not np.all((ridges >= 0) & (ridges < 1)):
            raise EstimatorError(f"estimator 'identified': ridge must lie in [0, 1) (one or several), got {ridge!r}")
        if not (isinstance(se_rule, (int, float)) and 0 <= se_rule <= 5):
            raise EstimatorError(f"estimator 'identified': se_rule must lie in [0, 5] (standard errors), got {se_rule!r}")
        if lags is not None and lags != "all" and not (isinstance(lags, int) and lags >= 1):
            raise EstimatorError(f"estimator 'identified': lags must be a whole number >= 1 or 'all', got {lags!r}")
        self.arx_kwargs = {"max_lag_s": _duration(max_lag, "max_lag"), "ridge": tuple(ridges.tolist()),
                           "se_rule": float(se_rule), "order": lags, "lag_decay": float(lag_decay),
                           "cross": float(cross), "average": bool(average)}
        self.fit_until_s = _duration(fit_until, "fit_until")
        if isinstance(refit_every, str) and refit_every.strip().lower() == _AUTO:
            refit_every = ARX_REFIT_EVERY_S if structure == "arx" else None
        self.refit_every_s = _duration(refit_every, "refit_every", allow_none=True)
        self.fit_window_s = _duration(fit_window, "fit_window", allow_none=True)
        if self.fit_window_s is None and structure != "arx":
            self.fit_window_s = self.fit_until_s
        #: refits on every past sample from the accumulated normal equations (else on the sliding fit_window)
        self.expanding = self.fit_window_s is None
        if isinstance(refit_growth, str) and refit_growth.strip().lower() == _AUTO:
            refit_growth = ARX_REFIT_GROWTH if structure == "arx" and self.expanding else 0.0
        elif refit_growth is None or isinstance(refit_growth, str) and refit_growth.strip().lower() in ("none", "off"):
            refit_growth = 0.0
        if isinstance(refit_growth, bool) or not isinstance(refit_growth, (int, float)) or not 0 <= refit_growth <= 10:
            raise EstimatorError(f"estimator 'identified': refit_growth must be a fraction in [0, 10] (0: the uniform "
                                 f"clock), got {refit_growth!r}")
        self.refit_growth = float(refit_growth)
        self.schedule = None if self.refit_every_s is None else RefitSchedule(every_s=self.refit_every_s,
                                                                               growth=self.refit_growth)
        #: every model of the expanding ARX window on a growing schedule is the fit at a point of it, the first too
        self._first_on_schedule = (self.schedule is not None and self.refit_growth > 0 and structure == "arx"
                                   and self.expanding)
        if int(max_modes) < 1:
            raise EstimatorError(f"estimator 'identified': max_modes must be >= 1, got {max_modes!r}")
        if criterion not in ("bic", "aic", "holdout"):
            raise EstimatorError(f"estimator 'identified': criterion must be 'bic', 'aic' or 'holdout', got {criterion!r}")
        self.holdout = criterion == "holdout"
        self.swap_after_s = _duration(swap_after, "swap_after", allow_zero=True)
        if self.refit_every_s is not None and not self.swap_after_s < self.refit_every_s:
            raise EstimatorError(f"estimator 'identified': swap_after ({self.swap_after_s:g} s) must be shorter than "
                                 f"refit_every ({self.refit_every_s:g} s)")
        if fit_worker not in _FIT_WORKERS:
            raise EstimatorError(f"estimator 'identified': fit_worker must be 'thread' or 'inline', got {fit_worker!r}")
        self.fit_worker = fit_worker
        if refit_order not in _REFIT_ORDERS:
            raise EstimatorError(f"estimator 'identified': refit_order must be 'keep' or 'grow', got {refit_order!r}")
        self.refit_order = refit_order
        if int(n_starts) < 1:
            raise EstimatorError(f"estimator 'identified': n_starts must be >= 1, got {n_starts!r}")
        self.fit_kwargs = {"max_modes": int(max_modes), "n_noises": None if n_noises is None else int(n_noises),
                           "criterion": "aic" if criterion == "holdout" else criterion, "maxiter": int(maxiter),
                           "n_starts": int(n_starts)}
        self._given_model = model
        self.filter: ModelFilter | None = None
        self._pred_cache: tuple | None = None
        self._sigma_cache: tuple | None = None
        self._est_cache: list | None = None

    # ------------------------------------------------------------------ protocol
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        self.ctx = ctx
        self.channels = tuple(ctx.channels)
        p = len(self.channels)
        self.outputs = tuple(ctx.outputs)
        self.est_rows = np.array([self.channels.index(o) if o in self.channels else -1 for o in self.outputs])
        unknown = [c for c in self.inputs if c not in self.channels]
        if unknown:
            raise EstimatorError(f"estimator 'identified': params.inputs {unknown} are not channels of the run "
                                 f"({list(self.channels)})")
        self.estimated = (self.est_rows >= 0) & np.array([o not in self.inputs for o in self.outputs])
        self._all_est = bool(self.estimated.all())  # every output estimated: the per-sample path needs no mask
        self._n_est = int(self.estimated.sum())
        if not self.estimated.any():
            raise EstimatorError(f"estimator 'identified': none of the outputs {list(self.outputs)} is a measured "
                                 f"channel ({list(self.channels)}) other than an input {list(self.inputs)}; it "
                                 f"identifies and predicts measured channels")
        cap = max(1024, int(math.ceil((self.fit_window_s or self.fit_until_s) / max(ctx.dt_s, 1e-3))) + 16)
        self._bt = np.empty(cap)
        self._bz = np.empty((cap, p))
        self._bn = 0
        self.t_first: float | None = None
        self.t_prev: float | None = None
        self.t_fit: float | None = None
        self._next_refit_s: float | None = None  # the next point of the refit schedule (s), None: none
        self._normal: NormalEquations | None = None  # the accumulated normal equations (expanding ARX refits)
        self._keep_from_s = -math.inf  # the expanding refits need no sample before this time again
        self.fits: list[dict] = []
        self.filter = None
        self._job: _FitJob | None = None
        if self._given_model is not None:
            if self._given_model.channels != self.channels:
                raise EstimatorError(f"estimator 'identified': the given model's channels {self._given_model.channels} "
                                     f"are not the run's {self.channels}")
            self.filter = self._filter_of(self._given_model)
        ready = 0.0 if self._given_model is not None else self.fit_until_s
        return EstimatorInfo(name=self.name, version=self.version,
                             estimates=tuple(o for o, e in zip(self.outputs, self.estimated) if e), has_sigma=True,
                             ready_after_s=ready + (self.swap_after_s if self._given_model is None else 0.0),
                             notes={"fit_until_s": self.fit_until_s, "refit_every_s": self.refit_every_s,
                                    "refit_growth": self.refit_growth,
                                    "swap_after_s": self.swap_after_s, "structure": self.structure,
                                    "fit_window_s": self.fit_window_s,
                                    "inputs": list(self.inputs)})

    @staticmethod
    def _filter_of(model: IdentifiedModel | ARXModel) -> ModelFilter:
        return ARXFilter(model) if isinstance(model, ARXModel) else ModelFilter(model)

    @property
    def measurement_noise_variance(self) -> dict[str, float] | None:
        """{channel: R} the identified per-sample sensor-noise variance (SI²), None before the fit."""
        m = self.model
        return None if m is None else dict(zip(m.channels, m.R.tolist()))

    @property
    def model(self) -> IdentifiedModel | ARXModel | None:
        return None if self.filter is None else self.filter.model

    def _append(self, t_s: float, z: np.ndarray) -> None:
        if self._bn == self._bt.size:
            keep_from = 0
            if self.filter is not None and self.refit_every_s is not None:
                # only the last fit_window, or what the expanding refits have not accumulated (and the samples
                # a pending fit will be re-run through) is ever needed again: drop the rest before growing
                t_keep = self._keep_from_s if self.expanding else t_s - self.fit_window_s
                if self._job is not None:
                    t_keep = min(t_keep, self._job.t_request_s)
                keep_from = int(np.searchsorted(self._bt[:self._bn], t_keep))
            n_keep = self._bn - keep_from
            if n_keep + 1 > self._bt.size // 2:
                bt, bz = np.empty(2 * self._bt.size), np.empty((2 * self._bt.size, self._bz.shape[1]))
            else:
                bt, bz = self._bt, self._bz
            bt[:n_keep] = self._bt[keep_from:self._bn]
            bz[:n_keep] = self._bz[keep_from:self._bn]
            self._bt, self._bz, self._bn = bt, bz, n_keep
        self._bt[self._bn] = t_s
        self._bz[self._bn] = z
        self._bn += 1

    def _restart_span_s(self) -> float:
        """How far before a point (s) an expanding refit reads samples: the filter's restart over four lag spans and
        the P slots before the scored block (P Δ ≤ max_lag + Δ / 2 on the model's clock Δ)."""
        dt = self.ctx.dt_s if self._normal is None else self._normal.dt_s
        return 4.0 * (self.arx_kwargs["max_lag_s"] + 2.0 * dt)

    def _request_fit(self, t_s: float, *, first: bool, point_s: float | None = None,
                     prev_s: float | None = None) -> None:
        """Start the (re)fit at the sample ``t_s`` on the samples before the schedule's ``point_s`` (the first fit:
        before t₀ + fit_until; ``prev_s`` the point before it) (copied: the worker shares with the stream only the
        accumulated normal equations, which the fits alone touch, one at a time)."""
        bt, bz = self._bt[:self._bn], self._bz[:self._bn]
        if first:
            sel = bt < (self.t_first + self.fit_until_s if point_s is None else point_s)
            run_sel = np.ones(bt.size, dtype=bool)
        elif self.expanding:
            sel = bt < point_s
            # the period scored since the previous point, the P slots before it and the restart's four lag spans
            run_sel = bt >= min(prev_s, point_s - self._restart_span_s())
        else:
            sel = (bt >= point_s - self.fit_window_s) & (bt < point_s)
            run_sel = bt >= point_s - self.fit_window_s
        fit_t, fit_z, run_t, run_z = bt[sel].copy(), bz[sel].copy(), bt[run_sel].copy(), bz[run_sel].copy()
        start = None if first else self.filter.model
        channels, kwargs, holdout = self.channels, dict(self.fit_kwargs), self.holdout
        if not first:
            kwargs["grow"] = self.refit_order == "grow"
        arx_kwargs = dict(self.arx_kwargs, inputs=self.inputs)
        if self.structure == "arx" and start is not None and self.refit_order == "keep" and not self.expanding:
            arx_kwargs["order"] = start.order
        online = self.structure == "arx" and self.expanding and point_s is not None

        def work() -> ModelFilter:
            try:
                if online:
                    model = self._online_refit(fit_t, fit_z, point_s, prev_s)
                    if model is not None:  # restart over the last four lag spans (exact after one complete)
                        keep = run_t >= point_s - 4.0 * model.order * model.dt_s
                        run_t_, run_z_ = run_t[keep], run_z[keep]
                    elif self._keep_from_s > -math.inf:  # the period scored nothing (all gaps): the model stays
                        model, run_t_, run_z_ = start, run_t, run_z
                    else:  # too early to score the candidates online: fitted directly on every past sample
                        model = identify_arx(fit_t, fit_z, channels=channels, **arx_kwargs)
                        later = run_t >= point_s
                        run_t_, run_z_ = np.concatenate([fit_t, run_t[later]]), np.concatenate([fit_z, run_z[later]])
                else:
                    run_t_, run_z_ = run_t, run_z
                    if self.structure == "arx":
                        model = identify_arx(fit_t, fit_z, channels=channels, **arx_kwargs)
                    elif start is None and holdout:
                        model = holdout_identify(fit_t, fit_z, channels=channels, **kwargs)
                    else:
                        model = identify_modes(fit_t, fit_z, channels=channels, start=start, **kwargs)
            except ValueError as exc:
                raise EstimatorError(f"estimator 'identified' at t = {t_s:.6g} s: {exc}") from None
            f = self._filter_of(model)
            f.run(run_t_, run_z_)  # restart from the new model over past samples only, ending at t_s
            return f

        threaded = self.swap_after_s > 0 and self.fit_worker == "thread"
        self._job = _FitJob(work, t_request_s=t_s, swap_at_s=t_s + self.swap_after_s, threaded=threaded)
        self._job.point_s = self.t_first + self.fit_until_s if point_s is None else point_s
        self.t_fit = t_s

    def _online_refit(self, t_s: np.ndarray, z: np.ndarray, point_s: float, prev_s: float) -> ARXModel | None:
        """The expanding refit at the schedule's ``point_s`` from the accumulated normal equations
        (:func:`~.online.refit_arx`), on the samples ``z`` (n, p) at ``t_s`` (n,) s before it, the candidates fitted
        on the sums to the previous point ``prev_s`` (s) and scored on the period between; None where that period
        cannot score the candidates yet (the caller fits directly).

        The sums to ``prev_s`` are those a snapshot at every point would hold: each sum is over the samples before
        its point, whenever (and in whichever blocks) they were added, so two runs with different first fits refit
        at a common point from the same sums (to round-off: their reference scales differ)."""
        k = self.arx_kwargs
        if self._normal is None:  # on the clock of the samples so far (their median step, as lag_grid) and their scale
            dt = float(np.median(np.diff(t_s))) if t_s.size > 1 else float(self.ctx.dt_s)
            lags = max(1, min(int(round(k["max_lag_s"] / dt)), MAX_REGRESSORS // len(self.channels)))
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # an all-missing channel: scale 1 (identify_arx names it)
                c, sd = np.nanmean(z, axis=0), np.nanstd(z, axis=0)
            ok = np.isfinite(sd) & (sd > 0)
            self._normal = NormalEquations(channels=self.channels, inputs=self.inputs, t0_s=self.t_first, dt_s=dt,
                                           lags=lags, ref_mean=np.where(ok, c, 0.0), ref_scale=np.where(ok, sd, 1.0))
        ne = self._normal
        ne.add(t_s, z, until_s=prev_s)  # catches up where the accumulation starts late (a first refit)
        before = ne.copy()
        ne.add(t_s, z, until_s=point_s)
        model = refit_arx(ne, before, t_s, z, ridge=k["ridge"], average=k["average"], se_rule=k["se_rule"],
                          lag_decay=k["lag_decay"], cross=k["cross"])
        if model is not None:  # the next refit needs its period's samples, their lags and the restart's run
            self._keep_from_s = point_s - self._restart_span_s()
        return model

    def _swap(self, t_s: float) -> None:
        """Put the pending fit's model in, re-run through the samples after its request up to ``t_s``."""
        job, self._job = self._job, None
        f = job.result()
        bt, bz = self._bt[:self._bn], self._bz[:self._bn]
        k0 = int(np.searchsorted(bt, job.t_request_s, side="right"))
        prev = job.t_request_s
        for k in range(k0, self._bn):
            f.step(float(bt[k] - prev), bz[k])
            prev = float(bt[k])
        self.filter = f
        model = f.model
        fit = {"t_s": job.t_request_s, "point_s": job.point_s, "swap_t_s": t_s, "n_modes": model.n_modes, "structure": self.structure,
               "swap_wait_s": job.wait_s, "fit_cpu_s": job.cpu_s}
        if isinstance(model, ARXModel):
            fit |= {"lags": model.order, "ridge": model.ridge}
        else:
            fit |= {"loglik": model.loglik, "bic": model.bic, "omega_rad_s": model.omega_rad_s.tolist(),
                    "zeta": model.zeta.tolist()}
        self.fits.append(fit)
        LOG.info("identified (%s): order %d fitted on the samples to t = %.6g s, in effect from t = %.6g s "
                 "(the swap waited %.3g s)", self.structure, model.n_modes, job.t_request_s, t_s, job.wait_s)
        if self.refit_every_s is None:
            self._bn = 0  # the buffer is never needed again

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        t_s = float(t_s)
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (len(self.channels),):
            raise EstimatorError(f"estimator 'identified': z must have shape ({len(self.channels)},), got {z.shape}")
        if self.t_prev is not None and not t_s > self.t_prev:
            raise EstimatorError(f"estimator 'identified': t = {t_s!r} s is not after the previous sample "
                                 f"({self.t_prev!r} s)")
        if self.t_first is None:
            self.t_first = t_s
            if self.filter is not None:
                self.t_fit = t_s  # a given model counts as fitted at the first sample (refits run from there)
                if self.schedule is not None:  # from the first point at or after refit_every
                    self._next_refit_s = t_s + self.schedule.offset(self.schedule.first_at_or_after(self.refit_every_s))
        nis = float("nan")
        if self.filter is None or self.refit_every_s is not None or self._job is not None:
            self._append(t_s, z)
        if self._job is None:
            if self.filter is None and self.t_fit is None and t_s >= self.t_first + self.fit_until_s:
                point = prev = None
                if self._first_on_schedule:  # the fit at the schedule's last point at or before t0 + fit_until
                    k = self.schedule.index(self.fit_until_s)
                    if k >= 0:
                        point, prev = self.t_first + self.schedule.offset(k), self.t_first + self.schedule.offset(k - 1)
                self._request_fit(t_s, first=True, point_s=point, prev_s=prev)
                if self.schedule is not None:  # the clock's first point after the first fit's
                    self._next_refit_s = self.t_first + self.schedule.offset(self.schedule.index(self.fit_until_s) + 1)
            elif self.filter is not None and self._next_refit_s is not None and t_s >= self._next_refit_s:
                k = self.schedule.index(t_s - self.t_first)  # the last point at or before t_s
                point, prev = self.t_first + self.schedule.offset(k), self.t_first + self.schedule.offset(k - 1)
                self._next_refit_s = self.t_first + self.schedule.offset(k + 1)
                self._request_fit(t_s, first=False, point_s=point, prev_s=prev)
        if self._job is not None and t_s >= self._job.swap_at_s:
            self._swap(t_s)  # the new model has been run through this sample
        elif self.filter is not None:
            nis = self.filter.step(0.0 if self.t_prev is None else t_s - self.t_prev, z)
        self.t_prev = t_s
        return self._estimate_now(nis)

    def _estimate_now(self, nis: float | None) -> Estimate:
        """The estimate (k,) and σ at the filter's current state."""
        k = len(self.outputs)
        if self.filter is None:
            return Estimate(mean=np.full(k, np.nan), sigma=np.full(k, np.nan), extras={"nis": nis})
        f = self.filter
        ec = self._est_cache
        if ec is None or ec[0] is not f:  # the rows of C for the estimated outputs, once per filter
            rows = self.est_rows[self.estimated]
            ec = self._est_cache = [f, f.C[rows], f.mu[rows], -1, None]
        _, Ce, mu_e = ec[:3]
        if ec[3] != f.P_version:  # σ depends on P only: unchanged in the steady state
            ec[3], ec[4] = f.P_version, np.sqrt(np.maximum(np.sum((Ce @ f.P) * Ce, axis=1), 0.0))
        if self._all_est:  # (a stream's cost is its count of numpy calls)
            return Estimate(mean=Ce @ f.x + mu_e, sigma=ec[4].copy(), extras={"nis": nis})
        mean = np.full(k, np.nan)
        sigma = np.full(k, np.nan)
        mean[self.estimated] = Ce @ f.x + mu_e
        sigma[self.estimated] = ec[4]
        return Estimate(mean=mean, sigma=sigma, extras={"nis": nis})

    def _steady_span(self, t: np.ndarray, Z: np.ndarray, i: int) -> int:
        """The end j of the samples i … j − 1 that :meth:`update` would serve by the steady state alone: a model in
        effect, no fit pending or due, every channel finite, each step of the frozen gain's Δt."""
        f = self.filter
        if f is None or self._job is not None or f.steady_key is None or self.t_prev is None or i >= t.size:
            return i
        prev = np.concatenate([[self.t_prev], t[i:-1]])
        ok = (np.rint((t[i:] - prev) * 1e6) == f.steady_key) & np.isfinite(Z[i:]).all(axis=1)
        if self._next_refit_s is not None:
            ok &= t[i:] < self._next_refit_s
        bad = np.flatnonzero(~ok)
        return int(t.size if bad.size == 0 else i + bad[0])

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` updates each followed by ``predict(horizons_s)``: the per-sample path, except that a run of
        samples the steady state serves (:meth:`_steady_span`) is one linear recurrence
        (:meth:`ModelFilter.steady_run`), its estimates and forecasts matrix products of its states, and their σ
        the steady state's (constant, as P)."""
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        h = np.asarray(horizons_s, dtype=float).reshape(-1)
        N, H, k = t.size, h.size, len(self.outputs)
        if Z.shape != (N, len(self.channels)):
            raise EstimatorError(f"estimator 'identified': update_many needs Z of shape ({N}, {len(self.channels)}), "
                                 f"got {Z.shape}")
        if N and self.t_prev is not None and not t[0] > self.t_prev or np.any(np.diff(t) <= 0):
            bad = int(np.flatnonzero(np.diff(np.concatenate([[-np.inf if self.t_prev is None else self.t_prev], t]))
                                     <= 0)[0])
            raise EstimatorError(f"estimator 'identified': t = {t[bad]!r} s is not after the previous sample")
        mean, sigma = np.full((N, k), np.nan), np.full((N, k), np.nan)
        pm, ps = np.full((N, H, k), np.nan), np.full((N, H, k), np.nan)
        nis = np.full(N, np.nan)
        i = 0
        while i < N:
            j = self._steady_span(t, Z, i)
            if j - i < 2:  # the per-sample path (a run of one is not worth the recurrence's set-up)
                j = max(j, i + 1)
                for q in range(i, j):
                    e, fc = self.update(float(t[q]), Z[q]), self.predict(h)
                    mean[q], sigma[q], nis[q] = e.mean, e.sigma, e.extras["nis"]
                    pm[q], ps[q] = fc.mean, fc.sigma
                i = j
                continue
            if self.refit_every_s is not None:
                for q in range(i, j):
                    self._append(float(t[q]), Z[q])
            X, nis[i:j] = self.filter.steady_run(Z[i:j])
            self.t_prev = float(t[j - 1])
            e, fc = self._estimate_now(float("nan")), self.predict(h)  # at x_{j−1}: fills the caches, σ is the run's
            _, Ce, mu_e = self._est_cache[:3]
            mean[i:j, self.estimated] = X @ Ce.T + mu_e
            sigma[i:j] = e.sigma
            CPhi, _, mu = self._pred_cache[2:]
            pm[i:j][:, :, self.estimated] = (X @ CPhi.T + mu).reshape(j - i, H, -1)
            ps[i:j] = fc.sigma
            i = j
        return BatchOutput(mean=mean, sigma=sigma, pred_mean=pm, pred_sigma=ps, extras={"nis": nis})

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        horizons_s = np.asarray(horizons_s, dtype=float).reshape(-1)
        H, k = horizons_s.size, len(self.outputs)
        if self.filter is None:
            return Forecast(mean=np.full((H, k), np.nan), sigma=np.full((H, k), np.nan))
        f = self.filter
        hb = horizons_s.tobytes()
        pc = self._pred_cache
        if pc is None or pc[0] is not f or pc[1] != hb:  # the filter itself, not its id (ids are reused)
            rows = self.est_rows[self.estimated]
            Ce = f.C[rows]
            CPhi = f.output_transitions(rows, horizons_s).reshape(-1, f.n)  # (H k, n)
            # the prior part of σ²: C X Cᵀ − C Φ X Φᵀ Cᵀ (diag), once per filter and horizon set
            base = np.tile(np.einsum("kn,nm,km->k", Ce, f.X, Ce), H) - np.sum((CPhi @ f.X) * CPhi, axis=1)
            pc = self._pred_cache = (f, hb, CPhi, base, np.tile(f.mu[rows], H))  # one filter, one horizon set
            self._sigma_cache = None
        CPhi, base, mu = pc[2:]
        ke = self._n_est
        pm = (CPhi @ f.x + mu).reshape(H, ke)
        if self._sigma_cache is None or self._sigma_cache[0] != f.P_version:
            nz = np.flatnonzero(np.any(f.P != 0.0, axis=0))  # P's support (the ARX filter's unknown lags only)
            Cn = CPhi[:, nz]
            var = base + np.sum((Cn @ f.P[np.ix_(nz, nz)]) * Cn, axis=1)
            self._sigma_cache = (f.P_version, np.sqrt(np.maximum(var, 0.0)).reshape(H, ke))
        if self._all_est:  # σ depends on P only: unchanged in the steady state
            return Forecast(mean=pm, sigma=self._sigma_cache[1].copy())
        mean = np.full((H, k), np.nan)
        sigma = np.full((H, k), np.nan)
        mean[:, self.estimated] = pm
        sigma[:, self.estimated] = self._sigma_cache[1]
        return Forecast(mean=mean, sigma=sigma)


def holdout_score(model: IdentifiedModel, t_s: np.ndarray, z: np.ndarray, *, score_from_s: float,
                  horizons_s=(2.0, 5.0, 10.0)) -> float:
    """The held-out forecast score of ``model`` on samples ``z`` (N, p) at ``t_s`` (N,) s: the model's
    filter runs over every sample (causal: the forecast issued at t_k uses the samples up to t_k), and the
    forecasts issued at t_k ≥ ``score_from_s`` are compared with the sample at t_k + h (where one lies within
    1 % of a median step of it); the score is Σ over horizons and channels of MSE / the held-out variance."""
    f = ModelFilter(model)
    h = np.asarray(horizons_s, dtype=float)
    T = f.transitions(h)  # (H, n, n)
    dt = float(np.median(np.diff(t_s)))
    lag = np.rint(h / dt).astype(np.int64)
    sse = np.zeros((h.size, z.shape[1]))
    cnt = np.zeros((h.size, z.shape[1]))
    prev = None
    for k in range(t_s.size):
        f.step(0.0 if prev is None else float(t_s[k] - prev), z[k])
        prev = float(t_s[k])
        if t_s[k] < score_from_s:
            continue
        pred = f.mu + (T @ f.x) @ f.C.T  # (H, p)
        for i, (m, hs) in enumerate(zip(lag, h)):
            j = k + m
            if j < t_s.size and abs(t_s[j] - t_s[k] - hs) <= 0.01 * dt:
                e = z[j] - pred[i]
                ok = np.isfinite(e)
                sse[i, ok] += e[ok] ** 2
                cnt[i, ok] += 1
    held = z[t_s >= score_from_s]
    var = np.nanvar(held, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(np.nansum(sse / np.maximum(cnt, 1) / var))


def holdout_identify(t_s: np.ndarray, z: np.ndarray, *, channels, horizons_s=(2.0, 5.0, 10.0),
                     holdout_frac: float = 0.3, tolerance: float = 0.005, **fit_kwargs) -> IdentifiedModel:
    """:func:`identify_modes` with the order chosen by a causal held-out forecast score (rolling origin
    inside the window): every order is fitted on the first 1 − ``holdout_frac`` of the window's time
    (its own criterion only stops the search two orders past its best), scored by :func:`holdout_score`
    on the rest, and the lowest order within ``tolerance`` (relative) of the best score is refitted on
    the whole window, warm-started from its held-out fit.  The scores are in ``notes["holdout_scores"]``.
    A window whose fitting part would hold fewer than :data:`MIN_HOLDOUT_FIT` samples is not split."""
    t_s = np.asarray(t_s, dtype=float)
    z = np.asarray(z, dtype=float)
    cut = t_s[0] + (1.0 - holdout_frac) * (t_s[-1] - t_s[0])
    train = t_s < cut
    if train.sum() < MIN_HOLDOUT_FIT:  # too short to split: the criterion on the whole window
        return identify_modes(t_s, z, channels=channels, **fit_kwargs)
    models: dict[int, IdentifiedModel] = {}
    identify_modes(t_s[train], z[train], channels=channels, all_orders=models, **fit_kwargs)
    scores = {m: holdout_score(mod, t_s, z, score_from_s=cut, horizons_s=horizons_s) for m, mod in models.items()}
    best = min(scores.values())
    m = min(k for k, v in scores.items() if v <= best * (1.0 + tolerance))
    LOG.info("identified: held-out scores by order %s: %d mode(s)", scores, m)
    final = identify_modes(t_s, z, channels=channels, start=models[m], **fit_kwargs)
    return replace(final, notes={**final.notes, "holdout_scores": scores, "order": "held-out forecast score",
                                 "holdout_frac": holdout_frac})
