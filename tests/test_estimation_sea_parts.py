"""The parts of ``adaptive-kf`` through their own public interfaces (:mod:`shipcast.estimation.sea`): the config,
the sea model's transforms, the one filter, the covariance matcher, the integrity monitor, the identifier and its
buffer.  References: analytic results (a first-order state's stationary variance q/(2a); the Joseph update of the
pure core), the pure core itself (``kf_predict`` / ``kf_update``), and each part's per-sample form against its
vectorised one.  The estimator as a whole is tested in test_estimation_adaptive*.py."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shipcast.estimation import kf_predict, kf_update, report_noise, simulate_sampled
from shipcast.estimation.protocol import EstimatorError
from shipcast.estimation.sea.config import AdaptiveConfig
from shipcast.estimation.sea.estimator import AdaptiveKF
from shipcast.estimation.sea.filter import SeaFilter, SteadyDesign
from shipcast.estimation.sea.identifier import MeasurementBuffer
from shipcast.estimation.sea.integrity import SeaIntegrity
from shipcast.estimation.sea.matching import CovarianceMatcher
from shipcast.estimation.sea.model import SeaTheta, scale_systems, with_low_frequency, with_model_error
from shipcast.models import build_model

from estimation_helpers import random_model, sway_roll_yaw_context

DT = 0.1
U = 15.5 * 0.3048
DOFS = ("sway", "roll", "yaw")


# --------------------------------------------------------------------------- config
def test_config_is_frozen_normalised_and_names_bad_values():
    c = AdaptiveConfig.from_params({"window_s": 300, "short_test_s": 240})
    assert c.window_s == 300.0 and isinstance(c.window_s, float)
    assert c.post_change is True  # on with the short test unless given
    assert AdaptiveConfig().post_change is False
    assert AdaptiveConfig(second_system="True").second_system is True  # the command line's text
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.window_s = 1.0
    with pytest.raises(EstimatorError, match=r"params\.window_s must be > 0 s, got -1"):
        AdaptiveConfig(window_s=-1)
    with pytest.raises(EstimatorError, match=r"unknown params \['a', 'b'\]"):
        AdaptiveConfig.from_params({"a": 1, "b": 2})
    with pytest.raises(EstimatorError, match=r"wm_ratio must be > 1, got 1.0"):
        AdaptiveConfig(wm_ratio=1.0)


# --------------------------------------------------------------------------- the sea model's transforms
def _ocov(m):
    """The stationary covariance (3, 3) of the motions DOFS."""
    C = m.output_rows(DOFS)
    return C @ m.stationary_covariance() @ C.T


def _unit():
    return build_model("sway-roll-yaw", speed=U, heading=math.radians(45), hs=1.0, wm=0.72)


def test_scale_systems_multiplies_the_sea_intensity_by_hs_squared():
    """The stationary output covariance is linear in W: Hs = 3 m gives 9 times the unit model's (to the
    Lyapunov solver's round-off, 1e-9 relative)."""
    u = _unit()
    m = scale_systems(u, [3.0], [u.G.shape[1]])
    np.testing.assert_array_equal(m.W, u.W * 3.0 * 3.0)
    np.testing.assert_allclose(_ocov(m), 9.0 * _ocov(u), rtol=1e-9)


def test_model_error_and_low_frequency_transforms():
    """With q = 0 and q_lf = 0 the transforms add no variance (the same output covariance); a low-frequency
    state of intensity q and corner a adds q/(2a) to its DOF's variance (the Lyapunov equation of
    ẋ = −a x + w: −2a X + q = 0), and a model-error force input enters the DOF's force state."""
    u = _unit()
    dofs = ("sway", "yaw")
    zero = with_low_frequency(with_model_error(u, DOFS, np.zeros(3)), dofs, 0.02, np.zeros(2))
    assert zero.n_states == u.n_states + 2 and zero.G.shape[1] == u.G.shape[1] + 3 + 2
    np.testing.assert_allclose(_ocov(zero), _ocov(u), rtol=1e-9)
    q = 1e-4
    lf = with_low_frequency(u, dofs, 0.02, np.array([q, 0.0]))
    extra = _ocov(lf) - _ocov(u)
    assert extra[0, 0] == pytest.approx(q / (2 * 0.02), rel=1e-9)
    assert abs(extra[2, 2]) < 1e-12 * _ocov(u)[2, 2]
    me = with_model_error(u, DOFS, np.array([1.0, 0.0, 0.0]))
    col = me.G[:, u.G.shape[1]]
    assert col.sum() == 1.0 and me.state_names[int(np.argmax(col))] in ("sway.vel", "force.int_sway", "sway")


def test_sea_model_builds_the_filter_model_from_theta():
    est = AdaptiveKF()
    est.start(sway_roll_yaw_context(dt=DT, speed=U), rng=np.random.default_rng(0))
    sm = est.sea_model
    theta = SeaTheta(wm=0.72, phi=math.radians(45), hs=2.0, q=np.array([1e-3, 0.0, 0.0]), q_lf=np.zeros(len(sm.lf_dofs)))
    m = sm.filter_model(theta)
    assert m.meta["hs"] == 2.0 and m.meta["model_error_q"] == [1e-3, 0.0, 0.0]
    assert m.n_states == sm.unit(0.72, math.radians(45)).n_states + len(sm.lf_dofs)
    np.testing.assert_array_equal(m.W[:1, :1], sm.unit(0.72, math.radians(45)).W[:1, :1] * 4.0)


# --------------------------------------------------------------------------- the one filter
def _design(seed=0):
    rng = np.random.default_rng(seed)
    m = random_model(rng, n=6, q=2, k=3)
    theta = SeaTheta(wm=1.0, phi=1.0, hs=1.0, q=np.zeros(3), q_lf=np.zeros(0))
    d = SteadyDesign.build(theta, m, channels=("o0", "o1", "o2"), dofs=("o0", "o1"),
                           noise_variance=np.array([0.05, 0.1, 0.2]), dt_s=DT)
    V = {"o0": 0.05 * DT, "o1": 0.1 * DT, "o2": 0.2 * DT}
    z = simulate_sampled(m, dt=DT, n_steps=600, rng=rng, measured=("o0", "o1", "o2"), V=V).z
    return d, z


def test_filter_update_is_the_pure_core_and_returns_to_the_steady_gain():
    """Off the steady gain each step is kf_predict + kf_update (bit for bit: the same functions and operands);
    the filter goes steady when its covariance has converged to the steady one, and a missing channel leaves it."""
    d, z = _design()
    f = SeaFilter(d)
    x, P = np.zeros(d.model.n_states), d.filt.X.copy()
    for k in range(30):
        xp, Pp = kf_predict(x, P, d.filt.Phi, d.filt.Qd) if k else (x, P)
        r = kf_update(xp, Pp, z[k], d.filt.H, d.filt.Rd)
        x, P = r.x, 0.5 * (r.P + r.P.T)
        nis, used, row, u2 = f.update(z[k], True)
        np.testing.assert_array_equal(f.x, x)
        if not f.steady:
            np.testing.assert_array_equal(f.P, P)
        assert nis == r.nis and u2 is None
    for k in range(30, 400):
        f.update(z[k], True)
    assert f.steady
    zk = z[400].copy()
    zk[1] = np.nan
    nis, used, row, u2 = f.update(zk, False)
    assert not f.steady and used.tolist() == [True, False, True] and np.isfinite(row).all()


def test_filter_run_equals_its_per_sample_update():
    """run (x̂ = F x̂ + K z) against update (x̂ = Φx̂ + K(z − HΦx̂)) on the steady gain: the same recursion in a
    different order of floating-point operations on a stable filter, 1e-9 of each quantity's scale."""
    d, z = _design(1)
    a, b = SeaFilter(d), SeaFilter(d)
    for f in (a, b):
        for k in range(300):
            f.update(z[k], True)
        f.redesign(d, z[:300])  # steady from here
    X, nis, u2 = b.run(z[300:])
    for k in range(300, z.shape[0]):
        n_k, _, _, u2_k = a.update(z[k], True)
        np.testing.assert_allclose(X[k - 300], a.x, rtol=0, atol=1e-9 * np.abs(X).max())
        assert n_k == pytest.approx(nis[k - 300], rel=1e-9)
        np.testing.assert_allclose(u2[k - 300], u2_k, rtol=1e-9, atol=1e-12)
    assert a.n_seen == b.n_seen


def test_redesign_refilters_and_gives_the_innovation_ratios():
    d, z = _design(2)
    f = SeaFilter(d)
    ratios, n0 = f.redesign(d, z[:240])
    assert f.steady and n0 == 120 and ratios.shape == (3,)
    # the design's own data: ν²/S averages 1 (120 samples: a 4-sigma band of √(2/120)·4 ≈ 0.5)
    assert np.all(np.abs(ratios - 1.0) < 4 * math.sqrt(2 / 120))
    assert f.redesign(d, z[:3]) is None  # too short for a restart


# --------------------------------------------------------------------------- the covariance matcher
def _matcher(**kw):
    args = dict(n_channels=2, alpha=0.01, matching="prior", matching_z=3.0, sigma_matching=True, matching_s=10.0,
                dof_channel=np.array([0, 1, -1]))
    return CovarianceMatcher(**{**args, **kw})


def test_matcher_push_many_is_the_ewma_in_any_blocks():
    """The EWMA by lfilter against the naive recursion r ← r + α(u − r) written here: the same sums in a different
    order, 1e-12; and pushed in blocks (of one, as the per-sample path does, and uneven) as in one call."""
    u2 = np.random.default_rng(4).chisquare(1, size=(500, 2))
    a, b = _matcher(), _matcher()
    R, Rm = b.push_many(u2)
    r = np.ones(2)
    for k in range(500):
        r = r + a.alpha * (u2[k] - r)
        np.testing.assert_allclose(R[k], r, rtol=1e-12)
        np.testing.assert_allclose(Rm[k], r, rtol=1e-12)
    for i0, i1 in ((0, 1), (1, 2), (2, 77), (77, 500)):
        Ra, _ = a.push_many(u2[i0:i1])
        np.testing.assert_allclose(Ra, R[i0:i1], rtol=1e-12)
    c, d = _matcher(), _matcher()  # a block of one is lfilter's first step, bit for bit
    np.testing.assert_array_equal(c.push_many(u2[:1])[0], d.push_many(u2[:2])[0][:1])


def test_matcher_inflation():
    m = _matcher()
    amp = np.array([1.0, 1.0])
    assert m.inflation(5.0, 50, amp).tolist() == [1.0, 1.0, 1.0]  # before matching_s
    m.restart(np.array([4.0, 1.0]), k0=0, n0=1e6)  # a large, certain excess on channel 0
    g = m.inflation(20.0, 10**6, amp)
    assert g[0] == pytest.approx(2.0) and g[1] == 1.0 and g[2] == 1.0  # λ = 1 + 3·1 = 4, σ × 2; DOF 2: no channel
    assert _matcher(matching="innovation").gain_of(np.array([1.5, 0.5]), amp).tolist() == [1.5, 0.5]
    assert _matcher(sigma_matching=False).inflation(20.0, 10, amp).tolist() == [1.0, 1.0, 1.0]


# --------------------------------------------------------------------------- the integrity monitor
def test_integrity_many_equals_one_at_a_time_and_the_alarms():
    rng = np.random.default_rng(5)
    nis = rng.chisquare(2, size=400)
    nis[200:260] *= 5  # a burst: the window test
    R = 1.0 + np.zeros((400, 2))
    R[300:340, 1] = 1.2  # the channel test: above 1 + 0.1 ...
    R[340:360, 1] = 1.07  # ... held above 1 + 0.05 (hysteresis) ...
    R[360:, 1] = 1.02  # ... cleared below it
    t = np.arange(400) * 1.0
    kw = dict(window=20, n_channels=2, threshold=2.0, channel_threshold=0.1, matching_s=100.0, model_error_lr=100.0)
    a, b = SeaIntegrity(**kw), SeaIntegrity(**kw)
    flags, ratios = b.push_many(nis, None, R, t, 0.0)
    one = [a.push_many(nis[k:k + 1], None, R[k:k + 1], t[k:k + 1], 0.0) for k in range(400)]
    assert flags.tolist() == [g[0] for g, _ in one] and ratios == [r[0] for _, r in one]
    assert flags[230] == 1.0 and flags[150] == 0.0
    assert flags[310] == 1.0 and flags[350] == 1.0 and flags[390] == 0.0
    assert SeaIntegrity(**kw).push_many(np.ones(1), None, np.ones((1, 2)), np.zeros(1), 150.0)[0][0]  # model error


# --------------------------------------------------------------------------- the identifier and its buffer
def test_buffer_window_is_the_last_samples_oldest_first():
    buf = MeasurementBuffer(5, 1)
    for k in range(7):
        buf.push(np.array([k]))
    buf.push_many(np.array([[7.0], [8.0]]))
    assert buf.window()[:, 0].tolist() == [4, 5, 6, 7, 8] and buf.window(2)[:, 0].tolist() == [7, 8]
    buf.clear()  # after a gap past the memory: only the rows pushed since are data
    buf.push_many(np.array([[9.0], [10.0]]))
    assert buf.window()[:, 0].tolist() == [9, 10] and buf.window(5)[:, 0].tolist() == [9, 10] and buf.n_seen == 11


def test_identifier_fit_finds_the_sea_within_its_bounds():
    """fit on 10 min of the report's model at ωm 0.72 rad/s, Hs 3 m, 45°, against the default guess: it asks for
    a redesign, and each estimate is within 4 of its Cramér–Rao bounds of the truth (the bounds' calibration
    against the spread over seeds is measured in bench/bench_adaptive.py)."""
    m = build_model("sway-roll-yaw", speed=U, heading=math.radians(45), hs=3.0, wm=0.72)
    z = simulate_sampled(m, dt=DT, n_steps=6000, rng=np.random.default_rng(11), measured=DOFS,
                         V=report_noise("sway-roll-yaw")).z
    est = AdaptiveKF()  # its identifier is called here, not through the estimator's update
    est.start(sway_roll_yaw_context(dt=DT, speed=U), rng=np.random.default_rng(0))
    ident = est.identifier
    buf = MeasurementBuffer(ident.n_window, 3)
    buf.push_many(z)
    fit = ident.fit(600.0, buf, est.filter.design.theta)
    assert fit.redesign and ident.n_fits == 1 and ident.next_fit == 600.0 + est.config.refit_s
    assert abs(fit.wm - 0.72) < 4 * fit.wm_sigma
    assert abs(fit.hs - 3.0) < 4 * fit.hs_sigma
    assert abs(fit.phi - math.radians(45)) < 4 * fit.phi_sigma
    assert ident.sea_extras(est.config.guess)["sea.wm"] == fit.wm


def test_the_estimator_is_composed_not_mixed_in():
    """AdaptiveKF has no project base class; it holds the parts as attributes after start."""
    assert AdaptiveKF.__bases__ == (object,)
    est = AdaptiveKF()
    est.start(sway_roll_yaw_context(dt=DT, speed=U), rng=np.random.default_rng(0))
    parts = (est.config, est.sea_model, est.identifier, est.buffer, est.filter, est.matcher, est.integrity)
    assert [type(p).__name__ for p in parts] == ["AdaptiveConfig", "SeaModel", "SeaIdentifier", "MeasurementBuffer",
                                                 "SeaFilter", "CovarianceMatcher", "SeaIntegrity"]
