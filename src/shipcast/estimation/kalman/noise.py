"""The report's measurement-noise intensities for each motion group.

Chapter 4: heave-pitch V = diag(0.75 ft², 0.0003 rad²); sway-roll-yaw
V = diag(0.1 ft², 2e−4 rad², 2e−4 rad²) (Table 4.3's last row: (0.316 ft)², (0.81°)²).
They are continuous intensities. The values live in the DD-963 data file
(``models/dd963/dd963.toml``, ``[measurement_noise]``) and are converted to SI at load.
"""

from __future__ import annotations

from ...hydro.dd963 import load_dd963
from .core import EstimationError

__all__ = ["report_noise", "CHANNELS"]

#: group -> measured channels, in the order of the data file's entries
CHANNELS = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw")}


def report_noise(group: str, *, data=None) -> dict[str, float]:
    """{channel: V} of the report's filter for ``group``, SI (m²·s, rad²·s).

    ``data``: a loaded :class:`shipcast.hydro.dd963.DD963` (default: the shipped file).
    """
    if group == "five-dof":  # both groups' sensors on one ship
        return {**report_noise("heave-pitch", data=data), **report_noise("sway-roll-yaw", data=data)}
    if group not in CHANNELS:
        raise EstimationError(f"group must be one of {sorted(CHANNELS) + ['five-dof']}, got {group!r}")
    if data is None:
        data = load_dd963()
    values = data.measurement_noise[group.replace("-", "_")]
    return dict(zip(CHANNELS[group], (float(v) for v in values)))
