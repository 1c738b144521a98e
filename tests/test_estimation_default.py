"""The ``default`` forecaster (shipcast.estimation.baselines.combination) and the long-memory AR (.long_ar).

References, each independent of the code under test:
* the per-sample path (``update`` + ``predict``) is the reference of ``update_many``;
* a record whose future is changed is the reference of causality (the past outputs must not move);
* a gap in the time stamps against the same record with the missing samples given as NaN dropouts;
* the trivial baselines (zero, persistence, ar) on the same data, with the paired standard error of
  ``shipcast.testbench.scoring.statistics.paired_difference`` (from the error series' own autocorrelation) as the
  tolerance of "never worse": the default's normalised error ≤ the best baseline's + 2 SE (and ≤ 1 + 2 SE);
* the binomial standard error of a coverage: the 95 % band must cover 0.90-0.98 of the outcomes within
  2 SE, with the exceedances counted as independent once per (horizon + one wave period), the span over
  which a forecast error stays correlated.

Total time: about three minutes on the 2-core machine (the measured replays run the per-sample path, and the
default fits its identified component at 1800 s).
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.signal as ss

from shipcast.estimation.baselines.autoregression import fit_ar_order
from shipcast.estimation.baselines import ARPredictor, PersistenceEstimator, ZeroEstimator
from shipcast.estimation.baselines.combination import DefaultForecaster
from shipcast.estimation.baselines.combination_kernels import ew_filter
from shipcast.estimation.baselines.long_ar import LongARPredictor, holdout_order, holdout_scores
from shipcast.estimation.protocol import Estimator, EstimatorContext, EstimatorError
from shipcast.estimation.registry import BUILTINS, load
from shipcast.io.logs import read_log
from shipcast.conventions import horizon_label
from shipcast.testbench.replay.log_replay import replay_log
from shipcast.testbench.scoring.statistics import paired_difference
from estimation_helpers import batch_outputs, per_sample_outputs

DATA = Path(__file__).resolve().parent / "data" / "measured"
H = np.array([2.0, 5.0, 10.0])


def _ctx(channels=("heave", "roll"), *, dt=0.5, noise=None):
    noise = {c: 0.0 for c in channels} if noise is None else noise
    units = {c: ("m" if c in ("heave", "sway", "north", "west") else "rad") for c in channels}
    return EstimatorContext(channels=tuple(channels), channel_units=units, noise_variance=noise, dt_s=dt,
                            outputs=tuple(channels), group="test", speed_m_s=0.0)


def _resonant(rng, n, *, w=0.6, r=0.985, dt=0.5, burn=2000):
    """A narrow-band wave-like motion: AR(2) with poles r e^{±iωΔt} (unit innovation variance)."""
    a = [1.0, -2.0 * r * np.cos(w * dt), r * r]
    return ss.lfilter([1.0], a, rng.standard_normal(n + burn))[burn:]


def _record(seed=5, n=8000, noise_sd=(0.3, 0.002)):
    rng = np.random.default_rng(seed)
    truth = np.column_stack([_resonant(rng, n), 0.01 * _resonant(rng, n, w=0.45, r=0.99)])
    z = truth + rng.standard_normal((n, 2)) * np.asarray(noise_sd)
    return 0.5 * np.arange(n), z, truth


def _small_default(**kw):
    p = {"long-ar": {"window_s": 300.0, "first_fit_s": 150.0, "refit_every_s": 100.0, "max_lag_s": 20.0}}
    return DefaultForecaster(components=("long-ar", "persistence"), component_params=p, **kw)


# ---------------------------------------------------------------------------------------- protocol
def test_default_is_a_registered_estimator_and_errors_are_named():
    assert "default" in BUILTINS and "long-ar" in BUILTINS
    est = load("default")
    assert isinstance(est, Estimator)
    info = est.start(_ctx(), rng=np.random.default_rng(0))
    assert info.name == "default" and info.has_sigma and info.estimates == ("heave", "roll")
    assert info.notes["components"] == ["identified", "long-ar", "ar", "persistence", "mean"]  # no vessel: no model component
    with pytest.raises(EstimatorError, match=r"params\.memory_s must be > 0 s, got -1"):
        DefaultForecaster(memory_s=-1)
    with pytest.raises(EstimatorError, match="params.components must be a list of estimator names"):
        DefaultForecaster(components="ar")
    with pytest.raises(EstimatorError, match=r"measurement at t = 0 s has shape \(3,\), expected \(2,\)"):
        est.update(0.0, np.zeros(3))
    est.update(0.0, np.zeros(2))
    with pytest.raises(EstimatorError, match="sample at t = 0.1 s comes 0.1 s after the previous one, less than half"):
        est.update(0.1, np.zeros(2))
    with pytest.raises(EstimatorError, match="horizons must be a 1-D array of finite times >= 0 s"):
        est.predict(np.array([-2.0]))


def test_update_many_equals_the_per_sample_path_with_gaps_and_dropouts():
    t, z, _ = _record(n=1400)
    z[100:104, 0] = np.nan
    z[700, :] = np.nan
    keep = np.ones(t.size, bool)
    keep[[400, 401, 402, 903]] = False  # gaps in the time stamps: 3 samples, then 1
    t, z = t[keep], z[keep]
    h = np.array([0.0, 0.5, 2.0, 3.3, 5.0, 10.0, 40.0])  # 3.3 s is off the sample grid, 40 s beyond the weights' grid
    a = _small_default()
    a.start(_ctx(), rng=np.random.default_rng(1))
    ref = per_sample_outputs(a, t, z, h)
    b = _small_default()
    b.start(_ctx(), rng=np.random.default_rng(1))
    got = batch_outputs(b, t, z, h, [1, 350, 351, 999])
    for r_, g_ in zip(ref, got):
        assert np.isfinite(g_[400:]).all()
        np.testing.assert_allclose(g_, r_, rtol=1e-9, atol=1e-12)


def test_a_forecast_does_not_change_when_the_future_does():
    t, z, _ = _record(n=1000)
    z2 = z.copy()
    z2[700:] = 10.0 * np.random.default_rng(9).standard_normal(z2[700:].shape)
    outs = []
    for zz in (z, z2):
        est = _small_default()
        est.start(_ctx(), rng=np.random.default_rng(0))
        outs.append(batch_outputs(est, t, zz, H, [300, 650]))
    for j, (a, b) in enumerate(zip(*outs)):
        np.testing.assert_array_equal(a[:700], b[:700])
        if j in (0, 2):  # the estimate and the forecast do see the new samples
            assert not np.allclose(a[700:], b[700:], equal_nan=True)


def test_a_gap_is_the_same_as_its_missing_samples():
    t, z, _ = _record(n=900)
    keep = np.ones(t.size, bool)
    keep[500:503] = False
    zn = z.copy()
    zn[500:503] = np.nan
    for make in (_small_default, lambda: ARPredictor(window_s=100.0, max_order=10)):
        a, b = make(), make()
        a.start(_ctx(), rng=np.random.default_rng(0))
        b.start(_ctx(), rng=np.random.default_rng(0))
        gap = batch_outputs(a, t[keep], z[keep], H, [480])
        full = batch_outputs(b, t, zn, H, [480])
        for g_, f_ in zip(gap, full):
            np.testing.assert_allclose(g_, f_[keep], rtol=1e-12, atol=1e-14)


# ---------------------------------------------------------------------------------------- long AR
def test_fit_ar_order_equals_statsmodels_autoreg():
    from statsmodels.tsa.ar_model import AutoReg

    x = _resonant(np.random.default_rng(2), 3000) + 0.7
    for trend in ("c", "n"):
        for p in (0, 1, 7):
            if p == 0 and trend == "n":
                continue
            res = AutoReg(x, lags=p, trend=trend).fit()
            f = fit_ar_order(x, p, trend=trend)
            params = np.r_[[f.const] if trend == "c" else [], f.phi]
            np.testing.assert_allclose(params, res.params, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(f.sigma2, res.sigma2, rtol=1e-9)


def test_holdout_scores_follow_the_theory_of_a_known_ar2():
    # an AR(2) with unit innovations: the held-out m-step MSE of the true order is Σ_{j<m} ψ_j² (sampling
    # error of ~1000 held-out origins, correlated over a few periods: a few per cent), and the mean scores 1
    rng = np.random.default_rng(4)
    x = _resonant(rng, 4000, w=0.8, r=0.9)
    orders, steps = [0, 2, 30], [1, 4]
    sc = holdout_scores(x, orders=orders, steps=steps, holdout_frac=0.3)
    assert sc[0] == pytest.approx(2.0, rel=0.1)  # the mean: MSE = variance at every step
    assert sc[1] < sc[0] and sc[1] <= sc[2] * 1.02  # the true order is not beaten by 28 spurious lags
    assert holdout_order(x, max_order=30, steps=steps) in (2, 3)


def test_long_ar_chooses_long_lags_for_a_narrow_band_sea_and_takes_gaps():
    t, z, _ = _record(n=3000)
    keep = np.ones(t.size, bool)
    keep[2000] = False
    est = LongARPredictor(window_s=600.0, max_lag_s=60.0)
    info = est.start(_ctx(), rng=np.random.default_rng(0))
    assert info.notes["max_order"] == 120 and info.ready_after_s == 600.0
    o = est.update_many(t[keep], z[keep], H)
    assert np.isfinite(o.pred_mean[1300:]).all()
    assert est.fits[0].order >= 2
    with pytest.raises(EstimatorError, match="params.first_fit_s = 30 s is 60 samples"):
        LongARPredictor(window_s=600.0, first_fit_s=30.0).start(_ctx(), rng=np.random.default_rng(0))


# ---------------------------------------------------------------------------------------- never worse
def _scores(t_pm, truth, i0, dt):
    """{name: {h: err (n,)}} errors of each estimator's forecasts issued at i ≥ i0 against the truth."""
    out = {}
    for name, pm in t_pm.items():
        out[name] = {}
        for hi, h in enumerate(H):
            s = int(round(h / dt))
            out[name][h] = truth[i0 + s:] - pm[i0:truth.shape[0] - s, hi]
    return out


def _check_never_worse(errs, rms, where):
    for h in H:
        for j in range(rms.size):
            e_def = errs["default"][h][:, j]
            nd = np.sqrt(np.nanmean(e_def ** 2)) / rms[j]
            best = min((n for n in errs if n != "default"), key=lambda n: np.nanmean(errs[n][h][:, j] ** 2))
            pd = paired_difference(e_def, errs[best][h][:, j], normaliser=rms[j])
            assert pd.diff <= 2.0 * pd.se, f"{where} {h:g} s channel {j}: default {nd:.3f} vs {best} ({pd.diff:+.4f} ± {pd.se:.4f})"
            pz = paired_difference(e_def, np.where(np.isfinite(e_def), errs["zero"][h][:, j], np.nan), normaliser=rms[j])
            assert nd <= 1.0 + 2.0 * pz.se, f"{where} {h:g} s channel {j}: default {nd:.3f} > 1 + 2 SE"


@pytest.mark.slow
def test_never_worse_than_the_baselines_on_a_simulated_sea():
    t, z, truth = _record(n=8000)
    ctx = _ctx(noise={"heave": 0.09, "roll": 4e-6})
    pm = {}
    for name, est in (("default", DefaultForecaster()),
                      ("zero", ZeroEstimator()), ("persistence", PersistenceEstimator()), ("ar", ARPredictor())):
        est.start(ctx, rng=np.random.default_rng(0))
        o = batch_outputs(est, t, z, H, [2000, 4000, 6000])
        pm[name] = o[2]
        if name == "default":
            ps = o[3]
    i0 = 2400  # 1200 s: the AR's window and as long again for the combination to learn
    errs = _scores(pm, truth, i0, 0.5)
    rms = np.sqrt(np.mean(truth[i0:] ** 2, axis=0))
    _check_never_worse(errs, rms, "simulated")
    # the band: coverage of the truth by ±1.96 σ, within 2 binomial SE of [0.90, 0.98]
    for hi, h in enumerate(H):
        s = int(round(h / 0.5))
        e = errs["default"][h]
        cov = np.mean(np.abs(e) <= 1.96 * ps[i0:t.size - s, hi], axis=0)
        n_eff = e.shape[0] * 0.5 / (h + 2 * np.pi / 0.6)
        tol = 2.0 * np.sqrt(0.95 * 0.05 / n_eff)
        assert np.all(cov >= 0.90 - tol) and np.all(cov <= 0.98 + tol), (h, cov, tol)


RECORDS = {
    # the buoy's first hour (two file joins, one sample missing at each); its peak period is about 12 s
    "buoy": ("waverider_00-01h.csv", "t=time_s,heave=heave_m,north=north_m,west=west_m", 12.0),
    # the basin run, one row per sample taken as 1 s (undocumented step); the wave probe is a channel
    "semi-sub": ("semisub_run1_3000.csv", "t=sample,heave=heave,wave=wave_probe", 12.0),
}


def _on_clock_targets(res, lags):
    """The log's value ``lag`` slots after each issue time (N, H, k) on the replay's clock; NaN past the end and
    in empty slots (a gap is missing data, never interpolated)."""
    n, k = res.z.shape
    out = np.full((n, lags.size, k), np.nan)
    for h, lag in enumerate(lags):
        out[: n - lag, h] = res.z[lag:]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("record", sorted(RECORDS))
def test_never_worse_and_covered_on_a_measured_record(record):
    fname, columns, period_s = RECORDS[record]
    log = read_log(DATA / fname, columns=columns)
    if record == "buoy":
        assert np.sum(np.diff(log.t) > 1.0) == 2  # the two file joins, one sample missing at each
    dt = float(np.median(np.diff(log.t)))
    lags = np.maximum(1, np.rint(H / dt)).astype(int)  # the replay scores whole steps of the log's clock
    hs = lags * dt
    score_from = 1200.0
    res = {}
    for name in ("default", "zero", "persistence", "ar"):
        res[name] = replay_log(log, load(name), horizons_s=hs, score_from_s=score_from, rng=np.random.default_rng(0),
                               curve_max_s=10.0)
    ref = res["default"]
    targets = _on_clock_targets(ref, lags)
    sc = ref.t >= score_from
    rms = np.nanstd(ref.z[sc], axis=0)
    errs = {n: {h: (targets - r.pred)[sc, hi] for hi, h in enumerate(H)} for n, r in res.items()}
    _check_never_worse(errs, rms, record)
    for h, hh in zip(H, hs):
        n_eff = sc.sum() * dt / (hh + period_s)
        tol = 2.0 * np.sqrt(0.95 * 0.05 / n_eff)
        for c, v in ref.scores.to_dict()["prediction"][horizon_label(hh)].items():
            assert 0.90 - tol <= v["coverage95"] <= 0.98 + tol, (hh, c, v, tol)


def test_ew_filter_is_the_recursion():
    rng = np.random.default_rng(0)
    u = rng.standard_normal((50, 3))
    x0 = rng.standard_normal(3)
    x, ref = x0.copy(), []
    for row in u:
        x = 0.9 * x + row
        ref.append(x)
    np.testing.assert_allclose(ew_filter(u, 0.9, x0), np.array(ref), rtol=1e-12)
    np.testing.assert_allclose(ew_filter(u[:1], 0.9, x0), np.array(ref[:1]), rtol=1e-15)


def test_the_step_down_stationarity_test_is_the_companion_eigenvalues():
    # the reference: the largest |eigenvalue| of the companion matrix, on (a) polynomials built from known roots
    # (p <= 12, where the coefficients are well conditioned; radii 1e-3 away from the unit circle) and (b) AR(80)
    # fits of a narrow-band record, as fitted and with the coefficients scaled by 0.9 ... 1.1 (cases whose largest
    # |eigenvalue| lies within 1e-6 of 1 are skipped: there the eigenvalues' own round-off decides)
    from shipcast.estimation.baselines.autoregression import is_stationary

    def ref(phi):
        T = np.zeros((phi.size, phi.size))
        T[0] = phi
        T[1:, :-1] = np.eye(phi.size - 1)
        return float(np.max(np.abs(np.linalg.eigvals(T))))

    rng = np.random.default_rng(7)
    checked = {True: 0, False: 0}
    for trial in range(300):
        p = int(rng.integers(1, 13))
        n_c = int(rng.integers(0, p // 2 + 1))
        radii = rng.uniform(0.05, 1.0 if trial % 2 else 1.3, size=p - n_c)
        radii = np.where(np.abs(radii - 1.0) < 1e-3, 0.5, radii)
        roots = list(radii[n_c:] * rng.choice([-1.0, 1.0], size=p - 2 * n_c))
        for r_, w_ in zip(radii[:n_c], rng.uniform(0.0, np.pi, n_c)):
            roots += [r_ * np.exp(1j * w_), r_ * np.exp(-1j * w_)]
        phi = -np.real(np.poly(roots))[1:]
        expected = bool(np.max(np.abs(roots)) < 1.0)
        assert is_stationary(phi) == expected == (ref(phi) < 1.0), (p, roots)
        checked[expected] += 1
    for seed in range(3):
        phi0 = fit_ar_order(_resonant(np.random.default_rng(seed), 3000), 80).phi
        for scale in np.linspace(0.9, 1.1, 21):
            rho = ref(scale * phi0)
            if abs(rho - 1.0) > 1e-6:
                assert is_stationary(scale * phi0) == (rho < 1.0), (seed, scale, rho)
                checked[rho < 1.0] += 1
    assert min(checked.values()) > 50  # both answers were exercised
    assert not is_stationary(np.array([1.0])) and is_stationary(np.array([0.999])) and is_stationary(np.zeros(0))
