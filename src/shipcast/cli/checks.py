"""Range checks of command-line values: one-line errors naming the option, the value and the allowed range."""

from __future__ import annotations

import argparse
from typing import Any

from ..conventions import ShipcastError
from ..units import check_number, number_problem

__all__ = ["check_range", "finite_float", "fmt"]


def fmt(value: float) -> str:
    """A number for messages: 4 significant digits (``-0.9144``, not ``-0.9144000000000001``)."""
    return f"{value:.4g}"


def check_range(value: float, *, name: str, raw, lo: float, hi: float, unit: str = "",
                lo_open: bool = False, also: str = "") -> float:
    """``value`` (SI) if ``lo ≤ value ≤ hi`` (``lo < value`` with ``lo_open``), else a one-line ShipcastError:
    ``--hs: '1e300m' is 1e+300 m; it must be between 0.01 m and 30 m``; ``also`` adds the value in other units."""
    if number_problem(value, lo=lo, hi=hi, lo_open=lo_open):
        u = f" {unit}" if unit else ""
        low = f"above {fmt(lo)}{u}" if lo_open else f"at least {fmt(lo)}{u}"
        shown = f"{raw!r} is {fmt(value)}{u}{also}" if not isinstance(raw, (int, float)) else f"{fmt(value)}{u}"
        raise ShipcastError(f"{name}: {shown}; it must be {low} and at most {fmt(hi)}{u}")
    return value


def finite_float(name: str, *, positive: bool = False, unit: str = ""):
    """An argparse ``type`` accepting a finite float in ``unit`` (and > 0 with ``positive``), with a one-line
    error after argparse's ``argument <name>:`` (``"must be > 0 rad/s, got '-1'"``)."""
    def parse(text: str) -> float:
        try:
            return check_number(text, name=name, kind="positive" if positive else "finite", unit=unit)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix(f"{name} ")) from None
    return parse


def param_value(text: str) -> Any:
    """A parameter given on the command line: an int, else a float, else the text as given."""
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def parse_params(items) -> dict[str, Any]:
    """``--param KEY=VALUE`` options as the estimator's params (numbers as numbers)."""
    params = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep:
            raise ValueError(f"--param {item!r} is not KEY=VALUE")
        params[k.strip()] = param_value(v.strip())
    return params
