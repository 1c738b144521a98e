"""Wave spectra, one-sided, SI: S(ω) in m²·s/rad for ω in rad/s.

Report chapter 2.  The report's Bretschneider form (eq 40) is one-sided: its zeroth
moment is m0 = H²/16, so that H = 4√m0 (eq 39).  The two-sided density used for
the shaping filter's white-noise intensity is S(ω)/2 on ±ω; the report's own
"π" convention (eqs 48–50) is available as :func:`report_two_sided`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate

from ..units import check_number

__all__ = [
    "SpectrumError", "bretschneider", "jonswap", "two_peak", "spectral_moment", "significant_height",
    "report_two_sided", "check_sea_parameters",
]


class SpectrumError(ValueError):
    """Bad sea-state parameters."""


def check_sea_parameters(*, hs: float, wm: float) -> tuple[float, float]:
    """Validate significant wave height ``hs`` (m) and modal frequency ``wm`` (rad/s)."""
    return (check_number(hs, name="hs", kind="positive", unit="m", error=SpectrumError),
            check_number(wm, name="wm", kind="positive", unit="rad/s", error=SpectrumError))


def bretschneider(omega, *, hs: float, wm: float) -> np.ndarray:
    """Bretschneider spectrum, eq (40): S = (1.25/4) H² ωm⁴/ω⁵ · exp(−1.25 (ωm/ω)⁴).

    Parameters
    ----------
    omega : array_like
        Wave frequency, rad/s (values ≤ 0 give 0).
    hs : float
        Significant wave height H, m.
    wm : float
        Modal (peak) frequency ωm, rad/s.

    Returns
    -------
    ndarray, m²·s/rad, same shape as ``omega``.
    """
    hs, wm = check_sea_parameters(hs=hs, wm=wm)
    w = np.asarray(omega, dtype=float)
    out = np.zeros_like(w)
    pos = w > 0
    x = wm / w[pos]
    out[pos] = 1.25 / 4.0 * hs**2 * x**4 / w[pos] * np.exp(-1.25 * x**4)
    return out


def jonswap(omega, *, hs: float, wp: float, gamma: float = 3.3,
            sigma_a: float = 0.07, sigma_b: float = 0.09) -> np.ndarray:
    """JONSWAP spectrum with peak enhancement ``gamma``, normalised so that m0 = Hs²/16.

    The shape is the Pierson–Moskowitz/Bretschneider form times γ^r,
    r = exp(−(ω − ωp)²/(2σ²ωp²)), σ = σa (ω ≤ ωp) or σb (ω > ωp).  The
    normalisation is computed by quadrature (not an empirical fit), so Hs is exact.

    Parameters: ``omega`` rad/s; ``hs`` m; ``wp`` peak frequency rad/s; ``gamma`` ≥ 1.
    """
    hs, wp = check_sea_parameters(hs=hs, wm=wp)
    gamma = check_number(gamma, name="gamma", lo=1.0, hi=20.0, error=SpectrumError)
    w = np.asarray(omega, dtype=float)
    return _jonswap_shape(w, wp, gamma, sigma_a, sigma_b) * (hs**2 / 16.0) / _jonswap_m0(wp, gamma, sigma_a, sigma_b)


def _jonswap_shape(w, wp, gamma, sa, sb):
    out = np.zeros_like(np.asarray(w, dtype=float))
    pos = w > 0
    wpos = w[pos]
    x = wp / wpos
    sig = np.where(wpos <= wp, sa, sb)
    r = np.exp(-((wpos - wp) ** 2) / (2.0 * sig**2 * wp**2))
    out[pos] = x**4 / wpos * np.exp(-1.25 * x**4) * gamma**r
    return out


def _jonswap_m0(wp, gamma, sa, sb):
    f = lambda w: float(_jonswap_shape(np.array([w]), wp, gamma, sa, sb)[0])  # noqa: E731
    a, _ = integrate.quad(f, 0.0, wp, limit=200)
    b, _ = integrate.quad(f, wp, np.inf, limit=200)
    return a + b


def two_peak(omega, *, hs_wind: float, wm_wind: float, hs_swell: float, wm_swell: float,
             gamma_swell: float = 1.0) -> np.ndarray:
    """Wind sea plus swell: Bretschneider wind sea + JONSWAP swell (γ = 1 gives Bretschneider).

    Total Hs = √(hs_wind² + hs_swell²).  Frequencies rad/s, heights m.
    """
    return bretschneider(omega, hs=hs_wind, wm=wm_wind) + jonswap(omega, hs=hs_swell, wp=wm_swell, gamma=gamma_swell)


def spectral_moment(spectrum, n: int = 0, *, omega_max: float = np.inf, points=None) -> float:
    """n-th spectral moment ∫ ωⁿ S(ω) dω of a callable one-sided spectrum, by adaptive quadrature."""
    f = lambda w: float(w**n * np.asarray(spectrum(np.array([w])))[0])  # noqa: E731
    if points:
        edges = [0.0, *sorted(points), omega_max]
        return float(sum(integrate.quad(f, a, b, limit=400)[0] for a, b in zip(edges[:-1], edges[1:])))
    val, _ = integrate.quad(f, 0.0, omega_max, limit=400)
    return float(val)


def significant_height(m0: float) -> float:
    """H = 4√m0, eq (39)."""
    return 4.0 * math.sqrt(m0)


def report_two_sided(omega, one_sided_spectrum) -> np.ndarray:
    """The report's eq (50): S(ω) = π S_β(|ω|) on both signs of ω.

    Eq (49) defines the wave spectrum S_β with a 1/π in front of the Fourier transform of
    the autocorrelation, so the ordinary two-sided density is π S_β: the white noise that
    drives the report's shaping filter has intensity π (end of chapter 2).
    """
    w = np.asarray(omega, dtype=float)
    return math.pi * one_sided_spectrum(np.abs(w))
