"""Run a scenario's ``[gates]`` (:mod:`shipcast.testbench.gates`) against its run: the user's CI gates
and the project's own use this one path.

:func:`gate_series` turns a Result into the error series an ``"auto"`` tolerance needs (the keys of
:data:`~shipcast.testbench.gates.SERIES_KEYS`), over the run's scoring window; :func:`gate_result`
evaluates a parsed spec on a Result.
"""

from __future__ import annotations

import numpy as np

from .gates import GateReport, GateSpec, evaluate_gates
from .result import Result, horizon_label

__all__ = ["gate_series", "gate_result"]


def gate_series(result: Result) -> dict[str, np.ndarray]:
    """{series key: (M,)} of ``result`` over its scoring window (see :data:`gates.SERIES_KEYS`)."""
    a = result.arrays
    t = a["t"]
    skip = result.scores["scoring_window"]["skip_s"]
    valid = t >= skip - 1e-9
    out: dict[str, np.ndarray] = {}
    for d in result.scores.get("estimation", {}):
        out[f"estimation.{d}.error"] = (a[f"est.{d}"] - a[f"truth.{d}"])[valid]
        out[f"estimation.{d}.sigma"] = a[f"sigma.{d}"][valid]
    for h in result.scenario.predictor.horizons_s:
        lab = horizon_label(h)
        for d in result.scores.get("prediction", {}).get(lab, {}):
            ok = t - h >= skip - 1e-9  # the issue time t − h is scored
            out[f"prediction.{lab}.{d}.error"] = (a[f"pred.{d}.{lab}"] - a[f"truth.{d}"])[ok]
            out[f"prediction.{lab}.{d}.truth"] = a[f"truth.{d}"][ok]
    if "deck.false_safe" in result.score_series:
        out["deck.false_safe"] = result.score_series["deck.false_safe"]
    return out


def gate_result(spec: GateSpec, result: Result) -> GateReport:
    """The report of ``spec``'s gates on ``result`` (suite: scenario / estimator)."""
    est = result.scores.get("estimator", {}).get("kind", "estimator")
    return evaluate_gates(spec, result.scores, series=gate_series(result),
                          suite=f"{result.scenario.name}/{est}")
