"""The report's measurement-noise intensities, converted to SI once, here.

Chapter 4: heave-pitch V = diag(0.75 ft², 0.0003 rad²); sway-roll-yaw
V = diag(0.1 ft², 2e−4 rad², 2e−4 rad²) (also Table 4.3's last row: (0.316 ft)², (0.81°)²).
They are continuous intensities (ft²·s, rad²·s); the report writes them without the ·s.
"""

from __future__ import annotations

from ..units import to_si
from .kalman import EstimationError

__all__ = ["report_noise", "REPORT_NOISE"]

#: group -> {channel: (value, unit as printed)}
REPORT_NOISE = {
    "heave-pitch": {"heave": (0.75, "ft^2"), "pitch": (3e-4, "rad^2")},
    "sway-roll-yaw": {"sway": (0.1, "ft^2"), "roll": (2e-4, "rad^2"), "yaw": (2e-4, "rad^2")},
}


def report_noise(group: str) -> dict[str, float]:
    """{channel: V (SI: m²·s or rad²·s)} of the report's filter for ``group``."""
    try:
        entry = REPORT_NOISE[group]
    except KeyError:
        raise EstimationError(f"group must be one of {sorted(REPORT_NOISE)}, got {group!r}") from None
    return {ch: to_si(v, unit) for ch, (v, unit) in entry.items()}
