"""Scenario files: a TOML description of one validation run, parsed into frozen, validated dataclasses.

A scenario says which vessel and motion group, how the truth is simulated (fidelity, sea,
speed, duration, physics step, seed), what the sensors measure, how the filter is designed
(its design point may differ from the truth), what the predictor forecasts and which part of
the record is scored.  The format is documented in ``notes/scenarios.md``; every quantity is a
unit string parsed by :mod:`shipcast.units` (``"15.5ft/s"``, ``"45deg"``, ``"0.1s"``), stored SI.

Every problem in a file is a :class:`ScenarioError` (a ``ValueError``) whose message names the
file, the key (``[truth.sea] hs``) and the problem: unknown key, missing field, wrong unit or a
value out of range.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, Mapping

from shipcast import paths, units
from shipcast.conventions import DesignPoint  # the one definition; [filter.design] sets its first four fields
from shipcast.hydro.external.station_keeping import StationKeeping, StationKeepingError
from shipcast.hydro.formats.wamit import WAMIT_SUFFIXES, wamit_options
from shipcast.hydro.external.roll_damping import check_roll_damping_ratio
from shipcast.hydro.database import VesselDataError
from shipcast.estimation.protocol import KNOWABLE
from shipcast.models.fit.fitted_forces import FORCE_MODELS
from shipcast.sea.rational_spectrum import SPECTRUM_MODELS
from shipcast.truth.config import SeaChange  # the one definition, shared with the truth
from shipcast.vessel import get_vessel, registered, vessel_from_file
from shipcast.vessel.registry import VesselLookupError

from ..run.samples import BadSamplePolicy
from ..scoring.gates import check_gate_outputs, parse_gates, scored_outputs

LOG = logging.getLogger(__name__)

__all__ = [
    "ScenarioError", "Scenario", "VesselSpec", "SeaSpec", "SeaChange", "SwellSpec", "TruthSpec",
    "SensorSpec", "FilterSpec", "EstimatorSpec", "DesignPoint", "DeckPointSpec", "PredictorSpec", "ScoringSpec",
    "load_scenario", "scenario_from_dict", "scenarios_dir", "default_scenario_path",
    "GROUP_DOFS", "FIDELITIES", "SPECTRA",
    "MAX_DURATION_S", "MAX_COMPONENTS",
]

Group = Literal["heave-pitch", "sway-roll-yaw", "five-dof"]
Fidelity = Literal["model-consistent", "report-physics", "realistic-sea"]
FilterMode = Literal["steady", "time-varying"]

GROUP_DOFS: dict[str, tuple[str, ...]] = {
    "heave-pitch": ("heave", "pitch"),
    "sway-roll-yaw": ("sway", "roll", "yaw"),
    "five-dof": ("heave", "pitch", "sway", "roll", "yaw"),
}
FIDELITIES = ("model-consistent", "report-physics", "realistic-sea")
SPECTRA = ("bretschneider", "jonswap", "two-peak")
#: the built-in vessel names (others come from ``shipcast.vessel.register`` or ``[vessel] file``)
VESSELS = ("dd963", "s175")
#: kinds of figure a scenario can tag with the report's figure numbers ([report_figures.estimate] roll = "4.4")
FIGURE_KINDS = ("estimate", "prediction", "perfect_prediction")

#: The report's measurement-noise intensities (chapter 4), SI: heave-pitch V = diag(0.75 ft², 3e-4 rad²),
#: sway-roll-yaw V = diag(0.1 ft², 2e-4 rad², 2e-4 rad²).
REPORT_NOISE: dict[str, dict[str, float]] = {
    "heave-pitch": {"heave": 0.75 * units.FT**2, "pitch": 3e-4},
    "sway-roll-yaw": {"sway": 0.1 * units.FT**2, "roll": 2e-4, "yaw": 2e-4},
}


#: ``[sensors] preset = "mru"``: a modern motion reference unit's per-sample noise σ (SI), typical datasheet
#: figures: roll and pitch 0.02° RMS, heave 5 cm (the larger of 5 cm and 5 % in a moderate sea), a
#: gyrocompass's yaw 0.05° RMS and an RTK-GNSS/MRU lateral displacement 5 cm.  The noise intensity of a
#: channel is V = σ² Δt at the scenario's sample period Δt (Rd = V/Δt = σ²).
MRU_SIGMA: dict[str, float] = {"roll": math.radians(0.02), "pitch": math.radians(0.02), "heave": 0.05,
                               "yaw": math.radians(0.05), "sway": 0.05}
SENSOR_PRESETS = ("report", "mru")
#: ``[sensors] bad_samples``: what a non-finite or implausible sample becomes (as ``--bad-samples``)
BAD_SAMPLES = tuple(p.value for p in BadSamplePolicy)

#: optional fields added after scenarios were first hashed: left out of ``Scenario.to_dict`` when unset
_UNSET_WHEN_NONE = (("filter", "directions"), ("filter", "spectrum"), ("filter", "forces"), ("truth", "sea", "omega_max_rad_s"), ("vessel", "file"), ("vessel", "roll_damping_ratio"),
                    ("truth", "station_keeping"))


from .fields import (  # the field readers; ScenarioError is re-exported from here
    MAX_COMPONENTS,
    MAX_DURATION_S,
    MIN_HS_M,
    SEA_VARIANTS,
    ScenarioError,
    _Ctx,
    _FIGURE_NUMBER,
    _SAFE_NAME,
    _check_keys,
    _choice,
    _intensity,
    _number,
    _qty,
    _str_list,
)


# ---------------------------------------------------------------------------------------------- the schema
@dataclass(frozen=True)
class VesselSpec:
    """Which vessel and which motion group.  ``name``: a registered vessel (``shipcast.vessel.registered()``:
    ``"dd963"``, ``"s175"`` …); ``file``: a database file to load instead (relative to the scenario file)."""

    name: str = "dd963"
    group: Group = "sway-roll-yaw"
    file: str | None = None
    #: refuse a database file with irregular frequencies instead of repairing it
    strict: bool = False
    #: what a WAMIT set ``file`` lacks (``[vessel.wamit]``): ``load_wamit``'s arguments, SI, as sorted pairs
    wamit: tuple[tuple[str, float], ...] = ()
    #: external (viscous, bilge-keel) roll damping of a database ``file``, a fraction of critical (-); None: none
    roll_damping_ratio: float | None = None

    def __post_init__(self):
        if self.group not in GROUP_DOFS:
            raise ScenarioError(f"vessel.group: unknown group {self.group!r}; known: {', '.join(GROUP_DOFS)}")

    @property
    def dofs(self) -> tuple[str, ...]:
        return GROUP_DOFS[self.group]

#: the design point's fields a scenario sets (``[filter.design]``), in its dict and hash
_DESIGN_KEYS = ("speed_m_s", "heading_rad", "hs_m", "wm_rad_s")


@dataclass(frozen=True)
class EstimatorSpec:
    """The estimator the run scores: ``kind`` (a built-in name or ``"module:Class"``), its ``params`` table,
    and what it is granted to know beyond speed, course, channels and vessel (``knows``: ``"sea"``)."""

    kind: str = "report-kf"
    params: Mapping[str, Any] = field(default_factory=dict)
    knows: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "params", dict(self.params))


@dataclass(frozen=True)
class SwellSpec:
    """A second (swell) peak for the two-peak spectrum: significant height m, modal frequency rad/s,
    heading rad (0 = head seas)."""

    hs_m: float
    wm_rad_s: float
    heading_rad: float


@dataclass(frozen=True)
class SeaSpec:
    """The sea: spectrum, significant height ``hs_m`` (m), modal frequency ``wm_rad_s`` (rad/s),
    mean heading ``heading_rad`` (rad, 0 = head seas, the report's φ), cos-2s spreading exponent
    ``spreading_s`` (0 = long-crested), JONSWAP ``gamma``, number of components, optional swell and
    changes over time.  ``omega_max_rad_s``: upper wave frequency of the truth's components (None =
    the truth's default, 6 ωm); see notes/scenarios.md for when to lower it."""

    hs_m: float
    wm_rad_s: float
    heading_rad: float
    spectrum: str = "bretschneider"
    spreading_s: float = 0.0
    gamma: float = 3.3
    components: int = 200
    swell: SwellSpec | None = None
    changes: tuple[SeaChange, ...] = ()
    omega_max_rad_s: float | None = None

    def __post_init__(self):
        if self.spectrum not in SPECTRA:
            raise ScenarioError(f"sea.spectrum: unknown spectrum {self.spectrum!r}; known: {', '.join(SPECTRA)}")
        for name, unit in (("hs_m", "m"), ("wm_rad_s", "rad/s")):
            units.check_number(getattr(self, name), name=f"sea.{name}", kind="positive", unit=unit,
                               error=ScenarioError)
        if (self.spectrum == "two-peak") != (self.swell is not None):
            raise ScenarioError("sea: a 'two-peak' spectrum needs a [truth.sea.swell] table, and only it takes one")


@dataclass(frozen=True)
class TruthSpec:
    """How the truth is simulated: fidelity level, sea, ship speed ``speed_m_s`` (m/s), record
    ``duration_s`` (s), physics step ``dt_s`` (s), seed, and for report physics the names of the
    report approximations to keep (see the truth package).  ``station_keeping``: the mooring / DP system on
    surge, sway and yaw (:class:`~shipcast.hydro.external.station_keeping.StationKeeping`), False (off) or None (unset:
    the vessel's default, see :meth:`shipcast.vessel.database.DatabaseVessel.station_keeping`)."""

    fidelity: Fidelity
    sea: SeaSpec
    speed_m_s: float
    duration_s: float
    dt_s: float = 0.01
    seed: int = 0
    keep_approximations: tuple[str, ...] = ()
    station_keeping: StationKeeping | bool | None = None

    def __post_init__(self):
        if self.fidelity not in FIDELITIES:
            raise ScenarioError(f"truth.fidelity: unknown {self.fidelity!r}; known: {', '.join(FIDELITIES)}")
        if not (self.dt_s > 0 and self.duration_s > self.dt_s and self.speed_m_s >= 0):
            raise ScenarioError(f"truth: need dt > 0, duration > dt and speed ≥ 0; got dt={self.dt_s!r} s, "
                                f"duration={self.duration_s!r} s, speed={self.speed_m_s!r} m/s")
        if self.fidelity == "model-consistent":
            s = self.sea
            if s.spectrum != "bretschneider" or s.spreading_s or s.changes or s.swell:
                raise ScenarioError("truth: fidelity 'model-consistent' drives the report's shaping filter, so the sea "
                                    "must be a steady long-crested Bretschneider (no spreading, swell or changes)")

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.dt_s))


@dataclass(frozen=True)
class SensorSpec:
    """The measured channels, their sample period ``period_s`` (s, a whole multiple of the physics
    step), noise intensities V (SI: m² s for lengths, rad² s for angles; Rd = V/dt), calibration
    factors (measurement fed to the filter / actual), dropout probability per sample, the
    channels that are disconnected (calibration 0: the filter gets no data from them) and what a bad
    sample (non-finite or implausible for its unit) becomes, ``bad_samples``: ``"dropout"`` or
    ``"refuse"`` (:class:`~shipcast.testbench.run.samples.BadSamplePolicy`)."""

    channels: tuple[str, ...]
    period_s: float
    noise: Mapping[str, float]
    calibration: Mapping[str, float] = field(default_factory=dict)
    dropout: float = 0.0
    disconnected: tuple[str, ...] = ()
    seed: int | None = None
    bad_samples: str = BadSamplePolicy.DROPOUT.value

    def __post_init__(self):
        object.__setattr__(self, "noise", dict(self.noise))
        if self.bad_samples not in BAD_SAMPLES:
            raise ScenarioError(f"sensors.bad_samples: unknown value {self.bad_samples!r}; choose one of: "
                                f"{', '.join(BAD_SAMPLES)}")
        object.__setattr__(self, "calibration", dict(self.calibration))
        for ch in self.channels:
            if ch not in self.noise:
                raise ScenarioError(f"sensors.noise: missing intensity for channel {ch!r}")
        for table in ("noise", "calibration"):
            for ch in getattr(self, table):
                if ch not in self.channels:
                    raise ScenarioError(f"sensors.{table}: {ch!r} is not a measured channel {self.channels}")
        for ch in self.disconnected:
            if ch not in self.channels:
                raise ScenarioError(f"sensors.disconnected: {ch!r} is not a measured channel {self.channels}")
        if not (0 <= self.dropout < 1):
            raise ScenarioError(f"sensors.dropout: probability must be in [0, 1), got {self.dropout!r}")

    def calibration_of(self, channel: str) -> float:
        return 0.0 if channel in self.disconnected else float(self.calibration.get(channel, 1.0))


@dataclass(frozen=True)
class FilterSpec:
    """The Kalman filter: design point, ``mode`` (steady-state gain or time-varying covariance),
    shaping-filter variant, the states the predictor keeps (``()`` = all) and the noise intensities
    the filter assumes (default: the sensors')."""

    design: DesignPoint
    mode: FilterMode = "steady"
    sea_variant: str | None = None
    states: tuple[str, ...] = ()
    noise: Mapping[str, float] = field(default_factory=dict)
    #: S-175 only: number of sea directions of the short-crested filter model (None = derived: 1 for a
    #: long-crested truth sea, ``shipcast.models.s175.DEFAULT_DIRECTIONS`` when its spreading > 0)
    directions: int | None = None
    #: the filter model's sea filter: None/"report" (eq 51) or the DD-963's fitted "order8" | "order10"
    #: (shipcast.sea.rational_spectrum); and its force filters: None/"report" or "fitted" (shipcast.models.fitted_forces)
    spectrum: str | None = None
    forces: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "noise", dict(self.noise))
        if self.mode not in ("steady", "time-varying"):
            raise ScenarioError(f"filter.mode: unknown {self.mode!r}; choose steady or time-varying")


@dataclass(frozen=True)
class DeckPointSpec:
    """A landing spot at body coordinates ``x_m, y_m, z_m`` (m), with the landing-window rule: the
    deck's vertical displacement stays within ±``threshold_m`` (m) for ``window_s`` (s).  The
    predicted flag says "safe" where |ẑ| + ``margin_sigma``·σ(τ) < threshold over the window."""

    x_m: float
    y_m: float
    z_m: float
    threshold_m: float
    window_s: float
    margin_sigma: float = 1.0


@dataclass(frozen=True)
class PredictorSpec:
    """Horizons τ (s) to score and record, the error threshold for the horizon (fraction of the RMS
    motion, default 0.25), the longest horizon ``tmax_s`` of the curve, the issue time ``fan_t0_s``
    of the prediction figures (s after the scoring start) and an optional deck point."""

    horizons_s: tuple[float, ...] = (2.0, 5.0, 10.0)
    threshold: float = 0.25
    tmax_s: float = 30.0
    fan_t0_s: float = 40.0
    deck_point: DeckPointSpec | None = None

    def __post_init__(self):
        if not self.horizons_s or any(h <= 0 for h in self.horizons_s):
            raise ScenarioError(f"predictor.horizons: need positive horizons, got {self.horizons_s!r}")
        if max(self.horizons_s) > self.tmax_s:
            raise ScenarioError(f"predictor.tmax: {self.tmax_s} s is shorter than the longest horizon {max(self.horizons_s)} s")


@dataclass(frozen=True)
class ScoringSpec:
    """Which part of the record is scored: skip the first ``skip_s`` seconds (filter transient)."""

    skip_s: float = 100.0


@dataclass(frozen=True)
class Scenario:
    """One validation run.  ``source`` is the file it came from (for messages)."""

    name: str
    vessel: VesselSpec
    truth: TruthSpec
    sensors: SensorSpec
    filter: FilterSpec
    predictor: PredictorSpec = field(default_factory=PredictorSpec)
    scoring: ScoringSpec = field(default_factory=ScoringSpec)
    description: str = ""
    report_figures: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    estimator: EstimatorSpec = field(default_factory=EstimatorSpec)
    #: the ``[gates]`` table as written (parsed by :func:`shipcast.testbench.scoring.gates.parse_gates` at load)
    gates: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<dict>"

    def __post_init__(self):
        object.__setattr__(self, "report_figures", {k: dict(v) for k, v in self.report_figures.items()})
        dofs = self.vessel.dofs
        allowed = set(dofs) | {f"{d}.vel" for d in dofs} | {f"{d}.acc" for d in dofs}
        for ch in self.sensors.channels:
            if ch not in allowed:
                raise ScenarioError(f"{self.source}: [sensors] channels: {ch!r} is not a channel of group "
                                    f"{self.vessel.group!r} ({', '.join(sorted(allowed))})")
        ratio = self.sensors.period_s / self.truth.dt_s
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ScenarioError(f"{self.source}: [sensors] period: {self.sensors.period_s} s is not a whole multiple "
                                f"of the physics step {self.truth.dt_s} s")
        dt = self.sensors.period_s
        seen: dict[int, float] = {}
        for h in self.predictor.horizons_s:
            lag = round(h / dt)
            if lag < 1 or abs(h / dt - lag) > 1e-6 * max(1.0, h / dt):
                raise ScenarioError(f"{self.source}: [predictor] horizons: {h:g} s is not a whole multiple of the "
                                    f"sensor period {dt:g} s (predictions are issued at the samples)")
            if lag in seen:
                raise ScenarioError(f"{self.source}: [predictor] horizons: {seen[lag]:g} s and {h:g} s are the same "
                                    "horizon")
            seen[lag] = h
        if self.scoring.skip_s >= self.truth.duration_s - self.predictor.tmax_s:
            raise ScenarioError(f"{self.source}: [scoring] skip: {self.scoring.skip_s} s leaves nothing to score in a "
                                f"{self.truth.duration_s} s record with predictions up to {self.predictor.tmax_s} s")
        if self.scoring.skip_s + self.predictor.fan_t0_s >= self.truth.duration_s - dt:
            raise ScenarioError(f"{self.source}: [predictor] fan_t0: {self.predictor.fan_t0_s:g} s after the scoring "
                                f"start ({self.scoring.skip_s:g} s) is past the end of the {self.truth.duration_s:g} s "
                                "record; the prediction figures would be empty")

    @property
    def decimation(self) -> int:
        """Physics steps per sensor sample."""
        return int(round(self.sensors.period_s / self.truth.dt_s))

    def filter_noise(self) -> dict[str, float]:
        """The noise intensity the filter is designed with, per channel (SI)."""
        return {ch: float(self.filter.noise.get(ch, self.sensors.noise[ch])) for ch in self.sensors.channels}

    def to_dict(self) -> dict:
        """A JSON-able dict of the scenario as run, SI units (used in summary.json and the config hash)."""
        d = asdict(self)
        d.pop("source")
        # [filter.design] gives the design point's sea and speed; the rest is the run's (run.setup.design_point)
        d["filter"]["design"] = {k: d["filter"]["design"][k] for k in _DESIGN_KEYS}
        for *path, key in _UNSET_WHEN_NONE:  # an unset key leaves the dict (and hash) as before it existed
            t = d
            for p in path:
                t = t[p]
            if t.get(key) is None:
                t.pop(key, None)
        if not self.vessel.strict:  # the default leaves the dict (and hash) as before the key existed
            d["vessel"].pop("strict")
        if self.vessel.wamit:
            d["vessel"]["wamit"] = dict(self.vessel.wamit)
        else:
            d["vessel"].pop("wamit")
        if self.sensors.bad_samples == BadSamplePolicy.DROPOUT.value:  # likewise
            d["sensors"].pop("bad_samples")
        if not self.gates:
            d.pop("gates")
        if self.estimator == EstimatorSpec():  # the default estimator leaves the dict (and hash) as before
            d.pop("estimator")
        else:
            d["estimator"]["knows"] = list(self.estimator.knows)
        # a change in the file's own terms (at, ramp): the dict (and hash) the scenario always had; one without
        # a heading hashes as before headings existed
        d["truth"]["sea"]["changes"] = [
            {"at_s": c.t_start, "ramp_s": c.t_end - c.t_start, "hs_m": c.hs, "wm_rad_s": c.wm,
             **({} if c.heading is None else {"heading_rad": c.heading})} for c in self.truth.sea.changes]
        return d

    def config_hash(self) -> str:
        """SHA-256 of the canonical JSON of :meth:`to_dict` (the first 16 hex digits); the ``[gates]``
        table is left out (it judges a run, it does not change it)."""
        d = self.to_dict()
        d.pop("gates", None)
        blob = json.dumps(d, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def with_(self, **changes) -> "Scenario":
        """A copy with top-level fields replaced (``truth=replace(s.truth, duration_s=...)``)."""
        return replace(self, **changes)


# ---------------------------------------------------------------------------------------------- parsing
def _parse_sea(ctx: _Ctx, t: Mapping) -> SeaSpec:
    _check_keys(ctx, t, ("hs", "wm", "heading"),
                ("spectrum", "spreading", "gamma", "components", "swell", "changes", "omega_max"))
    spectrum = _choice(ctx, t, "spectrum", SPECTRA, "bretschneider")
    hs = _qty(ctx, t, "hs", "length", lo=MIN_HS_M, hi=30.0)
    wm = _qty(ctx, t, "wm", "frequency", lo=0.05, hi=5.0)
    heading = _qty(ctx, t, "heading", "angle", lo=-2 * math.pi, hi=2 * math.pi)
    swell = None
    if "swell" in t:
        sc = ctx.sub("swell")
        st = t["swell"]
        _check_keys(sc, st, ("hs", "wm"), ("heading",))
        swell = SwellSpec(hs_m=_qty(sc, st, "hs", "length", lo=MIN_HS_M, hi=30.0),
                          wm_rad_s=_qty(sc, st, "wm", "frequency", lo=0.05, hi=5.0),
                          heading_rad=_qty(sc, st, "heading", "angle", heading, lo=-2 * math.pi, hi=2 * math.pi))
    changes = []
    raw_changes = t.get("changes", [])
    if not isinstance(raw_changes, list):
        raise ctx.error("changes", "expected an array of tables [[truth.sea.changes]]")
    for i, ct in enumerate(raw_changes):
        cc = ctx.sub(f"changes[{i}]")
        _check_keys(cc, ct, ("at",), ("ramp", "hs", "wm", "heading"))
        if "hs" not in ct and "wm" not in ct and "heading" not in ct:
            raise cc.error(None, "missing field: give hs, wm and/or heading")
        at, ramp = _qty(cc, ct, "at", "time", lo=0), _qty(cc, ct, "ramp", "time", 0.0, lo=0)
        changes.append(SeaChange(t_start=at, t_end=at + ramp, hs=_qty(cc, ct, "hs", "length", lo=MIN_HS_M, hi=30.0),
                                 wm=_qty(cc, ct, "wm", "frequency", lo=0.05, hi=5.0),
                                 heading=_qty(cc, ct, "heading", "angle", lo=-2 * math.pi, hi=2 * math.pi)))
    try:
        return SeaSpec(hs_m=hs, wm_rad_s=wm, heading_rad=heading, spectrum=spectrum,
                       spreading_s=_number(ctx, t, "spreading", 0.0, lo=0, hi=100),
                       gamma=_number(ctx, t, "gamma", 3.3, lo=1.0, hi=10.0),
                       components=_number(ctx, t, "components", 200, lo=1, hi=MAX_COMPONENTS, integer=True),
                       swell=swell, changes=tuple(changes),
                       omega_max_rad_s=_qty(ctx, t, "omega_max", "frequency", None, lo=1.5 * wm, hi=50.0))
    except ScenarioError as exc:
        raise ctx.wrap(exc) from None


def _parse_station_keeping(ctx: _Ctx, t: Mapping) -> StationKeeping | bool | None:
    """``station_keeping = false`` (off), ``true`` (the defaults) or ``{ period = "150s", damping = 0.7,
    dofs = ["surge", "sway", "yaw"] }`` (each optional); absent: None (the vessel's default)."""
    if "station_keeping" not in t:
        return None
    v = t["station_keeping"]
    if isinstance(v, bool):
        return StationKeeping() if v else False
    if not isinstance(v, Mapping):
        raise ctx.error("station_keeping", f"expected true, false or a table {{ period = \"150s\", damping = 0.7 }}, "
                                           f"got {v!r}")
    sub = ctx.sub("station_keeping")
    _check_keys(sub, v, (), ("period", "damping", "dofs"))
    base = StationKeeping()
    try:
        return StationKeeping(period_s=_qty(sub, v, "period", "time", base.period_s, lo=0, lo_open=True, hi=1e5),
                              damping=_number(sub, v, "damping", base.damping, lo=0, hi=10),
                              dofs=_str_list(sub, v, "dofs", base.dofs))
    except StationKeepingError as exc:
        raise sub.error(None, str(exc)) from None


def _parse_truth(ctx: _Ctx, t: Mapping) -> TruthSpec:
    _check_keys(ctx, t, ("fidelity", "speed", "duration", "sea"),
                ("dt", "seed", "keep_approximations", "station_keeping"))
    fidelity = _choice(ctx, t, "fidelity", FIDELITIES, required=True)
    sea = _parse_sea(ctx.sub("sea"), t["sea"])
    seed = _number(ctx, t, "seed", 0, lo=0, hi=2**63 - 1, integer=True)
    try:
        return TruthSpec(fidelity=fidelity, sea=sea,
                         speed_m_s=_qty(ctx, t, "speed", "speed", lo=0, hi=30.0),
                         duration_s=_qty(ctx, t, "duration", "time", lo=0, lo_open=True, hi=MAX_DURATION_S),
                         dt_s=_qty(ctx, t, "dt", "time", 0.01, lo=1e-4, hi=0.1),
                         seed=seed, keep_approximations=_str_list(ctx, t, "keep_approximations"),
                         station_keeping=_parse_station_keeping(ctx, t))
    except ScenarioError as exc:
        raise ctx.wrap(exc) from None


def _parse_sensors(ctx: _Ctx, t: Mapping, group: str) -> SensorSpec:
    _check_keys(ctx, t, ("channels", "period"), ("noise", "calibration", "dropout", "disconnected", "seed", "preset",
                                                      "bad_samples"))
    preset = _choice(ctx, t, "preset", SENSOR_PRESETS, "report")
    channels = _str_list(ctx, t, "channels")
    if not channels:
        raise ctx.error("channels", "need at least one channel")
    noise_t = t.get("noise", {})
    nctx = ctx.sub("noise")
    if not isinstance(noise_t, Mapping):
        raise ctx.error("noise", f"expected a table channel = intensity, got {noise_t!r}")
    noise = {}
    period = _qty(ctx, t, "period", "time", lo=1e-4, hi=10.0)
    for ch in channels:
        if ch in noise_t:
            noise[ch] = _intensity(nctx, ch, noise_t[ch], ch)
        elif preset == "mru":
            if ch not in MRU_SIGMA:
                raise nctx.error(ch, f"missing field: the 'mru' preset has no figure for channel {ch!r} "
                                     f"(it has {', '.join(MRU_SIGMA)}); give its intensity")
            noise[ch] = MRU_SIGMA[ch] ** 2 * period
        elif ch in REPORT_NOISE.get(group, {}) or any(ch in v for v in REPORT_NOISE.values()):
            noise[ch] = next(v[ch] for v in REPORT_NOISE.values() if ch in v)  # the report's V for that channel
        else:
            raise nctx.error(ch, "missing field: no noise intensity given and the report has no default for it")
    for ch in noise_t:
        if ch not in channels:
            raise nctx.error(ch, f"unknown key: not a measured channel ({', '.join(channels)})")
    cal_t = t.get("calibration", {})
    cctx = ctx.sub("calibration")
    if not isinstance(cal_t, Mapping):
        raise ctx.error("calibration", f"expected a table channel = factor, got {cal_t!r}")
    calibration = {}
    for ch in cal_t:
        if ch not in channels:
            raise cctx.error(ch, f"unknown key: not a measured channel ({', '.join(channels)})")
        calibration[ch] = _number(cctx, cal_t, ch, lo=0.0, hi=10.0)
    return SensorSpec(channels=channels, period_s=period, noise=noise, calibration=calibration,
                      dropout=_number(ctx, t, "dropout", 0.0, lo=0.0, hi=0.99),
                      disconnected=_str_list(ctx, t, "disconnected", choices=channels),
                      seed=_number(ctx, t, "seed", None, lo=0, integer=True),
                      bad_samples=_choice(ctx, t, "bad_samples", BAD_SAMPLES, BadSamplePolicy.DROPOUT.value))


def _parse_filter(ctx: _Ctx, t: Mapping, truth: TruthSpec, channels) -> FilterSpec:
    _check_keys(ctx, t, (), ("mode", "sea_variant", "states", "noise", "design", "directions", "spectrum", "forces"))
    d = t.get("design", {})
    dctx = ctx.sub("design")
    _check_keys(dctx, d, (), ("speed", "heading", "hs", "wm"))
    design = DesignPoint(speed_m_s=_qty(dctx, d, "speed", "speed", truth.speed_m_s, lo=0, hi=30.0),
                         heading_rad=_qty(dctx, d, "heading", "angle", truth.sea.heading_rad,
                                          lo=-2 * math.pi, hi=2 * math.pi),
                         hs_m=_qty(dctx, d, "hs", "length", truth.sea.hs_m, lo=MIN_HS_M, hi=30.0),
                         wm_rad_s=_qty(dctx, d, "wm", "frequency", truth.sea.wm_rad_s, lo=0.05, hi=5.0))
    noise_t = t.get("noise", {})
    nctx = ctx.sub("noise")
    if not isinstance(noise_t, Mapping):
        raise ctx.error("noise", f"expected a table channel = intensity, got {noise_t!r}")
    noise = {}
    for ch, raw in noise_t.items():
        if ch not in channels:
            raise nctx.error(ch, f"unknown key: not a measured channel ({', '.join(channels)})")
        noise[ch] = _intensity(nctx, ch, raw, ch)
    sv = t.get("sea_variant")
    if sv is not None and sv not in SEA_VARIANTS:
        raise ctx.error("sea_variant", f"unknown value {sv!r}; choose one of: {', '.join(SEA_VARIANTS)}")
    if t.get("states"):
        raise ctx.error("states", "reduced-state prediction is not implemented: the predictor keeps every state of "
                        "the filter model; remove the key")
    return FilterSpec(design=design, mode=_choice(ctx, t, "mode", ("steady", "time-varying"), "steady"),
                      sea_variant=sv, states=_str_list(ctx, t, "states"), noise=noise,
                      directions=_number(ctx, t, "directions", None, lo=1, hi=15, integer=True),
                      spectrum=_choice(ctx, t, "spectrum", SPECTRUM_MODELS, None),
                      forces=_choice(ctx, t, "forces", FORCE_MODELS, None))


def _parse_predictor(ctx: _Ctx, t: Mapping) -> PredictorSpec:
    _check_keys(ctx, t, (), ("horizons", "threshold", "tmax", "fan_t0", "deck_point"))
    horizons = (2.0, 5.0, 10.0)
    if "horizons" in t:
        raw = t["horizons"]
        if not isinstance(raw, list) or not raw:
            raise ctx.error("horizons", f"expected a list of times such as ['2s', '5s'], got {raw!r}")
        horizons = tuple(_qty(ctx, {"horizons": h}, "horizons", "time", lo=0, lo_open=True, hi=600.0) for h in raw)
    deck = None
    if "deck_point" in t:
        dc = ctx.sub("deck_point")
        dt_ = t["deck_point"]
        _check_keys(dc, dt_, ("x", "y", "z", "threshold", "window"), ("margin",))
        deck = DeckPointSpec(x_m=_qty(dc, dt_, "x", "length", lo=-500, hi=500),
                             y_m=_qty(dc, dt_, "y", "length", lo=-100, hi=100),
                             z_m=_qty(dc, dt_, "z", "length", lo=-100, hi=100),
                             threshold_m=_qty(dc, dt_, "threshold", "length", lo=0, lo_open=True, hi=50),
                             window_s=_qty(dc, dt_, "window", "time", lo=0, lo_open=True, hi=120),
                             margin_sigma=_number(dc, dt_, "margin", 1.0, lo=0.0, hi=10.0))
    try:
        return PredictorSpec(horizons_s=horizons, threshold=_number(ctx, t, "threshold", 0.25, lo=0, lo_open=True, hi=1),
                             tmax_s=_qty(ctx, t, "tmax", "time", 30.0, lo=0, lo_open=True, hi=600),
                             fan_t0_s=_qty(ctx, t, "fan_t0", "time", 40.0, lo=0), deck_point=deck)
    except ScenarioError as exc:
        raise ctx.wrap(exc) from None


def _parse_estimator(ctx: _Ctx, t: Mapping) -> EstimatorSpec:
    _check_keys(ctx, t, (), ("kind", "params", "knows"))
    kind = t.get("kind", "report-kf")
    if not isinstance(kind, str) or not kind.strip():
        raise ctx.error("kind", f"expected an estimator name or 'module:Class', got {kind!r}")
    params = t.get("params", {})
    if not isinstance(params, Mapping):
        raise ctx.error("params", f"expected a table of the estimator's parameters, got {params!r}")
    return EstimatorSpec(kind=kind, params=dict(params), knows=_str_list(ctx, t, "knows", choices=KNOWABLE))


def scenario_from_dict(data: Mapping[str, Any], *, source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from the parsed TOML ``data``; ``source`` names it in messages."""
    top = _Ctx(source)
    _check_keys(top, data, ("name", "vessel", "truth", "sensors"),
                ("description", "filter", "predictor", "scoring", "report_figures", "estimator", "gates"))
    name = data["name"]
    if not isinstance(name, str) or not _SAFE_NAME.fullmatch(name):
        raise top.error("name", f"expected a file-name-safe name (letters, digits, - _ ., starting with a letter, "
                        f"digit or _; it names the output folder), got {name!r}")
    vctx = top.sub("vessel")
    vt = data["vessel"]
    _check_keys(vctx, vt, ("group",), ("name", "file", "strict", "wamit", "roll_damping_ratio"))
    if not isinstance(vt.get("strict", False), bool):
        raise vctx.error("strict", f"expected true or false, got {vt['strict']!r}")
    if "name" in vt and "file" in vt:
        raise vctx.error("file", "give a vessel name or a database file, not both")
    vfile = vt.get("file")
    if vfile is not None and (not isinstance(vfile, str) or not vfile.strip()):
        raise vctx.error("file", f"expected a path to a vessel database file, got {vfile!r}")
    if vfile is None:
        vname = vt.get("name", "dd963")
        known = registered()
        if vname not in known:
            raise vctx.error("name", f"unknown value {vname!r}; choose one of: {', '.join(known)} "
                                     "(or give file = \"PATH\" for a database file)")
    else:
        vname = Path(vfile).stem
    wamit = ()
    if "wamit" in vt:
        if vfile is None or Path(vfile).suffix.lower() not in WAMIT_SUFFIXES \
                and not vfile.lower().endswith((".3.gz", ".2.gz")):
            raise vctx.error("wamit", "only with file = a WAMIT set (.1, .3, .hst …): the scales and particulars "
                                      "such a set lacks")
        try:
            wamit = tuple(sorted(wamit_options(vt["wamit"], where=f"{source}: vessel.wamit").items()))
        except VesselDataError as exc:
            raise ScenarioError(str(exc)) from None
    ratio = vt.get("roll_damping_ratio")
    if ratio is not None:
        if vfile is None:
            raise vctx.error("roll_damping_ratio", "only with file = a database file (a built-in vessel has its own)")
        try:
            ratio = check_roll_damping_ratio(ratio, where=f"{source}: vessel.roll_damping_ratio")
        except VesselDataError as exc:
            raise ScenarioError(str(exc)) from None
    vessel = VesselSpec(name=vname, file=vfile, strict=vt.get("strict", False), wamit=wamit, roll_damping_ratio=ratio,
                        group=_choice(vctx, vt, "group", tuple(GROUP_DOFS), required=True))
    truth = _parse_truth(top.sub("truth"), data["truth"])
    sensors = _parse_sensors(top.sub("sensors"), data["sensors"], vessel.group)
    filt = _parse_filter(top.sub("filter"), data.get("filter", {}), truth, sensors.channels)
    if filt.directions is not None:
        vobj = _vessel_object(vctx, vessel, source)
        if not getattr(vobj, "directional_filter", False):
            raise top.sub("filter").error("directions", "the directional (short-crested) filter model exists for "
                                          "database vessels (of the shipped ones, the S-175 only), not for "
                                          f"{vobj.name!r}; remove the key")
        if filt.directions > 1 and not truth.sea.spreading_s > 0:
            raise top.sub("filter").error("directions", f"{filt.directions} directions need a short-crested sea "
                                          "([truth.sea] spreading > 0); a long-crested sea is directions = 1")
    predictor = _parse_predictor(top.sub("predictor"), data.get("predictor", {}))
    sctx = top.sub("scoring")
    st = data.get("scoring", {})
    _check_keys(sctx, st, (), ("skip",))
    scoring = ScoringSpec(skip_s=_qty(sctx, st, "skip", "time", 100.0, lo=0))
    figs_t = data.get("report_figures", {})
    fctx = top.sub("report_figures")
    _check_keys(fctx, figs_t, (), FIGURE_KINDS)
    figs = {}
    for kind, table in figs_t.items():
        kctx = fctx.sub(kind)
        if not isinstance(table, Mapping) or not all(isinstance(v, str) for v in table.values()):
            raise fctx.error(kind, f"expected a table dof = 'figure number', got {table!r}")
        _check_keys(kctx, table, (), vessel.dofs)
        for dof, num in table.items():
            if not _FIGURE_NUMBER.fullmatch(num):
                raise kctx.error(dof, f"expected a figure number such as '4.4' (it becomes part of a file name), "
                                 f"got {num!r}")
        figs[kind] = dict(table)
    estimator = _parse_estimator(top.sub("estimator"), data.get("estimator", {}))
    gates = data.get("gates", {})
    gate_spec = parse_gates(gates, source=source) if gates else None  # every problem found at load, by key
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise top.error("description", f"expected a string, got {desc!r}")
    try:
        scn = Scenario(name=name, vessel=vessel, truth=truth, sensors=sensors, filter=filt, predictor=predictor,
                       scoring=scoring, description=desc, report_figures=figs, estimator=estimator,
                       gates=dict(gates), source=source)
    except ScenarioError as exc:
        msg = str(exc)
        raise ScenarioError(msg if msg.startswith(source) else f"{source}: {msg}") from None
    if gate_spec is not None:  # a gate on an output the run does not score: now, not after the simulation
        deck = scn.vessel.dofs if predictor.deck_point is not None else None
        check_gate_outputs(gate_spec, scored_outputs(scn.vessel.dofs, deck_dofs=deck))
    return scn


def _vessel_object(ctx: _Ctx, spec: VesselSpec, source: str):
    try:
        if spec.file:
            p = Path(spec.file)
            if not p.is_absolute() and source not in ("<dict>", ""):
                p = Path(source).parent / p
            return vessel_from_file(p, strict=spec.strict, wamit=dict(spec.wamit),
                                    roll_damping_ratio=spec.roll_damping_ratio)
        return get_vessel(spec.name)
    except VesselLookupError as exc:
        raise ctx.error("file" if spec.file else "name", str(exc)) from None


def vessel_object(scn: Scenario):
    """The scenario's vessel object (:mod:`shipcast.vessel`): ``[vessel] file`` (relative to the scenario
    file) or ``[vessel] name`` through the registry; a ScenarioError naming the key if it cannot be had."""
    return _vessel_object(_Ctx(scn.source).sub("vessel"), scn.vessel, scn.source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate the scenario TOML file at ``path`` (a path, or a shipped scenario's name)."""
    p = Path(path)
    if not p.exists() and not p.suffix:
        p = paths.shipped_scenario(p.name) or p
    if not p.exists():
        raise FileNotFoundError(f"scenario file not found: {path} (shipped scenarios: "
                                f"{', '.join(paths.shipped_scenarios())})")
    if p.is_dir():
        raise ScenarioError(f"{p}: is a folder, not a scenario file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{p}: cannot read the scenario file ({exc.strerror or exc})") from None
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ScenarioError(f"{p}: the file is UTF-16 text; TOML must be UTF-8 (save it as UTF-8)")
    if b"\x00" in raw:
        raise ScenarioError(f"{p}: not a text file (it holds NUL bytes); a scenario is a UTF-8 TOML file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{p}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); TOML must "
                            "be UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{p}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, source=str(p))


def scenarios_dir() -> Path:
    """The shipped scenarios' folder: inside the installed package, or the repository's ``bench/scenarios``."""
    return paths.scenarios_dir()


def default_scenario_path() -> Path:
    """The default case of ``shipcast run``: DD-963, sway-roll-yaw, sea state 5, model-consistent."""
    return scenarios_dir() / "dd963_sry_ss5_model.toml"
