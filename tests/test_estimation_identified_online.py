"""The identified ARX model's online refits (shipcast.estimation.identify.online and the estimator's schedule).

References: a direct ridge fit of the same samples by :func:`identify_arx` (its own lag matrix), and the residuals
of that fit computed from the rows themselves for Σ; two runs of the estimator that differ only in ``fit_until``
(the schedule is the clock's, so they must agree once both have refitted); a record changed after a refit point
(the refit must not see it); the schedule's points written out by hand from its definition (g₀ = 60 s,
g_{k+1} = g_k + min(growth g_k, refit_every)).
"""

import numpy as np
import pytest

from shipcast.estimation.identify.arx import _regression, fit_from_gram, identify_arx, lag_grid
from shipcast.estimation.identify.identified import IdentifiedEstimator, RefitSchedule
from shipcast.estimation.identify.online import NormalEquations
from shipcast.estimation.protocol import EstimatorContext, EstimatorError

B1 = np.array([[1.5, 0.2], [0.0, 1.2]])
B2 = np.array([[-0.8, 0.0], [0.0, -0.5]])
CH = ("heave", "wave")


def _var2(n, seed):
    """A stationary VAR(2) of two channels at 1 s, offset from zero (the accumulator's reference scale is tested)."""
    rng = np.random.default_rng(seed)
    z = np.zeros((n + 200, 2))
    e = rng.standard_normal((n + 200, 2)) * [0.5, 1.0]
    for t in range(2, n + 200):
        z[t] = B1 @ z[t - 1] + B2 @ z[t - 2] + e[t]
    return np.arange(n, dtype=float), z[200:] + [3.0, -1.0]


def _ctx():
    return EstimatorContext(channels=CH, channel_units={}, noise_variance={}, dt_s=1.0, outputs=CH,
                            group="heave-pitch", speed_m_s=0.0)


def test_accumulated_normal_equations_equal_a_direct_fit_of_the_same_samples():
    t, z = _var2(1500, seed=3)
    z[100, 0] = np.nan  # a dropout of one channel
    keep = np.ones(t.size, bool)
    keep[[700, 701, 702]] = False  # a gap of three slots
    t, z = t[keep], z[keep]
    P, lam = 6, 1e-3
    ne = NormalEquations(channels=CH, inputs=("wave",), t0_s=t[0], dt_s=1.0, lags=P, ref_mean=[2.0, 0.0],
                         ref_scale=[1.5, 2.5])
    for until in (333.0, 701.5, 1000.0, 1e9):  # blocks of any length, one cut inside the gap
        ne.add(t, z, until_s=until)
    G, b, yy, n, mean, scale = ne.standardised()
    got = fit_from_gram(G, b, yy, n, {(lam, P): 1.0}, channels=CH, inputs=("wave",), dt_s=1.0, mean=mean,
                        scale=scale)
    ref = identify_arx(t, z, channels=CH, inputs=("wave",), order=P, ridge=lam, dt_s=1.0)
    # the same sums in another order and an affine change of scale: round-off ~1e-15 relative, amplified by the
    # ridge-regularised Gram's condition number (< 1e4 here): 1e-9 leaves a wide margin and catches any wrong row
    assert got.n_rows == ref.n_rows
    np.testing.assert_allclose(got.mean, ref.mean, rtol=1e-12)
    np.testing.assert_allclose(got.scale, ref.scale, rtol=1e-12)
    np.testing.assert_allclose(got.B, ref.B, rtol=0, atol=1e-9)
    # Σ against the residuals of the rows themselves (not the Gram formula both fits share)
    Z, _ = lag_grid(t, z, 1.0)
    X, Y, valid = _regression((Z - ref.mean) / ref.scale, P)
    E = Y[valid] - X[valid] @ ref.B.T
    np.testing.assert_allclose(got.Sigma, E.T @ E / valid.sum(), rtol=0, atol=1e-9)


def test_the_refit_schedule_grows_geometrically_from_60_s_then_steps_by_refit_every():
    s = RefitSchedule(every_s=1800.0, growth=0.25)
    # by hand: 60 * 1.25**k while a quarter of the offset is under 1800 s (k <= 21: 60 * 1.25**21 = 6505.2 s), then
    # 1800 s steps from 60 * 1.25**22 = 8131.5 s (a quarter of it, 2032.9 s, is past 1800 s)
    head = [60.0 * 1.25 ** k for k in range(23)]
    got = [s.offset(k) for k in range(26)]
    np.testing.assert_allclose(got, head + [head[-1] + 1800.0 * j for j in (1, 2, 3)], rtol=1e-12)
    assert s.offset(-1) == 0.0
    assert s.index(59.9) == -1 and s.index(60.0) == 0 and s.index(head[10]) == 10 and s.index(head[10] - 1e-3) == 9
    assert s.index(head[-1] + 3600.0) == 24 and s.index(head[-1] + 3599.0) == 23
    assert s.first_at_or_after(head[10]) == 10 and s.first_at_or_after(head[10] + 1e-3) == 11
    u = RefitSchedule(every_s=600.0, growth=0.0)  # the uniform clock t0 + k 600 s
    assert [u.offset(k) for k in range(-1, 4)] == [0.0, 600.0, 1200.0, 1800.0, 2400.0]
    assert u.index(1199.0) == 0 and u.index(1200.0) == 1 and u.first_at_or_after(600.0) == 0


def _run(fit_until_s, t, z, h, **kw):
    est = IdentifiedEstimator(fit_until=fit_until_s, refit_every=600.0, max_lag=8.0, **kw)
    est.start(_ctx(), rng=np.random.default_rng(0))
    out = np.full((t.size, h.size, 2), np.nan)
    for k in range(t.size):
        est.update(t[k], z[k])
        out[k] = est.predict(h).mean
    return est, out


#: the points of refit_every = 600 s by hand: 60 * 1.25**k to 1705.3 s (its steps under 600 s), on the uniform
#: clock every 600 s
GROWING = [60.0 * 1.25 ** k for k in range(9, 16)]  # 447.0, 558.8, 698.5, 873.1, 1091.4, 1364.2, 1705.3 s


@pytest.mark.slow
@pytest.mark.parametrize("growth, points_a, points_b, common_s", [
    # the uniform clock: the first fits at 500 and 700 s on every sample before them, the first common refit 1200 s
    (0.0, [500.0, 600.0, 1200.0, 1800.0], [700.0, 1200.0, 1800.0], 1200.0),
    # growing: every model is the fit at a point, the first one at the last point at or before fit_until (447.0 and
    # 698.5 s), so the two agree from the second one's first forecast at 700 s
    (0.25, GROWING, GROWING[2:], 700.0),
])
def test_the_refit_schedule_is_the_clocks_so_two_first_fits_agree_after_the_first_common_refit(
        growth, points_a, points_b, common_s):
    t, z = _var2(2100, seed=5)
    h = np.array([1.0, 3.0, 7.0])
    a, out_a = _run(500.0, t, z, h, refit_growth=growth)
    b, out_b = _run(700.0, t, z, h, refit_growth=growth)
    np.testing.assert_allclose([f["point_s"] for f in a.fits], points_a, rtol=1e-12)
    np.testing.assert_allclose([f["point_s"] for f in b.fits], points_b, rtol=1e-12)
    assert np.isnan(out_b[:700]).all() and np.isfinite(out_b[700:]).all()  # fit_until: the first forecast time
    assert np.isnan(out_a[:500]).all() and np.isfinite(out_a[500:]).all()
    k = int(np.searchsorted(t, common_s))
    if k > 700:
        assert not np.allclose(out_a[700:k], out_b[700:k], rtol=0, atol=1e-6)  # the first fits differ
    # from the common point on: the same samples, the same model, the same filter restart; the two
    # accumulations differ in their blocks and reference scales only (round-off)
    scale = np.nanmax(np.abs(out_a[k:]))
    np.testing.assert_allclose(out_a[k:], out_b[k:], rtol=0, atol=1e-9 * scale)
    n = len(points_a) - len(points_b)
    assert [f["lags"] for f in a.fits[n:]] == [f["lags"] for f in b.fits]


@pytest.mark.parametrize("growth, points", [(0.0, [600.0, 1200.0]), (0.25, GROWING[1:5])])
def test_a_refit_ignores_the_samples_at_and_after_its_point(growth, points):
    t, z = _var2(1300, seed=7)
    cut = points[-1]
    z2 = z.copy()
    z2[t >= cut] = np.random.default_rng(1).standard_normal((int((t >= cut).sum()), 2)) * 5.0
    models = []
    for zz in (z, z2):
        est = IdentifiedEstimator(fit_until=600.0, refit_every=600.0, refit_growth=growth, max_lag=8.0)
        est.start(_ctx(), rng=np.random.default_rng(0))
        for k in range(int(np.searchsorted(t, cut)) + 1):  # through the refit's own sample (the first at or after)
            est.update(t[k], zz[k])
        np.testing.assert_allclose([f["point_s"] for f in est.fits], points, rtol=1e-12)
        models.append(est.model)
    assert models[0] is not models[1]
    np.testing.assert_array_equal(models[0].B, models[1].B)  # the same bits: nothing from t >= 1200 s entered
    np.testing.assert_array_equal(models[0].Sigma, models[1].Sigma)
    np.testing.assert_array_equal(models[0].mean, models[1].mean)
    assert models[0].notes["order"].startswith("held-out forecast score of the last refit period")


def test_the_arx_structure_refits_online_by_default_and_the_modal_one_stays_frozen():
    arx = IdentifiedEstimator()
    assert arx.refit_every_s == 1800.0 and arx.expanding  # every past sample, dense early, then half-hourly
    assert arx.refit_growth == 0.25
    assert IdentifiedEstimator(structure="modes").refit_every_s is None
    assert IdentifiedEstimator(structure="modes", refit_every=600.0).refit_growth == 0.0  # the uniform clock
    for off in (None, "off"):
        assert IdentifiedEstimator(refit_every=off).refit_every_s is None
    sliding = IdentifiedEstimator(refit_every="10min", fit_window="20min")
    assert sliding.refit_every_s == 600.0 and sliding.fit_window_s == 1200.0 and not sliding.expanding
    assert sliding.refit_growth == 0.0
    for off in (None, "off", 0):
        assert IdentifiedEstimator(refit_growth=off).refit_growth == 0.0


@pytest.mark.parametrize("bad", [-0.1, "fast", True, 11.0])
def test_a_bad_refit_growth_is_named(bad):
    with pytest.raises(EstimatorError, match=r"refit_growth must be a fraction in \[0, 10\].*got"):
        IdentifiedEstimator(refit_growth=bad)


def test_the_first_fit_is_the_fit_at_the_last_point_before_fit_until_and_ignores_the_samples_after_it():
    t, z = _var2(700, seed=11)
    point = GROWING[1]  # 558.8 s, the last point at or before fit_until = 600 s
    z2 = z.copy()
    z2[t >= point] = np.random.default_rng(2).standard_normal((int((t >= point).sum()), 2)) * 5.0
    models = []
    for zz in (z, z2):
        est = IdentifiedEstimator(fit_until=600.0, max_lag=8.0)  # the default schedule (refit_every 1800 s)
        est.start(_ctx(), rng=np.random.default_rng(0))
        for k in range(int(np.searchsorted(t, 600.0)) + 1):  # through the first fit's sample (t = 600 s)
            est.update(t[k], zz[k])
        assert len(est.fits) == 1 and est.fits[0]["t_s"] == 600.0
        np.testing.assert_allclose(est.fits[0]["point_s"], point, rtol=1e-12)
        models.append(est.model)
    np.testing.assert_array_equal(models[0].B, models[1].B)  # the same bits: nothing from t >= 558.8 s entered
    np.testing.assert_array_equal(models[0].Sigma, models[1].Sigma)
