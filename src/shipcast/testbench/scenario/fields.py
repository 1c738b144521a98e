"""The fields of a scenario file: typed, unit-checked readers that name the file, the table and the key in
every error (``bench/x.toml: [truth.sea] hs: out of range: …``).  Used by :mod:`shipcast.testbench.scenario.schema`.
"""

from __future__ import annotations

import logging
import math
import re
from typing import Any, Mapping

from shipcast import units

LOG = logging.getLogger("shipcast.testbench.scenario.schema")  # the warnings read as the scenario loader's

_LINEAR_DOFS = ("heave", "sway", "surge")


class ScenarioError(ValueError):
    """A scenario file (or dict) that is malformed: the message names the file, the key and the problem."""


# ---------------------------------------------------------------------------------------------- helpers
class _Ctx:
    """Where we are in the file, for error messages: ``bench/x.toml: [truth.sea] hs: ...``."""

    def __init__(self, source: str, section: str = ""):
        self.source = source
        self.section = section

    def sub(self, name: str) -> "_Ctx":
        return _Ctx(self.source, f"{self.section}.{name}" if self.section else name)

    def wrap(self, exc: ScenarioError) -> ScenarioError:
        """A dataclass check's error, placed in this table (unchanged if it already names the file)."""
        msg = str(exc)
        return exc if msg.startswith(f"{self.source}: ") else self.error(None, msg)

    def error(self, key: str | None, problem: str) -> ScenarioError:
        where = f"[{self.section}] " if self.section else ""
        what = f"{key}: " if key else ""
        return ScenarioError(f"{self.source}: {where}{what}{problem}")


def _check_keys(ctx: _Ctx, table: Mapping[str, Any], required: tuple[str, ...], optional: tuple[str, ...]):
    if not isinstance(table, Mapping):
        raise ctx.error(None, f"expected a table, got {type(table).__name__} {table!r}")
    allowed = set(required) | set(optional)
    for key in table:
        if key not in allowed:
            raise ctx.error(key, f"unknown key; allowed keys here: {', '.join(sorted(allowed))}")
    for key in required:
        if key not in table:
            raise ctx.error(key, "missing required field")


def _qty(ctx: _Ctx, table, key, kind, default=None, *, lo=None, hi=None, lo_open=False, required=False):
    if key not in table:
        if required:
            raise ctx.error(key, "missing required field")
        return default
    try:
        value = units.parse_quantity(table[key], kind, name=key)
    except units.UnitError as exc:
        raise ctx.error(key, f"wrong unit or value: {exc}") from None
    _range(ctx, key, value, lo, hi, lo_open, table[key])
    _warn_implausible(ctx, key, table[key], value)
    return value


def _range(ctx, key, value, lo, hi, lo_open, raw):
    problem = units.number_problem(raw, value=value, lo=lo, hi=hi, lo_open=lo_open)
    if problem:
        raise ctx.error(key, problem)


def _choice(ctx, table, key, choices, default=None, *, required=False):
    if key not in table:
        if required:
            raise ctx.error(key, "missing required field")
        return default
    value = table[key]
    if value not in choices:
        raise ctx.error(key, f"unknown value {value!r}; choose one of: {', '.join(choices)}")
    return value


def _number(ctx, table, key, default=None, *, lo=None, hi=None, lo_open=False, integer=False):
    if key not in table:
        return default
    raw = table[key]
    problem = units.number_problem(raw, lo=lo, hi=hi, lo_open=lo_open, integer=integer)
    if problem:
        raise ctx.error(key, problem)
    return int(raw) if integer else float(raw)


#: the smallest significant wave height, m (below it the sea filter's gain underflows the filter design)
MIN_HS_M = 0.01
#: the smallest noise intensity, SI (a smaller one is a perfect sensor: the Riccati equation becomes singular)
MIN_NOISE_INTENSITY = 1e-12
#: the shaping-filter recipes a filter may name ([filter] sea_variant)
SEA_VARIANTS = ("peak-match", "listing")
#: a report figure number: "4.4", "5.10", "4.12a"
_FIGURE_NUMBER = re.compile(r"\d{1,2}(\.\d{1,2}){0,2}[a-z]?")
#: a name that becomes a file or folder name: starts with a letter, digit or underscore
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,99}")

#: bare numbers (SI) that are implausible for their key, with the unit the user probably meant
_PLAUSIBLE_SI = {
    "speed": (0.0, 16.0, "m/s (a bare speed is m/s: 25 is 48.6 kn; write '25kn' or '25ft/s')"),
    "hs": (0.0, 16.0, "m (a bare height is metres; write '10ft')"),
    "wm": (0.1, 3.0, "rad/s (a bare frequency is rad/s; write '0.1Hz' for hertz)"),
    "duration": (60.0, 86400.0, "s (a bare duration is seconds; write '10min')"),
    "dt": (1e-3, 0.05, "s (a bare step is seconds; write '10ms')"),
    "period": (0.01, 2.0, "s (a bare period is seconds; write '100ms')"),
}


def _is_bare_number(raw) -> bool:
    if isinstance(raw, bool):
        return False
    if isinstance(raw, (int, float)):
        return True
    return isinstance(raw, str) and re.fullmatch(r"\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*", raw) is not None


def _warn_implausible(ctx: "_Ctx", key: str, raw, value: float) -> None:
    if key in _PLAUSIBLE_SI and _is_bare_number(raw):
        lo, hi, unit = _PLAUSIBLE_SI[key]
        if not lo <= value <= hi:
            where = f"[{ctx.section}] " if ctx.section else ""
            LOG.warning("%s: %s%s = %r is taken as %g %s", ctx.source, where, key, raw, value, unit)


_INTENSITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _channel_unit(channel: str) -> str:
    """The SI dimension (as :func:`units.si_unit_of` spells it) of a channel's noise intensity V."""
    dof = channel.split(".")[0] if not channel.startswith("deck") else "heave"
    base = "m^2" if dof in _LINEAR_DOFS else "1"
    if channel.endswith(".vel"):
        return {"m^2": "m^2 s^-2", "1": "s^-2"}[base]
    if channel.endswith(".acc"):
        return {"m^2": "m^2 s^-4", "1": "s^-4"}[base]
    return base


def _intensity(ctx: _Ctx, key: str, raw, channel: str) -> float:
    """Parse a measurement-noise intensity such as ``"0.75ft^2"`` or ``"2e-4rad^2"`` to SI.

    The report writes V in ft² and rad² (strictly ft²·s, a white-noise intensity); we keep its
    spelling.  A bare number is SI.
    """
    if isinstance(raw, bool):
        raise ctx.error(key, f"expected a noise intensity such as '0.1ft^2', got {raw!r}")
    if isinstance(raw, (int, float)):
        value, unit = float(raw), ""
    else:
        m = _INTENSITY.match(str(raw))
        if m is None:
            raise ctx.error(key, f"cannot parse {raw!r} as a noise intensity (examples: 0.75ft^2, 2e-4rad^2)")
        value, unit = float(m.group(1)), m.group(2)
    want = _channel_unit(channel)
    if unit:
        try:
            si = units.to_si(value, unit)
            got = units.si_unit_of(unit)
        except units.UnitError as exc:
            raise ctx.error(key, f"wrong unit: {exc}") from None
        if got != want:
            raise ctx.error(key, f"wrong unit: {raw!r} has dimension {got}, the {channel!r} channel needs {want}")
    else:
        si = value
    if not (math.isfinite(si) and si >= MIN_NOISE_INTENSITY):
        raise ctx.error(key, f"out of range: {raw!r} must be a finite intensity ≥ {MIN_NOISE_INTENSITY:g} (SI); a "
                        "smaller one is a perfect sensor and makes the filter's Riccati equation singular")
    return si


def _str_list(ctx, table, key, default=(), *, choices=None):
    if key not in table:
        return tuple(default)
    raw = table[key]
    if isinstance(raw, str) or not isinstance(raw, list) or not all(isinstance(x, str) for x in raw):
        raise ctx.error(key, f"expected a list of names, got {raw!r}")
    if choices is not None:
        for x in raw:
            if x not in choices:
                raise ctx.error(key, f"unknown name {x!r}; choose from: {', '.join(choices)}")
    if len(set(raw)) != len(raw):
        raise ctx.error(key, f"duplicate names in {raw!r}")
    return tuple(raw)


# ---------------------------------------------------------------------------------------------- limits
#: the longest truth record, s (24 h), for scenario files and ``--duration`` alike
MAX_DURATION_S = 86400.0
#: the most wave components of a truth sea: the truth's cost per step does not depend on it, but its
#: precomputation holds component × chunk arrays (100000 components reached 13.6 GB); 4000 resolves any
#: spectrum the truth uses to far below its sampling error
MAX_COMPONENTS = 4000
