"""One DOF's force fit for the database model (:mod:`shipcast.models.database.database_model`, whose module docstring
gives the method): the band fit, its wide-band refit, the fallbacks (the fit on the force spectra,
:mod:`shipcast.models.database.force_spectrum_fit`, and the refit with its poles inside its band), their checks (the
sea-variance ratio, a slow pole, ``max_fit_error``), the in-band error every fit is judged by and the choice of order
among them.  Pure math.
"""

from __future__ import annotations

import logging
import math
from functools import partial

import numpy as np
import scipy.linalg as sla

from ...hydro.database import VesselDatabase
from ...hydro.frequency_domain import encounter_frequency
from ...sea.shaping import ShapingFilter
from ..fit.fit_report import FitError, where
from ..fit.rational_fit import ForceFit, fit_force_rao
from .force_spectrum_fit import force_spectrum_fit

LOG = logging.getLogger(__name__)

__all__ = ["band_error", "REFIT_RATIO", "SLOW_POLE", "FORCE_SPECTRUM_GRID", "FIT_TARGET"]

#: a force fit whose sea-variance ratio is outside [1/REFIT_RATIO, REFIT_RATIO] is refitted (the database model's module docstring)
REFIT_RATIO = 1.5
#: ... and so is a fit with a pole slower than SLOW_POLE × ωm (a near-integrator: in the discrete filter an
#: eigenvalue ~1 that makes the Riccati equation ill-conditioned); the S-175's long-crested fits' slowest is 0.04 ωm
SLOW_POLE = 0.02
#: the force-spectrum fit (the last resort, :mod:`shipcast.models.database.force_spectrum_fit`) fits on this many
#: × ``n_fit`` points over all the database's frequencies: at n_fit 300 the FPSO's 0.04-6 rad/s grid is then
#: 0.005 rad/s apart, ~20 points across a JONSWAP peak of Tp 11 s
FORCE_SPECTRUM_GRID = 4
#: a force fit whose in-band spectrum-weighted error exceeds this is made again at higher orders (up to
#: ``max_force_order``): a few % of force error is the size of the constant-coefficient approximation's own, and
#: the S-175's order-6 fits (≤ 1.7 %) meet it
FIT_TARGET = 0.03


def _band(S, db: VesselDatabase, level: float, n: int) -> np.ndarray:
    """Fit grid: ``n`` wave frequencies (rad/s) where ``S`` ≥ ``level`` × its peak, inside the data."""
    wgrid = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Sg = S(wgrid)
    keep = wgrid[Sg >= level * Sg.max()]
    return np.linspace(keep[0], keep[-1], n)


def _sea_variance_ratio(fit: ForceFit, db: VesselDatabase, *, beta: float, speed: float, k: int,
                        filt: ShapingFilter) -> float:
    """Var(H η) / ∫ Sr(ω_e) |F_db(ω)|² dω_e: the force variance the model's own sea (the shaping filter
    ``filt``, spectrum Sr in encounter frequency) makes through the fit H, exact over all frequencies
    (Lyapunov of the sea filter in series with the fit), against what the database force of DOF ``k``
    makes with that sea over the database's frequencies (up to the fold of ω_e in following seas)."""
    if fit.zero_at_origin:
        Af, bf, ci = fit.integral_realisation()
        cf, df = ci @ Af, float(ci @ bf)
    else:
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
    jac = 1.0 - 2.0 * w_db * speed * math.cos(beta) / db.g  # dω_e/dω
    w_db = w_db[jac > 0]
    we = encounter_frequency(w_db, heading=beta, speed=speed, g=db.g)
    F = db.rao("force", omega=w_db, heading=beta, speed=speed)[:, k]
    return float(c @ X @ c / np.trapezoid(filt.spectrum(we) * np.abs(F) ** 2, we))


def _refit_band(db: VesselDatabase, *, k, dof, sign, S, Smax, Srmax, filt, beta, phi, speed, d_up, band, band_level,
                n_fit, where_dir) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The wide-band refit's grid, force and weights: (ω_e, F per unit η at the up-wave point, S/S_max + S_r/S_r,max)
    on the band where the fit sea plus the model's own sea is ≥ ``band_level``; FitError when that band folds in
    encounter frequency (following seas)."""
    U, g = speed, db.g
    wide = _band(lambda w: S(w) / Smax + filt.spectrum(encounter_frequency(w, heading=beta, speed=U, g=g))
                 * np.abs(1.0 - 2.0 * w * U * math.cos(beta) / g) / Srmax, db, band_level, n_fit)
    we_wide = encounter_frequency(wide, heading=beta, speed=U, g=g)
    if np.any(np.diff(we_wide) <= 0):
        raise FitError(f"{db.name}: the {where(dof, phi, beta, band)}{where_dir}: its refit band folds in encounter "
                       f"frequency at {U:g} m/s (following seas)", dof=dof, heading_rad=phi, band=band)
    Fw = sign * db.rao("force", omega=wide, heading=beta, speed=U)[:, k] * np.exp(-1j * wide**2 / g * d_up)
    Sw = S(wide) / Smax + filt.spectrum(we_wide) * np.abs(1.0 - 2.0 * wide * U * math.cos(beta) / g) / Srmax
    return we_wide, Fw, Sw


def _fit_dof(db: VesselDatabase, *, j, k, dof, sign, order, integ, we_fit, F, Sfit, S, Smax, Srmax, filt, beta, phi,
             speed, d_up, band, band_level, n_fit, w_scale, max_fit_error, where_dir):
    """One DOF's force fit at one order: the band fit, the wide-band refit if its out-of-band gain or a slow pole
    calls for one (module docstring), the error check.  (fit, sea-variance ratio, status, refit info or None);
    FitError naming the DOF, heading and band when it cannot be made at this order."""
    U = speed
    f = fit_force_rao(we_fit, F, Sfit, order=order, omega_scale=w_scale, dof=dof, zero_at_origin=integ)
    ratio = _sea_variance_ratio(f, db, beta=beta, speed=U, k=k, filt=filt)
    status, refit = "fitted", None
    if not (1 / REFIT_RATIO <= ratio <= REFIT_RATIO and np.abs(f.poles).min() >= SLOW_POLE * w_scale):
        # the free fit parks spare poles at a bound (a near-integrator, an out-of-band pair of ζ ~ 0.003), the more
        # so the higher its order: first the band fit again with its poles kept in [0.5, 2] × the band, ζ ≥ 0.1
        fc = fit_force_rao(we_fit, F, Sfit, order=order, omega_scale=w_scale, dof=dof, zero_at_origin=integ,
                           min_pole=0.5 * float(we_fit[0]), max_pole=2.0 * float(we_fit[-1]))
        rc = _sea_variance_ratio(fc, db, beta=beta, speed=U, k=k, filt=filt)
        if 1 / REFIT_RATIO <= rc <= REFIT_RATIO:
            f, ratio = fc, rc
    if not 1 / REFIT_RATIO <= ratio <= REFIT_RATIO or np.abs(f.poles).min() < SLOW_POLE * w_scale:
        # out-of-band gain or a near-integrator: refit weighted by the fit sea + the model's own sea
        we_wide, Fw, Sw = _refit_band(db, k=k, dof=dof, sign=sign, S=S, Smax=Smax, Srmax=Srmax, filt=filt, beta=beta,
                                      phi=phi, speed=U, d_up=d_up, band=band, band_level=band_level, n_fit=n_fit,
                                      where_dir=where_dir)
        f2 = fit_force_rao(we_wide, Fw, Sw, order=order, omega_scale=w_scale, dof=dof, min_pole=0.5 * float(we_wide[0]),
                           max_pole=2.0 * float(we_wide[-1]), zero_at_origin=integ)
        ratio2 = _sea_variance_ratio(f2, db, beta=beta, speed=U, k=k, filt=filt)
        if not 1 / REFIT_RATIO <= ratio2 <= REFIT_RATIO:
            raise FitError(
                f"{db.name}: the {where(dof, phi, beta, band)}{where_dir} has a gain outside its band: the model's own "
                f"sea makes {ratio:.3g}x the database's force variance through it, {ratio2:.3g}x after the wide-band "
                f"refit (limit {REFIT_RATIO:g}x); it cannot be modelled at force_order {order}",
                dof=dof, heading_rad=phi, band=band)
        refit = (dof, ratio, ratio2)
        f, ratio, status = f2, ratio2, "refit"
    if not f.weighted_error <= max_fit_error:
        raise FitError(f"{db.name}: the {where(dof, phi, beta, f.band)}{where_dir}: the order-{order} rational fit misses "
                       f"the database by {100 * f.weighted_error:.3g} % (spectrum-weighted), above max_fit_error "
                       f"{100 * max_fit_error:g} %", dof=dof, heading_rad=phi, band=f.band)
    return f, ratio, status, refit


def _fit_dof_force_spectrum(db: VesselDatabase, *, k, dof, sign, order, integ, we_fit, F, Sfit, S, filt, beta, phi,
                            speed, d_up, band, n_fit, w_scale, max_fit_error, where_dir):
    """One DOF's force fit at one order weighted on the force spectra of both seas over the database's frequencies
    (:mod:`shipcast.models.database.force_spectrum_fit`), for a DOF whose band fit and refit failed at every order:
    (fit, sea-variance ratio, status "force-spectrum", None), or FitError naming the DOF, heading and band when no
    weight λ gives a ratio within ``REFIT_RATIO`` with both its in-band error (the one the model carries) and its
    own weighted error (the one the fit report shows) ≤ ``max_fit_error``."""
    f, ratio, err, lam, scan = force_spectrum_fit(
        db, k=k, sign=sign, order=order, integ=integ, S=S, filt=filt, beta=beta, speed=speed, d_up=d_up,
        w_scale=w_scale, n_grid=FORCE_SPECTRUM_GRID * n_fit, dof=dof,
        ratio_of=lambda fit: _sea_variance_ratio(fit, db, beta=beta, speed=speed, k=k, filt=filt),
        in_band_error=lambda fit: band_error(fit, we_fit, F, Sfit), ratio_limit=REFIT_RATIO,
        slow_pole=SLOW_POLE * w_scale, max_error=max_fit_error)
    if f is None:
        tried = "; ".join(f"λ {lam_:g}: {r:.3g}x, {100 * e:.3g} %" for lam_, r, e in scan)
        raise FitError(f"{db.name}: the {where(dof, phi, beta, band)}{where_dir}: the order-{order} fit on the force "
                       f"spectra over all the database's frequencies gives no sea-variance ratio within "
                       f"{REFIT_RATIO:g}x with an error within max_fit_error {100 * max_fit_error:g} % (ratio, "
                       f"in-band error: {tried})", dof=dof, heading_rad=phi, band=band)
    LOG.debug("%s force fit on the force spectra, order %d: λ %g, ratio %.3g, in-band error %.3g", dof, order, lam,
              ratio, err)
    return f, ratio, "force-spectrum", None


def _fit_dof_refit_in_band(db: VesselDatabase, *, k, dof, sign, order, integ, we_fit, F, Sfit, S, Smax, Srmax, filt,
                           beta, phi, speed, d_up, band, band_level, n_fit, w_scale, max_fit_error, where_dir):
    """One DOF's wide-band refit at one order with every pole inside the refit band (ωn ≤ its top, not 2×), for a
    DOF whose band fit, refit and force-spectrum fit failed at every order: (fit, sea-variance ratio,
    "refit-in-band", None), or FitError when its ratio is outside ``REFIT_RATIO``, a pole is slower than
    ``SLOW_POLE`` × ωm, or its own weighted error or its in-band error exceeds ``max_fit_error``.

    Why: the refit (:func:`_fit_dof`) lets its poles reach 2× the top of its band, where its weights have no points.
    A force that falls off above its band while the model's sea still has energy there (the FPSO's roll in beam
    seas: |F| halves from 1.3 to 2 rad/s) leaves the fit's spare poles parked at that bound with ζ at its floor
    0.1: a resonance just above the band that the weights never see (order 8 at Tp 11 s: three pairs at 2.96
    rad/s, 5e4× the database's variance in the model's sea).  Held inside the band, they are where the weights
    constrain them; the fit is the refit's otherwise, and held to the same checks."""
    U = speed
    we_wide, Fw, Sw = _refit_band(db, k=k, dof=dof, sign=sign, S=S, Smax=Smax, Srmax=Srmax, filt=filt, beta=beta,
                                  phi=phi, speed=U, d_up=d_up, band=band, band_level=band_level, n_fit=n_fit,
                                  where_dir=where_dir)
    f = fit_force_rao(we_wide, Fw, Sw, order=order, omega_scale=w_scale, dof=dof, min_pole=0.5 * float(we_wide[0]),
                      max_pole=float(we_wide[-1]), zero_at_origin=integ)
    ratio = _sea_variance_ratio(f, db, beta=beta, speed=U, k=k, filt=filt)
    err = band_error(f, we_fit, F, Sfit)
    if not (1 / REFIT_RATIO <= ratio <= REFIT_RATIO and np.abs(f.poles).min() >= SLOW_POLE * w_scale
            and f.weighted_error <= max_fit_error and err <= max_fit_error):
        raise FitError(f"{db.name}: the {where(dof, phi, beta, band)}{where_dir}: the order-{order} wide-band refit "
                       f"with its poles inside its band gives a sea-variance ratio {ratio:.3g}x (limit "
                       f"{REFIT_RATIO:g}x), an error {100 * f.weighted_error:.3g} % (in-band {100 * err:.3g} %; "
                       f"max_fit_error {100 * max_fit_error:g} %)", dof=dof, heading_rad=phi, band=band)
    return f, ratio, "refit-in-band", None


def band_error(fit: ForceFit, we_fit: np.ndarray, F: np.ndarray, Sfit: np.ndarray) -> float:
    """√(Σ S |H(iω_e) − F|² / Σ S |F|²) of ``fit`` on the fit grid (``we_fit`` rad/s encounter, ``F`` the force per
    unit η, ``Sfit`` the fit sea): the in-band error of a fit whether it was made on the band or refitted wider."""
    return math.sqrt(float(np.sum(Sfit * np.abs(fit(we_fit) - F) ** 2) / np.sum(Sfit * np.abs(F) ** 2)))


def _choose_order(fit_one, *, we_fit, F, Sfit, force_order: int, max_force_order: int, fit_target: float,
                  fallback=None, last_resort=None):
    """(order, result of ``fit_one(order=...)``, why in words): the force fit's order by its in-band error.

    ``force_order`` first; if its in-band error (:func:`band_error`) exceeds ``fit_target``, the higher even orders
    up to ``max_force_order`` in turn, stopping at the first that meets the target, else the one with the smallest
    in-band error (a force the sea excites with notches, e.g. heave in head seas at λ ≈ L, needs more sections);
    only when none of these can be made (FitError), the lower orders, the first that can be made (fewer
    out-of-band poles).  When no order can be made and ``fallback`` (a callable like ``fit_one``, the fit on the
    force spectra: :func:`_fit_dof_force_spectrum`) is given, the same choice among its orders; a model ``fit_one``
    can make at ``force_order`` or above never reaches it; nor does one ``fallback`` can make reach ``last_resort``
    (the wide-band refit with its poles inside its band, :func:`_fit_dof_refit_in_band`), tried the same way when
    ``fallback`` makes no order.  The first FitError is raised when no order can be made.

    A band fit made only below ``force_order`` competes with the fallbacks: the one with the smaller in-band error
    is kept.  Why: the orders at and above ``force_order`` failed because the force has structure outside the band
    that those fits could not hold; the lower order passes the variance check with fewer sections but is fitted to
    the band alone, and below the band, where the model's own sea still has energy, it can be far off.  The FPSO's
    heave in beam seas at Tp 10 s: order 4, 10.4 % in band, 1.5× and 47° off the database at 0.3 rad/s, which
    breaks the hydrostatic balance of heave and pitch forces in the long waves and gives the filter a pitch there
    that it cannot observe (pitch error/σ 0.64); the force-spectrum fit at order 6, fitted on both seas' force
    spectra over every frequency, misses the band by 5.6 %."""
    failures: list[FitError] = []
    scan = partial(_scan_orders, we_fit=we_fit, F=F, Sfit=Sfit, force_order=force_order,
                   max_force_order=max_force_order, fit_target=fit_target)
    found = scan(fit_one, failures=failures)
    if fallback is not None and (found is None or found[0][1] < force_order):
        first = failures[0]
        alt, why, refusal = _fallback_order(scan, fallback, last_resort, first, "at every order" if found is None
                                            else f"at order {force_order} and above")
        if found is None:
            if alt is None:
                raise refusal from first
            return alt[1], alt[2], why
        if alt is not None and alt[0] < found[0][0]:
            return alt[1], alt[2], (f"{why}; the order-{found[0][1]} band fit, the only one that could be made, "
                                    f"misses the band by {100 * found[0][0]:.3g} %")
    if found is None:
        raise failures[0]
    (err, order, res), tried = found
    if order == force_order:
        return order, res, ""
    if order < force_order:
        return order, res, f"order {force_order} failed: {failures[0]}"
    first = (f"misses the band by {100 * tried[0][0]:.3g} % > {100 * fit_target:g} %" if tried[0][1] == force_order
             else f"failed: {failures[0]}")
    return order, res, f"order {force_order} {first}; in-band error {100 * err:.3g} %"


def _fallback_order(scan, fallback, last_resort, first: FitError, failed: str = "at every order"):
    """((in-band error, order, result) or None, why in words, FitError to raise when None): the choice of
    :func:`_choose_order` among the orders of ``fallback``, then of ``last_resort`` when ``fallback`` makes none;
    ``first`` the band fit's first failure, ``failed`` where the band fit failed (words)."""
    last: list[FitError] = []
    found = scan(fallback, failures=last)
    spectra = f"nor on the force spectra: {str(last[0]).split(': the ', 1)[-1]}" if last else ""
    if found is not None:
        err, _, _ = found[0]
        return found[0], (f"fitted on the force spectra of both seas over the database's frequencies, in-band "
                          f"error {100 * err:.3g} % (band fit and refit failed {failed}: {first})"), None
    if last_resort is None:
        return None, "", FitError(f"{first}; {spectra}", dof=first.dof, heading_rad=first.heading_rad, band=first.band)
    final: list[FitError] = []
    found = scan(last_resort, failures=final)
    if found is None:
        return None, "", FitError(f"{first}; {spectra}; nor refitted with its poles inside its band: "
                                  f"{str(final[0]).split(': the ', 1)[-1]}",
                                  dof=first.dof, heading_rad=first.heading_rad, band=first.band)
    err, _, _ = found[0]
    which = ("band fit, refit and force-spectrum fit failed at every order" if failed == "at every order" else
             f"band fit and refit failed {failed}, the force-spectrum fit at every order")
    return found[0], (f"refitted over the wide band with its poles inside it, in-band error {100 * err:.3g} % "
                      f"({which}: {first}; {spectra})"), None


def _scan_orders(fit_one, *, we_fit, F, Sfit, force_order: int, max_force_order: int, fit_target: float,
                 failures: list):
    """((in-band error, order, result) chosen, [(in-band error, order, result) tried]) by the rule of
    :func:`_choose_order`, or None when no order can be made; each order's FitError is appended to ``failures``."""
    tried = []
    ups = list(range(force_order, max(max_force_order, force_order) + 1, 2))
    for order in ups + list(range(force_order - 2, 1, -2)):
        if order < force_order and tried:
            break
        try:
            res = fit_one(order=order)
        except FitError as exc:
            LOG.debug("force fit at order %d: %s", order, exc)
            failures.append(exc)
            continue
        tried.append((band_error(res[0], we_fit, F, Sfit), order, res))
        if tried[-1][0] <= fit_target or order < force_order:
            break
    if not tried:
        return None
    return (min(tried, key=lambda t: (t[0], t[1])) if tried[-1][0] > fit_target else tried[-1]), tried
