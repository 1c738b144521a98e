"""Validation of the model parameters shared by every builder (SI: m/s, rad, m, rad/s)."""

from __future__ import annotations

import math
from typing import Literal

__all__ = ["Group", "GROUPS", "ModelParameterError", "check_group", "check_speed_heading", "check_lateral_heading"]

Group = Literal["heave-pitch", "sway-roll-yaw", "five-dof"]
GROUPS: tuple[str, ...] = ("heave-pitch", "sway-roll-yaw", "five-dof")

#: below this |sin φ| the lateral group is not excited (head or following seas)
MIN_SIN_HEADING = math.sin(math.radians(1.0))


class ModelParameterError(ValueError):
    """A model parameter that is non-finite, out of range or degenerate."""


def check_group(group: str) -> str:
    if group not in GROUPS:
        raise ModelParameterError(f"group must be one of {', '.join(GROUPS)}; got {group!r}")
    return group


def _finite(name: str, value, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelParameterError(f"{name} must be a number in {unit}, got {value!r}") from None
    if not math.isfinite(v):
        raise ModelParameterError(f"{name} must be finite, got {value!r} {unit}")
    return v


def check_speed_heading(*, speed, heading) -> tuple[float, float]:
    """``speed`` ≥ 0 m/s, ``heading`` finite rad (any value; wrapped by cos/sin)."""
    U = _finite("speed", speed, "m/s")
    if U < 0:
        raise ModelParameterError(f"speed must be >= 0 m/s (the models have no astern case), got {U!r}")
    if U > 30.0:
        raise ModelParameterError(f"speed {U!r} m/s is out of range for the DD-963 models (<= 30 m/s)")
    h = _finite("heading", heading, "rad")
    if abs(h) > 4 * math.pi:
        raise ModelParameterError(f"heading must be in radians (|heading| <= 4π); got {h!r} — did you pass degrees?")
    return U, h


def check_sea(*, hs, wm) -> tuple[float, float]:
    H = _finite("hs", hs, "m")
    if H <= 0:
        raise ModelParameterError(f"hs (significant wave height) must be > 0 m, got {H!r}")
    w = _finite("wm", wm, "rad/s")
    if w <= 0:
        raise ModelParameterError(f"wm (modal frequency) must be > 0 rad/s, got {w!r}")
    if w > 10.0:
        raise ModelParameterError(f"wm {w!r} rad/s is out of range (<= 10 rad/s); did you pass Hz·2π twice?")
    return H, w


def check_lateral_heading(heading: float) -> float:
    """The sway-roll-yaw group needs |sin φ| ≥ sin 1°: at φ = 0° or 180° it is not excited."""
    if abs(math.sin(heading)) < MIN_SIN_HEADING:
        raise ModelParameterError(
            f"heading {math.degrees(heading):.3g} deg: the sway-roll-yaw group is not excited in head or following "
            "seas (its forces scale with sin(heading), eqs 27-31), so its force filters degenerate; "
            "use group 'heave-pitch', or a heading at least 1 deg away from 0/180 deg")
    return heading
