"""Kalman filter design and running: analytic checks, fast path vs reference, filterpy agreement, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from filterpy.kalman import KalmanFilter

from shipcast.estimation import (
    EstimationError, OnlineKalmanFilter, design_continuous, design_discrete, joseph_covariance, kf_predict, kf_update, run_filter,
    simulate_sampled,
)
from shipcast.linear.recurrence import linear_recurrence

from estimation_helpers import random_model

MEAS = ("o0", "o1", "o2")
V = np.array([0.05, 0.1, 0.2])


@pytest.fixture(scope="module")
def model():
    return random_model(np.random.default_rng(11), n=8, q=2, k=4)


def test_care_residual_and_stable_filter(model):
    f = design_continuous(model, measured=MEAS, V=V)
    # analytic: P solves A P + P Aᵀ − P Hᵀ V⁻¹ H P + Qc = 0 to rounding (issue 3: < 1e-9‖P‖)
    print(f"analytic: CARE residual / |P| = {f.care_residual() / np.linalg.norm(f.P):.2e} (random 8-state model)")
    assert f.care_residual() < 1e-9 * np.linalg.norm(f.P)
    assert np.all(f.poles().real < 0)
    assert np.allclose(f.P, f.P.T, rtol=0, atol=1e-14 * np.linalg.norm(f.P))
    assert np.linalg.eigvalsh(f.P).min() > 0


def test_time_varying_covariance_converges_to_dare(model):
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    assert f.dare_residual() < 1e-9 * np.linalg.norm(f.P_prior)
    # the Riccati recursion contracts like ρ(F)^(2k), F = (I − K H) Φ: take enough steps for 1e-12
    rho = np.abs(np.linalg.eigvals(f.F)).max()
    n_steps = int(np.ceil(np.log(1e-12) / (2 * np.log(rho)))) + 50
    z = np.zeros((n_steps, 3))  # the covariance recursion does not depend on the data
    r = run_filter(f, z, store_P=True)
    # from P0 = X the posterior converges to the DARE's steady posterior
    print(f"analytic: DARE residual / |P| = {f.dare_residual() / np.linalg.norm(f.P_prior):.2e}; Riccati recursion "
          f"after {n_steps} steps: max |P_k - P_DARE| / |P| = "
          f"{np.abs(r.P[-1] - f.P_post).max() / np.linalg.norm(f.P_post):.2e}")
    assert np.allclose(r.P[-1], f.P_post, rtol=0, atol=1e-10 * np.linalg.norm(f.P_post))


def test_discrete_filter_tends_to_continuous_as_dt_shrinks(model):
    """With Rd = V/dt and exact Φ, Qd the sampled filter's error covariance tends to the CARE's P.

    The discrete posterior differs from the continuous P by O(dt); at dt = 1e-3 s, 1 % is generous
    for this model (slowest time constants ~ 1 s).
    """
    fc = design_continuous(model, measured=MEAS, V=V)
    fd = design_discrete(model, measured=MEAS, V=V, dt=1e-3)
    assert np.allclose(np.diag(fd.P_post), np.diag(fc.P), rtol=0.01)
    assert np.allclose(np.sort_complex(fd.poles()), np.sort_complex(fc.poles()), rtol=0.01)


def _filterpy_reference(f, z, P0):
    n, p = f.Phi.shape[0], f.H.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=p)
    kf.F, kf.Q, kf.H, kf.R = f.Phi, f.Qd, f.H, f.Rd
    kf.x = np.zeros((n, 1))
    kf.P = P0.copy()
    xs = np.empty((len(z), n))
    Ps = np.empty((len(z), n, n))
    for k, zk in enumerate(z):
        if k:
            kf.predict()
        used = ~np.isnan(zk)
        if used.all():
            kf.update(zk.reshape(-1, 1))
        elif used.any():
            kf.update(zk[used].reshape(-1, 1), R=f.Rd[np.ix_(used, used)], H=f.H[used])
        else:
            kf.update(None)
        xs[k] = kf.x[:, 0]
        Ps[k] = kf.P
    return xs, Ps


def test_pure_path_matches_filterpy_over_10000_steps(model):
    """Issue 3: our pure functions and filterpy's KalmanFilter agree to 1e-9 over 10 000 steps, with gaps."""
    rng = np.random.default_rng(5)
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    rec = simulate_sampled(model, dt=0.1, n_steps=10_000, rng=rng, measured=MEAS, V=V)
    z = rec.z.copy()
    z[rng.random(z.shape) < 0.05] = np.nan  # 5 % missing samples, some whole rows
    z[100] = np.nan
    ours = run_filter(f, z, store_P=True)
    xs, Ps = _filterpy_reference(f, z, f.X)
    scale = np.abs(xs).max()
    assert np.max(np.abs(ours.x - xs)) < 1e-9 * scale
    assert np.max(np.abs(ours.P - Ps)) < 1e-9 * np.abs(Ps).max()
    # the thin class (filterpy inside) gives the same
    online = OnlineKalmanFilter(f).run(z)
    assert np.max(np.abs(online - xs)) < 1e-9 * scale
    # a skipped step has NaN innovation and zero log-likelihood, NIS dof = channels used
    assert np.isnan(ours.nis[100]) and ours.loglik[100] == 0.0 and ours.n_used[100] == 0
    assert np.all(ours.n_used == (~np.isnan(z)).sum(axis=1))


def test_run_filter_equals_the_pure_functions_step_by_step(model):
    """run_filter's time-varying loop (inlined update, batched NIS / log-likelihood) is the composition of
    kf_predict and kf_update: same x, P, innovations, S, NIS and log-likelihood to rounding (1e-12)."""
    rng = np.random.default_rng(8)
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    z = simulate_sampled(model, dt=0.1, n_steps=300, rng=rng, measured=MEAS, V=V).z
    z[rng.random(z.shape) < 0.1] = np.nan
    r = run_filter(f, z, store_P=True)
    x, P = np.zeros(8), f.X
    zs = np.nanmax(np.abs(z))
    for k in range(len(z)):
        if k:
            x, P = kf_predict(x, P, f.Phi, f.Qd)
        u = kf_update(x, P, z[k], f.H, f.Rd)
        x, P = u.x, u.P
        sx, sP = np.abs(x).max() + 1e-300, np.abs(P).max()
        assert np.allclose(r.x[k], x, rtol=0, atol=1e-12 * sx) and np.allclose(r.P[k], P, rtol=0, atol=1e-12 * sP)
        # ν = z − H x̂⁻ cancels O(|z|) numbers: compare against the scale of the data
        assert np.allclose(r.innovations[k], u.innovation, rtol=0, atol=1e-12 * zs, equal_nan=True)
        assert np.allclose(r.S[k], u.S, rtol=1e-12, atol=0, equal_nan=True)
        if u.used.any():
            assert r.nis[k] == pytest.approx(u.nis, rel=1e-10) and r.loglik[k] == pytest.approx(u.loglik, rel=1e-10)
        else:
            assert np.isnan(r.nis[k]) and r.loglik[k] == 0.0
        assert np.allclose(r.P_diag[k], np.diag(P), rtol=1e-12, atol=0)
        assert np.allclose(r.output_var[k], np.diag(model.C @ P @ model.C.T), rtol=1e-10, atol=0)
    # without store_P the chunked covariance summaries are the same
    r2 = run_filter(f, z)
    assert np.allclose(r2.P_diag, r.P_diag, rtol=1e-13, atol=0) and np.allclose(r2.output_var, r.output_var, rtol=1e-13)


def test_nan_channel_skips_only_that_channel(model):
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    rng = np.random.default_rng(2)
    x = rng.normal(size=8)
    P = f.X
    z = np.array([0.3, np.nan, -0.2])
    r = kf_update(x, P, z, f.H, f.Rd)
    keep = [0, 2]
    ref = kf_update(x, P, z[keep], f.H[keep], f.Rd[np.ix_(keep, keep)])
    assert np.allclose(r.x, ref.x, rtol=0, atol=1e-15) and np.allclose(r.P, ref.P, rtol=0, atol=1e-15)
    assert np.isnan(r.innovation[1]) and np.isfinite(r.innovation[[0, 2]]).all()
    assert r.nis == pytest.approx(ref.nis, rel=1e-14)
    # pure functions do not mutate their inputs
    x_copy, P_copy = x.copy(), P.copy()
    kf_predict(x, P, f.Phi, f.Qd)
    kf_update(x, P, z, f.H, f.Rd)
    assert np.array_equal(x, x_copy) and np.array_equal(P, P_copy)


def test_steady_fast_path_equals_per_step_loop(model):
    rng = np.random.default_rng(9)
    f = design_discrete(model, measured=MEAS, V=V, dt=0.05)
    rec = simulate_sampled(model, dt=0.05, n_steps=5003, rng=rng, measured=MEAS, V=V)
    fast = run_filter(f, rec.z, mode="steady")
    slow = run_filter(f, rec.z, mode="steady", vectorised=False)
    scale = np.abs(slow.x).max()
    assert np.max(np.abs(fast.x - slow.x)) < 1e-10 * scale
    assert np.allclose(fast.nis, slow.nis, rtol=1e-8, atol=1e-12)
    assert np.allclose(fast.loglik, slow.loglik, rtol=1e-10, atol=1e-10)
    assert np.allclose(fast.innovations, slow.innovations, rtol=0, atol=1e-10 * np.abs(rec.z).max())
    # and the thin class's steady mode
    online = OnlineKalmanFilter(f, mode="steady").run(rec.z)
    assert np.max(np.abs(online - slow.x)) < 1e-10 * scale


def test_linear_recurrence_matches_loop_for_odd_lengths():
    rng = np.random.default_rng(3)
    F = 0.95 * sla.expm(rng.normal(size=(5, 5)) * 0.1) / 1.2
    B = rng.normal(size=(5, 2))
    for N in (1, 2, 63, 64, 65, 1000):
        u = rng.normal(size=(N, 2))
        x0 = rng.normal(size=5)
        got = linear_recurrence(F=F, B=B, u=u, x_init=x0, block=64)
        x, ref = x0.copy(), np.empty((N, 5))
        for k in range(N):
            x = F @ x + B @ u[k]
            ref[k] = x
        assert np.allclose(got, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))


def test_calibration_in_design_scales_H(model):
    f1 = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    f2 = design_discrete(model, measured=MEAS, V=V, dt=0.1, calibration={"o1": 0.5})
    assert np.allclose(f2.H[1], 0.5 * f1.H[1]) and np.allclose(f2.H[[0, 2]], f1.H[[0, 2]])


def test_same_seed_same_bits(model):
    a = simulate_sampled(model, dt=0.1, n_steps=500, rng=np.random.default_rng(42), measured=MEAS, V=V)
    b = simulate_sampled(model, dt=0.1, n_steps=500, rng=np.random.default_rng(42), measured=MEAS, V=V)
    assert np.array_equal(a.z, b.z) and np.array_equal(a.x, b.x)
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    assert np.array_equal(run_filter(f, a.z).x, run_filter(f, b.z).x)


# ---------------------------------------------------------------------------- bad input
def test_bad_noise_intensity(model):
    with pytest.raises(EstimationError, match=r"V .*positive definite.*-0\.1"):
        design_continuous(model, measured=MEAS, V=[0.1, -0.1, 0.2])
    with pytest.raises(EstimationError, match=r"V .*positive definite"):
        design_discrete(model, measured=MEAS, V=np.zeros((3, 3)), dt=0.1)
    with pytest.raises(EstimationError, match=r"V must be \(3, 3\).*\(2, 2\)"):
        design_continuous(model, measured=MEAS, V=np.eye(2))
    with pytest.raises(EstimationError, match=r"V must be symmetric"):
        design_continuous(model, measured=MEAS, V=np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]]))
    with pytest.raises(EstimationError, match=r"V has non-finite"):
        design_continuous(model, measured=MEAS, V=[0.1, np.nan, 0.2])


def test_bad_dimensions_and_names(model):
    with pytest.raises(EstimationError, match=r"measured output 'nope'"):
        design_continuous(model, measured=("o0", "nope"), V=[1, 1])
    with pytest.raises(EstimationError, match=r"calibration must have one value per measured channel \(3\).*\(2,\)"):
        design_continuous(model, measured=MEAS, V=V, calibration=[1, 1])
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    with pytest.raises(EstimationError, match=r"measurements must have shape \(n_samples, 3\), got \(10, 2\)"):
        run_filter(f, np.zeros((10, 2)))
    with pytest.raises(EstimationError, match=r"x0 must be .*\(8,\)"):
        run_filter(f, np.zeros((10, 3)), x0=np.zeros(3))
    with pytest.raises(EstimationError, match=r"mode must be one of"):
        run_filter(f, np.zeros((10, 3)), mode="fast")


@pytest.mark.parametrize("dt, match", [(0.0, r"dt must be > 0 s, got 0\.0"), (-0.1, r"dt must be > 0 s, got -0\.1"),
                                       (float("nan"), r"dt must be finite, got nan s"),
                                       (float("inf"), r"dt must be finite, got inf s")])
def test_bad_dt(model, dt, match):
    with pytest.raises(EstimationError, match=match):
        design_discrete(model, measured=MEAS, V=V, dt=dt)


def test_non_finite_measurement_block(model):
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    z = np.zeros((20, 3))
    z[7, 2] = np.inf
    with pytest.raises(EstimationError, match=r"infinite value at sample 7, channel 2: inf"):
        run_filter(f, z, mode="steady")
    with pytest.raises(EstimationError, match=r"infinite entry"):
        OnlineKalmanFilter(f).run(z)
    z[7, 2] = 0.0
    z[12:15, 0] = -np.inf  # a block of bad samples in the default (time-varying) path
    with pytest.raises(EstimationError, match=r"infinite value at sample 12, channel 0: -inf"):
        run_filter(f, z)
    with pytest.raises(EstimationError, match=r"z has an infinite entry"):
        kf_update(np.zeros(8), f.X, np.array([0.0, np.inf, 0.0]), f.H, f.Rd)
    # NaN is a missing sample, not an error: a whole NaN block is skipped and leaves the state predicted
    z[12:15, 0] = np.nan
    z[12:15, 1:] = np.nan
    r = run_filter(f, z)
    assert np.all(r.n_used[12:15] == 0) and np.all(np.isfinite(r.x))
    assert np.allclose(r.x[13], f.Phi @ r.x[12], rtol=0, atol=1e-15)


def test_online_filter_is_the_pure_core_and_equals_filterpy_to_round_off(model):
    """OnlineKalmanFilter's time-varying step is kf_predict + kf_update; filterpy's KalmanFilter (the same
    predict and Joseph-form update, written independently) is the reference.  The two do the same
    arithmetic in the same order up to numpy's matrix-product kernels on (n,) against (n, 1) operands, on a
    stable filter whose errors do not grow: 1e-12 of each quantity's scale over 2000 steps with gaps."""
    rng = np.random.default_rng(8)
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    z = simulate_sampled(model, dt=0.1, n_steps=2000, rng=rng, measured=MEAS, V=V).z.copy()
    z[rng.random(z.shape) < 0.05] = np.nan
    z[7] = np.nan
    xs, Ps = _filterpy_reference(f, z, f.X)
    online = OnlineKalmanFilter(f)
    for k in range(z.shape[0]):
        x = online.step(z[k])
        assert np.max(np.abs(x - xs[k])) <= 1e-12 * np.abs(xs).max(), k
        assert np.max(np.abs(online.P - Ps[k])) <= 1e-12 * np.abs(Ps).max(), k


def test_joseph_covariance_is_the_optimal_update_and_the_designs_use_it(model):
    """With the optimal gain K = P Hᵀ S⁻¹ the Joseph form equals (I − K H) P (algebra: the cross terms cancel),
    to round-off of the entries' scale (1e-12 of |P|); and the discrete design's steady posterior is the Joseph
    update of its DARE prior with its own gain (the same function: bit-equal)."""
    f = design_discrete(model, measured=MEAS, V=V, dt=0.1)
    P, H, R = f.P_prior, f.H, f.Rd
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    J = joseph_covariance(P, K, H, R)
    np.testing.assert_allclose(J, (np.eye(P.shape[0]) - K @ H) @ P, rtol=0, atol=1e-12 * np.abs(P).max())
    np.testing.assert_allclose(J, J.T, rtol=0, atol=1e-12 * np.abs(P).max())  # symmetric by construction
    np.testing.assert_array_equal(f.P_post, 0.5 * (joseph_covariance(P, f.K, H, R) + joseph_covariance(P, f.K, H, R).T))
    Ks, Ps, _ = f.steady_gain(np.array([True, False, True]))
    used = np.array([True, False, True])
    np.testing.assert_array_equal(Ps, joseph_covariance(P, Ks, H[used], R[np.ix_(used, used)]))
