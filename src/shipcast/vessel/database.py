"""Any frequency-domain hydrodynamic database as a vessel: the report's method applied to the database for
the filter model, and the database's Cummins equation in MuJoCo for the truth.

The S-175 is one database among others (``models/s175/s175.mat``); ``[vessel] file = "PATH"`` in a scenario
loads any file :func:`shipcast.hydro.load_database` reads.
"""

from __future__ import annotations

import hashlib
import logging
import math
from pathlib import Path

import numpy as np

from ..hydro import load_database
from ..hydro.database import VesselDatabase
from ..models import deck_point_outputs
from ..models.database_model import DatabaseModelError, database_filter_model, hull_extent
from ..models.s175 import upwave_offset
from ..conventions import database_heading
from ..truth.config import Physics, TruthConfig
from ..truth.database_sea import DATABASE_SPECTRA, simulate_database_sea
from ..truth.record import TruthData
from .base import DesignPoint, Progress, VesselError, check_group, json_particulars

LOG = logging.getLogger(__name__)

__all__ = ["DatabaseVessel", "file_sha256"]

SEA_VARIANTS = (None, "peak-match", "listing")


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class DatabaseVessel:
    """A vessel made of a :class:`~shipcast.hydro.database.VesselDatabase` (loaded lazily from ``path``).

    Filter models: heave-pitch, sway-roll-yaw and five-dof by the report's method on the database
    (:func:`shipcast.models.database_model.database_filter_model`: rational force fits per heading, the sea's
    shaping filter, constant A/B or radiation states where the constant approximation misses, cached on
    disk).  Truth: the zero-speed Cummins equation (eq 79) in
    a JONSWAP or Bretschneider sea (:func:`shipcast.truth.database_sea.simulate_database_sea`), fidelity
    ``realistic-sea`` (long- or short-crested); ``model-consistent`` with the ``linear`` engine samples the
    filter model at the truth's sea.
    """

    groups = ("heave-pitch", "sway-roll-yaw", "five-dof")

    def __init__(self, path: str | Path | None = None, *, database: VesselDatabase | None = None,
                 name: str | None = None):
        if path is None and database is None:
            raise ValueError("DatabaseVessel needs a database file path or a VesselDatabase")
        self.path = Path(path) if path is not None else None
        self._db = database
        self.name = name or (database.name if database is not None else self.path.stem)
        self._cummins = None
        #: the fit report of every filter model built, by (group, speed, heading, hs, wm) (summary.json)
        self.fit_reports: dict[tuple, dict] = {}

    @property
    def database(self) -> VesselDatabase:
        if self._db is None:
            db = load_database(self.path)
            self._db = db
        return self._db

    def describe(self) -> dict:
        db = self.database
        out = {"name": self.name, "kind": "frequency-domain database (Cummins truth)", "groups": list(self.groups),
               "fit_reports": [dict(r, key=list(k)) for k, r in self.fit_reports.items()],
               "particulars": json_particulars(db.main), "speeds_m_s": [float(v) for v in np.atleast_1d(db.velocities)],
               "n_frequencies": int(len(db.freqs)), "n_headings": int(len(db.headings)),
               "display_length_unit": "m"}
        if self.path is not None:
            out["source"] = self.path.name
            out["sha256"] = file_sha256(self.path)
        return out

    # ------------------------------------------------------------------------------------------ checks
    def check(self, config: TruthConfig, design: DesignPoint | None, *, engine: str = "mujoco") -> None:
        check_group(self, config.group)
        if config.speed != 0.0:
            raise VesselError("truth.speed", f"{config.speed:g} m/s; the {self.name} Cummins truth and filter model "
                                             "are zero-speed only (eq 79): use speed = \"0m/s\"")
        if design is not None and design.speed_m_s != 0.0:
            raise VesselError("filter.design.speed", f"{design.speed_m_s:g} m/s; the {self.name} filter model is "
                                                     "zero-speed only (0 m/s)")
        s = config.sea
        if s.spectrum not in DATABASE_SPECTRA:
            raise VesselError("truth.sea.spectrum", f"{s.spectrum!r} is not supported for the {self.name}; choose "
                                                    f"one of: {', '.join(DATABASE_SPECTRA)}")
        if s.sea_variant not in SEA_VARIANTS:
            raise VesselError("filter.sea_variant", f"unknown {s.sea_variant!r}")
        if engine == "linear":
            return
        if config.fidelity.value != "realistic-sea":
            raise VesselError("truth.fidelity", f"{config.fidelity.value!r}; the {self.name} MuJoCo truth is the "
                                                "Cummins equation in a JONSWAP/Bretschneider sea: use 'realistic-sea' "
                                                "(or engine 'linear' with 'model-consistent')")
        if s.swell_hs is not None:
            raise VesselError("truth.sea.swell", f"no swell for the {self.name} truth (one sea only)")
        if s.changes:
            raise VesselError("truth.sea.changes", f"no sea-state changes for the {self.name} truth")
        if s.omega_max is not None:
            raise VesselError("truth.sea.omega_max", f"the {self.name} truth's band is the database's frequency "
                                                     "range; the key applies to the DD-963 truth only")
        if config.physics != Physics():
            kept = [n for n in Physics().names_removed() if not getattr(config.physics, n)]
            raise VesselError("truth.keep_approximations", "the DD-963 report-physics switches do not apply to "
                                                           f"the {self.name} Cummins truth, got {kept!r}")

    # ------------------------------------------------------------------------------------------ models
    def filter_model(self, group: str, *, speed_m_s: float, heading_rad: float, hs_m: float, wm_rad_s: float,
                     sea_variant: str | None = None, deck_point=None, design: DesignPoint | None = None):
        """The report's reduced-order model of the database at one sea (see the class doc)."""
        if group not in self.groups:
            raise VesselError("vessel.group", f"{group!r} is not modelled for the {self.name}; supported: "
                                              f"{', '.join(self.groups)}")
        d = design or DesignPoint(speed_m_s, heading_rad, hs_m, wm_rad_s, spectrum="jonswap")
        try:
            model, report = database_filter_model(self.database, group=group, speed=speed_m_s, heading=heading_rad,
                                                  hs=hs_m, wm=wm_rad_s, spectrum=d.spectrum, gamma=d.gamma,
                                                  directions=d.directions, spreading_s=d.spreading_s,
                                                  sea_variant=sea_variant)
        except DatabaseModelError as exc:
            raise VesselError("filter.design", f"the {self.name} filter model cannot be built: {exc}") from None
        self.fit_reports[(group, speed_m_s, heading_rad, hs_m, wm_rad_s)] = report.to_dict()
        if deck_point is not None:
            model = deck_point_outputs(model, x=deck_point[0], y=deck_point[1], z=deck_point[2])
        return model

    def truth_model(self, config: TruthConfig):
        """The linear engine's truth: the filter model at the truth's own sea (model-consistent only)."""
        if config.fidelity.value != "model-consistent":
            return None
        s = config.sea
        dp = config.sensors.deck_point if config.sensors is not None else None
        design = DesignPoint(config.speed, config.heading, s.hs, s.wm, spectrum=s.spectrum, gamma=s.gamma)
        return self.filter_model(config.group, speed_m_s=config.speed, heading_rad=config.heading, hs_m=s.hs,
                                 wm_rad_s=s.wm, sea_variant=s.sea_variant, deck_point=dp, design=design)

    # ------------------------------------------------------------------------------------------ truth
    def eta_point(self, heading_rad: float) -> tuple[float, float]:
        """The up-wave waterline point (body x, y, m, database axes) where the filter model's η is referenced."""
        beta0 = database_heading(heading_rad)
        L, B, _ = hull_extent(self.database)
        return -0.5 * L * np.sign(np.cos(beta0)), -0.5 * B * np.sign(np.sin(beta0))

    def simulate(self, config: TruthConfig, rng: np.random.Generator, *, progress: Progress | None = None) -> TruthData:
        from ..truth.cummins import CumminsModel

        db = self.database
        if self._cummins is None:
            self._cummins = CumminsModel.from_database(db)
        td = simulate_database_sea(db, config, rng, eta_point_b=self.eta_point(config.heading), cummins=self._cummins,
                                   progress=progress)
        td.info["sea"]["eta_point_upwave_m"] = upwave_offset(db, database_heading(config.heading))
        td.info["vessel"] = self.name
        return td
