"""Validation of the model parameters shared by every builder (SI: m/s, rad, m, rad/s)."""

from __future__ import annotations

import math
from typing import Literal

from ...units import check_number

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


def check_speed_heading(*, speed, heading) -> tuple[float, float]:
    """``speed`` ≥ 0 m/s, ``heading`` finite rad (any value; wrapped by cos/sin)."""
    U = check_number(speed, name="speed", kind="nonnegative", unit="m/s", why="(the models have no astern case)",
                     error=ModelParameterError)
    if U > 30.0:
        raise ModelParameterError(f"speed {U!r} m/s is out of range for the DD-963 models (<= 30 m/s)")
    h = check_number(heading, name="heading", unit="rad", error=ModelParameterError)
    if abs(h) > 4 * math.pi:
        raise ModelParameterError(f"heading must be in radians (|heading| <= 4π); got {h!r} — did you pass degrees?")
    return U, h


def check_sea(*, hs, wm) -> tuple[float, float]:
    H = check_number(hs, name="hs (significant wave height)", kind="positive", unit="m", error=ModelParameterError)
    w = check_number(wm, name="wm (modal frequency)", kind="positive", unit="rad/s", error=ModelParameterError)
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
