"""The two measures every layer reports, written once: the horizon where an error curve reaches a threshold,
and the band of the mean of χ² values.

:func:`horizon_at` answers **inf** when the curve stays below the threshold on the whole grid: the horizon is
longer than any the grid holds, and comparisons such as ``horizon >= 10 s`` stay true (NaN would make every
comparison false and read as "unknown").  Written to JSON, inf and NaN are both ``null``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2

from .conventions import ShipcastError

__all__ = ["MeasureError", "horizon_at", "chi2_mean_band"]


class MeasureError(ShipcastError):
    """A measure asked of arguments it is not defined for: the message names the argument and its value."""


def horizon_at(tau, curve, threshold: float = 0.25) -> float:
    """First horizon τ (s) where ``curve`` (a normalised error, e.g. RMS error / RMS motion) reaches
    ``threshold``, linearly interpolated between grid points; ``tau[0]`` if it starts at or above it; inf if
    it never reaches it on the grid (see the module doc).  ``tau`` (T,) s increasing, ``curve`` (T,); a NaN
    point never counts as reaching the threshold, and a NaN just before the crossing gives NaN (unknown)."""
    tau = np.asarray(tau, dtype=float)
    curve = np.asarray(curve, dtype=float)
    if not threshold > 0:
        raise MeasureError(f"threshold must be > 0 (a fraction of the RMS motion), got {threshold!r}")
    if tau.shape != curve.shape or tau.ndim != 1:
        raise MeasureError(f"tau and curve must be 1-D of equal length, got {tau.shape} and {curve.shape}")
    above = np.flatnonzero(curve >= threshold)
    if above.size == 0:
        return math.inf
    j = int(above[0])
    if j == 0:
        return float(tau[0])
    c0, c1 = curve[j - 1], curve[j]
    return float(tau[j - 1] + (threshold - c0) / (c1 - c0) * (tau[j] - tau[j - 1]))


def chi2_mean_band(*, dof: float, n_samples: float, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided ``confidence`` band of the mean of ``n_samples`` independent χ²(``dof``) values:
    N·mean ~ χ²(N·dof), so the band is χ²⁻¹((1 ∓ c)/2; N·dof) / N.  For correlated values pass the effective
    number of independent ones (N / the integrated autocorrelation time; it may be fractional)."""
    if not (dof > 0 and n_samples > 0):
        raise MeasureError(f"dof and n_samples must be > 0, got dof={dof!r}, n_samples={n_samples!r}")
    if not 0 < confidence < 1:
        raise MeasureError(f"confidence must be in (0, 1), got {confidence!r}")
    a = (1.0 - confidence) / 2.0
    k = dof * n_samples
    return float(chi2.ppf(a, k) / n_samples), float(chi2.ppf(1.0 - a, k) / n_samples)
