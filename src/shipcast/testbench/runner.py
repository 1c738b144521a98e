"""Scenario → truth → estimator → scores → :class:`~shipcast.testbench.result.Result`.

Stages (each reports progress through an optional callback ``progress(stage, done, total)``):

1. **truth** — the scenario's vessel (:mod:`shipcast.vessel`, from ``[vessel] name`` or ``file``) simulates
   its MuJoCo truth from the scenario's truth config (:mod:`shipcast.testbench.truth_adapter`), at the
   sensor clock.  ``engine="linear"`` instead samples the truth's own linear model exactly
   (``shipcast.estimation.simulate_sampled``): a check of this pipeline that bypasses MuJoCo, used by the
   fast runner tests; only for model-consistent scenarios.
2. **filter** — any estimator (:mod:`shipcast.estimation.protocol`; ``[estimator] kind``, default the
   report's filter ``report-kf`` designed at ``[filter]``'s design point) is driven over the
   measurements in blocks (:mod:`shipcast.testbench.drive`), so a Ctrl-C keeps what was estimated.
3. **predict / score** — predictions at the scored horizons, the error curve against horizon, the
   prediction fan issued at ``fan_t0``, the landing-window flags for a deck point, and the typed scores
   (:mod:`shipcast.testbench.score_types`) over the scoring window (t ≥ the later of ``scoring.skip`` and
   the estimator's ``ready_after_s``).  For an estimator with a linear model (``report-kf``, ``oracle``)
   the theory beside the measurement (the bound √(cP(τ)cᵀ), the theoretical horizons, full-state NEES).

No vessel name is compared here: the runner asks the vessel object.

A ``KeyboardInterrupt`` inside a stage ends the run early: the Result holds what exists, with
``partial=True`` and the reason; :func:`run_scenario` raises :class:`Interrupted` carrying it.
"""

from __future__ import annotations

import logging
import math
import platform
import time
import importlib.metadata as md
from typing import Any, Callable

import numpy as np

from ..estimation import design_discrete, simulate_sampled
from ..estimation.predictor import Predictor
from ..estimation.protocol import derive_deck
from ..truth.record import TruthData, TruthInterrupted
from ..vessel import VesselError
from . import scores as sc
from .drive import drive_estimator
from .estimators import make_estimator, resolve_vessel, design_point, filter_directions, vessel_error
from .result import Result, horizon_label
from .series import CURVE_TAU, FAN_T, FAN_T0, NEES, TIME, SeriesKey
from .scenario import Scenario, ScenarioError
from .score_types import (ConsistencyScore, EstimationScore, HorizonScore, LandingScore, PredictionScore, Scores)
from .truth_adapter import truth_config, truth_sea_track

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


def _tau_grid(scn: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Horizon grid (s) and lags (samples) for the error curve: every 0.25 s (a multiple of the sensor
    period) up to tmax, plus the scored horizons."""
    dt = scn.sensors.period_s
    step = max(1, int(round(0.25 / dt)))
    lmax = int(round(scn.predictor.tmax_s / dt))
    lags = set(range(0, lmax + 1, step)) | {int(round(h / dt)) for h in scn.predictor.horizons_s}
    lags = np.array(sorted(lags))
    return lags * dt, lags


def run_scenario(scn: Scenario, *, engine: str = "mujoco", progress: Progress | None = None,
                 chunk: int = 4096, truth: TruthData | None = None, estimator: Any = None,
                 estimator_params: dict | None = None, per_sample: bool = False) -> Result:
    """Run ``scn`` and return its Result.

    Parameters
    ----------
    engine : "mujoco" (the vessel's truth simulator) or "linear" (exact samples of the truth's linear model).
    progress : callable(stage, done, total), optional, for progress bars.
    chunk : estimator block length in samples (Ctrl-C granularity).
    truth : a :class:`TruthData` already simulated for this scenario's truth; the truth stage is then
        skipped.  Used to score several estimators on the same record (paired comparisons).
    estimator : None (the scenario's ``[estimator]``, default ``report-kf``), a built-in name or
        ``"module:Class"``, or an estimator object; ``estimator_params`` its ``params``.
    per_sample : drive the estimator per sample even where it has a batch path (the equality tests).

    Raises :class:`Interrupted` (carrying the partial Result) on Ctrl-C.
    """
    if engine not in ("mujoco", "linear"):
        raise ValueError(f"engine must be 'mujoco' or 'linear', got {engine!r}")
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    result = Result(scenario=scn, meta={"seed": scn.truth.seed, "engine": engine, "versions": _versions(),
                                        "config_hash": scn.config_hash()})
    stage = "truth"
    vessel, cfg = _checked(scn, engine)
    result.meta["vessel"] = vessel.describe()
    est, ctx, est_record = make_estimator(scn, vessel, cfg, spec=estimator, params=estimator_params, engine=engine)
    try:
        rng = np.random.default_rng(scn.truth.seed)
        t0 = time.perf_counter()
        if truth is not None:
            td = truth
        elif engine == "linear":
            td = _truth_linear(scn, vessel, cfg, rng)
        else:
            try:
                td = vessel.simulate(cfg, rng, progress=progress)
            except VesselError as exc:
                raise vessel_error(scn, exc) from None
        timings["truth_s"] = time.perf_counter() - t0
        result.truth_data = td
        result.model_factory = td.model_factory
        result.meta["truth_info"] = td.info
        _fill_truth(result, td)
        stage = "filter"
        t0 = time.perf_counter()
        info = est.start(ctx, rng=np.random.default_rng(np.random.SeedSequence(scn.truth.seed).spawn(1)[0]))
        est_record.update(name=info.name, version=info.version, estimates=list(info.estimates),
                          has_sigma=info.has_sigma, ready_after_s=info.ready_after_s)
        timings["estimator_start_s"] = time.perf_counter() - t0
        result.meta["vessel"] = vessel.describe()  # now with the fit report of any model the estimator built
        _estimate_and_score(scn, est, info, ctx, td, result, progress, chunk, est_record, per_sample, timings)
    except TruthInterrupted as exc:  # Ctrl-C inside the truth: keep what was simulated
        td = getattr(exc, "truth_data", None)
        result.partial = True
        if td is not None:
            result.truth_data = td
            result.model_factory = td.model_factory
            result.meta["truth_info"] = td.info
            _fill_truth(result, td)
            result.partial_reason = (f"interrupted (Ctrl-C) during the truth stage at {100 * exc.fraction:.0f} % "
                                     f"(t ≤ {float(td.t[-1]):.1f} s of {scn.truth.duration_s:g} s); truth and "
                                     "measurements kept, no estimates")
        else:
            result.store[TIME] = np.zeros(0)
            result.partial_reason = "interrupted (Ctrl-C) during the truth stage; nothing simulated yet"
        timings["total_s"] = time.perf_counter() - t_start
        result.meta["timings"] = timings
        raise Interrupted(result) from None
    except KeyboardInterrupt:
        result.partial = True
        result.store.setdefault(TIME, np.zeros(0))
        n = result.n_samples
        done_t = float(result.t[-1]) if n else 0.0
        result.partial_reason = (f"interrupted (Ctrl-C) during the {stage} stage; "
                                 f"{n} samples (t ≤ {done_t:.1f} s) kept" if n else
                                 f"interrupted (Ctrl-C) during the {stage} stage; nothing simulated yet")
        timings["total_s"] = time.perf_counter() - t_start
        result.meta["timings"] = timings
        raise Interrupted(result) from None
    timings["total_s"] = time.perf_counter() - t_start
    result.meta["timings"] = timings
    result.meta["real_time_factor"] = scn.truth.duration_s / timings["total_s"]
    return result


def _fill_truth(result: Result, td: TruthData) -> None:
    a = result.store
    a[TIME] = np.asarray(td.t, float)
    for name in (*result.dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in td.truth:
            a[SeriesKey("truth", name)] = np.asarray(td.truth[name], float)
    for ch, v in td.meas.items():
        a[SeriesKey("meas", ch)] = np.asarray(v, float)
    for name, v in td.aux_arrays().items():  # poses, hull mesh, wave components: named by the truth
        a[SeriesKey("truth_aux", name)] = v


def _model_based(est) -> bool:
    """An estimator with a linear model and a discrete filter design (report-kf, oracle): the theory applies."""
    return getattr(est, "model", None) is not None and getattr(est, "design", None) is not None


def _estimate_and_score(scn, est, info, ctx, td: TruthData, result: Result, progress, chunk, est_record,
                        per_sample, timings) -> None:
    a = result.store
    dt = scn.sensors.period_s
    t = result.t
    N = len(t)
    skip = max(scn.scoring.skip_s, float(info.ready_after_s))
    valid = t >= skip
    outs = tuple(ctx.outputs)
    dofs = ctx.dofs
    truth_y = np.stack([a[SeriesKey("truth", o)] for o in outs], axis=1)
    truth_rms = np.std(truth_y[valid], axis=0)
    Z = np.stack([td.meas[c] for c in scn.sensors.channels], axis=1)
    tau, lags = _tau_grid(scn)
    scored_lags = np.array([int(round(h / dt)) for h in scn.predictor.horizons_s])
    dp = scn.predictor.deck_point
    W = max(1, int(round(dp.window_s / dt))) if dp is not None and "deck.vertical" in outs else 0
    deck_rows = derive_deck(outs, ctx.deck_points[0]) if ctx.deck_points else {}
    k0 = int(round((scn.scoring.skip_s + scn.predictor.fan_t0_s) / dt))
    fan_len = min(int(round(60.0 / dt)), N - 1 - k0) if k0 < N else 0
    fan_tau = np.arange(fan_len + 1) * dt
    t0 = time.perf_counter()
    d = drive_estimator(est, info, t=t, Z=Z, truth=truth_y, valid=valid, outputs=outs, scored_lags=scored_lags,
                        curve_lags=lags, dt=dt, deck_lags=W, deck_output="deck.vertical" if W else None,
                        deck_rows=deck_rows, deck_threshold=dp.threshold_m if W else 0.0,
                        deck_margins=tuple(sorted({0.0, 1.0, 2.0, 3.0, dp.margin_sigma})) if W else (0.0,), fan_index=k0 if k0 < N else None, fan_tau=fan_tau, chunk=chunk,
                        progress=progress, per_sample=per_sample)
    timings["filter_s"] = time.perf_counter() - t0
    est_record["cost_us_per_sample"] = 1e6 * d.cost_s / max(d.done, 1)
    m = d.done
    if d.interrupted:
        for key in list(a):
            if key.on_t:
                a[key] = a[key][:m]
    for j, o in enumerate(outs):
        a[SeriesKey("est", o)] = d.est[:m, j]
        a[SeriesKey("sigma", o)] = d.sig[:m, j]
    for name, v in d.extras.items():  # the estimator's own per-sample extras, under its names
        a[SeriesKey("estimator", name)] = v[:m].astype(int) if name == "nis_dof" else v[:m]
    if d.interrupted:
        raise KeyboardInterrupt
    t0 = time.perf_counter()
    model_based = _model_based(est)
    est_mask = np.array([o in info.estimates or o in deck_rows for o in outs])
    # ---- prediction at the scored horizons, aligned to the time they predict
    pred_scores: dict[float, dict[str, PredictionScore]] = {}
    if model_based:
        pred_th = Predictor(est.model, tau=tau, outputs=[o for o in outs])
        sig_tau = pred_th.sigma(P0=est.design.P_post)  # (T, k) eq 80b
        sig_perfect = pred_th.sigma(P0=None)            # (T, k) eq 80a
        model_rms = pred_th.rms()
    for s, h in enumerate(scn.predictor.horizons_s):
        lag = int(scored_lags[s])
        entry = {}
        yp, ys = d.pred[s], d.pred_sig[s]
        ok = valid[: N - lag]
        for j, o in enumerate(outs):
            arr = np.full(N, np.nan)
            arr[lag:] = yp[: N - lag, j]
            a[SeriesKey("pred", o, horizon_s=h)] = arr
            sarr = np.full(N, np.nan)
            sarr[lag:] = ys[: N - lag, j]
            a[SeriesKey("pred_sigma", o, horizon_s=h)] = np.where(np.isnan(arr), np.nan, sarr)
            if not est_mask[j]:
                continue
            err = yp[: N - lag, j][ok] - truth_y[lag:, j][ok]
            rms = float(np.sqrt(np.nanmean(err ** 2))) if np.isfinite(err).any() else math.nan
            sv = ys[: N - lag, j][ok]
            bound = float(np.sqrt(np.mean(sv ** 2))) if np.isfinite(sv).all() and sv.size else math.nan
            if model_based:
                i = int(np.flatnonzero(lags == lag)[0])
                nb = float(sig_tau[i, j] / model_rms[j])
            else:
                nb = bound / float(truth_rms[j])
            entry[o] = PredictionScore(rms_error=rms, bound=bound, ratio=rms / bound if bound > 0 else math.nan,
                                       normalised_error=rms / float(truth_rms[j]), normalised_bound=nb)
        pred_scores[float(h)] = entry
    # ---- error curve and horizons
    a[CURVE_TAU] = tau
    emp = np.sqrt(d.curve_sse / np.maximum(d.curve_n, 1)) / truth_rms
    emp[d.curve_n == 0] = np.nan
    thr = scn.predictor.threshold
    horizons = {}
    for j, o in enumerate(outs):
        if not est_mask[j]:
            continue
        a[SeriesKey("curve_empirical", o)] = emp[:, j]
        th = pf = math.nan
        if model_based:
            a[SeriesKey("curve_theory", o)] = sig_tau[:, j] / model_rms[j]
            th = sc.horizon_at(tau, sig_tau[:, j] / model_rms[j], thr)
            pf = sc.horizon_at(tau, sig_perfect[:, j] / model_rms[j], thr)
        horizons[o] = HorizonScore(empirical=sc.horizon_at(tau, emp[:, j], thr), theory=th, perfect_state_theory=pf,
                                   threshold=thr)
    # ---- estimation error against the claimed σ
    est_arr, sig_arr = d.est, d.sig
    keep = [j for j in range(len(outs)) if est_mask[j]]
    est_sc = sc.estimation_scores(truth=truth_y[valid][:, keep], estimate=est_arr[valid][:, keep],
                                  sigma=sig_arr[valid][:, keep], names=[outs[j] for j in keep])
    estimation = {k: EstimationScore(**v) for k, v in est_sc.items()}
    # ---- NEES: full state when the truth is the filter's own model, else on the motions
    nees = None
    jd = [outs.index(o) for o in dofs if est_mask[outs.index(o)]]
    if model_based:
        model = est.model
        P_post = est.design.P_post
        states = getattr(est, "states", None)
        full_state = (td.states is not None and states is not None and tuple(td.state_names) == model.state_names
                      and td.info.get("model_meta") == dict(model.meta))
        if full_state:
            nees_err, nees_P, kind = td.states - states, P_post, "full state"
        else:
            Cd = model.output_rows([outs[j] for j in jd])
            nees_err = truth_y[:, jd] - est_arr[:, jd]
            nees_P = Cd @ P_post @ Cd.T
            kind = "motions (" + ", ".join(outs[j] for j in jd) + ")"
        L = np.linalg.cholesky(nees_P)
        yv = np.linalg.solve(L, nees_err.T).T
        a[NEES] = np.sum(yv * yv, axis=1)
        nd = sc.nees_score(error=nees_err[valid], P=nees_P)
        nd["over"] = kind
        if scn.filter.mode == "time-varying" and est_record.get("kind") in ("report-kf", "oracle"):
            nd["note"] = "P is the steady posterior covariance (the time-varying P has converged after the skip)"
        nees = ConsistencyScore.from_dict(nd)
    elif jd and d.cov is not None and np.isfinite(d.cov[valid][:, jd][:, :, jd]).all():
        Pm = d.cov[:, jd][:, :, jd]
        err = truth_y[:, jd] - est_arr[:, jd]
        ok = np.isfinite(Pm).all(axis=(1, 2))
        a[NEES] = np.full(N, np.nan)
        a[NEES][ok] = np.einsum("ni,ni->n", err[ok], np.linalg.solve(Pm[ok], err[ok][:, :, None])[:, :, 0])
        nd = sc.nees_score(error=err[valid], P=Pm[valid])
        nd["over"] = "motions (" + ", ".join(outs[j] for j in jd) + "), the estimator's covariance"
        nees = ConsistencyScore.from_dict(nd)
    elif jd and np.isfinite(sig_arr[valid][:, jd]).all() and (sig_arr[valid][:, jd] > 0).all():
        with np.errstate(divide="ignore", invalid="ignore"):  # σ may be 0 or NaN outside the scored window
            e = (truth_y[:, jd] - est_arr[:, jd]) / sig_arr[:, jd]
        a[NEES] = np.sum(e * e, axis=1)
        nd = sc.nis_score(nis=a[NEES][valid], dof=len(jd))
        nd["over"] = "motions (" + ", ".join(outs[j] for j in jd) + "), diagonal: the estimator gives σ, not a covariance"
        nees = ConsistencyScore.from_dict(nd)
    nis = None
    nis_s, nis_dof = result.series("estimator", "nis"), result.series("estimator", "nis_dof")
    if nis_s is not None and nis_dof is not None:
        nis = ConsistencyScore.from_dict(sc.nis_score(nis=nis_s[valid], dof=nis_dof[valid]))
    # ---- prediction fan from fan_t0 after the scoring start
    if d.fan is not None:
        a[FAN_T] = t[k0] + fan_tau
        a[FAN_T0] = np.array(t[k0])
        fm = np.asarray(d.fan.mean, float)
        fs = None if d.fan.sigma is None else np.asarray(d.fan.sigma, float)
        for j, o in enumerate(outs):
            if not est_mask[j]:
                continue
            a[SeriesKey("fan", o, part="mean")] = fm[:, j]
            a[SeriesKey("fan", o, part="sigma")] = fs[:, j] if fs is not None else np.full(fan_tau.size, np.nan)
            a[SeriesKey("fan", o, part="truth")] = truth_y[k0: k0 + fan_len + 1, j]
        if model_based and td.states is not None and getattr(est, "states", None) is not None \
                and tuple(td.state_names) == est.model.state_names:
            fp = Predictor(est.model, tau=fan_tau, outputs=list(outs))
            mp, sp = fp.predict(td.states[k0]), fp.sigma(P0=None)
            for j, o in enumerate(outs):
                a[SeriesKey("fan", o, part="perfect_mean")] = mp[:, j]
                a[SeriesKey("fan", o, part="perfect_sigma")] = sp[:, j]
    # ---- deck point: landing-window flag
    deck = None
    if W:
        j = outs.index("deck.vertical")
        margins = sorted(d.deck_flags) if d.deck_has_sigma else [0.0]
        by_k = {k: sc.landing_flag_scores(truth=truth_y[:, j], predicted_flag=d.deck_flags[k], threshold=dp.threshold_m,
                                          window=W, valid=valid, margin=k) for k in margins}
        m_used = dp.margin_sigma if dp.margin_sigma in by_k else 0.0
        main = by_k[m_used]
        true_flag = sc.landing_window_flags(truth_y[:, j], threshold=dp.threshold_m, window=W)
        pred_flag = d.deck_flags[m_used][: N - W + 1]
        v = valid[: N - W + 1]
        result.score_series["deck.false_safe"] = (pred_flag & ~true_flag)[v].astype(float)
        values = dict(main, threshold_m=dp.threshold_m, window_s=dp.window_s)
        if not d.deck_has_sigma:
            values["note"] = "the estimator gives no σ for the deck: the flag thresholds the mean alone (margin 0)"
        deck = LandingScore(values=values, by_margin={f"{k:g}": {key: by_k[k][key] for key in
                                                                  ("accuracy", "false_safe", "predicted_safe_rate")}
                                                      for k in margins if k in (0.0, 1.0, 2.0, 3.0)})
    extra_scores = {}
    if callable(getattr(est, "sea_estimate", None)):
        extra_scores["sea_estimate"] = _sea_estimate_scores(scn, est.sea_estimate(), result, valid)
    typed = Scores(estimation=estimation, prediction=pred_scores, horizon=horizons, nees=nees, nis=nis, deck=deck,
                   scoring_window={"skip_s": skip, "n_samples": int(valid.sum()), "duration_s": float(valid.sum() * dt)},
                   estimator=est_record, extra=extra_scores)
    result.typed_scores = typed
    result.scores = typed.to_dict()
    timings["predict_score_s"] = time.perf_counter() - t0


def _sea_estimate_scores(scn: Scenario, final: dict, result: Result, valid: np.ndarray) -> dict:
    """``scores.sea_estimate``: the estimator's final values (heading as |φ|, the report's convention), the
    truth's at the end, and the time-averaged absolute errors over the scored window."""
    t = result.t
    track = truth_sea_track(scn, t)
    phi = np.abs((track["heading_rad"] + np.pi) % (2 * np.pi) - np.pi)  # |φ| in [0, π]: port/starboard alike
    truth_end = {"wm_rad_s": float(track["wm_rad_s"][-1]), "hs_m": float(track["hs_m"][-1]),
                 "heading_abs_rad": float(phi[-1])}
    errs = {}
    for key, extra, ref in (("wm_rad_s", "sea.wm", track["wm_rad_s"]), ("hs_m", "sea.hs", track["hs_m"]),
                            ("heading_rad", "sea.heading", phi)):
        arr = result.series("estimator", extra)  # the adaptive estimator's own extras
        if arr is not None:
            e = np.abs(arr - ref)[valid]
            e = e[np.isfinite(e)]
            errs[key] = float(e.mean()) if e.size else None
    out = {k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in dict(final).items()}
    out["heading_convention"] = "|φ| (rad): the report's relative heading, 0 = head seas; port and starboard alike"
    out["truth_at_end"] = truth_end
    out["mean_abs_error"] = errs
    return out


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
    n = result.scores["scoring_window"]["n_samples"]
    out = {}
    for name in result.scores["estimation"]:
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
