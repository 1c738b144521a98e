"""The identified ARX structure (shipcast.estimation.identify.arx and its filter in identify.model_filter).

References: every order's ridge fit solved on its own by numpy (the one-factor path must equal it); a simulated
VAR(2) of known coefficients (the fit within 5 standard errors of the OLS theory); the Kalman core
(kf_update with the companion matrices and an explicit predict) for the filter's structured steps; matrix powers
for the forecast maps.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from shipcast.estimation.identify.arx import (ARXModel, _penalty, _regression, _solve_orders, candidate_lags,
                                              forecast_rows, identify_arx)
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.identify.model_filter import ARXFilter
from shipcast.estimation.identify.modes import IdentificationError
from shipcast.estimation.kalman.core import kf_update
from shipcast.estimation.protocol import EstimatorContext, EstimatorError

B1 = np.array([[1.5, 0.2], [0.0, 1.2]])
B2 = np.array([[-0.8, 0.0], [0.0, -0.5]])


def _var2(n=4000, seed=0, inputs_only_own=True):
    """A stationary VAR(2) of two channels; channel 1 is driven by its own lags only (an exogenous input)."""
    rng = np.random.default_rng(seed)
    z = np.zeros((n + 200, 2))
    e = rng.standard_normal((n + 200, 2)) * [0.5, 1.0]
    for t in range(2, n + 200):
        z[t] = B1 @ z[t - 1] + B2 @ z[t - 2] + e[t]
    return np.arange(n, dtype=float), z[200:]


def test_every_order_from_one_factor_equals_its_own_ridge_solve():
    rng = np.random.default_rng(1)
    U = rng.standard_normal((500, 3)).cumsum(axis=0) * 0.1 + rng.standard_normal((500, 3))
    U = (U - U.mean(0)) / U.std(0)
    P, p = 7, 3
    X, Y, valid = _regression(U, P)
    X, Y = X[valid], Y[valid]
    is_input = np.array([False, False, True])
    lags = [1, 3, 7]
    fits = _solve_orders(X.T @ X, X.T @ Y, lags, p, is_input, 5.0, 1.5, 4.0)
    for k in lags:
        for j in range(p):
            cols = np.arange(k * p) if not is_input[j] else np.flatnonzero(np.tile(is_input, k))
            pen = _penalty(k, p, j, ridge_n=5.0, lag_decay=1.5, cross=4.0)[cols]
            Xc = X[:, cols]
            ref = np.linalg.solve(Xc.T @ Xc + np.diag(pen), Xc.T @ Y[:, j])
            expect = np.zeros(k * p)
            expect[cols] = ref
            np.testing.assert_allclose(fits[k][j], expect, rtol=1e-9, atol=1e-12)


def test_a_known_var2_is_recovered_within_five_standard_errors():
    t, z = _var2()
    m = identify_arx(t, z, channels=("heave", "wave"), inputs=("wave",), order=2, ridge=1e-9)
    # back to the SI scale: z_t − μ = Σ_i D B_i D⁻¹ (z_{t−i} − μ)
    D = np.diag(m.scale)
    got = [D @ m.B[:, 2 * i:2 * i + 2] @ np.linalg.inv(D) for i in range(2)]
    # OLS theory: cov(vec B̂_j) = σ_j² (XᵀX)⁻¹ for equation j (the input's on its own lags only)
    U = z - z.mean(0)
    X = np.column_stack([U[1:-1], U[:-2]])  # lag 1 (both), lag 2 (both)
    for j, cols in ((0, [0, 1, 2, 3]), (1, [1, 3])):
        Xc = X[:, cols]
        resid = U[2:, j] - Xc @ np.linalg.lstsq(Xc, U[2:, j], rcond=None)[0]
        se = np.sqrt(np.diag(np.linalg.inv(Xc.T @ Xc)) * resid.var())
        true = np.concatenate([B1[j], B2[j]])[cols]
        est = np.concatenate([got[0][j], got[1][j]])[cols]
        assert np.all(np.abs(est - true) < 5 * se), (j, est, true, se)
    # the input's equation takes no output lag
    assert got[0][1, 0] == 0.0 and got[1][1, 0] == 0.0
    assert m.spectral_radius() < 1.0


def _naive_filter(model: ARXModel, t, Z):
    """The Kalman filter of the companion form with the core's update and an explicit predict (the reference)."""
    T, Qd, C = model.companion()
    d = T.shape[0]
    X = np.asarray(ARXFilter(model).X)
    x, P = np.zeros(d), X.copy()
    out = []
    prev = None
    for k in range(t.size):
        if prev is not None:
            m = int(round((t[k] - prev) / model.dt_s))
            for _ in range(m):
                x, P = T @ x, T @ P @ T.T + Qd
        prev = t[k]
        if np.isfinite(Z[k]).any():
            r = kf_update(x, P, Z[k] - model.mean, C, np.zeros((C.shape[0], C.shape[0])))
            x, P = r.x, r.P
        out.append((x.copy(), P.copy()))
    return out


def test_the_filter_is_the_kalman_filter_of_the_companion_form_across_dropouts_and_gaps():
    t, z = _var2(n=700, seed=2)
    m = identify_arx(t[:500], z[:500], channels=("a", "b"), max_lag_s=6.0)
    tt, Z = t[500:].copy(), z[500:].copy()
    Z[20, 0] = np.nan  # one channel dropped
    Z[40] = np.nan  # a whole sample dropped
    keep = np.ones(tt.size, dtype=bool)
    keep[[60, 61, 62]] = False  # a gap of three slots (rows missing from the log)
    tt, Z = tt[keep], Z[keep]
    f = ARXFilter(m)
    ref = _naive_filter(m, tt, Z)
    prev = None
    for k in range(tt.size):
        f.step(0.0 if prev is None else tt[k] - prev, Z[k])
        prev = tt[k]
        x_ref, P_ref = ref[k]
        scale = np.max(np.abs(f.X))
        np.testing.assert_allclose(f.x, x_ref, rtol=0, atol=1e-9 * np.max(np.abs(x_ref)))
        np.testing.assert_allclose(f.P, P_ref, rtol=0, atol=1e-9 * scale)
    assert f.steady_key is not None  # back in the steady state after the gap's lags left the window


def test_forecast_maps_are_the_companion_powers():
    t, z = _var2(n=800, seed=3)
    m = identify_arx(t, z, channels=("a", "b"), order=5)
    f = ARXFilter(m)
    h = np.array([0.0, 1.0, 2.0, 7.0])
    ref = np.stack([f.C @ np.linalg.matrix_power(f.T, int(k)) for k in h])
    np.testing.assert_allclose(f.output_transitions(np.arange(2), h), ref, rtol=1e-12, atol=1e-12)
    R = forecast_rows(m.B, [1, 7])
    Di = np.diag(1.0 / m.scale)
    # on the standardised scale the same rows (the SI ones are D R D⁻¹ blockwise)
    np.testing.assert_allclose(np.diag(m.scale) @ R[1][:, :2] @ Di, ref[3][:, :2], rtol=1e-10, atol=1e-12)


def test_the_order_is_the_simplest_within_se_rule_of_the_best():
    t, z = _var2(n=3000, seed=4)
    m = identify_arx(t, z, channels=("a", "b"), max_lag_s=30.0, ridge=[1e-4], average=False)
    sc, se = m.notes["holdout_scores"], m.notes["holdout_se"]
    best = min(sc, key=sc.get)
    assert m.order == min(int(c.split("/")[1]) for c in sc if sc[c] - sc[best] <= m.notes["se_rule"] * se[c])
    assert {int(c.split("/")[1]) for c in sc} == set(candidate_lags(30))


def test_the_average_weights_are_exp_of_minus_half_z_squared_and_give_one_model():
    t, z = _var2(n=3000, seed=4)
    m = identify_arx(t, z, channels=("a", "b"), max_lag_s=30.0)
    sc, se, w = m.notes["holdout_scores"], m.notes["holdout_se"], m.notes["weights"]
    best = min(sc, key=sc.get)
    raw = {c: np.exp(-0.5 * ((sc[c] - sc[best]) / se[c]) ** 2) if c != best else 1.0 for c in w}
    tot = sum(raw.values())
    for c in w:
        assert w[c] == pytest.approx(raw[c] / tot, rel=1e-12)
    assert sum(w.values()) == pytest.approx(1.0, rel=1e-12)
    assert m.order == max(int(c.split("/")[1]) for c in w)  # the averaged model holds its longest candidate
    # every candidate left out weighs less than exp(-49/2) (z >= 7)
    for c in sc:
        if c not in w and c != best:
            assert (sc[c] - sc[best]) / se[c] >= 7.0


def test_a_missing_sample_leaves_out_the_rows_that_touch_it_and_is_never_interpolated():
    t, z = _var2(n=600, seed=5)
    full = identify_arx(t, z, channels=("a", "b"), order=3)
    zz = z.copy()
    zz[300] = np.nan
    nan_fit = identify_arx(t, zz, channels=("a", "b"), order=3)
    keep = np.arange(t.size) != 300
    gap_fit = identify_arx(t[keep], z[keep], channels=("a", "b"), order=3)
    assert full.n_rows - nan_fit.n_rows == 4  # the sample is the target of one row and a lag of three
    assert gap_fit.n_rows == nan_fit.n_rows
    np.testing.assert_allclose(gap_fit.B, nan_fit.B, rtol=1e-12, atol=1e-14)  # a dropped row = a NaN sample
    assert nan_fit.notes["missing_slots"] == 1


def _ctx(channels, outputs=None):
    return EstimatorContext(channels=channels, channel_units={}, noise_variance={}, dt_s=1.0,
                            outputs=outputs or channels, group="identified", speed_m_s=0.0)


def test_the_estimator_batch_path_equals_the_per_sample_path_with_gaps_and_inputs():
    t, z = _var2(n=1200, seed=6)
    z = z.copy()
    z[700, 1] = np.nan
    keep = np.ones(t.size, dtype=bool)
    keep[[900, 901]] = False
    t, z = t[keep], z[keep]
    h = np.array([1.0, 2.0, 5.0])
    outs = []
    for batch in (True, False):
        est = IdentifiedEstimator(fit_until=600.0, inputs="wave")
        info = est.start(_ctx(("heave", "wave")), rng=np.random.default_rng(0))
        assert info.estimates == ("heave",)
        if batch:
            o = est.update_many(t, z, h)
            outs.append((o.pred_mean, o.pred_sigma))
        else:
            pm, ps = np.full((t.size, 3, 2), np.nan), np.full((t.size, 3, 2), np.nan)
            for k in range(t.size):
                est.update(t[k], z[k])
                fc = est.predict(h)
                pm[k], ps[k] = fc.mean, fc.sigma
            outs.append((pm, ps))
    (a, sa), (b, sb) = outs
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sa, sb, rtol=1e-12, atol=1e-12)
    assert np.all(np.isnan(a[:, :, 1]))  # the input is never forecast for the caller
    assert np.all(np.isfinite(a[t >= 600, :, 0]))  # forecasts go on across the dropout and the gap


@pytest.mark.parametrize("kwargs, match", [
    ({"structure": "lattice"}, r"structure must be 'arx' or 'modes', got 'lattice'"),
    ({"inputs": "wave", "structure": "modes"}, r"inputs \['wave'\] need structure 'arx'"),
    ({"ridge": -1}, r"ridge must lie in \[0, 1\) \(one or several\), got -1"),
    ({"ridge": "lots"}, r"ridge must lie in \[0, 1\) \(one or several\), got 'lots'"),
    ({"lags": 0}, r"lags must be a whole number >= 1 or 'all', got 0"),
    ({"max_modes": 3}, r"max_modes are for structure 'modes' \(the modal model\), not 'arx'"),
])
def test_bad_arx_parameters_are_named(kwargs, match):
    with pytest.raises(EstimatorError, match=match):
        IdentifiedEstimator(**kwargs)


def test_an_unknown_input_is_named():
    with pytest.raises(EstimatorError, match=r"params.inputs \['rudder'\] are not channels of the run"):
        IdentifiedEstimator(inputs=["rudder"]).start(_ctx(("heave",)), rng=np.random.default_rng(0))
    t, z = _var2(n=100)
    with pytest.raises(IdentificationError, match=r"every channel \['a', 'b'\] is an input"):
        identify_arx(t, z, channels=("a", "b"), inputs=("a", "b"))


def _cli(argv):
    import contextlib
    import io

    from shipcast.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


SEMI = str(Path(__file__).parent / "data" / "measured" / "semisub_run1_3000.csv")


def test_compare_log_takes_an_input_and_scores_only_the_forecast_channel(tmp_path):
    rc, out, err = _cli(["compare", "--log", SEMI, "--columns", "t=sample,heave=heave,wave=wave_probe",
                         "--estimators", "identified", "--inputs", "wave", "--score-from", "1500",
                         "--out", str(tmp_path / "cmp"), "--no-figures", "--json"])
    assert rc == 0, err
    row = json.loads(out)["logs"][SEMI]["estimators"]["identified"]
    assert set(row["prediction"]) == {"2s", "5s", "10s"}
    assert all(set(per) == {"heave"} for per in row["prediction"].values())  # the input is never scored


def test_inputs_on_an_estimator_that_takes_none_is_named(tmp_path):
    rc, _, err = _cli(["replay", SEMI, "--columns", "t=sample,heave=heave,wave=wave_probe", "--estimator", "ar",
                       "--inputs", "wave", "--out", str(tmp_path / "r"), "--no-figures"])
    assert rc == 2 and "--inputs is for identified or default, not 'ar'" in err


def test_the_filter_run_over_a_record_equals_its_steps():
    t, z = _var2(n=900, seed=8)
    m = identify_arx(t[:400], z[:400], channels=("a", "b"), max_lag_s=8.0)
    zz = z.copy()
    zz[500, 1] = np.nan
    keep = np.ones(t.size, dtype=bool)
    keep[[650, 651]] = False
    tt, Z = t[keep], zz[keep]
    a, b = ARXFilter(m), ARXFilter(m)
    a.run(tt, Z)
    prev = None
    for k in range(tt.size):
        b.step(0.0 if prev is None else tt[k] - prev, Z[k])
        prev = tt[k]
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12 * np.max(np.abs(b.x)))
    np.testing.assert_array_equal(a.P, b.P)
    assert a.steady_key == b.steady_key is not None


def test_a_gap_of_many_decay_times_resets_the_arx_filter_to_its_prior():
    """Past 36 decay times (|λ|^m < e^-36, λ the largest eigenvalue of T) T^m is below double round-off: the exact
    prediction over the gap is the prior (x = 0, P = X), taken without the matrix power."""
    t, z = _var2(n=600, seed=9)
    m = identify_arx(t, z, channels=("a", "b"), order=2)
    f = ARXFilter(m)
    for k in range(10):
        f.step(0.0 if k == 0 else 1.0, z[k])
    gap = np.ceil(f.reset_after_s) + 1.0
    f.step(gap, np.full(2, np.nan))
    assert f.n_resets == 1
    np.testing.assert_array_equal(f.x, 0.0)
    np.testing.assert_array_equal(f.P, f.X)
    rho = m.spectral_radius()
    assert rho ** (gap / m.dt_s) < np.exp(-36.0)
