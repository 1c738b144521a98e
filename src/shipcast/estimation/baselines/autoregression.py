"""Autoregressive models of one sampled series: order selection, fit, forecast rows and ψ-weights.

A univariate AR(p) with a constant, z_t = c + Σ_{i=1..p} φ_i z_{t−i} + e_t (or c = 0), e_t white with variance σ²,
mean μ = c / (1 − Σφ).  In companion form s_t = [z_t, z_{t−1}, …, z_{t−p+1}]ᵀ (newest first),
s_{t+1} − μ = T (s_t − μ) + e_{t+1} e₁ with T's first row φ and the identity below it, so the m-step
forecast is

    ẑ_{t+m|t} = μ + r_m · (s_t − μ),   r_m = e₁ᵀ Tᵐ,                       (1)

and its error Σ_{j<m} ψ_j e_{t+m−j} has variance σ² Σ_{j<m} ψ_j², with ψ_j = (Tʲ)₁₁ = r_j[0] (the ψ-weights
of the MA(∞) form, ψ_0 = 1).  :func:`forecast_rows` returns the rows r_m for the asked steps once per
fit, so a forecast at every horizon is one small (H, p) · (p,) product.

Fitting is conditional least squares as statsmodels' ``AutoReg`` (``trend="c"`` or ``"n"``), by QR.  The
order is chosen as ``statsmodels.tsa.ar_model.ar_select_order`` chooses it (same common sample, hold-back = max_order,
same AIC/BIC definitions, ties to the lower order), but from one QR factorisation of the largest lag
matrix instead of max_order + 1 separate OLS fits: the residual sum of squares of the nested fit with
the first j columns is Σ_{i≥j} (Qᵀy)_i², read off the R factor of [X y].  On a 6000-sample window with
max_order 40 that is ~2 ms against ~170 ms for ``ar_select_order`` (one BLAS thread), and the refits of a 1-hour record at
60 s intervals become negligible; tests/test_estimation_baselines.py checks the two choose the same order.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
import scipy.linalg as sla

from ...conventions import ShipcastError

LOG = logging.getLogger(__name__)

__all__ = ["ARFit", "select_order", "information_criteria", "fit_ar", "fit_ar_order", "forecast_rows", "is_stationary", "CRITERIA",
           "TRENDS"]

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
    y, X = _lag_matrix(x, max_order, bool(c))
    nobs = y.size
    # R of the QR of [X y]: its last column holds Qᵀy, so the SSR of the fit on the first c + j columns is
    # the sum of that column's squares from row c + j on (no cancellation, and Q is never formed)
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
    parameters and σ² = SSR/nobs, solved by one QR of the lag matrix and the target (AutoReg's pseudo-inverse is an SVD,
    ~30 ms at p = 80; tests/test_estimation_baselines.py checks the two agree)."""
    x = np.asarray(x, float)
    y, X = _lag_matrix(x, p, trend == "c")
    if X.shape[1]:
        # R of the QR of [X y]: its last column above the diagonal is Qᵀy (Q is never formed)
        r = sla.qr(np.column_stack([X, y]), mode="r", overwrite_a=True)[0]
        k = X.shape[1]
        params = sla.solve_triangular(r[:k, :k], r[:k, k])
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
    variance 0).  One pass m = 0 … max(steps) of r_{m+1} = r_m[0] φ + (r_m shifted one to the left).
    For p = 0 the rows are (len(steps), 0) and the variance is σ² for every m ≥ 1."""
    steps = np.asarray(steps, dtype=np.int64).reshape(-1)
    p = fit.order
    m_max = int(steps.max()) if steps.size else 0
    rows_all = np.zeros((m_max + 1, p))
    psi = np.zeros(m_max + 1)
    psi[0] = 1.0
    if p > 0:
        r = np.zeros(p)
        r[0] = 1.0
        rows_all[0] = r
        for m in range(1, m_max + 1):
            nxt = r[0] * fit.phi
            nxt[:-1] += r[1:]
            r = nxt
            rows_all[m] = r
        psi = rows_all[:, 0].copy()
    cum = np.concatenate([[0.0], np.cumsum(psi[:-1] ** 2)])  # cum[m] = Σ_{j<m} ψ_j²
    return rows_all[steps], fit.sigma2 * cum[steps]
