"""Scenario → truth → estimator → scores → :class:`~shipcast.testbench.run.result.Result`.

Stages (each reports progress through an optional callback ``progress(stage, done, total)``):

1. **truth** — the scenario's vessel (:mod:`shipcast.vessel`, from ``[vessel] name`` or ``file``) simulates
   its MuJoCo truth from the scenario's truth config (:mod:`shipcast.testbench.scenario.truth_adapter`), at the
   sensor clock.  ``engine="linear"`` instead samples the truth's own linear model exactly
   (``shipcast.estimation.simulate_sampled``): a check of this pipeline that bypasses MuJoCo, used by the
   fast runner tests; only for model-consistent scenarios.
2. **filter** — any estimator (:mod:`shipcast.estimation.protocol`; ``[estimator] kind``, default the
   report's filter ``report-kf`` designed at ``[filter]``'s design point) is driven over the
   measurements in blocks (:mod:`shipcast.testbench.run.drive`), so a Ctrl-C keeps what was estimated.
3. **predict / score** — predictions at the scored horizons, the error curve against horizon, the
   prediction fan issued at ``fan_t0``, the landing-window flags for a deck point, and the typed scores
   (:mod:`shipcast.testbench.scoring.typed`) over the scoring window (t ≥ the later of ``scoring.skip`` and
   the estimator's ``ready_after_s``).  For an estimator with a linear model (``report-kf``, ``oracle``)
   the theory beside the measurement (the bound √(cP(τ)cᵀ), the theoretical horizons, full-state NEES).

The stages run segment by segment (:mod:`shipcast.testbench.run.pipeline`): the truth comes in segments of
``segment_s`` (the vessel's ``simulate_segments``; one segment otherwise), each segment's series go to a
sink (:mod:`shipcast.testbench.run.sink`; ``shipcast run`` passes the on-disk :class:`shipcast.io.spool.NpySpool`)
and the estimator continues over them, so a run's memory does not grow with its duration.

No vessel name is compared here: the runner asks the vessel object.

A ``KeyboardInterrupt`` inside a stage ends the run early: the Result holds what exists (every series on
``t`` cut to the samples all of them reached), with ``partial=True`` and the reason; :func:`run_scenario`
raises :class:`Interrupted` carrying it.
"""

from __future__ import annotations

import logging
import math
import platform
import time
import importlib.metadata as md
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from ...estimation import design_discrete, simulate_sampled
from ...estimation.plugin_guard import where_and_hint
from ...estimation.protocol import EstimatorError
from ...truth.record import POSE_POS, POSE_T, TruthData, TruthInterrupted
from ...vessel import VesselError
from ...vessel.motion_check import check_motions
from ..scoring import metrics as sc
from .setup import make_estimator, resolve_vessel, design_point, filter_directions, vessel_error
from .pipeline import Pipeline, write_truth
from ...conventions import horizon_label
from .result import Result
from .series import TIME, SeriesKey
from .sink import MemorySink, SeriesSink
from ..scenario.schema import Scenario, ScenarioError
from ..scenario.truth_adapter import truth_config

LOG = logging.getLogger(__name__)

__all__ = ["run_scenario", "TruthData", "build_filter_model", "Interrupted", "sampling_errors", "s175_directions",
           "simulate_truth"]

Progress = Callable[[str, int, int], None]

#: kept for older callers: the S-175's number of filter directions is now any database vessel's
s175_directions = filter_directions


class Interrupted(Exception):
    """Raised by :func:`run_scenario` after Ctrl-C; ``.result`` is the partial Result."""

    def __init__(self, result: Result):
        super().__init__(result.partial_reason)
        self.result = result


# ---------------------------------------------------------------------------------------------- models
def build_filter_model(scn: Scenario):
    """The report filter's StateSpace at the scenario's design point (with deck-point outputs if set)."""
    vessel = resolve_vessel(scn)
    d = design_point(scn)
    dp = scn.predictor.deck_point
    try:
        return vessel.filter_model(scn.vessel.group, speed_m_s=d.speed_m_s, heading_rad=d.heading_rad, hs_m=d.hs_m,
                                   wm_rad_s=d.wm_rad_s, sea_variant=scn.filter.sea_variant,
                                   deck_point=None if dp is None else (dp.x_m, dp.y_m, dp.z_m), design=d)
    except VesselError as exc:
        raise vessel_error(scn, exc) from None


def _checked(scn: Scenario, engine: str):
    """(vessel, truth config) after the vessel's checks, each failure a ScenarioError naming file and key."""
    vessel = resolve_vessel(scn)
    cfg = truth_config(scn)
    try:
        vessel.check(cfg, design_point(scn), engine=engine)
    except VesselError as exc:
        raise vessel_error(scn, exc) from None
    return vessel, cfg


# ---------------------------------------------------------------------------------------------- truth engines
def _truth_linear(scn: Scenario, vessel, cfg, rng: np.random.Generator) -> TruthData:
    """Exact-discretisation samples of the truth's linear model (no MuJoCo): a pipeline self-check."""
    if scn.truth.fidelity != "model-consistent":
        raise ScenarioError(f"{scn.source}: engine 'linear' only simulates model-consistent truths, "
                            f"not {scn.truth.fidelity!r}")
    try:
        model = vessel.truth_model(cfg)
    except VesselError as exc:
        raise vessel_error(scn, exc) from None
    ch = scn.sensors.channels
    N = int(round(scn.truth.duration_s / scn.sensors.period_s))
    rec = simulate_sampled(model, dt=scn.sensors.period_s, n_steps=N, rng=rng, measured=ch,
                           V={c: scn.sensors.noise[c] for c in ch},
                           calibration={c: scn.sensors.calibration_of(c) for c in ch})
    truth = {nm: rec.y[:, i] for i, nm in enumerate(model.output_names)}
    meas = {c: rec.z[:, i].copy() for i, c in enumerate(ch)}
    if scn.sensors.dropout > 0:
        for c in ch:
            meas[c][rng.random(N) < scn.sensors.dropout] = np.nan
    for c in scn.sensors.disconnected:
        meas[c][:] = np.nan
    return TruthData(t=rec.t, truth=truth, meas=meas, states=rec.x, state_names=model.state_names,
                     info={"engine": "linear", "model_meta": dict(model.meta)})


def simulate_truth(scn: Scenario, *, engine: str = "mujoco", rng: np.random.Generator | None = None,
                   progress: Progress | None = None) -> TruthData:
    """The truth record of ``scn`` alone (``compare`` scores several estimators on one)."""
    vessel, cfg = _checked(scn, engine)
    rng = np.random.default_rng(scn.truth.seed) if rng is None else rng
    if engine == "linear":
        return _truth_linear(scn, vessel, cfg, rng)
    try:
        return vessel.simulate(cfg, rng, progress=progress)
    except VesselError as exc:
        raise vessel_error(scn, exc) from None


# ---------------------------------------------------------------------------------------------- the pipeline
def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("shipcast", "numpy", "scipy", "mujoco", "filterpy", "rerun-sdk", "matplotlib"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


#: seconds of record per segment of a run: its truth, estimates and series are handed on segment by segment,
#: so a run's memory does not grow with its duration (bench/bench_memory.py, notes/results.md)
DEFAULT_SEGMENT_S = 1800.0


def _truth_segments(scn: Scenario, vessel, cfg, rng, *, engine: str, truth, progress,
                    segment_s: float) -> Iterator[TruthData]:
    """The truth record as consecutive TruthData segments: the vessel's own ``simulate_segments`` where it has
    one (the DD-963 and database MuJoCo truths), else the whole record as one segment (a given truth, the linear engine, a
    vessel without segments)."""
    if isinstance(truth, TruthData):
        yield truth
        return
    if truth is not None:  # consecutive segments simulated before
        yield from truth
        return
    if engine == "linear":
        yield _truth_linear(scn, vessel, cfg, rng)
        return
    try:
        seg = getattr(vessel, "simulate_segments", None)
        if seg is None:
            yield vessel.simulate(cfg, rng, progress=progress)
        else:
            yield from seg(cfg, rng, segment_s=segment_s, progress=progress)
    except VesselError as exc:
        raise vessel_error(scn, exc) from None


def run_scenario(scn: Scenario, *, engine: str = "mujoco", progress: Progress | None = None,
                 chunk: int = 4096, truth: TruthData | Iterable[TruthData] | None = None, estimator: Any = None,
                 estimator_params: dict | None = None, per_sample: bool = False, sink: SeriesSink | None = None,
                 segment_s: float | None = None) -> Result:
    """Run ``scn`` and return its Result.

    Parameters
    ----------
    engine : "mujoco" (the vessel's truth simulator) or "linear" (exact samples of the truth's linear model).
    progress : callable(stage, done, total), optional, for progress bars.
    chunk : estimator block length in samples (Ctrl-C granularity).
    truth : a :class:`TruthData` already simulated for this scenario's truth, or an iterable of its consecutive
        segments; the truth stage is then skipped.  Used to score several estimators on the same record
        (paired comparisons).
    estimator : None (the scenario's ``[estimator]``, default ``report-kf``), a built-in name or
        ``"module:Class"``, or an estimator object; ``estimator_params`` its ``params``.
    per_sample : drive the estimator per sample even where it has a batch path (the equality tests).
    sink : where the series go (:mod:`shipcast.testbench.run.sink`): in memory by default; ``shipcast run``
        passes :class:`shipcast.io.spool.NpySpool`, which keeps them on disk.
    segment_s : seconds of record per segment (the DD-963 and database MuJoCo truths; other truths are one segment).  None:
        :data:`DEFAULT_SEGMENT_S` when a ``sink`` is given, else the whole record as one segment (everything
        is in memory then anyway).  A record of one segment keeps its :class:`TruthData` as
        ``result.truth_data`` (another estimator can be scored on it, the operability reads its velocities);
        a longer one does not.

    Raises :class:`Interrupted` (carrying the partial Result) on Ctrl-C.
    """
    if engine not in ("mujoco", "linear"):
        raise ValueError(f"engine must be 'mujoco' or 'linear', got {engine!r}")
    if segment_s is None:
        segment_s = DEFAULT_SEGMENT_S if sink is not None else math.inf
    if not (isinstance(segment_s, (int, float)) and not isinstance(segment_s, bool) and segment_s > 0):
        raise ValueError(f"segment_s must be a positive number of seconds, got {segment_s!r}")
    t_start = time.perf_counter()
    timings: dict[str, float] = {"truth_s": 0.0, "filter_s": 0.0}
    result = Result(scenario=scn, meta={"seed": scn.truth.seed, "engine": engine, "versions": _versions(),
                                        "config_hash": scn.config_hash()})
    stage = "truth"
    vessel, cfg = _checked(scn, engine)
    result.meta["vessel"] = vessel.describe()
    est, ctx, est_record = make_estimator(scn, vessel, cfg, spec=estimator, params=estimator_params, engine=engine)
    sink = MemorySink() if sink is None else sink
    n_total = len(truth.t) if isinstance(truth, TruthData) else int(round(scn.truth.duration_s / scn.sensors.period_s))
    pipe = None
    first: TruthData | None = None
    try:
        rng = np.random.default_rng(scn.truth.seed)
        stage = "estimator start"  # before the truth: a plugin's mistake costs no simulation
        t0 = time.perf_counter()
        info = _start(est, ctx, spec=estimator if isinstance(estimator, str) else est_record.get("kind"),
                      seed=scn.truth.seed)
        est_record.update(name=info.name, version=info.version, estimates=list(info.estimates),
                          has_sigma=info.has_sigma, ready_after_s=info.ready_after_s)
        timings["estimator_start_s"] = time.perf_counter() - t0
        result.meta["vessel"] = vessel.describe()  # now with the fit report of any model the estimator built
        segments = _truth_segments(scn, vessel, cfg, rng, engine=engine, truth=truth, progress=progress,
                                   segment_s=segment_s)
        while True:
            stage = "truth"
            t0 = time.perf_counter()
            try:
                td = next(segments)
            except StopIteration:
                break
            finally:
                timings["truth_s"] += time.perf_counter() - t0
            stage = "filter"
            if pipe is None:
                first = td
                result.model_factory = td.model_factory
                result.meta["truth_info"] = td.info
                pipe = Pipeline(scn, est, info, ctx, sink=sink, n_total=n_total, chunk=chunk, progress=progress,
                                per_sample=per_sample, est_record=est_record)
            else:
                first = None  # more than one segment: no whole TruthData is kept
            t0 = time.perf_counter()
            try:
                pipe.feed(td)
            finally:
                timings["filter_s"] += time.perf_counter() - t0
            del td
        stage = "score"
        t0 = time.perf_counter()
        pipe.score(result, first)
        timings["predict_score_s"] = time.perf_counter() - t0
        result.truth_data = first
        _finish(result, sink)
        _motion_check(result, vessel)
    except TruthInterrupted as exc:  # Ctrl-C inside the truth: keep what was simulated
        td = getattr(exc, "truth_data", None)
        result.partial = True
        if td is not None:
            result.model_factory = td.model_factory
            result.meta.setdefault("truth_info", td.info)
            if pipe is None:
                result.truth_data = td
            write_truth(sink, scn.vessel.dofs, td)  # a segment the estimator never saw
        n = _finish(result, sink)
        done_t = float(result.t[-1]) if n else 0.0
        result.partial_reason = (
            f"interrupted (Ctrl-C) during the truth stage at {100 * exc.fraction:.0f} % (t ≤ {done_t:.1f} s of "
            f"{scn.truth.duration_s:g} s); " + ("truth and measurements kept, no estimates" if pipe is None else
                                                 f"{n} samples with their estimates kept") if n else
            "interrupted (Ctrl-C) during the truth stage; nothing simulated yet")
        _interrupted(result, est_record, pipe, timings, t_start)
    except KeyboardInterrupt:
        result.partial = True
        n = _finish(result, sink)
        done_t = float(result.t[-1]) if n else 0.0
        result.partial_reason = (f"interrupted (Ctrl-C) during the {stage} stage; "
                                 f"{n} samples (t ≤ {done_t:.1f} s) kept" if n else
                                 f"interrupted (Ctrl-C) during the {stage} stage; nothing simulated yet")
        _interrupted(result, est_record, pipe, timings, t_start)
    timings["total_s"] = time.perf_counter() - t_start
    result.meta["timings"] = timings
    result.meta["real_time_factor"] = scn.truth.duration_s / timings["total_s"]
    result.meta["segments"] = pipe.segments if pipe is not None else 0
    return result


def _motion_check(result: Result, vessel) -> None:
    """The truth's plausibility for its sea (:func:`shipcast.vessel.motion_check.check_motions`) into
    ``meta["motion_check"]`` (a list of flags, empty when plausible), each flag also a warning."""
    pose = lambda n: result.store.get(SeriesKey("truth_aux", n))  # noqa: E731
    flags = check_motions(t=result.t, roll=result.series("truth", "roll"), heave=result.series("truth", "heave"),
                          horizontal=pose(POSE_POS), horizontal_t=pose(POSE_T), hs_m=result.scenario.truth.sea.hs_m,
                          length_m=getattr(vessel, "length_m", None))
    result.meta["motion_check"] = [f.to_dict() for f in flags]
    for f in flags:
        LOG.warning("%s: implausible truth: %s", result.scenario.name, f.message)


def _start(est, ctx, *, spec, seed: int):
    """``est.start(ctx, rng=…)`` with the estimator's own generator (spawned from the truth's seed); an
    exception from inside it (a plugin's mistake, such as ``ctx.dt`` for ``ctx.dt_s``) becomes one
    :class:`EstimatorError` line naming the estimator, the exception, where it was raised and, for a
    context field that does not exist, the closest that does."""
    try:
        return est.start(ctx, rng=np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0]))
    except (ValueError, MemoryError):  # shipcast's own errors (ShipcastError is a ValueError) say what they are
        raise
    except Exception as exc:  # noqa: BLE001 - any other failure inside start is the estimator's
        raise EstimatorError(f"estimator {spec!r}: start raised {type(exc).__name__}: {exc}"
                             f"{where_and_hint(exc)}") from exc


def _finish(result: Result, sink: SeriesSink) -> int:
    """End the sink: every series on ``t`` cut to the samples all of them reached; returns that count."""
    n = min((sink.rows(k) for k in _on_t_keys(sink)), default=0)
    result.store = sink.finish(n)
    if TIME not in result.store:
        result.store = {TIME: np.zeros(0), **result.store}
    return n


def _on_t_keys(sink: SeriesSink):
    """The keys of the Result's series on ``t`` that hold rows (the estimator's, the truth's): the count they
    all reached is what a partial result keeps."""
    return [k for k in sink.keys() if isinstance(k, SeriesKey) and k.on_t and k.kind not in ("pred", "pred_sigma")]


def _interrupted(result: Result, est_record: dict, pipe, timings: dict, t_start: float):
    if pipe is not None:
        est_record["cost_us_per_sample"] = 1e6 * pipe.driver.cost_s / max(pipe.driver.done, 1)
    timings["total_s"] = time.perf_counter() - t_start
    result.meta["timings"] = timings
    raise Interrupted(result) from None


# ---------------------------------------------------------------------------------------------- sampling theory
def sampling_errors(scn: Scenario, result: Result, *, n_lags: int = 6000) -> dict[str, dict[str, float]]:
    """{output: {"est": SE, "2s": SE, …}}: relative standard errors of a run's measured RMS errors.

    For a model-consistent run the estimation and m-step prediction errors are stationary Gaussian
    processes whose autocovariances follow exactly from the steady discrete filter
    (``scores.estimation_error_acov``, ``scores.prediction_error_acov``); the SE of an RMS over n
    correlated samples is ``scores.rms_relative_standard_error``.  ``n_lags`` = 6000 samples (600 s at
    0.1 s) covers the slowest error mode (sway–yaw, ~50 s) to < 1e-5.  Used by the CI gates
    (tests/test_gates_model_consistent.py) and bench/bench_gates.py.
    """
    model = build_filter_model(scn)
    dt = scn.sensors.period_s
    des = design_discrete(model, measured=scn.sensors.channels, V=scn.filter_noise(), dt=dt)
    n = result.scores.scoring_window["n_samples"]
    out = {}
    for name in result.scores.estimation:
        c = model.output_rows([name])[0]
        se = {"est": sc.rms_relative_standard_error(sc.estimation_error_acov(F=des.F, P=des.P_post, c=c,
                                                                                n_lags=n_lags), n)}
        for h in scn.predictor.horizons_s:
            m = int(round(h / dt))
            R = sc.prediction_error_acov(Phi=des.Phi, Qd=des.Qd, K=des.K, H=des.H, P=des.P_post, c=c, m=m,
                                         n_lags=n_lags)
            se[horizon_label(h)] = sc.rms_relative_standard_error(R, n - m)
        out[name] = se
    return out
