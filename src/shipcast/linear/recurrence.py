"""Whole-record solution of the linear recurrence x_k = F x_{k-1} + B u_k, without a Python loop per step.

This is the steady-state Kalman filter's fast path: with a constant gain K the
posterior obeys x̂_k = (I − K H) Φ x̂_{k−1} + K z_k, an LTI recurrence driven by the data.

Why hand-written: scipy.signal.lfilter handles one transfer function at a time and
``scipy.signal.dlsim`` steps through time in a Python loop. A modal (diagonalised)
lfilter would need the eigenvectors of F, which are badly conditioned when the
model has repeated sea poles. The block recursion below uses only matrix products:

* the record is cut into blocks of L samples;
* inside every block the zero-initial-state response is one matrix product with the
  block-Toeplitz matrix of impulse responses F^m B (all blocks at once, BLAS);
* the block-end states are chained by s_{b+1} = F^L s_b + y_b (N/L small steps);
* the free response F^{i+1} s_b is added to every block with one einsum.

Arithmetic per sample is O(L·n·q + n²); ``bench/bench_filter.py`` measures it against
the per-step loop and filterpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linear_recurrence"]


def linear_recurrence(*, F: np.ndarray, B: np.ndarray, u: np.ndarray, x_init: np.ndarray,
                      block: int = 64) -> np.ndarray:
    """Solve x_k = F x_{k−1} + B u_k for k = 0 … N−1, given x_{−1} = ``x_init``.

    Parameters
    ----------
    F : (n, n) array
        Transition matrix of the recurrence.
    B : (n, q) array
        Input matrix.
    u : (N, q) array
        Inputs, one row per step (finite).
    x_init : (n,) array
        State before the first step.
    block : int
        Block length L (samples per block-Toeplitz product).

    Returns
    -------
    (N, n) array of states x_0 … x_{N−1}.
    """
    F = np.asarray(F, dtype=float)
    B = np.asarray(B, dtype=float)
    u = np.asarray(u, dtype=float)
    n, q = B.shape
    N = u.shape[0]
    if N == 0:
        return np.empty((0, n))
    L = int(max(1, min(block, N)))
    nb = -(-N // L)  # blocks, the last one zero-padded
    # powers F^1 … F^L and impulse responses F^0 B … F^{L-1} B
    Fpow = np.empty((L + 1, n, n))
    Fpow[0] = np.eye(n)
    for i in range(1, L + 1):
        Fpow[i] = F @ Fpow[i - 1]
    imp = Fpow[:L] @ B  # (L, n, q): imp[m] = F^m B
    # block lower-triangular Toeplitz T[i, j] = F^{i-j} B for j <= i, shape (L n, L q)
    T = np.zeros((L, n, L, q))
    for m in range(L):
        idx = np.arange(L - m)
        T[idx + m, :, idx, :] = imp[m]
    T = T.reshape(L * n, L * q)
    U = np.zeros((nb * L, q))
    U[:N] = u
    Y = (U.reshape(nb, L * q) @ T.T).reshape(nb, L, n)  # forced responses, zero initial state
    # chain the block initial states: s_0 = x_init, s_{b+1} = F^L s_b + Y[b, L-1]
    S = np.empty((nb, n))
    s = np.asarray(x_init, dtype=float).copy()
    FL = Fpow[L]
    for b in range(nb):  # N/L iterations of one (n, n) mat-vec
        S[b] = s
        s = FL @ s + Y[b, L - 1]
    X = Y + np.einsum("lij,bj->bli", Fpow[1:], S)
    return X.reshape(nb * L, n)[:N]
