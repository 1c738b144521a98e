"""identify_bounds: the exact prediction error of a wrong model's steady Kalman predictor (against the
report's predictor and against a simulation), the Whittle Fisher information (information equality, the
invariant directions), the random periodogram's law, and the bound's seeding and errors.  The full-size
bound is bench/identified_bound.py (notes/measured_motions.md)."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.estimation import Predictor, design_discrete, report_noise, simulate_sampled
from shipcast.estimation.identify import modes as I
from shipcast.estimation.identify import bounds as IB
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.protocol import EstimatorContext
from shipcast.models import build_model
from shipcast.units import DEG, FT

DT = 1.0
H = np.array([2.0, 5.0])


def _theta(par):
    """Hand-set parameters (lightly damped mode at 0.5 rad/s, a broad one at 0.9 rad/s, shaping at 0.7)."""
    rng = np.random.default_rng(7)
    th = 0.4 * rng.standard_normal(par.size)
    m = par.m
    th[:m] = np.log(np.linspace(0.5, 0.9, m))
    th[m:2 * m] = np.log(np.linspace(0.05, 0.25, m))
    th[3 * m], th[3 * m + 1] = np.log(0.7), np.log(0.4)
    o = np.cumsum((0,) + par.sizes)
    th[o[7]:o[8]] = np.log(0.2)  # sensor noise a fifth of each channel's scale²
    return th


@pytest.fixture(scope="module")
def small():
    par = I._Param(2, 2, 1, np.array([1.0, 0.5]))
    th = _theta(par)
    A, G, C, R = par.unpack(th)
    return par, th, IB.SampledSystem(A=A, G=G, C=C, R=R)


def test_the_true_model_as_model_is_the_reports_optimal_predictor():
    # independent reference: design_discrete (DARE) and Predictor.sigma (eq 80b) of the report's sway-roll-yaw
    # model; predictor_mse goes through the Stein equations of the (truth, filter) pair instead
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    ch = ("roll", "yaw")
    V = {c: report_noise("sway-roll-yaw")[c] for c in ch}
    truth = IB.SampledSystem.from_statespace(model, measured=ch, V=V, dt_s=DT)
    ref = Predictor(model, tau=H, outputs=ch).sigma(design_discrete(model, measured=ch, V=V, dt=DT).P_post) ** 2
    np.testing.assert_allclose(IB.predictor_mse(truth, truth, dt_s=DT, horizons_s=H), ref, rtol=1e-9)
    np.testing.assert_allclose(IB.optimal_predictor_mse(truth, dt_s=DT, horizons_s=H), ref, rtol=1e-9)


def test_a_wrong_models_exact_error_matches_a_simulation(small):
    # the reference: the identified estimator's own filter and predictor (ModelFilter, time-varying, converged)
    # run on a simulated record of the truth; the wrong model has other modes and a mean offset
    par, th, truth = small
    th_w = th.copy()
    th_w[0] += 0.08  # the first mode 8 % off in frequency
    th_w[2] += 0.3  # and more damped
    A, G, C, R = par.unpack(th_w)
    mean_w = np.array([0.05, -0.02])
    wrong = IB.SampledSystem(A=A, G=G, C=C, R=R, mean=mean_w)
    exact = IB.predictor_mse(truth, wrong, dt_s=DT, horizons_s=H)
    assert np.all(exact > 1.05 * IB.optimal_predictor_mse(truth, dt_s=DT, horizons_s=H))  # a test that can fail
    n = 40000
    ss = I.IdentifiedModel(channels=("a", "b"), A=truth.A, G=truth.G, C=truth.C, omega_rad_s=np.ones(2),
                           zeta=np.ones(2), shaping_omega_rad_s=1.0, shaping_zeta=1.0, R=truth.R, mean=np.zeros(2),
                           dt_fit_s=DT, loglik=0.0, n_params=0, n_samples=0, bic=0.0, theta=th, n_noises=1).statespace()
    rec = simulate_sampled(ss, dt=DT, n_steps=n, rng=np.random.default_rng(5), measured=("a", "b"),
                           V={"a": truth.R[0] * DT, "b": truth.R[1] * DT})
    model = I.IdentifiedModel(channels=("a", "b"), A=A, G=G, C=C, omega_rad_s=np.ones(2), zeta=np.ones(2),
                              shaping_omega_rad_s=1.0, shaping_zeta=1.0, R=R, mean=mean_w, dt_fit_s=DT, loglik=0.0,
                              n_params=0, n_samples=0, bic=0.0, theta=th_w, n_noises=1)
    est = IdentifiedEstimator(model=model)
    est.start(EstimatorContext(channels=("a", "b"), channel_units={}, noise_variance={}, dt_s=DT, outputs=("a", "b"),
                               group="identified", speed_m_s=0.0), rng=np.random.default_rng(0))
    pm = np.empty((n, H.size, 2))
    for k in range(n):
        est.update(rec.t[k], rec.z[k])
        pm[k] = est.predict(H).mean
    warm = 500  # the filter's covariance has converged (slowest pole e^{-ζωt}: 1/(0.05·0.5) = 40 s)
    for h, tau in enumerate(H):
        s = int(tau / DT)
        e2 = (rec.y[warm + s:] - pm[warm:n - s, h]) ** 2
        # SE of the mean of a correlated series by batch means (batches of 400 s ≫ the errors' correlation time)
        b = e2[:(e2.shape[0] // 400) * 400].reshape(-1, 400, 2).mean(axis=1)
        se = b.std(axis=0, ddof=1) / np.sqrt(b.shape[0])
        assert np.all(np.abs(e2.mean(axis=0) - exact[h]) < 4 * se), (tau, e2.mean(axis=0), exact[h], se)


def test_fisher_information_equals_the_expected_hessian_at_the_truth(small):
    # information equality: where the model is the truth, E[∇² nll] = J = Cov(score); H comes from the
    # analytic gradient by differences, J and K from ∂S by differences: they agree to the differences' O(h²)
    par, th, truth = small
    spec = IB.expected_spectrum(truth, IB.frequency_grid(400, 2, DT), DT)
    info = IB.whittle_information(par, th, dt_s=DT, spec_true=spec)
    scale = np.abs(info.H).max()
    np.testing.assert_allclose(info.J, info.H, rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(info.K, info.J, rtol=0, atol=1e-8 * scale)
    # the per-mode scalings leave the spectrum unchanged: J vanishes along them (and only along them)
    assert np.abs(info.null.T @ info.J @ info.null).max() < 1e-6 * scale
    assert np.linalg.eigvalsh(info.basis.T @ info.J @ info.basis).min() > 1e-6 * scale
    assert info.basis.shape[1] == par.n_free == par.size - par.m  # what the information criteria count
    # ... and the prediction error with them: mode 0's input gains × 1.3, its output columns / 1.3
    o = np.cumsum((0,) + par.sizes)
    moved_th = th.copy()
    moved_th[o[2]] *= 1.3
    moved_th[o[6]:o[6] + par.q] *= 1.3
    c = moved_th[o[5]:o[6]].reshape(par.p, par.n)
    c[:, 2:4] /= 1.3
    A, G, C, R = par.unpack(moved_th)
    moved = IB.SampledSystem(A=A, G=G, C=C, R=R)
    np.testing.assert_allclose(IB.predictor_mse(truth, moved, dt_s=DT, horizons_s=H),
                               IB.optimal_predictor_mse(truth, dt_s=DT, horizons_s=H), rtol=1e-8)
    # the covariance scales as 1/N
    np.testing.assert_allclose(info.cov_for(800), 0.5 * info.cov, rtol=1e-12)


@pytest.mark.slow
def test_the_local_bound_is_the_mean_of_gaussian_draws_for_a_long_record(small):
    # for a long record (here 2e6 samples) the draws stay where the exact error is quadratic in θ, so the
    # second-order mean (local_excess_bound) and the Monte Carlo mean of ratio_draws agree within the Monte
    # Carlo's SE (the higher-order terms are O(1/N) relative: 0.4 % here, 40 % at 2e4 samples)
    par, th, truth = small
    spec = IB.expected_spectrum(truth, IB.frequency_grid(400, 2, DT), DT)
    info = IB.whittle_information(par, th, dt_s=DT, spec_true=spec)
    cov = info.cov_for(400 * 5000)
    local = IB.local_excess_bound(truth, par, th, cov, dt_s=DT, horizons_s=H)
    r = IB.ratio_draws(truth, par, th, cov, dt_s=DT, horizons_s=H, n_draws=400, rng=np.random.default_rng(3))
    excess = r ** 2 - 1.0
    se = excess.std(axis=0, ddof=1) / np.sqrt(excess.shape[0])
    assert np.all(local > 1.0)
    assert np.all(np.abs(excess.mean(axis=0) - (local - 1.0)) < 4 * se), (excess.mean(axis=0), local - 1.0, se)
    # the same call with the same seed gives the same bits (the promise of a passed Generator)
    five = IB.ratio_draws(truth, par, th, cov, dt_s=DT, horizons_s=H, n_draws=5, rng=np.random.default_rng(3))
    again = IB.ratio_draws(truth, par, th, cov, dt_s=DT, horizons_s=H, n_draws=5, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(again, five)
    # fewer draws from the same seed are the first draws: the same normal deviates, but the (n_draws, k) @ (k, k)
    # product that colours them may take another BLAS kernel for another n_draws, so they agree to round-off
    # (a few ulp of O(1) numbers; 1e-12 leaves 3 orders of margin), not bit for bit; a different draw would move
    # a ratio by about its excess, r - 1 ~ 1e-5, far outside it
    np.testing.assert_allclose(five, r[:5], rtol=1e-12, atol=0)
    assert np.all(np.abs(r[:5] - r[5:10]) > 1e-12)  # the tolerance separates draws


def test_random_periodograms_have_the_expected_spectrum(small):
    par, th, truth = small
    spec = IB.expected_spectrum(truth, IB.frequency_grid(256, 2, DT, max_points=20), DT)
    rng = np.random.default_rng(11)
    draws = np.stack([IB.periodogram_draw(spec, rng).I_sum for _ in range(200)])
    # each entry's mean over 200 complex-Wishart draws: SE = |S_ii S_jj|^½ √(w/200) per bin; 5 SE
    S = spec.I_sum / spec.weight[:, None, None]
    se = np.sqrt(np.abs(np.einsum("fi,fj->fij", np.einsum("fii->fi", S), np.einsum("fii->fi", S)))
                 * spec.weight[:, None, None] / 200)
    assert np.all(np.abs(draws.mean(axis=0) - spec.I_sum) < 5 * se)


def test_bad_inputs_are_named(small):
    par, th, truth = small
    with pytest.raises(IB.BoundError, match=r"bound: the system is not stable \(max Re pole 0\.1 1/s\)"):
        IB.SampledSystem(A=np.array([[0.1]]), G=np.ones((1, 1)), C=np.ones((1, 1)), R=np.ones(1))
    with pytest.raises(IB.BoundError, match=r"bound: rng must be a numpy.random.Generator, got int"):
        IB.ratio_draws(truth, par, th, np.eye(th.size), dt_s=DT, horizons_s=H, n_draws=1, rng=3)
    one = IB.SampledSystem(A=-np.eye(1), G=np.ones((1, 1)), C=np.ones((1, 1)), R=np.ones(1))
    with pytest.raises(IB.BoundError, match=r"bound: the model has 1 channels, the truth 2"):
        IB.predictor_mse(truth, one, dt_s=DT, horizons_s=H)
