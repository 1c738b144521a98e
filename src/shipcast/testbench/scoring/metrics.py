"""Scores of a run: how good is the estimate, is the filter honest about it, how far ahead can we see.

All functions are pure numpy on arrays already restricted to the scoring window.

* :func:`estimation_scores` — RMS estimation error per output against the filter's σ (ratio 1 = honest).
* :func:`nees_score`, :func:`nis_score` — normalised errors with their 95 % χ² bands.  A record's
  samples are correlated, so the band of the *time average* uses the effective number of independent
  samples N_eff = N / τ_int, with τ_int the integrated autocorrelation time of the χ² series
  (:func:`integrated_autocorr_time`, Sokal's adaptive window).
* :func:`prediction_curves` — the empirical prediction error against horizon, normalised by the truth
  RMS, beside the theoretical curve √(c P(τ) cᵀ / c X cᵀ), P(τ) = X − Φ(τ)(X − P₀)Φ(τ)ᵀ (eq 80b).
* the first horizon where a curve reaches the threshold and the χ² band of a mean live in
  :mod:`shipcast.measures` (:func:`~shipcast.measures.horizon_at`, :func:`~shipcast.measures.chi2_mean_band`).
* :func:`landing_window_scores` — how often the predicted landing-window flag was right.
* Sampling theory for the CI gates: :func:`estimation_error_acov` and :func:`prediction_error_acov` give
  the exact autocovariance of the steady filter's output error (model-consistent truth), from which
  :func:`rms_relative_standard_error` is the standard error of a measured RMS over N samples.
"""

from __future__ import annotations

import logging
import math
from typing import Sequence

import numpy as np
from scipy.fft import next_fast_len
from scipy.stats import chi2, norm, t as student_t

from ...measures import chi2_mean_band

LOG = logging.getLogger(__name__)

#: largest block of predictions :func:`prediction_curves` forms in one matrix product, bytes
_PRED_BLOCK_BYTES = 16e6

__all__ = [
    "estimation_scores", "nees_score", "nis_score", "integrated_autocorr_time", "effective_sample_size",
    "prediction_curves", "landing_window_flags", "landing_window_scores", "landing_flag_scores",
    "estimation_error_acov", "prediction_error_acov", "rms_relative_standard_error",
]


def estimation_scores(*, truth: np.ndarray, estimate: np.ndarray, sigma: np.ndarray,
                      names: Sequence[str]) -> dict[str, dict[str, float]]:
    """RMS estimation error against the filter's σ, per output.

    Parameters
    ----------
    truth, estimate : (N, k) true and estimated outputs, SI.
    sigma : (N, k) or (k,) filter standard deviation of each output, SI.
    names : k output names.

    Returns ``{name: {"rms_error", "sigma", "ratio", "truth_rms"}}``; ``sigma`` is √(mean σ²), the
    RMS the filter claims, and ``ratio`` = rms_error / sigma (1 for an honest filter).
    """
    truth = np.asarray(truth, float)
    estimate = np.asarray(estimate, float)
    if truth.shape != estimate.shape or truth.ndim != 2 or truth.shape[1] != len(names):
        raise ValueError(f"truth {truth.shape} and estimate {estimate.shape} must both be (N, {len(names)})")
    sig = np.broadcast_to(np.asarray(sigma, float), truth.shape)
    err = estimate - truth
    out = {}
    for j, nm in enumerate(names):
        ok = np.isfinite(err[:, j])
        rms = float(np.sqrt(np.mean(err[ok, j] ** 2))) if ok.any() else math.nan
        s = float(np.sqrt(np.mean(sig[ok, j] ** 2))) if ok.any() else math.nan
        out[nm] = {"rms_error": rms, "sigma": s, "ratio": rms / s if s > 0 else math.nan,
                   "truth_rms": float(np.std(truth[ok, j])) if ok.any() else math.nan}
    return out


def integrated_autocorr_time(x: np.ndarray, *, c: float = 5.0, with_window: bool = False):
    """Integrated autocorrelation time τ_int = 1 + 2 Σ ρ(L) of a series, in samples.

    FFT autocorrelation, summed up to Sokal's adaptive window (the smallest M with M ≥ c·τ_int(M)).
    N / τ_int is the number of effectively independent samples for the variance of the mean.
    ``with_window``: return (τ_int, M) (M in samples, 0 for a series too short or constant).
    """
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 8:
        return (1.0, 0) if with_window else 1.0
    x -= x.mean()  # in place: x is the finite samples' own copy
    # zero-padded to a 5-smooth length ≥ 2n: the same (linear) autocorrelation at lags < n as at 2n, but an FFT
    # of a length with a large prime factor (2n for most n) takes Bluestein's path and several times the memory
    m_fft = next_fast_len(2 * n, real=True)
    f = np.fft.rfft(x, n=m_fft)
    del x
    f *= np.conj(f)  # |f|², in place (the series' length is held a few times over: a long replay's memory)
    acf = np.fft.irfft(f, n=m_fft)[:n]
    del f
    if acf[0] <= 0:
        return (1.0, 0) if with_window else 1.0
    rho = acf / acf[0]
    taus = 2.0 * np.cumsum(rho) - 1.0
    window = np.arange(n) >= c * taus
    m = int(np.argmax(window)) if window.any() else n - 1
    tau = float(max(taus[m], 1.0))
    return (tau, m) if with_window else tau


def effective_sample_size(*, n_samples: int, tau: float, window: int) -> tuple[float, float]:
    """(N_eff, τ corrected) of a series of ``n_samples`` values whose integrated autocorrelation time ``tau``
    (samples) was measured on the series itself over Sokal's window ``window`` = M (samples): the measured τ
    is biased low by the series' own mean, subtracted before the autocorrelation (each of the 2M + 1 summed
    lags loses var(mean) = σ² τ / N), so E[τ̂] ≈ τ (1 − (2M + 1)/N) / (1 − τ/N); τ is corrected by that
    factor (floored at 1 sample) and N_eff = N / τ."""
    n = float(n_samples)
    f = (2 * window + 1) / n
    tau_c = max(float(tau) * (1.0 - tau / n) / max(1.0 - f, 0.05), 1.0)
    return n / tau_c, tau_c


def chi2_band_of_series(*, dof: float, n_samples: int, tau: float, window: int,
                        confidence: float = 0.95) -> dict:
    """The ``confidence`` band of the mean of a correlated χ²(``dof``) series of ``n_samples`` values whose
    integrated autocorrelation time ``tau`` (samples) was measured on the series itself over Sokal's window
    ``window`` = M (samples), so that the band holds at any record length:

    * the measured τ is biased low by the series' own mean and corrected (:func:`effective_sample_size`; the
      correction is 20-50 % for a record of a few dozen τ, negligible for a long one);
    * N_eff = N / τ, and the χ² band of the mean of N_eff independent values (:func:`chi2_mean_band`);
    * τ itself is uncertain: a rectangular lag window of 2M + 1 lags estimates the spectrum at zero with
      ν = N / (2M + 1) degrees of freedom (relative variance 2 (2M + 1)/N), so the band's half-widths about
      ``dof`` are widened by t_ν / z, the Student quantile over the normal one at the same confidence.

    Returns {"band": [lo, hi], "n_eff", "autocorr_time_samples" (corrected), "autocorr_window_samples" M,
    "band_dof" ν}."""
    n = float(n_samples)
    n_eff, tau_c = effective_sample_size(n_samples=n_samples, tau=tau, window=window)
    lo, hi = chi2_mean_band(dof=dof, n_samples=n_eff, confidence=confidence)
    nu = max(n / (2 * window + 1), 1.0)
    q = 0.5 + confidence / 2.0
    widen = float(student_t.ppf(q, nu) / norm.ppf(q))
    return {"band": [max(dof - (dof - lo) * widen, 0.0), dof + (hi - dof) * widen], "n_eff": n_eff,
            "autocorr_time_samples": tau_c, "autocorr_window_samples": int(window), "band_dof": nu}


def _chi2_summary(values: np.ndarray, dof: np.ndarray | int, confidence: float = 0.95) -> dict:
    v = np.asarray(values, float)
    dof_arr = np.broadcast_to(np.asarray(dof, float), v.shape)
    ok = np.isfinite(v) & (dof_arr > 0)
    if not ok.any():
        return {"mean": math.nan, "dof": 0, "band": [math.nan, math.nan], "in_band": False}
    v, d = v[ok], dof_arr[ok]
    mean_dof = float(d.mean())
    tau, window = integrated_autocorr_time(v, with_window=True)
    b = chi2_band_of_series(dof=mean_dof, n_samples=v.size, tau=tau, window=window, confidence=confidence)
    lo, hi = b["band"]
    a = (1.0 - confidence) / 2.0
    inside = (v >= chi2.ppf(a, d)) & (v <= chi2.ppf(1 - a, d))
    mean = float(v.mean())
    return {"mean": mean, "dof": mean_dof, **b, "in_band": bool(lo <= mean <= hi), "n_samples": int(v.size),
            "fraction_in_sample_band": float(inside.mean())}


def nees_score(*, error: np.ndarray, P: np.ndarray, confidence: float = 0.95) -> dict:
    """NEES eᵀP⁻¹e of estimation errors ``error`` (N, d) with covariance ``P`` ((d, d) or (N, d, d)).

    Returns ``{"mean", "dof", "band", "in_band", "n_eff", "fraction_in_sample_band", ...}``: the
    time-averaged NEES and its two-sided band (N_eff from the series' autocorrelation), and the
    fraction of samples inside the single-sample χ²(d) band (≈ ``confidence`` when consistent).
    """
    e = np.asarray(error, float)
    P = np.asarray(P, float)
    if P.ndim == 2:
        L = np.linalg.cholesky(P)
        y = np.linalg.solve(L, e.T).T
    else:
        y = np.linalg.solve(np.linalg.cholesky(P), e[:, :, None])[:, :, 0]
    values = np.sum(y * y, axis=1)
    return _chi2_summary(values, e.shape[1], confidence)


def nis_score(*, nis: np.ndarray, dof: np.ndarray | int, confidence: float = 0.95) -> dict:
    """NIS per sample (N,) with its degrees of freedom (N,) or scalar; same keys as :func:`nees_score`."""
    return _chi2_summary(nis, dof, confidence)


def prediction_curves(*, x_hat: np.ndarray, C: np.ndarray, truth: np.ndarray, phis: np.ndarray,
                      lags: np.ndarray, valid: np.ndarray, truth_rms: np.ndarray | None = None) -> np.ndarray:
    """Empirical RMS prediction error at each horizon, normalised by the truth RMS.

    Parameters
    ----------
    x_hat : (N, n) filter estimates at the sample times t_k.
    C : (k, n) output rows.
    truth : (N, k) true outputs at the same times.
    phis : (T, n, n) Φ(τ_j) = e^{Aτ_j}.
    lags : (T,) int, τ_j in samples (τ_j = lags[j]·dt).
    valid : (N,) bool, issue times t_k that are scored (inside the scoring window).
    truth_rms : (k,) normaliser (default: the truth's standard deviation over ``valid``).

    Returns (T, k): RMS over valid k with k + lag < N of (C Φ(τ) x̂_k − y_{k+lag}), / truth_rms
    (NaN errors are left out of the mean, as ``np.nanmean``).

    The valid estimates are gathered once; the predictions of a block of horizons come from one matrix
    product (``_PRED_BLOCK_BYTES`` at most), and each horizon's scored issue times are a prefix of them.
    """
    x_hat = np.asarray(x_hat, float)
    truth = np.asarray(truth, float)
    C = np.asarray(C, float)
    lags = np.asarray(lags).astype(int).reshape(-1)
    N, n = x_hat.shape
    k = C.shape[0]
    if truth_rms is None:
        truth_rms = np.std(truth[valid], axis=0)
    out = np.full((len(lags), k), np.nan)
    idx_all = np.flatnonzero(valid)
    if idx_all.size == 0 or len(lags) == 0:
        return out
    contiguous = idx_all[-1] - idx_all[0] + 1 == idx_all.size
    s0 = int(idx_all[0])
    X = x_hat[s0: s0 + idx_all.size] if contiguous else x_hat[idx_all]
    CPhi = np.einsum("kn,tnm->tkm", C, phis)  # (T, k, n)
    rows = np.searchsorted(idx_all, N - lags)  # issue times with t_k + lag < N are a prefix of idx_all
    block = max(1, int(_PRED_BLOCK_BYTES // (8 * k * idx_all.size)))
    for j0 in range(0, len(lags), block):
        js = range(j0, min(j0 + block, len(lags)))
        mb = int(rows[j0: js.stop].max())
        if mb == 0:
            continue
        Y = X[:mb] @ CPhi[j0: js.stop].reshape(-1, n).T  # (mb, len(js)·k)
        for jj, j in enumerate(js):
            m, lag = int(rows[j]), int(lags[j])
            if m == 0:
                continue
            tr = truth[s0 + lag: s0 + lag + m] if contiguous else truth[idx_all[:m] + lag]
            err = Y[:m, jj * k: (jj + 1) * k] - tr
            ms = np.einsum("ik,ik->k", err, err) / m
            bad = ~np.isfinite(ms)
            if bad.any():  # NaN (or inf) somewhere in those columns: the nanmean of the reference
                ms[bad] = np.nanmean(err[:, bad] ** 2, axis=0)
            out[j] = np.sqrt(ms) / truth_rms
    return out


def landing_window_flags(z: np.ndarray, *, threshold: float, window: int) -> np.ndarray:
    """True flag per issue time k: |z| < threshold for all samples k … k+window−1 (N−window+1,)."""
    ok = (np.abs(z) < threshold).astype(np.int64)
    cs = np.concatenate([[0], np.cumsum(ok)])
    return (cs[window:] - cs[:-window]) == window


def landing_window_scores(*, truth: np.ndarray, predicted: np.ndarray, threshold: float, valid: np.ndarray,
                          sigma: np.ndarray | None = None, margin: float = 0.0) -> dict:
    """How often the predicted landing-window flag was right.

    Parameters
    ----------
    truth : (N,) true deck vertical displacement, m.
    predicted : (N, W) the deck displacement predicted at issue time k for t_k + j·dt, j = 0 … W−1, m.
    threshold : the landing limit |z| < threshold, m.
    valid : (N,) issue times that are scored.
    sigma : (W,) the prediction's σ at each offset j (eq 80b), or (N, W) per issue time, m; needed when
        ``margin`` > 0.
    margin : the flag says "safe" only where |ẑ| + margin·σ < threshold over the whole window.
        0 thresholds the conditional mean alone, which is biased toward "safe": the mean of a
        prediction shrinks toward 0 as the horizon grows, so a mean-only flag calls calm what it
        merely cannot foresee.  With Gaussian errors, margin k bounds the chance that the deck
        exceeds the limit at one predicted instant, given a "safe" flag, by Φ(−k).

    Returns accuracy (fraction of issue times where the flags agree), the rate of "predicted safe but
    not safe" (the dangerous error) and of "predicted unsafe but safe", and the base rate.
    """
    N, W = predicted.shape
    if margin < 0 or not np.isfinite(margin):
        raise ValueError(f"margin must be a finite number of sigmas >= 0, got {margin!r}")
    if margin > 0 and (sigma is None or np.shape(sigma) not in ((W,), (N, W))):
        raise ValueError(f"margin > 0 needs sigma of shape ({W},) or ({N}, {W}), "
                         f"got {None if sigma is None else np.shape(sigma)}")
    bound = np.abs(predicted) if margin == 0 else np.abs(predicted) + margin * np.asarray(sigma)
    pred_flag = np.all(bound < threshold, axis=1)
    return landing_flag_scores(truth=truth, predicted_flag=pred_flag, threshold=threshold, window=W, valid=valid,
                               margin=margin)


def landing_flag_scores(*, truth: np.ndarray, predicted_flag: np.ndarray, threshold: float, window: int,
                        valid: np.ndarray, margin: float = 0.0) -> dict:
    """:func:`landing_window_scores` from the predicted flags themselves: ``predicted_flag`` (N,) True where the
    flag issued at t_k said "safe" over ``window`` samples (the testbench forms it block by block, so the
    (N, W) predictions are never held)."""
    N, W = len(truth), int(window)
    true_flag = landing_window_flags(truth, threshold=threshold, window=W)  # (N-W+1,)
    pred_flag = np.asarray(predicted_flag, bool)[: N - W + 1]
    v = valid[: N - W + 1]
    t, p = true_flag[v], pred_flag[v]
    if t.size == 0:
        return {"accuracy": math.nan, "n_issue_times": 0}
    return {"accuracy": float(np.mean(t == p)), "false_safe": float(np.mean(p & ~t)),
            "false_unsafe": float(np.mean(~p & t)), "true_safe_rate": float(np.mean(t)),
            "predicted_safe_rate": float(np.mean(p)), "n_issue_times": int(t.size), "margin_sigma": float(margin)}


# ---------------------------------------------------------------------------------------------- sampling theory
def estimation_error_acov(*, F: np.ndarray, P: np.ndarray, c: np.ndarray, n_lags: int) -> np.ndarray:
    """Autocovariance R(L) = c Fᴸ P cᵀ, L = 0 … n_lags−1, of the steady filter's output error c e_k.

    With e_k = x_k − x̂_k the posterior error of the steady filter on data from its own model,
    e_{k+1} = F e_k + (terms independent of e_k), F = (I − KH)Φ, so Cov(e_{k+L}, e_k) = Fᴸ P.
    """
    out = np.empty(n_lags)
    v = P @ c
    row = np.asarray(c, float).copy()
    for L in range(n_lags):
        out[L] = row @ v
        row = row @ F
    return out


def prediction_error_acov(*, Phi: np.ndarray, Qd: np.ndarray, K: np.ndarray, H: np.ndarray, P: np.ndarray,
                          c: np.ndarray, m: int, n_lags: int) -> np.ndarray:
    """Autocovariance over issue times of the m-step prediction error y_k = c (x_{k+m} − Φᵐ x̂_k).

    Discrete model x_{k+1} = Φ x_k + w_k (Cov Qd), steady filter with gain K, posterior covariance P,
    J = I − KH, F = JΦ.  With e_k the filter error and W_k = Σ_{j<m} Φ^{m−1−j} w_{k+j},
    y_k = c(Φᵐ e_k + W_k) and, for L ≥ 0,

        R(L) = aₘ Fᴸ P aₘᵀ + Σ_{j=0}^{min(L,m)−1} aₘ F^{L−1−j} J Qd a_{m−1−j}ᵀ + Σ_{i=L}^{m−1} a_i Qd a_{i−L}ᵀ,

    with a_i = c Φⁱ.  R(0) is c P(τ) cᵀ with P(τ) = X − Φᵐ(X − P)Φᵐᵀ (eq 80b).  Returns (n_lags,).
    """
    n = Phi.shape[0]
    c = np.asarray(c, float)
    a = np.empty((m + 1, n))
    a[0] = c
    for i in range(1, m + 1):
        a[i] = a[i - 1] @ Phi
    J = np.eye(n) - K @ H
    F = J @ Phi
    b = np.empty((n_lags, n))  # b_l = a_m F^l
    b[0] = a[m]
    for l in range(1, n_lags):
        b[l] = b[l - 1] @ F
    term1 = b @ (P @ a[m])
    U = (J @ Qd) @ a[m - 1::-1].T if m > 0 else np.zeros((n, 0))  # column j: J Qd a_{m-1-j}ᵀ
    M = b @ U  # M[l, j] = b_l · u_j
    term2 = np.zeros(n_lags)
    for L in range(1, n_lags):
        jmax = min(L, m)
        j = np.arange(jmax)
        term2[L] = M[L - 1 - j, j].sum()
    G = a[:m] @ Qd @ a[:m].T  # G[i, i'] = a_i Qd a_i'ᵀ
    term3 = np.array([np.trace(G, offset=-L) if L < m else 0.0 for L in range(n_lags)])
    return term1 + term2 + term3


def rms_relative_standard_error(acov: np.ndarray, n_samples: int) -> float:
    """Relative standard error of the RMS of N samples of a zero-mean Gaussian series.

    Var(mean y²) = (2/N) Σ_{|L|<N} (1 − |L|/N) R(L)² (Isserlis), and RMS = √(mean y²), so
    SE(RMS)/RMS = ½ √Var(mean y²) / R(0).  ``acov``: R(0), R(1), … (long enough to have decayed).
    """
    R = np.asarray(acov, float)[: n_samples]
    L = np.arange(R.size)
    w = 1.0 - L / n_samples
    s = R[0] ** 2 + 2.0 * np.sum(w[1:] * R[1:] ** 2)
    var_mean_sq = 2.0 * s / n_samples
    return float(0.5 * math.sqrt(var_mean_sq) / R[0])

