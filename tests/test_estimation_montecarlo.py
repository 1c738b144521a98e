"""Monte Carlo check of the discrete filter on data simulated from the DD-963 model itself.

Exact discretisation (Φ = e^{AΔt}, Van Loan Qd, Rd = V/dt), seeded generator, the report's
sway-roll-yaw case and noise. The filter is then exactly the optimal filter for the data, so

* the empirical RMS error of each output equals √diag(C P Cᵀ) up to sampling error;
* the NEES mean lies in its 95 % χ² band, with the band widened for the error's correlation;
* the innovations are white, so the NIS mean lies in the plain χ²(N·p)/N band.

Sampling error of the RMS (computed in the test, not assumed): the error e_k = C x̃_k of the
steady filter is a Gauss-Markov sequence with autocovariance R(j) = C F^j P Cᵀ, F = (I − K H) Φ.
For the sample mean square m̂ of N samples, Var(m̂)/R(0)² = (2/N) Σ_{j∈ℤ} ρ(j)², ρ = R/R(0),
and the relative standard error of the RMS is half the square root of that. The Σ ρ² is summed
in closed form with Kronecker products: Σ_{j≥0} (c F^j b)² = (c⊗c)(I − F⊗F)⁻¹(b⊗b), b = P cᵀ.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from shipcast.estimation import chi2_mean_band, design_discrete, nees, report_noise, run_filter, simulate_sampled
from shipcast.models import sway_roll_yaw
from shipcast.estimation.tables import SRY_NOMINAL, SRY_MEASURED

DT = 0.2  # s
N = 50_000  # samples (10 000 s of sea)


@pytest.fixture(scope="module")
def case():
    model = sway_roll_yaw(**SRY_NOMINAL)
    V = report_noise("sway-roll-yaw")
    filt = design_discrete(model, measured=SRY_MEASURED, V=V, dt=DT)
    rho = np.abs(np.linalg.eigvals(filt.F)).max()
    burn = int(np.ceil(np.log(1e-6) / np.log(rho)))  # the x̂₀ = 0 transient decays to 1e-6
    rec = simulate_sampled(model, dt=DT, n_steps=N + burn, rng=np.random.default_rng(20260512), measured=SRY_MEASURED,
                           V=V)
    run = run_filter(filt, rec.z, mode="steady")
    return model, filt, rec, run, burn


def _rms_relative_standard_error(F, P, c, n_samples):
    b = P @ c
    n = P.shape[0]
    s_pos = np.kron(c, c) @ np.linalg.solve(np.eye(n * n) - np.kron(F, F), np.kron(b, b))
    r0 = c @ b
    sum_rho2 = (2 * s_pos - r0 ** 2) / r0 ** 2  # all lags j ∈ ℤ
    return 0.5 * np.sqrt(2 * sum_rho2 / n_samples)


def test_empirical_rms_error_matches_filter_sigma(case):
    model, filt, rec, run, burn = case
    C = model.output_rows(SRY_MEASURED)
    err = (rec.x[burn:] - run.x[burn:]) @ C.T
    emp = np.sqrt(np.mean(err ** 2, axis=0))
    theory = np.sqrt(np.diag(C @ filt.P_post @ C.T))
    for i, nm in enumerate(SRY_MEASURED):
        se = _rms_relative_standard_error(filt.F, filt.P_post, C[i], N)
        # ±5 % must be at least 3 standard errors for the test to mean something (here se ≈ 1.2–1.5 %)
        assert 0.05 >= 3 * se, f"{nm}: N too small, relative standard error {se:.4f}"
        assert emp[i] / theory[i] == pytest.approx(1.0, abs=0.05), f"{nm}: {emp[i]:.5g} vs {theory[i]:.5g}"


def test_nees_in_its_95_percent_band(case):
    """NEES q_k = x̃ᵀ P⁻¹ x̃ has mean n; for correlated x̃, Var(mean q) = (2/N)(2 tr(Y P⁻¹) − n), with
    Y = Σ_{j≥0} F^j P F^{jᵀ} (discrete Lyapunov Y = F Y Fᵀ + P). That sets the effective sample count
    N_eff = N n / (2 tr(Y P⁻¹) − n) used in the χ² band."""
    model, filt, rec, run, burn = case
    n = model.n_states
    P = filt.P_post
    q = nees(rec.x[burn:], run.x[burn:], P)
    Y = sla.solve_discrete_lyapunov(filt.F, P)
    n_eff = N * n / (2 * np.trace(Y @ np.linalg.inv(P)) - n)
    lo, hi = chi2_mean_band(dof=n, n_samples=int(n_eff))
    assert lo < q.mean() < hi, (q.mean(), lo, hi, n_eff)


def test_nis_white_innovations_in_band(case):
    model, filt, rec, run, burn = case
    p = len(SRY_MEASURED)
    lo, hi = chi2_mean_band(dof=p, n_samples=N)
    assert lo < run.nis[burn:].mean() < hi
    # whiteness: lag-1 normalised autocorrelation of each innovation channel within ±3/√N
    nu = run.innovations[burn:]
    for j in range(p):
        a = nu[:, j] - nu[:, j].mean()
        r1 = (a[1:] @ a[:-1]) / (a @ a)
        assert abs(r1) < 3 / np.sqrt(N)
