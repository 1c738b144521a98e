"""The truth's plausibility check (shipcast.vessel.motion_check) on synthetic records with known answers, and
on a run of the supply vessel without station keeping (a free hull drifts off)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.vessel.motion_check import ROLL_LIMIT_RAD, check_motions

T = np.arange(0.0, 600.0, 0.1)


def test_plausible_motions_give_no_flag():
    roll = math.radians(25.0) * np.sin(0.6 * T)
    heave = 1.0 * np.sin(0.8 * T)  # RMS 0.71 m in Hs 3 m
    pos = np.column_stack([5.0 * np.sin(0.01 * T), np.zeros_like(T)])
    assert check_motions(t=T, roll=roll, heave=heave, horizontal=pos, hs_m=3.0, length_m=82.8) == ()


def test_each_implausible_motion_is_flagged_with_its_time_and_value():
    roll = math.radians(35.0) * np.sin(0.6 * T) * (T > 300)
    heave = 5.0 * np.sin(0.8 * T)  # RMS 3.54 m > Hs 3 m
    pos = np.column_stack([10.0 + 0.2 * T, 3.0 + 0.0 * T])  # 119.8 m from the start at t = 599.9 s
    flags = {f.what: f for f in check_motions(t=T, roll=roll, heave=heave, horizontal=pos, hs_m=3.0, length_m=82.8)}
    assert set(flags) == {"roll", "heave", "drift"}
    assert flags["roll"].value == pytest.approx(math.radians(35.0), rel=1e-4) and flags["roll"].at_s > 300
    assert flags["roll"].limit == ROLL_LIMIT_RAD and "roll reached 35.0 deg" in flags["roll"].message
    assert flags["heave"].value == pytest.approx(5.0 / math.sqrt(2), rel=1e-3)
    assert flags["drift"].value == pytest.approx(0.2 * T[-1], rel=1e-9) and flags["drift"].at_s == T[-1]
    assert "farther than its length 83 m" in flags["drift"].message
    # a check without its limit (no Hs, no length) is skipped
    assert {f.what for f in check_motions(t=T, roll=roll, heave=heave, horizontal=pos)} == {"roll"}


def test_mis_shaped_input_is_refused_naming_it():
    with pytest.raises(ValueError, match="roll has 3 samples, t has 6000"):
        check_motions(t=T, roll=np.zeros(3))
    with pytest.raises(ValueError, match=r"horizontal must have shape \(n, >= 2\)"):
        check_motions(t=T, horizontal=np.zeros(T.size), length_m=10.0)


def test_free_supply_vessel_drift_is_flagged_in_the_run(capsys):
    """Station keeping off: the zero-speed Cummins truth has no restoring in sway and yaw and drifts off (the issue:
    sway 0 → 59 m within 200 s at Hs 3 m); the run's meta and its printed summary say so."""
    import tomllib

    from shipcast.cli.runs.run import _table
    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import scenario_from_dict, scenarios_dir

    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    d["vessel"] = {"file": str(Path(__file__).parent / "data" / "supply.mat"), "group": "heave-pitch"}
    d["truth"].update(duration="900s", station_keeping=False)
    d["truth"]["sea"].update(hs="3m", wm="0.6rad/s", heading="60deg", spreading=0)
    d["scoring"]["skip"] = "100s"
    r = run_scenario(scenario_from_dict(d, source="free.toml"))
    flags = {f["what"]: f for f in r.meta["motion_check"]}
    assert "drift" in flags and flags["drift"]["value"] > 82.8, r.meta["motion_check"]
    assert "IMPLAUSIBLE TRUTH: the hull drifted" in _table(r)
