"""Units: every conversion between the outside world and shipcast's SI interior.

Inside shipcast every quantity is SI (m, s, kg, N, rad).  Conversions happen
only here: when a vessel data file is loaded, and when the CLI or a scenario
file parses a quantity such as ``"15.5ft/s"``.

The 1982 report (Triantafyllou, Bodson & Athans) works in feet, seconds,
radians and *long tons force*: its "ton" is 2240 lbf = 9964.02 N, its mass unit
is ton·s²/ft and its moments are ton·ft.

Parsing rules (``parse_quantity``):

* a number with a unit is converted to SI: ``"9.2kn"`` -> 4.733 m/s;
* a bare number is taken as SI, **except for headings**, where a bare number
  means degrees (``parse_heading("45")`` == π/4) because no one types a heading
  in radians.  Pass ``"0.785rad"`` to give radians explicitly.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Literal

from .conventions import ShipcastError

__all__ = [
    "FT", "LONG_TON_FORCE", "KNOT", "DEG", "G_STANDARD",
    "UnitError", "to_si", "from_si", "parse_quantity", "parse_heading",
    "parse_speed", "parse_length", "parse_frequency", "parse_duration", "si_unit_of", "parse_bytes",
    "format_bytes", "number_problem", "check_number", "NumberKind",
]

FT = 0.3048  #: metre per international foot
LONG_TON_FORCE = 9964.01641818352  #: newton per long ton force (2240 lbf × 4.4482216152605 N)
KNOT = 1852.0 / 3600.0  #: metre per second per knot
DEG = math.pi / 180.0  #: radian per degree
G_STANDARD = 9.80665  #: m/s², standard gravity

#: Base factors: multiply a value in the named unit to get SI.
_BASE: dict[str, float] = {
    "m": 1.0, "cm": 0.01, "mm": 1e-3, "km": 1e3, "ft": FT, "in": 0.0254, "nmi": 1852.0,
    "s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0,
    "rad": 1.0, "deg": DEG, "°": DEG,
    "kg": 1.0, "t": 1000.0, "N": 1.0, "kN": 1e3, "MN": 1e6,
    "ton": LONG_TON_FORCE, "lbf": 4.4482216152605,
    "kn": KNOT, "kt": KNOT, "kts": KNOT, "knot": KNOT, "knots": KNOT,
    "Hz": 2.0 * math.pi,  # as an angular frequency: 1 Hz = 2π rad/s
    "1": 1.0,
}

# Which SI dimension each accepted unit expression represents, for dimension checks.
_DIM: dict[str, str] = {
    "m": "L", "cm": "L", "mm": "L", "km": "L", "ft": "L", "in": "L", "nmi": "L",
    "s": "T", "ms": "T", "min": "T", "h": "T",
    "rad": "", "deg": "", "°": "", "1": "",
    "kg": "M", "t": "M", "N": "MLT-2", "kN": "MLT-2", "MN": "MLT-2", "ton": "MLT-2", "lbf": "MLT-2",
    "kn": "LT-1", "kt": "LT-1", "kts": "LT-1", "knot": "LT-1", "knots": "LT-1", "Hz": "T-1",
}


class UnitError(ShipcastError):
    """A quantity string or unit expression that cannot be understood."""


def _dim_vector(dim: str) -> dict[str, int]:
    out: dict[str, int] = {}
    for sym, exp in re.findall(r"([MLT])(-?\d*)", dim):
        out[sym] = out.get(sym, 0) + (int(exp) if exp not in ("", "-") else (1 if exp == "" else -1))
    return out


def _relation_broken(value: float, *, lo: float | None, hi: float | None, lo_open: bool) -> str | None:
    """The bound ``value`` breaks, written as the relation it must satisfy (``"> 0"``, ``"≥ 1"``, ``"≤ 20"``),
    or None when ``lo`` ≤ value (``lo`` < value with ``lo_open``) ≤ ``hi``.  NaN breaks every bound."""
    if lo is not None and not (value > lo or (not lo_open and value == lo)):
        return f"{'>' if lo_open else '≥'} {lo:g}"
    if hi is not None and not value <= hi:
        return f"≤ {hi:g}"
    return None


def number_problem(raw, *, value: float | None = None, lo: float | None = None, hi: float | None = None,
                   lo_open: bool = False, integer: bool = False) -> str | None:
    """The problem with a number read from a file or an option, in the one wording the checkers share, or
    None when it is fine.  ``raw``: as given; ``value``: its SI value when ``raw`` was a quantity that was
    parsed already (then only the range is checked), else ``raw`` must be a number itself (an integer with
    ``integer``; a bool is not a number) and finite; ``lo`` ≤ value (``lo`` < value with ``lo_open``) ≤ ``hi``.

    The callers put the file, table and key in front: ``"<file>: [truth.sea] hs: out of range: '-3m' (= -3 SI)
    must be > 0"``.  :func:`check_number` is the same check for a value passed to a function."""
    if value is None:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or (integer and not isinstance(raw, int)):
            return f"expected {'an integer' if integer else 'a number'}, got {raw!r}"
        if not math.isfinite(raw):
            return f"not finite: {raw!r}"
        value = float(raw)
    broken = _relation_broken(value, lo=lo, hi=hi, lo_open=lo_open)
    if broken:
        return f"out of range: {raw!r} (= {value:.6g} SI) must be {broken}"
    return None


#: what :func:`check_number` requires besides ``lo``/``hi``: any finite number, > 0, ≥ 0, or a finite integer
NumberKind = Literal["finite", "positive", "nonnegative", "int"]


def check_number(value, *, name: str, kind: NumberKind = "finite", unit: str = "", lo: float | None = None,
                 hi: float | None = None, lo_open: bool = False, why: str = "",
                 error: type[Exception] = ValueError) -> float:
    """``value`` as a finite float (an int with ``kind="int"``), or ``error`` raised with one line naming the
    parameter, the value as given and the problem: ``"hs must be > 0 m, got -1"``.

    Parameters
    ----------
    value
        Anything ``float()`` accepts except a bool (NumPy scalars included), in the unit ``unit``.
    name : str
        How the message names the parameter, with any context in front (``"sea.hs"``,
        ``"estimator 'ar': params.window_s"``).
    kind : {"finite", "positive", "nonnegative", "int"}
        ``"positive"`` adds value > 0, ``"nonnegative"`` value ≥ 0, ``"int"`` a whole number (an int, or a
        float with no fractional part, such as a NumPy integer).
    unit : str
        The unit the value is in (SI), for the message only; ``""`` for a plain number.
    lo, hi : float, optional
        Further bounds in ``unit``: ``lo`` ≤ value (``lo`` < value with ``lo_open``) ≤ ``hi``.
    why : str
        A reason added to the message after the bound (``"(the models have no astern case)"``).
    error : exception class
        The caller's error class (a ``ValueError`` subclass, so that callers keep catching it).
    """
    if kind not in ("finite", "positive", "nonnegative", "int"):
        raise ValueError(f"check_number: unknown kind {kind!r}")
    in_unit = f" in {unit}" if unit else ""
    u = f" {unit}" if unit else ""
    try:
        v = math.nan if isinstance(value, bool) else float(value)
        ok_type = not isinstance(value, bool)
    except (TypeError, ValueError):
        ok_type = False
    if not ok_type:
        raise error(f"{name} must be {'an integer' if kind == 'int' else 'a number'}{in_unit}, got {value!r}")
    if not math.isfinite(v):
        raise error(f"{name} must be finite, got {value!r}{u}")
    if kind == "int" and not v.is_integer():
        raise error(f"{name} must be an integer{in_unit}, got {value!r}")
    for bound in ((0.0, None, True) if kind == "positive" else (0.0, None, False) if kind == "nonnegative"
                  else None, (lo, hi, lo_open)):
        if bound is None:
            continue
        broken = _relation_broken(v, lo=bound[0], hi=bound[1], lo_open=bound[2])
        if broken:
            reason = f" {why}" if why else ""
            raise error(f"{name} must be {broken}{u}{reason}, got {value!r}")
    return int(v) if kind == "int" else v


def _parse_unit(expr: str) -> tuple[float, dict[str, int]]:
    """Return (SI factor, dimension vector) of a unit expression like ``ton*s^2/ft``."""
    expr = expr.strip().replace(" ", "").replace("²", "^2").replace("³", "^3").replace("·", "*")
    if expr in ("", "1", "-"):
        return 1.0, {}
    factor = 1.0
    dims: dict[str, int] = {}
    # split into numerator/denominator groups, "a*b/c/d" -> a*b over c, d
    parts = re.split(r"(/)", expr)
    sign = 1
    for part in parts:
        if part == "/":
            sign = -1
            continue
        for tok in part.split("*"):
            if not tok:
                raise UnitError(f"malformed unit expression {expr!r}")
            m = re.fullmatch(r"([A-Za-z°]+|1)(?:\^(-?\d+)|(\d))?", tok)
            if m is None:
                raise UnitError(f"malformed unit {tok!r} in {expr!r}")
            name, e1, e2 = m.groups()
            if name not in _BASE:
                raise UnitError(f"unknown unit {name!r} in {expr!r}; known: {', '.join(sorted(_BASE))}")
            e = int(e1) if e1 else (int(e2) if e2 else 1)
            e *= sign
            factor *= _BASE[name] ** e
            for k, v in _dim_vector(_DIM[name]).items():
                dims[k] = dims.get(k, 0) + v * e
        sign = 1 if sign == 1 else -1  # every token after "/" up to the next "*"-group stays in the denominator
    return factor, {k: v for k, v in dims.items() if v}


def to_si(value: float, unit: str) -> float:
    """Convert ``value`` given in ``unit`` (e.g. ``"ton*s^2/ft"``) to SI."""
    factor, _ = _parse_unit(unit)
    return value * factor


def from_si(value: float, unit: str) -> float:
    """Convert an SI ``value`` to ``unit``: the inverse of :func:`to_si`."""
    factor, _ = _parse_unit(unit)
    return value / factor


def si_unit_of(unit: str) -> str:
    """A readable SI dimension (``"kg m^2"`` style) for ``unit``; used in messages."""
    _, dims = _parse_unit(unit)
    names = {"M": "kg", "L": "m", "T": "s"}
    return " ".join(f"{names[k]}^{v}" if v != 1 else names[k] for k, v in sorted(dims.items())) or "1"


_QTY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*)?\s*$")


@dataclass(frozen=True)
class _Kind:
    name: str
    dims: dict
    default_unit: str  # unit implied by a bare number


_KINDS = {
    "length": _Kind("length", {"L": 1}, "m"),
    "speed": _Kind("speed", {"L": 1, "T": -1}, "m/s"),
    "angle": _Kind("angle", {}, "deg"),
    "frequency": _Kind("frequency", {"T": -1}, "rad/s"),
    "time": _Kind("time", {"T": 1}, "s"),
    "area": _Kind("area", {"L": 2}, "m^2"),
    "mass": _Kind("mass", {"M": 1}, "kg"),
    "density": _Kind("density", {"M": 1, "L": -3}, "kg/m^3"),
    "acceleration": _Kind("acceleration", {"L": 1, "T": -2}, "m/s^2"),
    "dimensionless": _Kind("dimensionless", {}, "1"),
}


#: how a message names each kind, with its article ("an angle", not "a angle")
_KIND_WORDS = {"length": "a length", "speed": "a speed", "angle": "an angle", "frequency": "a frequency",
               "time": "a time", "area": "an area", "dimensionless": "a plain number", "mass": "a mass",
               "density": "a density", "acceleration": "an acceleration"}


def parse_quantity(text: str | float | int, kind: str, *, name: str = "value") -> float:
    """Parse ``text`` as a quantity of ``kind`` and return it in SI.

    Parameters
    ----------
    text : str or number
        ``"15.5ft/s"``, ``"9.2kn"``, ``"10ft"``, ``"45deg"``, ``"0.72rad/s"``, or a bare number.
    kind : {"length", "speed", "angle", "frequency", "time", "area", "dimensionless", "mass", "density", "acceleration"}
        What the quantity is; used for the default unit of a bare number and for the
        dimension check (``"10ft"`` is rejected as a speed).
    name : str
        Parameter name used in error messages.
    """
    if kind not in _KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")
    k = _KINDS[kind]
    if isinstance(text, bool):
        raise UnitError(f"{name}: expected {_KIND_WORDS[kind]}, got {text!r}")
    if isinstance(text, (int, float)):
        value, unit = float(text), k.default_unit
    else:
        m = _QTY.match(str(text))
        if m is None:
            raise UnitError(f"{name}: cannot parse {text!r} as {_KIND_WORDS[kind]} (examples: {_example(kind)})")
        value = float(m.group(1))
        unit = (m.group(2) or k.default_unit).strip()
    try:
        factor, dims = _parse_unit(unit)
    except UnitError as exc:
        raise UnitError(f"{name}: {exc}") from None
    if dims != k.dims:
        raise UnitError(f"{name}: {text!r} is not {_KIND_WORDS[kind]} (its unit {unit!r} has dimension "
                        f"{si_unit_of(unit)}); examples: {_example(kind)}")
    out = value * factor
    if not math.isfinite(out):
        raise UnitError(f"{name}: {text!r} is not finite")
    return out


def _example(kind: str) -> str:
    return {
        "length": "10ft, 3.05m", "speed": "15.5ft/s, 9.2kn, 4.7m/s", "angle": "45deg, 0.785rad, 45",
        "frequency": "0.72rad/s, 0.1Hz", "time": "30s, 2min", "area": "0.75ft^2", "mass": "1.0e8kg, 1.0e5t",
        "density": "1025kg/m^3", "acceleration": "9.81m/s^2",
        "dimensionless": "0.9",
    }[kind]


def parse_heading(text: str | float, *, name: str = "heading") -> float:
    """Heading in radians; a bare number means **degrees**."""
    return parse_quantity(text, "angle", name=name)


def parse_speed(text: str | float, *, name: str = "speed") -> float:
    """Speed in m/s; a bare number means m/s."""
    return parse_quantity(text, "speed", name=name)


def parse_length(text: str | float, *, name: str = "length") -> float:
    """Length in m; a bare number means m."""
    return parse_quantity(text, "length", name=name)


def parse_frequency(text: str | float, *, name: str = "frequency") -> float:
    """Angular frequency in rad/s; a bare number means rad/s."""
    return parse_quantity(text, "frequency", name=name)


def parse_duration(text: str | float, *, name: str = "duration") -> float:
    """Time in s; a bare number means s."""
    return parse_quantity(text, "time", name=name)


_BYTES = {"": 1, "b": 1, "kb": 10**3, "mb": 10**6, "gb": 10**9, "tb": 10**12,
          "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def parse_bytes(text: str | int | float, *, name: str = "memory") -> int:
    """A memory size in bytes: ``"2GB"`` (10⁹), ``"1.5GiB"`` (2³⁰), ``"512MB"``, or a bare number of bytes."""
    if isinstance(text, bool):
        raise UnitError(f"{name}: expected a memory size such as 2GB, got {text!r}")
    if isinstance(text, (int, float)):
        value, unit = float(text), ""
    else:
        m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z]*)\s*", str(text))
        if m is None or m.group(2).lower() not in _BYTES:
            raise UnitError(f"{name}: cannot parse {text!r} as a memory size (examples: 2GB, 1.5GiB, 512MB)")
        value, unit = float(m.group(1)), m.group(2).lower()
    out = value * _BYTES[unit]
    if not (math.isfinite(out) and out > 0):
        raise UnitError(f"{name}: {text!r} must be a positive memory size")
    return int(out)


def format_bytes(n: float) -> str:
    """``1.23 GB``, ``456 MB``: a byte count for messages (powers of 10)."""
    for unit, f in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if abs(n) >= f:
            return f"{n / f:.3g} {unit}"
    return f"{n:.0f} B"
