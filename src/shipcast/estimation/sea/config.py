"""``adaptive-kf``'s parameters: one frozen, validated :class:`AdaptiveConfig` (SI units; each field's meaning and
default in :class:`~shipcast.estimation.sea.estimator.AdaptiveKF`'s docstring).  A bad value raises one
:class:`~shipcast.estimation.protocol.EstimatorError` line naming the param, its unit and the value."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal, Mapping

import numpy as np

from ...models.database.directions import MAX_DIRECTIONS
from ..protocol import EstimatorError, positive_param
from .forces import ADAPTIVE_FORCE_MODELS

__all__ = ["AdaptiveConfig", "DEFAULT_GUESS", "NAME"]

NAME = "adaptive-kf"
#: the documented default guess of the sea: deliberately none of the shipped scenarios' seas
DEFAULT_GUESS = {"wm_rad_s": 0.6, "hs_m": 2.5, "heading_rad": math.radians(60.0)}


def _error(message: str) -> EstimatorError:
    return EstimatorError(f"estimator {NAME!r}: {message}")


@dataclass(frozen=True)
class AdaptiveConfig:
    """The parameters of ``adaptive-kf`` (SI: s, rad, rad/s, m), validated and normalised in ``__post_init__``
    (numbers to floats, pairs to tuples, ``post_change`` None to "on with the short test").  Build one from an
    estimator's params table with :meth:`from_params`, which also rejects unknown names."""

    window_s: float = 600.0
    refit_s: float = 60.0
    first_fit_s: float = 120.0
    memory_s: float = 3600.0
    band_rad_s: tuple[float, float] = (0.2, 3.0)
    wm_range_rad_s: tuple[float, float] = (0.3, 1.6)
    wm_ratio: float = 1.05
    phi_step_rad: float = math.radians(7.5)
    global_every_s: float = 600.0
    change_threshold: float = 12.0
    forget_s: float | None = None
    short_test_s: float | None = None
    short_threshold: float = 8.0
    post_change: bool | None = None
    short_every: int = 1
    short_steps: int = 1
    hold_model_error: bool = True
    model_error: bool = True
    model_error_threshold: float = 6.0
    matching_s: float = 300.0
    sigma_matching: bool = True
    matching: Literal["prior", "innovation"] = "prior"
    matching_z: float = 3.0
    redesign_rel: float = 0.03
    redesign_phi_rad: float = math.radians(1.5)
    refilter_s: float = 240.0
    integrity_window_s: float = 30.0
    integrity_threshold: float = 2.0
    channel_threshold: float = 0.10
    integrity_model_error_lr: float = 100.0
    lf_dofs: tuple[str, ...] = ("sway", "yaw")
    lf_corner_rad_s: float = 0.02
    lf_band_rad_s: tuple[float, float] = (0.005, 0.15)
    max_heading_sigma_rad: float = math.radians(15.0)
    wm0_rad_s: float = DEFAULT_GUESS["wm_rad_s"]
    hs0_m: float = DEFAULT_GUESS["hs_m"]
    heading0_rad: float = DEFAULT_GUESS["heading_rad"]
    forces: Literal["report", "fitted"] = "report"
    force_cache: str | bool | None = None
    second_system: bool = False
    second_system_threshold: float | None = None
    second_every_s: float = 600.0
    spreading_s: float | None = None
    spreading_directions: int = 3
    blas_threads: int | None = 1

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> "AdaptiveConfig":
        """The config of an estimator's params table; an unknown name is an error naming it."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(params) - known)
        if unknown:
            raise _error(f"unknown param{'s' if len(unknown) > 1 else ''} {unknown}")
        return cls(**params)

    def __post_init__(self) -> None:
        def put(name: str, value) -> None:
            object.__setattr__(self, name, value)

        def positive(name: str, value, unit: str) -> float:
            return positive_param(NAME, name, value, unit)

        def pair(name: str, unit: str) -> tuple[float, float]:
            v = getattr(self, name)
            return (positive(f"{name}[0]", v[0], unit), positive(f"{name}[1]", v[1], unit))

        for name in ("window_s", "refit_s", "first_fit_s", "memory_s"):
            put(name, positive(name, getattr(self, name), "s"))
        put("band_rad_s", pair("band_rad_s", "rad/s"))
        put("wm_range_rad_s", pair("wm_range_rad_s", "rad/s"))
        put("wm_ratio", positive("wm_ratio", self.wm_ratio, ""))
        if self.wm_ratio <= 1.0:
            raise _error(f"param wm_ratio must be > 1, got {self.wm_ratio!r}")
        put("phi_step_rad", positive("phi_step_rad", self.phi_step_rad, "rad"))
        put("global_every_s", positive("global_every_s", self.global_every_s, "s"))
        put("change_threshold", positive("change_threshold", self.change_threshold, ""))
        # the stored windows' forgetting and the short-record change test (None / False: off)
        put("forget_s", None if self.forget_s is None else positive("forget_s", self.forget_s, "s"))
        put("short_test_s", None if self.short_test_s is None else positive("short_test_s", self.short_test_s, "s"))
        put("short_threshold", positive("short_threshold", self.short_threshold, ""))
        # default: with the short test (the two make the change tracking)
        put("post_change", (self.short_test_s is not None) if self.post_change is None else bool(self.post_change))
        put("short_every", int(positive("short_every", self.short_every, "")))
        put("short_steps", int(positive("short_steps", self.short_steps, "")))
        put("hold_model_error", bool(self.hold_model_error))
        put("model_error", bool(self.model_error))
        put("model_error_threshold", positive("model_error_threshold", self.model_error_threshold, ""))
        put("matching_s", positive("matching_s", self.matching_s, "s"))
        put("sigma_matching", bool(self.sigma_matching))
        put("matching_z", positive("matching_z", self.matching_z, ""))
        if self.matching not in ("innovation", "prior"):
            raise _error(f"param matching must be 'innovation' or 'prior', got {self.matching!r}")
        put("redesign_rel", positive("redesign_rel", self.redesign_rel, ""))
        put("redesign_phi_rad", positive("redesign_phi_rad", self.redesign_phi_rad, "rad"))
        put("refilter_s", positive("refilter_s", self.refilter_s, "s"))
        put("integrity_window_s", positive("integrity_window_s", self.integrity_window_s, "s"))
        put("integrity_threshold", positive("integrity_threshold", self.integrity_threshold, ""))
        put("channel_threshold", positive("channel_threshold", self.channel_threshold, ""))
        put("integrity_model_error_lr", positive("integrity_model_error_lr", self.integrity_model_error_lr, ""))
        lf = self.lf_dofs
        if isinstance(lf, str) or not all(isinstance(x, str) for x in lf):
            raise _error(f"param lf_dofs must be a list of DOF names, got {lf!r}")
        put("lf_dofs", tuple(lf))
        put("lf_corner_rad_s", positive("lf_corner_rad_s", self.lf_corner_rad_s, "rad/s"))
        lfb = self.lf_band_rad_s
        put("lf_band_rad_s", pair("lf_band_rad_s", "rad/s"))
        if self.lf_band_rad_s[1] > self.band_rad_s[0]:
            raise _error(f"param lf_band_rad_s must lie below band_rad_s ({self.band_rad_s[0]} rad/s), got {lfb!r}")
        put("max_heading_sigma_rad", positive("max_heading_sigma_rad", self.max_heading_sigma_rad, "rad"))
        put("wm0_rad_s", positive("wm0_rad_s", self.wm0_rad_s, "rad/s"))
        put("hs0_m", positive("hs0_m", self.hs0_m, "m"))
        put("heading0_rad", float(self.heading0_rad))
        if self.forces not in ADAPTIVE_FORCE_MODELS:
            raise _error(f"param forces must be one of {', '.join(repr(f) for f in ADAPTIVE_FORCE_MODELS)}, "
                         f"got {self.forces!r}")
        if self.force_cache not in (None, False) and not isinstance(self.force_cache, str):
            raise _error(f"param force_cache must be a folder (a string), false (memory only) or absent (the user "
                         f"cache folder), got {self.force_cache!r}")
        v = self.second_system
        if isinstance(v, str) and v.strip().lower() in ("true", "false"):  # the command line's --param gives text
            v = v.strip().lower() == "true"
        if not isinstance(v, (bool, np.bool_)):
            raise _error(f"param second_system must be true or false, got {v!r}")
        put("second_system", bool(v))
        st = self.second_system_threshold
        put("second_system_threshold", None if st is None else positive("second_system_threshold", st, ""))
        put("second_every_s", positive("second_every_s", self.second_every_s, "s"))
        # a short-crested sea in the model (opt-in): N_d long-crested directions of a cos-2s spreading
        sp, nd = self.spreading_s, self.spreading_directions
        put("spreading_s", None if sp is None else positive("spreading_s", sp, ""))
        if isinstance(nd, bool) or not isinstance(nd, int) or not 1 <= nd <= MAX_DIRECTIONS:
            raise _error(f"param spreading_directions must be a whole number 1 .. {MAX_DIRECTIONS}, got {nd!r}")
        if self.spreading_s is not None and self.second_system:
            raise _error("params spreading_s and second_system cannot be combined (one short-crested sea, or a "
                         "long-crested sea plus a second system)")
        bt = self.blas_threads
        if bt is not None and (isinstance(bt, bool) or not isinstance(bt, int) or bt < 1):
            raise _error(f"param blas_threads must be a whole number >= 1 or None, got {bt!r}")

    @property
    def guess(self) -> dict[str, float]:
        """The default guess of the sea: ``wm_rad_s``, ``hs_m``, ``heading_rad`` (report φ)."""
        return {"wm_rad_s": self.wm0_rad_s, "hs_m": self.hs0_m, "heading_rad": self.heading0_rad}
