"""The AR baselines' fast paths against naive references (shipcast.estimation.baselines.autoregression, .long_ar).

References, each independent of the code under test:
* the Gram matrix of an explicitly formed lag matrix (numpy's product Xᵀ X) for :func:`lag_gram`;
* a per-order least-squares fit (``numpy.linalg.lstsq``) and a forecast by running the AR recursion forward
  from each origin, for :func:`holdout_scores`.
Tolerances: round-off of sums over ~10³ products (relative 1e-12; the Gram matrix's entries are such sums).
"""

import numpy as np
import pytest
import scipy.signal as ss

from shipcast.estimation.baselines.autoregression import lag_gram
from shipcast.estimation.baselines.long_ar import holdout_scores


def _series(n=1200, seed=3):
    rng = np.random.default_rng(seed)
    return ss.lfilter([1.0], [1.0, -1.85, 0.9], rng.standard_normal(n + 500))[500:] + 0.4 * rng.standard_normal(n) + 0.3


@pytest.mark.parametrize("P, const, start", [(0, True, None), (1, False, None), (7, True, None), (7, True, 40),
                                             (60, False, None), (60, True, 61)])
def test_lag_gram_is_the_gram_matrix_of_the_lag_matrix(P, const, start):
    x = _series()
    s = P if start is None else start
    t = np.arange(s, x.size)
    cols = ([np.ones(t.size)] if const else []) + [x[t - j] for j in range(1, P + 1)] + [x[t]]
    X = np.column_stack(cols)
    ref = X.T @ X
    np.testing.assert_allclose(lag_gram(x, P, const=const, start=start), ref, rtol=1e-12,
                               atol=1e-12 * np.abs(ref).max())


def test_holdout_scores_equal_a_naive_fit_and_forecast():
    x = _series(900)
    orders, steps, frac = [0, 1, 3, 12], [1, 4, 9], 0.3
    n = x.size
    n_f = int(round((1 - frac) * n))
    P = max(orders)
    t = np.arange(P, n_f)
    var = np.var(x[n_f:])
    ref = []
    for p in orders:
        X = np.column_stack([np.ones(t.size)] + [x[t - j] for j in range(1, p + 1)])
        coef = np.linalg.lstsq(X, x[t], rcond=None)[0]
        total = 0.0
        for m in steps:
            err = []
            for o in range(n_f - 1, n - m):
                hist = list(x[o - p + 1: o + 1]) if p else []
                for _ in range(m):  # the recursion ẑ_{k+1} = c + Σ φ_i ẑ_{k+1−i}
                    nxt = coef[0] + sum(coef[i] * hist[-i] for i in range(1, p + 1))
                    hist.append(nxt)
                err.append(x[o + m] - (hist[-1] if p else coef[0]))
            total += np.mean(np.square(err)) / var
        ref.append(total)
    got = holdout_scores(x, orders=orders, steps=steps, holdout_frac=frac)
    # the fast path solves the normal equations with a relative 1e-12 ridge on the Gram matrix's diagonal
    np.testing.assert_allclose(got, ref, rtol=1e-8)
