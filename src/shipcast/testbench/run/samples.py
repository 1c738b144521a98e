"""Screening of measurement samples before any estimator sees them: one place for run, replay and stream.

A sample is *bad* when it is not finite (NaN is a dropout already, ±inf is bad) or when its magnitude is
implausible for the channel's unit: a value beyond the limit of :func:`plausible_limit` (|roll| > π/2 rad, a
heave of more than 50 m …).  Such a value is what a log in the wrong unit (raw counts read as radians), a
sensor's overflow code or a corrupted row gives; filtered, it would pull the state to ±inf and every later
output to NaN.  :class:`SampleScreen` applies a :class:`BadSamplePolicy`:

* ``dropout`` (the default): the value becomes NaN, the filter skips that channel at that sample (its
  covariance grows, as over any dropout), a warning line names the first such value of each channel, and the
  count per channel is kept (:meth:`SampleScreen.summary`);
* ``refuse``: a :class:`BadSampleError` naming the channel, the time and the value, before that sample is
  filtered.

A channel whose every sample of a whole record is the same value carries no motion (a stuck or disconnected
sensor): :func:`check_not_constant` refuses it, whatever the policy, before any filtering.

All values SI (the log reader converts units at load).
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ...conventions import ShipcastError

LOG = logging.getLogger(__name__)

__all__ = ["BadSamplePolicy", "BadSampleError", "SampleScreen", "plausible_limit", "check_not_constant",
           "bad_sample_counts", "bad_sample_line"]


class BadSamplePolicy(str, enum.Enum):
    """What a bad sample (non-finite or implausible) becomes."""

    DROPOUT = "dropout"  #: NaN (a missing sample), counted and warned about
    REFUSE = "refuse"    #: a :class:`BadSampleError` naming the channel, time and value


class BadSampleError(ShipcastError):
    """A measurement sample refused: non-finite, implausible for its unit, or a constant channel."""


#: the largest plausible |value| of a ship-motion channel, by SI unit (the motion about the mean: a ship's
#: surge or sway drift over a record stays well below 1 km; 50 m/s is ~100 kn; 100 m/s² is ~10 g; an angle
#: within a full turn, so that a yaw logged as a compass heading in [0, 2π) passes while degrees read as
#: radians do not; 10 rad/s is a full turn in 0.6 s)
_UNIT_LIMITS = {"m": 1.0e3, "m/s": 50.0, "m/s^2": 100.0, "rad": 2 * math.pi, "rad/s": 10.0, "rad/s^2": 100.0}
#: tighter limits for the displacement of some degrees of freedom: a roll or pitch beyond 90° is a capsized
#: or pitch-poled hull, a heave of more than 50 m is beyond any sea's wave height
_DOF_LIMITS = {"roll": math.pi / 2, "pitch": math.pi / 2, "heave": 50.0}


def plausible_limit(channel: str, unit: str | None) -> float:
    """The largest plausible |value| of ``channel`` in its SI ``unit`` (``"rad"``, ``"m/s"`` …); inf when the
    unit is unknown (only non-finite values are then bad)."""
    base, _, suffix = channel.partition(".")
    if not suffix and base in _DOF_LIMITS:
        return _DOF_LIMITS[base]
    return _UNIT_LIMITS.get(unit or "", math.inf)


@dataclass
class SampleScreen:
    """Screen blocks of samples of ``channels`` (p,) with SI ``units`` {channel: unit} under ``policy``.

    After each :meth:`apply`: ``n_bad`` (p,) the bad samples so far per channel, ``first_bad`` {channel:
    (t s, value)} the first of each."""

    channels: Sequence[str]
    units: Mapping[str, str] = field(default_factory=dict)
    policy: BadSamplePolicy = BadSamplePolicy.DROPOUT
    warn: bool = True

    def __post_init__(self):
        try:
            self.policy = BadSamplePolicy(self.policy)
        except ValueError:
            raise BadSampleError(f"bad-samples policy {self.policy!r}: use one of "
                                 f"{[p.value for p in BadSamplePolicy]}") from None
        self.channels = tuple(self.channels)
        self.limits = np.array([plausible_limit(c, self.units.get(c)) for c in self.channels])
        self.n_bad = np.zeros(len(self.channels), int)
        self.first_bad: dict[str, tuple[float, float]] = {}

    def _name(self, j: int) -> str:
        return self.channels[j] if j < len(self.channels) else f"#{j}"

    def _problem(self, j: int, v: float) -> str:
        if not math.isfinite(v):
            return "not a finite number"
        c = self._name(j)
        unit = self.units.get(c, "")
        return (f"|{c}| > {self.limits[j]:.4g} {unit}, implausible for a ship's motion (a column in the wrong "
                "unit, e.g. raw counts or degrees read as SI? see --units)")

    def apply(self, t: np.ndarray, Z: np.ndarray) -> np.ndarray:
        """``Z`` (n, p) SI at times ``t`` (n,) s, with each bad value NaN (``dropout``; a copy only where one
        is bad) or a :class:`BadSampleError` for the first one (``refuse``)."""
        Z = np.asarray(Z, float)
        if Z.ndim != 2:
            return Z
        if self.limits.size != Z.shape[1]:  # channels unnamed (or not matching): only non-finite values are bad
            self.limits, self.n_bad = np.full(Z.shape[1], np.inf), np.zeros(Z.shape[1], int)
        lim = self.limits
        with np.errstate(invalid="ignore"):
            bad = np.isinf(Z) | (np.abs(Z) > lim)
        if not bad.any():
            return Z
        if self.policy is BadSamplePolicy.REFUSE:
            i, j = np.argwhere(bad)[0]
            raise BadSampleError(f"bad sample: channel {self._name(j)!r} at t = {float(t[i]):.6g} s is "
                                 f"{Z[i, j]:g}: {self._problem(j, float(Z[i, j]))} (--bad-samples dropout takes it "
                                 "as a missing sample)")
        counts = bad.sum(axis=0)
        for j in np.flatnonzero(counts):
            c = self._name(j)
            if c not in self.first_bad:
                i = int(np.argmax(bad[:, j]))
                self.first_bad[c] = (float(t[i]), float(Z[i, j]))
                if self.warn:
                    LOG.warning("bad sample: channel %r at t = %.6g s is %g: %s; taken as a dropout (further ones "
                                "are counted)", c, float(t[i]), float(Z[i, j]), self._problem(j, float(Z[i, j])))
        self.n_bad += counts
        return np.where(bad, np.nan, Z)

    def summary(self) -> str | None:
        """One line counting the bad samples taken as dropouts per channel, None when there were none."""
        if not self.n_bad.any():
            return None
        parts = [f"{self._name(j)} {int(n)} (first at t = {self.first_bad[self._name(j)][0]:.6g} s: "
                 f"{self.first_bad[self._name(j)][1]:g})" for j, n in enumerate(self.n_bad) if n]
        return "bad samples taken as dropouts: " + ", ".join(parts)


def bad_sample_counts(screen: SampleScreen, *, refused: int = 0) -> dict:
    """What ``screen`` met, as a summary's ``bad_samples`` entry: ``{"policy", "dropouts": {channel: n} (the
    channels that had one), "refused": n}``; ``refused`` counts the samples the caller refused (a stream's
    refused lines; a refusing replay stops at its first)."""
    drops = {screen._name(j): int(n) for j, n in enumerate(screen.n_bad) if n}
    return {"policy": screen.policy.value, "dropouts": drops, "refused": int(refused)}


def bad_sample_line(counts: Mapping) -> str:
    """One line of :func:`bad_sample_counts`: the dropouts in all and per channel, and the refusals."""
    drops = counts["dropouts"]
    per = f" ({', '.join(f'{c} {n}' for c, n in drops.items())})" if drops else ""
    return (f"bad samples: {sum(drops.values())} taken as dropouts{per}, {counts['refused']} refused "
            f"(--bad-samples {counts['policy']})")


def check_not_constant(Z: np.ndarray, channels: Sequence[str], *, units: Mapping[str, str] | None = None) -> None:
    """Refuse a whole record ``Z`` (n, p) in which a channel's finite samples (at least two) are all one value."""
    Z = np.asarray(Z, float)
    if Z.ndim != 2 or Z.shape[0] < 2:
        return
    for j in range(Z.shape[1]):
        v = Z[:, j]
        v = v[np.isfinite(v)]
        if v.size >= 2 and np.all(v == v[0]):
            c = channels[j] if j < len(channels) else f"#{j}"
            unit = (units or {}).get(c, "")
            raise BadSampleError(f"channel {c!r} is constant ({v[0]:g} {unit}) over all its {v.size} samples: a "
                                 "stuck or disconnected sensor carries no motion; leave it out of --columns")
