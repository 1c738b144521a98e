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
from shipcast.estimation.report.tables import SRY_NOMINAL, SRY_MEASURED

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
        # ±5 % must be at least 3 standard errors for the test to mean something (here se ≈ 0.9–1.1 %)
        assert 0.05 >= 3 * se, f"{nm}: N too small, relative standard error {se:.4f}"
        print(f"MC steady sway-roll-yaw {nm}: empirical/theory RMS error {emp[i] / theory[i]:.4f} (se {se:.4f})")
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
    print(f"MC steady sway-roll-yaw NEES mean {q.mean():.4f}, 95 % band [{lo:.4f}, {hi:.4f}] (n = {n}, N_eff {n_eff:.0f})")
    assert lo < q.mean() < hi, (q.mean(), lo, hi, n_eff)


def test_nis_white_innovations_in_band(case):
    model, filt, rec, run, burn = case
    p = len(SRY_MEASURED)
    lo, hi = chi2_mean_band(dof=p, n_samples=N)
    print(f"MC steady sway-roll-yaw NIS mean {run.nis[burn:].mean():.4f}, 95 % band [{lo:.4f}, {hi:.4f}]")
    assert lo < run.nis[burn:].mean() < hi
    # whiteness: lag-1 normalised autocorrelation of each innovation channel within ±3/√N
    nu = run.innovations[burn:]
    for j in range(p):
        a = nu[:, j] - nu[:, j].mean()
        r1 = (a[1:] @ a[:-1]) / (a @ a)
        assert abs(r1) < 3 / np.sqrt(N)


# ---------------------------------------------------------------------------- time-varying transient, heave-pitch
M_RUNS, K_STEPS, DT_TV = 2000, 10, 0.2  # independent records, steps each, s


@pytest.fixture(scope="module")
def transient():
    """M independent records of the heave-pitch model, each started from its stationary law N(0, X).

    The time-varying filter started at x̂ = 0, P0 = X is then the exact optimal filter from the first
    sample on, and P_k (not the steady P) is its error covariance: the transient is what is tested.
    Data by the exact discretisation (Φ = e^{AΔt}, Van Loan Qd, Rd = V/dt), vectorised over the runs.
    """
    from shipcast.estimation.report.tables import HP_MEASURED, HP_NOMINAL
    from shipcast.models import heave_pitch
    model = heave_pitch(**HP_NOMINAL)
    V = report_noise("heave-pitch")
    filt = design_discrete(model, measured=HP_MEASURED, V=V, dt=DT_TV)
    rng = np.random.default_rng(20261213)
    n, p = model.n_states, len(HP_MEASURED)

    def sqrt_psd(Q):
        w, U = np.linalg.eigh(0.5 * (Q + Q.T))
        return U * np.sqrt(np.clip(w, 0, None))

    Lx, Lq, Lr = sqrt_psd(filt.X), sqrt_psd(filt.Qd), np.linalg.cholesky(filt.Rd)
    x = np.empty((M_RUNS, K_STEPS, n))
    x[:, 0] = rng.standard_normal((M_RUNS, n)) @ Lx.T
    for k in range(1, K_STEPS):
        x[:, k] = x[:, k - 1] @ filt.Phi.T + rng.standard_normal((M_RUNS, n)) @ Lq.T
    z = x @ filt.H.T + rng.standard_normal((M_RUNS, K_STEPS, p)) @ Lr.T
    est = np.stack([run_filter(filt, z[r], mode="time-varying").x for r in range(M_RUNS)])
    P = run_filter(filt, z[0], mode="time-varying", store_P=True).P  # data-independent: the same for every run
    return model, filt, x, est, P, HP_MEASURED


def test_time_varying_rms_error_matches_P_k(transient):
    """Empirical RMS error of heave and pitch over the M runs at the first sample (P_0 = update of X,
    far from the steady P) and at the last, against √diag(C P_k Cᵀ), ±5 %.

    The M errors at one step are independent N(0, σ_k²): the relative standard error of their RMS is
    1/√(2M) = 1.6 %, so ±5 % is 3.2 standard errors. That P_0 differs from the steady P by more than
    the tolerance is asserted too, so the check sees the transient.
    """
    model, filt, x, est, P, meas = transient
    C = model.output_rows(meas)
    se = 1 / np.sqrt(2 * M_RUNS)
    assert 0.05 >= 3 * se
    for k in (0, K_STEPS - 1):
        err = (x[:, k] - est[:, k]) @ C.T
        emp = np.sqrt(np.mean(err ** 2, axis=0))
        theory = np.sqrt(np.diag(C @ P[k] @ C.T))
        print(f"MC time-varying heave-pitch step {k}: empirical/theory RMS error "
              + ", ".join(f"{nm} {r:.4f}" for nm, r in zip(meas, emp / theory)))
        assert emp / theory == pytest.approx(np.ones(len(meas)), abs=0.05), (k, emp, theory)
    steady = np.sqrt(np.diag(C @ filt.P_post @ C.T))
    assert np.all(np.sqrt(np.diag(C @ P[0] @ C.T)) / steady > 1.10)


def test_time_varying_nees_in_band(transient):
    """NEES q = x̃ᵀ P_k⁻¹ x̃ ~ χ²(n) at every step.

    (a) first step: M independent values, 97.5 % χ² band of their mean;
    (b) all steps: the per-run average q̄_r over the K steps is iid across runs with mean n; its
        spread is estimated from the runs (CLT, M = 2000), 97.5 % two-sided band mean ± 2.24 σ̂/√M.
    Two checks at 97.5 % each: 95 % for the pair (Bonferroni).
    """
    model, filt, x, est, P, meas = transient
    n = model.n_states
    q = np.stack([nees(x[:, k], est[:, k], P[k]) for k in range(K_STEPS)], axis=1)  # (M, K)
    lo, hi = chi2_mean_band(dof=n, n_samples=M_RUNS, confidence=0.975)
    assert lo < q[:, 0].mean() < hi, (q[:, 0].mean(), lo, hi)
    qbar = q.mean(axis=1)
    half = 2.24 * qbar.std(ddof=1) / np.sqrt(M_RUNS)
    print(f"MC time-varying heave-pitch NEES: first step {q[:, 0].mean():.3f} in [{lo:.3f}, {hi:.3f}]; "
          f"all steps {qbar.mean():.3f} in [{n - half:.3f}, {n + half:.3f}] (n = {n})")
    assert abs(qbar.mean() - n) < half, (qbar.mean(), n, half)
