"""The ``default`` forecaster's numerical kernels (:mod:`.combination`): the stacked SPD solve of its weights, the
exponentially weighted recursion of its moments, the shrunk running mean, and the plan of a horizon set on its grid."""

from __future__ import annotations

import numpy as np
import scipy.signal as ss

__all__ = ["spd_solve", "ew_filter", "horizon_plan", "quad_form", "stein_factor", "mean_var", "SPD_STACK"]

#: systems per solve from which :func:`spd_solve` beats numpy's LAPACK loop (the per-sample path's 48 stay below)
SPD_STACK = 512


def quad_form(a: np.ndarray, G: np.ndarray) -> np.ndarray:
    """aᵀGa over the last axes: ``a`` (…, C), ``G`` (…, C, C) → (…)."""
    return np.einsum("...i,...ij,...j->...", a, G, a)  # one loop nest: cheaper than a stacked matmul of 3×3s


def stein_factor(r: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """The positive-part factor 1 − ``r`` (r = q/e: the gain's chance value over the fitted weights'
    in-sample gain per pair) clipped to [0, 1] (NaN to 0) where ``ok``, else 1."""
    f = np.subtract(1.0, r, out=r)
    f[~ok] = 1.0
    np.minimum(f, 1.0, out=f)
    return np.fmax(f, 0.0, out=f)  # NaN (the min kept it) to 0


def mean_var(R: np.ndarray, dt: float, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(μ, v) (…, m) from the EW sums ``W`` (…, m, 3) = (Σ1, Σz, Σz²), the sensor noise ``R`` (m,) and the step
    ``dt`` s: v the variance about the raw mean, μ the raw mean shrunk toward 0 by the positive-part factor 1 − q/μ̂², q = (R + τ max(v − R, 0))/Σ1
    its sampling variance (white sensor noise R, the motion correlated over τ = 30 s of samples): a
    motion's mean is 0 unless the log shows an offset beyond the mean's own noise."""
    with np.errstate(invalid="ignore", divide="ignore"):
        raw = np.where(W[..., 0] > 0, W[..., 1] / W[..., 0], 0.0)
        v = np.maximum(np.where(W[..., 0] > 0, W[..., 2] / W[..., 0], 0.0) - raw * raw, 0.0)
        q = (R + (30.0 / dt) * np.maximum(v - R, 0.0)) / W[..., 0]
        f = 1.0 - q / (raw * raw)
        f = np.where(f > 0.0, np.minimum(f, 1.0), 0.0)  # clipped to [0, 1], NaN (no mean yet) to 0
    return raw * f, v


def spd_solve(G: np.ndarray, b: np.ndarray, ridge: np.ndarray | float = 0.0) -> np.ndarray:
    """x = (G + ridge I)⁻¹ b for a stack of small symmetric positive definite systems, ``G`` (…, C, C), ``b``
    (…, C), ``ridge`` broadcastable to (…): the Cholesky factor and the two triangular solves written out over
    the C² entries, each step one operation on the whole stack.  ``np.linalg.solve`` calls LAPACK once per
    matrix (a copy and a call for each 4×4): on the batch path's ~10⁴–10⁵ systems per block this is about twice
    as fast, and G + ridge I is never formed.  Equal to the LU solve to round-off (x's error ~ cond(G) ε either
    way)."""
    C = G.shape[-1]
    L = [[None] * C for _ in range(C)]
    for j in range(C):
        s = G[..., j, j] + ridge
        for k in range(j):
            s = s - L[j][k] * L[j][k]
        d = np.sqrt(s)
        L[j][j] = d
        for i in range(j + 1, C):
            s = G[..., i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k]
            L[i][j] = s / d
    y = [None] * C
    for i in range(C):  # L y = b
        s = b[..., i]
        for k in range(i):
            s = s - L[i][k] * y[k]
        y[i] = s / L[i][i]
    x = [None] * C
    for i in range(C - 1, -1, -1):  # Lᵀ x = y
        s = y[i]
        for k in range(i + 1, C):
            s = s - L[k][i] * x[k]
        x[i] = s / L[i][i]
    return np.stack(x, axis=-1)


def ew_filter(u: np.ndarray, lam: float, x0: np.ndarray) -> np.ndarray:
    """x_i = λ x_{i−1} + u_i along axis 0 from x_{−1} = ``x0``: (N, …) → (N, …)."""
    if u.shape[0] == 1:
        return (lam * x0 + u[0])[None]
    return ss.lfilter([1.0], [1.0, -lam], u, axis=0, zi=(lam * x0)[None])[0]


def horizon_plan(h: np.ndarray, dt: float, gsteps: np.ndarray) -> tuple:
    """For asked horizons ``h`` (H,) s, a sample step ``dt`` s and the grid's steps ``gsteps`` (Gn,): the components'
    query times (Q,) s, the two query columns around each horizon and the weight between them, the grid points
    around it with their linear and ln-h weights, the step-0 mask, and the same interpolations as matrices
    ((H, Gn) weights, (H, Gn) ln σ², (H, Q) forecasts).  ``DefaultForecaster._plan`` caches it per horizon set."""
    x = h / dt
    near = np.rint(x)
    exact = np.abs(x - near) < 1e-6
    lo = np.where(exact, near, np.floor(x)).astype(np.int64)
    hi = np.where(exact, near, np.floor(x) + 1).astype(np.int64)
    w = np.where(exact, 0.0, x - np.floor(x))
    q_steps, inv = np.unique(np.concatenate([lo, hi]), return_inverse=True)
    col_lo, col_hi = inv[:h.size], inv[h.size:]
    # the grid points around each horizon and the linear weight between them (flat outside the grid)
    gh = gsteps * dt
    g_lo = np.clip(np.searchsorted(gh, h, side="right") - 1, 0, gh.size - 1)
    g_hi = np.minimum(g_lo + 1, gh.size - 1)
    span = gh[g_hi] - gh[g_lo]
    g_w = np.where(span > 0, np.clip((h - gh[g_lo]) / np.where(span > 0, span, 1.0), 0.0, 1.0), 0.0)
    # σ² in ln h (exact for a power law σ² ∝ hᵏ, as at short horizons)
    with np.errstate(divide="ignore", invalid="ignore"):
        lspan = np.log(gh[g_hi]) - np.log(gh[g_lo])
        g_wl = np.where(lspan > 0, np.clip((np.log(np.maximum(h, gh[0])) - np.log(gh[g_lo]))
                                           / np.where(lspan > 0, lspan, 1.0), 0.0, 1.0), 0.0)
    zero = (lo == 0) & (w == 0.0)
    # the same linear interpolations as matrices over the grid (H, Gn): the weights' and ln σ²'s
    rows = np.arange(h.size)
    Wg = np.zeros((h.size, gh.size))
    np.add.at(Wg, (rows, g_lo), 1.0 - g_w)
    np.add.at(Wg, (rows, g_hi), g_w)
    Wl = np.zeros((h.size, gh.size))
    np.add.at(Wl, (rows, g_lo), 1.0 - g_wl)
    np.add.at(Wl, (rows, g_hi), g_wl)
    # the forecasts' interpolation between the query columns as one matrix (H, Q), for finite forecasts
    P = np.zeros((h.size, q_steps.size))
    np.add.at(P, (rows, col_lo), 1.0 - w)
    np.add.at(P, (rows, col_hi), w)
    return (q_steps * dt, col_lo, col_hi, w, (g_lo, g_hi, g_w, g_wl), zero,
           (Wg, Wl, bool(w.any()), P, 0.5 * Wl, bool(zero.any())))
