"""A long-crested wave field around the ship, reconstructed from the wave elevation at its origin (numpy only).

The Result of a run carries the truth's wave elevation η(t) at the ship's origin (``truth.eta``), at the
sensor clock; a model-consistent truth has nothing else (its sea is the report's shaping filter, which
has no wave components).  For the video, η over the rendered window (plus a margin) is written as a
Fourier sum in *encounter* frequency ωe_j = 2πj/T, and each term becomes a long-crested wave of that
encounter frequency at the run's speed U and heading φ (report convention, 0 = head seas):

    ωe = ω + ω² U cos φ / g   (the root ω continuous with ω = ωe at U = 0),   k = ω² / g,
    η(x, y, t) = Σ_j A_j cos(ωe_j t − k_j (d · r) + θ_j),   d = (−cos φ, sin φ)

in the ship's translating frame (x forward, y to port, m), d the direction the waves travel (as the
databases' β = π − φ).  At r = 0 this is the truth's η exactly (up to the Fourier sum's periodic wrap at
the window's ends); away from the ship it is the dispersive long-crested sea with that elevation — a
picture consistent with the truth at the ship, labelled as such in the video, not a second truth.
Terms with no real root (following seas, ωe above 1/(4U|cos φ|/g)) are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LongCrestedField", "field_from_elevation", "field_from_components"]


@dataclass(frozen=True)
class LongCrestedField:
    """Σ A_j cos(ωe_j t − k_j (d_j·r) + θ_j): amplitudes ``amp`` m, encounter frequencies ``omega_e`` rad/s,
    wavenumbers ``k`` rad/m, phases ``phase`` rad, travel directions ``d`` (2,) for every term or (J, 2) one
    per term (a short-crested sea of components), mean level ``mean`` m, origin time ``t0`` s."""

    amp: np.ndarray
    omega_e: np.ndarray
    k: np.ndarray
    phase: np.ndarray
    d: np.ndarray
    mean: float
    t0: float

    def elevation(self, t: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """η (m) at one time ``t`` (s, a scalar) and points ``x``, ``y`` (m, any equal shapes)."""
        if np.ndim(t) != 0:
            raise ValueError(f"elevation: t must be one time (a scalar), got shape {np.shape(t)}")
        x, y = np.asarray(x, float), np.asarray(y, float)
        if self.d.ndim == 1:
            s = np.multiply.outer(x * self.d[0] + y * self.d[1], self.k)  # (..., J)
        else:
            s = (np.multiply.outer(x, self.d[:, 0]) + np.multiply.outer(y, self.d[:, 1])) * self.k
        return self.mean + np.cos(self.omega_e * (t - self.t0) - s + self.phase) @ self.amp


def field_from_elevation(t: np.ndarray, eta: np.ndarray, *, speed_m_s: float, heading_rad: float,
                         g: float = 9.80665, max_terms: int = 400) -> LongCrestedField:
    """The long-crested field (module doc) whose elevation at the origin is ``eta`` (m) at ``t`` (s, evenly
    spaced).  ``max_terms``: keep the largest terms (the rendering cost is per term)."""
    t = np.asarray(t, float)
    eta = np.asarray(eta, float)
    if t.ndim != 1 or t.shape != eta.shape or t.size < 4:
        raise ValueError(f"t and eta must be equal 1-D arrays of ≥ 4 samples, got {t.shape} and {eta.shape}")
    if not np.all(np.isfinite(eta)):
        raise ValueError("eta has non-finite samples")
    n = t.size
    dt = float(t[1] - t[0])
    spec = np.fft.rfft(eta - eta.mean()) / n
    we = 2.0 * math.pi * np.fft.rfftfreq(n, dt)
    amp = 2.0 * np.abs(spec)
    if n % 2 == 0:
        amp[-1] /= 2.0  # the Nyquist term is not doubled
    phase = np.angle(spec)
    a = speed_m_s * math.cos(heading_rad) / g
    if abs(a) < 1e-12:
        w = we.copy()
        ok = we > 0
    else:
        disc = 1.0 + 4.0 * a * we
        ok = (we > 0) & (disc >= 0)
        w = np.where(ok, (-1.0 + np.sqrt(np.where(ok, disc, 1.0))) / (2.0 * a), 0.0)
        ok &= w > 0
    idx = np.flatnonzero(ok)
    if idx.size > max_terms:
        idx = idx[np.argsort(amp[idx])[::-1][:max_terms]]
    d = np.array([-math.cos(heading_rad), math.sin(heading_rad)])
    return LongCrestedField(amp=amp[idx], omega_e=we[idx], k=w[idx] ** 2 / g, phase=phase[idx], d=d,
                            mean=float(eta.mean()), t0=float(t[0]))


def field_from_components(*, omega: np.ndarray, omega_e: np.ndarray, amplitude: np.ndarray, phase: np.ndarray,
                          heading: np.ndarray, g: float = 9.80665, max_terms: int = 600) -> LongCrestedField:
    """The truth's own component sea η = Σ a_k cos(ωe_k t − k_k (d_k·r) + ε_k), k = ω²/g, d_k = (−cos φ_k,
    sin φ_k) (``shipcast.sea.realisation.ComponentSea``'s arrays, K each; φ the report heading of each
    component).  At r = 0 it is the truth's η (before any sea-state ramp); ``max_terms`` keeps the largest."""
    a = np.asarray(amplitude, float)
    idx = np.argsort(a)[::-1][:max_terms]
    hd = np.asarray(heading, float)[idx]
    w = np.asarray(omega, float)[idx]
    return LongCrestedField(amp=a[idx], omega_e=np.asarray(omega_e, float)[idx], k=w**2 / g,
                            phase=np.asarray(phase, float)[idx], d=np.stack([-np.cos(hd), np.sin(hd)], axis=1),
                            mean=0.0, t0=0.0)
