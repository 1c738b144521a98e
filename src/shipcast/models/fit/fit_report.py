"""What a database filter model's fits gave, or why a fit could not be made.

:class:`FitReport` (frozen) is returned beside every model that
:func:`shipcast.models.database_model.database_filter_model` builds: per DOF and direction of the sea
the rational force fit's weighted error, band and order, and for the radiation memory (when the model
uses it) each retardation fit's error.  ``to_dict()`` is plain JSON for ``summary.json``;
``from_dict`` reads it back (the on-disk model cache stores it that way).

:class:`DatabaseModelError` (a :class:`~shipcast.conventions.ShipcastError`) is a bad parameter;
:class:`FitError` is a fit that cannot be made, and its message names the DOF, the heading (the
report's φ and the database's β) and the band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from ...conventions import ShipcastError

__all__ = ["DatabaseModelError", "FitError", "ForceFitEntry", "RadiationFitEntry", "FitReport"]


class DatabaseModelError(ShipcastError):
    """A database filter model that cannot be built with these parameters (the message names the
    parameter, the value and the problem)."""


class FitError(DatabaseModelError):
    """A rational fit that cannot be made: the message names the DOF, the heading and the band."""

    def __init__(self, message: str, *, dof: str, heading_rad: float, band: tuple[float, float]):
        super().__init__(message)
        self.dof = dof
        self.heading_rad = float(heading_rad)
        self.band = (float(band[0]), float(band[1]))


def where(dof: str, phi: float, beta: float, band: tuple[float, float]) -> str:
    """'<dof> force at heading φ 45.0 deg (database β 135.0 deg), band 0.31-1.02 rad/s' for messages."""
    return (f"{dof} force at heading φ {math.degrees(phi):.1f} deg (database β {math.degrees(beta):.1f} deg), "
            f"band {band[0]:.3g}-{band[1]:.3g} rad/s")


@dataclass(frozen=True)
class ForceFitEntry:
    """One rational force fit (``shipcast.models.rational_fit``) of one DOF and one sea direction.

    ``heading_rad``: the report's φ of this direction (0 = head seas); ``heading_db_rad``: the database's
    β = π − φ.  ``band`` (lo, hi): the fit band in encounter frequency, rad/s.  ``order``: the order of
    H(s) (0 when ``status`` is "not-excited": no force at this heading, no states).  ``weighted_error``
    = √(Σ S|H − F|² / Σ S|F|²) on the fit grid (S the weighting spectrum); ``max_rel_error`` = max |H − F|/|F|
    where S ≥ 10 % of its peak.  ``status``: "fitted", "refit" (refitted over the wider band of the
    model's own sea, see ``sea_variance_ratio``), "force-spectrum" (neither could be made at any order: fitted on
    the force spectra of both seas over all the database's frequencies, which are then its ``band``;
    ``shipcast.models.database.force_spectrum_fit``), "refit-in-band" (none of these at any order: the refit
    with its poles' natural frequencies inside its band), "compensated" (pitch's force refitted by its effect on
    the motion, so that the other forces' fit errors do not leak into pitch, ``shipcast.models.database.motion_fit``;
    then ``weighted_error`` is the refit's in-band error against its target, relative to the database force, and
    ``sea_variance_ratio`` the model's pitch variance in its own sea over the database's) or "not-excited".
    ``sea_variance_ratio``: Var of the fitted force in the model's own (rational) sea over the database force's in
    that sea (1 = no out-of-band gain).
    ``integrated``: the DOF has no restoring and its force enters integrated once (H(0) = 0 imposed).
    """

    dof: str
    direction: int
    heading_rad: float
    heading_db_rad: float
    band: tuple[float, float]
    order: int
    weighted_error: float
    max_rel_error: float
    status: str
    sea_variance_ratio: float
    integrated: bool

    def to_dict(self) -> dict[str, Any]:
        return {"dof": self.dof, "direction": self.direction, "heading_deg": math.degrees(self.heading_rad),
                "heading_db_deg": math.degrees(self.heading_db_rad), "heading_rad": self.heading_rad,
                "heading_db_rad": self.heading_db_rad, "band_rad_s": list(self.band), "order": self.order,
                "weighted_error": self.weighted_error, "max_rel_error": self.max_rel_error, "status": self.status,
                "sea_variance_ratio": self.sea_variance_ratio, "integrated": self.integrated}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ForceFitEntry":
        return cls(dof=d["dof"], direction=int(d["direction"]), heading_rad=float(d["heading_rad"]),
                   heading_db_rad=float(d["heading_db_rad"]), band=tuple(float(x) for x in d["band_rad_s"]),
                   order=int(d["order"]), weighted_error=_f(d["weighted_error"]), max_rel_error=_f(d["max_rel_error"]),
                   status=d["status"], sea_variance_ratio=_f(d["sea_variance_ratio"]), integrated=bool(d["integrated"]))


@dataclass(frozen=True)
class RadiationFitEntry:
    """One state-space fit of a retardation function K_ij(t) (``shipcast.hydro.radiation``): the DOFs,
    its order and its normalised error ‖K̂ − K‖₂/‖K‖₂."""

    dof_i: str
    dof_j: str
    order: int
    fit_error: float

    def to_dict(self) -> dict[str, Any]:
        return {"dof_i": self.dof_i, "dof_j": self.dof_j, "order": self.order, "fit_error": self.fit_error}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RadiationFitEntry":
        return cls(dof_i=d["dof_i"], dof_j=d["dof_j"], order=int(d["order"]), fit_error=_f(d["fit_error"]))


@dataclass(frozen=True)
class FitReport:
    """The fits of one database filter model.

    ``vessel``, ``group``; ``model_dofs``: the DOFs the ship block holds (the group's, plus any DOF the
    database couples to them, e.g. surge of a hull whose reference point is off the centre of buoyancy);
    ``speed`` m/s, ``heading_rad`` (report's φ), ``hs`` m, ``wm`` rad/s, ``spectrum`` (the sea that weights
    the fits); ``hydro``: "constant" (A, B at ``omega_star`` rad/s, an encounter frequency) or "radiation"
    (A∞ and fitted radiation states, exact A(ω), B(ω) up to ``radiation`` fit errors); ``forces`` one
    entry per DOF and direction; ``notes`` in words; ``constant_coefficient_error`` ((dof, ε), …): how far
    the FD solve with A, B frozen at ω* (and exact forces) is from the full FD solution, spectrum-weighted
    over the fit band (the report's approximation alone, whichever ``hydro`` is used).
    """

    vessel: str
    group: str
    model_dofs: tuple[str, ...]
    speed: float
    heading_rad: float
    hs: float
    wm: float
    spectrum: str
    hydro: str
    omega_star: float
    forces: tuple[ForceFitEntry, ...]
    radiation: tuple[RadiationFitEntry, ...] = ()
    notes: tuple[str, ...] = field(default=())
    constant_coefficient_error: tuple[tuple[str, float], ...] = ()

    @property
    def max_weighted_error(self) -> float:
        """The largest weighted force-fit error over every DOF and direction (0 if nothing was fitted)."""
        return max((f.weighted_error for f in self.forces if f.status != "not-excited"), default=0.0)

    def force(self, dof: str, direction: int = 0) -> ForceFitEntry:
        """The entry of ``dof`` and ``direction``; KeyError naming the DOFs there are."""
        for f in self.forces:
            if f.dof == dof and f.direction == direction:
                return f
        raise KeyError(f"no force fit of {dof!r} direction {direction}; DOFs: {sorted({f.dof for f in self.forces})}")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON (floats, strings, lists): headings in rad and deg, frequencies rad/s."""
        return {"vessel": self.vessel, "group": self.group, "model_dofs": list(self.model_dofs),
                "speed_m_s": self.speed, "heading_rad": self.heading_rad, "heading_deg": math.degrees(self.heading_rad),
                "hs_m": self.hs, "wm_rad_s": self.wm, "spectrum": self.spectrum, "hydro": self.hydro,
                "omega_star_rad_s": self.omega_star, "max_weighted_error": self.max_weighted_error,
                "forces": [f.to_dict() for f in self.forces], "radiation": [r.to_dict() for r in self.radiation],
                "constant_coefficient_error": {d: e for d, e in self.constant_coefficient_error},
                "notes": list(self.notes)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "FitReport":
        return cls(vessel=d["vessel"], group=d["group"], model_dofs=tuple(d["model_dofs"]), speed=float(d["speed_m_s"]),
                   heading_rad=float(d["heading_rad"]), hs=float(d["hs_m"]), wm=float(d["wm_rad_s"]),
                   spectrum=d["spectrum"], hydro=d["hydro"], omega_star=float(d["omega_star_rad_s"]),
                   forces=tuple(ForceFitEntry.from_dict(f) for f in d["forces"]),
                   radiation=tuple(RadiationFitEntry.from_dict(r) for r in d["radiation"]), notes=tuple(d["notes"]),
                   constant_coefficient_error=tuple((k, float(v)) for k, v in d["constant_coefficient_error"].items()))

    def table(self) -> str:
        """A plain-text table of the force fits (one line per DOF and direction) and radiation fits."""
        lines = [f"{self.vessel} {self.group}: φ {math.degrees(self.heading_rad):.1f} deg, U {self.speed:g} m/s, "
                 f"Hs {self.hs:g} m, ωm {self.wm:g} rad/s, {self.spectrum}; A/B {self.hydro}"]
        for f in self.forces:
            lines.append(f"  {f.dof:6s} d{f.direction} β {math.degrees(f.heading_db_rad):6.1f} deg  order {f.order}  "
                         f"band {f.band[0]:.3f}-{f.band[1]:.3f} rad/s  weighted error {100 * f.weighted_error:.2f} %  "
                         f"max rel {100 * f.max_rel_error:.1f} %  {f.status}")
        if self.constant_coefficient_error:
            lines.append("  constant-coefficient approximation vs FD: " + ", ".join(
                f"{d} {100 * e:.1f} %" for d, e in self.constant_coefficient_error))
        for r in self.radiation:
            lines.append(f"  K_{r.dof_i}-{r.dof_j}: order {r.order}, error {100 * r.fit_error:.2f} %")
        return "\n".join(lines)


def _f(x) -> float:
    return float("nan") if x is None else float(x)
