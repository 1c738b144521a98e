"""Several estimators replayed on one log, with paired differences: ``shipcast compare --log`` and the
baseline rows of ``shipcast replay``.

Every estimator is replayed (:func:`~shipcast.testbench.replay.log_replay.replay_log`) on the same log, on
the same clock and from the same first scored issue time, so that their forecast errors pair sample by
sample (:meth:`ReplayResult.prediction_errors`): the common noise of the log cancels in a difference, and its
standard error comes from the autocovariance of the paired series, by the same code as on scenarios
(:func:`shipcast.testbench.campaign.compare.paired_differences`).  ``diff`` is A's normalised error minus
B's; "A beats B" is diff < −2 se.

Memory: of each replay only its scores, its error curve and its errors at the scored horizons
((N, H, k)) are kept (``replay_log(series=False)``), except for the estimators named in ``keep``, whose
whole :class:`ReplayResult` is returned (the replay command writes its own estimator's series).
"""

from __future__ import annotations

import collections.abc
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...estimation import registry
from ...estimation.protocol import EstimatorContext
from ..campaign.compare import EstimatorRow, coverages, paired_differences
from .log_replay import MotionRecord, ReplayResult, check_scored_window, log_context, replay_log

__all__ = ["LogComparison", "compare_log", "not_better_than", "FitPlan", "plan_fit", "FIT_FRACTION", "FIT_ATTRIBUTES"]


@dataclass(frozen=True)
class LogComparison:
    """The estimators replayed on one log: ``rows`` {name: :class:`EstimatorRow`} (prediction: normalised error
    per horizon (s) and channel), ``paired[A][B]["prediction"][h][channel]`` the
    :class:`~shipcast.testbench.scoring.statistics.PairedDifference`, ``curves`` {name: (tau (G,) s, curve
    (G, k))}, ``window`` {start_s, n_samples}, ``results`` the full replays of the names kept."""

    log_name: str
    channels: tuple[str, ...]
    rows: dict[str, EstimatorRow]
    paired: dict[str, dict[str, dict]]
    curves: dict[str, tuple[np.ndarray, np.ndarray]]
    window: dict[str, float]
    results: dict[str, ReplayResult] = field(default_factory=dict, repr=False)
    target: str = "the log's own future"

    @property
    def name(self) -> str:
        return self.log_name

    @property
    def description(self) -> str:
        return f"the log {self.log_name}, each forecast scored against {self.target}"

    @property
    def basis(self) -> str:
        """What the rows share, in one sentence (the table's caption)."""
        return "one log shared by all estimators, on one clock, paired sample by sample."


class _Errors(collections.abc.Mapping):
    """{channel: (N,) SI} a replay's forecast errors at one horizon, as :meth:`ReplayResult.prediction_errors`
    gives them.  A replay that kept its series has its forecasts, and each channel's errors are formed when read
    (no second array of the log's length); of one that kept its errors alone only those are held (not its log
    on the clock)."""

    def __init__(self, res: ReplayResult, horizon_s: float):
        self._channels = res.channels
        if res.errors is not None:
            self._res, self._kept = None, res.prediction_errors(horizon_s)  # a view of its errors
        else:
            self._res, self._kept = res, None
        self._h = horizon_s

    def __getitem__(self, channel: str) -> np.ndarray:
        j = self._channels.index(channel) if channel in self._channels else None
        if j is None:
            raise KeyError(channel)
        return self._kept[:, j] if self._res is None else self._res.prediction_errors(self._h, channel)

    def __iter__(self):
        return iter(self._channels)

    def __len__(self) -> int:
        return len(self._channels)


def _row(name: str, res: ReplayResult) -> EstimatorRow:
    pred = {float(h): {c: v.normalised_error for c, v in per.items()} for h, per in res.scores.prediction.items()}
    est = {c: v.rms_error for c, v in res.scores.estimation.items()}
    hz = {c: res.scores.horizon[c].empirical if c in res.scores.horizon else math.nan for c in res.channels}
    # the band widened by the target's sensor noise R, as the replay's own coverage95
    cover = coverages({h: {c: res.prediction_errors(h)[:, j] for j, c in enumerate(res.channels)} for h in pred},
                      {h: {c: res.prediction_sigma(h)[:, j] for j, c in enumerate(res.channels)} for h in pred},
                      noise_var=res.scores.extra.get("sensor_noise_variance"))
    # no NEES on a log (no true state); the estimator's NIS stays in its own replay's scores
    return EstimatorRow(name=name, estimation=est, prediction=pred, horizon_s=hz, nees=None,
                        cost_us_per_sample=res.cost_us_per_sample, knows=(), coverage=cover)


def compare_log(log: MotionRecord, estimators: Sequence[str], *, horizons_s, score_from_s: float,
                rng_seed: int = 0, params: Mapping[str, Mapping[str, Any]] | None = None,
                kinds: Mapping[str, str] | None = None, ctx: EstimatorContext | None = None,
                truth_columns: bool = False, keep: Sequence[str] = (),
                progress: Callable[[str, int, int], None] | None = None,
                bad_samples: str = "dropout") -> LogComparison:
    """Replay every estimator of ``estimators`` on ``log`` from ``score_from_s`` (s, log time) at
    ``horizons_s`` (s) and pair them (module doc).

    ``params`` {row name: estimator params}, ``kinds`` {row name: estimator kind} for a row that is one kind
    with other params (its kind is its name otherwise); each replay gets ``np.random.default_rng(rng_seed)``;
    ``ctx`` (default :func:`log_context`); ``keep``: the rows whose whole :class:`ReplayResult` is returned; ``bad_samples``: the driver's screen
    (``"dropout"`` | ``"refuse"``)."""
    params, kinds = dict(params or {}), dict(kinds or {})
    H = np.atleast_1d(np.asarray(horizons_s, float))
    check_scored_window(log, horizons_s=H, score_from_s=score_from_s)  # before the first replay
    ctx = ctx or log_context(log)
    rows, curves, results = {}, {}, {}
    pred_err: dict[str, dict[float, dict[str, np.ndarray]]] = {}
    est_err: dict[str, dict[str, np.ndarray]] = {}
    normaliser = None
    window = {}
    for name in estimators:
        est = registry.load(kinds.get(name, name), params.get(name, {}))
        stage = f"replay {name}"
        res = replay_log(log, est, horizons_s=H, score_from_s=score_from_s, ctx=ctx, truth_columns=truth_columns,
                         rng=np.random.default_rng(rng_seed), series=name in keep or truth_columns,
                         bad_samples=bad_samples,
                         progress=None if progress is None else (lambda s, d, n, _st=stage: progress(_st, d, n)))
        rows[name] = _row(name, res)
        curves[name] = (res.curve_tau, res.curve)
        pred_err[name] = {float(h): _Errors(res, float(h)) for h in H}
        if truth_columns:
            valid = np.arange(res.t.size) >= res.score_from_index
            est_err[name] = {c: np.where(valid, res.est[:, j] - res.target[:, j], np.nan)
                             for j, c in enumerate(res.channels)}
        if normaliser is None:
            normaliser = dict(zip(res.channels, res.normaliser().tolist()))
            window = {"start_s": float(score_from_s), "n_samples": int(res.t.size - res.score_from_index)}
        if name in keep:
            results[name] = res
        del res
    paired = paired_differences(pred_err, normaliser=normaliser, est_errors=est_err or None)
    return LogComparison(log_name=str(log.meta.get("file", "log")), channels=tuple(ctx.channels), rows=rows,
                         paired=paired, curves=curves, window=window, results=results,
                         target="its truth columns" if truth_columns else "the log's own future")


def not_better_than(comp: LogComparison, name: str, ref: str, *, k: float = 2.0) -> dict[float, list[str]]:
    """{horizon s: [channels]} where ``name`` is not significantly better than ``ref``: the paired difference
    of normalised errors (``name`` − ``ref``) is not below −``k`` SE, or could not be formed."""
    out: dict[float, list[str]] = {}
    pe = comp.paired.get(name, {}).get(ref, {}).get("prediction", {})
    for h, per in comp.rows[name].prediction.items():
        bad = [c for c in per if c not in pe.get(h, {}) or not pe[h][c].a_beats_b(k)]
        if bad:
            out[h] = bad
    return out


#: the share of a log fitted on when the log is shorter than an estimator's default fit window
FIT_FRACTION = 0.6
#: (attribute, parameter) by which an estimator states the fit window it waits for before it forecasts (s):
#: ``identified``'s ``fit_until``, the AR's sliding ``window_s``
FIT_ATTRIBUTES = (("fit_until_s", "fit_until"), ("window_s", "window_s"))


@dataclass(frozen=True)
class FitPlan:
    """Where scoring starts on a log, and each row's params with the fit window it gets: ``params`` {row name:
    params}, ``score_from_s`` (s, log time: the first sample plus the longest fit window), ``note``: one line
    saying that a default window was shortened to :data:`FIT_FRACTION` of the log, or ``""``."""

    params: dict[str, dict]
    score_from_s: float
    note: str = ""


def plan_fit(log: MotionRecord, estimators: Sequence[str], *, params: Mapping[str, Mapping[str, Any]] | None = None,
             kinds: Mapping[str, str] | None = None, score_from_s: float | None = None) -> FitPlan:
    """The fit windows and the first scored time of ``estimators`` replayed on ``log``.

    An estimator that fits a model first says so by an attribute of :data:`FIT_ATTRIBUTES` (s after the first
    sample: ``identified``'s ``fit_until_s``, the AR's ``window_s``).  Where the row's params do not set that
    parameter and the log is not longer than its default, the window becomes :data:`FIT_FRACTION` of the log
    (and ``note`` says so): a default that would
    leave nothing to score is not a default.  A window the user gave is kept as given (a replay that then scores
    nothing is refused by :func:`check_scored_window`).  Scoring starts at ``score_from_s`` where given, else at
    the first sample plus the longest window, so every row is scored on the same samples."""
    params = {n: dict((params or {}).get(n, {})) for n in estimators}
    kinds = dict(kinds or {})
    t0 = float(log.t[0])
    duration = float(log.t[-1]) - t0
    fits, shortened = {}, []
    for name in estimators:
        est = registry.load(kinds.get(name, name), params[name])
        fits[name] = 0.0
        for attr, key in FIT_ATTRIBUTES:
            fit = getattr(est, attr, None)
            if not isinstance(fit, (int, float)):
                continue
            fit = float(fit)
            if key not in params[name] and duration <= fit:
                params[name][key] = FIT_FRACTION * duration
                shortened.append((name, fit))
                fit = FIT_FRACTION * duration
            fits[name] = fit
            break
    note = ""
    if shortened:
        who = ", ".join(f"{n}'s {f:g} s" for n, f in shortened)
        note = (f"the log lasts {duration:.6g} s, not longer than the default fit window ({who}): fitting on the "
                f"first {100 * FIT_FRACTION:.0f} % ({FIT_FRACTION * duration:.6g} s) and scoring the rest "
                "(--fit-until sets it)")
    start = score_from_s if score_from_s is not None else t0 + max(fits.values(), default=0.0)
    return FitPlan(params=params, score_from_s=float(start), note=note)
