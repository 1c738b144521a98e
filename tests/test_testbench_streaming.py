"""Streamed sufficient statistics against their whole-series counterparts (testbench/scoring/running.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from shipcast.testbench.scoring import metrics as sc
from shipcast.testbench.scoring.running import Moments, autocorr_time_stream, chi2_summary_stream


def _chunks(x, size):
    return lambda: (x[a:a + size] for a in range(0, len(x), size))


def test_moments_in_blocks_are_np_std():
    rng = np.random.default_rng(2)
    x = 3.0 + rng.standard_normal((5000, 3)) * [1.0, 1e-3, 50.0]
    mask = rng.random((5000, 3)) < 0.7
    m = Moments(3)
    for a in range(0, 5000, 777):
        m.add(x[a:a + 777], mask[a:a + 777])
    for j in range(3):
        # Chan's merge against numpy's pairwise sum: both within a few ulps of the exact moments
        assert m.std()[j] == pytest.approx(np.std(x[mask[:, j], j]), rel=1e-13)
        assert m.n[j] == mask[:, j].sum()
    assert np.isnan(Moments(2).std()).all()


@pytest.mark.parametrize("size", [1000, 30000, 250000])
def test_streamed_autocorrelation_time_is_the_fft_one(size):
    rng = np.random.default_rng(1)
    x = lfilter([1.0], [1.0, -0.95], rng.standard_normal(200000))  # AR(1): τ_int = (1 + φ)/(1 − φ) = 39
    x[rng.random(x.size) < 0.05] = np.nan                            # left out, as in the whole-series estimate
    whole = sc.integrated_autocorr_time(x)
    assert whole == pytest.approx(39.0, rel=0.2)  # the estimator itself, against the AR(1) value
    # the same sums in another order: round-off only
    assert autocorr_time_stream(_chunks(x, size)) == pytest.approx(whole, rel=1e-10)


def test_a_window_beyond_max_lag_falls_back_to_the_whole_series():
    rng = np.random.default_rng(3)
    x = lfilter([1.0], [1.0, -0.99], rng.standard_normal(20000))  # τ_int ≈ 199: Sokal's window ≈ 1000 lags
    assert autocorr_time_stream(_chunks(x, 3000), max_lag=64) == pytest.approx(sc.integrated_autocorr_time(x),
                                                                             rel=1e-10)


def test_streamed_chi2_summary_is_nis_score():
    rng = np.random.default_rng(5)
    n = 60000
    v = (lfilter([1.0], [1.0, -0.8], rng.standard_normal((n, 3)), axis=0) ** 2).sum(axis=1) * (1 - 0.64)
    v[rng.random(n) < 0.02] = np.nan
    d = np.where(rng.random(n) < 0.1, 2, 3)
    whole = sc.nis_score(nis=v, dof=d)
    streamed = chi2_summary_stream(lambda: ((v[a:a + 7000], d[a:a + 7000]) for a in range(0, n, 7000)))
    assert set(streamed) == set(whole)
    for k, w in whole.items():
        assert np.allclose(streamed[k], w, rtol=1e-10, atol=0), k  # sums in another order: round-off only
    assert chi2_summary_stream(lambda: iter([(np.full(3, np.nan), 3)]))["dof"] == 0
