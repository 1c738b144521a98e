"""A higher-order rational fit of the encounter Bretschneider spectrum, as an alternative shaping filter.

The report's filter (:mod:`.shaping`) has the fixed shape y⁴/(1 + y⁴)³: its density rises only as ωe⁴
below the peak, while the exact encounter spectrum is cut off by exp(−1.25 (ωm/ω)⁴).  At the DD-963's
roll resonance (ωe = 0.484 rad/s, 45°, 15.5 ft/s) it puts about 157 times the exact density
(notes/validation_truth.md).  This module fits instead

    η / w = s^k / D(s),   D(s) = ∏_{i=0}^{m−1} (s² + a_i s + b_i),   n = 2m states, k = n − 2,

by least squares on the log density, so the flank below the peak can rise as ωe^{2k}:

* the fit is made in the normalised encounter frequency u = ωe/ωm, where the exact spectrum depends on
  α = U ωm cos φ / g alone (x = ω/ωm, u = x + αx², S_e ωm/H² = (1.25/4) x⁻⁵ e^{−1.25 x⁻⁴}/(1 + 2αx));
* the fit band runs from where the exact S_e falls to :data:`FIT_LEVEL` (10⁻⁴) of its peak below the peak
  (the steep flank, where the DD-963's roll resonance sits) to where it falls to :data:`FIT_LEVEL_HIGH`
  (10⁻²) above it, on a uniform grid in u; the residual is log S_model − log S_e with its mean removed (the
  scale is set afterwards); scipy's least_squares (Levenberg–Marquardt) from a fixed grid of 9 starts;
* every a_i, b_i is the exponential of a free parameter (a, b > 0), so every section, and hence the
  filter, is stable; the zeros are at s = 0 only (none in the right half-plane: the minimum-phase
  spectral factor of a density whose zeros are at ω = 0);
* the white-noise intensity is then set so that Var(η) = H²/16 (eq 39) exactly, by Lyapunov, as the
  report's ``"variance"`` noise scaling does.

Realisation (η, η̇ are states 0 and 1, as in the report's filter): section 0 is the strictly proper
1/(s² + a₀s + b₀) whose states are (η, η̇); sections 1 … m−1 are s²/(s² + a_i s + b_i) (a feedthrough of
their input, v − a_i ż − b_i z), cascaded upstream of it, the last one driven by w.  The noise therefore
enters every section's second state; C G = 0 still holds for η (relative degree 2).

A short-crested sea (``spreading_s``, cos-2s) is fitted on its own encounter density, summed over directions
(:func:`spread_encounter_density`), whose flank below the peak is far fuller than the long-crested one.

Only head to beam seas (α ≥ 0) at the mean heading: in following seas the encounter spectrum folds and has an
integrable singularity at the fold (:mod:`.encounter`), which no rational density represents; the builder raises
:class:`~shipcast.sea.spectra.SpectrumError` there.  Pure math (numpy/scipy).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import least_squares

from .shaping import alpha_parameter
from .spectra import SpectrumError, bretschneider, check_sea_parameters, jonswap

__all__ = ["SPECTRUM_MODELS", "FIT_LEVEL", "RationalSeaFilter", "rational_sea_filter", "exact_encounter_density",
           "spectrum_order", "encounter_band", "spread_encounter_density", "DESIGN_SEA_STATES", "DESIGN_SEA_POWER",
           "design_sea_filter",
           "design_encounter_density"]

#: the sea models a filter may name ([filter] spectrum): the report's filter, or a fit with 8 or 10 states
SPECTRUM_MODELS = ("report", "order8", "order10")
#: the fit band: where the exact encounter spectrum is at least this fraction of its peak (four decades)
FIT_LEVEL = 1e-4
#: above the peak the band ends where the exact spectrum falls to this fraction of its peak
FIT_LEVEL_HIGH = 1e-2
#: a short-crested sea's band starts at this fraction of its peak: the waves it overtakes (from behind, above
#: g/(U|cos|)) leave a floor of about 2e-4 of the peak at low encounter frequency (45°, s = 4, 15.5 ft/s)
FIT_LEVEL_SPREAD = 1e-3
#: the short-crested density's waves run over this band of multiples of ωm (the truth's default band, 0.4–6 ωm)
SPREAD_X_MIN, SPREAD_X_MAX = 0.4, 6.0
_N_GRID = 600
#: the states of a database model's sea filter fitted to its design sea (:func:`design_sea_filter`): the report's 6
DESIGN_SEA_STATES = 6
#: its numerator power: s³ over six poles, so the density rises as ω⁶ below the peak and falls as ω⁻⁶ above it (a
#: JONSWAP or Bretschneider sea: e^{−1.25(ωp/ω)⁴} below, ω⁻⁵ above).  s⁴ fits the peak better (log rms 0.26 against
#: 0.36 for JONSWAP γ 3.3) but its ω⁻⁴ tail puts wave energy above the band that the sea lacks; the MSS FPSO's
#: beam-sea pitch error/σ on the frequency-domain truth is then 1.19 / 1.22 at Tp 10 / 12 s, against 1.16 / 1.10
#: with s³
DESIGN_SEA_POWER = 3


def spectrum_order(name: str) -> int:
    """Number of sea states of a fitted sea model name (``"order8"`` → 8); SpectrumError for any other."""
    if name not in SPECTRUM_MODELS or name == "report":
        raise SpectrumError(f"spectrum must be one of {', '.join(SPECTRUM_MODELS[1:])} for a fitted sea filter, "
                            f"got {name!r}")
    return int(name[len("order"):])


def exact_encounter_density(u: np.ndarray, alpha: float) -> np.ndarray:
    """S_e ωm / H² of the Bretschneider sea at normalised encounter frequencies ``u`` = ωe/ωm (α ≥ 0).

    Eqs (40)–(42): x = ω/ωm solves u = x + αx², and S_e = S(ω)/(dωe/dω) with dωe/dω = 1 + 2αx."""
    u = np.asarray(u, dtype=float)
    x = 2.0 * u / (1.0 + np.sqrt(1.0 + 4.0 * alpha * u))  # eq (42), written without cancellation at α → 0
    out = np.zeros_like(u)
    pos = x > 0
    xp = x[pos]
    out[pos] = 1.25 / 4.0 * xp**-5 * np.exp(-1.25 * xp**-4) / (1.0 + 2.0 * alpha * xp)
    return out


def _log_model(p: np.ndarray, u: np.ndarray, k: int) -> np.ndarray:
    """log |s^k / D(s)|² at s = iu for section parameters p = log(a_i), log(b_i)."""
    ab = np.exp(np.clip(p, -30.0, 30.0))
    s = 1j * u
    out = 2.0 * k * np.log(u)
    for i in range(p.size // 2):
        out -= 2.0 * np.log(np.abs(s * s + ab[2 * i] * s + ab[2 * i + 1]))
    return out


def _band_of(density, *, low: float, high: float) -> tuple[float, float, float]:
    """(u_lo, u_peak, u_hi) of a normalised density: the contiguous region around its peak where it is at least
    ``low`` (below the peak) and ``high`` (above) of the peak (a grid search on u ∈ [0.05, 12], step 0.002)."""
    wide = np.linspace(0.05, 12.0, 6000)
    Sw = density(wide)
    i_pk = int(np.argmax(Sw))
    below = np.nonzero(Sw[:i_pk] < low * Sw[i_pk])[0]
    above = np.nonzero(Sw[i_pk:] < high * Sw[i_pk])[0]
    u_lo = float(wide[below[-1] + 1]) if below.size else float(wide[0])
    u_hi = float(wide[i_pk + above[0] - 1]) if above.size else float(wide[-1])
    return u_lo, float(wide[i_pk]), u_hi


def encounter_band(alpha: float, *, low: float = FIT_LEVEL, high: float = FIT_LEVEL_HIGH) -> tuple[float, float, float]:
    """(u_lo, u_peak, u_hi) of the exact long-crested encounter spectrum in u = ωe/ωm (α ≥ 0): the frequencies
    below and above its peak where it falls to ``low`` and ``high`` of the peak (step 0.002)."""
    return _band_of(lambda u: exact_encounter_density(u, alpha), low=low, high=high)


def _cumulative(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """∫ S dx of eq (40) over H² ωm⁻¹ from 0 to x, the waves restricted to [lo, hi]: (1/16) e^{−1.25 x⁻⁴} in closed form."""
    xc = np.clip(x, lo, hi)
    return np.exp(-1.25 * xc**-4.0) / 16.0


def spread_encounter_density(u, *, a0: float, heading: float, s: float, x_min: float = SPREAD_X_MIN,
                             x_max: float = SPREAD_X_MAX, n_theta: int = 360, bin_width: float = 0.005) -> np.ndarray:
    """S_e ωm / H² in u = |ωe|/ωm of a short-crested Bretschneider sea, cos-2s spreading D(θ) ∝ cos^{2s}(θ/2)
    about the mean relative heading ``heading`` (rad), ``a0`` = U ωm / g.

    A wave of frequency x = ω/ωm from direction φ + θ meets the ship at u = |x + a x²|, a = a0 cos(φ + θ) (eq 12),
    which folds for the directions from behind (a < 0: a rising branch up to u = 1/(4|a|), a falling one back to 0
    at x = 1/|a|, and the overtaken waves beyond).  The density is the exact average over each u-bin of width
    ``bin_width``: the wave variance whose u falls in the bin, ∫ S dx over each branch's x-interval (closed form,
    :func:`_cumulative`), summed over the branches and over ``n_theta`` directions weighted by D(θ) dθ, divided by
    the bin width; read at ``u`` by linear interpolation between bin centres.  Why bins: summed over directions,
    the folds' integrable singularities (:mod:`.encounter`) sit at a different u for each direction, and a bin
    average has none.  The waves run over x ∈ [``x_min``, ``x_max``] (the truth's default band, 0.4–6 ωm).
    """
    th = np.linspace(-math.pi, math.pi, n_theta, endpoint=False)
    D = np.cos(th / 2.0) ** (2.0 * s)
    D /= D.sum()
    a = (a0 * np.cos(heading + th))[:, None]
    edges = np.arange(0.0, 12.0 + bin_width, bin_width)[None, :]
    F = lambda x: _cumulative(x, x_min, x_max)  # noqa: E731
    mass = np.zeros((th.size, edges.size))  # cumulative variance below each edge, per direction
    ahead = a[:, 0] >= 0.0
    aa = a[ahead]
    mass[ahead] = F(2.0 * edges / (1.0 + np.sqrt(1.0 + 4.0 * aa * edges)))  # eq (42), one branch
    b = -a[~ahead]
    if b.size:
        u_top = 1.0 / (4.0 * b)  # the fold
        uc = np.minimum(edges, u_top)
        root = np.sqrt(np.maximum(1.0 - 4.0 * b * uc, 0.0))
        x1 = 2.0 * uc / (1.0 + root)  # rising branch: x from 0 to 1/(2b)
        x2 = (1.0 + root) / (2.0 * b)  # falling branch: x from 1/(2b) down to 1/b as u rises from u_top to 0
        x3 = (1.0 + np.sqrt(1.0 + 4.0 * b * edges)) / (2.0 * b)  # overtaken: x from 1/b up
        mass[~ahead] = F(x1) + (F(1.0 / b) - F(x2)) + (F(x3) - F(1.0 / b))
    dens = (D[:, None] * np.diff(mass, axis=1)).sum(axis=0) / bin_width
    centres = 0.5 * (edges[0, 1:] + edges[0, :-1])
    return np.interp(np.asarray(u, dtype=float), centres, dens)


def _fit_sections(density, n: int, *, low: float, k: int | None = None
                  ) -> tuple[np.ndarray, np.ndarray, float, float, float]:
    """(sections (m, 2) of (a, b) in u units, band (u_lo, u_hi), rms and max |log error| on the band, u_peak)
    of the fit of a normalised ``density`` (a callable of u) by s^k/D(s), k default n − 2."""
    k = n - 2 if k is None else k
    u_lo, u_pk, u_hi = _band_of(density, low=low, high=FIT_LEVEL_HIGH)
    u = np.linspace(u_lo, u_hi, _N_GRID)
    y = np.log(density(u))

    def resid(p):
        r = _log_model(p, u, k) - y
        return r - r.mean()

    best = None
    m = n // 2
    for w0 in (0.8, 1.0, 1.25):  # a fixed grid of starts around the peak; the best local minimum is kept
        for z in (0.3, 0.6, 0.9):
            wn = w0 * u_pk * np.linspace(0.85, 1.15, m)
            p0 = np.log(np.column_stack([2.0 * z * wn, wn**2]).ravel())
            r = least_squares(resid, p0, method="lm", max_nfev=400 * n)
            if best is None or r.cost < best.cost:
                best = r
    e = resid(best.x)
    sections = np.exp(best.x).reshape(m, 2)
    return sections, np.array([u_lo, u_hi]), float(np.sqrt(np.mean(e**2))), float(np.max(np.abs(e))), u_pk


@dataclass(frozen=True)
class RationalSeaFilter:
    """The fitted sea filter: ẋ = A x + b w, η = x[0], η̇ = x[1], E[w w] = ``intensity`` δ (two-sided).

    Duck-compatible with :class:`~shipcast.sea.shaping.ShapingFilter` where the model builders use it.
    ``sections`` (m, 2): (a_i rad/s, b_i rad²/s²) of D(s), section 0 the output section; ``k`` the
    numerator power; ``band`` (lo, hi) rad/s of encounter frequency; ``log_rms_error``,
    ``log_max_error``: of log S_model − log S_e on the fit band before the variance scaling (natural log);
    ``omega0``: the exact encounter spectrum's peak, rad/s; ``hs`` m, ``wm`` rad/s.
    """

    A: np.ndarray
    b: np.ndarray
    intensity: float
    sections: np.ndarray
    k: int
    band: tuple[float, float]
    log_rms_error: float
    log_max_error: float
    omega0: float
    alpha: float
    hs: float
    wm: float
    variant: str
    scaling: str = "variance"
    spreading_s: float | None = None
    gamma: float | None = None
    beta: float | None = None

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def variance(self) -> float:
        """Var(η), m² (Lyapunov)."""
        X = sla.solve_continuous_lyapunov(self.A, -self.intensity * (self.b @ self.b.T))
        return float(X[0, 0])

    def transfer(self, omega_e) -> np.ndarray:
        """η/w at s = iωe (complex, the shape of ``omega_e`` rad/s)."""
        s = 1j * np.asarray(omega_e, dtype=float)
        H = s**self.k
        for a, b in self.sections:
            H = H / (s * s + a * s + b)
        return H

    def spectrum(self, omega_e) -> np.ndarray:
        """One-sided density of η in encounter frequency, m²·s/rad: intensity·|H(iωe)|²/π (∫₀^∞ = Var η)."""
        return self.intensity * np.abs(self.transfer(omega_e)) ** 2 / math.pi


def _realise(sections: np.ndarray, k: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(A (n, n), b (n, 1)) of s^k/D(s) as the cascade of the module docstring; ``k`` (default n − 2) is spread over
    sections 1 … m−1 upstream first, each s^p/(…) with p ≤ 2 (p = 2: the feedthrough v − a ż − b z; p = 1: ż)."""
    m = sections.shape[0]
    n = 2 * m
    k = n - 2 if k is None else int(k)
    if not 0 <= k <= n - 2:
        raise ValueError(f"numerator power must be in [0, {n - 2}] for {n} states, got {k}")
    powers = [0] * m
    left = k
    for i in range(m - 1, 0, -1):
        powers[i] = min(2, left)
        left -= powers[i]
    A = np.zeros((n, n))
    b = np.zeros((n, 1))
    # y_row / y_w: the output of section i (i ≥ 1) as a row over the states and a coefficient of w
    y_row, y_w = np.zeros(n), 1.0  # the input of the last section is w itself
    for i in range(m - 1, -1, -1):
        a_i, b_i = sections[i]
        p, q = 2 * i, 2 * i + 1
        A[p, q] = 1.0
        A[q, p] = -b_i
        A[q, q] = -a_i
        A[q] += y_row  # z̈ = −b z − a ż + v, v = the upstream section's output
        b[q, 0] = y_w
        if i > 0:  # this section's output feeds section i − 1
            if powers[i] == 2:  # s²/(…) · v = v − a ż − b z
                y_row = y_row.copy()
                y_row[p] -= b_i
                y_row[q] -= a_i
            else:  # s/(…) · v = ż, or 1/(…) · v = z: a state, no feedthrough
                y_row = np.zeros(n)
                y_row[q if powers[i] == 1 else p] = 1.0
                y_w = 0.0
    return A, b


def rational_sea_filter(*, hs: float, wm: float, speed: float, heading: float, g: float,
                        model: str = "order10", spreading_s: float | None = None) -> RationalSeaFilter:
    """The fitted sea filter of ``model`` ("order8" | "order10") for a Bretschneider sea.

    ``hs`` m, ``wm`` rad/s, ``speed`` m/s, ``heading`` rad (the report's φ, 0 = head seas; the mean heading of a
    short-crested sea), ``g`` m/s², ``spreading_s``: None for a long-crested sea, else the cos-2s exponent s of a
    short-crested one, whose encounter density (:func:`spread_encounter_density`) the filter is fitted to: its
    flank below the peak is far fuller (the waves from abeam and behind meet the ship at lower ωe; at the DD-963's
    roll resonance, 45°, s = 4, about 48 times the long-crested density).  Its band starts where it falls to
    :data:`FIT_LEVEL_SPREAD` of its peak (above the floor of the overtaken waves).
    Raises SpectrumError for following seas (cos φ < 0 at speed; see the module docstring).
    """
    hs, wm = check_sea_parameters(hs=hs, wm=wm)
    n = spectrum_order(model)
    alpha = alpha_parameter(speed=speed, heading=heading, wm=wm, g=g)
    if not (math.isfinite(alpha) and alpha >= 0.0):
        raise SpectrumError(f"spectrum {model!r}: the fitted sea filter covers head to beam seas (alpha = "
                            f"U wm cos(heading)/g >= 0), got alpha = {alpha:.4g} (speed {speed:g} m/s, heading "
                            f"{heading:.4g} rad): the encounter spectrum folds in following seas; use 'report'")
    if spreading_s is None:
        sections_u, band_u, rms, mx, u_pk = _fit_sections(lambda u: exact_encounter_density(u, alpha), n,
                                                          low=FIT_LEVEL)
    else:
        s = float(spreading_s)
        if not (math.isfinite(s) and s > 0):
            raise SpectrumError(f"spreading_s must be > 0 (cos-2s exponent), got {spreading_s!r}")
        grid = np.linspace(0.0, 12.0, 4801)
        table = spread_encounter_density(grid, a0=speed * wm / g, heading=heading, s=s)  # the histogram, once
        sections_u, band_u, rms, mx, u_pk = _fit_sections(lambda u: np.interp(u, grid, table), n,
                                                          low=FIT_LEVEL_SPREAD)
    return _from_fit((sections_u, band_u, rms, mx, u_pk), k=n - 2, hs=hs, wm=wm, alpha=alpha, variant=model,
                     spreading_s=None if spreading_s is None else float(spreading_s))


def _from_fit(fit, *, k: int, hs: float, wm: float, alpha: float, variant: str,
              spreading_s: float | None = None) -> RationalSeaFilter:
    """The filter of a normalised fit (:func:`_fit_sections`' tuple) in rad/s, its noise scaled to Var(η) = H²/16."""
    sections_u, band_u, rms, mx, u_pk = fit
    sections = sections_u * np.array([wm, wm**2])  # a in rad/s, b in rad²/s²
    A, b = _realise(sections, k)
    X = sla.solve_continuous_lyapunov(A, -(b @ b.T))
    intensity = (hs**2 / 16.0) / float(X[0, 0])  # eq (39): Var(η) = H²/16
    return RationalSeaFilter(A=A, b=b, intensity=float(intensity), sections=sections, k=int(k),
                             band=(float(band_u[0] * wm), float(band_u[1] * wm)), log_rms_error=rms,
                             log_max_error=mx, omega0=u_pk * wm, alpha=alpha, hs=hs, wm=wm, variant=variant,
                             spreading_s=spreading_s)


def design_encounter_density(u, *, spectrum: str, gamma: float, alpha: float) -> np.ndarray:
    """S_e ωm / H² at normalised encounter frequencies ``u`` = ωe/ωm of the design sea ``spectrum`` ("jonswap",
    peak ωm and ``gamma``, or "bretschneider", modal ωm), α = U ωm cos φ / g ≥ 0: as
    :func:`exact_encounter_density`, S_e = S(x)/(1 + 2αx) with x = ω/ωm the root of u = x + αx²."""
    u = np.asarray(u, dtype=float)
    x = 2.0 * u / (1.0 + np.sqrt(1.0 + 4.0 * alpha * u))
    S = jonswap(x, hs=1.0, wp=1.0, gamma=gamma) if spectrum == "jonswap" else bretschneider(x, hs=1.0, wm=1.0)
    return S / (1.0 + 2.0 * alpha * x)


@functools.lru_cache(maxsize=128)
def _design_fit(spectrum: str, gamma: float, alpha: float, n: int, k: int):
    """The normalised fit of :func:`design_sea_filter` (it depends on the sea's shape and α only; a database model
    build asks for it once per direction and per refit, so it is kept)."""
    return _fit_sections(lambda u: design_encounter_density(u, spectrum=spectrum, gamma=gamma, alpha=alpha), n,
                         low=FIT_LEVEL, k=k)


def design_sea_filter(*, spectrum: str, hs: float, wm: float, gamma: float, speed: float, heading: float, g: float,
                      n: int = DESIGN_SEA_STATES, k: int = DESIGN_SEA_POWER) -> RationalSeaFilter:
    """A sea filter of ``n`` states fitted to the encounter density of the design sea itself: s^k/D(s) (default
    :data:`DESIGN_SEA_POWER`) on the log density as :func:`rational_sea_filter` fits (same band and starts, the
    realisation with the power spread over the upstream sections, η and η̇ states 0 and 1, Var η = H²/16), for a
    database vessel's filter model (``sea_model = "fitted"``).

    Why: the report's filter has one shape, y⁴/(1 + y⁴)³, broader than Bretschneider's and much broader than a
    JONSWAP γ 3.3 sea's (at 0.6 ωp 159 times its density, at the peak 0.39 of it); a filter whose sea is broader
    than the real one carries energy below the band where the sea has none, and its σ of a DOF the sea barely drives
    there (pitch in beam seas) comes out wide.
    ``spectrum`` "jonswap" (peak ``wm``, ``gamma``) or "bretschneider" (modal ``wm``); ``hs`` m, ``wm`` rad/s,
    ``speed`` m/s, ``heading`` rad (the report's φ), ``g`` m/s².  Head to beam seas only (α ≥ 0): SpectrumError in
    following seas at speed, where the encounter spectrum folds."""
    hs, wm = check_sea_parameters(hs=hs, wm=wm)
    if spectrum not in ("jonswap", "bretschneider"):
        raise SpectrumError(f"design sea spectrum must be 'jonswap' or 'bretschneider', got {spectrum!r}")
    alpha = alpha_parameter(speed=speed, heading=heading, wm=wm, g=g)
    if not (math.isfinite(alpha) and alpha >= 0.0):
        raise SpectrumError(f"the fitted sea filter covers head to beam seas (alpha = U wm cos(heading)/g >= 0), got "
                            f"alpha = {alpha:.4g}: the encounter spectrum folds in following seas")
    g_key = 1.0 if spectrum == "bretschneider" else float(gamma)
    return _from_fit(_design_fit(spectrum, g_key, float(alpha), int(n), int(k)), k=k, hs=hs, wm=wm, alpha=alpha,
                     variant=f"fitted-{spectrum}")
