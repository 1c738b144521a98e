"""Sweep files: a base scenario and its axes (speed × heading × sea state × seed × estimator), parsed into cases.

A sweep file is TOML (notes/scaling.md has the whole format)::

    base = "dd963_5dof_deck_model"   # a shipped scenario's name, or a path relative to the sweep file
    [axes]
    speed = ["5kn", "10kn", "15kn", "20kn"]
    heading = { from = "15deg", to = "165deg", step = "25deg" }     # end point included
    sea = [{ hs = "2m", wm = "0.8rad/s" }, { hs = "4m", tp = "10.5s", p = 0.4 }]
    seed = [1, 2, 3, 4]
    [overrides]
    "truth.duration" = "1800s"
    [limits]                          # deck limits of the operability (RMS), optional
    roll = "2.5deg"
    pitch = "1.5deg"
    heave_velocity = "1.0m/s"

Every axis is optional (a missing axis keeps the base scenario's value).  Headings are the report's
relative heading φ (0 = head seas, π = following seas), like scenarios.  A sea state is Hs with the
modal frequency ωm or the peak period Tp (ωm = 2π/Tp, the Bretschneider spectrum's modal = peak
frequency); ``p`` gives its probability in a scatter diagram: either every sea state has one and
they sum to 1, or none has one (then they weigh equally).  The filter's design point follows the truth
unless the base scenario sets ``[filter.design]`` itself.

Each case is the base scenario's TOML with the axis values and the overrides written into it (the
estimator axis sets ``[estimator] kind``), parsed by :func:`shipcast.testbench.scenario.schema.scenario_from_dict`,
so a case is validated exactly like a scenario file.  Its :func:`case_hash` covers the resolved scenario,
the vessel's description (with the content hash of the data file it reads), the estimator's identity and
version (for a plugin, the hash of its source files: :mod:`shipcast.testbench.campaign.case_identity`) and
shipcast's version: the key by which a sweep resumes.

Before any case is built the size is checked: the product of the axes' lengths (and each range's length)
must not exceed ``max_cases`` (:data:`MAX_CASES` unless the caller allows more).  Two values of one axis
that are the same quantity written twice (``5.1444444m/s`` and ``10kn``; ``-350deg`` and ``10deg``) are
refused, and seeds are integers in [0, 2**63 − 1].

Every problem is a :class:`SweepError` (a :class:`shipcast.conventions.ShipcastError`) naming the file,
the key and the value.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from shipcast import units
from shipcast.conventions import ShipcastError
from shipcast.paths import shipped_scenario, shipped_scenarios, shipped_sweeps

from shipcast.estimation.registry import BUILTINS

from ..run.setup import resolve_vessel
from ..scenario.schema import Scenario, ScenarioError, scenario_from_dict
from ..scenario.truth_adapter import truth_config
from .case_identity import estimator_version, shipcast_version

__all__ = ["SweepError", "ScatterSea", "DeckLimits", "Case", "Sweep", "load_sweep", "sweep_from_dict", "case_hash",
           "AXES", "BUILTIN_ESTIMATOR", "STANAG_4154_LIMITS", "estimator_version", "MAX_CASES", "MAX_SEED"]

#: the axes a sweep may move, in the order cases are enumerated (the last varies fastest)
AXES = ("speed", "heading", "sea", "seed", "estimator")
#: the report's Kalman filter and predictor: the default ``[estimator] kind`` of a scenario
BUILTIN_ESTIMATOR = "report-kf"
_TOP_KEYS = ("base", "name", "description", "axes", "overrides", "limits")
#: probabilities of a scatter diagram must sum to 1 within this (a diagram printed to 4 decimals)
_P_TOL = 1e-4
#: the most cases a sweep may expand to unless the caller allows more (``shipcast sweep --max-cases``)
MAX_CASES = 100_000
#: seeds are integers in [0, MAX_SEED]: what a signed 64-bit column (the results table) holds
MAX_SEED = 2**63 - 1
#: two axis values closer than this are one value written twice (SI: m/s, rad, m, rad/s); a unit
#: conversion's rounding (5.1444444 m/s against 10 kn) is ~1e-8
_SAME = 1e-6
#: the scenario keys each axis writes
_AXIS_KEYS = {"truth.speed": "speed", "truth.seed": "seed", "truth.sea.heading": "heading", "truth.sea.hs": "sea",
              "truth.sea.wm": "sea", "estimator.kind": "estimator"}


class SweepError(ShipcastError):
    """A malformed sweep file: the message names the file, the key and the problem."""


@dataclass(frozen=True)
class ScatterSea:
    """One row of the sweep's scatter diagram: significant height ``hs_m`` (m), modal frequency ``wm_rad_s``
    (rad/s), its probability (None = not given) and its position ``index`` in the file.  Not a
    :class:`shipcast.conventions.SeaState`: the heading is an axis of its own, crossed with every row."""

    index: int
    hs_m: float
    wm_rad_s: float
    probability: float | None = None


@dataclass(frozen=True)
class DeckLimits:
    """Deck-motion limits of the operability, as RMS values (None = not applied): roll and pitch (rad),
    heave velocity (m/s; of the deck point's vertical motion when the scenario has one)."""

    roll_rad: float | None = None
    pitch_rad: float | None = None
    heave_velocity_m_s: float | None = None

    def applied(self) -> dict[str, float]:
        return {k: v for k, v in (("roll", self.roll_rad), ("pitch", self.pitch_rad),
                                  ("heave_velocity", self.heave_velocity_m_s)) if v is not None}


#: NATO STANAG 4154's ship-motion limits for helicopter operations used as the example (RMS)
STANAG_4154_LIMITS = DeckLimits(roll_rad=math.radians(2.5), pitch_rad=math.radians(1.5), heave_velocity_m_s=1.0)


@dataclass(frozen=True)
class Case:
    """One case: its position ``index`` in the sweep, the axis values (SI: ``speed_m_s``, ``heading_rad``,
    the sea state, ``seed``, ``estimator``), the resolved :class:`Scenario` and its resume key ``config_hash``."""

    index: int
    speed_m_s: float
    heading_rad: float
    sea: ScatterSea
    seed: int
    estimator: str
    scenario: Scenario
    config_hash: str

    def axis_values(self) -> dict[str, Any]:
        """The axis columns of this case's rows in the results table."""
        return {"case_index": self.index, "speed_m_s": self.speed_m_s, "heading_rad": self.heading_rad,
                "sea_index": self.sea.index, "hs_m": self.sea.hs_m, "wm_rad_s": self.sea.wm_rad_s,
                "sea_probability": math.nan if self.sea.probability is None else self.sea.probability,
                "seed": self.seed, "estimator": self.estimator}


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: its cases in enumeration order, the sea states, the deck limits and provenance."""

    name: str
    source: str
    base: str
    cases: tuple[Case, ...]
    seas: tuple[ScatterSea, ...]
    limits: DeckLimits
    overrides: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    #: {axis: number of values} in enumeration order; their product is ``len(cases)``
    shape: Mapping[str, int] = field(default_factory=dict)
    #: SHA-256 (16 hex digits) of what decides the set of cases: the base, the axes and the overrides
    fingerprint: str = ""

    @property
    def weighted(self) -> bool:
        """True when the sea states carry scatter-diagram probabilities."""
        return all(s.probability is not None for s in self.seas)


# ---------------------------------------------------------------------------------------------- helpers
def _err(source: str, key: str, problem: str) -> SweepError:
    return SweepError(f"{source}: {key}: {problem}")


def _quantity(source: str, key: str, raw, kind: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (str, int, float)):
        raise _err(source, key, f"expected a quantity such as {_EXAMPLE[kind]!r}, got {raw!r}")
    try:
        return units.parse_quantity(raw, kind, name=key)
    except units.UnitError as exc:
        raise _err(source, key, f"wrong unit or value {raw!r}: {exc}") from None


_EXAMPLE = {"speed": "10kn", "angle": "45deg", "length": "2m", "frequency": "0.8rad/s", "time": "10s"}


def _values(source: str, key: str, raw, kind: str, *, limit: int = MAX_CASES) -> list[float]:
    """A list of quantities, or a range {from, to, step} with its end point included (at most ``limit``
    values, counted before the list is built)."""
    if isinstance(raw, Mapping):
        extra = set(raw) - {"from", "to", "step"}
        if extra or not {"from", "to", "step"} <= set(raw):
            raise _err(source, key, f"a range needs exactly the keys from, to, step; got {sorted(raw)}")
        a, b, s = (_quantity(source, f"{key}.{k}", raw[k], kind) for k in ("from", "to", "step"))
        if not s > 0 or b < a:
            raise _err(source, key, f"a range needs step > 0 and to ≥ from; got {dict(raw)!r}")
        n = int(math.floor((b - a) / s + 1e-9)) + 1  # end point included when it falls on the grid
        if n > limit:
            raise _err(source, key, f"the range {dict(raw)!r} has {n} values, more than the {limit} cases allowed "
                       "(--max-cases)")
        return [a + i * s for i in range(n)]
    if not isinstance(raw, list):
        raise _err(source, key, f"expected a list or a range {{from, to, step}}, got {raw!r}")
    if not raw:
        raise _err(source, key, "empty axis: give at least one value (or leave the axis out)")
    return [_quantity(source, f"{key}[{i}]", v, kind) for i, v in enumerate(raw)]


def _seeds(source: str, raw, *, limit: int = MAX_CASES) -> list[int]:
    if isinstance(raw, Mapping):
        if set(raw) != {"from", "to"} or not all(isinstance(raw[k], int) and not isinstance(raw[k], bool)
                                                  for k in raw) or raw["to"] < raw["from"]:
            raise _err(source, "axes.seed", f"a seed range is {{from = 1, to = 8}} with integers, got {dict(raw)!r}")
        for k in ("from", "to"):
            if not 0 <= raw[k] <= MAX_SEED:
                raise _err(source, f"axes.seed.{k}", f"a seed is an integer in [0, 2**63 - 1], got {raw[k]!r}")
        if raw["to"] - raw["from"] + 1 > limit:
            raise _err(source, "axes.seed", f"the range {dict(raw)!r} has {raw['to'] - raw['from'] + 1} seeds, more "
                       f"than the {limit} cases allowed (--max-cases)")
        return list(range(raw["from"], raw["to"] + 1))
    if not isinstance(raw, list):
        raise _err(source, "axes.seed", f"expected a list of integers, got {raw!r}")
    if not raw:
        raise _err(source, "axes.seed", "empty axis: give at least one seed (or leave the axis out)")
    for i, s in enumerate(raw):
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED:
            raise _err(source, f"axes.seed[{i}]", f"expected an integer in [0, 2**63 - 1], got {s!r}")
    if len(set(raw)) != len(raw):
        raise _err(source, "axes.seed", f"duplicate seeds in {raw!r}")
    return list(raw)


def _seas(source: str, raw) -> list[ScatterSea]:
    if not isinstance(raw, list):
        raise _err(source, "axes.sea", f"expected a list of tables {{hs, wm}} or {{hs, tp}} (with p for a scatter "
                   f"diagram), got {raw!r}")
    if not raw:
        raise _err(source, "axes.sea", "empty axis: give at least one sea state (or leave the axis out)")
    out = []
    for i, t in enumerate(raw):
        key = f"axes.sea[{i}]"
        if not isinstance(t, Mapping):
            raise _err(source, key, f"expected a table {{hs, wm}} or {{hs, tp}}, got {t!r}")
        unknown = set(t) - {"hs", "wm", "tp", "p"}
        if unknown:
            raise _err(source, f"{key}.{sorted(unknown)[0]}", "unknown key; allowed: hs, wm, tp, p")
        if "hs" not in t or (("wm" in t) == ("tp" in t)):
            raise _err(source, key, f"give hs and exactly one of wm, tp; got {sorted(t)}")
        hs = _quantity(source, f"{key}.hs", t["hs"], "length")
        if "wm" in t:
            wm = _quantity(source, f"{key}.wm", t["wm"], "frequency")
        else:
            wm = 2.0 * math.pi / _quantity(source, f"{key}.tp", t["tp"], "time")
        if not (hs > 0 and wm > 0):
            raise _err(source, key, f"hs and wm must be positive, got hs = {hs:g} m, wm = {wm:g} rad/s")
        p = t.get("p")
        if p is not None and (isinstance(p, bool) or not isinstance(p, (int, float)) or not 0 <= p <= 1):
            raise _err(source, f"{key}.p", f"a probability must be a number in [0, 1], got {p!r}")
        out.append(ScatterSea(index=i, hs_m=hs, wm_rad_s=wm, probability=None if p is None else float(p)))
    given = [s.probability is not None for s in out]
    if any(given) and not all(given):
        raise _err(source, "axes.sea", "a scatter diagram gives p for every sea state (or for none)")
    if all(given):
        total = sum(s.probability for s in out)
        if abs(total - 1.0) > _P_TOL:
            raise _err(source, "axes.sea", f"probabilities p sum to {total:.6g}, not 1")
    return out


def _estimators(source: str, raw) -> list[str]:
    """Estimator kinds: a built-in name (``shipcast.estimation.registry.BUILTINS``, or "oracle") or an
    import path ``"module:Class"``; each case's ``[estimator] kind``."""
    if not isinstance(raw, list) or not all(isinstance(x, str) for x in raw):
        raise _err(source, "axes.estimator", f"expected a list of estimator names, got {raw!r}")
    if not raw:
        raise _err(source, "axes.estimator", "empty axis: give at least one estimator (or leave the axis out)")
    known = sorted(set(BUILTINS) | {"oracle"})
    for i, name in enumerate(raw):
        if ":" not in name and name not in known:
            raise _err(source, f"axes.estimator[{i}]", f"unknown estimator {name!r}: a built-in name "
                       f"({', '.join(known)}) or 'module:Class'")
    if len(set(raw)) != len(raw):
        raise _err(source, "axes.estimator", f"duplicate estimators in {raw!r}")
    return list(raw)


def _set_dotted(data: dict, dotted: str, value, *, source: str, key: str) -> None:
    parts = dotted.split(".")
    if not all(re.fullmatch(r"[A-Za-z0-9_]+", p) for p in parts):
        raise _err(source, key, f"expected a dotted key such as 'truth.duration', got {dotted!r}")
    t = data
    for p in parts[:-1]:
        nxt = t.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise _err(source, key, f"{p!r} is a value in the base scenario, not a table")
        t = nxt
    t[parts[-1]] = value


def _load_base(source: str, base, sweep_dir: Path) -> tuple[dict, str]:
    """The base scenario's raw TOML dict and the path it came from."""
    if not isinstance(base, str) or not base:
        raise _err(source, "base", f"expected a scenario name or a path, got {base!r}")
    p = Path(base)
    cand = p if p.is_absolute() else sweep_dir / p
    if not cand.exists() and not p.suffix:
        cand = shipped_scenario(p.name) or cand
    if not cand.exists():
        shipped = ", ".join(shipped_scenarios())
        raise _err(source, "base", f"the base scenario {base!r} does not load: no such file next to the sweep "
                   f"file and no shipped scenario of that name (shipped: {shipped})")
    try:
        data = tomllib.loads(cand.read_text(encoding="utf-8"))
        scenario_from_dict(data, source=str(cand))
    except tomllib.TOMLDecodeError as exc:
        raise _err(source, "base", f"the base scenario {base!r} does not load: {cand}: not valid TOML: {exc}") from None
    except ScenarioError as exc:
        raise _err(source, "base", f"the base scenario {base!r} does not load: {exc}") from None
    return data, str(cand)


def _limits(source: str, raw) -> DeckLimits:
    if not isinstance(raw, Mapping):
        raise _err(source, "limits", f"expected a table roll/pitch/heave_velocity, got {raw!r}")
    unknown = set(raw) - {"roll", "pitch", "heave_velocity"}
    if unknown:
        raise _err(source, f"limits.{sorted(unknown)[0]}", "unknown key; allowed: heave_velocity, pitch, roll")
    vals = {}
    for key, kind in (("roll", "angle"), ("pitch", "angle"), ("heave_velocity", "speed")):
        if key in raw:
            v = _quantity(source, f"limits.{key}", raw[key], kind)
            if not v > 0:
                raise _err(source, f"limits.{key}", f"a limit must be positive, got {raw[key]!r}")
            vals[key] = v
    return DeckLimits(roll_rad=vals.get("roll"), pitch_rad=vals.get("pitch"),
                      heave_velocity_m_s=vals.get("heave_velocity"))


# ---------------------------------------------------------------------------------------------- hashing
def case_hash(scn: Scenario, *, estimator: str, version: str | None = None, engine: str = "mujoco") -> str:
    """The resume key of a case: SHA-256 (16 hex digits) of the resolved scenario, the vessel's description
    (``Vessel.describe()``: its identity and the SHA-256 of the data file it reads), the estimator's identity
    and version (``version``, else :func:`~shipcast.testbench.campaign.case_identity.estimator_version`: for a plugin
    the hash of its source files), shipcast's version, and the truth ``engine`` when it is not MuJoCo."""
    doc = {"scenario": scn.to_dict(), "vessel": resolve_vessel(scn).describe(),
           "estimator": {"kind": estimator, "params": dict(scn.estimator.params),
                         "version": estimator_version(estimator) if version is None else version},
           "shipcast": shipcast_version()}
    if engine != "mujoco":
        doc["engine"] = engine
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------------- parsing
def _near_duplicates(source: str, key: str, raw, values: list, *, unit: str, periodic: bool = False) -> None:
    """Refuse two values of one axis that are the same within :data:`_SAME` (``periodic``: angles modulo 2π)."""
    def norm(v):
        return math.remainder(v, 2.0 * math.pi) if periodic else v

    order = sorted(range(len(values)), key=lambda i: norm(values[i]))
    pairs = list(zip(order[:-1], order[1:]))
    if periodic and len(order) > 2:
        pairs.append((order[-1], order[0]))  # across the wrap at ±π
    for i, j in pairs:
        d = abs(norm(values[i]) - norm(values[j]))
        if periodic:
            d = min(d, 2.0 * math.pi - d)
        if d <= _SAME:
            ri, rj = (raw[i], raw[j]) if isinstance(raw, list) else (values[i], values[j])
            raise _err(source, key, f"{ri!r} (item {i}) and {rj!r} (item {j}) are the same value "
                       f"({values[i]:.9g} and {values[j]:.9g} {unit}{', modulo 360 deg' if periodic else ''}): "
                       "give each value once")


def _check_seas(source: str, seas: list[ScatterSea]) -> None:
    for a in range(len(seas)):
        for b in range(a + 1, len(seas)):
            if abs(seas[a].hs_m - seas[b].hs_m) <= _SAME and abs(seas[a].wm_rad_s - seas[b].wm_rad_s) <= _SAME:
                raise _err(source, "axes.sea", f"sea states {a} and {b} are the same (hs {seas[a].hs_m:.9g} m, "
                           f"wm {seas[a].wm_rad_s:.9g} rad/s): give each once")


def _fingerprint(base_data, axes, overrides) -> str:
    doc = {"base": base_data, "axes": axes, "overrides": overrides}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


def sweep_from_dict(data: Mapping[str, Any], *, source: str = "<dict>", sweep_dir: Path | None = None,
                    max_cases: int = MAX_CASES, engine: str = "mujoco") -> Sweep:
    """Build a :class:`Sweep` from a parsed sweep file ``data``; ``sweep_dir`` resolves a relative base.

    The number of cases (the product of the axes' lengths) is checked against ``max_cases`` before any
    case is built; ``engine`` (the truth engine the cases will run on) enters each case's hash."""
    if isinstance(max_cases, bool) or not isinstance(max_cases, int) or max_cases < 1:
        raise SweepError(f"--max-cases must be a positive integer, got {max_cases!r}")
    if not isinstance(data, Mapping):
        raise SweepError(f"{source}: expected a table, got {type(data).__name__}")
    for key in data:
        if key not in _TOP_KEYS:
            raise _err(source, key, f"unknown key; allowed keys: {', '.join(_TOP_KEYS)}")
    if "base" not in data:
        raise _err(source, "base", "missing required field: a shipped scenario's name or a path")
    base_data, base_path = _load_base(source, data["base"], sweep_dir or Path.cwd())
    axes = data.get("axes", {})
    if not isinstance(axes, Mapping):
        raise _err(source, "axes", f"expected a table of axes, got {axes!r}")
    for key in axes:
        if key not in AXES:
            raise _err(source, f"axes.{key}", f"unknown axis; the axes are: {', '.join(AXES)}")
    overrides = data.get("overrides", {})
    if not isinstance(overrides, Mapping):
        raise _err(source, "overrides", f"expected a table of dotted keys, got {overrides!r}")
    for key in overrides:
        axis = _AXIS_KEYS.get(key)
        if axis is not None and axis in axes:
            raise _err(source, f"overrides.{key}", f"also set by the {axis!r} axis; give it in one place")
    name = data.get("name", Path(source).stem if source != "<dict>" else "sweep")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        raise _err(source, "name", f"expected a file-name-safe name, got {name!r}")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise _err(source, "description", f"expected a string, got {desc!r}")
    limits = _limits(source, data.get("limits", {}))

    # apply the overrides once to the base, then enumerate the axes
    merged = copy.deepcopy(base_data)
    for key, value in overrides.items():
        _set_dotted(merged, key, value, source=source, key=f"overrides.{key}")
    try:
        resolved = scenario_from_dict(merged, source=f"{source} (base {base_path} with [overrides])")
    except ScenarioError as exc:
        raise _err(source, "overrides", str(exc)) from None
    t, s = resolved.truth, resolved.truth.sea
    lim = max_cases
    speeds = _values(source, "axes.speed", axes["speed"], "speed", limit=lim) if "speed" in axes else [t.speed_m_s]
    headings = (_values(source, "axes.heading", axes["heading"], "angle", limit=lim) if "heading" in axes
                else [s.heading_rad])
    seas = _seas(source, axes["sea"]) if "sea" in axes else [ScatterSea(index=0, hs_m=s.hs_m, wm_rad_s=s.wm_rad_s)]
    seeds = _seeds(source, axes["seed"], limit=lim) if "seed" in axes else [t.seed]
    ests = _estimators(source, axes["estimator"]) if "estimator" in axes else [resolved.estimator.kind]
    shape = {"speed": len(speeds), "heading": len(headings), "sea": len(seas), "seed": len(seeds),
             "estimator": len(ests)}
    n_cases = math.prod(shape.values())
    if n_cases > max_cases:
        sizes = " x ".join(f"{n} {k}" for k, n in shape.items())
        raise _err(source, "axes", f"the sweep expands to {n_cases} cases ({sizes}), more than --max-cases "
                   f"{max_cases}: split it, or raise --max-cases")
    if "speed" in axes:
        _near_duplicates(source, "axes.speed", axes["speed"], speeds, unit="m/s")
    if "heading" in axes:
        _near_duplicates(source, "axes.heading", axes["heading"], headings, unit="rad", periodic=True)
    _check_seas(source, seas)
    versions = {e: estimator_version(e) for e in ests}  # once per sweep: a plugin's sources are read once

    cases = []
    for U in speeds:
        for phi in headings:
            for sea in seas:
                for seed in seeds:
                    for est in ests:
                        d = copy.deepcopy(merged)
                        tr = d.setdefault("truth", {})
                        tr["speed"] = f"{U!r}m/s"
                        tr["seed"] = int(seed)
                        sd = tr.setdefault("sea", {})
                        sd["heading"], sd["hs"], sd["wm"] = f"{phi!r}rad", f"{sea.hs_m!r}m", f"{sea.wm_rad_s!r}rad/s"
                        if "estimator" in axes:
                            d.setdefault("estimator", {})["kind"] = est
                        where = (f"{source} case {len(cases)} (speed {U:.4g} m/s, heading {math.degrees(phi):.4g} deg, "
                                 f"sea {sea.index}, seed {seed})")
                        try:
                            scn = scenario_from_dict(d, source=where)
                            truth_config(scn)  # a case the truth cannot run (a head sea for sway) is refused now
                        except ScenarioError as exc:
                            raise SweepError(str(exc)) from None
                        cases.append(Case(index=len(cases), speed_m_s=U, heading_rad=phi, sea=sea, seed=int(seed),
                                          estimator=est, scenario=scn,
                                          config_hash=case_hash(scn, estimator=est, version=versions[est],
                                                                engine=engine)))
    hashes = [c.config_hash for c in cases]
    if len(set(hashes)) != len(hashes):
        raise _err(source, "axes", "two cases resolve to the same scenario (a repeated axis value)")
    return Sweep(name=name, source=source, base=base_path, cases=tuple(cases), seas=tuple(seas), limits=limits,
                 overrides=dict(overrides), description=desc, shape=shape,
                 fingerprint=_fingerprint(base_data, axes, overrides))


def load_sweep(path: str | Path, *, max_cases: int = MAX_CASES, engine: str = "mujoco") -> Sweep:
    """Read and validate the sweep file at ``path`` (a path, or a shipped sweep's name; ``max_cases``,
    ``engine``: :func:`sweep_from_dict`)."""
    p = Path(path)
    if not p.exists() and not p.suffix:
        p = shipped_sweeps().get(p.name, p)
    if not p.is_file():
        raise FileNotFoundError(f"sweep file not found: {path} (shipped sweeps: {', '.join(shipped_sweeps())})")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{p}: not valid TOML: {exc}") from None
    return sweep_from_dict(data, source=str(p), sweep_dir=p.resolve().parent, max_cases=max_cases, engine=engine)
