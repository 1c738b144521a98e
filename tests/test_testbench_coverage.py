"""The coverage of a forecast's 95 % band and its binomial SE (shipcast.testbench.scoring.statistics.band_coverage)
against theory and Monte Carlo.

The model: Gaussian forecast errors e_t, AR(1) with coefficient φ and unit variance (overlapping forecasts
share their errors, so successive inside/outside indicators are correlated), and a forecast σ.

* With σ = 1 the band ± z₀.₉₇₅ σ holds exactly 95 % of the errors; with σ = 1/1.2 it holds
  P(|Z| ≤ 1.96/1.2) = 2Φ(1.633) − 1 = 0.8976 (scipy), outside 0.90–0.98.
* Over R seeded replicates of N samples, the empirical SD of the coverage has relative sampling error
  1/√(2(R − 1)) (3.5 % for R = 400); the mean of the R estimated SEs has relative sampling error
  SD(se)/(mean(se)·√R), measured; the SE estimator is biased by O(M/N) with M ≈ 5 τ_int Sokal's window (τ_int
  of the indicator ≤ that of e², (1 + φ²)/(1 − φ²) = 19.5 samples for φ = 0.95, so 2M/N ≤ 5 % at N = 4000).
  Each check allows 3 sampling σ plus that bias.
* Independent errors (φ = 0): the SE is the plain binomial √(p(1 − p)/N), τ_int ≈ 1 (floored at 1; the
  estimate of a white series' τ scatters by about √(2·2M/N) ≈ 7 % at M ≈ 5, N = 4000: allowed 3 × that).
"""

import math

import numpy as np
import pytest
import scipy.signal as ss
from scipy.stats import norm

from shipcast.testbench.scoring.statistics import StatisticsError, Z95, band_coverage

N = 4000
R = 400
BURN = 400


def _ar1(rng, phi: float, n: int = N) -> np.ndarray:
    """Unit-variance AR(1) errors, started stationary (BURN samples dropped)."""
    x = ss.lfilter([math.sqrt(1 - phi * phi)], [1.0, -phi], rng.standard_normal(n + BURN))
    return x[BURN:]


def test_z95_is_the_normal_quantile():
    assert Z95 == pytest.approx(norm.ppf(0.975), rel=1e-15)


def test_the_se_of_overlapping_forecasts_matches_the_spread_over_replicates():
    rng = np.random.default_rng(21)
    cov = np.empty(R)
    se = np.empty(R)
    for i in range(R):
        c = band_coverage(_ar1(rng, 0.95), np.ones(N))
        cov[i], se[i] = c.value, c.se
    sd = cov.std(ddof=1)
    # the band of an honest σ holds 95 %: the mean over R replicates within 3 of its SEs
    assert abs(cov.mean() - 0.95) < 3 * sd / math.sqrt(R)
    tol = 3 * math.hypot(1 / math.sqrt(2 * (R - 1)), se.std(ddof=1) / (se.mean() * math.sqrt(R))) \
        + 2 * 5 * 19.5 / N
    assert abs(se.mean() / sd - 1) < tol, (se.mean(), sd, tol)
    # the overlapping forecasts are far fewer independent ones: a plain binomial SE would be several times too small
    assert se.mean() > 3 * math.sqrt(0.95 * 0.05 / N)


def test_independent_forecasts_give_the_plain_binomial_se():
    rng = np.random.default_rng(5)
    c = band_coverage(rng.standard_normal(N), np.ones(N))
    assert c.n == N and c.autocorr_time == pytest.approx(1.0, abs=3 * math.sqrt(2 * 2 * 5 / N))
    assert c.se == pytest.approx(math.sqrt(c.value * (1 - c.value) / N), rel=3 * math.sqrt(2 * 2 * 5 / N))


def test_a_band_too_narrow_is_marked_outside_the_range():
    rng = np.random.default_rng(8)
    e = _ar1(rng, 0.9, 40 * N)
    c = band_coverage(e, np.full(e.size, 1 / 1.2))
    expected = 2 * norm.cdf(Z95 / 1.2) - 1  # 0.8976
    assert abs(c.value - expected) < 3 * c.se and c.se < 0.005
    assert not c.in_range and c.to_dict()["in_range"] is False and c.to_dict()["accept"] == [0.90, 0.98]
    assert band_coverage(e, np.ones(e.size)).in_range


def test_a_noisy_target_widens_the_band_by_its_variance():
    # the forecast σ is of the motion; the target adds white noise of variance R: the band ± 1.96 √(σ² + R)
    rng = np.random.default_rng(2)
    m = _ar1(rng, 0.9, 10 * N)
    noisy = m + math.sqrt(3.0) * rng.standard_normal(m.size)
    c = band_coverage(noisy, np.ones(m.size), noise_var=3.0)
    assert abs(c.value - 0.95) < 3 * c.se
    assert band_coverage(noisy, np.ones(m.size)).value < 0.70  # σ alone: 2Φ(1.96/2) − 1 = 0.67


def test_unscored_samples_no_sigma_and_bad_input():
    rng = np.random.default_rng(0)
    e = rng.standard_normal(100)
    e[:50] = np.nan  # not scored
    s = np.ones(100)
    s[:50] = np.nan  # no σ where nothing is scored: still a band
    assert band_coverage(e, s).n == 50
    s[60] = np.nan  # a scored forecast without σ: no band
    assert band_coverage(e, s) is None
    with pytest.raises(StatisticsError, match="at least 16 scored forecasts, got 10"):
        band_coverage(e[:60], np.ones(60))
    with pytest.raises(StatisticsError, match=r"noise_var .* -1"):
        band_coverage(e, np.ones(100), noise_var=-1.0)
    with pytest.raises(StatisticsError, match="sigma has 99 samples, expected 100"):
        band_coverage(e, np.ones(99))
