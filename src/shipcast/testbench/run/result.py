"""The Result of a run: typed series, scores and provenance, handed to io/ and viz/.

The series are stored under typed keys (:mod:`shipcast.testbench.run.series`).  Their file names in
``timeseries.npz``, made at the io edge (:mod:`shipcast.io.series_names`; all SI, one sample per filter
step at ``t``):

========================  =====================================================================
``t``                     sample times, s (the filter's clock, every ``sensors.period``)
``truth.<dof>``           true motion (m or rad): heave, pitch, sway, roll, yaw
``truth.eta``             wave elevation at the ship's origin, m (when the truth provides it)
``meas.<channel>``        measurement as fed to the filter (calibration applied; NaN = dropout)
``est.<dof>``             filter estimate
``sigma.<dof>``           filter σ of that estimate
``pred.<dof>.<τ>s``       prediction of the motion at t, issued at t − τ (NaN for t < τ)
``pred_sigma.<dof>.<τ>s`` its σ from P(τ) (eq 80b)
``nis``                   normalised innovation squared per step (NaN where nothing was measured)
``nis_dof``               channels used in that step
``nees``                  normalised estimation error squared of the motions (see ``notes/scenarios.md``)
``truth.deck.vertical``    deck-point vertical (and ``.lateral``) displacement, m, with ``est.``, ``sigma.``,
                          ``pred.`` … when the scenario sets a deck point
========================  =====================================================================

Arrays on other axes (``extra``): ``curve.tau`` (T,) s and ``curve.empirical.<dof>``,
``curve.theory.<dof>`` (T,) — prediction error / truth RMS; ``fan.t`` (F,) s,
``fan.<dof>.mean``/``.sigma``/``.truth`` — the prediction issued at ``fan.t0``; ``pose.t`` (P,) s,
``pose.pos`` (P, 3) m, ``pose.quat`` (P, 4) w-x-y-z and ``pose.qpos`` (P, 7) of the hull for recordings
and video; ``hull.vertices`` (V, 3) m / ``hull.faces`` (F, 3) its visual mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..scenario.schema import Scenario
from ..scoring.typed import Scores
from .series import TIME, SeriesKey, SeriesKind

__all__ = ["Result", "TIMESERIES_PATTERNS", "undocumented_names"]

#: every array name ``timeseries.npz`` may hold, as regular expressions (the table above, the extra arrays
#: and the ``partial`` flag); notes/validation_bench.md lists the same names, and a test checks a real run's file
TIMESERIES_PATTERNS: tuple[str, ...] = (
    r"t", r"partial", r"config_hash", r"seed",
    r"truth\.(heave|pitch|sway|roll|yaw|eta)", r"truth\.deck\.(vertical|lateral)",
    r"meas\.(heave|pitch|sway|roll|yaw)(\.vel|\.acc)?",
    r"(est|sigma)\.(heave|pitch|sway|roll|yaw)", r"(est|sigma)\.deck\.(vertical|lateral)(\.vel|\.acc)?",
    r"(pred|pred_sigma)\.(heave|pitch|sway|roll|yaw|deck\.vertical|deck\.lateral)\.[0-9.]+s",
    r"nis", r"nis_dof", r"nees",
    r"curve\.tau", r"curve\.(empirical|theory)\.(heave|pitch|sway|roll|yaw|deck\.vertical|deck\.lateral)",
    r"fan\.t", r"fan\.t0",
    r"fan\.(heave|pitch|sway|roll|yaw|deck\.vertical|deck\.lateral)\.(mean|sigma|truth|perfect_mean|perfect_sigma)",
    r"pose\.(t|pos|quat|qpos)", r"hull\.(vertices|faces)", r"components\.(omega|omega_e|amplitude|phase|heading)",
    r"sea\.(wm|hs|heading)(\.sigma)?", r"sea\.fit_segments", r"integrity", r"integrity\.[a-z_]+", r"innovation_ratio\.[a-z.]+",
)


def undocumented_names(names) -> list[str]:
    """The names in ``names`` that match none of :data:`TIMESERIES_PATTERNS`."""
    import re

    pats = [re.compile(p) for p in TIMESERIES_PATTERNS]
    return [n for n in names if not any(p.fullmatch(n) for p in pats)]


@dataclass
class Result:
    """What a run produced.

    ``store``: every series keyed by its typed :class:`~shipcast.testbench.run.series.SeriesKey` (the time
    series on ``t`` and the arrays on other axes: curve, fan, poses); the file names of the table above
    are made from the keys only at the io edge (:mod:`shipcast.io.series_names`).  ``scores``: the typed
    :class:`~shipcast.testbench.scoring.typed.Scores` (None before the run was scored; ``scores.to_dict()`` is
    summary.json's form); ``meta``: seeds, versions, config hash, timings."""

    scenario: Scenario
    store: dict[SeriesKey, np.ndarray] = field(default_factory=dict)
    scores: Scores | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    partial: bool = False
    partial_reason: str = ""
    #: a zero-argument callable returning the truth's ``mujoco.MjModel`` (for the video), or None
    model_factory: Any = None
    #: the runner's TruthData (kept so another filter design can be scored on the same truth), or None
    truth_data: Any = None
    #: per-sample score series that are not written (e.g. ``deck.false_safe`` for the gates' auto tolerance)
    score_series: dict = field(default_factory=dict)

    @property
    def dofs(self) -> tuple[str, ...]:
        return self.scenario.vessel.dofs

    @property
    def t(self) -> np.ndarray:
        """(N,) s: the sample times (empty before anything was simulated)."""
        t = self.store.get(TIME)
        return np.zeros(0) if t is None else t

    @property
    def n_samples(self) -> int:
        return int(len(self.t))

    @property
    def horizons(self) -> tuple[float, ...]:
        return self.scenario.predictor.horizons_s

    def series(self, kind: SeriesKind, name: str | None = None, tau: float | None = None,
               part: str | None = None) -> np.ndarray | None:
        """``series("truth", "roll")``, ``series("pred", "roll", 5.0)``, ``series("fan", "roll", part="mean")``;
        None if the run has no such series."""
        return self.store.get(SeriesKey(kind, name, horizon_s=tau, part=part))

    def keys(self, kind: SeriesKind) -> list[SeriesKey]:
        """The keys of every series of ``kind`` the run holds, in the order they were stored."""
        return [k for k in self.store if k.kind == kind]

    def summary(self) -> dict[str, Any]:
        """The content of summary.json but its ``arrays`` list (the file names: added at the io edge,
        :func:`shipcast.io.results.result_summary`): scenario as run, scores, provenance."""
        return {"scenario": self.scenario.name, "description": self.scenario.description,
                "source": self.scenario.source, "config_hash": self.scenario.config_hash(),
                "scores": {} if self.scores is None else self.scores.to_dict(), "meta": self.meta, "scenario_as_run": self.scenario.to_dict(),
                "n_samples": self.n_samples}

    def truncated(self, n: int) -> "Result":
        """A copy keeping the first ``n`` samples of every time series (for partial results)."""
        store = {k: (v[:n] if k.on_t else v) for k, v in self.store.items()}
        return Result(scenario=self.scenario, store=store, scores=self.scores,
                      meta=dict(self.meta), partial=self.partial, partial_reason=self.partial_reason,
                      model_factory=self.model_factory)
