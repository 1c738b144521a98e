"""Radiation memory building blocks against analytic results (eqs 64, 79-84)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shipcast.hydro.radiation import (SisoFit, added_mass_infinity, fit_retardation, refit_residues, retardation,
                                       tail_coefficients, viscous_exponential, viscous_ramp)


def _analytic_B(w):
    """B(ω) = b ω² e^{−ω²}: B(0) = 0 (eq 78) and K(t) = (2/π)·b (√π/8)(2 − t²) e^{−t²/4} (eq 79)."""
    return w ** 2 * np.exp(-w ** 2)


def _data(nw=300, w_hi=6.0, b=1.0e6):
    w = np.linspace(0.02, w_hi, nw)
    B = np.zeros((nw, 6, 6))
    for i in range(6):
        B[:, i, i] = b * (i + 1) * _analytic_B(w)
    return w, B


def test_retardation_matches_analytic_transform():
    w, B = _data()
    t = np.linspace(0.0, 10.0, 201)
    K = retardation(w, B, t=t, omega_max=12.0, d_omega=1e-3)
    K_ref = (2 / np.pi) * 1.0e6 * (np.sqrt(np.pi) / 8) * (2 - t ** 2) * np.exp(-t ** 2 / 4)
    # trapezoid with linear interpolation of B on Δω = 0.02: error O(Δω²) ~ 1e-4 of K(0)
    for i in range(6):
        np.testing.assert_allclose(K[:, i, i], (i + 1) * K_ref, atol=2e-4 * (i + 1) * K_ref[0])


def test_tail_and_ogilvie_constant_added_mass():
    w = np.linspace(0.5, 3.0, 40)
    B = np.zeros((40, 6, 6))
    B[:, 2, 2] = 7.0 / w ** 3
    np.testing.assert_allclose(tail_coefficients(w, B)[2, 2], 7.0, rtol=1e-12)  # eq (80) exact for β/ω³ data
    # A(ω) consistent with B(ω) = ω²e^{−ω²}: A∞ from Ogilvie must be the same at every ω
    wd, Bd = _data(nw=600, w_hi=6.0)
    t = np.arange(0.0, 40.0, 0.02)
    K = retardation(wd, Bd, t=t, omega_max=12.0, d_omega=1e-3)
    # A(ω) − A∞ = −(1/ω)∫K sin ωt dt; with A∞ = 0 build A from K itself, then recover A∞ = 0
    dt = t[1] - t[0]
    S = (np.sin(np.outer(wd, t)) * dt) @ K[:, 2, 2]
    A = np.zeros_like(Bd)
    A[:, 2, 2] = 5.0e6 - S / wd
    a_inf = added_mass_infinity(wd, A, K, t)[:, 2, 2]
    np.testing.assert_allclose(a_inf, 5.0e6, rtol=1e-3)


def test_fit_retardation_stable_passive_and_order_selected():
    w, B = _data()
    t = np.arange(0.0, 30.0, 0.05)
    K = retardation(w, B, t=t, omega_max=12.0, d_omega=1e-3)[:, 3, 3]
    f1 = fit_retardation(t, K, tol=0.05, max_order=20)
    f2 = fit_retardation(t, K, tol=0.005, max_order=20)
    for f in (f1, f2):
        assert f.stable and f.passive
        assert np.all(np.linalg.eigvals(f.A).real < 0)
        assert f.fit_error <= 0.05
    assert f2.order >= f1.order and f2.fit_error <= 0.005  # a tighter tolerance needs at least the same order
    # Re K̂(iω) ≈ B(ω) (eq 64 inverted): the fit reproduces the damping it came from
    wc = np.linspace(0.2, 3.0, 50)
    np.testing.assert_allclose(f2.freq_response(wc).real, 4.0e6 * _analytic_B(wc), atol=0.01 * 4.0e6 * 0.37)
    with pytest.raises(ValueError, match="identically zero"):
        fit_retardation(t, np.zeros_like(t))


def test_refit_residues_recovers_an_exact_second_order_memory():
    """K(s) = b s/(s² + 2ζω₀s + ω₀²) (passive: Re K(iω) = 2ζω₀ b ω²/|ω₀² − ω² + 2iζω₀ω|² ≥ 0) realised as
    ẋ = A x + B v, K = C x, and data B(ω) + iωA(ω) = K(iω) + iω a∞ with a∞ = 3e6 kg on 25 frequencies.  With
    the poles given and C wrong by 40 %, the refit is one consistent linear least-squares problem: it
    returns C and a∞ to round-off (the data and K(t) = C e^{At}B agree exactly)."""
    b, z, w0, a_inf = 2.0e6, 0.3, 0.8, 3.0e6
    A = np.array([[0.0, 1.0], [-w0 ** 2, -2 * z * w0]])
    Bm = np.array([[0.0], [1.0]])
    C = np.array([[0.0, b]])
    w = np.linspace(0.1, 2.5, 25)
    K_iw = (b * 1j * w) / (w0 ** 2 - w ** 2 + 2j * z * w0 * w)
    t = np.arange(0.0, 40.0, 0.05)
    exact = SisoFit(i=2, j=2, A=A, B=Bm, C=C, order=2, fit_error=0.0, stable=True, passive=True)
    np.testing.assert_allclose(exact.freq_response(w), K_iw, rtol=1e-12)  # the realisation is K(s)
    start = SisoFit(i=2, j=2, A=A, B=Bm, C=1.4 * C + np.array([[1e5, 0.0]]), order=2, fit_error=0.1, stable=True,
                    passive=True)
    fit, a = refit_residues(start, t=t, k=exact.impulse(t), freqs=w, A=a_inf + K_iw.imag / w, B=K_iw.real,
                            mass_scale=a_inf)
    assert a == pytest.approx(a_inf, rel=1e-9)
    np.testing.assert_allclose(fit.C, C, atol=1e-9 * b)
    assert fit.passive and fit.D == 0.0 and fit.fit_error < 1e-9
    np.testing.assert_allclose(fit.A, A)  # the poles stay
    with pytest.raises(ValueError, match="mass_scale"):
        refit_residues(start, t=t, k=exact.impulse(t), freqs=w, A=K_iw.imag / w, B=K_iw.real, mass_scale=0.0)


def test_refit_residues_is_robust_to_a_few_frequencies_no_causal_model_fits():
    """The exact memory of the test above with its data broken at three of 25 frequencies (1.6-1.8 rad/s:
    A + 0.3 a∞, B − 0.5 b, a narrow non-causal feature such as a BEM mesh's non-reciprocal coupling).  Plain
    least squares (``robust_iterations=0``) spreads them over all frequencies: a∞ 4 % off.  The reweighted
    fit leaves them out and returns C and a∞ to 1e-9 (the other 22 frequencies are exact)."""
    b, z, w0, a_inf = 2.0e6, 0.3, 0.8, 3.0e6
    A = np.array([[0.0, 1.0], [-w0 ** 2, -2 * z * w0]])
    C = np.array([[0.0, b]])
    w = np.linspace(0.1, 2.5, 25)
    K_iw = (b * 1j * w) / (w0 ** 2 - w ** 2 + 2j * z * w0 * w)
    t = np.arange(0.0, 40.0, 0.05)
    exact = SisoFit(i=2, j=4, A=A, B=np.array([[0.0], [1.0]]), C=C, order=2, fit_error=0.0, stable=True,
                    passive=True)
    start = dataclasses.replace(exact, C=1.4 * C + np.array([[1e5, 0.0]]), fit_error=0.1)
    bad = (w > 1.5) & (w < 1.85)
    assert bad.sum() == 3
    A_d = np.where(bad, a_inf + K_iw.imag / w + 0.3 * a_inf, a_inf + K_iw.imag / w)
    B_d = np.where(bad, K_iw.real - 0.5 * b, K_iw.real)
    kw = dict(t=t, k=exact.impulse(t), freqs=w, A=A_d, B=B_d, mass_scale=a_inf, check_passive=False)
    _, a_plain = refit_residues(start, robust_iterations=0, **kw)
    assert abs(a_plain / a_inf - 1) > 0.01  # the broken frequencies do pull plain least squares
    fit, a = refit_residues(start, **kw)
    assert a == pytest.approx(a_inf, rel=1e-9)
    np.testing.assert_allclose(fit.C, C, atol=1e-9 * b)


def test_viscous_ramp_and_exponential():
    b = np.array([1.0, 2.0, 0.0, 4.0, 0.0, 6.0])
    v = viscous_ramp(np.array([0.0, 0.5, 1.0, 2.0]), b=b, omega_v=1.0)
    np.testing.assert_allclose(v[0], b)  # eq (82)
    np.testing.assert_allclose(v[2], 0.0)  # eq (83)
    np.testing.assert_allclose(v[1], 0.5 * b)  # eq (81)
    np.testing.assert_allclose(v[3], 0.0)
    np.testing.assert_allclose(viscous_exponential(np.array([0.0, 2.0]), b=b, lam=0.5), np.outer([1, np.exp(-1)], b))
    with pytest.raises(ValueError, match="omega_v must be a positive"):
        viscous_ramp([0.1], b=b, omega_v=0.0)
    with pytest.raises(ValueError, match="b must be >= 0"):
        viscous_ramp([0.1], b=-b, omega_v=1.0)


def test_eigen_logarithm_equals_scipy_logm():
    import scipy.linalg as sla

    from shipcast.hydro.radiation import _logm_diag

    rng = np.random.default_rng(11)
    Q = rng.normal(size=(8, 8))
    Ac = Q @ np.diag(-rng.uniform(0.1, 2.0, 8)) @ np.linalg.inv(Q)  # stable, real, diagonalisable
    Ad = sla.expm(0.25 * Ac)
    np.testing.assert_allclose(_logm_diag(Ad), np.real(sla.logm(Ad)), atol=1e-9 * np.abs(Ac).max())
    np.testing.assert_allclose(_logm_diag(Ad) / 0.25, Ac, atol=1e-8 * np.abs(Ac).max())


@pytest.mark.slow
def test_damping_check_names_dof_and_frequencies():
    """Negative B_ii (what an unlidded or too-coarse BEM solve gives near irregular frequencies)
    is an error naming the DOF and the frequencies; a non-PSD sym(B) with B_ii ≥ 0 a warning."""
    from shipcast.hydro.radiation import DampingDataError, DampingDataWarning, build_radiation_model, check_damping

    w, B = _data(nw=60, w_hi=4.0)
    A = np.zeros_like(B) + np.eye(6)[None] * 1e6
    assert check_damping(w, B) == ([], [])
    bad = B.copy()
    k = np.flatnonzero((w > 2.5) & (w < 2.7))
    bad[k, 3, 3] = -0.2 * B[:, 3, 3].max()
    errs, _ = check_damping(w, bad)
    assert len(errs) == 1 and "B_44 (roll) < 0" in errs[0] and f"{w[k[0]]:.3g}" in errs[0]
    with pytest.raises(DampingDataError, match=r"B_44 \(roll\) < 0 at ω = "):
        build_radiation_model(w, A, bad)
    coupled = B.copy()
    coupled[:, 1, 3] = coupled[:, 3, 1] = 2.0 * np.sqrt(B[:, 1, 1] * B[:, 3, 3])  # |B24| > √(B22 B44)
    errs, warns = check_damping(w, coupled)
    assert errs == [] and len(warns) == 1 and "not positive semi-definite" in warns[0]
    with pytest.warns(DampingDataWarning, match="not positive semi-definite"):
        build_radiation_model(w, A, coupled, damping_check="warn")


def test_non_reciprocal_data_fitted_as_given():
    """A coarse BEM mesh breaks B_ij = B_ji by a few %; the model then fits K_ij and K_ji apart
    (and keeps A∞ as computed), so it reproduces the database the FD solve uses; symmetric data
    keep one shared fit."""
    from shipcast.hydro.radiation import build_radiation_model

    w, B = _data(nw=200, w_hi=6.0)
    B[:, 1, 3] = B[:, 3, 1] = 0.5 * np.sqrt(B[:, 1, 1] * B[:, 3, 3])
    A = np.zeros_like(B) + np.eye(6)[None] * 1e6
    sym = build_radiation_model(w, A, B, damping_check="off")
    assert {(f.i, f.j) for f in sym.fits if f.i != f.j} == {(1, 3), (3, 1)}
    f13 = [f for f in sym.fits if (f.i, f.j) == (1, 3)][0]
    f31 = [f for f in sym.fits if (f.i, f.j) == (3, 1)][0]
    assert f13.A is f31.A
    B2 = B.copy()
    B2[:, 3, 1] *= 1.05
    asym = build_radiation_model(w, A, B2, damping_check="off")
    D = asym.freq_response(w)
    band = (w > 0.5) & (w < 2.0)
    np.testing.assert_allclose(D.real[band, 1, 3], B2[band, 1, 3], rtol=0.02)
    np.testing.assert_allclose(D.real[band, 3, 1], B2[band, 3, 1], rtol=0.02)
    r = D.real[band, 3, 1] / D.real[band, 1, 3]
    assert np.all(np.abs(r - 1.05) < 0.01)
