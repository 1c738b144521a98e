"""Running sufficient statistics of a record delivered in blocks: the scores' sums, not their series.

:class:`Moments` is the count, mean and sum of squared deviations per column, merged block by block
(Chan, Golub & LeVeque's pairwise update), so the standard deviation of a record is the same to
round-off whether it is seen whole or in pieces.  :func:`chi2_summary_stream` is the NEES / NIS summary
with the effective sample count from :func:`autocorr_time_stream`, the integrated autocorrelation time of
a series read in chunks (scipy's ``fftconvolve`` per chunk).  Tests check each against its whole-series
counterpart in :mod:`shipcast.testbench.scoring.metrics`.
"""

from __future__ import annotations

import math
from typing import Callable, Iterable

import numpy as np
from scipy.signal import fftconvolve
from scipy.stats import chi2

from .metrics import chi2_band_of_series, integrated_autocorr_time

__all__ = ["Moments", "autocorr_time_stream", "chi2_summary_stream", "MAX_LAG"]


class Moments:
    """Count, mean and M2 (Σ (x − mean)²) of ``k`` columns, over the rows added so far; NaN rows of a column
    are left out of that column where ``skip_nan`` (else they make it NaN, as ``np.std`` does)."""

    def __init__(self, k: int, *, skip_nan: bool = False):
        self.n = np.zeros(k)
        self.mean = np.zeros(k)
        self.m2 = np.zeros(k)
        self.skip_nan = skip_nan

    def add(self, x: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add the rows of ``x`` (n, k), or only those where ``mask`` ((n,) or (n, k) bool) is True."""
        x = np.asarray(x, float)
        if x.ndim == 1:
            x = x[:, None]
        m = np.ones(x.shape, bool) if mask is None else np.broadcast_to(
            mask[:, None] if np.ndim(mask) == 1 else mask, x.shape)
        if self.skip_nan:
            m = m & np.isfinite(x)
        nb = m.sum(axis=0).astype(float)
        if not nb.any():
            return
        xs = np.where(m, x, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            mb = np.where(nb > 0, xs.sum(axis=0) / np.maximum(nb, 1), 0.0)
            m2b = np.where(m, (x - mb) ** 2, 0.0).sum(axis=0)
            n = self.n + nb
            delta = mb - self.mean
            self.mean = np.where(n > 0, self.mean + delta * nb / np.maximum(n, 1), 0.0)
            self.m2 = self.m2 + m2b + delta ** 2 * self.n * nb / np.maximum(n, 1)
        self.n = n

    def std(self) -> np.ndarray:
        """(k,) population standard deviation (``np.std``, ddof 0); NaN for a column with no rows."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 0, np.sqrt(self.m2 / np.maximum(self.n, 1)), np.nan)


#: the longest lag the streamed autocorrelation sums (samples); Sokal's window M ≥ c·τ is found below it
#: for any τ_int under MAX_LAG / c (1638 samples, 164 s at 10 Hz), far above the consistency series' τ
MAX_LAG = 8192


def autocorr_time_stream(chunks: Callable[[], Iterable[np.ndarray]], *, c: float = 5.0,
                         max_lag: int = MAX_LAG, with_window: bool = False):
    """:func:`shipcast.testbench.scoring.metrics.integrated_autocorr_time` of a series read in chunks.

    ``chunks()`` gives a fresh iterator over consecutive pieces of the series (NaN left out, as there).
    Two passes: the mean, then the autocovariance at lags 0 … ``max_lag`` summed chunk by chunk with the
    last ``max_lag`` values kept (an FFT correlation per chunk: memory of a chunk, not of the series), and
    Sokal's adaptive window on it.  Equal to the whole-series FFT to round-off (tests/test_testbench_streaming.py)
    whenever the window falls below ``max_lag``; otherwise the whole series is read once and handed to it.
    ``with_window``: return (τ_int, Sokal's window M in samples).
    """
    n, total = 0, 0.0
    for x in chunks():
        x = np.asarray(x, float)
        x = x[np.isfinite(x)]
        n += x.size
        total += float(x.sum())
    if n < 8:
        return (1.0, 0) if with_window else 1.0
    mean = total / n
    L = min(int(max_lag), n - 1)
    acf = np.zeros(L + 1)
    hist = np.zeros(0)
    for x in chunks():
        x = np.asarray(x, float)
        x = x[np.isfinite(x)] - mean
        if not x.size:
            continue
        z = np.concatenate([hist, x])
        h, m = hist.size, x.size
        conv = fftconvolve(z, x[::-1])  # conv[h + m − 1 − l] = Σ_i x_i z_{h+i−l}: lag l of this chunk's pairs
        ks = h + m - 1 - np.arange(L + 1)
        ok = ks >= 0
        acf[ok] += conv[ks[ok]]
        hist = z[-L:] if L else np.zeros(0)
    if acf[0] <= 0:
        return (1.0, 0) if with_window else 1.0
    taus = 2.0 * np.cumsum(acf / acf[0]) - 1.0
    window = np.arange(L + 1) >= c * taus
    if not window.any() and L < n - 1:  # the window lies beyond max_lag: the whole-series estimate
        return integrated_autocorr_time(np.concatenate([np.asarray(x, float) for x in chunks()]), c=c,
                                        with_window=with_window)
    k = int(np.argmax(window)) if window.any() else L
    tau = float(max(taus[k], 1.0))
    return (tau, k) if with_window else tau


def chi2_summary_stream(chunks: Callable[[], Iterable[tuple[np.ndarray, np.ndarray]]], *,
                        confidence: float = 0.95) -> dict:
    """The χ² consistency summary of :func:`shipcast.testbench.scoring.metrics.nis_score` (mean, mean dof, the band
    of the mean from the effective sample count, the share inside the per-sample band) of a series read in
    chunks: ``chunks()`` gives fresh (values, dof) pieces."""
    a = (1.0 - confidence) / 2.0
    n, sv, sd, inside = 0, 0.0, 0.0, 0

    def kept():
        for v, d in chunks():
            v = np.asarray(v, float)
            d = np.broadcast_to(np.asarray(d, float), v.shape)
            ok = np.isfinite(v) & (d > 0)
            yield v[ok], d[ok]

    for v, d in kept():
        n += v.size
        sv += float(v.sum())
        sd += float(d.sum())
        inside += int(((v >= chi2.ppf(a, d)) & (v <= chi2.ppf(1 - a, d))).sum())
    if n == 0:
        return {"mean": math.nan, "dof": 0, "band": [math.nan, math.nan], "in_band": False}
    mean, mean_dof = sv / n, sd / n
    tau, window = autocorr_time_stream(lambda: (v for v, _ in kept()), with_window=True)
    b = chi2_band_of_series(dof=mean_dof, n_samples=n, tau=tau, window=window, confidence=confidence)
    lo, hi = b["band"]
    return {"mean": mean, "dof": mean_dof, **b, "in_band": bool(lo <= mean <= hi), "n_samples": int(n),
            "fraction_in_sample_band": inside / n}
