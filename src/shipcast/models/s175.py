"""A linear filter model of a vessel database's heave-pitch group: the report's method on the S-175.

The report (chapter 3) builds its filter model of the DD-963 from constant hydrodynamic
coefficients, force transfer functions that are low-order rational functions of s driven by
the wave elevation, and a rational shaping filter for the sea.  This module applies the same
method to a frequency-domain database (:class:`~shipcast.hydro.database.VesselDatabase`,
here the S-175 of MSS), at zero speed:

* **sea**: the report's 6-state shaping filter (eq 51, :func:`shipcast.sea.shaping.shaping_filter`)
  with ω0 = ωm/δ (at zero speed both report recipes give ω0 = 2^{1/4} ωm), noise intensity
  scaled so that Var(η) = Hs²/16.  ``wm`` is the sea's modal (peak) frequency; for a JONSWAP
  sea ωp.  *Approximation*: the rational spectrum ∝ y⁴/(1 + y⁴)³ is a fixed shape, broader
  than Bretschneider and much broader than JONSWAP γ = 3.3 (its low-frequency tail falls as
  ω⁴ instead of exponentially) — the model puts variance where a JONSWAP sea has almost none.
* **forces**: for each DOF a proper rational H_j(s) = N_j(s)/D_j(s) of order ``force_order``
  (2 or 4), fitted by least squares in the frequency domain (Sanathanan–Koerner iterations,
  unstable poles reflected, then the numerator refitted for the final denominator) to the
  database's complex force RAO F_j(ω, β) at the model's heading, weighted by the model sea
  spectrum over the band where it holds ≥ ``band_level`` of its peak.  F_j = H_j(s) η, so the
  force filters are driven by the sea filter's η (like the report's eq 60).  η is the wave
  elevation at the hull's most up-wave waterline point, d = L/2|cos β| + B/2|sin β| ahead of the
  reference point (:func:`upwave_offset`), not at the reference point: relative to the elevation
  at the CG the force *leads* (the waves reach the bow first, F/ζ_CG has a phase growing like
  +k d), which no causal rational function can follow; relative to the up-wave point it is a
  causal response, F/ζ_up = F/ζ_CG · e^{−ikd}, k = ω²/g.  The model's "eta" output is that
  elevation.  *Approximation*: a low order cannot follow the force RAO's cancellation zeros
  and wave-travel phase exactly; the fit is good only inside the band, and :class:`ForceFit`
  reports its errors.
* **ship**: (M + A(ω*)) ẍ + (B(ω*) + Bv) ẋ + C x = F on [heave, pitch] with A, B taken at
  one frequency ω* (default the sea's modal frequency ωm) and Bv the database's viscous
  damping at its lowest frequency (what the Cummins truth uses).  *Approximation*: A(ω) and
  B(ω) vary over the band (for the S-175 at ωm = 0.56 rad/s the model's heave-pitch natural
  frequencies use A(0.56) rather than A at resonance); this is the model's main error
  against the frequency-domain solution (``tests/test_s175_run.py`` measures it).  Heave and
  pitch are a closed group here because the database's surge–heave–pitch coupling terms are
  zero at zero speed (A15 = B15 = C15 = 0 in the S-175 data); :func:`heave_pitch_model` checks this.

Axes and outputs follow the DD-963 models (``shipcast.models.builders``): the hull frame of
the MuJoCo truth, x forward, y port, z up, so "heave" is positive up and "pitch" positive bow
down (the database's b axes, z down, give heave_b = −heave and pitch_b = −pitch).  The origin is
the database's reference point (the S-175's CG, 2.55 m aft of Lpp/2 at the waterline within
5 cm), not "waterplane amidships".  Outputs "eta", "heave", "pitch", their ".vel" = C A x and
".acc" = C A² x (exact: the noise enters only the sea filter).  Headings: ``heading`` is the
report's φ (0 = head seas), the database's β = π − φ.

Pure math (no MuJoCo).  Zero speed only: the database's encounter-frequency conventions and
the Cummins truth (eq 79) are zero-speed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..sea.shaping import NoiseScaling, SeaVariant, ShapingFilter, shaping_filter
from ..statespace import StateSpace
from ..hydro.database import VesselDatabase

__all__ = ["ForceFit", "fit_force_rao", "heave_pitch_model", "s175_database", "s175_heave_pitch", "model_response",
           "fd_response", "database_heading", "S175ModelError", "HP_DOFS"]

HP_DOFS = {"heave": 2, "pitch": 4}  #: database DOF index of each motion of the group
_SIGN = -1.0  #: b axes (z down, pitch bow up) -> hull frame (z up, pitch bow down), both heave and pitch


class S175ModelError(ValueError):
    """Bad parameters for a database filter model (the message names the parameter and value)."""


def database_heading(heading: float) -> float:
    """The database's β (rad, π = head seas) of the report's φ (rad, 0 = head seas): β = π − φ mod 2π."""
    return float(np.mod(math.pi - heading, 2 * math.pi))


# ---------------------------------------------------------------------------------------------- force fits
@dataclass(frozen=True)
class ForceFit:
    """A rational fit H(s) = N(s)/D(s) (proper, real coefficients) of a force RAO over a band.

    ``num``, ``den``: polynomial coefficients in s' = s/``omega_scale``, highest power first,
    ``den`` monic (so H(s) = polyval(num, s')/polyval(den, s')), N/m or N·m/m.
    ``poles`` (rad/s, all with negative real part), ``band`` (lo, hi) rad/s, ``weighted_error``
    = √(Σ S|H − F|² / Σ S|F|²) on the fit grid (S the weighting spectrum), ``max_rel_error``
    = max |H − F|/|F| over the grid points with S ≥ 10 % of its peak, ``n_iter`` iterations.
    """

    dof: str
    order: int
    num: np.ndarray
    den: np.ndarray
    omega_scale: float
    poles: np.ndarray
    band: tuple[float, float]
    weighted_error: float
    max_rel_error: float
    n_iter: int

    def __call__(self, omega) -> np.ndarray:
        """H(iω) for ``omega`` rad/s (complex, same shape)."""
        s = 1j * np.asarray(omega, dtype=float) / self.omega_scale
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def realisation(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(A (n, n), b (n,), c (n,), d): ż = A z + b η, F = c·z + d η, time in s (controllable form)."""
        n, w = self.order, self.omega_scale
        den = self.den
        num = np.concatenate([np.zeros(n + 1 - self.num.size), self.num])
        d = float(num[0])
        rem = num[1:] - d * den[1:]  # strictly proper remainder, powers s'^{n-1} .. s'^0
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1] = -den[1:][::-1]  # z_n' = -d0 z1 - ... - d_{n-1} z_n + η
        b = np.zeros(n)
        b[-1] = 1.0
        c = rem[::-1].copy()
        return w * A, w * b, c, d


def _sections_to_den(p: np.ndarray) -> np.ndarray:
    """Monic denominator ∏ (s'² + e^{p_2k} s' + e^{p_2k+1}): every section stable by construction."""
    d = np.array([1.0])
    for k in range(p.size // 2):
        a, b = np.exp(np.clip(p[2 * k: 2 * k + 2], -30.0, 30.0))
        d = np.polymul(d, [1.0, a, b])
    return d


def _den_to_sections(den: np.ndarray) -> np.ndarray:
    """Section parameters of a stable monic ``den`` of even degree (real roots paired by size)."""
    r = np.roots(den)
    cpx = sorted([z for z in r if z.imag > 1e-12], key=lambda z: abs(z))
    real = sorted([z.real for z in r if abs(z.imag) <= 1e-12])
    secs = [(-2 * z.real, abs(z) ** 2) for z in cpx]
    secs += [(-(real[i] + real[i + 1]), real[i] * real[i + 1]) for i in range(0, len(real) - 1, 2)]
    return np.log(np.maximum(np.array(secs, dtype=float).ravel(), 1e-12))


def fit_force_rao(omega: np.ndarray, F: np.ndarray, weight: np.ndarray, *, order: int, omega_scale: float,
                  dof: str = "", sk_iter: int = 40, min_pole: float | None = None,
                  max_pole: float | None = None) -> ForceFit:
    """Weighted least-squares rational fit of the complex ``F`` (n,) at ``omega`` (n,) rad/s.

    Minimises Σ w_k |H(iω_k) − F_k|² over H = N/D with D monic of even degree ``order`` written
    as a product of second-order sections s'² + a s' + b with a ∈ [0.05, 50], b ∈ [0.01, 100]
    (so every fit is stable and no pole is slower than 0.025 ``omega_scale``), N of degree ``order`` (proper), s' = s/``omega_scale``.  Variable projection: for a
    given D the numerator is the linear least-squares solution, and Levenberg–Marquardt runs on
    the section parameters alone (trust-region reflective, bounded), from a Sanathanan–Koerner linearised solution (unstable roots
    reflected) and from a fixed grid of starts (sections at 0.5, 1, 2 × ``omega_scale`` with damping
    0.3 and 0.8); the best local minimum is kept.  Deterministic.

    ``min_pole`` (rad/s): instead, each section is parametrised by its natural frequency ωn ∈
    [``min_pole``/0.382, ``max_pole``] and damping ratio ζ ∈ [0.1, 1.5], so every pole (a real
    root ≥ 0.382 ωn) is at least ``min_pole`` from the origin and no complex pair is lightly damped
    or faster than ``max_pole``: no slow or sharp pole with a large residue outside the band.
    """
    from scipy.optimize import least_squares

    if order not in (2, 4, 6):
        raise S175ModelError(f"force_order must be 2, 4 or 6, got {order!r}")
    omega = np.asarray(omega, dtype=float)
    F = np.asarray(F, dtype=complex)
    w = np.sqrt(np.maximum(np.asarray(weight, dtype=float), 0.0))
    scale = float(np.max(np.abs(F)))
    if not scale > 0:
        raise S175ModelError(f"force RAO of {dof or 'this DOF'} is zero over the band: nothing to fit")
    Fn = F / scale
    s = 1j * omega / omega_scale
    n = order
    V = np.vander(s, n + 1)  # columns s^n .. s^0
    br = np.concatenate([(Fn * w).real, (Fn * w).imag])

    def numerator(den):
        Vn = V / np.polyval(den, s)[:, None] * w[:, None]
        Ar = np.vstack([Vn.real, Vn.imag])
        num, *_ = np.linalg.lstsq(Ar, br, rcond=None)
        return num, Ar @ num - br

    # Sanathanan–Koerner seed
    den = np.zeros(n + 1)
    den[0] = 1.0
    for _ in range(sk_iter):
        sw = w / np.abs(np.polyval(den, s))
        Amat = np.hstack([V, -Fn[:, None] * V[:, 1:]]) * sw[:, None]
        rhs = Fn * s**n * sw
        sol, *_ = np.linalg.lstsq(np.vstack([Amat.real, Amat.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None)
        r = np.roots(np.concatenate([[1.0], sol[n + 1:]]))
        r = np.where(r.real > -1e-6, -np.abs(r.real) - 1e-6 + 1j * r.imag, r)
        den = np.real(np.poly(r))
    starts = [_den_to_sections(den)]
    for wn in (0.5, 1.0, 2.0):
        for z in (0.3, 0.8):
            starts.append(np.log(np.tile([2 * z * wn, wn**2], n // 2) * np.repeat(np.linspace(1.0, 1.5, n // 2), 2)))
    # bounds: a = 2ζωn ∈ [0.05, 50], b = ωn² ∈ [0.01, 100] (s' units): no pole slower than 0.025 ωs
    lo = np.log(np.tile([0.05, 0.01], n // 2))
    hi = np.log(np.tile([50.0, 100.0], n // 2))
    to_p = lambda p: p  # noqa: E731
    if min_pole is not None:  # q = (log ζ, log ωn) per section: p = (log 2ζωn, log ωn²)
        def to_p(q):
            p = np.empty_like(q)
            p[0::2] = math.log(2.0) + q[0::2] + q[1::2]
            p[1::2] = 2.0 * q[1::2]
            return p
        wn_lo = min_pole / 0.382 / omega_scale
        wn_hi = max(10.0 if max_pole is None else max_pole / omega_scale, 2 * wn_lo)
        lo = np.log(np.tile([0.1, wn_lo], n // 2))
        hi = np.log(np.tile([1.5, wn_hi], n // 2))
        starts = [np.stack([p[0::2] - math.log(2.0) - 0.5 * p[1::2], 0.5 * p[1::2]], axis=1).ravel() for p in starts]
    best = None
    nfev = 0
    for p0 in starts:
        p0 = np.clip(p0, lo + 1e-9, hi - 1e-9)
        r = least_squares(lambda p: numerator(_sections_to_den(to_p(p)))[1], p0, bounds=(lo, hi), max_nfev=200 * n)
        nfev += r.nfev
        if best is None or r.cost < best.cost:
            best = r
    den = _sections_to_den(to_p(best.x))
    num, _ = numerator(den)
    num = num * scale
    H = np.polyval(num, s) / np.polyval(den, s)
    wt = w**2
    werr = float(np.sqrt(np.sum(wt * np.abs(H - F) ** 2) / np.sum(wt * np.abs(F) ** 2)))
    strong = wt >= 0.1 * wt.max()
    mrel = float(np.max(np.abs(H[strong] - F[strong]) / np.abs(F[strong])))
    poles = np.roots(den) * omega_scale
    return ForceFit(dof=dof, order=n, num=num, den=den, omega_scale=float(omega_scale), poles=poles,
                    band=(float(omega[0]), float(omega[-1])), weighted_error=werr, max_rel_error=mrel, n_iter=nfev)


# ---------------------------------------------------------------------------------------------- the model
def sea_spectrum(spectrum: str, *, hs: float, wm: float, gamma: float = 3.3):
    """S(ω) (one-sided, m²·s/rad) of a "jonswap" (peak ``wm``, ``gamma``) or "bretschneider" sea."""
    from functools import partial

    from ..sea.spectra import bretschneider, jonswap

    if spectrum == "jonswap":
        return partial(jonswap, hs=hs, wp=wm, gamma=gamma)
    if spectrum == "bretschneider":
        return partial(bretschneider, hs=hs, wm=wm)
    raise S175ModelError(f"spectrum must be 'jonswap' or 'bretschneider' for this model, got {spectrum!r}")


def _band(S, db: VesselDatabase, level: float, n: int) -> np.ndarray:
    """Fit grid: ``n`` frequencies where the sea spectrum ``S`` ≥ ``level`` × its peak, inside the data."""
    wgrid = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Sg = S(wgrid)
    keep = wgrid[Sg >= level * Sg.max()]
    return np.linspace(keep[0], keep[-1], n)


def upwave_offset(db: VesselDatabase, beta: float) -> float:
    """d = L/2 |cos β| + B/2 |sin β| (m): how far the hull's most up-wave waterline point lies ahead of
    the reference point along the direction the waves come from (Lpp, B of ``db.main``)."""
    L, B = float(db.main.get("Lpp", 0.0)), float(db.main.get("B", 0.0))
    return 0.5 * L * abs(math.cos(beta)) + 0.5 * B * abs(math.sin(beta))


def s175_database() -> VesselDatabase:
    """The S-175 database of MSS (``models/s175/s175.mat``), about its CG."""
    from ..paths import model_file
    from ..hydro import load_mss_mat

    return load_mss_mat(model_file("s175", "s175.mat"))


#: the directional model's default number of directions in a short-crested sea (``docs``: the convergence
#: table of :func:`spreading_quadrature` against a fine directional integral, tests/test_s175_run.py)
DEFAULT_DIRECTIONS = 3
MAX_DIRECTIONS = 15
DIRECTION_RULES = ("gauss", "bins")


def spreading_density(theta, s: float) -> np.ndarray:
    """D(θ) = cos^{2s}(θ/2) / ∫ on (−π, π] (θ rad from the mean heading): the truth's cos-2s spreading
    (:func:`shipcast.sea.realisation.cos2s_headings` draws each component's heading from it)."""
    th = np.linspace(-math.pi, math.pi, 4097)
    pdf = np.cos(th / 2.0) ** (2.0 * s)
    norm = float(np.sum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(th)))
    return np.cos(np.asarray(theta, float) / 2.0) ** (2.0 * s) / norm


def spreading_quadrature(n: int, s: float | None, rule: str = "gauss") -> tuple[np.ndarray, np.ndarray]:
    """(θ_i (n,), w_i (n,)): directions (rad from the mean heading) and weights (Σ w = 1) of the cos-2s sea.

    ``rule`` "gauss": the n-point Gauss rule of the weight D(θ) on (−π, π] (Golub–Welsch on the
    same 4097-point grid the truth's inverse-CDF sampling uses; nodes symmetrised, D being even):
    exact for polynomials in θ of degree 2n − 1 against D.  "bins": n equal bins of (−π, π],
    θ_i the bin centre, w_i = ∫_bin D.  n = 1 is θ = 0, w = 1 (the long-crested model) for
    either rule and any ``s`` (also None).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_DIRECTIONS:
        raise S175ModelError(f"directions must be an integer 1 .. {MAX_DIRECTIONS}, got {n!r}")
    if rule not in DIRECTION_RULES:
        raise S175ModelError(f"direction_rule must be one of {', '.join(DIRECTION_RULES)}, got {rule!r}")
    if n == 1:
        return np.zeros(1), np.ones(1)
    if s is None or not (math.isfinite(s) and s > 0):
        raise S175ModelError(f"directions = {n} needs a short-crested sea (cos-2s exponent s > 0), got s = {s!r}")
    th = np.linspace(-math.pi, math.pi, 4097)
    pdf = np.cos(th / 2.0) ** (2.0 * s)
    if rule == "bins":
        edges = np.linspace(-math.pi, math.pi, n + 1)
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(th))])
        cdf /= cdf[-1]
        c = np.interp(edges, th, cdf)
        return 0.5 * (edges[1:] + edges[:-1]), np.diff(c)
    wq = np.full(th.size, th[1] - th[0])
    wq[[0, -1]] *= 0.5
    wq *= pdf
    wq /= wq.sum()
    Q = np.zeros((n + 1, th.size))
    Q[0] = np.sqrt(wq)
    alpha, beta = np.zeros(n), np.zeros(n)
    for k in range(n):  # Lanczos (Stieltjes) on diag(θ) from √w, fully reorthogonalised
        v = th * Q[k]
        alpha[k] = Q[k] @ v
        v -= alpha[k] * Q[k] + (beta[k - 1] * Q[k - 1] if k else 0.0)
        v -= Q[: k + 1].T @ (Q[: k + 1] @ v)
        beta[k] = np.linalg.norm(v)
        Q[k + 1] = v / beta[k]
    x, V = np.linalg.eigh(np.diag(alpha) + np.diag(beta[:-1], 1) + np.diag(beta[:-1], -1))
    w = V[0] ** 2
    x = 0.5 * (x - x[::-1])  # D is even: exact symmetry
    w = 0.5 * (w + w[::-1])
    return x, w / w.sum()


#: a force fit whose ratio (:func:`_sea_variance_ratio`) is outside [1/REFIT_RATIO, REFIT_RATIO] is refit
REFIT_RATIO = 1.5
#: ... and so is a fit with a pole slower than SLOW_POLE × ωm (a near-integrator: in the discrete filter an
#: eigenvalue ~1 that makes the Riccati equation ill-conditioned); the shipped long-crested fits' slowest is 0.04 ωm
SLOW_POLE = 0.02


def _sea_variance_ratio(fit: ForceFit, db: VesselDatabase, beta: float, j: int, filt: ShapingFilter) -> float:
    """Var(H η) / ∫ Sr |F_db|² dω: the force variance the model's own sea (the shaping filter ``filt``, whose
    rational spectrum Sr is much broader than JONSWAP) makes through the fit H — exact, over all
    frequencies (Lyapunov of the sea filter in series with the fit) — against what the database force
    (per unit elevation at the reference point, ``|F|`` is the same at the up-wave point) makes with that
    sea over the database's frequencies.  A fit weighted only inside the JONSWAP band may have a large
    gain outside it (a slow or lightly damped pole with a large residue): the ratio finds that."""
    Af, bf, cf, df = fit.realisation()
    n = Af.shape[0]
    A = np.zeros((6 + n, 6 + n))
    A[:6, :6] = filt.A
    A[6:, 6:] = Af
    A[6:, 0] = bf
    G = np.zeros((6 + n, 1))
    G[:6, 0] = filt.b[:, 0]
    c = np.concatenate([[df], np.zeros(5), cf])
    X = sla.solve_continuous_lyapunov(A, -G @ G.T * filt.intensity)
    w_db = np.linspace(db.freqs[0], db.freqs[-1], 3000)
    F = db.rao("force", omega=w_db, heading=beta, speed=0.0)[:, list(HP_DOFS.values())[j]]
    return float(c @ X @ c / np.trapezoid(filt.spectrum(w_db) * np.abs(F) ** 2, w_db))


def heave_pitch_model(db: VesselDatabase, *, heading: float, hs: float, wm: float, speed: float = 0.0,
                      spectrum: str = "jonswap", gamma: float = 3.3, omega_star: float | None = None,
                      force_order: int = 6, band_level: float = 0.01, n_fit: int = 300, sea_variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
                      noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE, directions: int = 1,
                      spreading_s: float | None = None, direction_rule: str = "gauss") -> StateSpace:
    """The heave-pitch filter model of ``db`` (module docstring): N_d × (6 sea + 2·``force_order`` force) + 4 ship states.

    Parameters
    ----------
    heading : report's φ, rad (0 = head seas).   hs : significant wave height, m.
    wm : modal (peak) frequency of the sea, rad/s.   speed : m/s, 0 only.
    spectrum, gamma : the sea whose band weights the force fits ("jonswap" with ``gamma`` or
        "bretschneider"); the model's own sea is always the report's rational shaping filter.
    omega_star : frequency (rad/s) of the constant A, B (default ``wm``).
    force_order : order of each force fit (2, 4 or 6).
    band_level : the fit band is where ``spectrum`` ≥ this fraction of its peak; the fit is
        weighted by the spectrum (the force-spectrum error is what is minimised).
    n_fit : number of fit frequencies in the band (the database RAO interpolated linearly).
    directions, spreading_s, direction_rule : the short-crested model.  The sea is N_d =
        ``directions`` independent long-crested seas from the directions φ + θ_i of
        :func:`spreading_quadrature` (cos-2s exponent ``spreading_s``, the truth's definition),
        each its own copy of the shaping filter with Var η_i = w_i Hs²/16 (its own white noise,
        intensity w_i × the long-crested one) and its own force fits at β_i = π − φ − θ_i,
        referenced to its own up-wave point d_i = :func:`upwave_offset` (db, β_i); all forces add
        on the one heave-pitch ship.  N_d = 1 is the long-crested model, whatever ``spreading_s``.
        States: all sea blocks, then all force blocks, then the ship; with N_d > 1 the names
        carry the direction, ``sea.d{i}.eta``, ``force.d{i}.heave1``, …  The "eta" output is
        Σ_i η_i, each direction's elevation at its own up-wave point (Var = Hs²/16); with N_d > 1
        it is not the elevation at one point (the truth's "eta" is at the mean heading's point).
    """
    if speed != 0.0:
        raise S175ModelError(f"speed must be 0 m/s for the {db.name} heave-pitch filter model (zero-speed "
                             f"database model and Cummins truth), got {speed!r} m/s")
    for name, v in (("hs", hs), ("wm", wm), ("heading", heading)):
        if not math.isfinite(v):
            raise S175ModelError(f"{name} must be finite, got {v!r}")
    if not 0 < band_level < 1:
        raise S175ModelError(f"band_level must be in (0, 1), got {band_level!r}")
    thetas, weights = spreading_quadrature(directions, spreading_s, direction_rule)
    nd = thetas.size
    wstar = float(wm if omega_star is None else omega_star)
    if not db.freqs[0] <= wstar <= db.freqs[-1]:
        raise S175ModelError(f"omega_star {wstar!r} rad/s is outside the database frequencies "
                             f"[{db.freqs[0]:g}, {db.freqs[-1]:g}] rad/s")
    db.require("added_mass", "damping", "restoring", "force_rao")
    idx = list(HP_DOFS.values())
    mats = db.matrices(omega=[wstar], speed=0.0)
    Bv = db.matrices(omega=[db.freqs[0]], speed=0.0)["Bv"][0]
    for X, nm in ((db.mrb, "MRB"), (mats["A"][0], "A"), (mats["B"][0], "B"), (mats["C"], "C"), (Bv, "Bv")):
        off = X[np.ix_(idx, [0, 1, 3, 5])]
        if np.abs(off).max() > 1e-9 * np.abs(X[np.ix_(idx, idx)]).max():
            raise S175ModelError(f"{db.name}: heave-pitch is not a closed group at zero speed ({nm} couples it to "
                                 "surge/sway/roll/yaw); this model would drop that coupling")
    sub = np.ix_(idx, idx)
    Mt = db.mrb[sub] + mats["A"][0][sub]
    Bt = mats["B"][0][sub] + Bv[sub]
    Ct = mats["C"][sub]  # the sign flip of both DOFs leaves the 2x2 matrices unchanged
    filt = shaping_filter(hs=hs, wm=wm, speed=0.0, heading=heading, g=db.g, variant=sea_variant,
                          scaling=noise_scaling)
    S = sea_spectrum(spectrum, hs=hs, wm=wm, gamma=gamma)
    wfit = _band(S, db, band_level, n_fit)
    Sfit = S(wfit)
    betas, d_ups, fits_by_dir, refits = [], [], [], []
    wg = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Smax, Srmax = float(S(wg).max()), float(filt.spectrum(wg).max())
    for i_dir, th in enumerate(thetas):
        beta = database_heading(heading + float(th))
        d_up = upwave_offset(db, beta)
        # forces per unit elevation at the most up-wave point (the wave there leads the reference point's by k d)
        Fdb = _SIGN * db.rao("force", omega=wfit, heading=beta, speed=0.0)[:, idx] * np.exp(-1j * wfit**2 / db.g * d_up)[:, None]
        fits = []
        for j, d in enumerate(HP_DOFS):
            f = fit_force_rao(wfit, Fdb[:, j], Sfit, order=force_order, omega_scale=wm, dof=d)
            ratio = _sea_variance_ratio(f, db, beta, j, filt)
            if not 1 / REFIT_RATIO <= ratio <= REFIT_RATIO or np.abs(f.poles).min() < SLOW_POLE * wm:
                # out-of-band gain or a near-integrator (the discrete Riccati equation is ill-conditioned): refit weighted by the fit sea + the model's own sea (module docstring)
                wide = _band(lambda w: S(w) / Smax + filt.spectrum(w) / Srmax, db, band_level, n_fit)
                Fw = _SIGN * db.rao("force", omega=wide, heading=beta, speed=0.0)[:, idx[j]] * np.exp(-1j * wide**2 / db.g * d_up)
                f2 = fit_force_rao(wide, Fw, S(wide) / Smax + filt.spectrum(wide) / Srmax, order=force_order,
                                   omega_scale=wm, dof=d, min_pole=0.5 * float(wide[0]), max_pole=2.0 * float(wide[-1]))
                ratio2 = _sea_variance_ratio(f2, db, beta, j, filt)
                if not 1 / REFIT_RATIO <= ratio2 <= REFIT_RATIO:
                    raise S175ModelError(
                        f"{db.name}: the {d} force fit at database heading {math.degrees(beta):.1f} deg (direction "
                        f"{i_dir} of {nd}) has a gain outside its band: the model's own sea makes {ratio:.3g}x the "
                        f"database's force variance through it, {ratio2:.3g}x after the wide-band refit (limit "
                        f"{REFIT_RATIO:g}x); this direction cannot be modelled at force_order {force_order}"
                        + (f" (try directions = {DEFAULT_DIRECTIONS})" if nd != DEFAULT_DIRECTIONS else ""))
                refits.append((i_dir, d, ratio, ratio2))
                f = f2
            fits.append(f)
        fits_by_dir.append(fits)
        betas.append(beta)
        d_ups.append(d_up)
    tag = (lambda i: "") if nd == 1 else (lambda i: f"d{i}.")
    names: list[str] = []
    blocks: dict[str, slice] = {}
    for i in range(nd):
        start = len(names)
        names += [f"sea.{tag(i)}{n}" for n in ("eta", "eta_dot", "x3", "x4", "x5", "x6")]
        if nd > 1:
            blocks[f"sea.d{i}"] = slice(start, len(names))
    blocks["sea"] = slice(0, 6 * nd)
    for i, fits in enumerate(fits_by_dir):
        for f in fits:
            start = len(names)
            names += [f"force.{tag(i)}{f.dof}{k + 1}" for k in range(f.order)]
            blocks[f"force.{tag(i)}{f.dof}"] = slice(start, len(names))
    blocks["force"] = slice(6 * nd, len(names))
    s0 = len(names)
    names += ["heave", "heave.vel", "pitch", "pitch.vel"]
    blocks["ship"] = blocks["ship.heave-pitch"] = slice(s0, s0 + 4)
    n = len(names)
    A = np.zeros((n, n))
    G = np.zeros((n, nd))
    eta = np.zeros(n)
    Frows = np.zeros((2, n))
    for i, fits in enumerate(fits_by_dir):
        e0 = 6 * i
        A[e0:e0 + 6, e0:e0 + 6] = filt.A
        G[e0:e0 + 6, i] = filt.b[:, 0]
        eta[e0] = 1.0
        for j, f in enumerate(fits):
            Af, bf, cf, df = f.realisation()
            sl = blocks[f"force.{tag(i)}{f.dof}"]
            A[sl, sl] = Af
            A[sl, e0] += bf  # driven by η_i
            Frows[j, sl] = cf
            Frows[j, e0] += df
    Minv = np.linalg.inv(Mt)
    pos, vel = [s0, s0 + 2], [s0 + 1, s0 + 3]
    A[s0, s0 + 1] = 1.0
    A[s0 + 2, s0 + 3] = 1.0
    for r, row in enumerate(vel):
        A[row, pos] -= Minv[r] @ Ct
        A[row, vel] -= Minv[r] @ Bt
        A[row, :] += Minv[r] @ Frows
    ev = np.linalg.eigvals(A)
    if not np.all(ev.real < 0):
        raise S175ModelError(f"{db.name} heave-pitch model is not stable (max Re λ = {ev.real.max():.3g} 1/s)")
    C_rows = [eta]
    onames, units = ["eta"], ["m"]
    for nm, i in (("heave", s0), ("pitch", s0 + 2)):
        e = np.zeros(n)
        e[i] = 1.0
        C_rows.append(e); onames.append(nm); units.append("m" if nm == "heave" else "rad")
    base = C_rows[1:]
    for nm, r in zip(("heave", "pitch"), base):
        C_rows.append(r @ A); onames.append(f"{nm}.vel"); units.append(units[onames.index(nm)] + "/s")
    for nm, r in zip(("heave", "pitch"), base):
        C_rows.append(r @ A @ A); onames.append(f"{nm}.acc"); units.append(units[onames.index(nm)] + "/s^2")
    fits = [f for fs in fits_by_dir for f in fs]
    meta = dict(vessel=db.name, g=float(db.g), speed=0.0, heading=float(heading), heading_db=betas[0] if nd == 1 else database_heading(heading),
                hs=float(hs), wm=float(wm),
                omega_star=wstar, eta_point_upwave_m=d_ups[0] if nd == 1 else upwave_offset(db, database_heading(heading)),
                fit_spectrum=spectrum, sea_variant=filt.variant, noise_scaling=filt.scaling, omega0=filt.omega0,
                alpha=filt.alpha, force_order=force_order, fit_band=fits[0].band,
                force_fit_weighted_error={f.dof: f.weighted_error for f in fits_by_dir[0]},
                force_fit_max_rel_error={f.dof: f.max_rel_error for f in fits_by_dir[0]},
                directions=nd, force_refits=tuple(refits))
    if nd > 1:
        meta.update(spreading_s=float(spreading_s), direction_rule=direction_rule,
                    direction_offsets_rad=tuple(float(t) for t in thetas),
                    direction_weights=tuple(float(w) for w in weights),
                    direction_heading_db=tuple(float(b) for b in betas),
                    direction_eta_point_upwave_m=tuple(float(d) for d in d_ups),
                    force_fit_weighted_error_max={d: max(fs[j].weighted_error for fs in fits_by_dir)
                                                  for j, d in enumerate(HP_DOFS)})
    model = StateSpace(A=A, G=G, W=np.diag(filt.intensity * weights) if nd > 1 else np.array([[filt.intensity]]),
                       C=np.array(C_rows), state_names=names,
                       output_names=onames, output_units=units, group="heave-pitch", blocks=blocks, meta=meta)
    object.__setattr__(model, "_force_fits", tuple(fits))  # for tests and reports (not part of the model's data)
    return model


def force_fits(model: StateSpace) -> tuple[ForceFit, ...]:
    """The :class:`ForceFit` of each DOF of a model built by :func:`heave_pitch_model`."""
    try:
        return model._force_fits  # type: ignore[attr-defined]
    except AttributeError:
        raise S175ModelError("this model was not built by shipcast.models.s175.heave_pitch_model") from None


__all__.append("force_fits")


def s175_heave_pitch(*, speed: float = 0.0, heading: float, hs: float, wm: float, **kw) -> StateSpace:
    """:func:`heave_pitch_model` of the S-175 (``s175_database``); same keywords."""
    return heave_pitch_model(_cached_s175(), speed=speed, heading=heading, hs=hs, wm=wm, **kw)


_DB: list[VesselDatabase] = []


def _cached_s175() -> VesselDatabase:
    if not _DB:
        _DB.append(s175_database())
    return _DB[0]


# ---------------------------------------------------------------------------------------------- checks
def model_response(model: StateSpace, omega, outputs=("heave", "pitch"), *, direction: int = 0) -> np.ndarray:
    """The model's motion per unit wave amplitude at the reference point, (n, k) complex.

    (C (iωI − A)⁻¹ g) / (c_η (iωI − A)⁻¹ g), g the noise input of direction ``direction`` (the only
    one of a long-crested model) and c_η that direction's sea-filter elevation: the sea filter's
    transfer is divided out, leaving the force fits and the constant-coefficient ship per unit η_i
    (the elevation at direction i's up-wave point), then referred to the reference point's
    elevation by e^{ik d_i} — comparable with an RAO at that direction's heading.
    """
    omega = np.asarray(omega, dtype=float)
    rows = np.array([model.C[model.output_index(o)] for o in outputs])
    nd = model.G.shape[1]
    if not 0 <= direction < nd:
        raise S175ModelError(f"direction must be 0 .. {nd - 1} for this model, got {direction!r}")
    if nd == 1:
        ceta = model.C[model.output_index("eta")]
        d = float(model.meta.get("eta_point_upwave_m", 0.0))
    else:
        ceta = np.zeros(model.n_states)
        ceta[model.blocks[f"sea.d{direction}"].start] = 1.0
        d = float(model.meta["direction_eta_point_upwave_m"][direction])
    n = model.n_states
    out = np.empty((omega.size, len(outputs)), dtype=complex)
    g = model.G[:, direction]
    for k, w in enumerate(omega):
        x = sla.solve(1j * w * np.eye(n) - model.A, g)
        out[k] = rows @ x / (ceta @ x)
    g = float(model.meta.get("g", 9.81))
    return out * np.exp(1j * omega**2 / g * d)[:, None]  # per unit elevation at the reference point


def fd_response(db: VesselDatabase, omega, *, heading: float) -> np.ndarray:
    """The database's frequency-domain heave and pitch (n, 2), hull-frame signs, per unit wave amplitude:
    ``frequency_domain.solve_rao`` with the Bv the Cummins truth uses (the database's at its lowest frequency)."""
    from ..hydro.frequency_domain import solve_rao

    Bv = db.matrices(omega=[db.freqs[0]], speed=0.0)["Bv"][0]
    X = solve_rao(db, omega=omega, heading=database_heading(heading), speed=0.0, Bv=Bv)
    return _SIGN * X[:, list(HP_DOFS.values())]


# ---------------------------------------------------------------------------------------------- spectra
def model_spectra(model: StateSpace, omega, outputs=("heave", "pitch")) -> np.ndarray:
    """The model's one-sided cross-spectral density matrix of ``outputs``, (n, k, k) complex.

    S(ω) = H(iω) W H(iω)ᴴ / π, H = C (iωI − A)⁻¹ G: ∫₀^∞ Re S dω is the stationary (Lyapunov)
    covariance.  Works for any number of noise inputs (the directional model has one per direction).
    """
    omega = np.asarray(omega, dtype=float)
    rows = np.array([model.C[model.output_index(o)] for o in outputs])
    n = model.n_states
    out = np.empty((omega.size, len(outputs), len(outputs)), dtype=complex)
    for k, w in enumerate(omega):
        H = rows @ sla.solve(1j * w * np.eye(n) - model.A, model.G)
        out[k] = H @ model.W @ H.conj().T / math.pi
    return out


def fd_directional_spectra(db: VesselDatabase, omega, *, heading: float, spectrum, spreading_s: float | None,
                           thetas=None, weights=None, n_fine: int = 721) -> np.ndarray:
    """The frequency-domain heave-pitch cross-spectral density (n, 2, 2) of a short-crested sea.

    S_xy(ω) = S(ω) Σ_j w_j X(ω, φ + θ_j) X(ω, φ + θ_j)ᴴ with X = :func:`fd_response` (exact A(ω), B(ω),
    database forces), ``spectrum`` S(ω) one-sided.  Directions: ``thetas``/``weights`` if given (a
    quadrature of D, e.g. :func:`spreading_quadrature`), else the fine rule — the trapezoid rule on
    ``n_fine`` equally spaced θ over [−π, π] with weights D(θ) Δθ renormalised to Σ = 1 (``spreading_s``
    None: long-crested, θ = 0 only).
    """
    omega = np.asarray(omega, dtype=float)
    if thetas is None:
        if spreading_s is None or spreading_s <= 0:
            thetas, weights = np.zeros(1), np.ones(1)
        else:
            thetas = np.linspace(-math.pi, math.pi, n_fine)
            weights = np.cos(thetas / 2.0) ** (2.0 * spreading_s)
            weights[[0, -1]] *= 0.5
            weights = weights / weights.sum()
    Sw = np.asarray(spectrum(omega), dtype=float)
    out = np.zeros((omega.size, 2, 2), dtype=complex)
    for th, wt in zip(np.asarray(thetas, float), np.asarray(weights, float)):
        if wt == 0.0:
            continue
        X = fd_response(db, omega, heading=heading + float(th))
        out += wt * Sw[:, None, None] * X[:, :, None] * X[:, None, :].conj()
    return out


def spectral_summary(S: np.ndarray, omega) -> dict:
    """σ_heave, σ_pitch, ρ (zero-lag correlation) and the coherent fraction of heave,
    κ = ∫ |S_hp|²/S_pp dω / ∫ S_hh dω (the share of heave variance that a linear, non-causal filter of
    the whole pitch record can explain; 1 for a one-direction model), from (n, 2, 2) one-sided spectra."""
    w = np.asarray(omega, dtype=float)
    hh, pp, hp = S[:, 0, 0].real, S[:, 1, 1].real, S[:, 0, 1]
    vh, vp, c = np.trapezoid(hh, w), np.trapezoid(pp, w), np.trapezoid(hp.real, w)
    kappa = np.trapezoid(np.abs(hp) ** 2 / np.maximum(pp, 1e-300), w) / vh
    return {"sigma_heave": math.sqrt(vh), "sigma_pitch": math.sqrt(vp), "rho": c / math.sqrt(vh * vp),
            "coherent_fraction_heave": float(kappa)}


__all__ += ["spreading_quadrature", "spreading_density", "model_spectra", "fd_directional_spectra",
            "spectral_summary", "DEFAULT_DIRECTIONS"]
