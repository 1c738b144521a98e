"""The round trip of issue 13: ``run --export-log`` → ``replay --truth-columns`` reproduces the run's scores.

* The header rebuilds the scenario exactly (same ``to_dict``, same config hash), with a deck point too.
* ``replay X.csv --estimator report-kf --truth-columns`` of an exported 600-s model-consistent run (linear
  engine) gives the run's estimation, prediction, horizon and NIS scores within 1e-9 (relative).  The bar
  is the issue's; the log holds every value with 17 significant digits, which round-trips a float64
  exactly, and the replay is scored by the runner's own code, so the agreement is in fact exact.
* A header replay cannot use (unknown vessel, no design point, no header) is one line naming the file and
  the header key, exit status 2, nothing written.  ``--rerun`` writes a recording on both replay paths.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.io.logs import read_log, read_log_header
from shipcast.testbench.replay.log_export import LogHeaderError, export_header, scenario_from_header
from shipcast.testbench.scenario.schema import default_scenario_path, load_scenario, scenarios_dir

RTOL = 1e-9  # the bar for the round trip (the agreement is exact: see the module doc)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A 600-s model-consistent DD-963 sway-roll-yaw run (linear engine) and its exported log."""
    d = tmp_path_factory.mktemp("roundtrip")
    log = d / "x.csv"
    rc = main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "600s", "--export-log", str(log),
               "--out", str(d / "run"), "--no-figures"])
    assert rc == 0
    return d, log, json.loads((d / "run" / "summary.json").read_text())


@pytest.mark.parametrize("name", ["dd963_sry_ss5_model", "dd963_hp_ss5_model", "dd963_sry_wm_mismatch"])
def test_the_header_rebuilds_the_scenario(name):
    # wm_mismatch: a design point other than the truth's sea; hp_ss5: a deck point
    scn = load_scenario(scenarios_dir() / f"{name}.toml")
    back = scenario_from_header(json.loads(json.dumps(export_header(scn, engine="linear", truth_columns={}))),
                                path="x.csv")
    want = scn.to_dict()
    want.pop("report_figures"), want.pop("description"), want.pop("gates", None)  # not needed to rerun it
    got = back.to_dict()
    got.pop("report_figures"), got.pop("description"), got.pop("gates", None)
    assert got == want
    assert back.filter.design == scn.filter.design and back.predictor.deck_point == scn.predictor.deck_point


def test_the_log_holds_the_stream_and_truth_in_si(exported):
    d, log, _ = exported
    h = read_log_header(log)
    scn = load_scenario(default_scenario_path())
    assert h["design_point"]["hs_m"] == scn.filter.design.hs_m and h["vessel"] == {"name": "dd963",
                                                                                   "group": "sway-roll-yaw"}
    ml = read_log(log, columns=h["columns"], truth_columns=h["truth_columns"])
    ts = np.load(d / "run" / "timeseries.npz")
    # 17 significant digits: the float64 bits come back
    np.testing.assert_array_equal(ml.t, ts["t"])
    for c in ("sway", "roll", "yaw"):
        np.testing.assert_array_equal(ml.channels[c], ts[f"meas.{c}"])
        np.testing.assert_array_equal(ml.truth[c], ts[f"truth.{c}"])


def _close(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b or math.isclose(a, b, rel_tol=RTOL, abs_tol=0.0)
    return a == b


def test_replay_of_an_exported_run_reproduces_its_scores(exported, tmp_path, capsys):
    d, log, run = exported
    rrd = tmp_path / "replay.rrd"
    rc = main(["replay", str(log), "--estimator", "report-kf", "--truth-columns", "--out", str(tmp_path / "rep"),
               "--no-figures", "--rerun", str(rrd)])
    assert rc == 0
    rep = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert rep["command"] == "replay"
    for key in ("estimation", "prediction", "horizon_s", "scoring_window"):
        assert _close(run["scores"][key], rep["scores"][key]), key
    assert _close(run["scores"]["consistency"]["nis"], rep["scores"]["consistency"]["nis"])
    # the log has no filter states: NEES is over the motions, where the linear run's is over the full state
    assert rep["scores"]["consistency"]["nees"]["over"].startswith("motions")
    assert rrd.stat().st_size > 10_000 and rrd.read_bytes()[:4] == b"RRF2"
    # an explicit mapping is the same as the header's
    rc = main(["replay", str(log), "--estimator", "report-kf", "--truth-columns",
               "sway=truth.sway,roll=truth.roll,yaw=truth.yaw", "--out", str(tmp_path / "rep2"), "--no-figures"])
    assert rc == 0
    rep2 = json.loads((tmp_path / "rep2" / "summary.json").read_text())
    assert _close(run["scores"]["prediction"], rep2["scores"]["prediction"])


def test_the_round_trip_of_a_mujoco_report_physics_run_is_exact_nees_included(tmp_path):
    # the MuJoCo truth has no filter states, so the run's NEES is over the motions too: every score agrees
    log = tmp_path / "phys.csv"
    assert main(["run", "dd963_sry_ss5_physics", "--duration", "300s", "--export-log", str(log),
                 "--out", str(tmp_path / "run"), "--no-figures"]) == 0
    assert main(["replay", str(log), "--estimator", "report-kf", "--truth-columns", "--out", str(tmp_path / "rep"),
                 "--no-figures"]) == 0
    run = json.loads((tmp_path / "run" / "summary.json").read_text())["scores"]
    rep = json.loads((tmp_path / "rep" / "summary.json").read_text())["scores"]
    for key in ("estimation", "prediction", "horizon_s", "consistency", "scoring_window"):
        assert _close(run[key], rep[key]), key


def test_replay_without_truth_columns_scores_the_logs_future_and_records(exported, tmp_path):
    _, log, _ = exported
    rrd = tmp_path / "own.rrd"
    rc = main(["replay", str(log), "--estimator", "persistence", "--out", str(tmp_path / "own"), "--no-figures",
               "--rerun", str(rrd)])
    assert rc == 0
    s = json.loads((tmp_path / "own" / "summary.json").read_text())
    assert s["scores"]["target"] == "the log's own future"
    rrc = pytest.importorskip("rerun.chunk")
    rows: dict[str, int] = {}
    for ch in rrc.RrdReader(rrd).stream():
        if not ch.is_static:
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    n = 6000  # 600 s at 0.1 s
    assert rows["/meas/roll"] == n and rows["/est/roll"] == n
    assert rows["/pred/roll/5s"] == n - 50  # predictions exist from t = 5 s on, at the time they predict


def _edit_header(src: Path, dst: Path, edit) -> Path:
    lines = src.read_text().splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("# header:"))
    h = json.loads(lines[i][len("# header:"):])
    edit(h)
    lines[i] = "# header: " + json.dumps(h) + "\n"
    dst.write_text("".join(lines))
    return dst


@pytest.mark.parametrize("edit, key", [
    (lambda h: h["vessel"].__setitem__("name", "nosuchship"), "vessel.name"),
    (lambda h: h.pop("design_point"), "design_point"),
    (lambda h: h["design_point"].pop("wm_rad_s"), "design_point.wm_rad_s"),
    (lambda h: h["sensors"].__setitem__("period_s", "0.1s"), "sensors.period_s"),
])
def test_a_header_replay_cannot_use_is_one_line_naming_file_and_key(exported, tmp_path, capsys, edit, key):
    _, log, _ = exported
    bad = _edit_header(log, tmp_path / "bad.csv", edit)
    out = tmp_path / "out"
    rc = main(["replay", str(bad), "--estimator", "report-kf", "--truth-columns", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and not out.exists()
    assert len(err.splitlines()) == 1 and str(bad) in err and f"header key {key!r}" in err
    with pytest.raises(LogHeaderError, match=re.escape(f"header key {key!r}")):
        scenario_from_header(read_log_header(bad), path=bad)


def test_report_kf_on_a_log_without_a_header_names_the_missing_key(tmp_path, capsys):
    p = tmp_path / "plain.csv"
    p.write_text("time,roll\n0,0.01\n0.1,0.02\n0.2,0.015\n")
    rc = main(["replay", str(p), "--columns", "t=time,roll=roll", "--estimator", "report-kf",
               "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "header key 'shipcast_export'" in err and str(p) in err and not (tmp_path / "o").exists()
    rc = main(["replay", str(p), "--estimator", "persistence", "--out", str(tmp_path / "o")])
    assert rc == 2 and "--columns is needed" in capsys.readouterr().err


def test_export_log_is_checked_writable_before_simulating(tmp_path, capsys):
    (tmp_path / "adir").mkdir()
    rc = main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "600s",
               "--export-log", str(tmp_path / "adir"), "--out", str(tmp_path / "run"), "--no-figures"])
    assert rc == 2 and "--export-log" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
    rc = main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "600s",
               "--export-log", str(tmp_path / "x.parquet"), "--out", str(tmp_path / "run"), "--no-figures"])
    assert rc == 2 and "the exported log is CSV" in capsys.readouterr().err and not (tmp_path / "run").exists()
