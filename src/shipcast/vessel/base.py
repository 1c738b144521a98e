"""The Vessel interface: what the testbench asks of a ship, without asking which ship it is.

A vessel is data + models + truth joined for the runner (anchors: Capytaine's ``FloatingBody``, which any
mesh becomes and every solver accepts; gymnasium's registry). The testbench translates a scenario into
the truth's own :class:`shipcast.truth.TruthConfig` and a :class:`DesignPoint`; a vessel never sees the
scenario itself.

Every method raises :class:`VesselError` for what it cannot do; ``key`` names the truth-config or design
field (``"truth.speed"``, ``"vessel.group"``, ``"filter.design.speed"``), which the testbench turns into the
scenario file's key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Protocol, runtime_checkable

import numpy as np

from ..conventions import DesignPoint, ShipcastError  # DesignPoint: defined once, among the foundations

__all__ = ["Vessel", "VesselError", "DesignPoint", "Progress"]

#: progress(stage, done, total)
Progress = Callable[[str, int, int], None]


class VesselError(ShipcastError):
    """A truth configuration or design point that a vessel cannot serve. ``key`` names the field."""

    def __init__(self, key: str, problem: str):
        super().__init__(f"{key}: {problem}")
        self.key = key
        self.problem = problem


@runtime_checkable
class Vessel(Protocol):
    """What the testbench needs from a vessel.

    ``name``
        a short identifier (summary.json, file names).
    ``groups``
        the motion groups it models (``"heave-pitch"``, ``"sway-roll-yaw"``, ``"five-dof"``).
    ``describe() -> dict``
        a JSON-able description: name, kind, particulars (SI), groups, source file and its content hash.
    ``check(config, design, *, engine)``
        raise :class:`VesselError` for a truth configuration / design point it cannot serve, before
        any long work.
    ``filter_model(group, *, speed_m_s, heading_rad, hs_m, wm_rad_s, sea_variant=None, deck_point=None,
    design=None) -> StateSpace``
        the reduced-order filter model at a design point (the report's method); outputs named
        ``heave``, ``pitch``, ``sway``, ``roll``, ``yaw`` (+ ``.vel``/``.acc``, ``eta``, deck outputs), report
        axes; ``model.meta["fit_report"]`` holds the fit report where the model was fitted.
    ``truth_model(config) -> StateSpace | None``
        the truth's own linearisation where one exists (model-consistent truth), else None: the
        ``linear`` engine samples it and the ``oracle`` estimator filters with it.
    ``simulate(config, rng, *, progress=None) -> TruthData``
        the MuJoCo truth at the sensor clock.
    """

    name: str
    groups: tuple[str, ...]

    def describe(self) -> dict: ...

    def check(self, config, design: DesignPoint | None, *, engine: str = "mujoco") -> None: ...

    def filter_model(self, group: str, *, speed_m_s: float, heading_rad: float, hs_m: float, wm_rad_s: float,
                     sea_variant: str | None = None, deck_point: tuple[float, float, float] | None = None,
                     design: DesignPoint | None = None): ...

    def truth_model(self, config): ...

    def simulate(self, config, rng: np.random.Generator, *, progress: Progress | None = None): ...


def check_group(vessel: Vessel, group: str) -> None:
    if group not in vessel.groups:
        raise VesselError("vessel.group", f"{group!r} is not modelled for {vessel.name}; supported: "
                                          f"{', '.join(vessel.groups)}")


def json_particulars(p: Mapping[str, Any]) -> dict:
    out = {}
    for k, v in p.items():
        if isinstance(v, (int, float, str, bool)):
            out[k] = v
        elif isinstance(v, np.generic):
            out[k] = v.item()
    return out
