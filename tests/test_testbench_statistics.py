"""Sampling errors from the measured series (shipcast.testbench.scoring.statistics) against Monte Carlo and theory.

The model: two Gaussian error series on the same truth, x_t (estimator A) and y_t (estimator B), each
AR(1) or AR(2) driven by unit-variance innovations ε_t and η_t with corr(ε_t, η_t) = ρ (so A's and B's
errors are correlated, as two estimators' errors on the same measurements are).  Over N samples the
paired score is D = √(mean x²) − √(mean y²).

Theory (AR(1) case).  With φ_A, φ_B the AR coefficients and scales s_A, s_B,
γ_AA(L) = s_A² φ_A^|L| / (1 − φ_A²), γ_AB(L) = Cov(x_{t+L}, y_t) = s_A s_B ρ φ_A^L / (1 − φ_A φ_B) for L ≥ 0
(φ_B^|L| for L < 0).  For Gaussian series Cov(x²_{t+L}, y²_t) = 2 γ_AB(L)² (Isserlis), so with
a = γ_AA(0), b = γ_BB(0) and the delta method

    Var D = Σ_{|L|<N} (1 − |L|/N) 2 [γ_AA(L)²/(4a) + γ_BB(L)²/(4b) − 2 γ_AB(L)²/(4√(ab))] / N.

Tolerances.  Over R seeded replicates:
* the empirical SD of D has relative sampling error 1/√(2(R − 1)) (the SD of a Gaussian sample);
* the mean of the R standard-error estimates has relative sampling error SD(se)/(mean(se)·√R), measured;
* the estimator itself is biased low by O(M/N), M ≈ 5 τ_int the Sokal window (the sample autocovariance's
  bias and the window's truncation): BIAS_ALLOW = 2 M/N with τ_int of the squared AR(1) series,
  (1 + φ²)/(1 − φ²) ≈ 9.5 samples for φ = 0.9, M ≈ 48, N = 4000 → 2.4 %.
Each check allows 3 sampling σ plus BIAS_ALLOW.

Total time: about 5 s (2 × 1000 replicates of 4000 samples).
"""

import math

import numpy as np
import pytest
import scipy.signal as ss

from shipcast.testbench.scoring.statistics import PairedDifference, StatisticsError, paired_difference, rms_error

N = 4000
R = 1000
BURN = 400  #: samples dropped so each replicate starts stationary (0.9^800 ≈ 1e-37 of the start is left)
TAU_SQ = (1 + 0.9**2) / (1 - 0.9**2)  #: τ_int of x² for AR(1) φ = 0.9 (ρ_{x²}(L) = φ^{2L})
BIAS_ALLOW = 2 * 5 * TAU_SQ / N


def _pair(rng, phi_a, phi_b, rho, s_a, s_b):
    e = rng.standard_normal((2, N + BURN))
    eta = rho * e[0] + math.sqrt(1 - rho**2) * e[1]
    x = ss.lfilter([s_a], np.r_[1.0, -np.asarray(phi_a)], e[0])[BURN:]
    y = ss.lfilter([s_b], np.r_[1.0, -np.asarray(phi_b)], eta)[BURN:]
    return x, y


def _theory_ar1(phi_a, phi_b, rho, s_a, s_b):
    """(SE of D, SE of A's RMS) from the exact autocovariances (module docstring)."""
    L = np.arange(-(N - 1), N)
    w = 1 - np.abs(L) / N
    gaa = s_a**2 * phi_a ** np.abs(L) / (1 - phi_a**2)
    gbb = s_b**2 * phi_b ** np.abs(L) / (1 - phi_b**2)
    gab = s_a * s_b * rho * np.where(L >= 0, phi_a ** np.abs(L), phi_b ** np.abs(L)) / (1 - phi_a * phi_b)
    a, b = gaa[N - 1], gbb[N - 1]
    var_u, var_w, cov = (np.sum(w * 2 * g**2) / N for g in (gaa, gbb, gab))
    ga, gb = 0.5 / math.sqrt(a), -0.5 / math.sqrt(b)
    return math.sqrt(ga**2 * var_u + gb**2 * var_w + 2 * ga * gb * cov), math.sqrt(ga**2 * var_u)


def _replicates(seed, *case):
    rng = np.random.default_rng(seed)
    d, se, r, rse = (np.empty(R) for _ in range(4))
    for i in range(R):
        x, y = _pair(rng, *case)
        p = paired_difference(x, y)
        q = rms_error(x)
        d[i], se[i], r[i], rse[i] = p.diff, p.se, q.value, q.se
    return d, se, r, rse


def _check(name, se_est, spread=None, theory=None):
    """3 sampling σ + BIAS_ALLOW between the mean SE estimate and the empirical spread / the theory."""
    mean_se = se_est.mean()
    noise_mean = se_est.std(ddof=1) / math.sqrt(R) / mean_se
    if spread is not None:
        sd = spread.std(ddof=1)
        tol = 3 * math.hypot(1 / math.sqrt(2 * (R - 1)), noise_mean) + BIAS_ALLOW
        assert abs(mean_se / sd - 1) <= tol, (name, mean_se, sd, tol)
    if theory is not None:
        tol = 3 * noise_mean + BIAS_ALLOW
        assert abs(mean_se / theory - 1) <= tol, (name, mean_se, theory, tol)


def test_paired_se_matches_monte_carlo_and_isserlis_ar1():
    case = (0.9, 0.8, 0.7, 1.0, 1.1)
    d, se, r, rse = _replicates(1, (0.9,), (0.8,), *case[2:])
    se_theory, rms_se_theory = _theory_ar1(*case)
    _check("paired AR(1)", se, spread=d, theory=se_theory)
    _check("rms AR(1)", rse, spread=r, theory=rms_se_theory)
    # the pairing matters: the independent SEs added in quadrature overstate the paired SE (theory: by 1/0.78)
    assert se_theory < 0.8 * math.hypot(rms_se_theory, _theory_ar1(0.8, 0.9, 0.7, 1.1, 1.0)[1])


def test_paired_se_matches_monte_carlo_ar2():
    # narrow-band errors (a ship-like oscillation, period ≈ 14 samples, and a slightly broader one)
    d, se, r, rse = _replicates(2, (1.6, -0.8), (1.5, -0.7), 0.8, 1.0, 1.05)
    _check("paired AR(2)", se, spread=d)
    _check("rms AR(2)", rse, spread=r)


def test_normalised_and_ratio_forms():
    rng = np.random.default_rng(5)
    x, y = _pair(rng, (0.9,), (0.8,), 0.7, 1.0, 1.1)
    truth = ss.lfilter([1.0], [1.0, -0.95], rng.standard_normal(N))
    plain = paired_difference(x, y)
    fixed = paired_difference(x, y, normaliser=2.0)
    assert fixed.diff == pytest.approx(plain.diff / 2.0, rel=1e-12)
    assert fixed.se == pytest.approx(plain.se / 2.0, rel=1e-12)
    with_truth = paired_difference(x, y, truth=truth)
    assert with_truth.diff == pytest.approx(plain.diff / np.std(truth), rel=1e-12)
    # the squared-error series give the same numbers as the errors
    sq = paired_difference(sq_a=x**2, sq_b=y**2, truth=truth)
    assert (sq.diff, sq.se) == pytest.approx((with_truth.diff, with_truth.se), rel=1e-12)
    # a constant σ: the ratio's SE is the RMS's SE over σ
    ratio = rms_error(x, sigma=2.0)
    base = rms_error(x)
    assert (ratio.value, ratio.se) == pytest.approx((base.value / 2.0, base.se / 2.0), rel=1e-12)
    # identical estimators: difference 0, SE 0 (up to round-off of the linearised series, ~1e-18)
    same = paired_difference(x, x)
    assert same.diff == 0.0 and same.se < 1e-12 * plain.se / abs(plain.diff) and not same.a_beats_b()


def test_nan_pairs_are_left_out():
    rng = np.random.default_rng(6)
    x, y = _pair(rng, (0.5,), (0.5,), 0.5, 1.0, 1.0)
    xn = x.copy()
    xn[::10] = np.nan
    keep = np.isfinite(xn)
    p = paired_difference(xn, y)
    assert p.n == int(keep.sum())
    assert p.diff == pytest.approx(paired_difference(x[keep], y[keep]).diff, rel=1e-12)


def test_a_beats_b_is_two_standard_errors():
    p = PairedDifference(diff=-0.3, se=0.1, a=0.5, b=0.8, n=100, autocorr_time=1.0)
    assert p.a_beats_b() and p.z == pytest.approx(-3.0)
    assert not PairedDifference(diff=-0.15, se=0.1, a=0.5, b=0.65, n=100, autocorr_time=1.0).a_beats_b()


def test_bad_input_is_named():
    x = np.zeros(100)
    with pytest.raises(StatisticsError, match="err_b has 50 samples, expected 100"):
        paired_difference(x, np.zeros(50))
    with pytest.raises(StatisticsError, match="exactly one of err_a"):
        paired_difference(x, x, sq_a=x)
    with pytest.raises(StatisticsError, match="at least 16 samples"):
        paired_difference(np.full(100, np.nan), x)
    with pytest.raises(StatisticsError, match="must be a 1-D series"):
        rms_error(np.zeros((10, 2)))
    with pytest.raises(StatisticsError, match=r"normaliser \(a truth RMS\) must be > 0, got -1"):
        rms_error(np.ones(100), normaliser=-1.0)
    with pytest.raises(StatisticsError, match="squared err holds negative values"):
        rms_error(sq=-np.ones(100))
    with pytest.raises(StatisticsError, match="truth has no variance"):
        paired_difference(np.ones(100), np.ones(100), truth=np.ones(100))
