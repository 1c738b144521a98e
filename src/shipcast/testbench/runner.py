"""Scenario → truth → filter → predictor → scores → :class:`~shipcast.testbench.result.Result`.

Stages (each reports progress through an optional callback ``progress(stage, done, total)``):

1. **truth** — the MuJoCo truth simulator (:mod:`shipcast.truth`) at the scenario's fidelity; it returns the
   true motions and the sensors' measurements at the sensor clock.  ``engine="linear"`` instead samples the
   filter's own linear model exactly (``shipcast.estimation.simulate_sampled``): a check of this pipeline
   that bypasses MuJoCo, used by the fast runner tests; it is only valid for model-consistent scenarios.
2. **filter** — the discrete Kalman filter (exact discretisation at the sensor period) designed at the
   scenario's design point (which may differ from the truth), steady-state gain or time-varying, run in
   chunks so that a Ctrl-C keeps what was filtered.
3. **predict** — Φ(τ) on a horizon grid; predictions at the scored horizons, the error curve against
   horizon, the prediction fan issued at ``fan_t0`` and, for a deck point, the landing-window flags.
4. **score** — :mod:`shipcast.testbench.scores` over the scoring window (t ≥ ``scoring.skip``).

A ``KeyboardInterrupt`` inside a stage ends the run early: the Result holds what exists, with
``partial=True`` and the reason; :func:`run_scenario` re-raises only after returning it through
``on_interrupt``.
"""

from __future__ import annotations

import logging
import platform
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .result import Result, horizon_label
from .scenario import Scenario, ScenarioError
from . import scores as sc

LOG = logging.getLogger(__name__)

__all__ = ["run_scenario", "TruthData", "build_filter_model", "Interrupted"]

Progress = Callable[[str, int, int], None]


class Interrupted(Exception):
    """Raised by :func:`run_scenario` after Ctrl-C; ``.result`` is the partial Result."""

    def __init__(self, result: Result):
        super().__init__(result.partial_reason)
        self.result = result


@dataclass
class TruthData:
    """What the runner needs from a truth simulation, at the sensor clock (N samples).

    ``truth``: {name: (N,)} true motions ("heave" …, optional "<dof>.vel", "eta"); ``meas``:
    {channel: (N,)} measurements as the filter receives them (NaN = missing); ``states``: (N, n) true
    states in the filter model's coordinates (model-consistent truths only) with ``state_names``;
    ``pose_t`` (P,), ``pose_pos`` (P, 3) m, ``pose_quat`` (P, 4) w-x-y-z for recordings and video;
    ``model_factory`` () → MjModel for the video; ``hull`` = (vertices, faces) m.
    """

    t: np.ndarray
    truth: dict[str, np.ndarray]
    meas: dict[str, np.ndarray]
    states: np.ndarray | None = None
    state_names: tuple[str, ...] = ()
    pose_t: np.ndarray | None = None
    pose_pos: np.ndarray | None = None
    pose_quat: np.ndarray | None = None
    qpos: np.ndarray | None = None
    model_factory: Any = None
    hull: tuple[np.ndarray, np.ndarray] | None = None
    info: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------- models
def _model_kwargs(scn: Scenario, *, speed, heading, hs, wm) -> dict:
    kw = dict(speed=speed, heading=heading, hs=hs, wm=wm)
    if scn.filter.sea_variant:
        kw["sea_variant"] = scn.filter.sea_variant
    return kw


def s175_directions(scn: Scenario) -> int:
    """N_d of the S-175 filter model: ``[filter] directions`` if given, else 1 for a long-crested truth sea
    and ``shipcast.models.s175.DEFAULT_DIRECTIONS`` for a short-crested one (its spreading s is the model's)."""
    from shipcast.models.s175 import DEFAULT_DIRECTIONS

    if scn.filter.directions is not None:
        return int(scn.filter.directions)
    return DEFAULT_DIRECTIONS if scn.truth.sea.spreading_s > 0 else 1


def _s175_model(scn: Scenario, *, heading, hs, wm, truth: bool):
    """The S-175 heave-pitch filter model (``shipcast.models.s175``) at one sea; the fit band is the
    scenario sea's spectrum (JONSWAP γ or Bretschneider) at that point."""
    from shipcast.models.s175 import S175ModelError, s175_heave_pitch

    from .truth_adapter import check_s175

    check_s175(scn, truth=False)
    kw = {}
    if scn.filter.sea_variant:
        kw["sea_variant"] = scn.filter.sea_variant
    try:
        return s175_heave_pitch(speed=0.0, heading=heading, hs=hs, wm=wm, spectrum=scn.truth.sea.spectrum,
                                gamma=scn.truth.sea.gamma, directions=s175_directions(scn),
                                spreading_s=scn.truth.sea.spreading_s or None, **kw)
    except S175ModelError as exc:
        where = "[truth.sea]" if truth else "[filter.design]"
        raise ScenarioError(f"{scn.source}: {where} the S-175 filter model cannot be built: {exc}") from None


def build_filter_model(scn: Scenario):
    """The filter's StateSpace at the scenario's design point (with deck-point outputs if set).

    Dispatches on ``vessel.name``: "dd963" → ``shipcast.models.build_model`` (the report's models),
    "s175" → ``shipcast.models.s175`` (heave-pitch, zero speed; other groups are a ScenarioError).
    """
    from shipcast import models

    d = scn.filter.design
    if scn.vessel.name == "s175":
        return _s175_model(scn, heading=d.heading_rad, hs=d.hs_m, wm=d.wm_rad_s, truth=False)
    if scn.vessel.name != "dd963":
        raise ScenarioError(f"{scn.source}: [vessel] name: no filter model for {scn.vessel.name!r}")
    model = models.build_model(scn.vessel.group, **_model_kwargs(scn, speed=d.speed_m_s, heading=d.heading_rad,
                                                                  hs=d.hs_m, wm=d.wm_rad_s))
    dp = scn.predictor.deck_point
    if dp is not None:
        model = models.deck_point_outputs(model, x=dp.x_m, y=dp.y_m, z=dp.z_m)
    return model


def _truth_model(scn: Scenario):
    from shipcast import models

    s = scn.truth.sea
    if scn.vessel.name == "s175":
        from .truth_adapter import check_s175

        check_s175(scn, truth=False)
        if scn.truth.speed_m_s != 0.0:  # checked above; kept explicit for the truth's own speed
            raise ScenarioError(f"{scn.source}: [truth] speed: the S-175 is zero-speed only")
        return _s175_model(scn, heading=s.heading_rad, hs=s.hs_m, wm=s.wm_rad_s, truth=True)
    if scn.vessel.name != "dd963":
        raise ScenarioError(f"{scn.source}: [vessel] name: no truth model for {scn.vessel.name!r}")
    model = models.build_model(scn.vessel.group, **_model_kwargs(scn, speed=scn.truth.speed_m_s,
                                                                  heading=s.heading_rad, hs=s.hs_m, wm=s.wm_rad_s))
    dp = scn.predictor.deck_point
    if dp is not None:
        model = models.deck_point_outputs(model, x=dp.x_m, y=dp.y_m, z=dp.z_m)
    return model


# ---------------------------------------------------------------------------------------------- truth engines
def _truth_linear(scn: Scenario, rng: np.random.Generator) -> TruthData:
    """Exact-discretisation samples of the truth's linear model (no MuJoCo): a pipeline self-check."""
    from shipcast.estimation import simulate_sampled

    if scn.truth.fidelity != "model-consistent":
        raise ScenarioError(f"{scn.source}: engine 'linear' only simulates model-consistent truths, "
                            f"not {scn.truth.fidelity!r}")
    model = _truth_model(scn)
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


def _truth_mujoco(scn: Scenario, rng: np.random.Generator, progress: Progress | None) -> TruthData:
    from . import truth_adapter

    return truth_adapter.simulate_truth(scn, rng, progress=progress)


# ---------------------------------------------------------------------------------------------- the pipeline
def _versions() -> dict[str, str]:
    import importlib.metadata as md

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
                 chunk: int = 4096, truth: TruthData | None = None) -> Result:
    """Run ``scn`` and return its Result.

    Parameters
    ----------
    engine : "mujoco" (the truth simulator) or "linear" (exact samples of the linear model; see module doc).
    progress : callable(stage, done, total), optional, for progress bars.
    chunk : filter chunk length in samples (Ctrl-C granularity).
    truth : a :class:`TruthData` already simulated for this scenario's truth (e.g. ``result.meta`` of an
        earlier run is not enough: pass the TruthData itself); the truth stage is then skipped.  Used to
        score two filter designs on the same truth record (paired comparisons, the ωm-mismatch gate).

    Raises :class:`Interrupted` (carrying the partial Result) on Ctrl-C.
    """
    if engine not in ("mujoco", "linear"):
        raise ValueError(f"engine must be 'mujoco' or 'linear', got {engine!r}")
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    result = Result(scenario=scn, meta={"seed": scn.truth.seed, "engine": engine, "versions": _versions(),
                                        "config_hash": scn.config_hash()})
    stage = "truth"
    try:
        rng = np.random.default_rng(scn.truth.seed)
        t0 = time.perf_counter()
        if truth is not None:
            td = truth
        else:
            td = _truth_linear(scn, rng) if engine == "linear" else _truth_mujoco(scn, rng, progress)
        timings["truth_s"] = time.perf_counter() - t0
        result.truth_data = td
        result.model_factory = td.model_factory
        result.meta["truth_info"] = td.info
        _fill_truth(result, td)
        stage = "filter"
        t0 = time.perf_counter()
        model = build_filter_model(scn)
        frun = _filter(scn, model, td, result, progress, chunk)
        timings["filter_s"] = time.perf_counter() - t0
        stage = "predict"
        t0 = time.perf_counter()
        _predict_and_score(scn, model, frun, td, result)
        timings["predict_score_s"] = time.perf_counter() - t0
    except KeyboardInterrupt:
        result.partial = True
        n = len(result.arrays.get("t", ()))
        done_t = float(result.arrays["t"][-1]) if n else 0.0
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
    a = result.arrays
    a["t"] = np.asarray(td.t, float)
    for dof in result.dofs:
        if dof in td.truth:
            a[f"truth.{dof}"] = np.asarray(td.truth[dof], float)
    if "eta" in td.truth:
        a["truth.eta"] = np.asarray(td.truth["eta"], float)
    for dname in ("deck.vertical", "deck.lateral"):
        if dname in td.truth:
            a[f"truth.{dname}"] = np.asarray(td.truth[dname], float)
    for ch, v in td.meas.items():
        a[f"meas.{ch}"] = np.asarray(v, float)
    x = result.extra
    if td.pose_t is not None:
        x["pose.t"], x["pose.pos"], x["pose.quat"] = td.pose_t, td.pose_pos, td.pose_quat
        if td.qpos is not None:
            x["pose.qpos"] = td.qpos
    if td.hull is not None:
        x["hull.vertices"], x["hull.faces"] = td.hull


def _filter(scn: Scenario, model, td: TruthData, result: Result, progress: Progress | None, chunk: int):
    """Run the filter in chunks; fills est./sigma./nis arrays as it goes.  Returns a namespace of arrays."""
    from shipcast.estimation import FilterMode, design_discrete, run_filter

    ch = scn.sensors.channels
    design = design_discrete(model, measured=ch, V=scn.filter_noise(), dt=scn.sensors.period_s)
    z = np.stack([td.meas[c] for c in ch], axis=1)
    N, n = z.shape[0], model.n_states
    mode = FilterMode(scn.filter.mode)
    xs = np.full((N, n), np.nan)
    ovar = np.full((N, model.n_outputs), np.nan)
    nis = np.full(N, np.nan)
    nused = np.zeros(N, dtype=int)
    x_prior = np.zeros(n)
    P_prior = design.X
    done = 0
    a = result.arrays
    try:
        while done < N:
            k1 = min(N, done + chunk)
            r = run_filter(design, z[done:k1], mode=mode, x0=x_prior, P0=P_prior,
                           store_P=mode is FilterMode.TIME_VARYING)
            xs[done:k1], ovar[done:k1] = r.x, r.output_var
            nis[done:k1], nused[done:k1] = r.nis, r.n_used
            x_prior = design.Phi @ r.x[-1]
            if mode is FilterMode.TIME_VARYING:
                P_prior = design.Phi @ r.P[-1] @ design.Phi.T + design.Qd
            done = k1
            if progress is not None:
                progress("filter", done, N)
    finally:
        # on Ctrl-C keep the filtered part: truncate every time series to what was filtered
        if done < N:
            for k in list(a):
                a[k] = a[k][:done]
        m = done
        for j, nm in enumerate(model.output_names):
            if nm in result.dofs or nm.startswith("deck."):
                a[f"est.{nm}"] = xs[:m] @ model.C[j]
                a[f"sigma.{nm}"] = np.sqrt(np.maximum(ovar[:m, j], 0.0))
        a["nis"], a["nis_dof"] = nis[:m], nused[:m]
    return _FilterOut(design=design, x=xs, nis=nis, n_used=nused)


@dataclass
class _FilterOut:
    design: Any
    x: np.ndarray
    nis: np.ndarray
    n_used: np.ndarray


def _predict_and_score(scn: Scenario, model, frun: _FilterOut, td: TruthData, result: Result) -> None:
    from shipcast.estimation import Predictor

    a, x = result.arrays, result.extra
    dt = scn.sensors.period_s
    N = len(a["t"])
    t = a["t"]
    valid = t >= scn.scoring.skip_s
    design = frun.design
    P_post = design.P_post
    dofs = tuple(d for d in result.dofs if f"truth.{d}" in a)
    deck_names = tuple(nm for nm in model.output_names if nm in ("deck.vertical", "deck.lateral")
                       and f"truth.{nm}" in a)
    outs = dofs + deck_names
    tau, lags = _tau_grid(scn)
    pred = Predictor(model, tau=tau, outputs=outs)
    C = pred.C
    truth_y = np.stack([a[f"truth.{o}"] for o in outs], axis=1)
    truth_rms = np.std(truth_y[valid], axis=0)
    sig_tau = pred.sigma(P0=P_post)  # (T, k) eq 80b
    sig_perfect = pred.sigma(P0=None)  # (T, k) eq 80a
    model_rms = pred.rms()
    x["curve.tau"] = tau
    emp = sc.prediction_curves(x_hat=frun.x, C=C, truth=truth_y, phis=pred.Phi, lags=lags, valid=valid,
                               truth_rms=truth_rms)
    scores: dict[str, Any] = {"estimation": {}, "prediction": {}, "horizon_s": {}, "consistency": {}}
    thr = scn.predictor.threshold
    for j, o in enumerate(outs):
        x[f"curve.empirical.{o}"] = emp[:, j]
        x[f"curve.theory.{o}"] = sig_tau[:, j] / model_rms[j]
        scores["horizon_s"][o] = {"empirical": sc.horizon_at(tau, emp[:, j], thr),
                                  "theory": sc.horizon_at(tau, sig_tau[:, j] / model_rms[j], thr),
                                  "perfect_state_theory": sc.horizon_at(tau, sig_perfect[:, j] / model_rms[j], thr),
                                  "threshold": thr}
    # predictions at the scored horizons, aligned to the time they predict
    for h in scn.predictor.horizons_s:
        lag = int(round(h / dt))
        i = int(np.flatnonzero(lags == lag)[0])
        CPhi = C @ pred.Phi[i]
        yp = frun.x @ CPhi.T  # (N, k): prediction for t_k + h
        lab = horizon_label(h)
        entry = {}
        for j, o in enumerate(outs):
            arr = np.full(N, np.nan)
            arr[lag:] = yp[: N - lag, j]
            a[f"pred.{o}.{lab}"] = arr
            a[f"pred_sigma.{o}.{lab}"] = np.where(np.isnan(arr), np.nan, sig_tau[i, j])
            ok = valid[: N - lag]
            err = yp[: N - lag, j][ok] - truth_y[lag:, j][ok]
            rms = float(np.sqrt(np.mean(err**2)))
            entry[o] = {"rms_error": rms, "bound": float(sig_tau[i, j]), "ratio": rms / float(sig_tau[i, j]),
                        "normalised_error": rms / float(truth_rms[j]),
                        "normalised_bound": float(sig_tau[i, j] / model_rms[j])}
        scores["prediction"][lab] = entry
    # estimation error vs filter sigma
    est = np.stack([a[f"est.{o}"] for o in outs], axis=1)
    sig = np.stack([a[f"sigma.{o}"] for o in outs], axis=1)
    scores["estimation"] = sc.estimation_scores(truth=truth_y[valid], estimate=est[valid], sigma=sig[valid],
                                                names=outs)
    # NEES: full state when the truth is the filter's own model, else on the motions
    full_state = (td.states is not None and tuple(td.state_names) == model.state_names
                  and td.info.get("model_meta") == dict(model.meta))
    if full_state:
        nees_err = td.states - frun.x
        nees_P = P_post
        nees_kind = "full state"
    else:
        Cd = model.output_rows(dofs)
        nees_err = truth_y[:, : len(dofs)] - frun.x @ Cd.T
        nees_P = Cd @ P_post @ Cd.T
        nees_kind = "motions (" + ", ".join(dofs) + ")"
    L = np.linalg.cholesky(nees_P)
    yv = np.linalg.solve(L, nees_err.T).T
    a["nees"] = np.sum(yv * yv, axis=1)
    nees = sc.nees_score(error=nees_err[valid], P=nees_P)
    nees["over"] = nees_kind
    if scn.filter.mode == "time-varying":
        nees["note"] = "P is the steady posterior covariance (the time-varying P has converged after the skip)"
    scores["consistency"]["nees"] = nees
    scores["consistency"]["nis"] = sc.nis_score(nis=frun.nis[valid], dof=frun.n_used[valid])
    # prediction fan from fan_t0 after the scoring start
    k0 = int(round((scn.scoring.skip_s + scn.predictor.fan_t0_s) / dt))
    if k0 < N:
        fan_len = min(int(round(60.0 / dt)), N - 1 - k0)
        fan_tau = np.arange(fan_len + 1) * dt
        fp = Predictor(model, tau=fan_tau, outputs=outs)
        x["fan.t"] = t[k0] + fan_tau
        x["fan.t0"] = np.array(t[k0])
        m_ = fp.predict(frun.x[k0])
        s_ = fp.sigma(P0=P_post)
        for j, o in enumerate(outs):
            x[f"fan.{o}.mean"], x[f"fan.{o}.sigma"] = m_[:, j], s_[:, j]
            x[f"fan.{o}.truth"] = truth_y[k0: k0 + fan_len + 1, j]
        if full_state:
            mp, sp = fp.predict(td.states[k0]), fp.sigma(P0=None)
            for j, o in enumerate(outs):
                x[f"fan.{o}.perfect_mean"], x[f"fan.{o}.perfect_sigma"] = mp[:, j], sp[:, j]
    # deck point: landing-window flag
    dp = scn.predictor.deck_point
    if dp is not None and "deck.vertical" in outs:
        j = outs.index("deck.vertical")
        W = max(1, int(round(dp.window_s / dt)))
        c = C[j]
        rows = np.empty((W, model.n_states))
        rows[0] = c
        for w in range(1, W):
            rows[w] = rows[w - 1] @ design.Phi
        fan_deck = frun.x @ rows.T  # (N, W): predicted deck z at t_k + w dt
        sig_w = Predictor(model, tau=np.arange(W) * dt, outputs=("deck.vertical",)).sigma(P0=P_post)[:, 0]
        kw = dict(truth=truth_y[:, j], predicted=fan_deck, threshold=dp.threshold_m, valid=valid, sigma=sig_w)
        # the flag at the scenario's margin, and at 0-3 sigma to choose one (false "safe" against calls made)
        by_k = {k: sc.landing_window_scores(margin=k, **kw) for k in sorted({0.0, 1.0, 2.0, 3.0, dp.margin_sigma})}
        scores["deck"] = dict(by_k[dp.margin_sigma], threshold_m=dp.threshold_m, window_s=dp.window_s)
        scores["deck"]["by_margin"] = {f"{k:g}": {key: by_k[k][key] for key in ("accuracy", "false_safe",
                                                                               "predicted_safe_rate")}
                                       for k in (0.0, 1.0, 2.0, 3.0)}
    scores["scoring_window"] = {"skip_s": scn.scoring.skip_s, "n_samples": int(valid.sum()),
                                "duration_s": float(valid.sum() * dt)}
    result.scores = scores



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
    from shipcast.estimation import design_discrete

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
