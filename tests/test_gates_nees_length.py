"""The NEES gate's band follows the run's own length: its false-failure rate is the nominal 5 % at any
duration, and a mis-tuned filter still fails it.

The band (``shipcast.testbench.scoring.metrics.chi2_band_of_series``) takes N_eff = N / τ_int with τ_int the
integrated autocorrelation time measured on the NEES series itself, corrected for the bias of the series' own
mean, and widens the χ² band by the Student quantile of the degrees of freedom ν = N / (2M + 1) with which a
window of M lags measures τ.  A short record (a few dozen τ) measures τ poorly, so its band is wide; a long one
tends to the plain χ² band.

Tolerances: a false-failure rate over R independent series is binomial(R, 0.05).  With R = 200 synthetic
series its standard deviation is 1.5 %, and the test accepts 5 % ± 3 SD (0.4–9.6 %); over 10 seeds of the
shipped scenario, 3 or more failures have probability 1.2 % under the nominal rate, so at most 2 are accepted.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import lfilter

from shipcast.measures import chi2_mean_band
from shipcast.testbench.scoring.metrics import _chi2_summary, chi2_band_of_series, integrated_autocorr_time

R, N = 200, 5000
#: the AR(1) coefficients of the Gaussian error components: two fast, two slow (a long tail, as the sway-yaw
#: error modes give the shipped case's NEES); e² has ρ(k) = φ^{2k}, so τ_int = (1 + φ²)/(1 − φ²): 19.5 and
#: 199.5, 109 samples for the sum, N / τ ≈ 46 (the shipped case at 600 s: τ ≈ 220, N / τ ≈ 23)
PHI = (0.95, 0.95, 0.995, 0.995)


def _nees_like(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """(R, N) series Σ_j e_j² / scale of unit-variance AR(1) components (χ²(4) marginals when scale = 1)."""
    out = np.zeros((R, N))
    for phi in PHI:
        w = rng.standard_normal((R, N + 2000)) * np.sqrt(1.0 - phi ** 2)
        e = lfilter([1.0], [1.0, -phi], w, axis=1)[:, 2000:]  # 2000 samples of burn-in: stationary
        out += e * e
    return out / scale


def _fail_rate(X: np.ndarray) -> float:
    return float(np.mean([not _chi2_summary(x, len(PHI))["in_band"] for x in X]))


def test_the_band_reduces_to_the_chi2_band_for_independent_samples():
    """τ = 1, a window of 0 lags against N: no correction, ν = N, the Student quantile → the normal one."""
    b = chi2_band_of_series(dof=3.0, n_samples=10 ** 7, tau=1.0, window=0)
    np.testing.assert_allclose(b["band"], chi2_mean_band(dof=3.0, n_samples=10 ** 7), rtol=1e-6)


def test_false_failures_are_nominal_on_a_short_correlated_record_and_a_mis_tuned_series_fails():
    rng = np.random.default_rng(20261224)
    X = _nees_like(rng)
    rate = _fail_rate(X)
    assert 0.004 <= rate <= 0.096, rate
    # the plain χ² band at N / τ̂ (no bias correction, no t: the shipped gate's band) fails more often on the
    # same series (paired: the same R records), about twice the nominal rate
    plain = []
    for x in X:
        tau = integrated_autocorr_time(x)
        lo, hi = chi2_mean_band(dof=len(PHI), n_samples=N / tau)
        plain.append(not lo <= x.mean() <= hi)
    assert np.mean(plain) > rate + 0.03, (np.mean(plain), rate)
    # a filter whose P is 1.5× too large (NEES mean 2.67 for dof 4) fails the band on most short records
    assert _fail_rate(_nees_like(rng, scale=1.5)) > 0.6


@pytest.mark.slow
def test_the_shipped_nees_gate_fails_at_the_nominal_rate_at_600_s_and_an_hour_and_catches_noise_x4():
    """The defect: at --duration 600s the optimal filter failed the shipped NEES gate on 3 of 10 seeds.  The
    linear engine samples the filter's own model exactly, so the filter is optimal and the NEES is over the full
    state (dof 16)."""
    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import load_scenario
    from shipcast.testbench.scoring.gates import gate_result, parse_gates

    scn0 = load_scenario("dd963_sry_ss5_model")
    spec = parse_gates(scn0.gates, source=scn0.source)

    def nees_passed(duration_s, seed, noise_scale=1.0):
        scn = replace(scn0, truth=replace(scn0.truth, duration_s=duration_s, seed=seed))
        if noise_scale != 1.0:
            noise = {c: noise_scale * v for c, v in scn0.sensors.noise.items()}
            scn = replace(scn, filter=replace(scn.filter, noise=noise))
        rep = gate_result(spec, run_scenario(scn, engine="linear"))
        return next(r for r in rep.results if r.name == "consistency.nees.mean").passed

    fails = sum(not nees_passed(600.0, seed) for seed in range(1, 11))
    assert fails <= 2, fails
    fails = sum(not nees_passed(3600.0, seed) for seed in range(101, 111))  # the shipped duration
    assert fails <= 2, fails
    # the filter told the sensors are 4× noisier than they are: its NEES mean is ~12 of 16 over an hour
    assert not nees_passed(3600.0, 101, noise_scale=4.0)
