"""``shipcast compare``: several estimators on the same truth, with paired sampling errors.

Each scenario's truth is simulated once (:func:`shipcast.testbench.run.runner.simulate_truth`) and every
estimator sees the same measurements (``run_scenario(..., truth=...)``), so the differences are paired:
their common noise — the same sea, the same sensor noise — cancels, and what is left is measured by
the autocovariance of the paired error series (:func:`shipcast.testbench.scoring.statistics.paired_difference`),
which holds for any estimator.  ``diff`` is A's normalised error minus B's; "A beats B" is diff < −2 se.

The comparison is scored over the samples every estimator scores (t ≥ the latest of the scenario's skip
and every estimator's ``ready_after_s``), so all rows of a table rest on the same data.

Where an estimator gives a σ with its forecasts, its row carries the coverage of its 95 % band per horizon
and DOF (:func:`~shipcast.testbench.scoring.statistics.band_coverage`: the share of the truth inside
forecast ± 1.96 σ over the same scored forecasts, with its binomial SE from the effective number of
independent forecasts), read against 0.90–0.98.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...conventions import horizon_label
from ...measures import horizon_at
from ..run.result import Result
from ..run.series import CURVE_TAU
from ..run.runner import run_scenario, simulate_truth
from ..scenario.schema import Scenario
from ..scoring.statistics import MIN_SAMPLES, StatisticsError, band_coverage, paired_difference
from ..scoring.typed import CoverageScore

__all__ = ["EstimatorRow", "ScenarioComparison", "compare_scenario", "comparison_to_dict", "paired_differences",
           "coverages"]


@dataclass(frozen=True)
class EstimatorRow:
    """One estimator's scores on the common window: estimation RMS error (SI) per DOF, normalised
    prediction error per horizon (s) and DOF, empirical 25 % horizon (s) per DOF, NEES (mean, band) where a
    σ is given, the per-sample cost (µs), and ``coverage`` {horizon s: {DOF: :class:`CoverageScore`}} of the
    forecasts' 95 % band where they give a σ (empty where none does)."""

    name: str
    estimation: dict[str, float]
    prediction: dict[float, dict[str, float]]
    horizon_s: dict[str, float]
    nees: dict[str, Any] | None
    cost_us_per_sample: float
    knows: tuple[str, ...]
    coverage: dict[float, dict[str, CoverageScore]] = field(default_factory=dict)


@dataclass(frozen=True)
class ScenarioComparison:
    """The estimators of one scenario and their paired differences
    (``paired[A][B]["prediction"][h][dof]`` = PairedDifference)."""

    scenario: Scenario
    rows: dict[str, EstimatorRow]
    paired: dict[str, dict[str, dict]]
    results: dict[str, Result] = field(repr=False)
    window: dict[str, float]
    truth_s: float

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def description(self) -> str:
        return self.scenario.description or ""

    @property
    def basis(self) -> str:
        """What the rows share, in one sentence (the table's caption)."""
        return f"one truth simulation ({self.truth_s:.1f} s) shared by all estimators."


def _target_errors(r: Result, dof: str, h: float, start_s: float) -> np.ndarray:
    """(N,) prediction error at the target time, NaN unless the issue time t − h ≥ ``start_s``."""
    t = r.t
    e = r.series("pred", dof, h) - r.series("truth", dof)
    return np.where(t - h >= start_s - 1e-9, e, np.nan)


def _estimation_errors(r: Result, dof: str) -> np.ndarray:
    """(N,) estimate − truth of ``dof``."""
    return r.series("est", dof) - r.series("truth", dof)


def compare_scenario(scn: Scenario, estimators: Sequence[str], *, engine: str = "mujoco",
                     progress: Callable[[str, int, int], None] | None = None,
                     params: dict[str, dict] | None = None,
                     kinds: dict[str, str] | None = None) -> ScenarioComparison:
    """Run every estimator of ``estimators`` on one truth of ``scn`` and compare them (module doc).

    ``params``: {row name: estimator params}; ``kinds``: {row name: estimator kind} for rows that are one kind
    with different params (e.g. ``{"report-kf+order10": "report-kf"}``); a row's kind is its name otherwise."""
    params = params or {}
    kinds = kinds or {}
    t0 = time.perf_counter()
    td = simulate_truth(scn, engine=engine, progress=progress)
    truth_s = time.perf_counter() - t0
    results: dict[str, Result] = {}
    for name in estimators:
        p = params.get(name, dict(scn.estimator.params) if name == scn.estimator.kind else {})
        results[name] = run_scenario(scn, engine=engine, truth=td, estimator=kinds.get(name, name), estimator_params=p)
    start = max(r.scores.scoring_window["skip_s"] for r in results.values())
    any_r = next(iter(results.values()))
    t = any_r.t
    valid = t >= start - 1e-9
    dofs = [d for d in scn.vessel.dofs if any_r.series("truth", d) is not None]
    truth_rms = {d: float(np.std(any_r.series("truth", d)[valid])) for d in dofs}
    tau = any_r.store[CURVE_TAU]
    hs = [float(h) for h in scn.predictor.horizons_s]
    pred_err = {name: {h: {d: _target_errors(r, d, h, start) for d in dofs} for h in hs} for name, r in results.items()}
    rows = {}
    for name, r in results.items():
        est = {}
        for d in dofs:
            e = _estimation_errors(r, d)[valid]
            est[d] = float(np.sqrt(np.nanmean(e ** 2))) if np.isfinite(e).any() else math.nan
        pred = {h: {d: (float(np.sqrt(np.nanmean(e ** 2))) / truth_rms[d] if np.isfinite(e).any() else math.nan)
                    for d, e in per.items()} for h, per in pred_err[name].items()}
        hz = {d: (horizon_at(tau, r.series("curve_empirical", d), scn.predictor.threshold)
                  if r.series("curve_empirical", d) is not None else math.nan) for d in dofs}
        # the band against the truth (R = 0): σ is the estimator's σ of the motion
        cover = coverages(pred_err[name], {h: {d: r.series("pred_sigma", d, h) for d in dofs} for h in hs})
        nees = r.scores.nees
        rows[name] = EstimatorRow(name=name, estimation=est, prediction=pred, horizon_s=hz,
                                  nees=None if nees is None else {"mean": nees.mean, "dof": nees.dof,
                                                                  "band": list(nees.band), "in_band": nees.in_band},
                                  cost_us_per_sample=float(r.scores.estimator["cost_us_per_sample"]),
                                  knows=tuple(r.scores.estimator["knows"]), coverage=cover)
    est_err = {name: {d: _estimation_errors(r, d)[valid] for d in dofs} for name, r in results.items()}
    paired = paired_differences(pred_err, normaliser=truth_rms, est_errors=est_err)
    return ScenarioComparison(scenario=scn, rows=rows, paired=paired, results=results,
                              window={"start_s": float(start), "n_samples": int(valid.sum())}, truth_s=truth_s)


def coverages(errors: Mapping[float, Mapping[str, np.ndarray]],
              sigmas: Mapping[float, Mapping[str, np.ndarray | None]], *,
              noise_var: Mapping[str, float] | None = None) -> dict[float, dict[str, CoverageScore]]:
    """{h s: {dof: :class:`CoverageScore`}} of one estimator's 95 % band: ``errors`` {h: {dof: (N,) SI}} its
    forecast errors (NaN where not scored), ``sigmas`` {h: {dof: (N,) SI or None}} the forecasts' σ on the same
    samples, ``noise_var`` {dof: SI²} the variance of a noisy target (none against the truth).  A (h, dof)
    without a σ at every scored forecast, or with fewer than ``MIN_SAMPLES`` of them, is left out."""
    noise_var = noise_var or {}
    out: dict[float, dict[str, CoverageScore]] = {}
    for h, per in errors.items():
        for d, e in per.items():
            sg = sigmas.get(h, {}).get(d)
            if sg is None:
                continue
            try:
                c = band_coverage(e, sg, noise_var=float(noise_var.get(d, 0.0)))
            except StatisticsError:
                continue
            if c is not None:
                out.setdefault(h, {})[d] = c
    return out


def paired_differences(pred_errors: Mapping[str, Mapping[float, Mapping[str, np.ndarray]]], *,
                       normaliser: Mapping[str, float],
                       est_errors: Mapping[str, Mapping[str, np.ndarray]] | None = None) -> dict[str, dict[str, dict]]:
    """Every ordered pair (A, B) of estimators: ``[A][B]["prediction"][h][dof]`` the
    :class:`~shipcast.testbench.scoring.statistics.PairedDifference` of A's normalised prediction error minus
    B's, and ``[A][B]["estimation"][dof]`` of their plain RMS estimation errors.

    ``pred_errors`` {name: {h s: {dof: (N,) SI}}}: each estimator's errors on one common sample index (NaN
    where not scored), ``normaliser`` {dof: SI} the target's RMS, ``est_errors`` {name: {dof: (M,) SI}} the
    estimation errors, likewise aligned.  A pair with fewer than ``MIN_SAMPLES`` finite samples in common is
    left out."""
    est_errors = est_errors or {}
    paired: dict[str, dict[str, dict]] = {}
    names = list(pred_errors)
    for A in names:
        paired[A] = {}
        for B in names:
            if A == B:
                continue
            pe: dict[float, dict] = {}
            for h, per in pred_errors[A].items():
                pe[h] = {}
                for d, ea in per.items():
                    eb = pred_errors[B][h][d]
                    both = np.isfinite(ea) & np.isfinite(eb)
                    if both.sum() >= MIN_SAMPLES:
                        pe[h][d] = paired_difference(ea[both], eb[both], normaliser=normaliser[d])
            ee = {}
            for d, ea in est_errors.get(A, {}).items():
                eb = est_errors.get(B, {}).get(d)
                if eb is None:
                    continue
                both = np.isfinite(ea) & np.isfinite(eb)
                if both.sum() >= MIN_SAMPLES:
                    ee[d] = paired_difference(ea[both], eb[both])
            paired[A][B] = {"prediction": pe, "estimation": ee}
    return paired


def _prediction_entry(row: EstimatorRow, h: float, d: str, v: float) -> dict:
    """One (horizon, DOF) of a row in the JSON: its normalised error and, where scored, the band's coverage."""
    c = row.coverage.get(h, {}).get(d)
    return {"normalised_error": v} if c is None else {"normalised_error": v, "coverage95": c.to_dict()}


def comparison_to_dict(comps: Sequence[Any], *, key: str = "scenarios") -> dict:
    """The ``--json`` object: ``{"scenarios": {NAME: {"estimators": …, "paired": …}}}`` (README); ``key``
    ``"logs"`` for comparisons on logs (:class:`~shipcast.testbench.replay.log_compare.LogComparison`)."""
    out: dict[str, Any] = {key: {}}
    for c in comps:
        ests = {}
        for name, row in c.rows.items():
            ests[name] = {"estimation": {d: {"rms_error": v} for d, v in row.estimation.items()},
                          "prediction": {horizon_label(h): {d: _prediction_entry(row, h, d, v) for d, v in e.items()}
                                         for h, e in row.prediction.items()},
                          "horizon_s": dict(row.horizon_s), "cost_us_per_sample": row.cost_us_per_sample,
                          "knows": list(row.knows)}
            if row.nees is not None:
                ests[name]["nees"] = row.nees
        paired = {A: {B: {"prediction": {horizon_label(h): {d: {"diff": p.diff, "se": p.se} for d, p in e.items()}
                                         for h, e in v["prediction"].items()},
                          "estimation": {d: {"diff": p.diff, "se": p.se} for d, p in v["estimation"].items()}}
                      for B, v in bs.items()} for A, bs in c.paired.items()}
        entry = {"estimators": ests, "paired": paired, "window": dict(c.window)}
        if key == "scenarios":
            entry |= {"truth_simulations": 1, "truth_s": c.truth_s}
        out[key][c.name] = entry
    return out
