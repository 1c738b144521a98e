"""``shipcast filter``: design the report's Kalman filter and print its poles and RMS errors.

With ``--truth-*`` parameters or ``--calibration`` the filter designed at the given point is
evaluated against another truth model or miscalibrated sensors (Table 4.3): the error then comes
from the Lyapunov equation of the augmented (truth, filter) system.

Shared helpers for ``shipcast predict``: :func:`add_filter_args`, :func:`filter_setup_from_args`.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass

from ...estimation import (ContinuousFilter, SensitivityResult, design_continuous, design_discrete,
                           discrete_filter_sensitivity, filter_sensitivity, report_noise)
from ...estimation.kalman.noise import CHANNELS
from ...conventions import ShipcastError
from ...units import UnitError, parse_duration, parse_quantity
from ..checks import check_range
from ..help import HelpFormatter, description_of
from .model import add_model_args, display, model_from_args, poles_list

#: the smallest noise intensity (SI) a channel may have (the Riccati equation needs R > 0, well conditioned)
MIN_NOISE_INTENSITY = 1e-12
#: the longest sample period of a discrete filter, s (the ship's fastest modes are ~1 s)
MAX_DT_S = 10.0

_MOTIONS = ("heave", "pitch", "sway", "roll", "yaw")


def _channels(group: str) -> tuple[str, ...]:
    return CHANNELS.get(group, ("heave", "pitch", "sway", "roll", "yaw"))


def parse_assignments(text: str | None, *, option: str) -> dict[str, str]:
    """``"heave=0.75ft2,pitch=3e-4rad2"`` -> {"heave": "0.75ft2", "pitch": "3e-4rad2"}."""
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ValueError(f"{option}: expected CHANNEL=VALUE items separated by commas, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        if k in out:
            raise ValueError(f"{option}: channel {k!r} given twice")
        out[k] = v.strip()
    return out


def parse_noise(text: str | None, *, group: str, measured: tuple[str, ...]) -> dict[str, float]:
    """Noise intensities per channel, SI; the report's defaults for channels not given.

    Lengths take an area (``0.75ft2``, ``0.07m^2``; bare = m²), angles an angle squared
    (``3e-4rad2``, ``1deg2``; bare = rad²). A trailing ``*s`` (per unit bandwidth) is accepted.
    """
    defaults = report_noise(group) if group in CHANNELS or group == "five-dof" else {}
    given = parse_assignments(text, option="--noise")
    unknown = set(given) - set(measured)
    if unknown:
        raise ValueError(f"--noise: {sorted(unknown)} not measured; measured channels: {', '.join(measured)}")
    out = {}
    for ch in measured:
        if ch in given:
            raw = given[ch]
            for suffix in ("*s", "·s"):
                if raw.endswith(suffix):
                    raw = raw[: -len(suffix)]
            kind = "area" if ch in ("heave", "sway") else "dimensionless"
            example = "0.75ft2, 0.07m^2" if kind == "area" else "3e-4rad2, 1deg2"
            try:
                v = parse_quantity(raw, kind, name=f"--noise {ch}")
            except UnitError:
                raise ShipcastError(f"--noise {ch}: cannot parse {given[ch]!r} as a noise intensity "
                                    f"(examples: {example})") from None
            if not v >= MIN_NOISE_INTENSITY:
                raise ShipcastError(f"--noise {ch}: the intensity must be ≥ {MIN_NOISE_INTENSITY:g} (SI), got "
                                    f"{given[ch]!r}; a smaller one is a perfect sensor and makes the Riccati "
                                    "equation singular")
            out[ch] = v
        elif ch in defaults:
            out[ch] = defaults[ch]
        else:
            raise ValueError(f"--noise: no default intensity for channel {ch!r}; give {ch}=VALUE")
    return out


def parse_calibration(text: str | None, *, measured: tuple[str, ...]) -> dict[str, float] | None:
    given = parse_assignments(text, option="--calibration")
    if not given:
        return None
    out = {}
    for ch, raw in given.items():
        if ch not in measured:
            raise ValueError(f"--calibration: {ch!r} is not measured; measured channels: {', '.join(measured)}")
        try:
            v = parse_quantity(raw, "dimensionless", name=f"--calibration {ch}")
        except UnitError:
            raise ShipcastError(f"--calibration {ch}: cannot parse {raw!r} as a calibration factor "
                                "(measurement / actual motion, e.g. 0.9)") from None
        out[ch] = check_range(v, name=f"--calibration {ch}", raw=raw, lo=0.0, hi=10.0)
    return out


def one_line_errors(p: argparse.ArgumentParser) -> None:
    """Make ``p`` report bad arguments as one line (exit status 2), like the commands' ValueErrors."""
    def error(message: str):
        hint = ""
        if "expected one argument" in message:
            hint = " (a value starting with '-' needs '=', e.g. --hs=-1ft)"
        p.exit(2, f"{p.prog}: error: {message}{hint}\n")
    p.error = error


def add_filter_args(p: argparse.ArgumentParser) -> None:
    add_model_args(p)
    p.add_argument("--measure", default=None,
                   help="measured outputs, comma separated (default: the group's motions)")
    p.add_argument("--noise", default=None,
                   help="measurement-noise intensities, e.g. heave=0.75ft2,pitch=3e-4rad2 (default: the report's)")
    p.add_argument("--dt", default=None, help="sample period for a discrete filter, e.g. 0.1s (default: continuous)")
    p.add_argument("--calibration", default=None,
                   help="actual sensor calibration factors, e.g. roll=0.9 (measurement fed = c x actual motion)")
    truth = p.add_argument_group("truth model (default: the design point)")
    add_model_args(truth, prefix="truth-")


@dataclass
class FilterSetup:
    model: object
    params: dict
    truth: object
    truth_params: dict
    measured: tuple[str, ...]
    noise: dict
    calibration: dict | None
    filt: object
    mismatched: bool


def filter_setup_from_args(args) -> FilterSetup:
    model, params = model_from_args(args)
    truth_given = any(getattr(args, f"truth_{k}", None) is not None for k in ("speed", "heading", "hs", "wm"))
    if truth_given:
        truth, truth_params = model_from_args(args, prefix="truth-", base=params)
    else:
        truth, truth_params = model, params
    if args.measure:
        measured = tuple(s.strip() for s in args.measure.split(",") if s.strip())
    else:
        measured = tuple(ch for ch in _channels(args.group) if ch in model.output_names)
    for ch in measured:
        if ch not in model.output_names:
            raise ValueError(f"--measure: {ch!r} is not an output of the {args.group} model; "
                             f"outputs: {', '.join(model.output_names)}")
    noise = parse_noise(args.noise, group=args.group, measured=measured)
    cal = parse_calibration(args.calibration, measured=measured)
    if args.dt is None:
        filt = design_continuous(model, measured=measured, V=noise)
    else:
        dt = check_range(parse_duration(args.dt, name="--dt"), name="--dt", raw=args.dt, lo=0.0, hi=MAX_DT_S,
                         unit="s", lo_open=True)
        filt = design_discrete(model, measured=measured, V=noise, dt=dt)
    return FilterSetup(model=model, params=params, truth=truth, truth_params=truth_params, measured=measured,
                       noise=noise, calibration=cal, filt=filt, mismatched=truth_given or cal is not None)


def _intensity_text(channel: str, v: float) -> str:
    from ...units import FT

    if channel.split(".")[0] in ("heave", "sway", "surge"):
        return f"{channel} {v / FT**2:.4g} ft² ({v:.4g} m²)"
    return f"{channel} {v:.4g} rad² ({v / math.radians(1) ** 2:.4g} deg²)"


def format_params(params: dict) -> str:
    """``speed 15.5 ft/s (4.724 m/s), heading 45 deg, Hs 10 ft (3.048 m), wm 0.72 rad/s``: the design point
    in the report's units (the ones the DD-963 options are usually given in) with SI beside."""
    from ...units import FT

    parts = [f"speed {params['speed'] / FT:.4g} ft/s ({params['speed']:.4g} m/s)",
             f"heading {math.degrees(params['heading']):.4g} deg",
             f"Hs {params['hs'] / FT:.4g} ft ({params['hs']:.4g} m)", f"wm {params['wm']:.4g} rad/s"]
    if "sea_variant" in params:
        parts.append(f"sea filter {params['sea_variant']}")
    return ", ".join(parts)


def sensitivity(setup: FilterSetup) -> SensitivityResult:
    outputs = tuple(nm for nm in _MOTIONS if nm in setup.model.output_names)
    fn = filter_sensitivity if isinstance(setup.filt, ContinuousFilter) else discrete_filter_sensitivity
    # calibration multiplies the measured motion, not the noise (reproduces Table 4.3)
    return fn(setup.filt, truth=setup.truth, outputs=outputs, calibration=setup.calibration,
              calibration_scales_noise=False)


def _run(args) -> int:
    setup = filter_setup_from_args(args)
    sens = sensitivity(setup)
    # --json: exactly the schema of issue 3; the design details are in the text output
    out = {"poles": poles_list(setup.filt), "error_rms": sens.error_rms, "rms": sens.truth_rms}
    if args.json:
        print(json.dumps(out))
        return 0
    dt = getattr(setup.filt, "dt", None)
    kind = "continuous" if dt is None else f"discrete, dt = {dt:g} s"
    print(f"shipcast filter: {args.group} Kalman filter ({kind}), measured {', '.join(setup.measured)}")
    print(f"  parameters {format_params(setup.params)}")
    print("  noise intensity: " + ", ".join(_intensity_text(k, v) for k, v in setup.noise.items()))
    if setup.mismatched:
        print(f"  evaluated against truth {format_params(setup.truth_params)}" +
              (f", calibration {setup.calibration}" if setup.calibration else ""))
    print("filter poles (1/s):")
    for pz in setup.filt.poles():
        if pz.imag >= 0:
            sign = "±" if abs(pz.imag) > 0 else " "
            print(f"  {pz.real:+.4f} {sign} {abs(pz.imag):.4f}i")
    print("RMS error / RMS motion:")
    units = dict(zip(setup.model.output_names, setup.model.output_units))
    for nm in sens.outputs:
        e, u = display(sens.error_rms[nm], units[nm])
        r, _ = display(sens.truth_rms[nm], units[nm])
        print(f"  {nm:<6s} {e:.4g} / {r:.4g} {u}  ({100 * e / r:.1f} %)" if r > 0 else f"  {nm:<6s} {e:.4g} {u}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("filter", help="design the Kalman filter; print poles and RMS estimation errors",
                       description=description_of(__doc__), formatter_class=HelpFormatter)
    add_filter_args(p)
    p.add_argument("--json", action="store_true",
                   help='one JSON object, SI: {"poles": [[re, im], ...], "error_rms": {output: value}, '
                        '"rms": {output: value}}')
    one_line_errors(p)
    p.set_defaults(func=_run)
