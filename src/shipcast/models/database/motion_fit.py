"""Pitch's force refitted by its effect on the motion, so that the heave fit's errors do not leak into pitch.

Each force of the database model is fitted on its own (:mod:`shipcast.models.database.force_fit`), weighted by
the sea over its band.  The model's pitch is then θ = Y_55 F̂_5 + Σ_i Y_5i F̂_i (Y = Z⁻¹ the model's own ship,
Z = −ω²M + iω(B + K(iω)) + C), and in long waves, where the real sea has no energy but the model's own rational
sea still has, the heave term dominates it: F_3 → C_33 η and F_5 → C_53 η cancel in the real pitch to within
C_55 θ, and a heave fit free below its band (the MSS tanker in beam seas at Tp 8 s: 8.7 × the database's force at
0.1 rad/s) breaks that balance by hundreds of times the real long-wave pitch.  The filter then believes in a pitch
it cannot observe, and its σ is ~1.35 × its error.

:func:`compensated_pitch_fit` refits pitch's force to the target

    T_5(ω) = F_5 + Σ_{i≠5} (Y_5i / Y_55)(F_i − F̂_i),

with which the model's pitch Y_55 T_5 + Σ Y_5i F̂_i is the database's exactly, whatever the other fits' errors.
The fit runs over all the database's frequencies (as :mod:`shipcast.models.database.force_spectrum_fit`) and a
tail to ``TAIL`` × their top, where the database force is taken as 0 (unconstrained there, a fit parks a lightly
damped resonance at its pole bound, which the model's own sea still excites), weighted
by the *motion* error each sea makes, |Y_55|² (λ S / ∫ S |X_5|² + S_r / ∫ S_r |X_5|²), X_5 the database's pitch
(S the fit sea, S_r the model's own): relative pitch errors in both seas.  The heave motion changes by
Y_35 ΔF̂_5 ≈ −Y_35 Y_53/Y_55 × the heave fit's error: second order in the coupling.

**Off by default** (``build_database_model``'s ``pitch_refit``).  The refit makes the model's pitch exact, but in the
band the model's pitch per heave then carries the heave fit's error, which pitch's own fit partly shares.  Where
pitch is inferred through heave that ratio is what the filter uses.  On the FPSO in beam seas at Tp 12 s the
refit's actual pitch error at 0.5-0.7 rad/s doubles and error/σ goes from 1.11 to 1.40 on the frequency-domain
truth (runs 1.25 / 1.35); on the tanker at Tp 10 s it goes from 0.73 to 0.97.  No rule tried (a target that keeps
the database's pitch per heave; one that compensates only outside the band) holds both (notes/third_wave.md).

The orders are tried from pitch's own fit's up; the first whose pitch errors are smaller in both seas than those of
pitch's own fit (measured against the same target), with no pole slower than the fits' limit, is kept, so the
refit adds no states where none are needed; when no order is, the force fit stands.  Pure math.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...hydro.database import VesselDatabase
from ...hydro.frequency_domain import encounter_frequency
from ...sea.shaping import ShapingFilter
from ..fit.rational_fit import ForceFit, fit_force_rao

__all__ = ["ship_admittance", "compensated_pitch_fit", "Compensation", "MOTION_LAMBDA"]

#: the weight λ of the fit sea's relative pitch error against the model sea's (module docstring): the fit sea's
#: band is where the model is scored, so it counts 4 ×; the tanker's beam-sea fits at Tp 8-10 s give the same
#: errors within 0.1 % for λ 1-16
MOTION_LAMBDA = 4.0
#: the fit's tail runs from the top of the data to this × it, with the database force taken as 0 there
TAIL = 3.0


@dataclass(frozen=True)
class Compensation:
    """The outcome of :func:`compensated_pitch_fit`: ``fit`` (None when pitch's own fit is kept); the relative
    pitch-motion errors in the fit sea's band and in the model's own sea over all frequencies, of pitch's own fit
    (``before``) and of the refit (``after``), both against the target; ``band_error`` the refit's in-band error
    against the target relative to the database force (what the model carries as its fit error); ``ratio`` the
    model's pitch variance in its own sea over the database's; ``order``."""

    fit: ForceFit | None
    before: tuple[float, float]
    after: tuple[float, float]
    band_error: float
    ratio: float
    order: int


def ship_admittance(omega: np.ndarray, *, Mt: np.ndarray, Bt: np.ndarray, Ct: np.ndarray,
                    memory=None) -> np.ndarray:
    """Y(iω) = Z⁻¹, Z = −ω² Mt + iω (Bt + K(iω)) + Ct, (n, d, d) complex at ``omega`` (n,) rad/s (encounter): the
    model's own ship block in report axes; ``memory(omega)`` (n, d, d) the radiation memory K(iω) in the same
    axes, or None (constant coefficients)."""
    w = np.asarray(omega, dtype=float)
    Z = -(w**2)[:, None, None] * Mt[None] + 1j * w[:, None, None] * Bt[None] + Ct[None]
    if memory is not None:
        Z = Z + 1j * w[:, None, None] * memory(w)
    return np.linalg.inv(Z)


def compensated_pitch_fit(db: VesselDatabase, *, jp: int, fits: dict, idx, sgn, admittance, beta: float,
                          speed: float, d_up: float, S, filt: ShapingFilter, w_scale: float, n_grid: int,
                          we_fit: np.ndarray, wfit: np.ndarray, Sfit: np.ndarray, orders, slow_pole: float,
                          dof: str = "pitch") -> Compensation:
    """Refit model DOF ``jp`` (pitch) to compensate the other DOFs' ``fits`` ({model DOF index: ForceFit}) by
    its motion (module docstring); ``idx``/``sgn`` the model's database DOFs and report-axes signs,
    ``admittance(ω_e)`` the model's Y (:func:`ship_admittance`), ``beta`` rad the database heading, ``speed`` m/s,
    ``d_up`` m the up-wave offset of η, ``S`` the fit sea (callable of ω), ``filt`` the model's own sea,
    ``w_scale`` rad/s the fits' frequency scale, ``n_grid`` points over the database's frequencies, ``we_fit`` /
    ``wfit`` / ``Sfit`` the band grid (encounter, wave frequencies) and its sea, ``orders`` the orders tried,
    ``slow_pole`` rad/s the slowest pole accepted."""
    g = db.g

    top = float(db.freqs[-1])

    def on(w):
        """(ω_e, F (n, d) per unit η at the up-wave point, target T (n,), X_p (n,), Y_pp (n,)) at wave freqs w;
        above the data F = 0 (the short waves' forces decay as e^{−k T})."""
        we = encounter_frequency(w, heading=beta, speed=speed, g=g)
        F = np.zeros((w.size, len(idx)), dtype=complex)
        inside = w <= top
        F[inside] = (sgn * db.rao("force", omega=w[inside], heading=beta, speed=speed)[:, idx]
                     * np.exp(-1j * w[inside] ** 2 / g * d_up)[:, None])
        Fh = np.zeros_like(F)
        for j, f in fits.items():
            Fh[:, j] = f(we)
        Y = admittance(we)
        T = F[:, jp] + sum(Y[:, jp, i] / Y[:, jp, jp] * (F[:, i] - Fh[:, i]) for i in range(F.shape[1]) if i != jp)
        return we, F, T, np.einsum("wj,wj->w", Y[:, jp, :], F), Y[:, jp, jp]

    # the data's grid, then a tail above it to TAIL × its top where the target is the other fits' own pitch: the
    # fit is constrained where the model's own sea still has energy (unconstrained, a fit parks a resonance there)
    w = np.concatenate([np.linspace(db.freqs[0], top, int(n_grid)),
                        np.linspace(top, TAIL * top, int(n_grid) // 4 + 1)[1:]])
    jac = 1.0 - 2.0 * w * speed * math.cos(beta) / g  # dω_e/dω
    w, jac = w[jac > 0], jac[jac > 0]
    we, F, T, X, Ypp = on(w)
    Sw, Srw = S(w), filt.spectrum(we) * jac
    band = Sw >= 0.01 * float(Sw.max())

    def errors(H):
        e = np.abs(Ypp * (H - T)) ** 2
        return (math.sqrt(float(np.sum((Sw * e)[band]) / np.sum((Sw * np.abs(X) ** 2)[band]))),
                math.sqrt(float(np.sum(Srw * e) / np.sum(Srw * np.abs(X) ** 2))))

    own = fits[jp]
    before = errors(own(we))
    wts = (MOTION_LAMBDA * Sw / float(np.sum(Sw * np.abs(X) ** 2)) + Srw / float(np.sum(Srw * np.abs(X) ** 2)))
    wts = wts * np.abs(Ypp) ** 2
    wts = wts / float(np.max(wts))  # the optimiser's tolerances are relative to a cost of order one
    we_top = float(encounter_frequency(top, heading=beta, speed=speed, g=g))
    best = None
    for order in orders:
        f = fit_force_rao(we, T, wts, order=order, omega_scale=w_scale, dof=dof, min_pole=0.5 * float(we[0]),
                          max_pole=2.0 * we_top, zero_at_origin=own.zero_at_origin)
        if float(np.abs(f.poles).min()) < slow_pole:
            continue
        e = errors(f(we))
        if best is None or sum(e) < sum(best[1]):
            best = (f, e)
        if e[0] <= before[0] and e[1] <= before[1]:
            best = (f, e)  # the first order better in both seas: no more states than it takes
            break
    if best is None or not (best[1][0] <= before[0] and best[1][1] <= before[1]):
        return Compensation(fit=None, before=before, after=before if best is None else best[1],
                            band_error=float("nan"), ratio=float("nan"), order=own.order)
    f, after = best
    # the refit's in-band error on the band grid, against the target, relative to the database force
    _, Fb, Tb, _, _ = on(wfit)
    eb = math.sqrt(float(np.sum(Sfit * np.abs(f(we_fit) - Tb) ** 2) / np.sum(Sfit * np.abs(Fb[:, jp]) ** 2)))
    Xm = X + Ypp * (f(we) - T)  # the model's pitch with the refit (exact up to it)
    ratio = float(np.sum(Srw * np.abs(Xm) ** 2) / np.sum(Srw * np.abs(X) ** 2))
    return Compensation(fit=f, before=before, after=after, band_error=eb, ratio=ratio, order=f.order)
