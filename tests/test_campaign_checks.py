"""Numbers checked at the edge of a sweep, before any work: its size (refused above --max-cases before a
single case is built), near-duplicate axis values, seeds outside [0, 2**63), the worker count; and
``run --seed`` out of range refused before the simulation."""

from __future__ import annotations

import time

import pytest

from shipcast.cli import main as cli_main
from shipcast.testbench.campaign import sweep as sw
from shipcast.testbench.campaign.sweep import SweepError, sweep_from_dict


def _data(**axes):
    return {"base": "dd963_sry_ss5_model", "axes": axes, "overrides": {"truth.duration": "200s"}}


def test_a_ten_million_case_sweep_is_refused_before_building_cases(monkeypatch):
    calls = []
    real = sw.scenario_from_dict
    monkeypatch.setattr(sw, "scenario_from_dict", lambda *a, **k: calls.append(1) or real(*a, **k))
    data = _data(speed={"from": "1kn", "to": "100kn", "step": "0.1kn"},
                 heading={"from": "0deg", "to": "359deg", "step": "1deg"}, seed={"from": 1, "to": 100})
    t0 = time.perf_counter()
    with pytest.raises(SweepError, match=r"axes: the sweep expands to 35676000 cases \(991 speed x 360 heading x "
                                         r"1 sea x 100 seed x 1 estimator\), more than --max-cases 100000"):
        sweep_from_dict(data, source="big.toml")
    assert time.perf_counter() - t0 < 10  # building the cases would take hours
    assert len(calls) == 2  # the base, and the base with the overrides: no case


def test_the_command_line_default_is_the_library_s():
    from shipcast.cli.runs import sweep as cli_sweep

    assert cli_sweep.MAX_CASES == sw.MAX_CASES == 100_000


def test_a_range_too_long_is_refused_before_its_list_is_built():
    with pytest.raises(SweepError, match=r"axes.speed: the range .* has \d{9,10} values, more than the 100000"):
        sweep_from_dict(_data(speed={"from": "1m/s", "to": "2m/s", "step": "1e-9m/s"}), source="s.toml")
    with pytest.raises(SweepError, match=r"axes.seed: the range .* has 1000000000 seeds"):
        sweep_from_dict(_data(seed={"from": 1, "to": 10**9}), source="s.toml")


def test_max_cases_at_the_command_line(tmp_path, capsys):
    p = tmp_path / "four.toml"
    p.write_text('base = "dd963_sry_ss5_model"\n[axes]\nseed = [1, 2, 3, 4]\n')
    assert cli_main(["sweep", str(p), "--out", str(tmp_path / "o"), "--max-cases", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "expands to 4 cases" in err and "more than --max-cases 3" in err
    assert not (tmp_path / "o").exists()  # refused before the folder was touched


@pytest.mark.parametrize("axes, match", [
    ({"speed": ["5.1444444m/s", "10kn"]}, r"axes.speed: '5.1444444m/s' \(item 0\) and '10kn' \(item 1\) are the same"),
    ({"heading": ["-350deg", "10deg"]}, r"axes.heading: '-350deg' \(item 0\) and '10deg' \(item 1\) are the same "
                                        r".*modulo 360 deg"),
    ({"heading": ["180deg", "-180deg", "90deg"]}, r"'180deg' \(item 0\) and '-180deg' \(item 1\)"),
    ({"sea": [{"hs": "2m", "tp": "10s"}, {"hs": "200cm", "wm": "0.6283185307rad/s"}]},
     r"axes.sea: sea states 0 and 1 are the same"),
])
def test_near_duplicate_axis_values_are_refused(axes, match):
    with pytest.raises(SweepError, match=match):
        sweep_from_dict(_data(**axes), source="s.toml")


def test_distinct_close_values_are_kept():
    # 0.01 kn apart (5e-3 m/s) is a real grid, far above the 1e-6 of a unit conversion's rounding; 5° and 355°
    # are 10° apart across the wrap (not head seas themselves: sway-roll-yaw is not excited there)
    s = sweep_from_dict(_data(speed=["10kn", "10.01kn"], heading=["5deg", "355deg"]), source="s.toml")
    assert len(s.cases) == 4


@pytest.mark.parametrize("seed, match", [
    ([2**64], r"axes.seed\[0\]: expected an integer in \[0, 2\*\*63 - 1\], got 18446744073709551616"),
    ([-1], r"axes.seed\[0\]: expected an integer in \[0, 2\*\*63 - 1\]"),
    ({"from": 2**63 - 2, "to": 2**63}, r"axes.seed.to: a seed is an integer in \[0, 2\*\*63 - 1\]"),
])
def test_seeds_out_of_range_are_refused(seed, match):
    with pytest.raises(SweepError, match=match):
        sweep_from_dict(_data(seed=seed), source="s.toml")


def test_run_seed_out_of_range_is_refused_before_the_simulation(capsys):
    t0 = time.perf_counter()
    rc = cli_main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--seed", "18446744073709551616"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err
    assert "--seed: '18446744073709551616' must be an integer ≥ 0 and < 2**63" in err
    assert time.perf_counter() - t0 < 30  # the 3600-s simulation was not run


def test_workers_beyond_the_cases_and_cores_are_reduced_with_a_note(tmp_path, capsys):
    p = tmp_path / "one.toml"
    p.write_text('base = "dd963_sry_ss5_model"\n[axes]\nestimator = ["zero"]\n[overrides]\n"truth.duration" = "200s"\n')
    rc = cli_main(["sweep", str(p), "--out", str(tmp_path / "o"), "--engine", "linear", "--workers", "1000000",
                   "--json", "--no-figures"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "note: --workers 1000000 reduced to 1 (CPUs available" in err and "cases to run 1)" in err
    assert cli_main(["sweep", str(p), "--out", str(tmp_path / "o2"), "--workers", "0"]) == 2
    assert "--workers must be an integer ≥ 1, got 0" in capsys.readouterr().err
