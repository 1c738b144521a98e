"""Unit parsing: SI inside, the report's ft/long-ton units at the edge."""

import math

import numpy as np
import pytest

from shipcast import units
from shipcast.units import (DEG, FT, KNOT, LONG_TON_FORCE, UnitError, parse_duration, parse_frequency, parse_heading,
                            parse_length, parse_quantity, parse_speed, to_si)


@pytest.mark.parametrize("text, kind, expected", [
    ("15.5ft/s", "speed", 15.5 * 0.3048),
    ("9.2kn", "speed", 9.2 * 1852 / 3600),
    ("4.7", "speed", 4.7),
    ("10ft", "length", 3.048),
    ("3.05m", "length", 3.05),
    ("45deg", "angle", math.pi / 4),
    ("0.72rad/s", "frequency", 0.72),
    ("0.1Hz", "frequency", 0.2 * math.pi),
    ("30s", "time", 30.0),
    ("2min", "time", 120.0),
    ("0.75ft^2", "area", 0.75 * 0.3048**2),
    ("1e-3 m", "length", 1e-3),
])
def test_parse_examples(text, kind, expected):
    assert parse_quantity(text, kind) == pytest.approx(expected, rel=1e-12)


def test_bare_heading_is_degrees_but_explicit_radians_work():
    assert parse_heading("45") == pytest.approx(math.pi / 4)
    assert parse_heading(45) == pytest.approx(math.pi / 4)
    assert parse_heading("0.785rad") == pytest.approx(0.785)


def test_report_units_are_long_tons_force():
    # 1 long ton = 2240 lbf = 9964.016 N; the mass unit ton*s^2/ft = 9964.016/0.3048 kg
    assert LONG_TON_FORCE == pytest.approx(2240 * 4.4482216152605, rel=1e-14)
    assert to_si(1.0, "ton*s^2/ft") == pytest.approx(LONG_TON_FORCE / FT, rel=1e-14)
    assert to_si(1.0, "ton*ft*s^2") == pytest.approx(LONG_TON_FORCE * FT, rel=1e-14)
    assert to_si(2.0, "ft^2*s") == pytest.approx(2 * FT**2)
    assert KNOT == pytest.approx(0.514444, rel=1e-6) and DEG == pytest.approx(math.pi / 180)


@pytest.mark.parametrize("call, text, msg", [
    (parse_speed, "10ft", "not a speed"),
    (parse_length, "12kn", "not a length"),
    (parse_speed, "fast", "cannot parse"),
    (parse_frequency, "0.7furlongs", "unknown unit"),
    (parse_duration, "nan s", "cannot parse"),
    (parse_length, "1e999m", "not finite"),
])
def test_bad_quantities_name_the_parameter(call, text, msg):
    with pytest.raises(UnitError, match=msg):
        call(text, name="--thing")
    with pytest.raises(ValueError, match="--thing"):
        call(text, name="--thing")


# ------------------------------------------------------------------------------------ the one number check
class _CallerError(ValueError):
    """Stands for a caller's own error class, which check_number must raise."""


@pytest.mark.parametrize("value, kw, match", [
    (-1, dict(kind="positive", unit="m"), r"^hs must be > 0 m, got -1$"),
    (0.0, dict(kind="positive"), r"^hs must be > 0, got 0\.0$"),
    (-0.5, dict(kind="nonnegative", unit="m/s", why="(no astern)"), r"^hs must be ≥ 0 m/s \(no astern\), got -0\.5$"),
    (float("nan"), dict(unit="m"), r"^hs must be finite, got nan m$"),
    (float("-inf"), dict(kind="positive"), r"^hs must be finite, got -inf$"),
    ("abc", dict(unit="s"), r"^hs must be a number in s, got 'abc'$"),
    (None, {}, r"^hs must be a number, got None$"),
    (True, dict(kind="positive"), r"^hs must be a number, got True$"),
    (2.5, dict(kind="int"), r"^hs must be an integer, got 2\.5$"),
    (25.0, dict(lo=1.0, hi=20.0), r"^hs must be ≤ 20, got 25\.0$"),
    (1.0, dict(lo=1.0, lo_open=True), r"^hs must be > 1, got 1\.0$"),
])
def test_check_number_raises_the_callers_class_with_one_line(value, kw, match):
    with pytest.raises(_CallerError, match=match):
        units.check_number(value, name="hs", error=_CallerError, **kw)


def test_check_number_returns_the_value_as_float_or_int():
    assert units.check_number(np.float32(0.5), name="x", kind="positive") == 0.5
    assert units.check_number("3", name="x") == 3.0  # what float() accepts, as the checkers it replaced did
    n = units.check_number(np.int64(4), name="n", kind="int", lo=1)
    assert n == 4 and type(n) is int
    assert units.check_number(0.0, name="x", kind="nonnegative") == 0.0
    assert units.check_number(20.0, name="x", lo=1.0, hi=20.0) == 20.0  # the bounds are inclusive
    with pytest.raises(ValueError, match="unknown kind"):
        units.check_number(1.0, name="x", kind="negative")


def test_number_problem_and_check_number_agree_on_every_bound():
    """The two wordings (a file's raw value, a function's argument) break on the same values."""
    cases = [(-1.0, dict(lo=0.0, lo_open=True)), (0.0, dict(lo=0.0, lo_open=True)), (0.0, dict(lo=0.0)),
             (5.0, dict(hi=4.0)), (4.0, dict(hi=4.0)), (float("nan"), dict(lo=0.0)), (3.0, dict(lo=1.0, hi=5.0))]
    for v, kw in cases:
        file_says = units.number_problem(v, **kw)
        try:
            units.check_number(v, name="x", **kw)
            fn_says = None
        except ValueError as exc:
            fn_says = str(exc)
        assert (file_says is None) == (fn_says is None), (v, kw, file_says, fn_says)
