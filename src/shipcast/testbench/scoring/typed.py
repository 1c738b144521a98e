"""Typed scores of a run: frozen results at the core, named at the edge.

:class:`Scores` holds :class:`EstimationScore`, :class:`PredictionScore` (per horizon in s, per output),
:class:`HorizonScore`, :class:`ConsistencyScore` (NEES, NIS) and the landing-window scores; string keys such
as ``"2s"`` are made only by :meth:`Scores.to_dict`; :class:`CoverageScore` is the coverage of a forecast's
95 % band with its binomial standard error, the form summary.json holds (its layout is
documented in the README, "Reading the scores").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

from ...conventions import horizon_label

__all__ = ["EstimationScore", "PredictionScore", "HorizonScore", "ConsistencyScore", "CoverageScore", "LandingScore",
           "Scores", "COVERAGE_ACCEPT"]

#: the coverage of a 95 % band that reads as honest (an estimator's band is scored against it)
COVERAGE_ACCEPT = (0.90, 0.98)


@dataclass(frozen=True)
class EstimationScore:
    """RMS estimation error (SI), the RMS σ the estimator claimed, their ratio, the truth's RMS motion."""

    rms_error: float
    sigma: float
    ratio: float
    truth_rms: float


@dataclass(frozen=True)
class PredictionScore:
    """At one horizon: RMS prediction error, the RMS σ claimed (``bound``, √(cP(τ)cᵀ) for the report's
    filter), their ratio, and both normalised by the RMS motion; a replay against a noisy log adds
    ``coverage95`` (the share of targets inside the forecast's 95 % band, None where the forecast has no σ)
    and ``n`` (the forecasts scored), which a run leaves None and out of its dict."""

    rms_error: float
    bound: float
    ratio: float
    normalised_error: float
    normalised_bound: float
    coverage95: float | None = None
    n: int | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.n is None:
            d.pop("coverage95")
            d.pop("n")
        return d


@dataclass(frozen=True)
class HorizonScore:
    """Horizon (s) where the normalised prediction error reaches ``threshold``: measured (``empirical``),
    from the filter's P (``theory``) and with a perfect state (``perfect_state_theory``); NaN where the
    estimator has no model to give the theory."""

    empirical: float
    theory: float
    perfect_state_theory: float
    threshold: float


@dataclass(frozen=True)
class ConsistencyScore:
    """A χ² consistency score (NEES or NIS): the time-averaged value, its dof, the 95 % band of the mean."""

    mean: float
    dof: float
    band: tuple[float, float]
    in_band: bool
    details: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ConsistencyScore":
        rest = {k: v for k, v in d.items() if k not in ("mean", "dof", "band", "in_band")}
        return cls(mean=float(d["mean"]), dof=float(d["dof"]), band=tuple(float(x) for x in d["band"]),
                   in_band=bool(d["in_band"]), details=rest)

    def to_dict(self) -> dict:
        return {"mean": self.mean, "dof": self.dof, "band": list(self.band), "in_band": self.in_band,
                **dict(self.details)}


@dataclass(frozen=True)
class CoverageScore:
    """The share of targets inside a forecast's 95 % band (``value``, dimensionless) over ``n`` forecasts, its
    binomial standard error √(p(1 − p)/N_eff) with N_eff = ``n_eff`` the effectively independent forecasts
    (the indicator series' integrated autocorrelation time ``autocorr_time``, samples: overlapping forecasts
    share their errors), and ``accept`` the range read as honest."""

    value: float
    se: float
    n: int
    n_eff: float
    autocorr_time: float
    accept: tuple[float, float] = COVERAGE_ACCEPT

    @property
    def in_range(self) -> bool:
        """``value`` lies inside ``accept`` (ends included)."""
        return self.accept[0] <= self.value <= self.accept[1]

    def to_dict(self) -> dict:
        return {"value": self.value, "se": self.se, "n": self.n, "n_eff": self.n_eff,
                "autocorr_time_samples": self.autocorr_time, "accept": list(self.accept), "in_range": self.in_range}


@dataclass(frozen=True)
class LandingScore:
    """The landing-window flag's scores at the scenario's margin (``values``) and at 0-3 σ (``by_margin``)."""

    values: Mapping[str, Any]
    by_margin: Mapping[str, Mapping[str, float]]

    def to_dict(self) -> dict:
        return {**dict(self.values), "by_margin": {k: dict(v) for k, v in self.by_margin.items()}}


@dataclass(frozen=True)
class Scores:
    """All scores of a run (SI)."""

    estimation: Mapping[str, EstimationScore]
    prediction: Mapping[float, Mapping[str, PredictionScore]]
    horizon: Mapping[str, HorizonScore]
    nees: ConsistencyScore | None
    nis: ConsistencyScore | None
    deck: LandingScore | None
    scoring_window: Mapping[str, float]
    estimator: Mapping[str, Any] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The summary.json form: ``estimation.<dof>``, ``prediction.<τ>s.<dof>``, ``horizon_s.<dof>``,
        ``consistency.{nees,nis}``, ``deck``, ``scoring_window``, ``estimator`` and any extra sections."""
        out: dict[str, Any] = {
            "estimation": {k: asdict(v) for k, v in self.estimation.items()},
            "prediction": {horizon_label(h): {k: v.to_dict() for k, v in e.items()} for h, e in self.prediction.items()},
            "horizon_s": {k: asdict(v) for k, v in self.horizon.items()},
            "consistency": {},
        }
        if self.nees is not None:
            out["consistency"]["nees"] = self.nees.to_dict()
        if self.nis is not None:
            out["consistency"]["nis"] = self.nis.to_dict()
        if self.deck is not None:
            out["deck"] = self.deck.to_dict()
        out["scoring_window"] = dict(self.scoring_window)
        if self.estimator:
            out["estimator"] = dict(self.estimator)
        for k, v in self.extra.items():
            out[k] = v
        return out


def nan_if_none(x) -> float:
    return math.nan if x is None else float(x)
