"""Batched truths (K hulls per MuJoCo model) for the sweep: equal to the one-hull truth of each scenario."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from shipcast.io.results_table import CaseWriter, read_results
from shipcast.testbench.run.runner import simulate_truth
from shipcast.testbench.scenario.schema import ScenarioError, load_scenario
from shipcast.testbench.campaign.sweep import sweep_from_dict
from shipcast.testbench.campaign.sweep_runner import batches, run_cases
from shipcast.testbench.campaign.truth_batch import batch_truth

SWEEP = {"base": "dd963_5dof_deck_model", "axes": {"heading": ["30deg", "120deg"], "seed": [1, 2]},
         "overrides": {"truth.duration": "150s"}}


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def test_batched_truth_equals_each_scenarios_own_truth():
    cases = sweep_from_dict(SWEEP).cases[:3]
    tds = batch_truth([c.scenario for c in cases])
    for c, td in zip(cases, tds):
        ref = simulate_truth(c.scenario, rng=np.random.default_rng(c.scenario.truth.seed))
        assert np.array_equal(td.t, ref.t)
        assert set(td.truth) == set(ref.truth) and set(td.meas) == set(ref.meas)
        # the K-hull truth equals the one-hull truth to round-off (tests/test_truth_multihull.py: ≤ 2e-14)
        for k in ref.truth:
            assert _rel(td.truth[k], ref.truth[k]) <= 1e-12, k
        for k in ref.meas:
            assert _rel(td.meas[k], ref.meas[k]) <= 1e-12, k
        assert _rel(td.qpos, ref.qpos) <= 1e-12
        assert td.info["physics_steps"] == ref.info["physics_steps"]


@pytest.mark.slow
def test_sweep_with_hulls_scores_like_one_hull_per_case(tmp_path):
    sweep = sweep_from_dict(SWEEP)
    cases = sweep.cases
    assert [len(g) for g in batches(cases, 3)] == [3, 1]
    one = run_cases(cases, sink=CaseWriter(tmp_path / "one", sweep_name="t"), workers=1)
    many = run_cases(cases, sink=CaseWriter(tmp_path / "many", sweep_name="t"), workers=1, hulls=3)
    assert (one.completed, many.completed) == (4, 4)
    a, b = read_results(tmp_path / "one").to_pydict(), read_results(tmp_path / "many").to_pydict()
    assert a["config_hash"] == b["config_hash"] and a["output"] == b["output"]
    # scores are smooth functions of truths equal to ~1e-14, so they agree to far better than 1e-9
    for col in ("truth_rms", "est_rms_error", "pred_rms_error", "truth_vel_rms"):
        np.testing.assert_allclose(b[col], a[col], rtol=1e-9, err_msg=col)
    # the landing flags are thresholds: a truth 1e-14 away could flip one sample (1/500 of the window)
    np.testing.assert_allclose(b["landing_called_safe"], a["landing_called_safe"], rtol=0, atol=2.5e-3)


def test_batch_of_different_durations_is_refused():
    s = load_scenario("dd963_5dof_deck_model")
    s2 = replace(s, truth=replace(s.truth, duration_s=200.0))
    with pytest.raises(ScenarioError, match="need the same fidelity, dt and duration"):
        batch_truth([s, s2])
