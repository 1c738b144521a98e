"""A plausibility check of a truth's motions for its sea, made on every run: a truth that no ship would show in
that sea is flagged, not scored silently.

Flags (:func:`check_motions`; each a :class:`MotionFlag`):

* *roll* above ``ROLL_LIMIT_RAD`` (30°): far outside the range of the linear hydrostatics and the
  first-order wave forces the truth is made of (deck edge immersion, GZ curve past its linear part, for most
  ships beyond 20-30°);
* *drift*: the hull's horizontal offset from where it started beyond its length (a free hull at zero speed,
  or a station keeping too weak for the sea's slow forces);
* *heave* RMS above Hs: the wave elevation's RMS is Hs/4, and a heave RMS above four times that means a
  resonance without damping or a wrong database.

The data are arrays the caller takes from the run (SI: m, rad, s); pure numpy, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MotionFlag", "check_motions", "ROLL_LIMIT_RAD"]

ROLL_LIMIT_RAD = math.radians(30.0)


@dataclass(frozen=True)
class MotionFlag:
    """One implausible motion: ``what`` ("roll", "drift" or "heave"), its ``value`` and ``limit`` (rad or m),
    ``at_s`` (s, the time of the worst sample; NaN for an RMS) and a one-line ``message``."""

    what: str
    value: float
    limit: float
    at_s: float
    message: str

    def to_dict(self) -> dict:
        return {"what": self.what, "value": self.value, "limit": self.limit,
                "at_s": None if not math.isfinite(self.at_s) else self.at_s, "message": self.message}


def _arr(name: str, x, n: int | None = None, *, cols: int | None = None) -> np.ndarray | None:
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if cols is not None and (a.ndim != 2 or a.shape[1] < cols):
        raise ValueError(f"{name} must have shape (n, >= {cols}), got {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} samples, t has {n}")
    return a


def check_motions(*, t, roll=None, heave=None, horizontal=None, horizontal_t=None, hs_m: float | None = None,
                  length_m: float | None = None, roll_limit_rad: float = ROLL_LIMIT_RAD) -> tuple[MotionFlag, ...]:
    """The flags of the module doc.  ``t`` (N,) s with ``roll`` (N,) rad and ``heave`` (N,) m (either None when
    the run has no such series); ``horizontal`` (P, ≥ 2) m the hull's horizontal position (x, y in any fixed
    frame) on ``horizontal_t`` (P,) s (default ``t``); ``hs_m`` the sea's Hs (m) and ``length_m`` the hull
    length (m): a check whose limit is None is skipped."""
    t = np.asarray(t, dtype=float).reshape(-1)
    flags: list[MotionFlag] = []
    roll = _arr("roll", roll, t.size)
    if roll is not None and roll.size and np.isfinite(roll).any():
        k = int(np.nanargmax(np.abs(roll)))
        if abs(roll[k]) > roll_limit_rad:
            flags.append(MotionFlag("roll", float(abs(roll[k])), roll_limit_rad, float(t[k]),
                                    f"roll reached {math.degrees(abs(roll[k])):.1f} deg at t = {t[k]:.0f} s (> "
                                    f"{math.degrees(roll_limit_rad):.0f} deg: beyond the linear hydrostatics)"))
    heave = _arr("heave", heave, t.size)
    if heave is not None and heave.size and hs_m is not None and hs_m > 0:
        rms = float(np.sqrt(np.nanmean(heave ** 2)))
        if rms > hs_m:
            flags.append(MotionFlag("heave", rms, float(hs_m), math.nan,
                                    f"heave RMS {rms:.2f} m above Hs {hs_m:.2f} m (the waves' RMS is Hs/4)"))
    ht = t if horizontal_t is None else np.asarray(horizontal_t, dtype=float).reshape(-1)
    pos = _arr("horizontal", horizontal, ht.size, cols=2)
    if pos is not None and pos.shape[0] and length_m is not None and length_m > 0:
        off = np.hypot(pos[:, 0] - pos[0, 0], pos[:, 1] - pos[0, 1])
        k = int(np.nanargmax(off))
        if off[k] > length_m:
            flags.append(MotionFlag("drift", float(off[k]), float(length_m), float(ht[k]),
                                    f"the hull drifted {off[k]:.0f} m from its start by t = {ht[k]:.0f} s, farther "
                                    f"than its length {length_m:.0f} m (free hull, or station keeping too weak for "
                                    "the sea)"))
    return tuple(flags)
