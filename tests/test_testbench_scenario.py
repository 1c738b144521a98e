"""Scenario files: every shipped TOML parses, and a bad file's message names the file, key and problem."""

import math
import tomllib
from pathlib import Path

import pytest

from shipcast.testbench.scenario.schema import (Scenario, ScenarioError, default_scenario_path, load_scenario,
                                     scenario_from_dict, scenarios_dir)
from shipcast.units import FT

SHIPPED = sorted(scenarios_dir().glob("*.toml"))


def _base() -> dict:
    d = tomllib.loads(default_scenario_path().read_text())
    d.pop("gates")  # the default scenario's [gates] table has its own tests (test_cli_gate, test_testbench_gates)
    return d


def _write(tmp_path, data: dict, name="bad.toml") -> Path:
    """Write a dict as TOML (tiny writer: tables, arrays of strings/numbers, inline dicts)."""
    def val(v):
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        return repr(v)

    lines = []

    def table(prefix, d):
        scalars = {k: v for k, v in d.items() if not (isinstance(v, dict) and k not in ("noise", "calibration"))}
        subs = {k: v for k, v in d.items() if k not in scalars}
        if prefix:
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {val(v)}")
        for k, v in subs.items():
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_parse(path):
    s = load_scenario(path)
    assert isinstance(s, Scenario) and s.name == path.stem
    assert s.truth.duration_s > s.scoring.skip_s
    assert s.decimation >= 1


def test_default_scenario_is_the_report_sway_roll_yaw_case():
    s = load_scenario(default_scenario_path())
    # report chapter 4: U = 15.5 ft/s, 45 deg, H = 10 ft, wm = 0.72 rad/s, V = diag(0.1 ft², 2e-4, 2e-4)
    assert s.vessel.group == "sway-roll-yaw"
    assert s.truth.speed_m_s == pytest.approx(15.5 * FT, rel=1e-12)
    assert s.truth.sea.heading_rad == pytest.approx(math.radians(45), rel=1e-12)
    assert s.truth.sea.hs_m == pytest.approx(10 * FT, rel=1e-12)
    assert s.sensors.noise["sway"] == pytest.approx(0.1 * FT**2, rel=1e-12)
    assert s.filter.design.wm_rad_s == s.truth.sea.wm_rad_s  # design point defaults to the truth's


def test_load_by_name_and_missing_file():
    assert load_scenario(default_scenario_path().stem).name == default_scenario_path().stem
    with pytest.raises(FileNotFoundError, match="scenario file not found: nope.toml"):
        load_scenario("nope.toml")


def test_config_hash_is_stable_and_sensitive(tmp_path):
    a = load_scenario(default_scenario_path())
    assert a.config_hash() == load_scenario(default_scenario_path()).config_hash()
    d = _base()
    d["truth"]["seed"] = 7
    assert scenario_from_dict(d).config_hash() != a.config_hash()


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["truth"].update(colour="red"), r"bad\.toml: \[truth\] colour: unknown key"),
    (lambda d: d["truth"]["sea"].update(hs_typo="10ft"), r"\[truth\.sea\] hs_typo: unknown key"),
    (lambda d: d["truth"]["sea"].pop("hs"), r"\[truth\.sea\] hs: missing required field"),
    (lambda d: d.pop("sensors"), r"bad\.toml: sensors: missing required field"),
    (lambda d: d["truth"].update(speed="15.5ft"), r"\[truth\] speed: wrong unit or value: .*'15\.5ft' is not a speed"),
    (lambda d: d["truth"]["sea"].update(wm="0.72m"), r"\[truth\.sea\] wm: wrong unit"),
    (lambda d: d["sensors"]["noise"].update(roll="0.1ft^2"), r"\[sensors\.noise\] roll: wrong unit: .*needs 1"),
    (lambda d: d["truth"]["sea"].update(hs="-3m"), r"\[truth\.sea\] hs: out of range: '-3m'"),
    (lambda d: d["truth"].update(dt="0.5s"), r"\[truth\] dt: out of range"),
    (lambda d: d["truth"].update(fidelity="exact"), r"\[truth\] fidelity: unknown value 'exact'"),
    (lambda d: d["sensors"].update(period="0.015s"), r"\[sensors\] period: .* not a whole multiple"),
    (lambda d: d["sensors"].update(channels=["sway", "roll", "yaw", "heave"]), r"\[sensors\] channels: 'heave' is not a channel"),
    (lambda d: d["sensors"]["calibration"].update(pitch=0.9) if "calibration" in d["sensors"]
     else d["sensors"].update(calibration={"pitch": 0.9}), r"\[sensors\.calibration\] pitch: unknown key"),
    (lambda d: d["scoring"].update(skip="3590s"), r"\[scoring\] skip: .* leaves nothing to score"),
    (lambda d: d["truth"]["sea"].update(spreading=4), r"\[truth\] .*model-consistent.*spreading"),
    (lambda d: d["predictor"].update(horizons=["2s", "-1s"]), r"\[predictor\] horizons: out of range"),
])
def test_bad_scenario_message_names_file_key_and_problem(tmp_path, edit, match):
    d = _base()
    edit(d)
    path = _write(tmp_path, d)
    with pytest.raises(ScenarioError, match=match) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: ")  # every message begins with the file it is about


@pytest.mark.parametrize("edit, key, problem", [
    (lambda d: d["truth"]["sea"].update(colour="red"), "[truth.sea] colour", "unknown key"),
    (lambda d: d["truth"].pop("duration"), "[truth] duration", "missing required field"),
    (lambda d: d["truth"].update(duration="3600m"), "[truth] duration", "wrong unit or value"),
    (lambda d: d["truth"]["sea"].update(wm="50rad/s"), "[truth.sea] wm", "out of range"),
])
def test_the_four_kinds_of_mistake_read_file_key_problem(tmp_path, edit, key, problem):
    """The issue's four examples (unknown key, missing field, wrong unit, out-of-range): 'FILE: [table] key: problem'."""
    d = _base()
    edit(d)
    path = _write(tmp_path, d)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: {key}: {problem}"), str(info.value)


def test_invalid_toml_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("name = \n")
    with pytest.raises(ScenarioError, match=r"broken\.toml: not valid TOML"):
        load_scenario(p)


def test_scenario_is_frozen():
    s = load_scenario(default_scenario_path())
    with pytest.raises(AttributeError):
        s.truth.seed = 3  # type: ignore[misc]


def test_omega_max_band_limit_and_following_sea_warning(caplog):
    """``[truth.sea] omega_max`` reaches the truth's SeaConfig; a following-sea report-physics truth whose
    band reaches g/(U|cos φ|) (ωe = 0) is warned about; an unset key leaves the config hash unchanged."""
    import logging

    from shipcast.testbench.scenario.truth_adapter import truth_config
    from shipcast.vessel import get_vessel
    from shipcast.vessel.dd963 import riding_frequency

    def checked(scn):  # the vessel checks the truth config it is given (and warns)
        cfg = truth_config(scn)
        get_vessel("dd963").check(cfg, None)
        return cfg

    d = _base()
    h0 = scenario_from_dict(d).config_hash()
    d["truth"]["fidelity"] = "report-physics"
    d["truth"]["sea"]["heading"] = "135deg"
    s = scenario_from_dict(d)
    w_ride = riding_frequency(s.truth.speed_m_s, s.truth.sea.heading_rad)
    assert w_ride == pytest.approx(32.2 * FT / (15.5 * FT * math.cos(math.radians(45))), rel=1e-12)  # g of the DD-963 data: 2.94 rad/s
    with caplog.at_level(logging.WARNING, logger="shipcast.vessel.dd963"):
        assert checked(s).sea.omega_max is None
    assert "omega_max below 2.94 rad/s" in caplog.text
    caplog.clear()
    d["truth"]["sea"]["omega_max"] = "2.5rad/s"
    s = scenario_from_dict(d)
    with caplog.at_level(logging.WARNING, logger="shipcast.vessel.dd963"):
        assert checked(s).sea.omega_max == 2.5
    assert caplog.text == ""
    d = _base()
    d["truth"]["sea"]["omega_max"] = "0.5rad/s"
    with pytest.raises(ScenarioError, match=r"\[truth.sea\] omega_max: out of range: '0.5rad/s'"):
        scenario_from_dict(d, source="x.toml")
    assert scenario_from_dict(_base()).config_hash() == h0
