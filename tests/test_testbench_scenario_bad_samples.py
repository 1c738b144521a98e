"""``[sensors] bad_samples``: what a scenario's bad measurement (non-finite or implausible) becomes, as the
``--bad-samples`` option of ``replay`` and ``stream``: read and checked with the file and key in one line, left
out of the config hash at its default, and handed to the run's driver (a refused sample stops the run)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.run.samples import BadSampleError
from shipcast.testbench.scenario.schema import (ScenarioError, SensorSpec, default_scenario_path, load_scenario,
                                                scenario_from_dict)


def _with_sensors(**kw):
    d = tomllib.loads(default_scenario_path().read_text())
    d.pop("gates")
    d["sensors"].update(kw)
    return d


def test_bad_samples_is_read_and_a_bad_value_is_one_line_naming_the_key():
    assert scenario_from_dict(_with_sensors()).sensors.bad_samples == "dropout"
    assert scenario_from_dict(_with_sensors(bad_samples="refuse")).sensors.bad_samples == "refuse"
    with pytest.raises(ScenarioError, match=r"\[sensors\] bad_samples.*'skip'.*dropout, refuse") as exc:
        scenario_from_dict(_with_sensors(bad_samples="skip"), source="bad.toml")
    assert "bad.toml" in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(ScenarioError, match=r"sensors\.bad_samples: unknown value 'Refuse'"):
        SensorSpec(channels=("roll",), period_s=0.1, noise={"roll": 1e-4}, bad_samples="Refuse")


def test_the_default_leaves_the_config_hash_as_before_the_key_existed():
    base = scenario_from_dict(_with_sensors())
    same = scenario_from_dict(_with_sensors(bad_samples="dropout"))
    other = scenario_from_dict(_with_sensors(bad_samples="refuse"))
    assert "bad_samples" not in base.to_dict()["sensors"]
    assert same.config_hash() == base.config_hash() != other.config_hash()
    assert other.to_dict()["sensors"]["bad_samples"] == "refuse"


def test_the_run_takes_a_bad_sample_as_the_scenario_says():
    scn = load_scenario("dd963_sry_ss5_model")
    scn = replace(scn, truth=replace(scn.truth, duration_s=200.0), scoring=replace(scn.scoring, skip_s=50.0))
    td = run_scenario(scn, engine="linear").truth_data
    ch = scn.sensors.channels[0]
    k = 1200  # t = 120 s at the 0.1-s sensor period, inside the scored window
    meas = dict(td.meas)
    meas[ch] = meas[ch].copy()
    meas[ch][k] = math.inf
    bad = replace(td, meas=meas)
    res = run_scenario(scn, engine="linear", truth=bad)  # the default: a dropout, the run scores on
    assert all(math.isfinite(v.rms_error) for v in res.scores.estimation.values())
    refuse = replace(scn, sensors=replace(scn.sensors, bad_samples="refuse"))
    with pytest.raises(BadSampleError, match=rf"channel '{ch}' at t = {td.t[k]:.6g} s is inf"):
        run_scenario(refuse, engine="linear", truth=bad)
    assert np.isfinite(td.meas[ch][k])  # the caller's record was not touched
