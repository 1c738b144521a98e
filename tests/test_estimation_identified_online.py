"""The identified ARX model's online refits (shipcast.estimation.identify.online and the estimator's schedule).

References: a direct ridge fit of the same samples by :func:`identify_arx` (its own lag matrix), and the residuals
of that fit computed from the rows themselves for Σ; two runs of the estimator that differ only in ``fit_until``
(the schedule is the clock's, so they must agree once both have refitted); a record changed after a refit point
(the refit must not see it).
"""

import numpy as np
import pytest

from shipcast.estimation.identify.arx import _regression, fit_from_gram, identify_arx, lag_grid
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.identify.online import NormalEquations
from shipcast.estimation.protocol import EstimatorContext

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


def _run(fit_until_s, t, z, h, **kw):
    est = IdentifiedEstimator(fit_until=fit_until_s, refit_every=600.0, max_lag=8.0, **kw)
    est.start(_ctx(), rng=np.random.default_rng(0))
    out = np.full((t.size, h.size, 2), np.nan)
    for k in range(t.size):
        est.update(t[k], z[k])
        out[k] = est.predict(h).mean
    return est, out


@pytest.mark.slow
def test_the_refit_schedule_is_the_clocks_so_two_first_fits_agree_after_the_first_common_refit():
    t, z = _var2(2100, seed=5)
    h = np.array([1.0, 3.0, 7.0])
    a, out_a = _run(500.0, t, z, h)
    b, out_b = _run(700.0, t, z, h)
    assert [f["point_s"] for f in a.fits] == [500.0, 600.0, 1200.0, 1800.0]
    assert [f["point_s"] for f in b.fits] == [700.0, 1200.0, 1800.0]
    k = int(np.searchsorted(t, 1200.0))
    assert not np.allclose(out_a[700:k], out_b[700:k], rtol=0, atol=1e-6)  # the first fits differ
    # from the common refit at 1200 s on: the same samples, the same model, the same filter restart; the two
    # accumulations differ in their blocks and reference scales only (round-off)
    scale = np.nanmax(np.abs(out_a[k:]))
    np.testing.assert_allclose(out_a[k:], out_b[k:], rtol=0, atol=1e-9 * scale)
    assert a.fits[2]["lags"] == b.fits[1]["lags"] and a.fits[-1]["lags"] == b.fits[-1]["lags"]


def test_a_refit_ignores_the_samples_at_and_after_its_point():
    t, z = _var2(1300, seed=7)
    z2 = z.copy()
    z2[t >= 1200.0] = np.random.default_rng(1).standard_normal((int((t >= 1200.0).sum()), 2)) * 5.0
    h = np.array([2.0])
    models = []
    for zz in (z, z2):
        est = IdentifiedEstimator(fit_until=600.0, refit_every=600.0, max_lag=8.0)
        est.start(_ctx(), rng=np.random.default_rng(0))
        for k in range(int(np.searchsorted(t, 1200.0)) + 1):  # through the refit's own sample (t = 1200 s)
            est.update(t[k], zz[k])
        assert [f["point_s"] for f in est.fits] == [600.0, 1200.0]
        models.append(est.model)
    assert models[0] is not models[1]
    np.testing.assert_array_equal(models[0].B, models[1].B)  # the same bits: nothing from t >= 1200 s entered
    np.testing.assert_array_equal(models[0].Sigma, models[1].Sigma)
    np.testing.assert_array_equal(models[0].mean, models[1].mean)
    assert models[0].notes["order"].startswith("held-out forecast score of the last refit period")


def test_the_arx_structure_refits_online_by_default_and_the_modal_one_stays_frozen():
    arx = IdentifiedEstimator()
    assert arx.refit_every_s == 1800.0 and arx.expanding  # every past sample, on the clock's half-hours
    assert IdentifiedEstimator(structure="modes").refit_every_s is None
    for off in (None, "off"):
        assert IdentifiedEstimator(refit_every=off).refit_every_s is None
    sliding = IdentifiedEstimator(refit_every="10min", fit_window="20min")
    assert sliding.refit_every_s == 600.0 and sliding.fit_window_s == 1200.0 and not sliding.expanding
