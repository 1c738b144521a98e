"""A station-keeping system (mooring or dynamic positioning) as linear restoring and damping on the
horizontal DOFs of a frequency-domain database.

Why: a free-floating hull at zero speed has no restoring in surge, sway and yaw, and its first-order wave
force RAOs do not vanish at low frequency, so a Cummins truth from rest drifts freely there (the S-175 in
bow-quartering JONSWAP Hs 5 m: sway mean 51 m and yaw mean −0.56 rad after 1200 s) while a filter model
with forces fitted H(0) = 0 cannot follow it.  A real ship at zero speed is moored or on DP; the usual
model in DP and mooring studies is a spring–damper on the horizontal DOFs with a natural period far
above the wave periods (100–200 s), leaving the wave-frequency motions nearly free.  The defaults are a
DP system's position loops as a DP engineer tunes them: bandwidth period 100 s in surge, sway and yaw and
critical damping (ζ = 1).  Both the Cummins truth
and the filter model are given the *same* matrices (:func:`with_station_keeping`), so they agree at low
frequency.

For each DOF i of ``dofs`` (uncoupled, in the database's b axes about its reference point):

    C_sk[i, i] = m_i ω_n²,    B_sk[i, i] = 2 ζ m_i ω_n,    ω_n = 2π / period_s,
    m_i = M_RB[i, i] + A[i, i](ω_low)

with A at the database's lowest frequency (A(0) where the file gives it).  ``B_sk`` is added to the
viscous damping Bv at every frequency and speed, ``C_sk`` to the restoring.  At a wave frequency ω the
spring is (ω_n/ω)² of the inertia (1.6 % at 100 s and 0.5 rad/s) and the damper 2ζ ω_n/ω (25 % at ζ = 1),
in quadrature with it: the wave-frequency sway and yaw change by ≈ (2ζω_n/ω)²/2 ≈ 3 % in amplitude and
~14° in phase at 0.5 rad/s, less above, and the truth and the filter carry the same change.  (A real DP's
wave filter keeps its thrust off the wave-frequency motion; this linear damper does not, which is the
conservative side for the estimator: the model it is given is the truth's.)  The slow motion that the
station keeping leaves (mean and slow-drift offsets from what the linear model does not carry) is the
filter's slow states' (:mod:`shipcast.models.low_frequency`).  Pure math: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ...units import check_number
from ..database import DOFS, VesselDatabase

__all__ = ["StationKeeping", "StationKeepingError", "station_keeping_matrices", "with_station_keeping",
           "HORIZONTAL_DOFS"]

#: the DOFs a station-keeping system holds (no hydrostatic restoring)
HORIZONTAL_DOFS = ("surge", "sway", "yaw")


class StationKeepingError(ValueError):
    """A station-keeping parameter that cannot be used; the message names it and the value."""


@dataclass(frozen=True)
class StationKeeping:
    """A mooring / DP system: natural ``period_s`` (s, > 0) and damping ratio ``damping`` (-, ≥ 0) of each
    held DOF in ``dofs`` (a subset of surge, sway, yaw)."""

    period_s: float = 100.0
    damping: float = 1.0
    dofs: tuple[str, ...] = HORIZONTAL_DOFS

    def __post_init__(self):
        check_number(self.period_s, name="station_keeping.period_s", kind="positive", unit="s",
                     error=StationKeepingError)
        check_number(self.damping, name="station_keeping.damping (a damping ratio)", kind="nonnegative",
                     error=StationKeepingError)
        if self.damping > 10:
            raise StationKeepingError(f"station_keeping.damping is a damping ratio (-), got {self.damping!r}")
        dofs = tuple(self.dofs)
        bad = [d for d in dofs if d not in HORIZONTAL_DOFS]
        if bad or not dofs or len(set(dofs)) != len(dofs):
            raise StationKeepingError(f"station_keeping.dofs must be distinct names among "
                                      f"{', '.join(HORIZONTAL_DOFS)}, got {list(dofs)!r}")
        object.__setattr__(self, "period_s", float(self.period_s))
        object.__setattr__(self, "damping", float(self.damping))
        object.__setattr__(self, "dofs", dofs)

    @property
    def omega_n(self) -> float:
        """Natural frequency ω_n = 2π / period_s, rad/s."""
        return 2.0 * math.pi / self.period_s

    def to_dict(self) -> dict:
        return {"period_s": self.period_s, "damping": self.damping, "dofs": list(self.dofs)}


def station_keeping_matrices(db: VesselDatabase, sk: StationKeeping, *, speed: float = 0.0
                             ) -> tuple[np.ndarray, np.ndarray]:
    """(C_sk, B_sk), each (6, 6) diagonal in b axes (N/m, N·m/rad; N·s/m, N·m·s/rad), of ``sk`` on ``db``
    at ``speed`` (m/s): the module docstring's formulas."""
    iu = db.speed_index(speed)
    if db.added_mass_zero is not None:
        A = db.added_mass_zero[iu]
    else:
        db.require("added_mass")
        A = db.added_mass[iu, 0]
    C = np.zeros((6, 6))
    B = np.zeros((6, 6))
    wn = sk.omega_n
    for d in sk.dofs:
        i = DOFS.index(d)
        m = float(db.mrb[i, i] + A[i, i])
        C[i, i] = m * wn ** 2
        B[i, i] = 2.0 * sk.damping * m * wn
    return C, B


def with_station_keeping(db: VesselDatabase, sk: StationKeeping | None) -> VesselDatabase:
    """``db`` with ``sk``'s C_sk added to the restoring and B_sk to the viscous damping at every speed and
    frequency (``db`` itself when ``sk`` is None).  The new database's content hash differs, so cached
    filter models of the two never mix."""
    if sk is None:
        return db
    db.require("restoring")
    nu, nw = db.velocities.size, db.freqs.size
    C = np.array(db.restoring, dtype=float, copy=True)
    Bv = np.zeros((nu, nw, 6, 6)) if db.viscous_damping is None else np.array(db.viscous_damping, dtype=float)
    for iu, U in enumerate(db.velocities):
        Ck, Bk = station_keeping_matrices(db, sk, speed=float(U))
        C[iu] += Ck
        Bv[iu] += Bk[None]
    note = (f"station keeping on {', '.join(sk.dofs)}: natural period {sk.period_s:g} s, damping ratio "
            f"{sk.damping:g} (restoring and viscous damping added)")
    return replace(db, restoring=C, viscous_damping=Bv, notes=db.notes + (note,))
