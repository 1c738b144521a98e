"""Unit parsing: SI inside, the report's ft/long-ton units at the edge."""

import math

import pytest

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
