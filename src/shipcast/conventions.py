"""One home for shipcast's shared vocabulary: motion groups and their DOFs, fidelity and spectrum names,
the heading conventions with their one converter, and the base exception.

Headings
    * **Scenarios, the report and every model** use the report's relative heading φ (rad): 0 = head seas,
      π/2 = beam seas, π = following seas (waves travelling aft along the ship).
    * **Hydrodynamic databases** (MSS, VERES, WAMIT, Capytaine) and ``shipcast vessel validate`` use the
      wave-propagation heading β (rad): 180° = head seas, 90° = beam seas, 0° = following seas.
    * The one converter is β = π − φ (and φ = π − β): :func:`database_heading`, :func:`report_heading`.
      Wherever a heading is printed, the docs say which of the two it is.
"""

from __future__ import annotations

import math
from typing import Mapping

__all__ = [
    "ShipcastError", "GROUPS", "GROUP_DOFS", "FIDELITIES", "SPECTRA", "DOFS", "LINEAR_DOFS",
    "database_heading", "report_heading", "horizon_label",
]


class ShipcastError(ValueError):
    """Base of shipcast's input errors: the message names the file or parameter, the value and the problem.
    The command line prints it as one line and exits with status 2."""


#: the motion groups and the DOFs each scores, in the order the testbench reports them
GROUP_DOFS: Mapping[str, tuple[str, ...]] = {
    "heave-pitch": ("heave", "pitch"),
    "sway-roll-yaw": ("sway", "roll", "yaw"),
    "five-dof": ("heave", "pitch", "sway", "roll", "yaw"),
}
GROUPS = tuple(GROUP_DOFS)
DOFS = ("heave", "pitch", "sway", "roll", "yaw")
#: DOFs measured in metres (the others are angles, rad)
LINEAR_DOFS = ("heave", "sway", "surge")
FIDELITIES = ("model-consistent", "report-physics", "realistic-sea")
SPECTRA = ("bretschneider", "jonswap", "two-peak")


def horizon_label(tau_s: float) -> str:
    """``2.0 -> "2s"``, ``0.5 -> "0.5s"``: the name of a prediction horizon (s) wherever one is written (the
    scores' keys ``prediction["2s"]``, the series ``pred.roll.2s``, a results table's columns)."""
    return f"{float(tau_s):g}s"


def database_heading(phi_rad: float) -> float:
    """β (rad, database convention: π = head seas) of the report's relative heading φ (rad, 0 = head seas),
    wrapped to [0, 2π)."""
    return (math.pi - float(phi_rad)) % (2.0 * math.pi)


def report_heading(beta_rad: float) -> float:
    """φ (rad, report convention: 0 = head seas) of a database heading β (rad, π = head seas), wrapped to
    (−π, π]."""
    phi = (math.pi - float(beta_rad)) % (2.0 * math.pi)
    return phi - 2.0 * math.pi if phi > math.pi else phi
