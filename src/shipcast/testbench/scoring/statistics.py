"""Sampling errors of measured RMS scores from the measured series themselves: for any estimator.

``scores.rms_relative_standard_error`` gives the standard error of an RMS from the *theoretical*
autocovariance of the steady Kalman filter's error, which exists only for the model's own filter on
model-consistent data.  Here the autocovariance is that of the measured series, so the standard errors
hold for any estimator on any truth (the AR, a plugin, the report filter on physics truth).

Method (delta method on a smooth function of means).  A score is f(m) of the sample means m_j of a few
per-sample series X_tj over N samples: the mean square error a = mean e², the mean σ², the truth's mean
and mean square.  To first order f(m̂) − f(m) = Σ_j ∂f/∂m_j (m̂_j − m_j) = mean d_t with the linearised
series d_t = Σ_j ∂f/∂m_j (X_tj − m̂_j), so

    SE(f) = √(Var(d) τ_int(d) / N),

with τ_int = 1 + 2 Σ ρ(L) the integrated autocorrelation time of d (samples), estimated from d's own
FFT autocorrelation over Sokal's adaptive window (``scores.integrated_autocorr_time``, floored at 1).
For a paired difference f = (√a − √b)/s the two errors' squares enter one linearised series, so their
correlation (the same truth, the same measurements) cancels in the difference as it does in the data.

* :func:`rms_error` — one estimator's RMS error (optionally normalised by the truth's RMS, or as a
  ratio to its own σ) and its SE: the ``"auto"`` tolerance of the gates.
* :func:`paired_difference` — A's normalised RMS error minus B's and its SE: "A beats B" is
  ``diff < −2 se`` (``PairedDifference.a_beats_b``).
* :func:`band_coverage` — the share of targets inside a forecast's 95 % band, ± Z₉₅ √(σ² + R), and its
  binomial SE √(p(1 − p)/N_eff): the inside/outside indicator of overlapping forecasts is correlated over
  about the horizon, so N_eff = N / τ_int of the indicator series itself, with τ_int corrected for the
  series' own mean as the NEES band corrects it (:func:`~.metrics.effective_sample_size`).

Samples where any input is NaN are left out (the series is closed up across the gap, which slightly
understates τ_int near gaps).  Errors and truths are in SI units; the scores they give are in the error's
units (RMS) or dimensionless (normalised, ratio).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...conventions import ShipcastError
from ...units import check_number
from .metrics import effective_sample_size, integrated_autocorr_time
from .typed import COVERAGE_ACCEPT, CoverageScore

__all__ = ["StatisticsError", "ScoreSE", "PairedDifference", "mean_standard_error", "rms_error",
           "paired_difference", "band_coverage", "MIN_SAMPLES", "Z95"]

#: fewest paired finite samples a standard error is computed from
MIN_SAMPLES = 16
#: the two-sided 95 % point of the standard normal (scipy.stats.norm.ppf(0.975))
Z95 = 1.959963984540054


class StatisticsError(ShipcastError):
    """Series that cannot give a standard error (wrong shape, too few finite samples)."""


@dataclass(frozen=True)
class ScoreSE:
    """A measured score and its sampling standard error: ``value`` (RMS in the error's units, or
    dimensionless when normalised or a ratio), ``se`` (same units), ``n`` samples used,
    ``autocorr_time`` τ_int of the linearised series (samples)."""

    value: float
    se: float
    n: int
    autocorr_time: float

    @property
    def relative_se(self) -> float:
        """se / value (NaN when value is 0)."""
        return self.se / self.value if self.value else math.nan


@dataclass(frozen=True)
class PairedDifference:
    """``diff`` = A's score − B's (normalised RMS errors, or plain RMS with no normaliser), its SE,
    the two scores ``a`` and ``b``, ``n`` paired samples, ``autocorr_time`` (samples)."""

    diff: float
    se: float
    a: float
    b: float
    n: int
    autocorr_time: float

    @property
    def z(self) -> float:
        """diff / se (±inf for se = 0 and diff ≠ 0, NaN for 0/0)."""
        if self.se > 0:
            return self.diff / self.se
        return math.copysign(math.inf, self.diff) if self.diff else math.nan

    def a_beats_b(self, k: float = 2.0) -> bool:
        """A's error is smaller than B's by more than ``k`` standard errors."""
        return self.diff < -k * self.se


def _series(name: str, x, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise StatisticsError(f"{name} must be a 1-D series (N,), got shape {a.shape}")
    if n is not None and a.size != n:
        raise StatisticsError(f"{name} has {a.size} samples, expected {n} (the series must be aligned)")
    return a


def _squares(name: str, err, sq, n: int | None = None) -> np.ndarray:
    if (err is None) == (sq is None):
        raise StatisticsError(f"give exactly one of {name} (errors) and its squared-error series")
    if err is not None:
        return _series(name, err, n) ** 2
    s = _series(f"squared {name}", sq, n)
    if np.any(s[np.isfinite(s)] < 0):
        raise StatisticsError(f"squared {name} holds negative values: pass the errors themselves, or their squares")
    return s


def mean_standard_error(d: np.ndarray) -> tuple[float, float]:
    """(SE of the mean of ``d``, τ_int in samples) of a stationary series: √(Var(d) τ_int / N)."""
    d = np.asarray(d, dtype=float)
    n = d.size
    if n < MIN_SAMPLES:
        raise StatisticsError(f"a standard error needs at least {MIN_SAMPLES} finite samples, got {n}")
    var = float(np.var(d))
    if var == 0.0:
        return 0.0, 1.0
    tau = integrated_autocorr_time(d)
    return math.sqrt(var * tau / n), tau


def _sqrt_grad(a: float, scale: float) -> float:
    """∂(√a · scale)/∂a, 0 where a = 0 (then the series is identically 0 and adds no variance)."""
    return 0.5 * scale / math.sqrt(a) if a > 0 else 0.0


def rms_error(err=None, *, sq=None, normaliser: float | None = None, truth=None, sigma=None) -> ScoreSE:
    """One estimator's RMS error and its sampling SE from the series' own autocorrelation.

    Parameters
    ----------
    err : (N,) errors (estimate − truth), SI; or ``sq`` (N,) their squares.
    normaliser : a fixed truth RMS (SI) to divide by (the runner's truth RMS over the scoring window):
        the score is the normalised error and its SE counts the errors' sampling only.
    truth : (N,) the true motion at the same samples: the score is RMS / std(truth) with the truth's
        own sampling error in the SE (delta method).  At most one of ``normaliser``, ``truth``, ``sigma``.
    sigma : (N,) or scalar: the estimator's σ at the same samples (SI): the score is the ratio
        RMS / √mean σ² (1 for an honest estimator) with the σ series' variation in the SE.

    Returns :class:`ScoreSE`.
    """
    u = _squares("err", err, sq)
    n = u.size
    given = [x is not None for x in (normaliser, truth, sigma)]
    if sum(given) > 1:
        raise StatisticsError("give at most one of normaliser, truth and sigma")
    cols = [u[:, None]]
    if truth is not None:
        y = _series("truth", truth, n)
        cols.append(np.stack([y, y * y], axis=1))
    if sigma is not None:
        s = np.broadcast_to(np.asarray(sigma, dtype=float), (n,)) if np.ndim(sigma) == 0 else _series("sigma", sigma, n)
        cols.append((s * s)[:, None])
    X = np.concatenate(cols, axis=1)
    ok = np.all(np.isfinite(X), axis=1)
    X = X[ok]
    if X.shape[0] < MIN_SAMPLES:
        raise StatisticsError(f"a standard error needs at least {MIN_SAMPLES} finite samples, got {X.shape[0]}")
    m = X.mean(axis=0)
    a = float(m[0])
    rms = math.sqrt(a)
    if normaliser is not None:
        check_number(normaliser, name="normaliser (a truth RMS)", kind="positive", error=StatisticsError)
        value = rms / normaliser
        grad = np.array([_sqrt_grad(a, 1.0 / normaliser)])
    elif truth is not None:
        v = float(m[2] - m[1] ** 2)
        if not v > 0:
            raise StatisticsError(f"truth has no variance ({v!r}): cannot normalise")
        value = rms / math.sqrt(v)
        dv = -value / (2.0 * v)  # ∂f/∂v
        grad = np.array([_sqrt_grad(a, 1.0 / math.sqrt(v)), dv * (-2.0 * m[1]), dv])
    elif sigma is not None:
        s2 = float(m[1])
        if not s2 > 0:
            raise StatisticsError(f"sigma has no positive mean square ({s2!r}): cannot form the ratio")
        value = rms / math.sqrt(s2)
        grad = np.array([_sqrt_grad(a, 1.0 / math.sqrt(s2)), -value / (2.0 * s2)])
    else:
        value = rms
        grad = np.array([_sqrt_grad(a, 1.0)])
    se, tau = mean_standard_error((X - m) @ grad)
    return ScoreSE(value=value, se=se, n=int(X.shape[0]), autocorr_time=tau)


def paired_difference(err_a=None, err_b=None, *, sq_a=None, sq_b=None, normaliser: float | None = None,
                      truth=None) -> PairedDifference:
    """A's RMS error minus B's on the same truth, and the SE of the difference.

    Parameters
    ----------
    err_a, err_b : (N,) the two estimators' errors at the same samples (SI); or ``sq_a``, ``sq_b`` their
        squared-error series.
    normaliser : a fixed truth RMS (SI): the difference of normalised errors, the normaliser's own sampling
        left out (it is common to both, so it scales the difference but adds no noise of its own to its
        sign).
    truth : (N,) the true motion at the same samples: normalise by its std and count its sampling error.

    With neither, the difference of plain RMS errors (SI).  ``diff < −2 se`` means A beats B.
    """
    ua = _squares("err_a", err_a, sq_a)
    ub = _squares("err_b", err_b, sq_b, ua.size)
    n = ua.size
    if normaliser is not None and truth is not None:
        raise StatisticsError("give at most one of normaliser and truth")
    cols = [ua, ub]
    if truth is not None:
        y = _series("truth", truth, n)
        cols += [y, y * y]
    X = np.stack(cols, axis=1)
    del cols, ua, ub
    ok = np.all(np.isfinite(X), axis=1)
    if not ok.all():
        X = X[ok]
    if X.shape[0] < MIN_SAMPLES:
        raise StatisticsError(f"a paired standard error needs at least {MIN_SAMPLES} samples where both "
                              f"errors are finite, got {X.shape[0]}")
    m = X.mean(axis=0)
    a, b = float(m[0]), float(m[1])
    if normaliser is not None:
        check_number(normaliser, name="normaliser (a truth RMS)", kind="positive", error=StatisticsError)
        scale = 1.0 / normaliser
    elif truth is not None:
        v = float(m[3] - m[2] ** 2)
        if not v > 0:
            raise StatisticsError(f"truth has no variance ({v!r}): cannot normalise")
        scale = 1.0 / math.sqrt(v)
    else:
        scale = 1.0
    va, vb = math.sqrt(a) * scale, math.sqrt(b) * scale
    diff = va - vb
    grad = [_sqrt_grad(a, scale), -_sqrt_grad(b, scale)]
    if truth is not None:
        dv = -diff / (2.0 * v)
        grad += [dv * (-2.0 * m[2]), dv]
    n_used = int(X.shape[0])
    X -= m  # in place: X is this function's own array
    d = X @ np.asarray(grad)
    del X
    se, tau = mean_standard_error(d)
    return PairedDifference(diff=diff, se=se, a=va, b=vb, n=n_used, autocorr_time=tau)


def band_coverage(err, sigma, *, noise_var: float = 0.0,
                  accept: tuple[float, float] = COVERAGE_ACCEPT) -> CoverageScore | None:
    """The coverage of a forecast's 95 % band and its binomial SE (module doc).

    Parameters
    ----------
    err : (N,) forecast − target (SI), NaN where not scored; the scored samples are those with a finite error.
    sigma : (N,) the forecast's σ at the same samples (SI).
    noise_var : R (SI²), the variance of a noisy target (a measurement rather than the truth): the band is
        ± Z₉₅ √(σ² + R); 0 against the truth.
    accept : the range of coverage read as honest (:class:`~.typed.CoverageScore`).

    Returns None where σ is not finite at every scored sample (the forecast gives no band); raises
    :class:`StatisticsError` for fewer than ``MIN_SAMPLES`` scored samples.
    """
    e = _series("err", err)
    s = _series("sigma", sigma, e.size)
    check_number(noise_var, name="noise_var (the target's variance, SI^2)", kind="nonnegative", error=StatisticsError)
    scored = np.isfinite(e)
    n = int(scored.sum())
    if n < MIN_SAMPLES:
        raise StatisticsError(f"a coverage needs at least {MIN_SAMPLES} scored forecasts, got {n}")
    if not np.isfinite(s[scored]).all():
        return None
    inside = (np.abs(e[scored]) <= Z95 * np.sqrt(s[scored] ** 2 + noise_var)).astype(float)
    p = float(inside.mean())
    tau, window = integrated_autocorr_time(inside, with_window=True)
    n_eff, tau_c = effective_sample_size(n_samples=n, tau=tau, window=window)
    n_eff = max(n_eff, 1.0)  # at least one independent forecast: the SE of a share is at most 1/2
    return CoverageScore(value=p, se=math.sqrt(p * (1.0 - p) / n_eff), n=n, n_eff=n_eff, autocorr_time=tau_c,
                         accept=tuple(accept))
