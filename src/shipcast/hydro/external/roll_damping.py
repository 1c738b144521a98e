"""External (viscous, bilge-keel) roll damping given as a fraction of critical: ``[vessel] roll_damping_ratio``.

A potential-flow database carries the radiation (wave-making) damping only; a ship's roll is damped mostly by
viscous effects (bilge keels, hull friction, eddies) that a BEM solver does not see.  A database with potential
damping only rolls at a damping ratio of a few thousandths in beam seas, an order of magnitude below a real hull's
(about 0.05 for a large tanker with bilge keels, e.g. MSS's tanker of FPSO size: 1.56e9 N m s).

``with_roll_damping(db, ratio)`` adds a constant linear B_44 to the database's viscous damping Bv (every speed and
frequency), sized so that the roll resonance's damping ratio (:func:`shipcast.hydro.frequency_domain.resonances`:
ζ = φᵀ(B + Bv)φ / (2 ω_n φᵀ(M + A(ω_n))φ) on the coupled sway-roll-yaw mode φ, φ_roll = 1) rises by ``ratio``:

    B_44,ext = 2 ζ_ext ω_n φᵀ(M + A(ω_n))φ / φ_roll²    (N m s / rad)

ω_n does not depend on the damping, so the added ratio is exact.  The Cummins truth and the filter model both take
Bv from the database, so the two see the same damping.  Pure math: no I/O.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..database import VesselDatabase, VesselDataError
from ..frequency_domain import resonances

__all__ = ["POTENTIAL_ONLY_ROLL_ZETA", "MAX_ROLL_DAMPING_RATIO", "check_roll_damping_ratio", "roll_resonance",
           "external_roll_damping", "with_roll_damping"]

#: a roll damping ratio below this (-) is potential (wave-making) damping only: ``vessel info`` warns
POTENTIAL_ONLY_ROLL_ZETA = 0.01
#: the largest ``roll_damping_ratio`` accepted (-): critical damping; a ship's viscous roll damping is 0.02-0.2
MAX_ROLL_DAMPING_RATIO = 1.0

_ROLL = 3


def check_roll_damping_ratio(value, *, where: str = "vessel.roll_damping_ratio") -> float:
    """``value`` as a float in [0, 1) (a fraction of critical, -); VesselDataError naming ``where`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise VesselDataError(f"{where}: expected a number (a fraction of critical roll damping, e.g. 0.05), "
                              f"got {value!r}")
    if not 0.0 <= value < MAX_ROLL_DAMPING_RATIO:
        raise VesselDataError(f"{where}: must be >= 0 and < {MAX_ROLL_DAMPING_RATIO:g} (critical), got {value!r}; "
                              "a ship's viscous roll damping is 0.02-0.2 of critical")
    return float(value)


def roll_resonance(db: VesselDatabase, *, speed: float = 0.0):
    """The roll resonance (:class:`~shipcast.hydro.frequency_domain.Resonance`) of ``db`` at ``speed`` (m/s), with
    the Bv of the Cummins truth (the database's at its lowest frequency); None when roll has no restoring or no
    resonance within the data frequencies."""
    db.require("added_mass", "damping", "restoring")
    Bv = db.matrices(omega=[db.freqs[0]], speed=speed)["Bv"][0]
    found = [r for r in resonances(db, Bv=Bv, speed=speed, dofs=(_ROLL,), zeta_max=10.0) if r.dof == _ROLL]
    return found[0] if found else None


def external_roll_damping(db: VesselDatabase, ratio: float, *, speed: float = 0.0,
                          where: str = "vessel.roll_damping_ratio") -> float:
    """B_44,ext (N m s/rad) that raises ``db``'s roll damping ratio by ``ratio`` (-) at ``speed`` (m/s; module doc);
    VesselDataError naming ``where`` when the database has no roll resonance to size it by."""
    ratio = check_roll_damping_ratio(ratio, where=where)
    r = roll_resonance(db, speed=speed)
    if r is None:
        raise VesselDataError(f"{where}: {db.name} has no roll resonance within its frequencies "
                              f"({db.freqs[0]:.3g}-{db.freqs[-1]:.3g} rad/s) to size a fraction of critical by")
    return 2.0 * ratio * r.omega_n * r.inertia / r.mode[_ROLL] ** 2


def with_roll_damping(db: VesselDatabase, ratio: float, *, where: str = "vessel.roll_damping_ratio") -> VesselDatabase:
    """``db`` with the linear B_44,ext of ``ratio`` (:func:`external_roll_damping`, sized at each speed) added to
    its viscous damping Bv at every frequency; ``ratio`` 0 returns ``db`` itself.  ``db`` is not changed."""
    ratio = check_roll_damping_ratio(ratio, where=where)
    if ratio == 0.0:
        return db
    nu, nw = len(np.atleast_1d(db.velocities)), db.freqs.size
    Bv = np.zeros((nu, nw, 6, 6)) if db.viscous_damping is None else np.array(db.viscous_damping, dtype=float)
    b = [external_roll_damping(db, ratio, speed=float(u), where=where) for u in np.atleast_1d(db.velocities)]
    for iu, b44 in enumerate(b):
        Bv[iu, :, _ROLL, _ROLL] += b44
    note = (f"external roll damping {ratio:g} of critical added to Bv: B_44 "
            + ", ".join(f"{x:.4g}" for x in b) + " N m s/rad (roll_damping_ratio)")
    return dataclasses.replace(db, viscous_damping=Bv, notes=(*db.notes, note))
