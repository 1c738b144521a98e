"""Autoregressive models of one sampled series: order selection, fit, forecast rows and ψ-weights.

A univariate AR(p) with a constant, z_t = c + Σ_{i=1..p} φ_i z_{t−i} + e_t (or c = 0), e_t white with variance σ²,
mean μ = c / (1 − Σφ).  In companion form s_t = [z_t, z_{t−1}, …, z_{t−p+1}]ᵀ (newest first),
s_{t+1} − μ = T (s_t − μ) + e_{t+1} e₁ with T's first row φ and the identity below it, so the m-step
forecast is

    ẑ_{t+m|t} = μ + r_m · (s_t − μ),   r_m = e₁ᵀ Tᵐ,                       (1)

and its error Σ_{j<m} ψ_j e_{t+m−j} has variance σ² Σ_{j<m} ψ_j², with ψ_j = (Tʲ)₁₁ = r_j[0] (the ψ-weights
of the MA(∞) form, ψ_0 = 1).  :func:`forecast_rows` returns the rows r_m for the asked steps once per
fit, so a forecast at every horizon is one small (H, p) · (p,) product.

Fitting is conditional least squares as statsmodels' ``AutoReg`` (``trend="c"`` or ``"n"``).  The
order is chosen as ``statsmodels.tsa.ar_model.ar_select_order`` chooses it (same common sample, hold-back = max_order,
same AIC/BIC definitions, ties to the lower order), but from one triangular factor R of the largest lag
matrix [X y] instead of max_order + 1 separate OLS fits: the residual sum of squares of the nested fit with
the first j columns is Σ_{i≥j} R_{i,y}².  R is the Cholesky factor of the Gram matrix [X y]ᵀ[X y], and that
Gram matrix is built without forming X (:func:`lag_gram`): a lag matrix's Gram matrix is Toeplitz up to
the window's ends, G_{i+1,j+1} = G_{i,j} + x_{s−1−i} x_{s−1−j} − x_{n−1−i} x_{n−1−j}, so its first row (one
correlation, O(n P)) and cumulative sums of the end products along the diagonals (O(P²)) give all of it,
against O(n P²) for a QR of X.  A fit's parameters are solved from the same factor and refined once on the
residuals (corrected semi-normal equations: the refinement computes Xᵀr by a correlation, so X is never
formed either), which brings them to the accuracy of a QR (tests/test_estimation_default.py compares them with
statsmodels' ``AutoReg`` to 1e-9).  A window whose Gram matrix is singular (constant, exactly periodic) falls
back to the QR of [X y].  tests/test_estimation_baselines.py checks the order search against ``ar_select_order``.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
import scipy.linalg as sla
import scipy.signal as ss

from ...conventions import ShipcastError

LOG = logging.getLogger(__name__)

__all__ = ["ARFit", "select_order", "information_criteria", "fit_ar", "fit_ar_order", "forecast_rows", "is_stationary",
           "lag_gram", "CRITERIA", "TRENDS"]

CRITERIA = ("aic", "bic")
TRENDS = ("c", "n")


@dataclass(frozen=True, eq=False)
class ARFit:
    """A fitted AR(p): ``order`` p, ``const`` c, ``phi`` (p,) φ_1 … φ_p, ``mean`` μ = c/(1 − Σφ) (the
    series' units), ``sigma2`` the innovation variance σ² (units²; statsmodels' ``sigma2``, SSR/nobs),
    ``nobs`` the samples of the fit, ``stationary`` whether every root of the companion matrix lies
    inside the unit circle."""

    order: int
    const: float
    phi: np.ndarray
    mean: float
    sigma2: float
    nobs: int
    stationary: bool


def _lag_matrix(x: np.ndarray, max_order: int, const: bool) -> tuple[np.ndarray, np.ndarray]:
    """y = x[P:] and X = [1, x_{t−1}, …, x_{t−P}] (the 1 only with ``const``) for t = P … n−1
    (statsmodels' column order)."""
    n = x.size
    c = int(const)
    X = np.empty((n - max_order, max_order + c))
    if c:
        X[:, 0] = 1.0
    if max_order:
        X[:, c:] = sliding_window_view(x, max_order)[:n - max_order, ::-1]  # row t−P: x_{t−1} … x_{t−P}
    return x[max_order:], X


def lag_gram(x: np.ndarray, max_order: int, *, const: bool, start: int | None = None) -> np.ndarray:
    """The Gram matrix [X y]ᵀ[X y] of :func:`_lag_matrix`'s columns [1 (with ``const``), x_{t−1}, …, x_{t−P}, x_t]
    over the rows t = ``start`` … n−1 (default P = ``max_order``), without forming X (see the module docstring):
    (c + P + 1, c + P + 1)."""
    x = np.asarray(x, float)
    n, P = x.size, int(max_order)
    s = P if start is None else int(start)
    if s < P or s >= n:
        raise ShipcastError(f"lag_gram: the first row t = {s} must lie in [{P}, {n})")
    g0 = np.correlate(x[s - P:], x[s:], mode="valid")[::-1]  # g0[k] = Σ_t x_t x_{t−k}, k = 0 … P
    # the end products along each diagonal k: A[l, k] = x_{s−1−l} x_{s−1−l−k}, B[l, k] = x_{n−1−l} x_{n−1−l−k};
    # Dz[i, k] = Σ_{l<i} (A − B)[l, k] is what G_{i,i+k} (lag indices) adds to G_{0,k}
    head = np.zeros(2 * P + 1)
    head[:min(s, 2 * P + 1)] = x[s - 1::-1][:2 * P + 1] if s else 0.0
    tail = np.zeros(2 * P + 1)
    tail[:min(n, 2 * P + 1)] = x[::-1][:2 * P + 1]
    idx, low, diag, perm = _gram_indices(P)
    Dz = np.zeros((P + 1, P + 1))
    if P:
        np.cumsum(head[:P, None] * head[idx] - tail[:P, None] * tail[idx], axis=0, out=Dz[1:])
    c = int(const)
    G = np.empty((c + P + 1, c + P + 1))
    G[c:, c:] = g0[diag] + Dz[low, diag]
    if c:
        S = np.concatenate([[0.0], np.cumsum(x)])
        j = np.arange(P + 1)
        sums = S[n - j] - S[s - j]  # Σ_t x_{t−j}
        G[0, 0] = n - s
        G[0, 1:] = G[1:, 0] = sums[perm]
    return G


@functools.lru_cache(maxsize=32)
def _gram_indices(P: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Index tables of :func:`lag_gram` for P lags: ``idx`` (P, P + 1) l + k, and for the columns in order
    [x_{t−1}, …, x_{t−P}, x_t] (lag indices ``perm`` = 1 … P, 0) the lower lag index and the diagonal of each entry."""
    perm = np.r_[np.arange(1, P + 1), 0]
    idx = np.arange(P)[:, None] + np.arange(P + 1)[None, :]
    low = np.minimum(perm[:, None], perm[None, :])
    diag = np.abs(perm[:, None] - perm[None, :])
    for a in (perm, idx, low, diag):
        a.setflags(write=False)
    return idx, low, diag, perm


@functools.lru_cache(maxsize=64)
def _hankel_indices(p: int) -> tuple[np.ndarray, np.ndarray]:
    """(k + j (p, p) for k = 1 … p, j = 0 … p − 1; k (p,)) of :func:`forecast_rows`."""
    k = np.arange(1, p + 1)
    idx = k[:, None] + np.arange(p)[None, :]
    for a in (k, idx):
        a.setflags(write=False)
    return idx, k


def _lag_factor(x: np.ndarray, max_order: int, const: bool, start: int | None = None) -> np.ndarray | None:
    """The upper Cholesky factor of :func:`lag_gram`, or None where it is (numerically) singular."""
    try:
        return sla.cholesky(lag_gram(x, max_order, const=const, start=start), lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None


def select_order(x: np.ndarray, *, max_order: int, criterion: Literal["aic", "bic"] = "aic",
                 trend: Literal["c", "n"] = "c") -> int:
    """The AR order 0 … ``max_order`` minimising AIC or BIC on the common sample t ≥ max_order (the first
    minimum: ties go to the lower order, as statsmodels' stable sort)."""
    return int(np.argmin(information_criteria(x, max_order=max_order, criterion=criterion, trend=trend)))


def information_criteria(x: np.ndarray, *, max_order: int, criterion: Literal["aic", "bic"] = "aic",
                         trend: Literal["c", "n"] = "c") -> np.ndarray:
    """AIC or BIC (max_order + 1,) of the AR(p) fits p = 0 … max_order on the common sample t ≥ max_order,
    with a constant (``trend="c"``) or about zero (``"n"``).

    The criteria are statsmodels': −2 llf + 2 (p + 1) (AIC) or + ln(nobs)(p + 1) (BIC), llf =
    −nobs/2 (ln 2πσ̂² + 1), σ̂² = SSR/nobs (OLS's df_model = p, the constant not counted, plus 1).
    """
    x = np.asarray(x, float)
    if criterion not in CRITERIA:
        raise ShipcastError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if trend not in TRENDS:
        raise ShipcastError(f"trend must be one of {TRENDS}, got {trend!r}")
    if x.size < max_order + 3:
        raise ShipcastError(f"an AR order search up to {max_order} needs more than {max_order + 2} samples, "
                            f"got {x.size}")
    c = int(trend == "c")
    nobs = x.size - max_order
    # R of [X y] (Cholesky of its Gram matrix, or a QR where that is singular): its last column holds Qᵀy,
    # so the SSR of the fit on the first c + j columns is the sum of that column's squares from row c + j on
    r = _lag_factor(x, max_order, bool(c))
    if r is None or not np.all(np.isfinite(r)):
        y, X = _lag_matrix(x, max_order, bool(c))
        r = np.linalg.qr(np.column_stack([X, y]), mode="r")
    tail = r[:, -1] ** 2
    ssr = np.cumsum(tail[::-1])[::-1][c:]  # ssr[j] = Σ_{i≥c+j} R[i, −1]²: (the constant and) j lags
    floor = 1e-300
    if r.shape[0] > 1 and np.any(np.abs(np.diag(r)[:-1]) < 1e-12 * max(1.0, float(np.abs(r[0, 0])))):
        # a (numerically) rank-deficient lag matrix: a constant or exactly periodic window
        LOG.warning("AR order search: the lag matrix is rank deficient (a constant or exactly periodic window)")
    sigma2 = np.maximum(ssr, floor) / nobs
    llf = -0.5 * nobs * (np.log(2.0 * math.pi * sigma2) + 1.0)
    df = np.arange(max_order + 1) + 1.0  # statsmodels' df_model + 1 = p + 1 (OLS's df_model leaves out a constant)
    pen = 2.0 * df if criterion == "aic" else math.log(nobs) * df
    return -2.0 * llf + pen


def fit_ar(x: np.ndarray, *, max_order: int, criterion: Literal["aic", "bic"] = "aic",
           trend: Literal["c", "n"] = "c") -> ARFit:
    """Select the order (:func:`select_order`) and fit AR(p) (:func:`fit_ar_order`), with a constant
    (``trend="c"``: the mean is fitted, e.g. a static heel or a sensor offset) or about zero (``"n"``).

    ``x`` (n,) must be finite (the caller fills dropouts).  Raises :class:`ShipcastError` for a
    series that is too short or not finite.
    """
    x = np.asarray(x, float)
    if not np.all(np.isfinite(x)):
        raise ShipcastError(f"fit_ar: the series holds {int((~np.isfinite(x)).sum())} non-finite samples")
    return fit_ar_order(x, select_order(x, max_order=max_order, criterion=criterion, trend=trend), trend=trend)


def fit_ar_order(x: np.ndarray, p: int, *, trend: Literal["c", "n"] = "c") -> ARFit:
    """AR(``p``) of ``x`` (n,) finite by conditional least squares on t ≥ p, with a constant
    (``trend="c"``) or about zero (``"n"``): statsmodels ``AutoReg(x, lags=p, trend=trend).fit()``'s
    parameters and σ² = SSR/nobs (AutoReg's pseudo-inverse is an SVD, ~30 ms at p = 80;
    tests/test_estimation_default.py checks the two agree), from the factor of :func:`lag_gram` and one
    refinement on the residuals (the module docstring), or a QR of the lag matrix where the Gram matrix is singular."""
    x = np.asarray(x, float)
    c = int(trend == "c")
    k = c + p
    y = x[p:]
    if k:
        r = _lag_factor(x, p, bool(c))
        if r is not None and np.all(np.isfinite(r)):
            factor = (r[:k, :k], False)
            params = sla.solve_triangular(r[:k, :k], r[:k, k], check_finite=False)
            resid = _ar_residuals(x, params, p, c)
            params = params + sla.cho_solve(factor, _lag_correlation(x, resid, p, c), check_finite=False)
            resid = _ar_residuals(x, params, p, c)
        else:
            y_, X = _lag_matrix(x, p, bool(c))
            rq = sla.qr(np.column_stack([X, y_]), mode="r")[0]
            params = sla.solve_triangular(rq[:k, :k], rq[:k, k])
            resid = y - X @ params
    else:
        params, resid = np.zeros(0), y
    nobs = y.size
    sigma2 = float(resid @ resid) / nobs
    if trend == "c":
        const, phi = float(params[0]), params[1:].copy()
        s = 1.0 - float(phi.sum())
        mean = const / s if abs(s) > 1e-12 else float(np.mean(x))
    else:
        const, phi, mean = 0.0, params.copy(), 0.0
    stationary = True
    if p > 0:
        stationary = is_stationary(phi)
        if not stationary:
            LOG.warning("AR(%d) fit is not stationary (a companion root on or outside the unit circle): "
                        "its long-horizon forecasts grow", p)
    phi.setflags(write=False)
    return ARFit(order=p, const=const, phi=phi, mean=mean, sigma2=sigma2, nobs=int(nobs), stationary=stationary)


def _ar_residuals(x: np.ndarray, params: np.ndarray, p: int, c: int) -> np.ndarray:
    """y − X params for :func:`_lag_matrix`'s columns, by a convolution (X is never formed): (n − p,)."""
    fitted = np.convolve(x, np.r_[0.0, params[c:]])[p: x.size]  # Σ_j φ_j x_{t−j}, t = p … n−1
    if c:
        fitted = fitted + params[0]
    return x[p:] - fitted


def _lag_correlation(x: np.ndarray, r: np.ndarray, p: int, c: int) -> np.ndarray:
    """Xᵀr (c + p,) for :func:`_lag_matrix`'s columns and a vector ``r`` over its rows, by a correlation."""
    lags = np.correlate(x[:x.size - 1], r, mode="valid")[::-1] if p else np.zeros(0)  # Σ_t r_t x_{t−j}, j = 1 … p
    return np.r_[r.sum(), lags] if c else lags


def is_stationary(phi: np.ndarray) -> bool:
    """Whether x_t = Σ φ_i x_{t−i} (``phi`` (p,)) is stationary: every root of z^p − φ₁z^{p−1} − … − φ_p (the
    companion matrix's eigenvalues) inside the unit circle.  By the Schur-Cohn step-down recursion (Levinson's,
    reversed): the polynomial a = (1, −φ₁, …, −φ_p) is stable iff every reflection coefficient k_m = a_m of
    a⁽ᵐ⁻¹⁾_i = (a⁽ᵐ⁾_i − k_m a⁽ᵐ⁾_{m−i}) / (1 − k_m²) has |k_m| < 1 (O(p²), against the eigenvalues' O(p³))."""
    a = -np.asarray(phi, dtype=float)
    for m in range(a.size, 0, -1):
        k = a[m - 1]
        if not abs(k) < 1.0:
            return False
        a = (a[:m - 1] - k * a[m - 2::-1]) / (1.0 - k * k) if m > 1 else a[:0]
    return True


def forecast_rows(fit: ARFit, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows r_m = e₁ᵀ Tᵐ (len(steps), p) of eq (1) and the forecast error variances σ² Σ_{j<m} ψ_j²
    (len(steps),) for the steps m ≥ 0 (samples).  r_0 = e₁ (the forecast at step 0 is z_t itself,
    variance 0).  The ψ-weights come from one recursive filter (the impulse response of 1/φ(B)), and the rows
    from them at once: r_m[j] = Σ_{k=1..min(m, p)} ψ_{m−k} φ_{k+j} (φ_i = 0 for i > p), the m-step forecast's
    weight on z_{t−j}.  For p = 0 the rows are (len(steps), 0) and the variance is σ² for every m ≥ 1."""
    steps = np.asarray(steps, dtype=np.int64).reshape(-1)
    p = fit.order
    m_max = int(steps.max()) if steps.size else 0
    imp = np.zeros(m_max + 1)
    imp[0] = 1.0
    psi = ss.lfilter([1.0], np.concatenate(([1.0], -np.asarray(fit.phi, float))), imp) if p > 0 else imp
    rows = np.zeros((steps.size, p))
    if p > 0:
        phi_pad = np.zeros(2 * p + 1)
        phi_pad[1:p + 1] = fit.phi
        hankel, k = _hankel_indices(p)
        F = phi_pad[hankel]  # F[k − 1, j] = φ_{k+j}, k = 1 … p
        back = steps[:, None] - k[None, :]  # m − k
        Psi = np.where(back >= 0, psi[np.maximum(back, 0)], 0.0)  # (len(steps), p) ψ_{m−k}
        rows = Psi @ F
        rows[steps == 0] = np.eye(1, p)[0]
    cum = np.concatenate([[0.0], np.cumsum(psi[:-1] ** 2)])  # cum[m] = Σ_{j<m} ψ_j²
    return rows, fit.sigma2 * cum[steps]
