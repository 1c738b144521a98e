"""``shipcast model``: build a DD-963 model and print its poles and RMS motions.

Shared helpers for every sub-command that takes model parameters:
:func:`add_model_args` and :func:`model_from_args`.
"""

from __future__ import annotations

import argparse
import json
import math


from ...models import GROUPS, build_model
from ...units import DEG, FT, parse_frequency, parse_heading, parse_length, parse_speed
from ..checks import check_range
from ..help import HelpFormatter

#: the report's default scenario: sway-roll-yaw case of chapter 4 (sea state 5)
DEFAULTS = {
    "heave-pitch": {"speed": "21ft/s", "heading": "0deg", "hs": "10ft", "wm": "0.72rad/s"},
    "sway-roll-yaw": {"speed": "15.5ft/s", "heading": "45deg", "hs": "10ft", "wm": "0.72rad/s"},
    "five-dof": {"speed": "15.5ft/s", "heading": "45deg", "hs": "10ft", "wm": "0.72rad/s"},
}

_DISPLAY = {"m": ("ft", 1 / FT), "rad": ("deg", 1 / DEG)}

#: allowed ranges (SI) of the model parameters, the same as a scenario file's
RANGES = {"speed": (0.0, 30.0, "m/s"), "heading": (-2 * math.pi, 2 * math.pi, "rad"),
          "hs": (0.01, 30.0, "m"), "wm": (0.05, 5.0, "rad/s")}


def _also(key: str, value: float) -> str:
    if key in ("hs", "speed"):
        return f" ({value / FT:.4g} {'ft' if key == 'hs' else 'ft/s'})"
    return ""


def add_model_args(p: argparse.ArgumentParser, *, prefix: str = "", default_group: str = "sway-roll-yaw") -> None:
    """Add --group --speed --heading --hs --wm --variant (with an optional ``prefix`` like "truth-")."""
    dest = prefix.replace("-", "_")
    if not prefix:
        p.add_argument("--group", choices=GROUPS, default=default_group, help="motion group")
    p.add_argument(f"--{prefix}speed", dest=f"{dest}speed", default=None,
                   help="ship speed, e.g. 15.5ft/s, 9.2kn (bare number: m/s)")
    p.add_argument(f"--{prefix}heading", dest=f"{dest}heading", default=None,
                   help="wave heading, 0 = head seas, e.g. 45deg (bare number: degrees)")
    p.add_argument(f"--{prefix}hs", dest=f"{dest}hs", default=None, help="significant wave height, e.g. 10ft, 3.05m")
    p.add_argument(f"--{prefix}wm", dest=f"{dest}wm", default=None,
                   help="modal frequency of the spectrum, e.g. 0.72rad/s (bare number: rad/s)")
    if not prefix:
        p.add_argument("--variant", choices=("default", "paper", "peak-match", "listing"), default="default",
                       help="sea-filter recipe: peak-match (heave-pitch, Table 2.1), listing (sway-roll-yaw); "
                            "'paper' = the report's choice for the group (the default)")


def model_params_from_args(args: argparse.Namespace, *, prefix: str = "", base: dict | None = None) -> dict:
    """SI keyword arguments (speed, heading, hs, wm) from parsed args; missing ones from ``base`` or defaults."""
    dest = prefix.replace("-", "_")
    group = args.group
    defaults = DEFAULTS[group]
    out = {}
    parsers = {"speed": parse_speed, "heading": parse_heading, "hs": lambda t, name: parse_length(t, name=name),
               "wm": parse_frequency}
    for key, parse in parsers.items():
        raw = getattr(args, f"{dest}{key}", None)
        if raw is None and base is not None:
            out[key] = base[key]
            continue
        raw = defaults[key] if raw is None else raw
        v = parse(raw, name=f"--{prefix}{key}")
        lo, hi, unit = RANGES[key]
        if key == "heading":  # checked and shown in degrees, the unit headings are given in
            check_range(math.degrees(v), name=f"--{prefix}{key}", raw=raw, lo=-360.0, hi=360.0, unit="deg")
            out[key] = v
        else:
            out[key] = check_range(v, name=f"--{prefix}{key}", raw=raw, lo=lo, hi=hi, unit=unit, also=_also(key, v))
    return out


def model_from_args(args: argparse.Namespace, *, prefix: str = "", base: dict | None = None):
    params = model_params_from_args(args, prefix=prefix, base=base)
    variant = getattr(args, "variant", "default")
    if variant in ("peak-match", "listing"):
        params["sea_variant"] = variant
    return build_model(args.group, **params), params


def poles_list(model) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in model.poles()]


def display(value: float, unit: str) -> tuple[float, str]:
    base = unit.split("/")[0]
    if base in _DISPLAY:
        name, f = _DISPLAY[base]
        return value * f, unit.replace(base, name, 1)
    return value, unit


def _run(args) -> int:
    model, params = model_from_args(args)
    motions = [nm for nm in ("heave", "pitch", "sway", "roll", "yaw") if nm in model.output_names]
    rms = model.rms()
    if args.json:
        print(json.dumps({
            "group": args.group, "parameters": params,
            "states": list(model.state_names), "outputs": list(model.output_names),
            "poles": poles_list(model), "rms": {nm: rms[nm] for nm in motions},
            "rms_all": rms,
        }, indent=None))
        return 0
    print(f"shipcast model: {args.group}, {model.n_states} states")
    print(f"  speed {params['speed']:.4g} m/s ({params['speed'] / FT:.4g} ft/s), heading "
          f"{math.degrees(params['heading']):.4g} deg, Hs {params['hs']:.4g} m ({params['hs'] / FT:.4g} ft), "
          f"wm {params['wm']:.4g} rad/s")
    print(f"  sea filter: {model.meta['sea_variant']}, omega0 = {model.meta['omega0']:.4f} rad/s, "
          f"alpha = {model.meta['alpha']:.4f}")
    print("poles (1/s):")
    for p in model.poles():
        if p.imag >= 0:
            sign = "±" if abs(p.imag) > 0 else " "
            print(f"  {p.real:+.4f} {sign} {abs(p.imag):.4f}i")
    print("RMS (stationary, Lyapunov):")
    for i, nm in enumerate(model.output_names):
        v, u = display(rms[nm], model.output_units[i])
        print(f"  {nm:<12s} {rms[nm]:.5g} {model.output_units[i]:<8s} ({v:.4g} {u})")
    return 0


def register(sub) -> None:
    p = sub.add_parser("model", help="build a DD-963 model; print its poles and RMS motions",
                       formatter_class=HelpFormatter,
                       description="Build the report's parametric model for a sea state and print its poles and "
                                   "stationary RMS outputs.  Units are accepted on every quantity; SI otherwise "
                                   "(heading: degrees).")
    add_model_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object, SI units")
    p.set_defaults(func=_run)
