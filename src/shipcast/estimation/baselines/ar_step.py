"""The AR baselines' per-sample arithmetic compiled (numba): what ``ar`` and ``long-ar`` do after every sample of
a stream, and inside the ``default`` forecaster's stream (:mod:`.combination_step`).

:meth:`.estimators.ARPredictor.update` on a regular sample without a refit hands the held value, the ring write
and the estimate (the one-step forecast corrected by the gain) to :func:`update`; :meth:`~.estimators.ARPredictor.
predict` hands the forecast rows' products with the lags to :func:`forecast`.  The same sums as the numpy path's
``einsum`` and ``matmul``, in loop order: equal to them to round-off (tests/test_estimation_baselines.py, the
per-sample path against the batch path; tests/test_estimation_compiled_steps.py).

Why compiled: each is 4-6 numpy calls on a few hundred numbers, ~1 µs of call overhead each, twice per sample
per AR; one compiled call costs ~0.5 µs (bench/bench_default_cost.py --path per-sample --horizons stream).
Refits, gaps and restarts stay in numpy.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["update", "forecast"]


@njit(cache=True, error_model="numpy", nogil=True)
def update(zc, last, hist, i, L, phi, mu, gain, est_sigma, onestep_sigma, est, sig):
    """One regular sample ``zc`` (m,) with the fits in force: the held value (``last``, updated: the value, or the
    last one held where it is NaN) written to the double ring ``hist`` (m, 2L) at slot ``i``, and the estimate
    ``est`` and its σ ``sig`` (m,): ẑ = μ + Σ_p φ_p (z_{t−1−p} − μ), then ẑ + g (z − ẑ) where z is measured."""
    m, P = phi.shape
    for c in range(m):
        x = zc[c]
        fin = math.isfinite(x)
        if fin:
            last[c] = x
        val = last[c]
        hist[c, i] = val
        hist[c, i + L] = val
        acc = 0.0
        for p in range(P):
            acc += phi[c, p] * (hist[c, i + L - 1 - p] - mu[c])
        zhat = mu[c] + acc
        if fin:
            est[c] = zhat + gain[c] * (val - zhat)
            sig[c] = est_sigma[c]
        else:
            est[c] = zhat
            sig[c] = onestep_sigma[c]


@njit(cache=True, error_model="numpy", nogil=True)
def forecast(hist, i, L, rows, mu, pm):
    """The forecasts ``pm`` (H, m) = μ + rows (m, H, P) · (z_t − μ, …, z_{t−P+1} − μ), newest first, from the
    double ring ``hist`` (m, 2L) whose newest value is at slot ``i``."""
    m, H, P = rows.shape
    for c in range(m):
        for h in range(H):
            acc = 0.0
            for p in range(P):
                acc += rows[c, h, p] * (hist[c, i + L - p] - mu[c])
            pm[h, c] = mu[c] + acc
