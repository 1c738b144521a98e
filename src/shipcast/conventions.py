"""One home for shipcast's shared vocabulary: motion groups and their DOFs, fidelity and spectrum names,
the heading conventions with their one converter, the base exception, the name of a prediction horizon, and
the two records every layer passes: a sea state (:class:`SeaState`) and the design point a filter model is
built for (:class:`DesignPoint`).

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
from dataclasses import dataclass
from typing import Any, Mapping

__all__ = [
    "ShipcastError", "GROUPS", "GROUP_DOFS", "FIDELITIES", "SPECTRA", "DOFS", "LINEAR_DOFS",
    "database_heading", "report_heading", "horizon_label", "SeaState", "DesignPoint",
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


@dataclass(frozen=True)
class SeaState:
    """A sea state: significant wave height ``hs_m`` (m), modal frequency ``wm_rad_s`` (rad/s), relative
    wave heading ``heading_rad`` (rad, the report's φ: 0 = head seas, π/2 = waves from starboard... see
    notes/scenarios.md), the spectrum's name and the JONSWAP ``gamma``."""

    hs_m: float
    wm_rad_s: float
    heading_rad: float
    spectrum: str = "bretschneider"
    gamma: float = 3.3


@dataclass(frozen=True)
class DesignPoint:
    """The sea and ship condition a filter model is built for (SI): ship speed ``speed_m_s`` (m/s),
    relative wave heading ``heading_rad`` (rad, the report's φ, 0 = head seas), significant wave height
    ``hs_m`` (m), modal frequency ``wm_rad_s`` (rad/s); the spectrum's name and JONSWAP ``gamma`` for
    vessels whose models follow the sea's spectrum (database vessels), and the number of sea
    ``directions`` / cos-2s ``spreading_s`` of a short-crested filter model (None = long-crested);
    ``station_keeping`` the mooring / DP system the filter model assumes (a
    :class:`~shipcast.hydro.external.station_keeping.StationKeeping`, ``"off"`` or ``"auto"`` = the vessel's default;
    the testbench passes the truth's own, so the model and the truth share it); ``sea_model`` / ``force_model``
    the reduced-order model's sea filter and force filters (``[filter] spectrum`` / ``forces``: "report", the
    report's, or a fitted option a vessel may offer: the DD-963's "order8"/"order10" and "fitted").  A scenario's
    ``[filter.design]`` sets the first four; the run fills the rest from the truth and the ``[filter]`` table."""

    speed_m_s: float
    heading_rad: float
    hs_m: float
    wm_rad_s: float
    spectrum: str = "bretschneider"
    gamma: float = 3.3
    directions: int = 1
    spreading_s: float | None = None
    station_keeping: Any = "auto"
    sea_model: str = "report"
    force_model: str = "report"
