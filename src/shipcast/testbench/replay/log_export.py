"""A run's motion-log header and back: what ``replay`` needs to rebuild the run's estimator and its scoring.

``shipcast run --export-log FILE.csv`` writes the run's sensor stream with :func:`shipcast.io.logs.write_log`;
:func:`export_header` is its ``# header:`` JSON (SI, radians), :func:`export_columns` its columns.  The
header holds the run's scenario as far as the estimator and the scores see it:

* ``vessel``: ``name`` (a registered vessel) or ``file`` (absolute path of a database file), ``group``;
* ``sensors``: ``channels``, ``period_s`` (s), ``noise_intensity`` {channel: V} (m² s or rad² s);
* ``filter``: ``mode``, ``sea_variant``, ``noise_intensity`` (what the filter assumes), ``states``,
  ``directions``;
* ``design_point``: ``speed_m_s``, ``heading_rad`` (the report's φ), ``hs_m``, ``wm_rad_s``, and the sea's
  ``spectrum``, ``gamma``, ``spreading_s`` the design takes from the truth's;
* ``truth``: ``fidelity``, ``speed_m_s``, ``duration_s``, ``dt_s``, ``seed`` (the estimator's rng is spawned
  from it), ``station_keeping``, ``sea`` (hs_m, wm_rad_s, heading_rad: what ``knows = ["sea"]`` grants);
* ``predictor`` (``horizons_s``, ``threshold``, ``tmax_s``, ``fan_t0_s``, ``deck_point``), ``scoring``
  (``skip_s``), ``estimator`` (``kind``, ``params``, ``knows``), ``engine``;
* ``columns`` / ``truth_columns``: the ``--columns`` / ``--truth-columns`` mappings that read it back.

:func:`scenario_from_header` rebuilds the :class:`~shipcast.testbench.scenario.schema.Scenario` (a missing or bad
key is a :class:`LogHeaderError` naming the file and the key) and :func:`truth_data_from_log` the
:class:`~shipcast.truth.record.TruthData`, so that ``run_scenario(scn, truth=td)`` scores a replay with the
runner's own code.  The values are written with 17 significant digits, so the round trip is exact.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...conventions import GROUP_DOFS, ShipcastError
from ...hydro.external.station_keeping import StationKeeping, StationKeepingError
from ...truth.record import TruthData
from ...vessel import registered
from ..scenario.schema import (DeckPointSpec, DesignPoint, EstimatorSpec, FilterSpec, PredictorSpec, Scenario, ScenarioError,
                       ScoringSpec, SeaSpec, SensorSpec, TruthSpec, VesselSpec)

__all__ = ["EXPORT_FORMAT", "LogHeaderError", "export_header", "export_columns", "scenario_from_header",
           "truth_data_from_log", "is_export_header"]

#: the header key that marks a log written by ``shipcast run --export-log`` (its value: the format version)
EXPORT_FORMAT = "shipcast_export"


class LogHeaderError(ShipcastError):
    """A log header that cannot rebuild a run: the message names the file and the header key."""


def is_export_header(header: Mapping[str, Any]) -> bool:
    return EXPORT_FORMAT in header


def export_columns(result) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(t (N,) s, {channel: measurements (N,)}, {name: truth (N,)}) of a run's Result, SI, shipcast frame:
    the measured channels as the estimator received them (NaN = dropout) and every truth series."""
    t = np.asarray(result.t, float)
    meas = {c: np.asarray(result.series("meas", c), float) for c in result.scenario.sensors.channels}
    truth = {k.name: np.asarray(result.store[k], float) for k in result.keys("truth")
             if np.ndim(result.store[k]) == 1 and np.shape(result.store[k]) == t.shape}
    return t, meas, truth


def export_header(scn: Scenario, *, engine: str, truth_columns: Mapping[str, str]) -> dict[str, Any]:
    """The ``# header:`` JSON of ``scn``'s exported log (see the module doc); ``truth_columns`` {truth name:
    its column in the log} (named by the log writer, :func:`shipcast.io.logs.truth_columns`)."""
    v = scn.vessel
    vessel: dict[str, Any] = {"group": v.group}
    if v.file:
        p = Path(v.file)
        if not p.is_absolute() and scn.source not in ("<dict>", ""):
            p = Path(scn.source).parent / p
        vessel["file"] = str(p.resolve())
    else:
        vessel["name"] = v.name
    s, tr, f, pr = scn.truth.sea, scn.truth, scn.filter, scn.predictor
    sk = tr.station_keeping
    dp = pr.deck_point
    ch = list(scn.sensors.channels)
    return {
        EXPORT_FORMAT: 1,
        "scenario": scn.name,
        "config_hash": scn.config_hash(),
        "engine": engine,
        "vessel": vessel,
        "sensors": {"channels": ch, "period_s": scn.sensors.period_s,
                    "noise_intensity": {c: float(scn.sensors.noise[c]) for c in ch}},
        "filter": {"mode": f.mode, "sea_variant": f.sea_variant, "noise_intensity": dict(f.noise),
                   "states": list(f.states), "directions": f.directions},
        "design_point": {"speed_m_s": f.design.speed_m_s, "heading_rad": f.design.heading_rad,
                         "hs_m": f.design.hs_m, "wm_rad_s": f.design.wm_rad_s, "spectrum": s.spectrum,
                         "gamma": s.gamma, "spreading_s": s.spreading_s},
        "truth": {"fidelity": tr.fidelity, "speed_m_s": tr.speed_m_s, "duration_s": tr.duration_s, "dt_s": tr.dt_s,
                  "seed": tr.seed, "station_keeping": asdict(sk) if isinstance(sk, StationKeeping) else sk,
                  "sea": {"hs_m": s.hs_m, "wm_rad_s": s.wm_rad_s, "heading_rad": s.heading_rad}},
        "predictor": {"horizons_s": list(pr.horizons_s), "threshold": pr.threshold, "tmax_s": pr.tmax_s,
                      "fan_t0_s": pr.fan_t0_s, "deck_point": None if dp is None else asdict(dp)},
        "scoring": {"skip_s": scn.scoring.skip_s},
        "estimator": {"kind": scn.estimator.kind, "params": dict(scn.estimator.params),
                      "knows": list(scn.estimator.knows)},
        "columns": {"t": "t", **{c: c for c in ch}},
        "truth_columns": dict(truth_columns),
    }


class _Header:
    """Typed look-ups in a header, each failure one line naming the file and the dotted key."""

    def __init__(self, header: Mapping[str, Any], path: str):
        self.h, self.path = header, path

    def err(self, key: str, problem: str) -> LogHeaderError:
        return LogHeaderError(f"{self.path}: header key {key!r}: {problem}")

    def get(self, key: str, kind=None, *, optional: bool = False, default=None):
        cur: Any = self.h
        parts = key.split(".")
        for i, p in enumerate(parts):
            if not isinstance(cur, Mapping) or p not in cur:
                if optional:
                    return default
                missing = ".".join(parts[: i + 1])
                raise self.err(missing, "missing (a log written by `shipcast run --export-log` has it)")
            cur = cur[p]
        if kind is float:
            if isinstance(cur, bool) or not isinstance(cur, (int, float)) or not np.isfinite(cur):
                raise self.err(key, f"expected a finite number (SI), got {cur!r}")
            return float(cur)
        if kind is not None and not isinstance(cur, kind):
            raise self.err(key, f"expected {getattr(kind, '__name__', kind)}, got {cur!r}")
        return cur


def scenario_from_header(header: Mapping[str, Any], *, path: str | Path) -> Scenario:
    """The :class:`Scenario` an exported log's header describes (see the module doc).

    Raises :class:`LogHeaderError` ``"FILE: header key 'design_point.hs_m': missing …"`` for a key that is
    missing or unusable (an unknown vessel, a group that does not exist …)."""
    path = str(path)
    h = _Header(header, path)
    if not header:
        raise h.err(EXPORT_FORMAT, "the log has no '# header:' line; scoring against truth columns with the "
                                   "runner's scores needs a log written by `shipcast run --export-log`")
    h.get(EXPORT_FORMAT)
    group = h.get("vessel.group", str)
    if group not in GROUP_DOFS:
        raise h.err("vessel.group", f"unknown group {group!r}; known: {', '.join(GROUP_DOFS)}")
    vfile = h.get("vessel.file", str, optional=True)
    if vfile is None:
        vname = h.get("vessel.name", str)
        if vname not in registered():
            raise h.err("vessel.name", f"unknown vessel {vname!r}; registered: {', '.join(registered())}")
        vspec = VesselSpec(name=vname, group=group)
    else:
        if not Path(vfile).is_file():
            raise h.err("vessel.file", f"{vfile!r}: no such vessel database file")
        vspec = VesselSpec(name=Path(vfile).stem, group=group, file=vfile)
    channels = tuple(h.get("sensors.channels", list))
    noise = {c: h.get(f"sensors.noise_intensity.{c}", float) for c in channels}
    sk = h.get("truth.station_keeping", optional=True)
    try:
        sk = StationKeeping(**sk) if isinstance(sk, Mapping) else sk
    except (TypeError, StationKeepingError) as exc:
        raise h.err("truth.station_keeping", str(exc)) from None
    dpt = h.get("predictor.deck_point", optional=True)
    try:
        deck = None if dpt is None else DeckPointSpec(**dpt)
    except TypeError as exc:
        raise h.err("predictor.deck_point", str(exc)) from None
    fn = h.get("filter.noise_intensity", Mapping, optional=True, default={})
    try:
        sea = SeaSpec(hs_m=h.get("truth.sea.hs_m", float), wm_rad_s=h.get("truth.sea.wm_rad_s", float),
                      heading_rad=h.get("truth.sea.heading_rad", float), spectrum=h.get("design_point.spectrum", str),
                      gamma=h.get("design_point.gamma", float), spreading_s=h.get("design_point.spreading_s", float))
        truth = TruthSpec(fidelity=h.get("truth.fidelity", str), sea=sea, speed_m_s=h.get("truth.speed_m_s", float),
                          duration_s=h.get("truth.duration_s", float), dt_s=h.get("truth.dt_s", float),
                          seed=int(h.get("truth.seed", int)), station_keeping=sk)
        design = DesignPoint(speed_m_s=h.get("design_point.speed_m_s", float),
                             heading_rad=h.get("design_point.heading_rad", float),
                             hs_m=h.get("design_point.hs_m", float), wm_rad_s=h.get("design_point.wm_rad_s", float))
        filt = FilterSpec(design=design, mode=h.get("filter.mode", str),
                          sea_variant=h.get("filter.sea_variant", optional=True),
                          states=tuple(h.get("filter.states", list, optional=True, default=[])),
                          noise={c: float(v) for c, v in fn.items()},
                          directions=h.get("filter.directions", optional=True))
        pred = PredictorSpec(horizons_s=tuple(float(x) for x in h.get("predictor.horizons_s", list)),
                             threshold=h.get("predictor.threshold", float), tmax_s=h.get("predictor.tmax_s", float),
                             fan_t0_s=h.get("predictor.fan_t0_s", float), deck_point=deck)
        est = EstimatorSpec(kind=h.get("estimator.kind", str, optional=True, default="report-kf"),
                            params=h.get("estimator.params", Mapping, optional=True, default={}),
                            knows=tuple(h.get("estimator.knows", list, optional=True, default=[])))
        return Scenario(name=str(h.get("scenario", str, optional=True, default="replay")), vessel=vspec, truth=truth,
                        sensors=SensorSpec(channels=channels, period_s=h.get("sensors.period_s", float), noise=noise),
                        filter=filt, predictor=pred, scoring=ScoringSpec(skip_s=h.get("scoring.skip_s", float)),
                        estimator=est, source=path)
    except ScenarioError as exc:  # a section's own check: its message names the key (sensors.noise …)
        raise LogHeaderError(f"{path}: header: {str(exc).removeprefix(path + ': ')}") from None


def truth_data_from_log(scn: Scenario, *, t: np.ndarray, channels: Mapping[str, np.ndarray],
                        truth: Mapping[str, np.ndarray], path: str | Path) -> TruthData:
    """The :class:`TruthData` of a log for ``scn``: ``t`` (N,) s, the measured ``channels`` and the ``truth``
    series (SI).  Every sensor channel and the truth of every DOF of the group must be there (a deck point's
    outputs too, where the header has one: the runner raises for a missing one); the samples must sit on the sensor clock (t_i = t_0 + i·period), as the runner's
    scoring indexes horizons in samples."""
    missing = [c for c in scn.sensors.channels if c not in channels]
    if missing:
        raise LogHeaderError(f"{path}: header key 'sensors.channels' names {missing}, which --columns does not map")
    lack = [n for n in scn.vessel.dofs if n not in truth]
    if lack:
        raise LogHeaderError(f"{path}: --truth-columns gives no truth for {lack} (the runner scores every DOF of "
                             f"group {scn.vessel.group!r})")
    t = np.asarray(t, float)
    dt = scn.sensors.period_s
    if t.size > 1:
        off = np.abs(np.diff(t) - dt)
        if off.max() > 1e-6 * dt:
            i = int(np.argmax(off))
            raise LogHeaderError(f"{path}: header key 'sensors.period_s' = {dt:g} s, but the samples at "
                                 f"t = {t[i]:.9g} s and {t[i + 1]:.9g} s are {t[i + 1] - t[i]:.9g} s apart")
    return TruthData(t=t, truth={k: np.asarray(v, float) for k, v in truth.items()},
                     meas={c: np.asarray(channels[c], float) for c in scn.sensors.channels},
                     info={"engine": "log", "file": str(path)})
