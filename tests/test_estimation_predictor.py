"""Predictor and covariance analyses on random stable models: closed forms against ODE integration."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.measures import MeasureError
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from shipcast.estimation import (
    EstimationError, Predictor, design_continuous, design_discrete, discrete_filter_sensitivity,
    filter_sensitivity, horizon_at, mismatch_prediction_curve, prediction_error_curve, reduced_prediction_curve,
    reduced_state_model,
)
from shipcast.linear.statespace import StateSpace

from estimation_helpers import random_model

MEAS = ("o0", "o1", "o2")
V = np.array([0.05, 0.1, 0.2])


@pytest.fixture(scope="module")
def model():
    return random_model(np.random.default_rng(21), n=8, q=2, k=4)


def test_predict_is_expm_times_state(model):
    tau = np.array([0.0, 0.5, 2.0])
    pr = Predictor(model, tau=tau, outputs=["o1", "o3"])
    x = np.random.default_rng(0).normal(size=(5, 8))
    got = pr.predict(x)
    assert got.shape == (5, 3, 2)
    for h, t in enumerate(tau):
        ref = x @ (model.output_rows(["o1", "o3"]) @ sla.expm(model.A * t)).T
        assert np.allclose(got[:, h, :], ref, rtol=1e-13, atol=1e-13)
    assert np.allclose(pr.predict(x[0]), got[0])


def test_closed_form_covariance_matches_integration_of_eq79(model):
    """P(τ) = X − e^{Aτ}(X − P0)e^{Aᵀτ} against RK45 integration of Ṗ = A P + P Aᵀ + Qc (eq 79), 1e-6."""
    n = model.n_states
    P0 = design_continuous(model, measured=MEAS, V=V).P  # eq 80b; eq 80a (P0 = 0) below
    tau = np.linspace(0.0, 6.0, 13)
    pr = Predictor(model, tau=tau, outputs=model.output_names)
    Qc = model.Qc
    for start in (np.zeros((n, n)), P0):
        sol = solve_ivp(lambda t, p: (model.A @ p.reshape(n, n) + p.reshape(n, n) @ model.A.T + Qc).ravel(),
                        (0.0, tau[-1]), start.ravel(), t_eval=tau, rtol=1e-11, atol=1e-13, method="DOP853")
        num = sol.y.T.reshape(-1, n, n)
        closed = pr.state_covariance(start)
        print(f"analytic: closed-form P(tau) vs DOP853 integration of eq 79, P0 = {'0' if not start.any() else 'P'}: "
              f"max diff / max|X| = {np.max(np.abs(closed - num)) / np.abs(pr.X).max():.2e}")
        assert np.max(np.abs(closed - num)) < 1e-6 * np.abs(pr.X).max()
        assert np.allclose(closed[0], start, atol=1e-14 * np.abs(pr.X).max())


def test_prediction_covariance_tends_to_X(model):
    slow = -np.linalg.eigvals(model.A).real.max()  # slowest decay rate, 1/s
    t_long = 40.0 / slow  # e^{-40}: far below rounding relative to X
    pr = Predictor(model, tau=[t_long], outputs=model.output_names)
    print(f"analytic: P(tau = {t_long:.0f} s) vs X: max diff / max|X| = "
          f"{np.abs(pr.state_covariance()[0] - pr.X).max() / np.abs(pr.X).max():.2e}")
    assert np.allclose(pr.state_covariance()[0], pr.X, rtol=0, atol=1e-12 * np.abs(pr.X).max())
    assert np.allclose(pr.sigma()[0], pr.rms(), rtol=1e-10)


def test_horizon_interpolation():
    tau = np.array([0.0, 1.0, 2.0, 3.0])
    assert horizon_at(tau, np.array([0.0, 0.1, 0.3, 0.5]), 0.25) == pytest.approx(1.75)
    # never reached on the grid: the horizon is longer than the grid, inf (shipcast.measures)
    assert horizon_at(tau, np.array([0.0, 0.1, 0.2, 0.2]), 0.25) == np.inf
    with pytest.raises(MeasureError, match=r"threshold must be > 0.*-0\.5"):
        horizon_at(tau, tau, -0.5)


def _integrate_eq86(A, As, Qc, X, tau):
    """Eqs 86ab with U = X: P = E[e eᵀ], Vx = E[x eᵀ], e = x_p − x, δA = A* − A; P(0) = Vx(0) = 0."""
    n = A.shape[0]
    dA = As - A

    def rhs(t, y):
        P, Vx = y[:n * n].reshape(n, n), y[n * n:].reshape(n, n)
        dP = As @ P + P @ As.T + dA @ Vx + Vx.T @ dA.T + Qc
        dV = A @ Vx + Vx @ As.T + X @ dA.T - Qc
        return np.concatenate([dP.ravel(), dV.ravel()])

    sol = solve_ivp(rhs, (0.0, tau[-1]), np.zeros(2 * n * n), t_eval=tau, rtol=1e-11, atol=1e-13, method="DOP853")
    return sol.y[:n * n].T.reshape(-1, n, n)


def test_mismatch_predictor_matches_eq86_integration(model):
    """The closed form used by mismatch_prediction_curve equals eqs 84–86 integrated numerically."""
    rng = np.random.default_rng(4)
    As = 1.1 * model.A + 0.02 * rng.normal(size=model.A.shape)  # a nearby, still stable model
    assert np.all(np.linalg.eigvals(As).real < 0)
    pred = StateSpace(A=As, G=model.G, W=model.W, C=model.C, state_names=model.state_names,
                      output_names=model.output_names)
    tau = np.linspace(0.0, 5.0, 11)
    curve = mismatch_prediction_curve(truth=model, predictor=pred, tau=tau, outputs=model.output_names)
    X = model.stationary_covariance()
    P = _integrate_eq86(model.A, As, model.Qc, X, tau)
    ref_var = np.einsum("kn,hnm,km->hk", model.C, P, model.C)
    # compare variances: σ = √var amplifies the 1e-16·‖X‖ cancellation at τ = 0 to ~1e-7
    scale = np.abs(X).max()
    assert np.allclose(curve.sigma ** 2, ref_var, rtol=1e-6, atol=1e-12 * scale)
    # with A* = A it reduces to eq 80a
    same = mismatch_prediction_curve(truth=model, predictor=model, tau=tau, outputs=model.output_names)
    exact = prediction_error_curve(model, tau=tau, outputs=model.output_names)
    assert np.allclose(same.sigma ** 2, exact.sigma ** 2, rtol=1e-10, atol=1e-13 * scale)


def test_reduced_state_permutation_and_full_keep(model):
    keep = ["s5", "s1", "s6"]
    red = reduced_state_model(model, keep=keep)
    S = red.S
    assert np.allclose(S @ S.T, np.eye(8)) and set(np.abs(S).sum(axis=0)) == {1.0}  # eq 97: S⁻¹ = Sᵀ
    assert red.model.state_names == ("s1", "s5", "s6")  # model order kept
    assert np.allclose(red.model.A, model.A[np.ix_([1, 5, 6], [1, 5, 6])])  # W S A Sᵀ Wᵀ, eq 100b
    assert np.allclose(red.state_map @ np.arange(8.0), [1, 5, 6])  # x* = W S x, eq 90
    tau = np.linspace(0, 4, 9)
    full = reduced_prediction_curve(model, keep=model.state_names, tau=tau, outputs=["o0"])
    exact = prediction_error_curve(model, tau=tau, outputs=["o0"])
    assert np.allclose(full.sigma ** 2, exact.sigma ** 2, rtol=1e-10, atol=1e-13 * np.abs(model.C @ model.stationary_covariance() @ model.C.T).max())
    part = reduced_prediction_curve(model, keep=keep, tau=tau, outputs=["o0"])
    assert np.all(part.sigma[1:] >= exact.sigma[1:] - 1e-12)  # dropping states cannot beat the exact predictor


def test_sensitivity_with_matching_truth_is_the_filter_covariance(model):
    fc = design_continuous(model, measured=MEAS, V=V)
    s = filter_sensitivity(fc, outputs=model.output_names)
    assert np.allclose(s.error_cov, fc.error_covariance(), rtol=1e-8, atol=1e-12)
    fd = design_discrete(model, measured=MEAS, V=V, dt=0.2)
    sd = discrete_filter_sensitivity(fd, outputs=model.output_names)
    assert np.allclose(sd.error_cov, fd.error_covariance(), rtol=1e-8, atol=1e-12)


def test_sensitivity_with_all_sensors_disconnected_gives_motion_rms(model):
    """Calibration 0 on every channel: x̂ ≡ 0, so the error is the motion itself."""
    fc = design_continuous(model, measured=MEAS, V=V)
    s = filter_sensitivity(fc, outputs=["o0", "o3"], calibration=[0.0, 0.0, 0.0])
    rms = model.rms()
    assert s.error_rms["o0"] == pytest.approx(rms["o0"], rel=1e-9)
    assert s.error_rms["o3"] == pytest.approx(rms["o3"], rel=1e-9)


def test_miscalibration_increases_error(model):
    fc = design_continuous(model, measured=MEAS, V=V)
    base = filter_sensitivity(fc, outputs=["o0"]).error_rms["o0"]
    worse = filter_sensitivity(fc, outputs=["o0"], calibration={"o0": 0.8}).error_rms["o0"]
    assert worse > base  # the optimal filter is optimal only for its own model


def test_predictor_bad_input(model):
    with pytest.raises(EstimationError, match=r"tau must be finite horizons >= 0 s"):
        Predictor(model, tau=[-1.0, 1.0])
    pr = Predictor(model, tau=[1.0])
    with pytest.raises(EstimationError, match=r"x_hat must be .* n=8, got \(3,\)"):
        pr.predict(np.zeros(3))
    with pytest.raises(EstimationError, match=r"P0 must be \(8, 8\), got \(2, 2\)"):
        pr.sigma(np.eye(2))
    with pytest.raises(KeyError, match="no output named 'x'"):
        Predictor(model, tau=[1.0], outputs=["x"])


@pytest.mark.slow
def test_uniform_fan_grid_equals_expm_per_horizon():
    """The blocked-power path of transition_matrices (uniform grids of > 32 horizons) equals expm per τ."""
    import scipy.linalg as sla

    from shipcast.estimation.kalman.predictor import transition_matrices
    from shipcast.models import build_model
    from shipcast.units import FT

    A = build_model("sway-roll-yaw", speed=15.5 * FT, heading=np.radians(45), hs=10 * FT, wm=0.72).A
    tau = np.arange(601) * 0.1
    fast = transition_matrices(A, tau)
    ref = np.stack([sla.expm(A * t) for t in tau])
    scale = np.abs(ref).max(axis=(1, 2))
    assert np.max(np.abs(fast - ref).max(axis=(1, 2)) / scale) < 1e-12


def test_union_grid_rows_and_matrices_equal_expm_per_horizon():
    """The power path on a non-uniform union of uniform grids (the testbench's 0.25-s curve grid ∪ scored
    horizons 2.1/5/10 s ∪ deck lags 0-3 s at 0.1 s; common step 0.05 s), for whole transition matrices and
    for a predictor's output rows, equals scipy's expm per τ within 1e-12 relative: the walk restarts from
    expm every 32 steps, so at most 31 products of e^{AΔ} (each ~1e-16 relative) separate any entry from an
    expm (the uniform-grid test above measures the same bound on 601 horizons)."""
    import scipy.linalg as sla

    from shipcast.estimation.kalman.predictor import _power_plan, output_transition_rows, transition_matrices
    from shipcast.models import build_model
    from shipcast.units import FT

    m = build_model("sway-roll-yaw", speed=15.5 * FT, heading=np.radians(45), hs=10 * FT, wm=0.72)
    A = m.A
    tau = np.union1d(np.union1d(np.arange(0, 121) * 0.25, [2.1, 5.0, 10.0]), np.arange(31) * 0.1)
    plan = _power_plan(tau)
    assert plan is not None and plan[0] == pytest.approx(0.05, rel=1e-12)  # the new path is the one taken
    ref = np.stack([sla.expm(A * t) for t in tau])
    scale = np.abs(ref).max(axis=(1, 2))
    fast = transition_matrices(A, tau)
    assert np.max(np.abs(fast - ref).max(axis=(1, 2)) / scale) < 1e-12
    C = m.C[:3]
    rows = output_transition_rows(A, C, tau)
    ref_rows = np.einsum("kn,hnm->hkm", C, ref)
    rscale = np.abs(ref_rows).max(axis=(1, 2))
    assert np.max(np.abs(rows - ref_rows).max(axis=(1, 2)) / rscale) < 1e-12
    # the Predictor's rows and its lazily formed Φ are the same objects' values
    pr = Predictor(m, tau=tau, outputs=list(m.output_names[:3]))
    np.testing.assert_allclose(pr.CPhi, ref_rows, rtol=0, atol=1e-12 * rscale.max())
    np.testing.assert_allclose(pr.Phi, ref, rtol=0, atol=1e-12 * scale.max())
    # a grid with no common step (an irrational spread) takes the batched expm
    assert _power_plan(np.sqrt(np.arange(40.0))) is None
