"""Rational approximation of the encounter spectrum and its shaping filter (eqs 43–47, 51).

The shaping filter is three cascaded second-order sections, eq (51):

    η / w = (s/ω0)² / (1 + 2ζ s/ω0 + (s/ω0)²)³,   ζ = 0.707

whose spectrum is ∝ y⁴/(1 + y⁴)³, y = ωe/ω0 (exactly so for ζ = 1/√2; the exponent
"3/2" printed in eq 45 is a typo: eq 51 builds the cube).  State 1 of the filter is η.

ω0 is placed by one of the report's two recipes (:class:`SeaVariant`):

* ``"peak-match"`` (heave-pitch listing A01EL; Table 2.1): x* is the root in
  [0.2, 5] of 5(1 − x⁴)(1 + 2αx) − 2αx⁵ = 0, the peak of S(ω)/(dωe/dω) in x = ω/ωm,
  z* = x* + αx*² (the encounter frequency of that peak over ωm, Table 2.1's γ(α)), and
  ω0 = 2^{1/4} ωm z*.  Table 2.1's β(α) = 6.75 e^{−1.25/x*⁴} / (x*⁵(1 + 2αx*)) matches the
  two peaks' heights (6.75 = 1/max y⁴/(1+y⁴)³ for ζ = 1/√2; shipcast uses the
  exact peak of the ζ = 0.707 filter, 6.7442, which reproduces Table 2.1 to 0.02 %).
* ``"listing"`` (sway-roll-yaw listing SRY): ω0 = |ωm(1 + α)|/δ, δ = 2^{−1/4} the peak
  location of the rational shape.

with α = U ωm cos φ / g (eq 44).  The report covers α ≥ 0.  **Following seas** (α < 0):
the encounter spectrum folds (see :mod:`shipcast.sea.encounter`) and has an integrable
singularity, so neither peak recipe is meaningful.  shipcast then places ω0 by the
*effective encounter modal frequency* ω_em = ωm · (m1/m0 of the exact folded encounter
spectrum) / (m1/m0 of the Bretschneider spectrum in ω): both variants use
ω0 = ω_em/δ.  ω_em equals ωm at α = 0, so the recipe is continuous (though not smooth)
with both report recipes at beam seas, and it falls as the ship outruns more of the waves.

Noise intensity (:class:`NoiseScaling`): ``"variance"`` (default) scales the white noise so
that Var(η) = H²/16 (eq 39), which reproduces Tables 4.3 and 4.5; ``"peak-S0"`` uses
eq (46)'s S0 = (1.25/4ωm) H² β(α) with the report's two-sided intensity π S0 (eq 50).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy import optimize, special

from ..units import check_number
from .spectra import check_sea_parameters

__all__ = [
    "SeaVariant", "NoiseScaling", "ZETA", "DELTA", "peak_match_coefficients", "table_2_1",
    "effective_encounter_modal_frequency", "ShapingFilter", "shaping_filter", "alpha_parameter",
]

ZETA = 0.707  #: damping of each section, eq (51) (the report's J = 0.707)


def _delta(zeta: float) -> float:
    """Peak location y* of |H(iy)|² for sections of damping ζ (listing SRY's DELTA)."""
    return math.sqrt(1.0 - 2.0 * zeta**2 + math.sqrt(9.0 - 4.0 * zeta**2 + 4.0 * zeta**4)) / 2.0


DELTA = _delta(ZETA)  #: ≈ 2^{-1/4} = 0.8409
#: 1 / max_y |H(iy)|²·ω0⁴ for ζ = 0.707: 6.7442 (6.75 exactly for ζ = 1/√2).  Listing SRY's BET.
PEAK_CONSTANT = ((1.0 - DELTA**2) ** 2 + 4.0 * ZETA**2 * DELTA**2) ** 3 / DELTA**4


class SeaVariant(str, enum.Enum):
    PEAK_MATCH = "peak-match"
    LISTING = "listing"


class NoiseScaling(str, enum.Enum):
    VARIANCE = "variance"
    PEAK_S0 = "peak-S0"


def alpha_parameter(*, speed: float, heading: float, wm: float, g: float) -> float:
    """α = U ωm cos φ / g, eq (44)."""
    return speed * wm * math.cos(heading) / g


def _fx(x: float, alpha: float) -> float:
    return 5.0 * (1.0 - x**4) * (1.0 + 2.0 * alpha * x) - 2.0 * alpha * x**5


def peak_match_coefficients(alpha: float) -> tuple[float, float, float]:
    """(x*, γ(α) = z*, β(α)) of the heave-pitch peak-match construction, α ≥ 0."""
    check_number(alpha, name="alpha", kind="nonnegative", why="(the peak-match construction)")
    x = optimize.brentq(_fx, 0.2, 5.0, args=(alpha,), xtol=1e-14, rtol=1e-14)
    z = x + alpha * x**2
    # height of S(ω)/(dωe/dω) at its peak over the height of the ζ = 0.707 rational shape's peak
    beta = PEAK_CONSTANT * math.exp(-1.25 / x**4) / (x**5 * (1.0 + 2.0 * alpha * x))
    return x, z, beta


def table_2_1(alphas=None) -> list[tuple[float, float, float]]:
    """Table 2.1 recomputed: rows (α, γ(α), β(α)) for α = 0, 0.1, …, 2."""
    alphas = np.round(np.arange(0.0, 2.0001, 0.1), 10) if alphas is None else alphas
    return [(float(a), *peak_match_coefficients(float(a))[1:]) for a in alphas]


def _bretschneider_partial_moment(n: int, w0: float, wm: float) -> tuple[float, float]:
    """∫ωⁿ S(ω) dω of the Bretschneider spectrum (eq 40) at H = 4 m (m0 = 1) over [0, ω0] and [ω0, ∞).

    With u = 1.25 (ωm/ω)⁴ the integrand becomes (1.25^¼ ωm)ⁿ u^(−n/4) e^(−u) du, so the two parts
    are (1.25^¼ ωm)ⁿ Γ(1 − n/4) times the regularised incomplete gamma functions Q and P at
    u0 = 1.25 (ωm/ω0)⁴ (n < 4).  Exact; it replaced adaptive quadrature (scipy.integrate.quad), which
    cost ~16 ms per following-sea model and most of adaptive-kf's model builds."""
    scale = (1.25 ** 0.25 * wm) ** n * math.gamma(1.0 - 0.25 * n)
    if w0 <= 0.0:
        return 0.0, scale
    if math.isinf(w0):
        return scale, 0.0
    u0 = 1.25 * (wm / w0) ** 4
    return scale * float(special.gammaincc(1.0 - 0.25 * n, u0)), scale * float(special.gammainc(1.0 - 0.25 * n, u0))


def effective_encounter_modal_frequency(*, speed: float, heading: float, wm: float, g: float) -> float:
    """ω_em for following seas: ωm × (m1/m0 of the folded encounter spectrum)/(m1/m0 in ω).

    For cos φ ≥ 0 this returns the report's ωm(1 + α).

    The moments of the folded encounter spectrum are taken in the wave-frequency domain, where
    the change of variables summed over every branch (eq 41) is exact and has no Jacobian
    singularity at the fold: m0_e = ∫S(ω)dω and m1_e = ∫|ω + ω²U cos φ/g| S(ω)dω, split at
    ω = g/(U|cos φ|) where ωe changes sign, each part a Bretschneider partial moment in closed form
    (:func:`_bretschneider_partial_moment`).  tests/test_sea_spectra.py checks the result against
    the encounter-domain integral of S_e(ωe) and against quadrature of the wave-domain moments.
    """
    alpha = alpha_parameter(speed=speed, heading=heading, wm=wm, g=g)
    if alpha >= 0:
        return wm * (1.0 + alpha)
    check_sea_parameters(hs=4.0, wm=wm)
    a = speed * math.cos(heading) / g  # < 0: ωe = ω + a ω²
    w_ride = -1.0 / a  # ωe = 0: ω + aω² ≥ 0 below, < 0 above
    m1_lo, m1_hi = _bretschneider_partial_moment(1, w_ride, wm)
    m2_lo, m2_hi = _bretschneider_partial_moment(2, w_ride, wm)
    m1 = (m1_lo + a * m2_lo) - (m1_hi + a * m2_hi)
    m0 = sum(_bretschneider_partial_moment(0, w_ride, wm))
    mean_ratio = sum(_bretschneider_partial_moment(1, w_ride, wm)) / wm  # m1/m0 in ω, in units of ωm
    return (m1 / m0) / mean_ratio


def _sea_A(omega0: float, zeta: float = ZETA) -> np.ndarray:
    """The 6×6 cascade of eq (51)."""
    A = np.zeros((6, 6))
    w2 = omega0**2
    for k in (0, 2, 4):
        A[k, k + 1] = 1.0
        A[k + 1, k] = -w2
        A[k + 1, k + 1] = -2.0 * zeta * omega0
        if k < 4:
            A[k + 1, k + 3] = w2
    return A


@dataclass(frozen=True)
class ShapingFilter:
    """The sea's 6-state shaping filter: ẋ = A x + b w, η = x[0], E[w w] = intensity δ.

    Attributes: ``omega0`` (rad/s), ``A`` (6, 6), ``b`` (6, 1), ``intensity`` (m²·s/rad·…,
    two-sided), ``alpha``, ``variant``, ``scaling``, ``gamma``/``beta`` (Table 2.1 values
    where defined), ``hs`` (m), ``wm`` (rad/s).
    """

    omega0: float
    A: np.ndarray
    b: np.ndarray
    intensity: float
    alpha: float
    variant: str
    scaling: str
    hs: float
    wm: float
    gamma: float | None
    beta: float | None

    def variance(self) -> float:
        """Var(η) of this filter, m² (Lyapunov)."""
        X = sla.solve_continuous_lyapunov(self.A, -self.intensity * (self.b @ self.b.T))
        return float(X[0, 0])

    def spectrum(self, omega_e) -> np.ndarray:
        """One-sided model spectrum of η in encounter frequency, m²·s/rad (2 × two-sided / 2π … see notes).

        One-sided density S⁺(ω) = intensity · |H(iω)|² / π, so that ∫₀^∞ S⁺ dω = Var(η).
        """
        y = np.asarray(omega_e, dtype=float) / self.omega0
        H2 = y**4 / ((1 - y**2) ** 2 + 4 * ZETA**2 * y**2) ** 3
        return self.intensity * H2 / math.pi


def shaping_filter(*, hs: float, wm: float, speed: float, heading: float, g: float,
                   variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
                   scaling: NoiseScaling | str = NoiseScaling.VARIANCE) -> ShapingFilter:
    """Build the sea shaping filter for a Bretschneider sea of ``hs`` (m), ``wm`` (rad/s).

    ``speed`` m/s, ``heading`` rad, ``g`` m/s² (the DD-963 models use the report's
    32.2 ft/s²).  See the module docstring for ``variant`` and ``scaling``.
    """
    hs, wm = check_sea_parameters(hs=hs, wm=wm)
    variant = SeaVariant(variant)
    scaling = NoiseScaling(scaling)
    alpha = alpha_parameter(speed=speed, heading=heading, wm=wm, g=g)
    gamma = beta = None
    if alpha >= 0 and variant is SeaVariant.PEAK_MATCH:
        _, gamma, beta = peak_match_coefficients(alpha)
        omega0 = 2.0**0.25 * wm * gamma
    elif alpha >= 0:
        omega0 = wm * (1.0 + alpha) / DELTA
        beta = PEAK_CONSTANT
    else:
        omega0 = effective_encounter_modal_frequency(speed=speed, heading=heading, wm=wm, g=g) / DELTA
    A = _sea_A(omega0)
    b = np.zeros((6, 1))
    # Input scaled by ω0⁴ so that state 1 is exactly (s/ω0)²/(…)³ · (ω0⁴ … ): see eq (51):
    # with b = e6 the cascade gives x1 = ω0⁴ s² w / (s² + 2ζω0 s + ω0²)³ = (s/ω0)² w / (1 + …)³ / ω0⁴ · ω0⁴.
    b[5, 0] = 1.0
    X = sla.solve_continuous_lyapunov(A, -(b @ b.T))
    unit_var = X[0, 0]
    if scaling is NoiseScaling.VARIANCE:
        intensity = (hs**2 / 16.0) / unit_var
    else:
        if beta is None:
            raise ValueError("noise scaling 'peak-S0' (eq 46) is defined only for alpha >= 0 "
                             f"(head to beam seas); alpha = {alpha:.4g}")
        S0 = 1.25 / (4.0 * wm) * hs**2 * beta  # eq (46)
        intensity = math.pi * S0  # eq (50): the driving noise has intensity π
    return ShapingFilter(omega0=omega0, A=A, b=b, intensity=float(intensity), alpha=alpha, variant=variant.value,
                         scaling=scaling.value, hs=hs, wm=wm, gamma=gamma, beta=beta)
