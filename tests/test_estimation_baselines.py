"""Baseline estimators (shipcast.estimation.baselines, .autoregression, .registry) and the example plugin.

References, each independent of the code under test:
* statsmodels' ``ar_select_order`` (the information criteria and the chosen order);
* the companion matrix's powers by ``numpy.linalg.matrix_power`` and the ψ-weights of statsmodels'
  ``ArmaProcess.arma2ma`` (the forecast rows and variances);
* the theoretical m-step MSE σ² Σ_{j<m} ψ_j² of a known AR(2) (the AR predictor's accuracy);
* the Kalman filter on data from its own model, the optimal linear predictor there (the AR must not beat
  it beyond its paired sampling error).
The per-sample path is the reference of every batch path.

Total time: about 10 s on the 2-core machine.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.signal as ss
from statsmodels.tsa.ar_model import ar_select_order
from statsmodels.tsa.arima_process import ArmaProcess

from shipcast.estimation import Predictor, design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.baselines.autoregression import fit_ar, forecast_rows, information_criteria, select_order
from shipcast.estimation.baselines import ARPredictor, PersistenceEstimator, ZeroEstimator
from shipcast.estimation.protocol import Estimator, EstimatorContext, EstimatorError
from shipcast.estimation.registry import BUILTINS, load, register
from shipcast.models import build_model
from shipcast.testbench.scoring.metrics import rms_relative_standard_error
from shipcast.testbench.scoring.statistics import paired_difference, rms_error

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FT = 0.3048


def _ctx(channels=("heave", "pitch"), outputs=None, *, dt=0.1, noise=None):
    outputs = tuple(channels) if outputs is None else tuple(outputs)
    noise = {c: 0.0 for c in channels} if noise is None else noise
    units = {c: ("m" if c in ("heave", "sway") else "rad") for c in channels}
    return EstimatorContext(channels=tuple(channels), channel_units=units, noise_variance=noise, dt_s=dt,
                            outputs=outputs, group="test", speed_m_s=5.0)


def _ar2(rng, n, phi=(1.6, -0.8), burn=500):
    return ss.lfilter([1.0], np.r_[1.0, -np.asarray(phi)], rng.standard_normal(n + burn))[burn:]


# ---------------------------------------------------------------------------------------- AR fitting
@pytest.mark.parametrize("criterion, trend", [("aic", "c"), ("bic", "c"), ("aic", "n")])
@pytest.mark.slow
def test_order_search_equals_statsmodels(criterion, trend):
    rng = np.random.default_rng(11)
    for noise in (0.0, 1.0, 2.0):
        x = _ar2(rng, 1500) + noise * rng.standard_normal(1500) + 0.3
        ref = ar_select_order(x, maxlag=15, ic=criterion, trend=trend)
        ics = getattr(ref, criterion)  # {lags tuple or 0: value}
        ref_ic = np.array([float(np.squeeze(ics[0]))] + [ics[tuple(range(1, p + 1))] for p in range(1, 16)])
        got = information_criteria(x, max_order=15, criterion=criterion, trend=trend)
        np.testing.assert_allclose(got, ref_ic, rtol=1e-9)
        assert select_order(x, max_order=15, criterion=criterion, trend=trend) == (ref.ar_lags[-1] if ref.ar_lags else 0)
    fit = fit_ar(x, max_order=15, criterion=criterion, trend=trend)
    assert (fit.mean == 0.0) == (trend == "n")


def test_forecast_rows_are_companion_powers_and_psi_weights():
    rng = np.random.default_rng(3)
    fit = fit_ar(_ar2(rng, 3000, phi=(1.2, -0.5)) + 0.3 * rng.standard_normal(3000), max_order=8)
    p = fit.order
    assert p >= 2
    T = np.zeros((p, p))
    T[0] = fit.phi
    T[1:, :-1] = np.eye(p - 1)
    steps = np.array([0, 1, 2, 7, 30])
    rows, var = forecast_rows(fit, steps)
    np.testing.assert_allclose(rows, [np.linalg.matrix_power(T, m)[0] for m in steps], rtol=1e-10, atol=1e-14)
    psi = ArmaProcess(ar=np.r_[1.0, -fit.phi]).arma2ma(31)
    np.testing.assert_allclose(var, [fit.sigma2 * np.sum(psi[:m] ** 2) for m in steps], rtol=1e-10)


def test_ar_forecast_mse_matches_the_theoretical_h_step_mse():
    """z_t = 1.6 z_{t−1} − 0.8 z_{t−2} + e_t, σ_e = 1, no measurement noise: the m-step forecast error
    of the true model is the MA(m−1) Σ_{j<m} ψ_j e_{t+m−j}, variance Σ_{j<m} ψ_j², autocovariance
    R(L) = Σ_j ψ_j ψ_{j+L}.  The RMS over n issue times has relative SE from R by Isserlis
    (``scores.rms_relative_standard_error``).  Tolerance: 4 SE, plus (max_order + 1)/N_w for the fitted
    parameters (the one-step MSE of an AR(p) fitted on N_w samples is σ²(1 + p/N_w), Akaike's FPE; the
    m-step inflation is of the same order for a stable AR).  The AR's own σ must match the theory within
    4 × 1.6 % (σ̂² from N_w = 2000 samples has relative SE √(2/N_w) = 3.2 %, σ̂ half of it)."""
    dt, n, nw, max_order = 0.5, 8000, 2000, 10
    x = _ar2(np.random.default_rng(2), n)
    ar = ARPredictor(window_s=nw * dt, refit_every_s=1000 * dt, max_order=max_order)
    ar.start(_ctx(("roll",), dt=dt), rng=np.random.default_rng(0))
    steps = np.array([1, 3, 8])
    out = ar.update_many(np.arange(n) * dt, x[:, None], steps * dt)
    psi = ArmaProcess(ar=[1.0, -1.6, 0.8]).arma2ma(20)
    for i, m in enumerate(steps):
        err = out.pred_mean[nw: n - m, i, 0] - x[nw + m:]
        theory = math.sqrt(np.sum(psi[:m] ** 2))
        acov = np.array([np.sum(psi[: m - L] * psi[L:m]) for L in range(m)])
        se = rms_relative_standard_error(acov, err.size)
        rms = math.sqrt(np.mean(err**2))
        assert abs(rms / theory - 1) <= 4 * se + (max_order + 1) / nw, (m, rms, theory, se)
        sigma = out.pred_sigma[nw:, i, 0]
        assert abs(np.mean(sigma) / theory - 1) <= 4 * 0.5 * math.sqrt(2 / nw), (m, np.mean(sigma), theory)


@pytest.mark.parametrize("group", ["heave-pitch", "sway-roll-yaw"])
@pytest.mark.slow
def test_ar_is_not_better_than_the_kalman_predictor_on_model_consistent_data(group):
    """On data from the report's own model the steady Kalman predictor e^{Aτ}x̂ is the optimal linear
    predictor, so the AR's normalised error minus the KF's, paired on the same record, must not be
    below −3 paired SEs at 2, 5 and 10 s (3 rather than 2: 5 outputs × 3 horizons are compared, and at
    10 s both approach 1; a broken filter or predictor loses by tens of SEs)."""
    dt = 0.1
    if group == "heave-pitch":
        model = build_model(group, speed=21 * FT, heading=0.0, hs=10 * FT, wm=0.72)
    else:
        model = build_model(group, speed=15.5 * FT, heading=math.radians(45), hs=10 * FT, wm=0.72)
    V = report_noise(group)
    ch = tuple(V)
    n, skip = 15000, 3000
    rec = simulate_sampled(model, dt=dt, n_steps=n, rng=np.random.default_rng(1982), measured=ch, V=V)
    horizons = np.array([2.0, 5.0, 10.0])
    des = design_discrete(model, measured=ch, V=V, dt=dt)
    kf = Predictor(model, tau=horizons, outputs=ch).predict(run_filter(des, rec.z, mode="steady").x)  # (N, H, k)
    ar = ARPredictor(window_s=skip * dt, refit_every_s=skip * dt, max_order=40)
    ar.start(_ctx(ch, dt=dt, noise={c: V[c] / dt for c in ch}), rng=np.random.default_rng(0))
    arp = ar.update_many(rec.t, rec.z, horizons).pred_mean
    y = rec.y[:, [model.output_names.index(c) for c in ch]]
    truth_rms = y[skip:].std(axis=0)
    worse = 0
    for i, h in enumerate(horizons):
        m = int(round(h / dt))
        for j, c in enumerate(ch):
            e_ar = arp[skip: n - m, i, j] - y[skip + m:, j]
            e_kf = kf[skip: n - m, i, j] - y[skip + m:, j]
            p = paired_difference(e_ar, e_kf, normaliser=float(truth_rms[j]))
            assert p.diff >= -3 * p.se, (group, c, h, p)
            worse += p.diff > 2 * p.se
    assert worse >= 1  # and the KF's optimality shows somewhere (the comparison has power)


# ---------------------------------------------------------------------------------------- the AR estimator
def _noisy_record(n=3000, dt=0.1, seed=4):
    rng = np.random.default_rng(seed)
    y = np.stack([_ar2(rng, n, (1.7, -0.85)), 0.01 * _ar2(rng, n, (1.5, -0.7))], axis=1)
    z = y + np.array([0.5, 0.004]) * rng.standard_normal((n, 2))
    return np.arange(n) * dt, y, z, {"heave": 0.25, "pitch": 0.004**2}


def _per_sample(est, t, Z, horizons, k=None):
    n = len(t)
    k = len(est._ctx.outputs) if k is None else k
    mean, sig = np.full((n, k), np.nan), np.full((n, k), np.nan)
    pm, ps = np.full((n, len(horizons), k), np.nan), np.full((n, len(horizons), k), np.nan)
    for i in range(n):
        e = est.update(t[i], Z[i])
        f = est.predict(horizons)
        mean[i] = e.mean
        pm[i] = f.mean
        if e.sigma is not None:
            sig[i], ps[i] = e.sigma, f.sigma
    return mean, sig, pm, ps


def test_ar_batch_path_equals_the_per_sample_path():
    t, _, z, R = _noisy_record()
    z[100:130, 0] = np.nan  # a dropout before the first fit, one after, one channel at a time
    z[1700:1705, 1] = np.nan
    z[2222, :] = np.nan
    horizons = np.array([0.0, 0.1, 2.0, 5.0])
    ctx = _ctx(("heave", "pitch"), ("heave", "pitch", "sway"), noise=R)

    def fresh():
        a = ARPredictor(window_s=100.0, refit_every_s=37.3, max_order=12)
        a.start(ctx, rng=np.random.default_rng(0))
        return a

    ref = _per_sample(fresh(), t, z, horizons)
    # the batch path in three pieces (a refit falls inside the second), then per-sample again
    est = fresh()
    parts = [est.update_many(t[a:b], z[a:b], horizons) for a, b in ((0, 700), (700, 2300), (2300, 2900))]
    tail = _per_sample(est, t[2900:], z[2900:], horizons)
    got = [np.concatenate([getattr(p, f) for p in parts] + [tail[i]]) for i, f in
           enumerate(("mean", "sigma", "pred_mean", "pred_sigma"))]
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-15)  # matmul against dot: round-off only
    mean = ref[0]
    assert np.all(np.isnan(mean[:999])) and np.all(np.isfinite(mean[999:, :2]))  # first fit at the 1000th sample
    assert np.all(np.isnan(mean[:, 2]))  # sway is not measured


def test_ar_info_dropouts_and_sigma():
    t, y, z, R = _noisy_record(n=2500)
    ar = ARPredictor(window_s=100.0, refit_every_s=50.0, max_order=12)
    info = ar.start(_ctx(("heave", "pitch"), ("heave", "pitch", "sway", "deck.vertical"), noise=R),
                    rng=np.random.default_rng(0))
    assert isinstance(ar, Estimator)
    assert info.estimates == ("heave", "pitch") and info.has_sigma and info.ready_after_s == 100.0
    b = ar.update_many(t[:2000], z[:2000], np.array([0.0, 1.0]))
    prev = ar.predict(np.array([0.1]))
    e = ar.update(t[2000], np.array([np.nan, z[2000, 1]]))  # heave drops out
    assert e.mean[0] == pytest.approx(prev.mean[0, 0], rel=1e-12)  # the estimate is the one-step forecast
    assert e.sigma[0] == pytest.approx(prev.sigma[0, 0], rel=1e-12)
    assert np.isfinite(e.mean[1]) and np.isnan(e.mean[2:]).all()
    # the estimate beats the raw measurement (σ_v = 0.5) and its model-based σ is honest
    err = b.mean[1000:2000, 0] - y[1000:2000, 0]
    # (ratio RMS/σ within 4 SEs from the error's own autocorrelation: statistics.rms_error, itself checked
    # against Monte Carlo in test_testbench_statistics.py)
    r = rms_error(err, sigma=b.sigma[1000:2000, 0])
    assert np.sqrt(np.mean(err**2)) < 0.5
    assert abs(r.value - 1) <= 4 * r.se


def test_ar_errors_are_named():
    with pytest.raises(EstimatorError, match=r"params\.window_s must be > 0, got -5"):
        ARPredictor(window_s=-5)
    with pytest.raises(EstimatorError, match="params.max_order must be an integer >= 1, got 2.5"):
        ARPredictor(max_order=2.5)
    with pytest.raises(EstimatorError, match="params.criterion must be one of"):
        ARPredictor(criterion="hqic")
    with pytest.raises(EstimatorError, match=r"params.trend must be one of \('c', 'n'\), got 't'"):
        ARPredictor(trend="t")
    with pytest.raises(EstimatorError, match="window_s = 10 s is 100 samples"):
        ARPredictor(window_s=10.0, max_order=40).start(_ctx(), rng=np.random.default_rng(0))
    ar = ARPredictor(window_s=100.0, max_order=5)
    with pytest.raises(EstimatorError, match="start.* must be called"):
        ar.update(0.0, np.zeros(2))
    ar.start(_ctx(), rng=np.random.default_rng(0))
    with pytest.raises(EstimatorError, match=r"measurement at t = 0 s has shape \(3,\), expected \(2,\)"):
        ar.update(0.0, np.zeros(3))
    ar.update(0.0, np.zeros(2))
    with pytest.raises(EstimatorError, match="sample at t = 0.04 s comes 0.04 s after the previous one, less than "
                                             "half the sample period dt_s = 0.1 s"):
        ar.update(0.04, np.zeros(2))
    with pytest.raises(EstimatorError, match="horizons must be a 1-D array of finite times >= 0 s"):
        ar.predict(np.array([-1.0]))


# ---------------------------------------------------------------------------------------- references
def test_persistence_and_zero():
    t, _, z, _ = _noisy_record(n=50)
    z[0, 0] = np.nan
    z[10:13, 1] = np.nan
    horizons = np.array([0.0, 3.0])
    ctx = _ctx(("heave", "pitch"), ("heave", "pitch", "sway"))
    pers = PersistenceEstimator()
    info = pers.start(ctx, rng=np.random.default_rng(0))
    assert info.estimates == ("heave", "pitch") and not info.has_sigma and info.ready_after_s == 0.0
    mean, _, pm, _ = _per_sample(pers, t, z, horizons)
    assert mean[0, 0] == 0.0 and mean[0, 1] == z[0, 1]  # 0 before the first measurement
    assert np.all(mean[10:13, 1] == z[9, 1])  # held through the dropout
    np.testing.assert_array_equal(pm, np.repeat(mean[:, None, :], 2, axis=1))
    assert np.isnan(mean[:, 2]).all()
    p2 = PersistenceEstimator()
    p2.start(ctx, rng=np.random.default_rng(0))
    b1, b2 = p2.update_many(t[:11], z[:11], horizons), p2.update_many(t[11:], z[11:], horizons)
    np.testing.assert_array_equal(np.concatenate([b1.mean, b2.mean]), mean)
    np.testing.assert_array_equal(np.concatenate([b1.pred_mean, b2.pred_mean]), pm)

    zero = ZeroEstimator()
    assert zero.start(ctx, rng=np.random.default_rng(0)).estimates == ctx.outputs
    mean, _, pm, _ = _per_sample(zero, t, z, horizons)
    assert not mean.any() and not pm.any()
    b = zero.update_many(t, z, horizons)
    np.testing.assert_array_equal(b.mean, mean)
    np.testing.assert_array_equal(b.pred_mean, pm)


# ---------------------------------------------------------------------------------------- registry and plugins
def test_registry_builtins_and_register():
    assert {"ar", "persistence", "zero"} <= set(BUILTINS)
    ar = load("ar", {"window_s": 120.0, "max_order": 8})
    assert isinstance(ar, ARPredictor) and ar.window_s == 120.0
    with pytest.raises(EstimatorError, match="'ar' is already registered"):
        register("ar", ZeroEstimator)
    with pytest.raises(EstimatorError, match="estimator name 'Bad:Name'"):
        register("Bad:Name", ZeroEstimator)
    with pytest.raises(EstimatorError, match="estimator 'ar': cannot be constructed with params"):
        load("ar", {"windw_s": 1.0})
    with pytest.raises(EstimatorError, match="not a built-in"):
        load("no-such-estimator")
    register("test-zero", ZeroEstimator)
    try:
        assert isinstance(load("test-zero"), ZeroEstimator)
    finally:
        del BUILTINS["test-zero"]


def test_example_plugin_loads_by_module_path_and_by_file(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    by_module = load("my_estimator:Smoother", {"alpha": 0.5})
    by_file = load(f"{EXAMPLES / 'my_estimator.py'}:Smoother", {"alpha": 0.5})
    t, _, z, _ = _noisy_record(n=200)
    z[50, 0] = np.nan
    ctx = _ctx(("heave", "pitch"), ("heave", "pitch", "sway"))
    outs = []
    for est in (by_module, by_file):
        assert isinstance(est, Estimator)
        info = est.start(ctx, rng=np.random.default_rng(0))
        assert info.estimates == ("heave", "pitch")
        outs.append(_per_sample(est, t, z, np.array([0.0, 2.0]), k=3))
    np.testing.assert_array_equal(outs[0][2], outs[1][2])
    # exponential smoothing: x_k = α z_k + (1 − α) x_{k−1} from x = 0; held through the dropout
    x = 0.0
    for k in range(50):
        x = 0.5 * z[k, 0] + 0.5 * x
    assert outs[0][0][49, 0] == pytest.approx(x) and outs[0][0][50, 0] == outs[0][0][49, 0]
    assert outs[0][2][49, 1, 0] == pytest.approx(x * math.exp(-2.0 / 4.0))


def test_bad_plugins_are_named(tmp_path, monkeypatch):
    with pytest.raises(EstimatorError, match="estimator 'no_such_module:X': module 'no_such_module' cannot be imported"):
        load("no_such_module:X")
    with pytest.raises(EstimatorError, match="no such file"):
        load(f"{tmp_path / 'missing.py'}:X")
    bad = tmp_path / "broken.py"
    bad.write_text("raise RuntimeError('boom')\n")
    with pytest.raises(EstimatorError, match="broken.py' cannot be imported: RuntimeError: boom"):
        load(f"{bad}:X")
    half = tmp_path / "half.py"
    half.write_text("class Half:\n    def start(self, ctx, *, rng):\n        pass\n")
    with pytest.raises(EstimatorError, match="has no attribute 'Nope'"):
        load(f"{half}:Nope")
    with pytest.raises(EstimatorError, match="missing methods update, predict"):
        load(f"{half}:Half")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(EstimatorError, match="missing methods update, predict"):
        load("half:Half")
    assert "half" in sys.modules
