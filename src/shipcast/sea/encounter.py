"""Frequency of encounter and the encounter spectrum (report eqs 10–12, 41–42).

Heading convention (the report's φ): the angle between the ship's x axis and the
direction of wave *propagation* measured so that φ = 0 is head seas, φ = 90° beam
seas and φ = 180° following seas; ωe = ω + (ω²/g) U cos φ (eq 12).

Following seas (cos φ < 0) fold: with a = U|cos φ|/g, ωe = ω − aω² rises to its
maximum 1/(4a) at ω = 1/(2a) = g/(2U|cos φ|), falls back to 0 at ω = 1/a, and is
negative beyond (the ship overtakes the waves).  A sensor sees |ωe|.  For
0 < |ωe| < 1/(4a) three wave frequencies map to the same |ωe|; above 1/(4a) only the
overtaken branch does.  :func:`encounter_spectrum` sums every branch, with the
Jacobian |dωe/dω|, so the variance is conserved (m0 is the same in both domains);
it has an integrable 1/√ singularity at the fold |ωe| = 1/(4a).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["encounter_frequency", "wave_frequencies", "encounter_spectrum", "fold_frequency"]


def encounter_frequency(omega, *, speed: float, heading: float, g: float = 9.80665) -> np.ndarray:
    """Signed encounter frequency ωe = ω + ω² U cos φ / g (eq 12), rad/s.

    ``omega`` rad/s, ``speed`` m/s, ``heading`` rad (0 = head seas).
    """
    w = np.asarray(omega, dtype=float)
    return w + w**2 * speed * math.cos(heading) / g


def fold_frequency(*, speed: float, heading: float, g: float = 9.80665) -> tuple[float, float] | None:
    """For following seas, (ω_fold, ωe_max) = (g/(2U|cosφ|), g/(4U|cosφ|)); None otherwise."""
    c = speed * math.cos(heading) / g
    if c >= 0:
        return None
    a = -c
    return 1.0 / (2.0 * a), 1.0 / (4.0 * a)


def wave_frequencies(omega_e, *, speed: float, heading: float, g: float = 9.80665):
    """All wave frequencies ω ≥ 0 whose |ωe| equals each given ``omega_e`` ≥ 0.

    Returns a list of (omega, jacobian) pairs, one per branch, each an array the shape
    of ``omega_e`` with NaN where that branch has no solution; ``jacobian`` = |dωe/dω|.
    Head/beam seas (cos φ ≥ 0) have one branch, eq (42).
    """
    we = np.asarray(omega_e, dtype=float)
    c = speed * math.cos(heading) / g
    if abs(c) < 1e-12:
        return [(we.copy(), np.ones_like(we))]
    if c > 0:
        w = (-1.0 + np.sqrt(1.0 + 4.0 * c * we)) / (2.0 * c)  # eq (42)
        return [(w, 1.0 + 2.0 * c * w)]
    a = -c
    disc = 1.0 - 4.0 * a * we
    with np.errstate(invalid="ignore"):
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
    w1 = (1.0 - root) / (2.0 * a)  # rising branch, ωe = ω − aω² > 0
    w2 = (1.0 + root) / (2.0 * a)  # falling branch, past the fold
    w3 = (1.0 + np.sqrt(1.0 + 4.0 * a * we)) / (2.0 * a)  # overtaken waves: aω² − ω = |ωe|
    jac = lambda w: np.abs(1.0 - 2.0 * a * w)  # noqa: E731
    return [(w1, jac(w1)), (w2, jac(w2)), (w3, jac(w3))]


def encounter_spectrum(omega_e, spectrum, *, speed: float, heading: float, g: float = 9.80665) -> np.ndarray:
    """One-sided spectrum in |ωe| (eq 41, every branch summed), m²·s/rad.

    ``spectrum`` is a callable one-sided wave spectrum S(ω).
    """
    we = np.asarray(omega_e, dtype=float)
    out = np.zeros_like(we)
    for w, jac in wave_frequencies(we, speed=speed, heading=heading, g=g):
        ok = np.isfinite(w) & (jac > 0)
        vals = np.zeros_like(we)
        vals[ok] = np.asarray(spectrum(w[ok])) / jac[ok]
        out += vals
    out[we < 0] = 0.0
    return out
