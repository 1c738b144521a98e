"""Typed keys of a run's time series: what a series is, never how a file names it.

A :class:`SeriesKey` says which series an array is — its kind (truth, measurement, estimate, σ,
prediction …), the motion or channel, the horizon of a prediction, the part of a fan — as data.  The
testbench stores, looks up and scores series by these keys only.  The string names of
``timeseries.npz`` (``pred.roll.2s``) are made from them in one place, at the io edge
(:func:`shipcast.io.series_names.series_name`), and read back there (``parse_series_name``).

Kinds whose arrays lie on the run's time axis ``t`` (one sample per filter step), with their units:

=================  ================================================================================
``t``              sample times, s
``truth``          true motion of ``name`` (m or rad), the wave elevation ``eta`` (m), a deck output
``meas``           measurement of channel ``name`` as fed to the estimator (NaN = dropout)
``est``            the estimate of output ``name``; ``sigma`` its σ
``pred``           prediction of ``name`` at t issued at t − ``horizon_s``; ``pred_sigma`` its σ
``nees``           normalised estimation error squared (the testbench's)
``estimator``      a per-sample extra the estimator itself names (``nis``, ``nis_dof``, ``sea.wm`` …)
=================  ================================================================================

Kinds on other axes: ``curve_tau`` (T,) s and ``curve_empirical`` / ``curve_theory`` of ``name`` (T,);
``fan_t`` (F,) s, ``fan_t0`` (), ``fan`` of ``name`` with ``part`` mean/sigma/truth/perfect_mean/perfect_sigma;
``truth_aux``: arrays the truth names itself (hull poses ``pose.*``, mesh ``hull.*``, sea ``components.*``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from ...units import check_number

__all__ = ["SeriesKey", "SeriesKind", "ON_T_KINDS", "TIME", "NEES", "CURVE_TAU", "FAN_T", "FAN_T0", "FAN_PARTS"]

SeriesKind = Literal["t", "truth", "meas", "est", "sigma", "pred", "pred_sigma", "nees", "estimator",
                     "curve_tau", "curve_empirical", "curve_theory", "fan_t", "fan_t0", "fan", "truth_aux"]
_KINDS: tuple[str, ...] = get_args(SeriesKind)

#: kinds whose arrays have one sample per entry of ``t``
ON_T_KINDS = frozenset({"t", "truth", "meas", "est", "sigma", "pred", "pred_sigma", "nees", "estimator"})
_NAMELESS = frozenset({"t", "nees", "curve_tau", "fan_t", "fan_t0"})
_WITH_HORIZON = frozenset({"pred", "pred_sigma"})
#: the parts of a prediction fan (``fan`` keys)
FAN_PARTS = ("mean", "sigma", "truth", "perfect_mean", "perfect_sigma")


@dataclass(frozen=True)
class SeriesKey:
    """One series of a run.  ``kind`` (:data:`SeriesKind`); ``name``: the output, DOF or channel
    (``"roll"``, ``"deck.vertical"``, ``"roll.vel"``), or the estimator's / truth's own name for
    ``estimator`` / ``truth_aux``; ``horizon_s`` (s): the horizon of ``pred`` / ``pred_sigma`` only;
    ``part``: of a ``fan`` only (:data:`FAN_PARTS`)."""

    kind: SeriesKind
    name: str | None = None
    horizon_s: float | None = None
    part: str | None = None

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"SeriesKey: kind {self.kind!r} is not one of {', '.join(_KINDS)}")
        if self.kind in _NAMELESS:
            if self.name is not None:
                raise ValueError(f"SeriesKey: kind {self.kind!r} takes no name, got {self.name!r}")
        elif not isinstance(self.name, str) or not self.name:
            raise ValueError(f"SeriesKey: kind {self.kind!r} needs a name (an output or channel), got {self.name!r}")
        if self.kind in _WITH_HORIZON:
            object.__setattr__(self, "horizon_s", check_number(
                self.horizon_s, name=f"SeriesKey: kind {self.kind!r}: horizon_s", kind="nonnegative", unit="s"))
        elif self.horizon_s is not None:
            raise ValueError(f"SeriesKey: kind {self.kind!r} takes no horizon_s, got {self.horizon_s!r}")
        if self.kind == "fan":
            if self.part not in FAN_PARTS:
                raise ValueError(f"SeriesKey: a fan's part must be one of {', '.join(FAN_PARTS)}, got {self.part!r}")
        elif self.part is not None:
            raise ValueError(f"SeriesKey: kind {self.kind!r} takes no part, got {self.part!r}")

    @property
    def on_t(self) -> bool:
        """True when the array has one sample per entry of ``t``."""
        return self.kind in ON_T_KINDS


TIME = SeriesKey("t")
NEES = SeriesKey("nees")
CURVE_TAU = SeriesKey("curve_tau")
FAN_T = SeriesKey("fan_t")
FAN_T0 = SeriesKey("fan_t0")
