"""The figures a naval architect checks first on a vessel database: metacentric heights, natural periods and
damping ratios of heave, roll and pitch, the frequency range.

* GM_T = C_44 / (m g), GM_L = C_55 / (m g) (m): the hydrostatic restoring of the database about its reference
  point, C_44 = ρ g ∇ GM_T with ρ∇ = m (Fossen's G matrix; free-surface corrections are whatever the file
  put in C).
* Natural frequency ω_n, period T_n = 2π/ω_n and damping ratio ζ of the coupled mode each DOF dominates:
  :func:`shipcast.hydro.frequency_domain.resonances` (ω_n where λ((M + A(ω))⁻¹C) = ω², ζ = modal
  (B + Bv)/(2 ω_n modal inertia)), here without its light-damping filter (every ζ < 10).  A mode whose ω_n
  is outside the database's frequencies has none (reported as such).
* The roll damping ratio again, with a warning below ``POTENTIAL_ONLY_ROLL_ZETA`` (potential damping only: a
  database without viscous roll damping, which ``[vessel] roll_damping_ratio`` adds, ``hydro.external.roll_damping``).
Pure math: no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from .database import DOFS, VesselDatabase
from .frequency_domain import resonances
from .external.roll_damping import POTENTIAL_ONLY_ROLL_ZETA

__all__ = ["seakeeping_summary"]

_NATURAL_DOFS = (2, 3, 4)


def seakeeping_summary(db: VesselDatabase, *, Bv: np.ndarray | None = None, speed: float = 0.0) -> dict:
    """GM_T, GM_L (m), the natural periods and damping ratios of heave, roll and pitch and the frequency
    range of ``db`` at ``speed`` (m/s), as plain JSON-able values.  ``Bv`` (6, 6): the viscous damping
    (default the database's at its lowest frequency, the Cummins truth's constant matrix)."""
    db.require("added_mass", "damping", "restoring")
    iu = db.speed_index(speed)
    if Bv is None:
        Bv = db.matrices(omega=[db.freqs[0]], speed=speed)["Bv"][0]
    C = db.restoring[iu]
    mg = db.mass * db.g
    out = {"GM_T_m": float(C[3, 3] / mg), "GM_L_m": float(C[4, 4] / mg),
           "freqs_rad_s": [float(db.freqs[0]), float(db.freqs[-1])],
           "periods_s": [float(2 * math.pi / db.freqs[-1]), float(2 * math.pi / db.freqs[0])],
           "natural": {}}
    found = {r.dof: r for r in sorted(resonances(db, Bv=Bv, speed=speed, dofs=_NATURAL_DOFS, zeta_max=10.0),
                                      key=lambda r: -r.omega_n)}
    for k in _NATURAL_DOFS:
        r = found.get(k)
        out["natural"][DOFS[k]] = None if r is None else {
            "omega_n_rad_s": float(r.omega_n), "period_s": float(2 * math.pi / r.omega_n), "zeta": float(r.zeta)}
    roll = out["natural"]["roll"]
    out["roll_damping_ratio"] = None if roll is None else roll["zeta"]
    #: potential (wave-making) roll damping only: the hull will roll far more than a real one in beam seas
    out["roll_potential_damping_only"] = roll is not None and roll["zeta"] < POTENTIAL_ONLY_ROLL_ZETA
    return out


def summary_lines(s: dict) -> list[str]:
    """``seakeeping_summary``'s dict as lines of text."""
    lo, hi = s["freqs_rad_s"]
    lines = [f"  GM_T {s['GM_T_m']:.3f} m, GM_L {s['GM_L_m']:.1f} m (C44, C55 / m g)",
             f"  frequency range {lo:.3g}-{hi:.3g} rad/s (periods {s['periods_s'][0]:.2f}-{s['periods_s'][1]:.1f} s)",
             "  natural periods (coupled modes, with the constant viscous Bv):"]
    for d, r in s["natural"].items():
        lines.append(f"    {d:<6s} none within the data frequencies" if r is None else
                     f"    {d:<6s} T_n {r['period_s']:6.2f} s (omega_n {r['omega_n_rad_s']:.4f} rad/s), "
                     f"zeta {r['zeta']:.4f}")
    if s.get("roll_damping_ratio") is not None:
        lines.append(f"  roll damping ratio {s['roll_damping_ratio']:.4f} of critical (potential B_44 + Bv)")
    if s.get("roll_potential_damping_only"):
        lines.append(f"  warning: roll damping ratio {s['roll_damping_ratio']:.4f} < {POTENTIAL_ONLY_ROLL_ZETA:g}: "
                     "potential (wave-making) damping only, the hull will over-roll in beam seas; give the viscous "
                     "(bilge-keel) damping in a vessel file as [vessel] roll_damping_ratio (a ship's is 0.02-0.2)")
    return lines


__all__.append("summary_lines")
