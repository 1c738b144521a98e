"""Any frequency-domain hydrodynamic database as a vessel: the report's method applied to the database for
the filter model, and the database's Cummins equation in MuJoCo for the truth.

The S-175 is one database among others (``models/s175/s175.mat``); ``[vessel] file = "PATH"`` in a scenario
loads any file :func:`shipcast.hydro.load_database` reads.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
from pathlib import Path
from typing import Iterator

import numpy as np

from ..hydro import load_database, load_wamit
from ..hydro.formats.wamit import check_max_fit_error, load_vessel_file, vessel_file_max_fit_error
from ..hydro.external.roll_damping import check_roll_damping_ratio, with_roll_damping
from ..hydro.database import DOFS, VesselDatabase
from ..hydro.irregular import WAVE_BAND_ENERGY, FrequencyRepair, repaired_or_refused
from ..hydro.external.station_keeping import (HORIZONTAL_DOFS, StationKeeping, StationKeepingError, station_keeping_matrices,
                                     with_station_keeping)
from ..models import deck_point_outputs
from ..models.database.database_model import (MAX_FIT_ERROR as DEFAULT_MAX_FIT_ERROR, DatabaseModelError, FitError,
                                              database_filter_model, hull_extent, model_dofs)
from ..models.database.low_frequency import with_low_frequency_states
from ..models.cache.radiation_cache import cached_radiation_model
from ..models.cache.model_cache import sources_digest
from ..truth.database.cummins import CumminsModel, fit_truth_radiation
from ..models.database.s175 import upwave_offset
from ..conventions import database_heading
from ..truth.config import Physics, TruthConfig
from ..truth.database.database_sea import DATABASE_SPECTRA, sea_spectrum, simulate_database_sea_segments
from ..truth.record import TruthData, TruthInterrupted
from .base import DesignPoint, Progress, VesselError, check_group, json_particulars

LOG = logging.getLogger(__name__)

__all__ = ["DatabaseVessel", "file_sha256", "low_frequency_sigma"]

SEA_VARIANTS = (None, "peak-match", "listing")
#: the station keeping ``"auto"`` gives a database vessel at zero speed: a DP system's position loops as a DP
#: engineer tunes them, bandwidth period 100 s in surge, sway and yaw (ω_n = 0.063 rad/s, far below the waves'
#: 0.3-1.5 rad/s) and critical damping (ζ = 1, no overshoot of a set-point change); the Cummins truth and the
#: filter model carry the same matrices (:mod:`shipcast.hydro.external.station_keeping`)
DEFAULT_STATION_KEEPING = StationKeeping(period_s=100.0, damping=1.0)
#: stationary σ of the filter model's slow state per held DOF (:mod:`shipcast.models.low_frequency`,
#: correlation time the station keeping's period): surge and sway ``LOW_FREQUENCY_SIGMA_LENGTH`` of the hull
#: length (m per m), yaw ``LOW_FREQUENCY_SIGMA_YAW`` (rad): a DP footprint of a few metres and ~3°.  Why so
#: wide: the truth's slow motion is forced by what the linear model lacks (the rigid body's and the added
#: mass's quadratic velocity terms, whose mean and difference-frequency parts a P-D station keeping answers
#: with an offset), and it grows with the sea: the supply vessel in JONSWAP Hs 3 m, φ 60° on the default
#: holds sway 1-7 m mean with 1-6 m slow standard deviation and yaw 0.01-0.1 rad mean (ωp 0.9-0.6 rad/s,
#: bench/vessel_station_keeping.py).  An allowance under the slow motion is what made the filter
#: inconsistent (sway error/σ 1.87 with σ = 1 m at ωp 0.6 rad/s); well above it costs the estimate little
#: (a measured position pins the slow state) and widens the prediction bounds (error/σ 0.94-1.00 and the
#: 10-s sway prediction's error/bound 1.05 → 0.27 from σ = 5 m to 20 m at ωp 0.6 rad/s).
LOW_FREQUENCY_SIGMA_LENGTH = 0.05
LOW_FREQUENCY_SIGMA_YAW = 0.05
#: the heave slow state's σ per metre of Hs at beam seas and its correlation time in peak periods 2π/ωm
#: (:mod:`shipcast.models.low_frequency`: the roll-driven set-down of oblique seas; 0.03 m at Hs 3 m against
#: the supply vessel's 0.021 m rms at φ 60°, over one peak period, the wave groups' time scale); 0 = none.
#: Its σ goes as |sin φ|, as the lateral excitation that drives the roll and sway behind it: in head seas the
#: set-down is a third of the oblique one (1.3 % of the heave against 3.7 % at 60°, Hs 3 m), and a state sized
#: for 60° there made the supply vessel's and the FPSO's head-sea heave σ wide (error/σ 0.77-0.79 with the
#: model's sea fitted to the design sea)
LOW_FREQUENCY_SIGMA_HEAVE_PER_HS = 0.01
LOW_FREQUENCY_HEAVE_PERIODS = 1.0


def low_frequency_sigma(db: VesselDatabase) -> dict[str, float]:
    """The filter's slow-state σ per held DOF for ``db`` (m, m, rad): ``LOW_FREQUENCY_SIGMA_LENGTH``·L for
    surge and sway (L the hull length, :func:`~shipcast.models.database_model.hull_extent`), and
    ``LOW_FREQUENCY_SIGMA_YAW`` for yaw (L = 20 m, so 1 m, when the database gives no length at all)."""
    L = hull_extent(db)[0]
    L = L if L > 0 else 20.0  # no length to be had (no Lpp and no waterplane): a 1-m allowance
    return {"surge": LOW_FREQUENCY_SIGMA_LENGTH * L, "sway": LOW_FREQUENCY_SIGMA_LENGTH * L,
            "yaw": LOW_FREQUENCY_SIGMA_YAW}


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

    Station keeping (:mod:`shipcast.hydro.external.station_keeping`): the truth and the filter model get the same
    mooring / DP restoring and damping on surge, sway and yaw (:meth:`station_keeping`); ``"auto"`` holds
    them (``DEFAULT_STATION_KEEPING``) when the group's filter model has a DOF without restoring, so that
    neither drifts freely at low frequency.
    """

    groups = ("heave-pitch", "sway-roll-yaw", "five-dof")
    directional_filter = True      # short-crested filter models over several directions ([filter] directions)
    #: memory the truth holds per physics step of the record: none, its physics-rate arrays are one segment's
    #: (simulate_segments; bench/bench_memory.py, notes/results.md "Memory")
    truth_bytes_per_step = 0.0
    hull_batch = False
    display_length_unit = "m"

    def __init__(self, path: str | Path | None = None, *, database: VesselDatabase | None = None,
                 name: str | None = None, strict: bool = False, wamit: dict[str, float] | None = None,
                 roll_damping_ratio: float | None = None, max_fit_error: float | None = None):
        if path is None and database is None:
            raise ValueError("DatabaseVessel needs a database file path or a VesselDatabase")
        if not isinstance(strict, bool):
            raise TypeError(f"strict must be True or False, got {strict!r}")
        self.path = Path(path) if path is not None else None
        #: refuse a database with irregular frequencies instead of repairing it ([vessel] strict = true)
        self.strict = strict
        #: ``load_wamit``'s arguments for a WAMIT set ``path`` that lacks scales or particulars ([vessel.wamit])
        self.wamit = dict(wamit or {})
        #: external roll damping, a fraction of critical (-) added to the database's Bv
        #: (:mod:`shipcast.hydro.external.roll_damping`; [vessel] roll_damping_ratio); None: the database's own
        self.roll_damping_ratio = (None if roll_damping_ratio is None else
                                   check_roll_damping_ratio(roll_damping_ratio, where="vessel.roll_damping_ratio"))
        #: the largest spectrum-weighted force-fit error its filter models accept (-, a fraction; [vessel]
        #: max_fit_error, of a vessel file or given here); None: build_database_model's default (0.3)
        given = None if max_fit_error is None else check_max_fit_error(max_fit_error, where="vessel.max_fit_error")
        in_file = (vessel_file_max_fit_error(self.path) if self.path is not None
                   and self.path.suffix.lower() == ".toml" else None)
        if given is not None and in_file is not None:
            raise VesselError("vessel.max_fit_error", f"{self.path.name} gives max_fit_error already; give it in one "
                                                      "place")
        self.max_fit_error = given if given is not None else in_file
        #: what the load repaired (:mod:`shipcast.hydro.irregular`); None until the database is loaded
        self.repair: FrequencyRepair | None = None
        self.name = name or (database.name if database is not None else self.path.stem)
        self._db = None if database is None else self._repaired(database)
        self._cummins = None
        #: σ (m, rad) of the filter's slow state per held DOF; "auto": :func:`low_frequency_sigma` of the
        #: database; None: no slow states (the wave-frequency model alone, for comparison:
        #: bench/s175_sway_roll_yaw.py --no-slow-states)
        self.low_frequency_sigma: dict[str, float] | str | None = "auto"
        #: the fit report of every filter model built, by (group, speed, heading, hs, wm) (summary.json)
        self.fit_reports: dict[tuple, dict] = {}

    @property
    def database(self) -> VesselDatabase:
        """The database, its irregular frequencies repaired (``repair``), or IrregularFrequencyError when
        ``strict`` and it has some."""
        if self._db is None:
            raw = load_wamit(self.path, **self.wamit) if self.wamit else load_database(self.path)
            if self.roll_damping_ratio is not None:
                if self.path.suffix.lower() == ".toml" and load_vessel_file(self.path)[2] is not None:
                    raise VesselError("vessel.roll_damping_ratio", f"{self.path.name} gives roll_damping_ratio "
                                                                   "already; give it in one place")
                raw = with_roll_damping(raw, self.roll_damping_ratio)
            self._db = self._repaired(raw)
        return self._db

    def _repaired(self, db: VesselDatabase) -> VesselDatabase:
        db, self.repair = repaired_or_refused(db, strict=self.strict,
                                              where=self.path.name if self.path is not None else db.name)
        if self.repair.repaired:
            LOG.warning("%s: %s", self.name, self.repair.summary_line())
        return db

    @property
    def length_m(self) -> float | None:
        """The hull length (m, :func:`~shipcast.models.database_model.hull_extent`); None when unknown."""
        L = hull_extent(self.database)[0]
        return L if L > 0 else None

    def check_repair_band(self, *, spectrum: str, hs_m: float, wm_rad_s: float, gamma: float) -> float:
        """The share of the sea's energy over the frequencies the repair replaced (-); VesselError naming
        ``vessel.file`` when it is ≥ ``WAVE_BAND_ENERGY``: the repair would change the motions scored."""
        self.database  # noqa: B018 (loads and repairs)
        if self.repair is None or not self.repair.repaired:
            return 0.0
        frac = self.repair.energy_fraction(sea_spectrum(spectrum, hs=hs_m, wm=wm_rad_s, gamma=gamma))
        if frac >= WAVE_BAND_ENERGY:
            raise VesselError("vessel.file", f"the irregular-frequency repair of {self.name} replaces data at "
                                             f"{', '.join(f'{x:.3g}' for x in self.repair.removed_rad_s)} rad/s, where "
                                             f"the sea carries {100 * frac:.2g} % of its energy (>= "
                                             f"{100 * WAVE_BAND_ENERGY:g} %): the run would score motions made by the "
                                             "repair; use a database solved with an irregular-frequency lid")
        return frac

    def describe(self) -> dict:
        db = self.database
        out = {"name": self.name, "kind": "frequency-domain database (Cummins truth)", "groups": list(self.groups),
               "irregular_frequencies": None if self.repair is None else self.repair.to_dict(),
               "fit_reports": [dict(r, key=list(k)) for k, r in self.fit_reports.items()],
               "particulars": json_particulars(db.main), "speeds_m_s": [float(v) for v in np.atleast_1d(db.velocities)],
               "n_frequencies": int(len(db.freqs)), "n_headings": int(len(db.headings)),
               "display_length_unit": self.display_length_unit}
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
        _check_report_options(self.name, design)
        if s.spectrum in DATABASE_SPECTRA:
            self.check_repair_band(spectrum=s.spectrum, hs_m=s.hs, wm_rad_s=s.wm, gamma=s.gamma)
        self.station_keeping(config.group, speed_m_s=config.speed, setting=config.station_keeping)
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

    # ------------------------------------------------------------------------------------------ station keeping
    def station_keeping(self, group: str, *, speed_m_s: float = 0.0, setting="auto") -> StationKeeping | None:
        """The station keeping that ``setting`` (a StationKeeping, ``"off"`` or ``"auto"``) means for ``group`` at
        ``speed_m_s`` (m/s): ``"auto"`` is ``DEFAULT_STATION_KEEPING`` at zero speed when the group's model DOFs
        (:func:`~shipcast.models.database_model.model_dofs`) include surge, sway or yaw without restoring, else
        None (off)."""
        if setting == "off" or setting is None:
            return None
        if isinstance(setting, StationKeeping):
            if speed_m_s != 0.0:
                raise VesselError("truth.station_keeping", f"a station-keeping system holds a ship at zero speed, "
                                                           f"got speed {speed_m_s:g} m/s")
            return setting
        if setting != "auto":
            raise VesselError("truth.station_keeping", f"expected a StationKeeping, 'auto' or 'off', got {setting!r}")
        if speed_m_s != 0.0:
            return None
        db = self.database
        try:
            idx, _ = model_dofs(db, group, speed=speed_m_s)
        except DatabaseModelError as exc:
            raise VesselError("vessel.group", str(exc)) from None
        C = db.restoring[db.speed_index(speed_m_s)] if db.restoring is not None else np.zeros((6, 6))
        scale = max(float(np.abs(np.diag(C)).max()), 1e-300)
        free = [DOFS[k] for k in idx if DOFS[k] in HORIZONTAL_DOFS and np.abs(C[k]).max() <= 1e-9 * scale]
        return DEFAULT_STATION_KEEPING if free else None

    def _held_database(self, sk: StationKeeping | None) -> VesselDatabase:
        if sk is None:
            return self.database
        held = getattr(self, "_held", None)
        if held is None or held[0] != sk:
            try:
                held = (sk, with_station_keeping(self.database, sk))
            except StationKeepingError as exc:
                raise VesselError("truth.station_keeping", str(exc)) from None
            self._held = held
        return held[1]

    # ------------------------------------------------------------------------------------------ models
    def filter_model(self, group: str, *, speed_m_s: float, heading_rad: float, hs_m: float, wm_rad_s: float,
                     sea_variant: str | None = None, deck_point=None, design: DesignPoint | None = None):
        """The report's reduced-order model of the database at one sea (see the class doc)."""
        if group not in self.groups:
            raise VesselError("vessel.group", f"{group!r} is not modelled for the {self.name}; supported: "
                                              f"{', '.join(self.groups)}")
        d = design or DesignPoint(speed_m_s, heading_rad, hs_m, wm_rad_s, spectrum="jonswap")
        _check_report_options(self.name, d)
        sk = self.station_keeping(group, speed_m_s=speed_m_s, setting=d.station_keeping)
        # passed only when set, so that a vessel without it keeps its cached models (the cache key is the options)
        fit_options = {} if self.max_fit_error is None else {"max_fit_error": self.max_fit_error}
        try:
            model, report = database_filter_model(self._held_database(sk), group=group, speed=speed_m_s, heading=heading_rad,
                                                  hs=hs_m, wm=wm_rad_s, spectrum=d.spectrum, gamma=d.gamma,
                                                  directions=d.directions, spreading_s=d.spreading_s,
                                                  sea_variant=sea_variant, **fit_options)
        except DatabaseModelError as exc:
            hint = ""
            if isinstance(exc, FitError) and "max_fit_error" in str(exc):
                now = DEFAULT_MAX_FIT_ERROR if self.max_fit_error is None else self.max_fit_error
                hint = (f"; a vessel file may accept a larger force-fit error with [vessel] max_fit_error (a fraction, "
                        f"here {now:g}; the model then carries that error as uncertainty)")
            raise VesselError("filter.design", f"the {self.name} filter model cannot be built: {exc}{hint}") from None
        if sk is not None and self.low_frequency_sigma:  # the slow motion the station keeping leaves
            sig = (low_frequency_sigma(self.database) if self.low_frequency_sigma == "auto"
                   else self.low_frequency_sigma)
            sig, tau = {d: sig[d] for d in sk.dofs}, {d: sk.period_s for d in sk.dofs}
            s_heave = LOW_FREQUENCY_SIGMA_HEAVE_PER_HS * hs_m * abs(math.sin(heading_rad))
            # the roll-driven set-down (models.low_frequency); none in head and following seas
            if s_heave > 1e-3 * LOW_FREQUENCY_SIGMA_HEAVE_PER_HS * hs_m:
                sig["heave"] = s_heave
                tau["heave"] = LOW_FREQUENCY_HEAVE_PERIODS * 2 * math.pi / wm_rad_s
            model = with_low_frequency_states(model, tau_s=tau, sigma=sig)
        self.fit_reports[(group, speed_m_s, heading_rad, hs_m, wm_rad_s)] = dict(
            report.to_dict(), station_keeping=None if sk is None else sk.to_dict(),
            max_fit_error=DEFAULT_MAX_FIT_ERROR if self.max_fit_error is None else self.max_fit_error,
            low_frequency=model.meta.get("low_frequency"))
        if deck_point is not None:
            model = deck_point_outputs(model, x=deck_point[0], y=deck_point[1], z=deck_point[2])
        return model

    def truth_model(self, config: TruthConfig):
        """The linear engine's truth: the filter model at the truth's own sea (model-consistent only)."""
        if config.fidelity.value != "model-consistent":
            return None
        s = config.sea
        dp = config.sensors.deck_point if config.sensors is not None else None
        design = DesignPoint(config.speed, config.heading, s.hs, s.wm, spectrum=s.spectrum, gamma=s.gamma,
                             station_keeping=config.station_keeping)
        return self.filter_model(config.group, speed_m_s=config.speed, heading_rad=config.heading, hs_m=s.hs,
                                 wm_rad_s=s.wm, sea_variant=s.sea_variant, deck_point=dp, design=design)

    # ------------------------------------------------------------------------------------------ truth
    def eta_point(self, heading_rad: float) -> tuple[float, float]:
        """The up-wave waterline point (body x, y, m, database axes) where the filter model's η is referenced."""
        beta0 = database_heading(heading_rad)
        L, B, _ = hull_extent(self.database)
        return -0.5 * L * np.sign(np.cos(beta0)), -0.5 * B * np.sign(np.sin(beta0))

    def _truth_model(self, config: TruthConfig) -> tuple[CumminsModel, StationKeeping | None]:
        """The Cummins model of the truth of ``config`` (the free hull's, with the station keeping's C, B)."""
        db = self.database
        if self._cummins is None:  # the radiation fit from the on-disk cache (models.radiation_cache)
            rad = cached_radiation_model(db, lambda: fit_truth_radiation(db),  # the recipe: its name and source digest
                                         recipe="truth.cummins.fit_truth_radiation:"
                                         + sources_digest(("truth/database/cummins.py",)))
            self._cummins = CumminsModel.from_database(db, radiation=rad)
        sk = self.station_keeping(config.group, speed_m_s=config.speed, setting=config.station_keeping)
        cummins = self._cummins
        if sk is not None:
            # the same C_sk, B_sk as the filter model's database (with_station_keeping); A, B and the radiation fit
            # are unchanged, so the free hull's model is reused
            Csk, Bsk = station_keeping_matrices(db, sk, speed=config.speed)
            cummins = dataclasses.replace(cummins, C=cummins.C + Csk, Bv=cummins.Bv + Bsk)
        return cummins, sk

    def simulate(self, config: TruthConfig, rng: np.random.Generator, *, progress: Progress | None = None) -> TruthData:
        """The Cummins truth of ``config`` at the sensor clock, the whole record as one segment of
        :meth:`simulate_segments` (the same code).  On Ctrl-C, :class:`~shipcast.truth.TruthInterrupted`
        carries ``truth_data``, the TruthData of what was simulated (None if nothing was)."""
        (td,) = tuple(self.simulate_segments(config, rng, segment_s=math.inf, progress=progress))
        return td

    def simulate_segments(self, config: TruthConfig, rng: np.random.Generator, *, segment_s: float,
                          progress: Progress | None = None) -> Iterator[TruthData]:
        """:meth:`simulate` handed on in segments of ``segment_s`` seconds (rounded up to whole chunks of the
        stepping loop, :func:`shipcast.truth.database_sea.chunk_steps`): yields a TruthData per segment, the
        same bits as :meth:`simulate` put together (:func:`~shipcast.truth.database_sea.simulate_database_sea_segments`),
        so a long record is never held whole.  On Ctrl-C, :class:`~shipcast.truth.TruthInterrupted` carries the
        unfinished segment's ``truth_data`` (None if none of it was simulated)."""
        if not (isinstance(segment_s, (int, float)) and not isinstance(segment_s, bool) and segment_s > 0):
            raise ValueError(f"segment_s must be a positive number of seconds, got {segment_s!r}")
        cummins, sk = self._truth_model(config)
        n = max(int(round(config.duration / config.dt)), 1)
        steps = n if not math.isfinite(segment_s) else min(n, max(1, int(round(segment_s / config.dt))))
        db = self.database
        upwave = upwave_offset(db, database_heading(config.heading))
        try:
            for td in simulate_database_sea_segments(db, config, rng, segment_steps=steps,
                                                     eta_point_b=self.eta_point(config.heading), cummins=cummins,
                                                     progress=progress):
                yield self._labelled(td, sk, upwave)
        except TruthInterrupted as exc:
            td = getattr(exc, "truth_data", None)
            exc.truth_data = self._labelled(td, sk, upwave) if td is not None else None
            raise

    def _labelled(self, td: TruthData, sk: StationKeeping | None, upwave) -> TruthData:
        td.info["station_keeping"] = None if sk is None else sk.to_dict()
        td.info["sea"]["eta_point_upwave_m"] = upwave
        td.info["vessel"] = self.name
        return td


def _check_report_options(name: str, design: DesignPoint | None) -> None:
    """A database model fits its forces to the database and weights them by the sea's own spectrum: the DD-963's
    fitted sea and force options ([filter] spectrum / forces) do not apply to it."""
    if design is None:
        return
    for key, value in (("spectrum", design.sea_model), ("forces", design.force_model)):
        if value != "report":
            raise VesselError(f"filter.{key}", f"{value!r} is an option of the DD-963's parametric model; the {name} "
                                               "database model already fits its forces to the database: remove the key")
