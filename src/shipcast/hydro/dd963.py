"""The DD-963 data of the 1982 report, loaded from ``models/dd963/dd963.toml`` and converted to SI.

This is the one place where the report's units (ft, long tons force, ton·s²/ft …) become SI.
Every entry of the file carries its value, unit and source; see the file for which
printed values are OCR misreads and why the listing or Appendix 2 was preferred.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..paths import model_file
from ..units import to_si
from .database import VesselDataError

__all__ = ["VesselDataError", "DD963", "load_dd963", "DD963_FILE"]

DD963_FILE = ("dd963", "dd963.toml")

_REQUIRED = {
    "report": ["g"],
    "particulars": ["length", "beam", "draft", "block_coefficient", "displacement", "gm", "vcg", "xcg"],
    "rigid_body": ["mass", "ixx", "iyy", "izz"],
    "heave_pitch": ["m33_total", "m35_total", "m53_total", "m55_total", "b33", "b35", "b35_u", "b53", "b53_u", "b55",
                    "c33", "c35", "c35_u", "c53", "c53_u", "c55", "c55_uu", "heave_force_gain", "pitch_moment_gain",
                    "force_zeta"],
    "sway_roll_yaw": ["a22", "a24", "a44", "a26", "a46", "a66", "b22", "b24", "b44", "b26", "b46", "b66",
                      "roll_damping_factor", "speed_term_wave_frequency", "m22", "m24", "m26", "c44", "force_omega",
                      "force_zeta", "sway_force_gain", "roll_moment_gain", "yaw_moment_gain"],
    "measurement_noise": ["heave_pitch", "sway_roll_yaw"],
}


@dataclass(frozen=True)
class DD963:
    """DD-963 data in SI.  Each section maps entry name -> float or tuple of floats.

    ``sources`` maps "section.entry" -> the source text from the data file.
    """

    g: float
    particulars: Mapping[str, float]
    rigid_body: Mapping[str, float]
    heave_pitch: Mapping[str, float]
    sway_roll_yaw: Mapping[str, object]
    measurement_noise: Mapping[str, tuple]
    sources: Mapping[str, str]
    path: str

    @property
    def cog(self) -> np.ndarray:
        """Centre of gravity (x, y, z) in m relative to the origin (waterplane, amidships)."""
        return np.array([self.particulars["xcg"], 0.0, self.particulars["vcg"]])


def _convert(path: Path, section: str, key: str, entry) -> tuple[object, str]:
    where = f"{path}: [{section}] {key}"
    if not isinstance(entry, dict) or "value" not in entry or "unit" not in entry:
        raise VesselDataError(f"{where}: expected a table with 'value' and 'unit', got {entry!r}")
    value, unit = entry["value"], entry["unit"]
    try:
        if isinstance(value, list):
            units = unit if isinstance(unit, list) else [unit] * len(value)
            if len(units) != len(value):
                raise VesselDataError(f"{where}: {len(value)} values but {len(units)} units")
            out = tuple(to_si(float(v), u) for v, u in zip(value, units))
            bad = [v for v in out if not math.isfinite(v)]
        else:
            out = to_si(float(value), unit)
            bad = [] if math.isfinite(out) else [out]
    except (TypeError, ValueError) as exc:
        if isinstance(exc, VesselDataError):
            raise
        raise VesselDataError(f"{where}: {exc}") from None
    if bad:
        raise VesselDataError(f"{where}: non-finite value {value!r}")
    return out, str(entry.get("source", ""))


def load_dd963(path: str | Path | None = None) -> DD963:
    """Load and convert the DD-963 data file (default: the shipped ``models/dd963/dd963.toml``)."""
    if path is None:  # the hot path (the truth's force model asks once per wave component)
        return _load_cached(_default_path(os.environ.get("SHIPCAST_MODELS")))
    return _load_cached(str(Path(path).resolve()))


@lru_cache(maxsize=4)
def _default_path(models_env: str | None) -> str:
    """The resolved shipped data file; cached per $SHIPCAST_MODELS (path resolution was 0.24 ms a call)."""
    return str(model_file(*DD963_FILE).resolve())


@lru_cache(maxsize=8)
def _load_cached(path_str: str) -> DD963:
    path = Path(path_str)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise VesselDataError(f"vessel data file not found: {path}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise VesselDataError(f"{path}: not a valid TOML file: {exc}") from None
    sections: dict[str, dict] = {}
    sources: dict[str, str] = {}
    for section, keys in _REQUIRED.items():
        if section not in raw:
            raise VesselDataError(f"{path}: missing section [{section}]")
        sec = {}
        for key in keys:
            if key not in raw[section]:
                raise VesselDataError(f"{path}: [{section}] is missing '{key}'")
            sec[key], sources[f"{section}.{key}"] = _convert(path, section, key, raw[section][key])
        extra = set(raw[section]) - set(keys)
        if extra:
            raise VesselDataError(f"{path}: [{section}] has unknown keys {sorted(extra)}")
        sections[section] = sec
    for name in ("length", "beam", "draft", "displacement"):
        if sections["particulars"][name] <= 0:
            raise VesselDataError(f"{path}: [particulars] {name} must be > 0")
    for name in ("mass", "ixx", "iyy", "izz"):
        if sections["rigid_body"][name] <= 0:
            raise VesselDataError(f"{path}: [rigid_body] {name} must be > 0")
    return DD963(
        g=sections["report"]["g"],
        particulars=MappingProxyType(sections["particulars"]),
        rigid_body=MappingProxyType(sections["rigid_body"]),
        heave_pitch=MappingProxyType(sections["heave_pitch"]),
        sway_roll_yaw=MappingProxyType(sections["sway_roll_yaw"]),
        measurement_noise=MappingProxyType(sections["measurement_noise"]),
        sources=MappingProxyType(sources),
        path=str(path),
    )
