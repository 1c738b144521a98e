"""Scores and the sampling theory behind the CI gates' tolerances.

* The autocovariance of the steady filter's prediction error (scores.prediction_error_acov, a closed
  form) is checked against a naive reference: the literal filter equations run as linear maps of the
  independent random inputs, whose covariances are then exact (no Monte Carlo).
* The relative standard error of an RMS (Isserlis) is checked on white noise, where it is 1/√(2N).
* The χ² band, horizon and landing-window helpers on cases with known answers.
"""

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from shipcast.measures import MeasureError, chi2_mean_band, horizon_at
from shipcast.testbench.scoring import metrics as scores


def _system():
    """A lightly damped oscillator driven by noise, position measured: n = 2, p = 1, dt = 0.1 s."""
    dt = 0.1
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    Qc = np.diag([0.0, 0.5])
    n = 2
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, Qc, A.T
    E = sla.expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    Qd = 0.5 * (Qd + Qd.T)
    H = np.array([[1.0, 0.0]])
    Rd = np.array([[0.05]])
    Pp = sla.solve_discrete_are(Phi.T, H.T, Qd, Rd)
    K = Pp @ H.T @ np.linalg.inv(H @ Pp @ H.T + Rd)
    J = np.eye(n) - K @ H
    P = J @ Pp @ J.T + K @ Rd @ K.T
    X = sla.solve_discrete_lyapunov(Phi, Qd)
    return Phi, Qd, H, Rd, K, P, X


def _naive_prediction_acov(Phi, Qd, H, Rd, K, P, X, c, m, lags):
    """Cov(y_k, y_{k+L}) from the filter equations as linear maps of independent inputs.

    Inputs: x̂_0 ~ N(0, X − P) and e_0 ~ N(0, P) (independent for the stationary filter), w_j ~ N(0, Qd),
    v_j ~ N(0, Rd).  x_{j+1} = Φ x_j + w_j; x̂_{j+1} = Φ x̂_j + K (H x_{j+1} + v_{j+1} − H Φ x̂_j).
    """
    n = Phi.shape[0]
    steps = max(lags) + m + 2
    # coefficient blocks over the input vector [x̂_0, e_0, w_0..w_{steps-1}, v_1..v_steps]
    dim = 2 * n + steps * n + steps
    cov = np.zeros((dim, dim))
    cov[:n, :n] = X - P
    cov[n:2 * n, n:2 * n] = P
    for j in range(steps):
        o = 2 * n + j * n
        cov[o:o + n, o:o + n] = Qd
        cov[2 * n + steps * n + j, 2 * n + steps * n + j] = Rd[0, 0]
    xh = [np.hstack([np.eye(n), np.zeros((n, dim - n))])]
    x = [np.hstack([np.eye(n), np.eye(n), np.zeros((n, dim - 2 * n))])]
    for j in range(steps):
        w = np.zeros((n, dim)); w[:, 2 * n + j * n: 2 * n + (j + 1) * n] = np.eye(n)
        v = np.zeros((1, dim)); v[0, 2 * n + steps * n + j] = 1.0
        x.append(Phi @ x[-1] + w)
        z = H @ x[-1] + v
        xh.append(Phi @ xh[-1] + K @ (z - H @ Phi @ xh[-1]))
    Pm = np.linalg.matrix_power(Phi, m)
    y = lambda k: c @ (x[k + m] - Pm @ xh[k])  # noqa: E731
    return np.array([y(0) @ cov @ y(L) for L in lags])


@pytest.mark.parametrize("m", [1, 4, 10])
def test_prediction_error_acov_matches_naive_reference(m):
    Phi, Qd, H, Rd, K, P, X = _system()
    c = np.array([1.0, 0.0])
    lags = [0, 1, 2, 3, 5, 9, 12, 15]
    closed = scores.prediction_error_acov(Phi=Phi, Qd=Qd, K=K, H=H, P=P, c=c, m=m, n_lags=max(lags) + 1)
    ref = _naive_prediction_acov(Phi, Qd, H, Rd, K, P, X, c, m, lags)
    np.testing.assert_allclose(closed[lags], ref, rtol=1e-9, atol=1e-12 * abs(ref[0]))
    # R(0) is eq 80b's c P(τ) cᵀ, P(τ) = X − Φᵐ(X − P)Φᵐᵀ
    Pm = np.linalg.matrix_power(Phi, m)
    assert closed[0] == pytest.approx(c @ (X - Pm @ (X - P) @ Pm.T) @ c, rel=1e-10)


def test_estimation_error_acov_is_the_m0_case():
    Phi, Qd, H, Rd, K, P, X = _system()
    c = np.array([0.3, 1.0])
    F = (np.eye(2) - K @ H) @ Phi
    est = scores.estimation_error_acov(F=F, P=P, c=c, n_lags=20)
    ref = _naive_prediction_acov(Phi, Qd, H, Rd, K, P, X, c, 0, list(range(20)))
    np.testing.assert_allclose(est, ref, rtol=1e-9, atol=1e-14)


def test_rms_standard_error_of_white_noise():
    # white noise: Var(mean y²) = 2σ⁴/N, so SE(RMS)/RMS = ½·√(2/N) = 1/√(2N)
    N = 5000
    assert scores.rms_relative_standard_error(np.array([2.0, 0.0, 0.0]), N) == pytest.approx(1 / math.sqrt(2 * N))


def test_integrated_autocorr_time_of_ar1():
    # AR(1) with coefficient φ: τ_int = (1 + φ) / (1 − φ) = 9 for φ = 0.8; N = 200 000 gives ~3 % scatter
    rng = np.random.default_rng(5)
    phi, N = 0.8, 200_000
    from scipy.signal import lfilter
    x = lfilter([1.0], [1.0, -phi], rng.standard_normal(N))
    assert scores.integrated_autocorr_time(x) == pytest.approx(9.0, rel=0.1)


def test_nees_of_consistent_white_errors_is_in_band():
    rng = np.random.default_rng(11)
    P = np.array([[2.0, 0.3], [0.3, 0.5]])
    e = rng.multivariate_normal([0, 0], P, size=4000)
    s = scores.nees_score(error=e, P=P)
    assert s["dof"] == 2 and s["in_band"]
    assert s["fraction_in_sample_band"] == pytest.approx(0.95, abs=0.02)  # binomial SE 0.0034 at N = 4000
    s2 = scores.nees_score(error=2.0 * e, P=P)  # errors twice the claimed σ: NEES ≈ 8
    assert not s2["in_band"] and s2["mean"] == pytest.approx(8.0, rel=0.1)


def test_horizon_interpolates_and_handles_edges():
    """The one horizon helper (shipcast.measures): linear interpolation, inf beyond the grid, tau[0] when the
    curve starts above, NaN (unknown) when the point before the crossing is NaN, and a threshold ≤ 0 is an
    error naming it."""
    tau = np.array([0.0, 1.0, 2.0, 3.0])
    assert horizon_at(tau, np.array([0.0, 0.1, 0.3, 0.5]), 0.25) == pytest.approx(1.75)
    assert horizon_at(tau, np.array([0.0, 0.1, 0.2, 0.2]), 0.25) == math.inf
    assert horizon_at(tau, np.array([0.3, 0.4, 0.5, 0.6]), 0.25) == 0.0
    assert math.isnan(horizon_at(tau, np.array([0.0, np.nan, 0.3, 0.5]), 0.25))
    with pytest.raises(MeasureError, match=r"threshold must be > 0.*-0\.5"):
        horizon_at(tau, tau, -0.5)


def test_chi2_mean_band_is_the_exact_band_of_a_mean_of_chi2_values():
    """N·mean of N independent χ²(d) values is χ²(N·d): for d = 2 it is a Gamma(N, 2) sum, so the band is the
    Gamma quantiles / N (an independent reference: scipy.stats.gamma); fractional N_eff passes through."""
    from scipy.stats import gamma
    lo, hi = chi2_mean_band(dof=2, n_samples=50)
    assert lo == pytest.approx(gamma.ppf(0.025, 50, scale=2.0) / 50, rel=1e-12)
    assert hi == pytest.approx(gamma.ppf(0.975, 50, scale=2.0) / 50, rel=1e-12)
    lo2, hi2 = chi2_mean_band(dof=2.0, n_samples=50.5)
    assert lo < lo2 < 2.0 < hi2 < hi
    with pytest.raises(MeasureError, match=r"n_samples=0"):
        chi2_mean_band(dof=2, n_samples=0)


def test_landing_window_flags_and_scores():
    z = np.array([0.1, 0.1, 2.0, 0.1, 0.1, 0.1, 0.1])
    np.testing.assert_array_equal(scores.landing_window_flags(z, threshold=1.0, window=2),
                                  [True, False, False, True, True, True])
    # a perfect predictor (the truth itself) is always right
    W = 2
    pred = np.stack([np.r_[z[j:], np.full(j, 0.0)] for j in range(W)], axis=1)
    s = scores.landing_window_scores(truth=z, predicted=pred, threshold=1.0, valid=np.ones(len(z), bool))
    assert s["accuracy"] == 1.0 and s["false_safe"] == 0.0
    # a predictor that always says "calm" is wrong exactly where the truth is not safe
    s = scores.landing_window_scores(truth=z, predicted=np.zeros((len(z), W)), threshold=1.0,
                                     valid=np.ones(len(z), bool))
    assert s["false_safe"] == pytest.approx(2 / 6) and s["accuracy"] == pytest.approx(4 / 6)


def test_landing_margin_trades_false_safe_for_calls():
    """Gaussian deck motion, a predictor that knows the truth up to N(0, σ²) errors: a flag on the
    mean alone is wrong "safe" often; a k-σ margin makes a false "safe" at an instant rarer than
    Φ(−k) of the calls it makes, and calls fewer windows safe."""
    from scipy.stats import norm

    rng = np.random.default_rng(11)
    N, sig = 200_000, 0.4
    z = rng.standard_normal(N) * 0.8
    pred = (z + sig * rng.standard_normal(N))[:, None]  # W = 1: one instant
    kw = dict(truth=z, predicted=pred, threshold=1.0, valid=np.ones(N, bool), sigma=np.array([sig]))
    s0, s1, s2 = (scores.landing_window_scores(margin=k, **kw) for k in (0.0, 1.0, 2.0))
    assert s0["false_safe"] > s1["false_safe"] > s2["false_safe"]
    assert s0["predicted_safe_rate"] > s1["predicted_safe_rate"] > s2["predicted_safe_rate"] > 0
    for k, s_ in ((1.0, s1), (2.0, s2)):
        # P(unsafe | called safe) <= Φ(−k) (the truth lies beyond |ẑ| + kσ with probability <= Φ(−k)); 5 SE slack
        p = s_["false_safe"] / s_["predicted_safe_rate"]
        n_called = s_["predicted_safe_rate"] * N
        assert p <= norm.cdf(-k) + 5 * math.sqrt(norm.cdf(-k) / n_called), (k, p)
    with pytest.raises(ValueError, match="margin > 0 needs sigma"):
        scores.landing_window_scores(truth=z, predicted=pred, threshold=1.0, valid=np.ones(N, bool), margin=1.0)


def test_estimation_scores_ratio():
    rng = np.random.default_rng(2)
    truth = rng.standard_normal((20000, 1))
    est = truth + 0.5 * rng.standard_normal((20000, 1))
    s = scores.estimation_scores(truth=truth, estimate=est, sigma=np.array([0.5]), names=["heave"])
    assert s["heave"]["ratio"] == pytest.approx(1.0, abs=0.02)  # SE 1/√(2N) = 0.005
    with pytest.raises(ValueError, match=r"must both be \(N, 1\)"):
        scores.estimation_scores(truth=truth, estimate=est[:10], sigma=np.array([0.5]), names=["heave"])


def _prediction_curves_reference(*, x_hat, C, truth, phis, lags, valid, truth_rms):
    """The definition, literally: for each horizon, every valid issue time k with k + lag < N."""
    N = len(x_hat)
    out = np.empty((len(lags), C.shape[0]))
    for j, lag in enumerate(lags):
        ks = [i for i in np.flatnonzero(valid) if i + lag < N]
        err = np.array([C @ phis[j] @ x_hat[i] - truth[i + lag] for i in ks]).reshape(len(ks), C.shape[0])
        out[j] = np.sqrt(np.nanmean(err**2, axis=0)) / truth_rms
    return out


@pytest.mark.parametrize("window", ["contiguous", "scattered"])
def test_prediction_curves_match_the_definition(window, monkeypatch):
    """Blocked prediction curves == the per-sample definition: unsorted lags, lags longer than the record,
    a gappy scoring window, NaN truth samples, and blocks of one horizon as well as one block for all."""
    rng = np.random.default_rng(7)
    N, n, k = 400, 4, 2
    x_hat = rng.standard_normal((N, n))
    C = rng.standard_normal((k, n))
    truth = rng.standard_normal((N, k))
    truth[[50, 51, 300], 1] = np.nan
    lags = np.array([0, 7, 3, 120, 25, 399, 500])
    phis = rng.standard_normal((len(lags), n, n)) * 0.5
    valid = np.arange(N) >= 40 if window == "contiguous" else rng.random(N) > 0.4
    rms = np.array([0.9, 1.3])
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the reference's empty mean for the last lag
        ref = _prediction_curves_reference(x_hat=x_hat, C=C, truth=truth, phis=phis, lags=lags, valid=valid,
                                           truth_rms=rms)
    for block_bytes in (1.0, 1e9):
        monkeypatch.setattr(scores, "_PRED_BLOCK_BYTES", block_bytes)
        got = scores.prediction_curves(x_hat=x_hat, C=C, truth=truth, phis=phis, lags=lags, valid=valid,
                                       truth_rms=rms)
        np.testing.assert_allclose(got[:-1], ref[:-1], rtol=1e-12)
        assert np.all(np.isnan(got[-1]))  # lag beyond the record: nothing to score
