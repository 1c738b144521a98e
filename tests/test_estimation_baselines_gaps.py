"""Long gaps in the baselines and the ``default`` forecaster (shipcast.estimation.baselines).

References, each independent of the code under test:
* the AR's own forecast formula ẑ_{t+m|t} = μ + r_m · (s_t − μ) (eq (1) of .autoregression) applied to the
  state a restart defines (the newest sample, every older lag at the fitted mean μ);
* the same record with the gap's samples given as NaN dropouts, for the combination's closed-form crossing of a
  long gap (it must equal running the core through every missing sample);
* the per-sample path (``update`` + ``predict``) as the reference of ``update_many``.
"""

import numpy as np
import pytest
import scipy.signal as ss

from shipcast.estimation.baselines import ARPredictor, PersistenceEstimator
from shipcast.estimation.baselines.autoregression import forecast_rows
from shipcast.estimation.baselines.combination import DefaultForecaster
from shipcast.estimation.baselines.long_ar import LongARPredictor
from shipcast.estimation.protocol import EstimatorContext
from estimation_helpers import batch_outputs, per_sample_outputs

DT = 0.5
H = np.array([0.0, 2.0, 5.0, 10.0])


def _ctx(channels=("heave", "roll")):
    units = {c: ("m" if c == "heave" else "rad") for c in channels}
    return EstimatorContext(channels=tuple(channels), channel_units=units, noise_variance={c: 0.0 for c in channels},
                            dt_s=DT, outputs=tuple(channels), group="test", speed_m_s=0.0)


def _record(n, seed=5):
    rng = np.random.default_rng(seed)
    cols = []
    for w, r, scale in ((0.6, 0.985, 1.0), (0.45, 0.99, 0.01)):
        a = [1.0, -2.0 * r * np.cos(w * DT), r * r]
        cols.append(scale * ss.lfilter([1.0], a, rng.standard_normal(n + 2000))[2000:])
    z = np.column_stack(cols) + rng.standard_normal((n, 2)) * np.array([0.3, 0.002])
    return DT * np.arange(n), z


def _started(est, ctx=None):
    est.start(ctx or _ctx(), rng=np.random.default_rng(0))
    return est


def test_a_long_gap_restarts_the_ar_lags_at_the_fitted_mean():
    t, z = _record(700)
    t = np.r_[t[:500], t[500:] + 40 * DT]  # 40 missing samples: at least max_order = 10
    ar = _started(ARPredictor(window_s=100.0, refit_every_s=50.0, max_order=10))
    ar.update_many(t[:500], z[:500], H)
    fits = ar.fits
    ar.update(float(t[500]), z[500])
    assert ar.n_restarts == 1
    f = ar.predict(H)
    steps = np.rint(H / DT).astype(int)
    for c, fit in enumerate(fits):
        rows, var = forecast_rows(fit, steps)
        s = np.full(fit.order, fit.mean)  # the restarted state: the new sample, then μ in every older lag
        s[0] = z[500, c]
        np.testing.assert_allclose(f.mean[1:, c], fit.mean + rows[1:] @ (s - fit.mean), rtol=1e-12, atol=1e-14)
        # the lags are not yet refilled: σ is at least the fit window's spread (here R = 0)
        assert np.all(f.sigma[1:, c] >= np.sqrt(var[1:]) * (1 - 1e-12))
    # the fits in force are kept until first_fit_s of new samples
    assert ar.fits is fits


@pytest.mark.parametrize("make", [lambda: ARPredictor(window_s=100.0, refit_every_s=50.0, max_order=10),
                                  lambda: LongARPredictor(window_s=150.0, first_fit_s=120.0, refit_every_s=60.0,
                                                          max_lag_s=10.0),
                                  lambda: PersistenceEstimator(hold_s=3.0)])
def test_update_many_equals_the_per_sample_path_across_long_gaps(make):
    t, z = _record(1400)
    t = np.r_[t[:500], t[500:900] + 30 * DT, t[900:] + 30 * DT + 7 * 3600.0]  # 30 samples, then 7 h
    z[600:620, 0] = np.nan  # a dropout longer than persistence's hold_s
    ref = per_sample_outputs(_started(make()), t, z, H)
    got = batch_outputs(_started(make()), t, z, H, [300, 900, 950])
    for r_, g_ in zip(ref, got):
        np.testing.assert_allclose(g_, r_, rtol=1e-9, atol=1e-12)


def test_persistence_forgets_a_value_older_than_hold_s():
    p = _started(PersistenceEstimator(hold_s=10.0), _ctx(("roll",)))
    p.update(0.0, np.array([0.3]))
    assert p.update(5.0, np.array([np.nan])).mean[0] == 0.3  # a short dropout: held
    assert p.update(10.5, np.array([np.nan])).mean[0] == 0.0  # 10.5 s after the measurement: the mean motion
    assert p.update(36000.0, np.array([0.1])).mean[0] == 0.1


def _small_default(components=("long-ar", "ar", "persistence")):
    p = {"long-ar": {"window_s": 300.0, "first_fit_s": 150.0, "refit_every_s": 100.0, "max_lag_s": 20.0},
         "ar": {"window_s": 300.0, "refit_every_s": 100.0, "max_order": 20}}
    return DefaultForecaster(components=components, component_params=p, grid_s=(1.0, 2.0, 5.0, 10.0))


def test_the_combination_crosses_a_long_gap_as_its_missing_samples():
    """Persistence alone as the component (it has no lag buffer to restart): the closed-form crossing of 100
    missing samples (M = 20 here) must equal the core run through them as NaN dropouts."""
    t, z = _record(1200)
    keep = np.ones(t.size, bool)
    keep[700:800] = False
    zn = z.copy()
    zn[700:800] = np.nan
    a = _started(_small_default(("persistence",)))
    b = _started(_small_default(("persistence",)))
    gap = batch_outputs(a, t[keep], z[keep], H, [650])
    full = batch_outputs(b, t, zn, H, [650])
    for g_, f_ in zip(gap, full):
        np.testing.assert_allclose(g_, f_[keep], rtol=1e-9, atol=1e-12)
    c = _started(_small_default(("persistence",)))
    per = per_sample_outputs(c, t[keep], z[keep], H)
    for g_, p_ in zip(gap, per):
        np.testing.assert_allclose(g_, p_, rtol=1e-9, atol=1e-12)


def test_a_ten_hour_gap_gives_finite_outputs():
    t, z = _record(2400)
    t = np.r_[t[:1200], t[1200:] + 10 * 3600.0]
    for make in (_small_default, lambda: ARPredictor(window_s=300.0, max_order=20),
                 lambda: LongARPredictor(window_s=300.0, first_fit_s=150.0, max_lag_s=20.0)):
        for out in (batch_outputs(_started(make()), t, z, H, [1000, 1300]), per_sample_outputs(_started(make()), t, z, H)):
            for arr in out:
                assert np.isfinite(arr[1100:]).all()
