"""Random-phase realisations of a wave spectrum, and their time series at a moving ship.

η(t) = Σ_k a_k cos(ωe_k t + ε_k),   a_k = √(2 S(ω_k) Δω_k),   ε_k ~ U(0, 2π)

* ``n_components`` bins of equal width Δω over [ω_min, ω_max]; each frequency is drawn
  uniformly *inside* its bin, so the sum never repeats within a run (equal spacing would
  repeat after 2π/Δω).
* Each component k has its own heading β_k (cos-2s spreading for a short-crested sea:
  D(θ) ∝ cos^{2s}(θ/2), one direction per component, "single summation"), hence its own
  signed encounter frequency ωe_k = ω_k + ω_k² U cos β_k / g (eq 12).  A negative ωe is
  a component the ship overtakes (following seas); cos(ωe t + ε) with ωe < 0 is exactly the
  folded wave, so no special case is needed in the time domain.
* Any linear response with transfer function H_k (per unit wave amplitude) is
  Σ_k a_k Re(H_k e^{i(ωe_k t + ε_k)}) (eqs 13, 18, 19: the amplitude from the wave
  frequency, the time dependence at the encounter frequency).

Pure numpy; randomness only from the ``rng`` passed in.  The time series are computed in
blocks as one complex matrix product per block, e^{iωe(t0+τ)} = e^{iωe t0}·e^{iωe τ}, so the
cost is BLAS-bound and no array of size (n_steps × n_components) is ever held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..units import check_number

__all__ = ["RealisationError", "ComponentSea", "random_phase_components", "cos2s_headings", "component_series",
           "BLOCK"]

BLOCK = 256  #: time samples per matrix product of :func:`component_series` (cache-sized; see there)
SCALE_BLOCK = 4096  #: time samples per evaluation of a changing sea state's amplitude factors


class RealisationError(ValueError):
    """Bad parameters for a random-phase realisation."""


@dataclass(frozen=True)
class ComponentSea:
    """A drawn set of wave components (all arrays (K,)).

    omega : wave frequency, rad/s;  d_omega : bin width, rad/s;  amplitude : a_k, m;
    phase : ε_k, rad;  heading : β_k, rad (report's φ, 0 = head seas);  omega_e : signed
    encounter frequency, rad/s.
    """

    omega: np.ndarray
    d_omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    heading: np.ndarray
    omega_e: np.ndarray

    @property
    def n(self) -> int:
        return int(self.omega.size)

    def variance(self) -> float:
        """Σ a_k²/2: the variance of η this realisation carries (m²)."""
        return float(0.5 * np.sum(self.amplitude**2))


def cos2s_headings(n: int, *, mean: float, s: float, rng: np.random.Generator, n_grid: int = 4097) -> np.ndarray:
    """``n`` headings (rad) drawn from D(θ) ∝ cos^{2s}((θ − mean)/2) on (−π, π] around ``mean``.

    Inverse-CDF sampling on a fine grid (the CDF has no closed form for non-integer s).
    """
    check_number(s, name="spreading exponent s", kind="positive", error=RealisationError)
    th = np.linspace(-math.pi, math.pi, n_grid)
    pdf = np.cos(th / 2.0) ** (2.0 * s)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(th))])
    cdf /= cdf[-1]
    u = rng.uniform(0.0, 1.0, n)
    return mean + np.interp(u, cdf, th)


def random_phase_components(*, spectrum: Callable[[np.ndarray], np.ndarray], omega_min: float, omega_max: float,
                            n_components: int, speed: float, heading: float, rng: np.random.Generator,
                            spreading_s: float | None = None, g: float = 9.80665) -> ComponentSea:
    """Draw a :class:`ComponentSea` of the one-sided ``spectrum`` S(ω) (m²·s/rad).

    Parameters
    ----------
    spectrum : callable
        S(ω) for an array of wave frequencies (rad/s).
    omega_min, omega_max : float
        Frequency band, rad/s.
    n_components : int
        Number of components (bins).
    speed : float
        Ship speed U, m/s.
    heading : float
        Mean wave heading φ, rad (0 = head seas).
    rng : numpy.random.Generator
        Source of the frequencies, phases and headings.
    spreading_s : float or None
        cos-2s spreading exponent; None = long-crested (every β_k = φ).
    """
    if not (math.isfinite(omega_min) and math.isfinite(omega_max) and 0 < omega_min < omega_max):
        raise RealisationError(f"need 0 < omega_min < omega_max (rad/s), got {omega_min!r}, {omega_max!r}")
    check_number(n_components, name="n_components", kind="int", lo=1, error=RealisationError)
    dw = (omega_max - omega_min) / n_components
    edges = omega_min + dw * np.arange(n_components)
    omega = edges + dw * rng.uniform(0.0, 1.0, n_components)
    phase = rng.uniform(0.0, 2.0 * math.pi, n_components)
    S = np.asarray(spectrum(omega), dtype=float)
    if S.shape != omega.shape or not np.all(np.isfinite(S)) or np.any(S < 0):
        raise RealisationError("spectrum must return finite, non-negative values, one per frequency")
    amp = np.sqrt(2.0 * S * dw)
    if spreading_s is None:
        beta = np.full(n_components, float(heading))
    else:
        beta = cos2s_headings(n_components, mean=float(heading), s=float(spreading_s), rng=rng)
    omega_e = omega + omega**2 * speed * np.cos(beta) / g  # eq (12), per component
    return ComponentSea(omega=omega, d_omega=np.full(n_components, dw), amplitude=amp, phase=phase, heading=beta,
                        omega_e=omega_e)


def component_series(t: np.ndarray, *, omega_e: np.ndarray, coefficients: np.ndarray,
                     amplitude_scale: Callable[[np.ndarray], np.ndarray] | None = None,
                     block: int = BLOCK, dt: float | None = None) -> np.ndarray:
    """Σ_k Re(c_{k,j} · s_k(t) · e^{i ωe_k t}) for every output j: (len(t), m) real.

    Parameters
    ----------
    t : (n,) array
        Times, s.  Evenly spaced (the block factorisation needs a constant step).
    omega_e : (K,) array
        Signed encounter frequencies, rad/s.
    coefficients : (K, m) complex array
        c_k = a_k e^{iε_k} H_k: amplitude, phase and transfer function of each component.
    amplitude_scale : callable, optional
        s(t_block) -> (len(t_block), K) real factors (a changing sea state); None = 1.
    dt : float, optional
        The step of ``t``, s; None: ``t[1] − t[0]``.  A piece ``t = k·dt``, k = k0 … k1 − 1, of a longer
        record gives the record's own bits at those rows when ``dt`` is passed, k0 is a whole multiple of
        ``block`` and k1 is one too or the record's end (the same blocks and products; ``t[1] − t[0]`` of a
        late piece carries the round-off of t itself).  Other pieces agree to round-off.
    """
    t = np.asarray(t, dtype=float)
    w = np.asarray(omega_e, dtype=float)
    C = np.asarray(coefficients, dtype=complex)
    if C.ndim == 1:
        C = C[:, None]
    if C.shape[0] != w.size:
        raise RealisationError(f"coefficients have {C.shape[0]} rows for {w.size} components")
    n = t.size
    out = np.empty((n, C.shape[1]))
    if n == 0:
        return out
    if dt is None:
        dt = t[1] - t[0] if n > 1 else 1.0
    else:
        check_number(dt, name="component_series: dt", kind="positive", unit="s", error=RealisationError)
    # the spacing of t = k·dt carries the round-off of |t| itself (an ulp of 6e4 s is 7e-12 s, above 1e-9·dt)
    if n > 2 and not np.allclose(np.diff(t), dt, rtol=1e-9, atol=4 * np.finfo(float).eps * float(np.abs(t).max())):
        raise RealisationError("component_series needs evenly spaced times")
    # Re(E C) as one real product [cos | sin] @ [Re C; −Im C]: half the flops of the complex GEMM,
    # and blocks of 256 rows keep the (block, 2K) table in cache.  Measured (K = 256, 4 outputs,
    # 60 000 steps): complex, block 4096: 2.5 µs/step; real stacked, block 256: 0.25 µs/step; equal
    # to 1.5e-13 relative (the smaller phases ω·τ of short blocks are, if anything, more exact).
    # The block's start phase e^{iω t0} is computed directly for every block (no accumulated drift).
    B = min(block, n)
    ph = np.outer(dt * np.arange(B), w)
    E2 = np.hstack([np.cos(ph), np.sin(ph)])  # (B, 2K)
    K = w.size
    chunk = max(SCALE_BLOCK, B)
    for c0 in range(0, n, chunk):
        c1 = min(c0 + chunk, n)
        # the sea-state factors, evaluated once per chunk (a few spectrum evaluations each)
        sc = None if amplitude_scale is None else np.asarray(amplitude_scale(t[c0:c1]), dtype=float)
        for i0 in range(c0, c1, B):
            i1 = min(i0 + B, c1)
            Ck = C * np.exp(1j * w * t[i0])[:, None]
            Cs = np.concatenate([Ck.real, -Ck.imag])  # (2K, m)
            if sc is None:
                out[i0:i1] = E2[: i1 - i0] @ Cs
            else:
                f = sc[i0 - c0:i1 - c0]
                out[i0:i1] = np.hstack([E2[: i1 - i0, :K] * f, E2[: i1 - i0, K:] * f]) @ Cs
    return out
