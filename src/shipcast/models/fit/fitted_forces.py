"""Force filters fitted to the report-physics truth's exact force transfer functions (an alternative to eqs 53, 67–68).

The report's force filters are its force transfer functions (eqs 20–22, 27–31) evaluated at the
*encounter* frequency ωe.  The report-physics truth (:mod:`shipcast.truth.excitation`, eq 13) evaluates
the same functions at the *wave* frequency ω, which sets the wavelength, while the time dependence is
e^{iωe t}.  Seen from the encountered elevation η, the truth's exact transfer function is therefore

    H_exact(iωe) = F(iω(ωe)),   ω(ωe) = 2ωe / (1 + √(1 + 4ωe U cos φ / g))   (eq 42),

and the model's F(iωe) misses it: in head seas at 21 ft/s the heave force at the spectral peak is
2.39 times too small (notes/validation_truth.md).  This module fits, per DOF, a proper rational H(s) of
order :data:`FORCE_ORDER` driven by η to H_exact (:func:`shipcast.models.rational_fit.fit_force_rao`:
stable sections, variable projection), the database model's method applied to the truth's own functions:

* band: the encounter frequencies where the exact Bretschneider encounter spectrum is at least 10⁻⁴ of its
  peak below the peak and 10⁻² above it (:func:`shipcast.sea.rational_spectrum.encounter_band`), so the
  DD-963's roll resonance (about 1.6·10⁻³ of the peak at 45°) is inside it;
* weight of DOF j: S_e(ωe) |X_j(ωe)|² / |H_exact,j(ωe)|², with X = Z(ωe)⁻¹ H_exact the linear ship's
  motion (:func:`shipcast.models.ship_matrices`): the squared relative force error counted where the
  motion spectrum is, so the resonances of lightly damped roll and of sway/yaw (no restoring) weigh in;
* sway and yaw have no restoring, and the ship block takes their integrated force: those fits have a
  zero at s = 0 (their forces vanish as ω → 0) and are realised as ∫F (``integral_realisation``).

Only head to beam seas (cos φ ≥ 0 or zero speed): in following seas ωe(ω) folds and one ωe has several
wave frequencies, so no single transfer function of ωe exists; :class:`ModelParameterError` says so.
Pure math (numpy/scipy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...hydro.dd963 import DD963, load_dd963
from ...sea.rational_spectrum import encounter_band, exact_encounter_density
from ..dd963.forces import force_rao
from ..dd963.hydro import ship_matrices
from ..dd963.params import ModelParameterError
from .rational_fit import ForceFit, fit_force_rao

__all__ = ["FORCE_MODELS", "FORCE_ORDER", "FittedForces", "fitted_forces", "exact_force_transfer"]

#: the force models a filter may name ([filter] forces)
FORCE_MODELS = ("report", "fitted")
#: order of each DOF's fitted force filter (4: spectrum-weighted errors ≤ 1 % at the nominal conditions)
FORCE_ORDER = 4
_N_FIT = 300
_NO_RESTORING = ("sway", "yaw")
_GROUP_FORCES = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw"),
                 "five-dof": ("sway", "heave", "roll", "pitch", "yaw")}


def _wave_frequency(omega_e: np.ndarray, c: float) -> np.ndarray:
    """ω ≥ 0 with ω + cω² = ωe (c = U cos φ / g ≥ 0), eq (42) without cancellation at c → 0."""
    return 2.0 * omega_e / (1.0 + np.sqrt(1.0 + 4.0 * c * omega_e))


def _check_heading(speed: float, heading: float) -> float:
    c = speed * math.cos(heading)
    if c < -1e-12:
        raise ModelParameterError(f"forces 'fitted': the fitted force filters cover head to beam seas (U cos(heading) "
                                  f">= 0), got speed {speed:g} m/s, heading {heading:.4g} rad: in following seas the "
                                  "encounter frequency folds; use forces 'report'")
    return max(c, 0.0)


def exact_force_transfer(group: str, omega_e, *, speed: float, heading: float, wm: float, nmp_zeros: bool = True,
                         data: DD963 | None = None) -> np.ndarray:
    """The report-physics truth's force per unit η at encounter frequencies ``omega_e`` rad/s: (len, ndof) complex.

    The report's transfer functions at the wave frequency of each ωe (module docstring); columns in the
    order of ``shipcast.models.force_rao(group, …)``, N/m or N·m/m.  Head to beam seas only."""
    d = load_dd963() if data is None else data
    c = _check_heading(speed, heading) / d.g
    we = np.atleast_1d(np.asarray(omega_e, dtype=float))
    return force_rao(group, _wave_frequency(we, c), speed=speed, heading=heading, wm=wm, nmp_zeros=nmp_zeros, data=d)


@dataclass(frozen=True)
class FittedForces:
    """The fitted force filters of a group: ż = A z + b η over the force states, for each DOF the force
    F_j = ``rows[j]`` · [z, η] (N or N·m) and, for sway and yaw, ∫F_j = ``int_rows[j]`` · [z, η] (N·s, N·m·s).

    ``dofs`` the group's force DOFs, ``fits`` their :class:`ForceFit` (errors, poles), ``slices`` each DOF's
    states within z, ``band`` (lo, hi) rad/s the fit band in encounter frequency."""

    dofs: tuple[str, ...]
    fits: dict
    A: np.ndarray
    b: np.ndarray
    rows: dict
    int_rows: dict
    slices: dict
    band: tuple[float, float]

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def state_names(self) -> list[str]:
        return [f"force.{d}.z{i + 1}" for d in self.dofs for i in range(self.slices[d].stop - self.slices[d].start)]

    def transfer(self, omega_e) -> np.ndarray:
        """The realised filters' F/η at s = iωe: (len, ndof) complex (from A, b and the rows)."""
        we = np.atleast_1d(np.asarray(omega_e, dtype=float))
        n = self.n_states
        rhs = np.broadcast_to(self.b, (we.size, n))[:, :, None]
        Z = np.linalg.solve(1j * we[:, None, None] * np.eye(n)[None] - self.A[None], rhs)[:, :, 0]
        return np.stack([Z @ self.rows[d][:n] + self.rows[d][n] for d in self.dofs], axis=1)

    def summary(self) -> dict:
        """JSON-able fit report: per DOF order, spectrum-weighted error and largest relative error in the band."""
        return {d: {"order": f.order, "weighted_error": f.weighted_error, "max_rel_error": f.max_rel_error}
                for d, f in self.fits.items()} | {"band_rad_s": list(self.band)}


def _subgroups(group: str) -> list[tuple[str, tuple[str, ...]]]:
    out = []
    if group in ("heave-pitch", "five-dof"):
        out.append(("heave-pitch", ("heave", "pitch")))
    if group in ("sway-roll-yaw", "five-dof"):
        out.append(("sway-roll-yaw", ("sway", "roll", "yaw")))
    return out


def fitted_forces(group: str, *, speed: float, heading: float, wm: float, nmp_zeros: bool = True,
                  order: int = FORCE_ORDER, data: DD963 | None = None) -> FittedForces:
    """Fit the group's force filters to :func:`exact_force_transfer` (module docstring).

    ``speed`` m/s, ``heading`` rad (0 = head seas), ``wm`` rad/s (the sea that weights the fit and the
    all-pass of the five-DOF lateral forces), ``order`` even, 2 … 12 per DOF."""
    d = load_dd963() if data is None else data
    c = _check_heading(speed, heading)
    alpha = c * wm / d.g
    u_lo, u_pk, u_hi = encounter_band(alpha)
    we = wm * np.linspace(u_lo, u_hi, _N_FIT)
    S = exact_encounter_density(we / wm, alpha)
    H = exact_force_transfer(group, we, speed=speed, heading=heading, wm=wm, nmp_zeros=nmp_zeros, data=d)
    cols = _GROUP_FORCES[group]
    fits: dict[str, ForceFit] = {}
    for sub, dofs in _subgroups(group):
        mats = ship_matrices(sub, speed=speed, heading=heading, data=d)
        Hs = H[:, [cols.index(x) for x in dofs]]
        Z = mats.C[None] + 1j * we[:, None, None] * mats.B[None] - (we**2)[:, None, None] * mats.total_inertia[None]
        X = np.linalg.solve(Z, Hs[:, :, None])[:, :, 0]
        for j, dof in enumerate(dofs):
            weight = S * np.abs(X[:, j]) ** 2 / np.maximum(np.abs(Hs[:, j]) ** 2, 1e-300)
            fits[dof] = fit_force_rao(we, Hs[:, j], weight / weight.max(), order=order, omega_scale=u_pk * wm,
                                      dof=dof, zero_at_origin=dof in _NO_RESTORING, min_pole=0.5 * float(we[0]))
    dofs = tuple(x for x in cols if x in fits)
    n = order * len(dofs)
    A = np.zeros((n, n))
    b = np.zeros(n)
    rows, int_rows, slices = {}, {}, {}
    for k, dof in enumerate(dofs):
        sl = slice(k * order, (k + 1) * order)
        slices[dof] = sl
        f = fits[dof]
        r = np.zeros(n + 1)  # over [z, η]
        if f.zero_at_origin:  # ∫F = c·z, F = c·(A z + b η)
            Ak, bk, ck = f.integral_realisation()
            ri = np.zeros(n + 1)
            ri[sl] = ck
            int_rows[dof] = ri
            r[sl] = ck @ Ak
            r[n] = float(ck @ bk)
        else:
            Ak, bk, ck, dk = f.realisation()
            r[sl] = ck
            r[n] = dk
        A[sl, sl] = Ak
        b[sl] = bk
        rows[dof] = r
    return FittedForces(dofs=dofs, fits=fits, A=A, b=b, rows=rows, int_rows=int_rows, slices=slices,
                        band=(float(we[0]), float(we[-1])))
