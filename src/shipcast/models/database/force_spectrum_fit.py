"""The last resort of a force fit: weighted on the *force* spectra of both seas over all of the database's frequencies.

The band fit of :func:`shipcast.models.database.database_model.build_database_model` weights |H − F|² by the fit
sea S(ω) over its band, and its wide-band refit by S/S_max + S_r/S_r,max (S_r the model's own rational sea) over
the band where that sum is ≥ ``band_level``.  Both choose band and weights on the *wave* spectra, but the check
they must pass, the sea-variance ratio Var(H η)/Var(F η) in the model's sea, is one of the *force*, S_r |F|².  A
force that cancels at the sea's peak and is large away from it (the heave of a long hull in head seas: a notch
near λ ≈ L, ρ g A_wp as ω → 0) has most of S_r |F|² where both wave weights are small, or outside the refit band
altogether; a fit free there can put its out-of-band poles where they make many times the database's variance.

This fit (:func:`force_spectrum_fit`) is tried only when the band fit and its refit have failed at every order.
It fits over the whole frequency range of the database (where Var(F η) of the ratio is measured, so no part of
it is unconstrained) with the weights

    w(ω) = λ S(ω) / ∫ S |F|² dω  +  S_r(ω_e) |dω_e/dω| / ∫ S_r |F|² dω_e,

each sea's force-error variance over its force variance, so that Σ w |H − F|² = λ e_S² + e_r²: e_S the relative
in-band error the model carries as uncertainty, e_r the relative force error in the model's own sea, which bounds
the ratio (|√ratio − 1| ≤ e_r, the triangle inequality for the L²(S_r) norm).  λ trades one against the other;
it is scanned over ``LAMBDAS`` and the fit of the smallest in-band error whose ratio is within the limit is kept.
The ratio and the in-band error are measured, never assumed: a fit that passes here passes the same checks as any.
Pure math.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ...hydro.database import VesselDatabase
from ...hydro.frequency_domain import encounter_frequency
from ...sea.shaping import ShapingFilter
from ..fit.rational_fit import ForceFit, fit_force_rao

__all__ = ["force_spectrum_fit", "LAMBDAS"]

#: the weights λ of the fit sea's relative error against the model sea's (module docstring): powers of 2 from the
#: model sea's force alone (λ = 1: both errors count alike) to the fit sea's nearly alone
LAMBDAS = tuple(2.0**p for p in range(0, 9))


def force_spectrum_fit(db: VesselDatabase, *, k: int, sign: float, order: int, integ: bool, S, filt: ShapingFilter,
                       beta: float, speed: float, d_up: float, w_scale: float, n_grid: int,
                       ratio_of: Callable[[ForceFit], float], in_band_error: Callable[[ForceFit], float],
                       ratio_limit: float, slow_pole: float, max_error: float, dof: str = ""
                       ) -> tuple[ForceFit | None, float, float, float, list[tuple[float, float, float]]]:
    """(fit or None, its sea-variance ratio, its in-band error, its λ, [(λ, ratio, in-band error), …] of every λ).

    ``k`` the database DOF, ``sign`` its report-axes sign, ``order`` the fit's order, ``integ`` H(0) = 0 imposed
    (a DOF without restoring), ``S`` the fit sea (callable of ω rad/s, m²·s/rad), ``filt`` the model's own sea,
    ``beta`` the database heading (rad), ``speed`` m/s, ``d_up`` m the up-wave offset of η (the force is per unit
    η there, as the band fit's), ``w_scale`` rad/s the fit's frequency scale, ``n_grid`` points of the uniform
    grid over the database's frequencies (where dω_e/dω > 0), ``ratio_of(fit)`` the sea-variance ratio,
    ``in_band_error(fit)`` the error on the band fit's own grid and sea, ``ratio_limit`` the ratio's limit,
    ``slow_pole`` rad/s the slowest pole accepted, ``max_error`` the largest error accepted: a fit passes when
    1/limit ≤ ratio ≤ limit, no pole is slower, and both its in-band error and its own weighted error (on this grid,
    these weights: what the fit report shows) are ≤ ``max_error``.  Of those that pass, the smallest in-band error;
    None when no λ passes.
    """
    g = db.g
    w = np.linspace(db.freqs[0], db.freqs[-1], int(n_grid))
    jac = 1.0 - 2.0 * w * speed * math.cos(beta) / g  # dω_e/dω
    w = w[jac > 0]
    jac = jac[jac > 0]
    we = encounter_frequency(w, heading=beta, speed=speed, g=g)
    F = sign * db.rao("force", omega=w, heading=beta, speed=speed)[:, k] * np.exp(-1j * w**2 / g * d_up)
    F2 = np.abs(F) ** 2
    Sw = S(w)
    Srw = filt.spectrum(we) * jac
    # the grid is uniform in ω, so sums stand for the integrals up to the common Δω
    w_fit = Sw / float(np.sum(Sw * F2))
    w_own = Srw / float(np.sum(Srw * F2))
    best, scan = None, []
    for lam in LAMBDAS:
        wts = lam * w_fit + w_own
        # scaled to a largest weight of 1: the same minimiser, but the optimiser's tolerances are relative to a cost
        # of order one (unscaled, ~1e-16 for a force of 1e7 N/m, least_squares stopped at its starting poles)
        wts = wts / float(np.max(wts))
        f = fit_force_rao(we, F, wts, order=order, omega_scale=w_scale, dof=dof,
                          min_pole=0.5 * float(we[0]), max_pole=2.0 * float(we[-1]), zero_at_origin=integ)
        r, e = ratio_of(f), in_band_error(f)
        scan.append((lam, r, e))
        ok = (1.0 / ratio_limit <= r <= ratio_limit and float(np.abs(f.poles).min()) >= slow_pole
              and e <= max_error and f.weighted_error <= max_error)
        if ok and (best is None or e < best[2]):
            best = (f, r, e, lam)
    if best is None:
        return None, float("nan"), float("nan"), float("nan"), scan
    return (*best, scan)
