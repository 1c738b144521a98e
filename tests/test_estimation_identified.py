"""The ``identified`` estimator: the Whittle likelihood and its gradient, the exact sampled spectrum, the
per-step exact discretisation at irregular stamps, causality, refits, errors, and (reduced) the accuracy
criteria of issue 13 against the true-model Kalman predictor (full size: bench/bench_identified.py)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from shipcast.estimation import Predictor, design_discrete, kf_predict, kf_update, report_noise, run_filter
from shipcast.estimation.identify import modes as I
from shipcast.estimation.identify import bounds as IB
from shipcast.estimation import simulate_sampled
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.protocol import EstimatorContext, EstimatorError
from shipcast.models import build_model
from shipcast.linear.statespace import van_loan
from shipcast.units import DEG, FT


def _ctx(channels, dt=1.0):
    return EstimatorContext(channels=tuple(channels), channel_units={}, noise_variance={}, dt_s=dt,
                            outputs=tuple(channels), group="sway-roll-yaw", speed_m_s=15.5 * FT)


def _theta(par, rng):
    th = 0.3 * rng.standard_normal(par.size)
    m = par.m
    th[:m] = np.log(np.linspace(0.4, 1.1, m))
    th[m:2 * m] = np.log(np.linspace(0.05, 0.3, m))
    th[3 * m], th[3 * m + 1] = np.log(0.6), np.log(0.4)
    return th


@pytest.fixture(scope="module")
def known_model():
    """An IdentifiedModel with hand-set parameters (2 modes, 2 channels), a model to simulate from."""
    rng = np.random.default_rng(3)
    par = I._Param(2, 2, 1, np.array([1.0, 0.5]))
    th = _theta(par, rng)
    A, G, C, R = par.unpack(th)
    return I.IdentifiedModel(channels=("roll", "yaw"), A=A, G=G, C=C, omega_rad_s=np.exp(th[:2]),
                             zeta=np.exp(th[2:4]), shaping_omega_rad_s=0.6, shaping_zeta=0.4, R=R,
                             mean=np.array([0.01, -0.02]), dt_fit_s=1.0, loglik=0.0, n_params=par.size,
                             n_samples=0, bic=0.0, theta=th, n_noises=1, notes={"scale": [1.0, 0.5]})


@pytest.mark.parametrize("p, m, near_coincident", [(3, 3, False), (2, 2, True), (1, 1, False)])
def test_whittle_gradient_equals_central_differences(p, m, near_coincident):
    rng = np.random.default_rng(p)
    spec = I._periodogram(rng.standard_normal((600, p)), 0.5, 2.0, 50)
    par = I._Param(m, p, 1, np.ones(p))
    th = _theta(par, rng)
    if near_coincident:  # a mode on the shaping pole: the batched-inverse path, not the eigenbasis one
        th[0], th[m], th[3 * m], th[3 * m + 1] = np.log(0.6), np.log(0.4), np.log(0.6), np.log(0.4)
    A, G, C, R = par.unpack(th)
    ev = I._model_eval(A, G, C, R, 0.5, spec.theta)
    assert (ev.T is not None) == near_coincident
    nll, dC, dG, dR, gPhi, Psi = I._nll_and_grad(ev, spec, A, G, 0.5)
    g = par.grad(th, dC, dG, dR, R)
    g[:par.n_a] = I._a_gradient(par.directions(th), A, G, 0.5, gPhi, Psi)

    def f(t):
        A, G, C, R = par.unpack(t)
        return I.whittle_nll(I._model_spectrum(A, G, C, R, 0.5, spec.theta), spec)

    h = 1e-6
    k = np.arange(par.size)  # every parameter: those of A (ω, ζ, κ, shaping) through dΦ, dQd, and the rest
    num = np.array([(f(th + h * np.eye(par.size)[i]) - f(th - h * np.eye(par.size)[i])) / (2 * h) for i in k])
    # central differences are accurate to ~h² f''' + eps·f/h ≈ 1e-12·1e3/1e-6 ≈ 1e-6 of these sums of ~300 bins
    np.testing.assert_allclose(g[k], num, rtol=1e-5, atol=1e-5 * np.abs(num).max())
    assert nll == pytest.approx(f(th), rel=1e-12)
    # the Daleckii–Krein path for dΦ, dQd against scipy's expm_frechet (its fallback), forced here
    g_ref = I._a_gradient(par.directions(th), A, G, 0.5, gPhi, Psi, cond_max=0.0)
    np.testing.assert_allclose(g[:par.n_a], g_ref, rtol=1e-7, atol=1e-9 * np.abs(g_ref).max())


def test_model_spectrum_is_the_fourier_sum_of_the_sampled_autocovariance(known_model):
    # independent reference: Γ_h = C Φ^h X Cᵀ (h ≥ 0) from scipy's Lyapunov solver and van_loan, summed
    A, G, C, R = known_model.A, known_model.G, known_model.C, known_model.R
    dt = 1.0
    Phi, _ = van_loan(A, G @ G.T, dt)
    X = sla.solve_continuous_lyapunov(A, -G @ G.T)
    theta = np.array([0.1, 0.45, 1.3])
    S_ref = np.zeros((3, 2, 2), dtype=complex)
    Ph = np.eye(A.shape[0])
    for h in range(3000):  # the slowest pole decays as e^{-ζωt}: 3000 s leaves < 1e-12
        Gam = C @ Ph @ X @ C.T
        S_ref += Gam[None] * np.exp(-1j * theta * h)[:, None, None]
        if h:
            S_ref += Gam.T[None] * np.exp(1j * theta * h)[:, None, None]
        Ph = Ph @ Phi
    S_ref += np.diag(R)[None]
    S = I._model_spectrum(A, G, C, R, dt, theta)
    np.testing.assert_allclose(S, S_ref, rtol=1e-9, atol=1e-12 * np.abs(S_ref).max())


def test_irregular_stamps_use_the_exact_discretisation_of_each_step(known_model):
    # reference: the pure core (kf_predict/kf_update) with van_loan of every step's own Δt, no cache
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.5, 1.5, 60))
    z = 0.3 * rng.standard_normal((60, 2))
    z[7, 0] = np.nan
    z[20] = np.nan
    est = IdentifiedEstimator(model=known_model)
    est.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    f = est.filter
    x, P = np.zeros(f.n), f.X.copy()
    for k in range(t.size):
        e = est.update(t[k], z[k])
        if k:
            Phi, Qd = van_loan(known_model.A, known_model.G @ known_model.G.T, t[k] - t[k - 1])
            x, P = kf_predict(x, P, Phi, Qd)
        u = kf_update(x, P, z[k] - known_model.mean, known_model.C, np.diag(known_model.R))
        x, P = u.x, u.P
        # Δt is rounded to 1 µs in the cache: one step's state differs by ≤ |ẋ|·5e-7 s ≈ ‖A‖·|x|·5e-7
        # (‖A‖ ≈ 1.3 1/s, |x| ≤ 0.3 here: 2e-7), and the filter does not amplify it
        atol = 5e-7 * np.abs(known_model.A).sum(axis=1).max() * np.abs(x).max()
        np.testing.assert_allclose(est.filter.x, x, rtol=0, atol=atol)
        np.testing.assert_allclose(e.mean, known_model.C @ x + known_model.mean, rtol=0,
                                   atol=atol * np.abs(known_model.C).sum(axis=1).max())
    assert len(f._disc) == t.size - 1  # every jittered Δt its own discretisation
    # a regular record: one discretisation, reused
    est.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    for k in range(30):
        est.update(0.5 * k, z[k])
    assert len(est.filter._disc) == 1


def test_the_steady_state_path_equals_the_general_recursion(known_model):
    # the general path (steady_rtol = 0: the covariance recursion every step) is the reference; a regular record
    # with dropouts (one channel, then both) leaves and re-enters the steady state
    from shipcast.estimation.identify.identified import ModelFilter
    rng = np.random.default_rng(12)
    n = 4000  # the slowest, weakly observed mode (ζω = 0.02 1/s) needs ~1500 s for P to settle to 1e-13
    z = 0.3 * rng.standard_normal((n, 2))
    z[3000, 0] = np.nan
    z[3400:3403] = np.nan
    fast, ref = ModelFilter(known_model), ModelFilter(known_model, steady_rtol=0.0)
    engaged = 0
    for k in range(n):
        dt = 0.0 if k == 0 else 0.5
        n_fast, n_ref = fast.step(dt, z[k]), ref.step(dt, z[k])
        engaged += fast._steady is not None
        # P frozen once a step changes it by ≤ 1e-13 relative; the recursion contracts by ρ ≈ e^{-2ζωΔt} = 0.98
        # per step for the slowest mode, so P (and the gain) is within 1e-13/(1 − ρ) = 5e-12 relative; x sums
        # that gain error over the filter's memory, ≤ 1/(1 − ρ) = 50 steps: ≤ 2.5e-10 of |x|; 1e-9 leaves 4x
        np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=1e-9 * np.abs(ref.x).max())
        np.testing.assert_allclose(n_fast, n_ref, rtol=1e-9, equal_nan=True)
    np.testing.assert_allclose(fast.P, ref.P, rtol=1e-10, atol=0)
    assert engaged > 1000  # the fast path did serve the later steps, and left it at the dropouts
    assert ref._steady is None


def test_forecast_sigma_is_the_closed_form_predictor(known_model):
    # the forecast equals shipcast's Predictor (eq 80b: P0 = the filter's covariance) on the same state
    est = IdentifiedEstimator(model=known_model)
    est.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for k in range(50):
        est.update(float(k), 0.2 * rng.standard_normal(2))
    fc = est.predict(np.array([2.0, 5.0, 10.0]))
    pr = Predictor(known_model.statespace(), tau=[2.0, 5.0, 10.0])
    np.testing.assert_allclose(fc.mean, pr.predict(est.filter.x) + known_model.mean, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(fc.sigma, pr.sigma(est.filter.P), rtol=1e-8)


def _sim_log(dt, channels, n, seed):
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    V = {c: report_noise("sway-roll-yaw")[c] for c in channels}
    rec = simulate_sampled(model, dt=dt, n_steps=n, rng=np.random.default_rng(seed), measured=channels, V=V)
    return model, V, rec


@pytest.fixture(scope="module")
def one_hz_run():
    """1 Hz, roll and yaw, 20 min to fit, 20 min scored (reduced from the issue's 30 min + 1 h)."""
    dt, channels, n_fit, n_score = 1.0, ("roll", "yaw"), 1200, 1200
    model, V, rec = _sim_log(dt, channels, n_fit + n_score, seed=11)
    est = IdentifiedEstimator(fit_until=n_fit * dt, max_modes=3, structure="modes")
    est.start(_ctx(channels, dt), rng=np.random.default_rng(0))
    H = np.array([2.0, 5.0, 10.0])
    pm = np.full((rec.t.size, 3, 2), np.nan)
    ps = np.full_like(pm, np.nan)
    for k in range(rec.t.size):
        est.update(rec.t[k], rec.z[k])
        fc = est.predict(H)
        pm[k], ps[k] = fc.mean, fc.sigma
    return dict(dt=dt, channels=channels, n_fit=n_fit, model=model, V=V, rec=rec, est=est, pm=pm, ps=ps, H=H)


def _ratios_and_coverage(r):
    """{horizon: (RMS error ratio to the true model's Kalman predictor (k,), 95 % coverage of the log (k,))}."""
    rec, model, channels, n_fit, H = r["rec"], r["model"], r["channels"], r["n_fit"], r["H"]
    d = design_discrete(model, measured=channels, V=r["V"], dt=r["dt"])
    fr = run_filter(d, rec.z, mode="steady")
    pm_true = Predictor(model, tau=H, outputs=channels).predict(fr.x)
    y = rec.y[:, [model.output_names.index(c) for c in channels]]
    R_id = r["est"].model.R
    out = {}
    for h, tau in enumerate(H):
        s = int(tau)
        e_true = y[n_fit + s:] - pm_true[n_fit:rec.t.size - s, h]
        e_id = y[n_fit + s:] - r["pm"][n_fit:rec.t.size - s, h]
        ratio = np.sqrt((e_id ** 2).mean(0) / (e_true ** 2).mean(0))
        ez = rec.z[n_fit + s:] - r["pm"][n_fit:rec.t.size - s, h]
        cover = (np.abs(ez) <= 1.959964 * np.sqrt(r["ps"][n_fit:rec.t.size - s, h] ** 2 + R_id)).mean(0)
        out[tau] = (ratio, cover)
    return out


@pytest.mark.slow
def test_identified_predicts_nearly_as_well_as_the_true_model(one_hz_run):
    r = one_hz_run
    assert np.all(np.isnan(r["pm"][:r["n_fit"]]))  # nothing before the fit: ready_after_s = fit_until
    for tau, (ratio, cover) in _ratios_and_coverage(r).items():
        # roll at every horizon, yaw at 10 s (yaw at 2 and 5 s: the known gap below).  The bar is
        # 5 % with 30 min to fit (bench/bench_identified.py); with 20 min the parameter-estimation excess
        # grows as 1/N (Akaike's FPE: MSE (1 + k/N), k ≈ 25, N = 1200 → ~1 % in RMS) and the paired ratio
        # over 1200 correlated samples has an SE of ~2 %: 10 % is 3 SE above 1.04
        assert ratio[0] < 1.10, (tau, ratio)
        if tau == 10.0:
            assert ratio[1] < 1.10, (tau, ratio)
        # binomial SE of a 95 % coverage over ~1200 samples whose errors are correlated over ~τ s:
        # N_eff ≈ 1200/τ_c ≥ 200 → SE ≤ 1.5 %; 3 SE around 95 %
        assert np.all((cover > 0.905) & (cover < 0.995)), (tau, cover)


@pytest.mark.xfail(strict=True, reason="information limit (bench/identified_bound.py, notes/measured_motions.md): "
                                       "yaw's signal is below its sensor noise per sample; the maximum-likelihood "
                                       "fit of this model class from 30 min predicts yaw 2 s ahead with a median "
                                       "error ratio of 1.18 at 10 Hz (none of 40 periodogram-bootstrap fits within "
                                       "5 %) and 1.08 at 1 Hz (7 % within), the local Cramer-Rao bound carried to "
                                       "the prediction error 1.18 / 1.10; with 20 min here the excess is 1.5x larger")
def test_identified_yaw_at_2s_and_5s_within_10_percent_of_the_true_model(one_hz_run):
    res = _ratios_and_coverage(one_hz_run)
    assert res[2.0][0][1] < 1.10 and res[5.0][0][1] < 1.10


@pytest.mark.slow
def test_identified_is_causal_and_ready_after_fit_until():
    # the same record with every sample after k0 replaced: all outputs up to k0 are bit-identical
    dt, n_fit = 1.0, 600
    _, _, rec = _sim_log(dt, ("roll",), n_fit + 40, seed=5)
    k0 = n_fit + 20
    runs = []
    for z in (rec.z, np.where(np.arange(rec.t.size)[:, None] > k0, 0.0, rec.z)):
        est = IdentifiedEstimator(fit_until=n_fit * dt, max_modes=1, maxiter=60, structure="modes")
        info = est.start(_ctx(("roll",), dt), rng=np.random.default_rng(0))
        assert info.ready_after_s == n_fit * dt and info.has_sigma
        out = []
        for k in range(rec.t.size):
            e = est.update(rec.t[k], z[k])
            f = est.predict(np.array([2.0, 5.0]))
            out.append(np.concatenate([e.mean, e.sigma, f.mean.ravel(), f.sigma.ravel()]))
        runs.append(np.array(out))
    assert np.all(np.isnan(runs[0][:n_fit - 1]))
    assert np.all(np.isfinite(runs[0][n_fit:]))
    assert np.array_equal(runs[0][:k0 + 1], runs[1][:k0 + 1], equal_nan=True)
    assert not np.array_equal(runs[0][k0 + 1:], runs[1][k0 + 1:])


@pytest.mark.slow
def test_sliding_refit_uses_the_window_and_keeps_running(known_model):
    rng = np.random.default_rng(4)
    rec = known_model.statespace()
    from shipcast.estimation import simulate_sampled as sim
    s = sim(rec, dt=1.0, n_steps=3000, rng=rng, measured=("roll", "yaw"), V={"roll": 1e-3, "yaw": 1e-3})
    est = IdentifiedEstimator(model=known_model, refit_every=600, fit_window=300, maxiter=30)
    est.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    for k in range(3000):
        e = est.update(s.t[k], s.z[k])
        assert np.all(np.isfinite(e.mean))
    assert [f["t_s"] for f in est.fits] == [600.0, 1200.0, 1800.0, 2400.0]
    # the buffer holds the sliding window, not the record: it never grew past its first allocation
    assert est._bt.size == 1024 and est._bn <= 1024


@pytest.mark.parametrize("kwargs, match", [
    ({"fit_until": -5}, r"estimator 'identified': fit_until must be > 0 s, got -5"),
    ({"fit_until": "ten minutes"}, r"estimator 'identified': fit_until: cannot parse 'ten minutes' as a time"),
    ({"criterion": "hqc", "structure": "modes"}, r"criterion must be 'bic', 'aic' or 'holdout', got 'hqc'"),
    ({"max_modes": 0, "structure": "modes"}, r"max_modes must be >= 1, got 0"),
    ({"n_starts": 0, "structure": "modes"}, r"n_starts must be >= 1, got 0"),
    ({"refit_order": "shrink"}, r"refit_order must be 'keep' or 'grow', got 'shrink'"),
])
def test_bad_parameters_are_named(kwargs, match):
    with pytest.raises(EstimatorError, match=match):
        IdentifiedEstimator(**kwargs)


def test_outputs_that_are_not_channels_are_refused():
    ctx = EstimatorContext(channels=("roll.vel",), channel_units={}, noise_variance={}, dt_s=0.1, outputs=("roll",),
                           group="sway-roll-yaw", speed_m_s=0.0)
    with pytest.raises(EstimatorError, match=r"none of the outputs \['roll'\] is a measured channel"):
        IdentifiedEstimator().start(ctx, rng=np.random.default_rng(0))


def test_identification_refuses_a_constant_channel():
    t = np.arange(100.0)
    z = np.column_stack([np.sin(0.5 * t), np.ones(100)])
    with pytest.raises(I.IdentificationError, match=r"channel\(s\) \['yaw'\] are constant in the fitting window"):
        I.identify_modes(t, z, channels=("roll", "yaw"))


def test_new_mode_starts_are_the_largest_excess_then_distinct_peaks():
    w = np.linspace(0.1, 2.0, 381)  # 0.005 rad/s steps
    bump = lambda c, h: h * np.exp(-((w - c) / 0.03) ** 2)  # noqa: E731
    ratio = bump(0.5, 1.0) + bump(1.2, 0.6) + bump(1.3, 0.3) + bump(1.8, 0.2)
    starts = I._new_mode_starts(w, ratio, 4)
    assert starts[0] == (pytest.approx(0.5, abs=0.005), 0.05)  # a missed resonance first
    assert starts[1] == (starts[0][0], 0.25)  # then the same place, broad
    # then the next local maxima 15 % or more away in frequency: 1.2, not 1.3 (within 15 % of 1.2), then 1.8
    assert [round(x, 2) for x, _ in starts[2:]] == [1.2, 1.8] and all(z == 0.25 for _, z in starts[2:])
    assert I._new_mode_starts(w, ratio, 1) == starts[:1]


@pytest.mark.slow
def test_a_growing_refit_adds_the_mode_the_data_ask_for(known_model):
    # the log comes from a 2-mode model; a 1-mode model refitted with grow=True on it becomes 2 modes (AIC prefers
    # them by far: the second mode carries a fifth of the variance), with grow=False it stays at 1
    s = simulate_sampled(known_model.statespace(), dt=1.0, n_steps=3000, rng=np.random.default_rng(6),
                         measured=("roll", "yaw"), V={"roll": 1e-3, "yaw": 1e-3})
    one = I.identify_modes(s.t, s.z, channels=("roll", "yaw"), max_modes=1, maxiter=150)
    kept = I.identify_modes(s.t, s.z, channels=("roll", "yaw"), start=one, maxiter=150)
    grown = I.identify_modes(s.t, s.z, channels=("roll", "yaw"), start=one, grow=True, maxiter=150)
    assert one.n_modes == kept.n_modes == 1 and grown.n_modes == 2
    crit = grown.notes["criterion_by_order"]
    assert crit[2] < crit[1] - 10  # by more than AIC's fluctuation of a few units
    # and it predicts better: the exact 2-s error of each model's predictor on the true system
    truth = IB.SampledSystem(A=known_model.A, G=known_model.G, C=known_model.C, R=np.array([1e-3, 1e-3]))
    err = [IB.predictor_mse(truth, IB.SampledSystem.from_identified(m), dt_s=1.0, horizons_s=[2.0])[0]
           for m in (kept, grown)]
    assert np.all(err[1] < err[0]), err


@pytest.mark.parametrize("refit", [None, 1500.0])
def test_update_many_equals_the_per_sample_path(known_model, refit, monkeypatch):
    # the per-sample path (update + predict) is the reference; the record leaves and re-enters the steady state
    # at dropouts (one channel, then both), a 3-sample gap and an irregular stamp, and the batch is cut at
    # arbitrary points; with refit the sliding refits (and their buffer) run inside the batch
    rng = np.random.default_rng(21)
    n = 8000  # the slowest mode's P settles to the steady state's 1e-13 in ~3000 steps after the last dropout
    t = 0.5 * np.arange(n)
    t[1700] += 0.13
    keep = np.ones(n, bool)
    keep[[2200, 2201, 2202]] = False
    t = t[keep]
    z = 0.3 * rng.standard_normal((t.size, 2))
    z[1500, 0] = np.nan
    z[2500:2503] = np.nan
    h = np.array([0.0, 0.5, 2.0, 3.3, 10.0])
    kw = {} if refit is None else {"refit_every": refit, "fit_window": 300, "maxiter": 20}
    a = IdentifiedEstimator(model=known_model, **kw)
    a.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    ref = [np.empty((t.size, 2)), np.empty((t.size, 2)), np.empty((t.size, h.size, 2)), np.empty((t.size, h.size, 2)),
           np.empty(t.size)]
    for i in range(t.size):
        e, f = a.update(t[i], z[i]), a.predict(h)
        ref[0][i], ref[1][i], ref[2][i], ref[3][i], ref[4][i] = e.mean, e.sigma, f.mean, f.sigma, e.extras["nis"]
    from shipcast.estimation.identify.identified import ModelFilter
    served, run = [], ModelFilter.steady_run
    monkeypatch.setattr(ModelFilter, "steady_run", lambda self, Z_: served.append(len(Z_)) or run(self, Z_))
    b = IdentifiedEstimator(model=known_model, **kw)
    b.start(_ctx(("roll", "yaw")), rng=np.random.default_rng(0))
    parts = [b.update_many(t[i:j], z[i:j], h) for i, j in zip([0, 1, 900, 901, 2100, 6000], [1, 900, 901, 2100, 6000, t.size])]
    got = [np.concatenate([getattr(o, k) for o in parts]) for k in ("mean", "sigma", "pred_mean", "pred_sigma")]
    got.append(np.concatenate([o.extras["nis"] for o in parts]))
    assert b.filter.steady_key is not None and sum(served) > 1000  # the recurrence served the record's end
    # the recurrence sums the same products in another order: round-off, amplified at most by the filter's
    # memory (1/(1 − ρ) ≈ 50 steps for the slowest mode, ρ = e^{−2ζωΔt}): 1e-9 of the scale leaves a wide margin
    for r_, g_ in zip(ref, got):
        scale = np.nanmax(np.abs(r_))
        np.testing.assert_allclose(g_, r_, rtol=0, atol=1e-9 * scale)
        np.testing.assert_array_equal(np.isnan(g_), np.isnan(r_))
    if refit is not None:
        assert [f_["t_s"] for f_ in b.fits] == [f_["t_s"] for f_ in a.fits] and len(b.fits) == 2
