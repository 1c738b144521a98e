"""The report's reduced-order filter model of any frequency-domain vessel database.

The report (chapter 3) builds its filter model of the DD-963 from constant hydrodynamic coefficients,
force transfer functions that are low-order rational functions of s driven by the wave elevation, and
a rational shaping filter for the sea.  This module applies the same method to any
:class:`~shipcast.hydro.database.VesselDatabase`, for the groups heave-pitch, sway-roll-yaw and
five-dof, at zero and forward speed:

* **sea**: a 6-state shaping filter in encounter frequency, Var(η) = Hs²/16; ``wm`` is the sea's modal (peak)
  frequency.  ``sea_model="fitted"`` (the default): s³/D(s) fitted to the design sea's own encounter density, JONSWAP
  (``gamma``) or Bretschneider (:func:`shipcast.sea.rational_spectrum.design_sea_filter`); ``"report"``: the
  report's filter (eq 51, :func:`shipcast.sea.shaping.shaping_filter`), whose one shape y⁴/(1 + y⁴)³ is broader
  than Bretschneider and much broader than JONSWAP, so that the model's sea has energy below the band where the
  real one has none (the filter's σ of pitch in beam seas, which the sea drives barely there, came
  out wide: docs/validation_vessel.md).  In following seas at speed, where no rational density represents the
  folded encounter spectrum, the fitted model falls back to the report's filter, with a note.
* **forces**: for each DOF and direction of the sea a proper rational H(s) of order ``force_order`` (or
  higher, up to ``max_force_order``, while the in-band error exceeds ``fit_target``: :func:`_choose_order`)
  fitted to the database's complex force RAO (:func:`shipcast.models.rational_fit.fit_force_rao`), weighted
  by the sea spectrum over the band where it holds ≥ ``band_level`` of its peak.  The fit grid is
  uniform in wave frequency ω, and H is evaluated at the encounter frequency ω_e = ω − ω²U cos β/g (so
  the weights S(ω) Δω are the encounter spectrum's S_e dω_e).  η is the elevation at the hull's most
  up-wave waterline point (:func:`upwave_offset`), which makes the force a causal response of η.  A fit
  whose gain outside the band makes the model's own sea give more than 1.5× (or less than 1/1.5×) the
  database's force variance is refitted over the wider band of that sea (``refit`` in the report); only when
  neither can be made at any order, the force is fitted on the force spectra of both seas over all the
  database's frequencies (:mod:`shipcast.models.database.force_spectrum_fit`, "force-spectrum" in the report),
  held to the same variance limit and ``max_fit_error``; when that fails too, the refit once more with its
  poles' natural frequencies inside its band (:func:`_fit_dof_refit_in_band`, "refit-in-band"), same checks; a
  DOF whose force over the band is below ``EXCITATION_FLOOR`` of its largest over all headings is not
  excited there (no states, order 0: pitch in beam seas, the lateral group's DOFs in head seas of a
  symmetric hull).  With ``pitch_refit`` (off by default) and heave and pitch in the model, pitch's force is then
  refitted by its effect on the motion (:mod:`shipcast.models.database.motion_fit`, "compensated" in the report):
  to the target that makes the model's pitch the database's whatever the other fits' errors, kept where it is
  better in both seas than pitch's own fit.  Every fit is first held to ``FIRST_FIT_ERROR`` (20 %) and only a
  force none of whose fits meets it to ``max_fit_error`` (default ``MAX_FIT_ERROR``, 30 %).  When no DOF of the group is excited, or no
  fit's weighted error is within ``max_fit_error``, :class:`~shipcast.models.fit_report.FitError` names the DOF,
  heading and band.
* **ship**: M ẍ + Bt ẋ + C x = F on the model's DOFs in report axes.  ``hydro="constant"``: M = MRB +
  A(ω*), Bt = B(ω*) + Bv with ω* the encounter frequency of ``omega_star`` (default ωm); the
  report's choice.  ``hydro="radiation"`` (zero speed): M = MRB + A∞ and the fitted radiation memory of
  the database (:func:`shipcast.hydro.radiation.build_radiation_model`, the Cummins truth's) as extra
  states, so A(ω), B(ω) are the database's up to the retardation fit errors.  Bv is the database's
  viscous damping at its lowest frequency (what the Cummins truth uses).  A DOF without restoring (sway,
  yaw, surge: its row of C is zero) has no second integrator: its equation of motion is integrated
  once, M_f· ẋ + Bt_f· x = ∫F_f (the report's sway-roll-yaw form, eqs 61–72), with ∫F_f = H_f(s)/s η
  from a force fit with H_f(0) = 0; the model is then exact in the frequency domain and stable.  DOFs
  the database couples to the group (MRB, A, B, Bv or C above ``COUPLING_REL``, e.g. surge of a
  Capytaine hull whose reference point is at the waterline) join the model, with a note.

* **fit error** (model uncertainty): each force fit of a DOF with restoring misses the database by its in-band
  error e (:func:`band_error`); the model carries it as an independent force on that DOF, the velocity of a
  second-order section ṙ (r̈ + 2ζω_p ṙ + ω_p² r = w) at the peak ω_p of the DOF's modelled force spectrum,
  ζ from that spectrum's half-power width, of variance e² × the modelled force variance
  (:func:`fit_error_sections`; ``fit_error_scale`` × e, 0 for none; a compensated pitch fit's e is its error
  against its target and its section is sized on pitch's own force fit).  So a DOF the filter infers through another
  (pitch from heave) is not believed better than its force fit allows.  A DOF without restoring (its force
  fitted as ∫F) has none.  The sections are excitation states (before the ship block); their noise inputs
  follow the directions' (``meta["fit_error_q"]``).

Axes and outputs: the report's and the MuJoCo truth's hull frame, x forward, y port, z up (database b
axes, x forward, y starboard, z down, give T = diag(1, −1, −1, 1, −1, −1) on surge … yaw: heave up,
pitch bow down, sway to port, roll starboard down, yaw bow to port).  Outputs "eta", each model DOF
("heave", "pitch", "sway", "roll", "yaw", "surge" when coupled), their ".vel" = C A x and ".acc" = C A² x
(exact: the noise enters only the sea filter and the fit-error sections), so
:func:`shipcast.models.deck_point_outputs` works.  The
origin is the database's reference point.  Headings: ``heading`` is the report's φ (0 = head seas); the
database's β = π − φ (:func:`shipcast.conventions.database_heading`).

:func:`database_filter_model` is the entry point (with the on-disk cache of
:mod:`shipcast.models.model_cache`); :func:`build_database_model` builds without it.  Pure math.
"""

from __future__ import annotations

import logging
import math
from functools import partial

import numpy as np
import scipy.linalg as sla

from ...conventions import GROUP_DOFS, database_heading
from ...hydro.database import DOFS as DB_DOFS
from ...hydro.database import VesselDatabase
from ...hydro.frequency_domain import encounter_frequency, solve_rao, solve_with
from ...hydro.radiation import build_radiation_model
from ...sea.rational_spectrum import design_sea_filter
from ...sea.shaping import NoiseScaling, SeaVariant, ShapingFilter, alpha_parameter, shaping_filter
from ...sea.spectra import bretschneider, jonswap
from ...linear.statespace import StateSpace
from ...units import check_number
from .directions import DIRECTION_RULES, spreading_quadrature
from .motion_fit import compensated_pitch_fit, ship_admittance
from ..fit.fit_report import DatabaseModelError, FitError, FitReport, ForceFitEntry, RadiationFitEntry, where
from ..cache.model_cache import ModelCache
from ..fit.rational_fit import MAX_ORDER, ForceFit
# the force fits, here by their names too (the build calls them through this module's globals, which the fit
# probes, bench/fpso_fit_probe.py, and the tests replace)
from .force_fit import (FIT_TARGET, FORCE_SPECTRUM_GRID, REFIT_RATIO, SLOW_POLE, _band, _choose_order, _fit_dof,  # noqa: F401
                        _fit_dof_force_spectrum, _fit_dof_refit_in_band, _refit_band, _sea_variance_ratio, band_error)

LOG = logging.getLogger(__name__)

__all__ = ["database_filter_model", "build_database_model", "model_dofs", "force_fits", "model_rao", "fd_rao",
           "sea_spectrum", "upwave_offset", "hull_extent", "REPORT_SIGN", "HYDRO_MODES", "DOF_UNITS", "MAX_FIT_ERROR",
           "FIRST_FIT_ERROR", "SEA_MODELS", "model_sea_filter"]

#: database b axes -> report axes (x fwd, y port, z up), per database DOF (surge, sway, heave, roll, pitch, yaw)
REPORT_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
HYDRO_MODES = ("constant", "radiation")
DOF_UNITS = {"surge": "m", "sway": "m", "heave": "m", "roll": "rad", "pitch": "rad", "yaw": "rad"}
#: output order of the model's DOFs (the DD-963 builders'), then surge if the database couples it in
_OUTPUT_ORDER = ("heave", "pitch", "sway", "roll", "yaw", "surge")
#: a DOF whose force over the band is below this fraction of its largest over every heading is not excited
#: (a symmetric hull's BEM round-off at 0°/180° is ~1e-9 of it; a real excitation is > 1e-2)
EXCITATION_FLOOR = 1e-3
#: hydro "auto" uses radiation states when the constant-coefficient approximation alone misses the FD solution by
#: more than this (spectrum-weighted) in some DOF: beyond it that approximation, not the force fits (≤ FIT_TARGET),
#: dominates the model's error.  The supply vessel's heave-pitch (5-9 %) was over-confident with constant A, B in
#: head seas (filter error/σ 1.26, 0.98 with radiation states); the S-175's at φ 45° (6.4 / 8.0 %) gets them too
AUTO_CC_LIMIT = 0.05
#: the fit-error section's damping ratio is its force spectrum's half-power width / (2 ω_p), kept in this range
#: (0.707: one section of the sea filter's own cascade, its broadest)
FIT_ERROR_ZETA = (0.05, 0.707)
#: the largest spectrum-weighted force-fit error a model accepts by default (``max_fit_error``; a vessel file may
#: give another, [vessel] max_fit_error); the fit-error sections carry it as uncertainty, and the filter stays
#: consistent with fits up to it (the FPSO's roll in beam seas at Tp 8-10 s: 24-29 %, error/σ 0.95-0.99)
MAX_FIT_ERROR = 0.30
#: each force is fitted first with its errors held to this (or ``max_fit_error`` if smaller), and held to
#: ``max_fit_error`` only when no fit meets it: the limit takes part in the choice among orders and fits, so a
#: larger one alone would let a fit of larger in-band error displace one that meets this (the FPSO's roll in beam
#: seas at Tp 11 s: the in-band refit, 13.4 %, by the force-spectrum fit, 16.5 %)
FIRST_FIT_ERROR = 0.20
#: two DOFs are coupled when |X_ij| > COUPLING_REL·√(|X_ii X_jj|) for X one of MRB, A(ω*), B(ω*), Bv, C
COUPLING_REL = 1e-6


# ---------------------------------------------------------------------------------------------- helpers
def sea_spectrum(spectrum: str, *, hs: float, wm: float, gamma: float = 3.3):
    """S(ω) (one-sided, m²·s/rad) of a "jonswap" (peak ``wm`` rad/s, ``gamma``) or "bretschneider" sea,
    ``hs`` m."""
    if spectrum == "jonswap":
        return partial(jonswap, hs=hs, wp=wm, gamma=gamma)
    if spectrum == "bretschneider":
        return partial(bretschneider, hs=hs, wm=wm)
    raise DatabaseModelError(f"spectrum must be 'jonswap' or 'bretschneider' for this model, got {spectrum!r}")


def hull_extent(db: VesselDatabase) -> tuple[float, float, str]:
    """(L, B, where from) in m: ``Lpp`` and ``B`` of ``db.main``, or, when the database has none (a Capytaine
    dataset holds no mesh), the waterplane's equivalent rectangle from the zero-speed restoring: C33 = ρ g A_wp,
    C55 ≈ ρ g A_wp L²/12 (the waterplane's inertia; the BG term is ~1 % of it for a ship), B = A_wp / L."""
    if "Lpp" in db.main and "B" in db.main:
        return float(db.main["Lpp"]), float(db.main["B"]), "Lpp, B of the database"
    C = db.restoring[0] if db.restoring is not None else np.zeros((6, 6))
    if not (C[2, 2] > 0 and C[4, 4] > 0):
        return 0.0, 0.0, "no Lpp, B and no heave/pitch restoring: up-wave offset 0"
    L = math.sqrt(12.0 * C[4, 4] / C[2, 2])
    return L, C[2, 2] / (db.rho * db.g) / L, "estimated from C33, C55 (the database gives no Lpp, B)"


def upwave_offset(db: VesselDatabase, beta: float) -> float:
    """d = L/2 |cos β| + B/2 |sin β| (m): how far the hull's most up-wave waterline point lies ahead of
    the reference point along the direction the waves come from (L, B of :func:`hull_extent`; β rad)."""
    L, B, _ = hull_extent(db)
    return 0.5 * L * abs(math.cos(beta)) + 0.5 * B * abs(math.sin(beta))


def _check_speed(db: VesselDatabase, speed: float) -> float:
    U = check_number(speed, name="speed", unit="m/s", error=DatabaseModelError)
    v = db.velocities
    inside = (v[0] - 1e-9 <= U <= v[-1] + 1e-9) if v.size > 1 else abs(U - v[0]) <= 1e-9
    if not inside:
        grid = f"[{v[0]:g}, {v[-1]:g}] m/s" if v.size > 1 else f"{v[0]:g} m/s only"
        raise DatabaseModelError(f"speed {U:g} m/s is outside the velocities of database {db.name!r} ({grid}); "
                                 "the model does not extrapolate in speed")
    return U


def _coupled(X: np.ndarray, i: int, j: int) -> bool:
    d = np.abs(np.diag(X))
    scale = max(math.sqrt(d[i] * d[j]), 1e-3 * float(d.max()))
    return bool(abs(X[i, j]) > COUPLING_REL * scale or abs(X[j, i]) > COUPLING_REL * scale) if scale > 0 else False


def model_dofs(db: VesselDatabase, group: str, *, speed: float = 0.0, omega_star: float | None = None
               ) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """(database DOF indices of the model, notes): the group's DOFs, then every DOF the database couples to
    them at ``speed`` (m/s) through MRB, A(ω*), B(ω*), Bv or C (``COUPLING_REL``); ω* rad/s, default the
    middle of the database's frequencies."""
    if group not in GROUP_DOFS:
        raise DatabaseModelError(f"group must be one of {', '.join(GROUP_DOFS)}, got {group!r}")
    wstar = float(np.median(db.freqs)) if omega_star is None else float(omega_star)
    mats = db.matrices(omega=[wstar], speed=speed)
    Bv = db.matrices(omega=[db.freqs[0]], speed=speed)["Bv"][0]
    Xs = {"MRB": db.mrb, "A": mats["A"][0], "B": mats["B"][0], "Bv": Bv, "C": mats["C"]}
    have = [DB_DOFS.index(d) for d in GROUP_DOFS[group]]
    notes = []
    grow = True
    while grow:
        grow = False
        for k in range(6):
            if k in have:
                continue
            why = [(nm, i) for nm, X in Xs.items() for i in have if _coupled(X, i, k)]
            if why:
                nm, i = why[0]
                notes.append(f"{DB_DOFS[k]} added to the model: the database couples it to {DB_DOFS[i]} "
                             f"through {nm} ({nm}[{DB_DOFS[i]}, {DB_DOFS[k]}] = {Xs[nm][i, k]:.4g} SI)")
                have.append(k)
                grow = True
    order = [DB_DOFS.index(d) for d in _OUTPUT_ORDER if DB_DOFS.index(d) in have]
    return tuple(order), tuple(notes)


def constant_coefficient_error(db: VesselDatabase, idx, *, omega, S, beta: float, speed: float, omega_star: float,
                               Bv: np.ndarray) -> dict[str, float]:
    """{dof: ‖X_cc − X_fd‖_S / ‖X_fd‖_S} over the wave frequencies ``omega`` (rad/s) weighted by ``S``: X_cc the FD
    solve with A, B frozen at the encounter frequency ``omega_star`` (rad/s), X_fd with A(ω_e), B(ω_e); both with
    the database's exact forces and the constant ``Bv``; ``beta`` rad (database), ``speed`` m/s."""
    we = encounter_frequency(omega, heading=beta, speed=speed, g=db.g)
    mats = db.matrices(omega=[omega_star], speed=speed)
    F = db.rao("force", omega=omega, heading=beta, speed=speed)
    n = we.size
    Xcc = solve_with(omega=we, M=db.mrb, A=np.repeat(mats["A"], n, 0), B=np.repeat(mats["B"] + Bv[None], n, 0),
                     C=mats["C"], F=F)
    Xfd = solve_rao(db, omega=omega, heading=beta, speed=speed, Bv=Bv)
    out = {}
    for k in idx:
        den = float(np.sum(S * np.abs(Xfd[:, k]) ** 2))
        out[DB_DOFS[k]] = math.sqrt(float(np.sum(S * np.abs(Xcc[:, k] - Xfd[:, k]) ** 2)) / den) if den > 0 else 0.0
    return out


#: the model's own sea (build_database_model's ``sea_model``)
SEA_MODELS = ("fitted", "report")


def _sea_filter(sea_model: str, *, spectrum: str, hs: float, wm: float, gamma: float, speed: float, heading: float,
                g: float, variant, scaling):
    """The model's sea filter: fitted to the design sea (head to beam seas), else the report's."""
    if sea_model == "fitted" and alpha_parameter(speed=speed, heading=heading, wm=wm, g=g) >= 0.0:
        return design_sea_filter(spectrum=spectrum, hs=hs, wm=wm, gamma=gamma, speed=speed, heading=heading, g=g)
    return shaping_filter(hs=hs, wm=wm, speed=speed, heading=heading, g=g, variant=variant, scaling=scaling)


def model_sea_filter(model: StateSpace):
    """The sea filter of a model built here (its ``sea.eta`` block: ``filt.A``, ``filt.b``, ``filt.spectrum`` …),
    made again from its meta: the design sea fitted (``sea_model`` "fitted") or the report's filter."""
    m = model.meta
    if "sea_model" not in m:
        raise DatabaseModelError("this model was not built by shipcast.models.database_model")
    return _sea_filter(m["sea_model"], spectrum=m["fit_spectrum"], hs=m["hs"], wm=m["wm"], gamma=m["fit_gamma"],
                       speed=m["speed"], heading=m["heading"], g=m["g"],
                       variant=SeaVariant.PEAK_MATCH if m["sea_variant"].startswith("fitted") else m["sea_variant"],
                       scaling=m["noise_scaling"])


def fit_error_sections(fits_by_dir, errors, *, filt: ShapingFilter, weights, free) -> list[tuple]:
    """[(direction, DOF index, ω_p rad/s, ζ, q), …]: one fit-error section (module docstring) per force fit of a
    DOF with restoring whose in-band error ``errors[(direction, j)]`` is > 0.  The DOF's modelled force (the fit H
    driven by direction i's sea filter, intensity w_i × the filter's) has variance σ² (Lyapunov); its spectrum
    |H(iω)|² w_i S_η(ω) on ω ∈ [0.02, 10] ω0 gives the peak ω_p and half-power width Δω; ζ = Δω/(2ω_p) in
    ``FIT_ERROR_ZETA``; q = 4ζω_p e²σ² so that Var ṙ = e²σ²."""
    we = filt.omega0 * np.geomspace(0.02, 10.0, 4000)
    out = []
    for i, fits in enumerate(fits_by_dir):
        for j, f in fits.items():
            e = float(errors.get((i, j), 0.0))
            if j in free or not e > 0:
                continue
            SF = np.abs(f(we)) ** 2 * float(weights[i]) * filt.spectrum(we)
            Af, bf, cf, df = f.realisation()
            k = Af.shape[0]
            Ae = np.block([[filt.A, np.zeros((6, k))], [np.outer(bf, np.eye(6)[0]), Af]])
            ge = np.r_[filt.b[:, 0], np.zeros(k)]
            Xe = sla.solve_continuous_lyapunov(Ae, -float(weights[i]) * filt.intensity * np.outer(ge, ge))
            ce = np.r_[float(df) * np.eye(6)[0], np.ravel(cf)]
            var = float(ce @ Xe @ ce)
            k = int(np.argmax(SF))
            above = SF >= 0.5 * SF[k]
            lo = k
            while lo > 0 and above[lo - 1]:
                lo -= 1
            hi = k
            while hi < we.size - 1 and above[hi + 1]:
                hi += 1
            wp = float(we[k])
            zeta = min(max((float(we[hi]) - float(we[lo])) / (2.0 * wp), FIT_ERROR_ZETA[0]), FIT_ERROR_ZETA[1])
            out.append((i, j, wp, zeta, 4.0 * zeta * wp * e * e * var))
    return out


# ---------------------------------------------------------------------------------------------- the model
def database_filter_model(db: VesselDatabase, *, group: str, speed: float, heading: float, hs: float, wm: float,
                          spectrum: str = "bretschneider", gamma: float = 3.3, directions: int = 1,
                          spreading_s: float | None = None, sea_variant: SeaVariant | str | None = None,
                          cache: bool | ModelCache = True, **options) -> tuple[StateSpace, FitReport]:
    """The filter model of ``db`` for ``group`` at one design point, and its fit report.

    ``speed`` m/s (inside the database's velocities; A, B, RAOs interpolated linearly in speed between its
    grid speeds), ``heading`` the report's φ rad (0 = head seas), ``hs`` m, ``wm`` rad/s (the sea's modal
    frequency), ``spectrum``/``gamma`` the sea that weights the force fits, ``directions``/``spreading_s``
    the short-crested model (cos-2s exponent), ``sea_variant`` the shaping filter's recipe (default
    "peak-match").  ``cache``: reuse a model built before with the same database content, design point,
    options and shipcast version (:mod:`shipcast.models.model_cache`, under
    :func:`shipcast.fs.cache_root`; or pass a :class:`~shipcast.models.model_cache.ModelCache`).  ``options``: the keywords of :func:`build_database_model` (``hydro``,
    default here "auto": constant A, B as in the report unless that approximation alone misses the FD solution
    by more than ``AUTO_CC_LIMIT``, then radiation states; ``force_order``, ``omega_star``, …).  The report says
    which was used (``FitReport.hydro``) and what the constant-coefficient approximation costs.
    """
    kw = dict(group=group, speed=speed, heading=heading, hs=hs, wm=wm, spectrum=spectrum, gamma=gamma,
              directions=directions, spreading_s=spreading_s,
              sea_variant=SeaVariant.PEAK_MATCH if sea_variant is None else sea_variant, **options)
    kw.setdefault("hydro", "auto")
    if cache is False or cache is None:
        return build_database_model(db, **kw)
    store = cache if isinstance(cache, ModelCache) else ModelCache.default()
    return store.get_or_build(db, kw, build_database_model)


def build_database_model(db: VesselDatabase, *, group: str, heading: float, hs: float, wm: float,
                         speed: float = 0.0, spectrum: str = "jonswap", gamma: float = 3.3,
                         hydro: str = "constant", omega_star: float | None = None, force_order: int = 6,
                         band_level: float = 0.01, n_fit: int = 300,
                         sea_variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
                         noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE, directions: int = 1,
                         spreading_s: float | None = None, direction_rule: str = "gauss",
                         max_fit_error: float = MAX_FIT_ERROR, max_force_order: int = MAX_ORDER,
                         fit_target: float = FIT_TARGET, fit_error_scale: float = 1.0, pitch_refit: bool = False,
                         sea_model: str = "fitted") -> tuple[StateSpace, FitReport]:
    """The filter model (module docstring) with no cache: N_d × (6 sea + force states) + ship (+ radiation).

    Parameters
    ----------
    group : "heave-pitch", "sway-roll-yaw" or "five-dof".
    heading : report's φ, rad (0 = head seas).   hs : significant wave height, m.
    wm : modal (peak) frequency of the sea, rad/s.   speed : m/s, inside the database's velocities.
    spectrum, gamma : the sea whose band weights the force fits ("jonswap" with ``gamma`` or "bretschneider");
        with ``sea_model="fitted"`` (the default) the model's own sea is fitted to this sea too.
    hydro : "constant" (A, B at ω*), "radiation" (A∞ + fitted radiation states; zero speed only) or "auto":
        radiation states where they are needed, i.e. where the constant-coefficient approximation alone (the
        FD solve with A, B frozen at ω* and the database's exact forces) misses the FD solution by more than
        ``AUTO_CC_LIMIT`` in some DOF (spectrum-weighted over the fit band); constant otherwise, and at speed.
    omega_star : wave frequency (rad/s) whose encounter frequency gives the constant A, B (default ``wm``).
    force_order : the first order tried for each force fit (even, 2 … ``MAX_ORDER``).
    max_force_order, fit_target : a fit whose in-band spectrum-weighted error exceeds ``fit_target`` (fraction) is
        made again at the higher even orders up to ``max_force_order``; the first that meets the target is kept,
        else the one with the smallest in-band error (:func:`_choose_order`).
    band_level : the fit band is where ``spectrum`` ≥ this fraction of its peak.
    n_fit : number of fit frequencies in the band (the database RAO interpolated linearly).
    sea_variant, noise_scaling : the report's shaping filter (:func:`shipcast.sea.shaping.shaping_filter`), where
        it is the model's sea (``sea_model="report"``, or following seas).
    directions, spreading_s, direction_rule : N_d directions of the cos-2s sea (``spreading_s``) from
        :func:`shipcast.models.directions.spreading_quadrature`; each its own shaping filter with
        Var η_i = w_i Hs²/16 and its own force fits at β_i, referred to its own up-wave point; N_d = 1 is
        the long-crested model.  With N_d > 1 the names carry the direction (``sea.d{i}.eta``, ``force.d{i}.heave1``).
    max_fit_error : the largest weighted force-fit error accepted (fraction); above it, FitError.  Each force is
        fitted first within ``FIRST_FIT_ERROR`` (when smaller) and within ``max_fit_error`` only when no fit meets
        that, so a model every force of which meets ``FIRST_FIT_ERROR`` does not depend on ``max_fit_error``.
    fit_error_scale : the model uncertainty carried for each force fit is this × its in-band error (module
        docstring, fit error); 0: none (the sea noise alone drives the model).
    pitch_refit : with heave and pitch in the model, refit pitch's force by its effect on the motion
        (:mod:`shipcast.models.database.motion_fit`).  Off by default: it fixes the MSS tanker's beam-sea pitch σ
        at Tp 10 s but makes the FPSO's at Tp 12 s over-confident (docs/validation_vessel.md).
    sea_model : "fitted" (default) or "report": the model's own sea (module docstring, sea).

    Returns (model, :class:`~shipcast.models.fit_report.FitReport`).
    """
    for name, v, unit in (("hs", hs, "m"), ("wm", wm, "rad/s")):
        check_number(v, name=name, kind="positive", unit=unit, error=DatabaseModelError)
    heading = check_number(heading, name="heading", unit="rad", error=DatabaseModelError)
    U = _check_speed(db, speed)
    if hydro not in HYDRO_MODES + ("auto",):
        raise DatabaseModelError(f"hydro must be one of {', '.join(HYDRO_MODES + ('auto',))}, got {hydro!r}")
    if hydro == "radiation" and U != 0.0:
        raise DatabaseModelError(f"hydro 'radiation' is zero-speed only (the retardation functions of eq 79 are), "
                                 f"got speed {U:g} m/s; use hydro 'constant'")
    if not 0 < band_level < 1:
        raise DatabaseModelError(f"band_level must be in (0, 1), got {band_level!r}")
    check_number(max_fit_error, name="max_fit_error (a fraction)", kind="positive", error=DatabaseModelError)
    for name, v in (("force_order", force_order), ("max_force_order", max_force_order)):
        if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 2 <= v <= MAX_ORDER and v % 2 == 0):
            raise DatabaseModelError(f"{name} must be an even integer in [2, {MAX_ORDER}], got {v!r}")
    check_number(fit_target, name="fit_target (a fraction)", kind="positive", error=DatabaseModelError)
    check_number(fit_error_scale, name="fit_error_scale", kind="nonnegative", error=DatabaseModelError)
    if not isinstance(pitch_refit, (bool, np.bool_)):
        raise DatabaseModelError(f"pitch_refit must be true or false, got {pitch_refit!r}")
    if sea_model not in SEA_MODELS:
        raise DatabaseModelError(f"sea_model must be one of {', '.join(SEA_MODELS)}, got {sea_model!r}")
    if direction_rule not in DIRECTION_RULES:
        raise DatabaseModelError(f"direction_rule must be one of {', '.join(DIRECTION_RULES)}, got {direction_rule!r}")
    thetas, weights = spreading_quadrature(directions, spreading_s, direction_rule)
    nd = thetas.size
    beta0 = database_heading(heading)
    w_star_wave = float(wm if omega_star is None else omega_star)
    wstar = float(encounter_frequency(w_star_wave, heading=beta0, speed=U, g=db.g))
    if not db.freqs[0] <= wstar <= db.freqs[-1]:
        raise DatabaseModelError(f"omega_star {wstar!r} rad/s (encounter) is outside the database frequencies "
                                 f"[{db.freqs[0]:g}, {db.freqs[-1]:g}] rad/s")
    db.require("added_mass", "damping", "restoring", "force_rao")
    idx, notes = model_dofs(db, group, speed=U, omega_star=wstar)
    names_dof = [DB_DOFS[k] for k in idx]
    sgn = REPORT_SIGN[list(idx)]
    sub = np.ix_(idx, idx)
    ss = np.outer(sgn, sgn)  # T X T: exact (±1)
    mats = db.matrices(omega=[wstar], speed=U)
    Bv = db.matrices(omega=[db.freqs[0]], speed=U)["Bv"][0]
    Ct = mats["C"][sub] * ss
    free = [j for j in range(len(idx)) if np.abs(Ct[j]).max() <= 1e-9 * max(np.abs(np.diag(Ct)).max(), 1e-300)]
    free_set = set(free)
    S = sea_spectrum(spectrum, hs=hs, wm=wm, gamma=gamma)
    wfit = _band(S, db, band_level, n_fit)
    cc_err = constant_coefficient_error(db, idx, omega=wfit, S=S(wfit), beta=beta0, speed=U, omega_star=wstar, Bv=Bv)
    hydro_asked = hydro
    if hydro == "auto":
        worst = max(cc_err.values())
        hydro = "radiation" if worst > AUTO_CC_LIMIT and U == 0.0 else "constant"
        notes += (f"hydro 'auto' chose '{hydro}': the constant-coefficient approximation alone misses the FD solution "
                  f"by up to {100 * worst:.3g} % (limit {100 * AUTO_CC_LIMIT:g} %)"
                  + (" (radiation states are zero-speed only)" if worst > AUTO_CC_LIMIT and U != 0.0 else ""),)
    radiation = None
    if hydro == "constant":
        Mt = db.mrb[sub] * ss + mats["A"][0][sub] * ss
        Bt = mats["B"][0][sub] * ss + Bv[sub] * ss
    else:
        # the memory of the model's DOFs only: the others' A, B zeroed, so their K_ij are not significant and
        # are not fitted (build_radiation_model skips a K_ij that is identically zero)
        keep = np.zeros((6, 6), dtype=bool)
        keep[sub] = True
        radiation = build_radiation_model(db.freqs, np.where(keep, db.added_mass[0], 0.0),
                                          np.where(keep, db.damping[0], 0.0), damping_check="warn")
        Mt = db.mrb[sub] * ss + radiation.A_inf[sub] * ss
        Bt = Bv[sub] * ss + radiation.D_r[sub] * ss
    filt = _sea_filter(sea_model, spectrum=spectrum, hs=hs, wm=wm, gamma=gamma, speed=U, heading=heading, g=db.g,
                       variant=sea_variant, scaling=noise_scaling)
    if sea_model == "fitted" and not filt.variant.startswith("fitted"):
        notes += (f"sea_model 'fitted': following seas at {U:g} m/s (alpha {filt.alpha:.3g} < 0), where the encounter "
                  "spectrum folds: the report's shaping filter is the model's sea",)
    elif sea_model == "fitted":
        notes += (f"the model's sea: {filt.n_states} states fitted to the design {spectrum}"
                  + (f" (gamma {gamma:g})" if spectrum == "jonswap" else "")
                  + f", log-density error rms {filt.log_rms_error:.2g} over "
                  f"{filt.band[0]:.3g}-{filt.band[1]:.3g} rad/s",)
    Sfit = S(wfit)
    wg = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Smax = float(S(wg).max())
    w_scale = float(encounter_frequency(wm, heading=beta0, speed=U, g=db.g))
    # the largest force of each model DOF over every database heading, on the fit band: the excitation reference
    hmax = np.zeros(len(idx))
    for h in db.headings:
        hmax = np.maximum(hmax, np.abs(db.rao("force", omega=wfit, heading=float(h), speed=U)[:, idx]).max(axis=0))
    # the model's own ship block Y(iω) = Z⁻¹ (pitch's compensated fit, motion_fit), report axes
    memory = None if radiation is None else (lambda w: radiation.freq_response(w)[:, sub[0], sub[1]] * ss)
    admittance = partial(ship_admittance, Mt=Mt, Bt=Bt, Ct=Ct, memory=memory)
    betas, d_ups, fits_by_dir, entries, refits = [], [], [], [], []
    own_fits: dict[tuple[int, int], ForceFit] = {}  # a compensated DOF's own force fit: its fit-error section's
    fit_errors: dict[tuple[int, int], float] = {}
    for i_dir, th in enumerate(thetas):
        phi_i = heading + float(th)
        beta = database_heading(phi_i)
        jac_fit = 1.0 - 2.0 * wfit * U * math.cos(beta) / db.g
        we_fit = encounter_frequency(wfit, heading=beta, speed=U, g=db.g)
        band = (float(we_fit[0]), float(we_fit[-1]))
        if np.any(jac_fit <= 0) or we_fit[0] <= 0:
            raise FitError(f"{db.name}: the encounter frequency folds inside the fit band of the {group} model at heading "
                           f"φ {math.degrees(phi_i):.1f} deg (database β {math.degrees(beta):.1f} deg), speed {U:g} m/s, "
                           f"wave band {wfit[0]:.3g}-{wfit[-1]:.3g} rad/s (following seas): no causal force fit in "
                           "encounter frequency", dof=names_dof[0], heading_rad=phi_i, band=band)
        Srw = filt.spectrum(encounter_frequency(wg, heading=beta, speed=U, g=db.g)) * np.abs(
            1.0 - 2.0 * wg * U * math.cos(beta) / db.g)
        Srmax = float(Srw.max())
        d_up = upwave_offset(db, beta)
        # forces per unit elevation at the most up-wave point (the wave there leads the reference point's by k d)
        Fdb = sgn * db.rao("force", omega=wfit, heading=beta, speed=U)[:, idx] * np.exp(-1j * wfit**2 / db.g * d_up)[:, None]
        fits: dict[int, ForceFit] = {}
        where_dir = f" (direction {i_dir} of {nd})" if nd > 1 else ""
        for j, d in enumerate(names_dof):
            integ = j in free_set
            if np.abs(Fdb[:, j]).max() < EXCITATION_FLOOR * hmax[j]:
                entries.append(ForceFitEntry(dof=d, direction=i_dir, heading_rad=phi_i, heading_db_rad=beta, band=band,
                                             order=0, weighted_error=0.0, max_rel_error=0.0, status="not-excited",
                                             sea_variance_ratio=float("nan"), integrated=integ))
                continue

            def fit_within(limit):  # called at once, in this iteration: the loop's variables are this DOF's
                fit_one = partial(_fit_dof, db, j=j, k=idx[j], dof=d, sign=float(sgn[j]), integ=integ, we_fit=we_fit,
                                  F=Fdb[:, j], Sfit=Sfit, S=S, Smax=Smax, Srmax=Srmax, filt=filt, beta=beta,
                                  phi=phi_i, speed=U, d_up=d_up, band=band, band_level=band_level, n_fit=n_fit,
                                  w_scale=w_scale, max_fit_error=limit, where_dir=where_dir)
                fallback = partial(_fit_dof_force_spectrum, db, k=idx[j], dof=d, sign=float(sgn[j]), integ=integ,
                                   we_fit=we_fit, F=Fdb[:, j], Sfit=Sfit, S=S, filt=filt, beta=beta, phi=phi_i,
                                   speed=U, d_up=d_up, band=band, n_fit=n_fit, w_scale=w_scale, max_fit_error=limit,
                                   where_dir=where_dir)
                last_resort = partial(_fit_dof_refit_in_band, db, k=idx[j], dof=d, sign=float(sgn[j]), integ=integ,
                                      we_fit=we_fit, F=Fdb[:, j], Sfit=Sfit, S=S, Smax=Smax, Srmax=Srmax, filt=filt,
                                      beta=beta, phi=phi_i, speed=U, d_up=d_up, band=band, band_level=band_level,
                                      n_fit=n_fit, w_scale=w_scale, max_fit_error=limit, where_dir=where_dir)
                return _choose_order(fit_one, we_fit=we_fit, F=Fdb[:, j], Sfit=Sfit, fallback=fallback,
                                     last_resort=last_resort, force_order=force_order,
                                     max_force_order=max_force_order, fit_target=fit_target)

            # first held to FIRST_FIT_ERROR (module docstring): a larger limit would also let fits of a larger
            # in-band error displace ones that meet it, since the limit takes part in the choice of fit
            first = min(max_fit_error, FIRST_FIT_ERROR)
            try:
                order, (f, ratio, status, refit), why = fit_within(first)
            except FitError as exc:
                if not max_fit_error > first:
                    raise
                order, (f, ratio, status, refit), why = fit_within(max_fit_error)
                why = (f"{why}; " if why else "") + (f"no fit within {100 * first:g} % ({str(exc).split(': the ', 1)[-1]}), "
                                                     f"so its errors were held to max_fit_error {100 * max_fit_error:g} %")
            if refit is not None:
                refits.append((i_dir,) + refit)
            if why:  # "" exactly when the first order was kept as it was
                notes += (f"{where(d, phi_i, beta, band)}: order {order} ({why})",)
            fits[j] = f
            fit_errors[(i_dir, j)] = fit_error_scale * band_error(f, we_fit, Fdb[:, j], Sfit)
            entries.append(ForceFitEntry(dof=d, direction=i_dir, heading_rad=phi_i, heading_db_rad=beta, band=f.band,
                                         order=f.order, weighted_error=f.weighted_error, max_rel_error=f.max_rel_error,
                                         status=status, sea_variance_ratio=ratio, integrated=integ))
        jp = names_dof.index("pitch") if "pitch" in names_dof else None
        if pitch_refit and jp is not None and jp in fits and "heave" in names_dof and any(j != jp for j in fits):
            comp = compensated_pitch_fit(db, jp=jp, fits=fits, idx=idx, sgn=sgn, admittance=admittance, beta=beta,
                                         speed=U, d_up=d_up, S=S, filt=filt, w_scale=w_scale,
                                         n_grid=FORCE_SPECTRUM_GRID * n_fit, we_fit=we_fit, wfit=wfit, Sfit=Sfit,
                                         orders=range(fits[jp].order, max(max_force_order, fits[jp].order) + 1, 2),
                                         slow_pole=SLOW_POLE * w_scale)
            loc = f"{where('pitch', phi_i, beta, band)}{where_dir}"
            if comp.fit is not None:
                own_fits[(i_dir, jp)] = fits[jp]
                f = fits[jp] = comp.fit
                fit_errors[(i_dir, jp)] = fit_error_scale * comp.band_error
                k = next(n_ for n_, e in enumerate(entries) if e.direction == i_dir and e.dof == "pitch")
                entries[k] = ForceFitEntry(dof="pitch", direction=i_dir, heading_rad=phi_i, heading_db_rad=beta,
                                           band=f.band, order=f.order, weighted_error=comp.band_error,
                                           max_rel_error=f.max_rel_error, status="compensated",
                                           sea_variance_ratio=comp.ratio, integrated=entries[k].integrated)
                notes += (f"{loc}: refitted by its effect on pitch, compensating the other forces' fit errors "
                          f"(order {f.order}): pitch error {100 * comp.after[0]:.3g} % in the band, "
                          f"{100 * comp.after[1]:.3g} % in the model's own sea, against "
                          f"{100 * comp.before[0]:.3g} % / {100 * comp.before[1]:.3g} % with its own force fit",)
            else:
                notes += (f"{loc}: its own force fit kept (pitch error {100 * comp.before[0]:.3g} % in the band, "
                          f"{100 * comp.before[1]:.3g} % in the model's own sea; the refit by its effect on pitch "
                          f"is no better in both)",)
        fits_by_dir.append(fits)
        betas.append(beta)
        d_ups.append(d_up)
    want = {DB_DOFS.index(d) for d in GROUP_DOFS[group]}
    if not any(idx[j] in want for fs in fits_by_dir for j in fs):
        raise FitError(f"{db.name}: no force on {', '.join(GROUP_DOFS[group])} at heading φ {math.degrees(heading):.1f} deg "
                       f"(database β {math.degrees(beta0):.1f} deg) over the band {wfit[0]:.3g}-{wfit[-1]:.3g} rad/s "
                       f"(below {EXCITATION_FLOOR:g} of its largest over the database headings): the {group} group is "
                       "not excited at this heading", dof=GROUP_DOFS[group][0], heading_rad=heading,
                       band=(float(wfit[0]), float(wfit[-1])))
    # a compensated fit's error section is sized and shaped on the DOF's own force fit: the compensation's share of
    # its force (the other fits' errors in pitch) is not a force the database has
    section_fits = [{j: own_fits.get((i, j), f) for j, f in fs.items()} for i, fs in enumerate(fits_by_dir)]
    sections = fit_error_sections(section_fits, fit_errors, filt=filt, weights=weights, free=set(free))
    model = _assemble(db, group=group, idx=idx, free=free, Mt=Mt, Bt=Bt, Ct=Ct, filt=filt, weights=weights,
                      fits_by_dir=fits_by_dir, radiation=radiation, sgn=sgn, sections=sections)
    fit_list = [f for fs in fits_by_dir for f in fs.values()]
    first = fits_by_dir[0]
    meta = dict(vessel=db.name, g=float(db.g), speed=U, heading=float(heading),
                heading_db=betas[0] if nd == 1 else beta0, hs=float(hs), wm=float(wm),
                omega_star=wstar, eta_point_upwave_m=d_ups[0] if nd == 1 else upwave_offset(db, beta0),
                fit_spectrum=spectrum, fit_gamma=float(gamma), sea_model=sea_model, sea_variant=filt.variant,
                noise_scaling=filt.scaling, omega0=filt.omega0, alpha=filt.alpha, force_order=force_order,
                fit_band=fit_list[0].band,
                force_fit_weighted_error={f.dof: f.weighted_error for f in first.values()},
                force_fit_max_rel_error={f.dof: f.max_rel_error for f in first.values()},
                directions=nd, force_refits=tuple(refits), hydro=hydro, hydro_requested=hydro_asked,
                model_dofs=tuple(names_dof), fit_error_scale=float(fit_error_scale),
                fit_error_q={(f"d{i}." if nd > 1 else "") + names_dof[j]: q for i, j, _, _, q in sections},
                free_dofs=tuple(names_dof[j] for j in free))
    if nd > 1:
        meta.update(spreading_s=float(spreading_s), direction_rule=direction_rule,
                    direction_offsets_rad=tuple(float(t) for t in thetas),
                    direction_weights=tuple(float(w) for w in weights),
                    direction_heading_db=tuple(float(b) for b in betas),
                    direction_eta_point_upwave_m=tuple(float(d) for d in d_ups),
                    force_fit_weighted_error_max={d: max(fs[j].weighted_error for fs in fits_by_dir if j in fs)
                                                  for j, d in enumerate(names_dof) if any(j in fs for fs in fits_by_dir)})
    model = StateSpace(A=model.A, G=model.G, W=model.W, C=model.C, state_names=model.state_names,
                       output_names=model.output_names, output_units=model.output_units, group=group,
                       blocks=model.blocks, meta=meta)
    object.__setattr__(model, "_force_fits", tuple(fit_list))  # for tests and reports (not part of the model's data)
    # the fits the fit-error sections are sized on (a compensated DOF's own force fit, else the model's)
    object.__setattr__(model, "_section_fits", tuple(f for fs in section_fits for f in fs.values()))
    rad_entries = () if radiation is None else tuple(
        RadiationFitEntry(dof_i=DB_DOFS[f.i], dof_j=DB_DOFS[f.j], order=f.order, fit_error=float(f.fit_error))
        for f in radiation.fits if f.i in idx and f.j in idx)
    report = FitReport(vessel=db.name, group=group, model_dofs=tuple(names_dof), speed=U, heading_rad=float(heading),
                       hs=float(hs), wm=float(wm), spectrum=spectrum, hydro=hydro, omega_star=wstar,
                       constant_coefficient_error=tuple(cc_err.items()),
                       forces=tuple(entries), radiation=rad_entries,
                       notes=notes + (f"up-wave point: {hull_extent(db)[2]}",) + ((f"no restoring in {', '.join(names_dof[j] for j in free)}: equation of motion "
                                       "integrated once, forces fitted with H(0) = 0",) if free else ()))
    return model, report


def _assemble(db: VesselDatabase, *, group: str, idx, free, Mt, Bt, Ct, filt: ShapingFilter, weights,
              fits_by_dir, radiation, sgn, sections=()) -> StateSpace:
    """A, G, W, C of the model: sea blocks, force blocks, ship block (module docstring), radiation block."""
    nd = len(fits_by_dir)
    names_dof = [DB_DOFS[k] for k in idx]
    ndof = len(idx)
    free_set = set(free)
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
        for j, f in fits.items():
            start = len(names)
            names += [f"force.{tag(i)}{f.dof}{k + 1}" for k in range(f.order)]
            blocks[f"force.{tag(i)}{f.dof}"] = slice(start, len(names))
    blocks["force"] = slice(6 * nd, len(names))
    e0_err = len(names)
    for i, j, *_ in sections:
        names += [f"fit_error.{tag(i)}{names_dof[j]}", f"fit_error.{tag(i)}{names_dof[j]}.rate"]
    if sections:
        blocks["fit_error"] = slice(e0_err, len(names))
    s0 = len(names)
    pos, vel = [], {}
    for j, d in enumerate(names_dof):
        pos.append(len(names))
        names.append(d)
        if j not in free_set:
            vel[j] = len(names)
            names.append(f"{d}.vel")
    blocks["ship"] = slice(s0, len(names))
    blocks[f"ship.{group}"] = blocks["ship"]
    r0 = len(names)
    if radiation is not None:
        rfits = [f for f in radiation.fits if f.i in idx and f.j in idx]
        names += [f"radiation.{DB_DOFS[f.i]}-{DB_DOFS[f.j]}.{k + 1}" for f in rfits for k in range(f.order)]
        blocks["radiation"] = slice(r0, len(names))
    n = len(names)
    A = np.zeros((n, n))
    G = np.zeros((n, nd + len(sections)))
    eta = np.zeros(n)
    Frows = np.zeros((ndof, n))
    Irows = np.zeros((ndof, n))
    for i, fits in enumerate(fits_by_dir):
        e0 = 6 * i
        A[e0:e0 + 6, e0:e0 + 6] = filt.A
        G[e0:e0 + 6, i] = filt.b[:, 0]
        eta[e0] = 1.0
        for j, f in fits.items():
            sl = blocks[f"force.{tag(i)}{f.dof}"]
            if j in free_set:
                Af, bf, ci = f.integral_realisation()
                A[sl, sl] = Af
                A[sl, e0] += bf
                Irows[j, sl] += ci
                Frows[j, sl] += ci @ Af  # F = d/dt ∫F = c (A z + b η)
                Frows[j, e0] += ci @ bf
            else:
                Af, bf, cf, df = f.realisation()
                A[sl, sl] = Af
                A[sl, e0] += bf  # driven by η_i
                Frows[j, sl] = cf
                Frows[j, e0] += df
    for m, (i, j, wp, zeta, _) in enumerate(sections):
        r = e0_err + 2 * m
        A[r, r + 1] = 1.0
        A[r + 1, r:r + 2] = (-wp * wp, -2.0 * zeta * wp)
        G[r + 1, nd + m] = 1.0
        Frows[j, r + 1] += 1.0  # the fit-error force ṙ on DOF j (one with restoring)
    P = np.zeros((ndof, n))
    P[np.arange(ndof), pos] = 1.0
    V = np.zeros((ndof, n))
    for j, k in vel.items():
        V[j, k] = 1.0
    # radiation memory μ = C_r (A_r ξ + B_r x) + D_r ẋ with ξ̇ = A_r ξ + B_r x (ξ = ∫χ: driven by the position,
    # so that the once-integrated equation of a DOF without restoring carries C_r ξ + D_r x); report axes
    Xi = np.zeros((0, n))
    CrAr = CrBr = Cr = None
    if radiation is not None:
        nr = n - r0
        Ar, Br, Cr = np.zeros((nr, nr)), np.zeros((nr, ndof)), np.zeros((ndof, nr))
        o = 0
        loc = {k: j for j, k in enumerate(idx)}
        for f in rfits:
            # ξ' = ξ/a with a = √(‖B‖/‖C‖) (a similarity: same K̂): the fits put the kernel's scale (~1e8 SI) in B,
            # which leaves ξ ~1e8 × the position and the filter's Riccati solution badly scaled
            a = math.sqrt(float(np.linalg.norm(f.B)) / max(float(np.linalg.norm(f.C)), 1e-300))
            Ar[o:o + f.order, o:o + f.order] = f.A
            Br[o:o + f.order, loc[f.j]] = f.B.ravel() / a * sgn[loc[f.j]]
            Cr[loc[f.i], o:o + f.order] = f.C.ravel() * a * sgn[loc[f.i]]
            o += f.order
        Xi = np.zeros((nr, n))
        Xi[np.arange(nr), r0 + np.arange(nr)] = 1.0
        A[r0:] = Ar @ Xi + Br @ P
        CrAr, CrBr = Cr @ Ar, Cr @ Br
    if free:
        f_, r_ = list(free), [j for j in range(ndof) if j not in free_set]
        rhs = Irows[f_] - Bt[f_] @ P - Mt[np.ix_(f_, r_)] @ V[r_]
        if radiation is not None:
            rhs = rhs - Cr[f_] @ Xi
        V[f_] = np.linalg.solve(Mt[np.ix_(f_, f_)], rhs)  # M_f· ẋ + Bt_f· x (+ C_r ξ) = ∫F_f
    Minv = np.linalg.inv(Mt)
    for j in range(ndof):
        A[pos[j]] = V[j]
    for r, row in vel.items():
        acc = -(Minv[r] @ Ct) @ P - (Minv[r] @ Bt) @ V + Minv[r] @ Frows
        if radiation is not None:
            acc -= (Minv[r] @ CrAr) @ Xi + (Minv[r] @ CrBr) @ P
        A[row] = acc
    ev = np.linalg.eigvals(A)
    if not np.all(ev.real < 0):
        raise DatabaseModelError(f"{db.name} {group} model is not stable (max Re λ = {ev.real.max():.3g} 1/s): "
                                 f"check the damping of {', '.join(names_dof)} in the database")
    order = [d for d in _OUTPUT_ORDER if d in names_dof]
    C_rows, onames, units = [eta], ["eta"], ["m"]
    for d in order:
        C_rows.append(P[names_dof.index(d)]); onames.append(d); units.append(DOF_UNITS[d])
    base = C_rows[1:]
    for d, r in zip(order, base):
        C_rows.append(r @ A); onames.append(f"{d}.vel"); units.append(DOF_UNITS[d] + "/s")
    for d, r in zip(order, base):
        C_rows.append(r @ A @ A); onames.append(f"{d}.acc"); units.append(DOF_UNITS[d] + "/s^2")
    W = np.diag(filt.intensity * weights) if nd > 1 else np.array([[filt.intensity]])
    if sections:
        W = sla.block_diag(W, np.diag([s[4] for s in sections]))
    return StateSpace(A=A, G=G, W=W, C=np.array(C_rows), state_names=names, output_names=onames, output_units=units,
                      group=group, blocks=blocks)


def force_fits(model: StateSpace) -> tuple[ForceFit, ...]:
    """The :class:`~shipcast.models.rational_fit.ForceFit` of each fitted DOF and direction of a model built here."""
    try:
        return model._force_fits  # type: ignore[attr-defined]
    except AttributeError:
        raise DatabaseModelError("this model was not built by shipcast.models.database_model") from None


# ---------------------------------------------------------------------------------------------- checks
def model_rao(model: StateSpace, omega, outputs, *, direction: int = 0) -> np.ndarray:
    """The model's motion per unit wave amplitude at the reference point, (n, k) complex, at the *wave*
    frequencies ``omega`` (rad/s): the model is evaluated at their encounter frequencies (meta speed,
    heading_db, g).  (C (iω_e I − A)⁻¹ g) / (c_η (iω_e I − A)⁻¹ g), g the noise input of direction
    ``direction`` and c_η that direction's elevation: the sea filter is divided out, leaving the force
    fits and the ship per unit η_i (at direction i's up-wave point), referred to the reference point by e^{ikd}."""
    omega = np.asarray(omega, dtype=float)
    rows = np.array([model.C[model.output_index(o)] for o in outputs])
    nd = int(model.meta.get("directions", model.G.shape[1]))
    if not 0 <= direction < nd:
        raise DatabaseModelError(f"direction must be 0 .. {nd - 1} for this model, got {direction!r}")
    if nd == 1:
        ceta = model.C[model.output_index("eta")]
        d = float(model.meta.get("eta_point_upwave_m", 0.0))
        beta = float(model.meta.get("heading_db", 0.0))
    else:
        ceta = np.zeros(model.n_states)
        ceta[model.blocks[f"sea.d{direction}"].start] = 1.0
        d = float(model.meta["direction_eta_point_upwave_m"][direction])
        beta = float(model.meta["direction_heading_db"][direction])
    g = float(model.meta.get("g", 9.81))
    we = encounter_frequency(omega, heading=beta, speed=float(model.meta.get("speed", 0.0)), g=g)
    n = model.n_states
    out = np.empty((omega.size, len(outputs)), dtype=complex)
    # balance first (a diagonal similarity T⁻¹ A T, exact in powers of 2): the radiation states' scales differ
    # from the ship's by ~1e20, which leaves (iωI − A) ill-conditioned unbalanced
    Ab, (sc, _) = sla.matrix_balance(model.A, permute=False, separate=True)
    gin, rows_b, ceta_b = model.G[:, direction] / sc, rows * sc[None, :], ceta * sc
    for k, w in enumerate(we):
        x = np.linalg.solve(1j * w * np.eye(n) - Ab, gin)
        out[k] = rows_b @ x / (ceta_b @ x)
    return out * np.exp(1j * omega**2 / g * d)[:, None]  # per unit elevation at the reference point


def fd_rao(db: VesselDatabase, omega, dofs, *, heading: float, speed: float = 0.0) -> np.ndarray:
    """The database's frequency-domain motions (n, k) of ``dofs`` in report axes per unit wave amplitude at the
    wave frequencies ``omega`` (rad/s): :func:`shipcast.hydro.frequency_domain.solve_rao` with the Bv the
    Cummins truth uses (the database's at its lowest frequency); ``heading`` the report's φ rad, ``speed`` m/s."""
    Bv = db.matrices(omega=[db.freqs[0]], speed=speed)["Bv"][0]
    X = solve_rao(db, omega=omega, heading=database_heading(heading), speed=speed, Bv=Bv)
    k = [DB_DOFS.index(d) for d in dofs]
    return REPORT_SIGN[k] * X[:, k]
