"""A reduced sweep (8 short cases) through the local pool and through Ray's in-process cluster: identical
tables; a sweep killed halfway resumes to exactly its cases; a failing case is recorded and retried.

The cases are 200 s records (the scoring window starts at 100 s): what is tested is the bookkeeping and the
determinism, not the accuracy of each case, which the gates test."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from shipcast.cli import main as cli_main
from shipcast.io.results_table import CaseWriter, case_status, read_results
from shipcast.testbench.campaign import sweep_runner
from shipcast.testbench.campaign.operability import operability
from shipcast.testbench.campaign.sweep import load_sweep
from shipcast.testbench.campaign.sweep_runner import run_cases

SWEEP = """
name = "ci_reduced"
base = "dd963_5dof_deck_model"
[axes]
speed = ["10kn", "20kn"]
heading = ["60deg"]
sea = [{ hs = "2m", wm = "0.8rad/s", p = 0.7 }, { hs = "4m", tp = "10s", p = 0.3 }]
seed = [1, 2]
[overrides]
"truth.duration" = "200s"
[limits]
roll = "2.5deg"
pitch = "1.5deg"
heave_velocity = "1.0m/s"
"""
N_CASES = 8
N_OUTPUTS, N_HORIZONS = 7, 3  # five DOFs + deck.vertical + deck.lateral; 2, 5, 10 s


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("sweep") / "ci_reduced.toml"
    p.write_text(SWEEP)
    return p


@pytest.fixture(scope="module")
def pool_dir(sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    assert cli_main(["sweep", str(sweep_file), "--out", str(out), "--workers", "2", "--json"]) == 0
    return out


@pytest.mark.slow
def test_pool_writes_one_file_per_case_and_the_operability(pool_dir, capsys):
    t = read_results(pool_dir)
    assert t.num_rows == N_CASES * N_OUTPUTS * N_HORIZONS
    assert len(set(t.column("config_hash").to_pylist())) == N_CASES
    assert set(t.column("status").to_pylist()) == {"ok"}
    assert len(list((pool_dir / "results").glob("case-*.parquet"))) == N_CASES
    assert len(list((pool_dir / "runs").glob("*/summary.json"))) == N_CASES
    for name in ("operability.csv", "operability_cells.csv", "figures/operability_polar.png",
                 "figures/polar_sea0.png", "figures/polar_sea1.png"):
        assert (pool_dir / name).stat().st_size > 0, name
    cols = t.to_pydict()
    # the landing polar is not empty: the deck point is scored in every case
    assert np.all(np.isfinite(cols["landing_called_safe"]))
    assert np.all(np.isfinite(cols["truth_vel_rms"]))


@pytest.mark.slow
def test_table_is_identical_for_one_worker_and_for_ray(pool_dir, sweep_file, tmp_path):
    pytest.importorskip("ray")
    sweep = load_sweep(sweep_file)
    ray_dir = tmp_path / "ray"
    counts = run_cases(sweep.cases, sink=CaseWriter(ray_dir, sweep_name=sweep.name), workers=2, ray="auto")
    assert (counts.completed, counts.failed, counts.skipped) == (N_CASES, 0, 0)
    ref = read_results(pool_dir)
    assert read_results(ray_dir).equals(ref)
    one_dir = tmp_path / "one"  # in this process, one case after the other
    run_cases(sweep.cases[:3], sink=CaseWriter(one_dir, sweep_name=sweep.name), workers=1)
    got = read_results(one_dir)
    assert got.equals(ref.filter(np.isin(ref.column("case_index").to_numpy(), [0, 1, 2])))


def test_killed_sweep_resumes_to_exactly_its_cases(pool_dir, sweep_file, tmp_path):
    out = tmp_path / "killed"
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "shipcast", "sweep", str(sweep_file), "--out", str(out),
                             "--workers", "1", "--json"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    try:
        while len(list((out / "results").glob("case-*.parquet"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    first = case_status(out)
    assert 3 <= len(first) < N_CASES, "the kill should land halfway"
    for p in (out / "results").glob("case-*.parquet"):
        pq.read_table(p)  # every file there is complete
    rc = cli_main(["sweep", str(sweep_file), "--out", str(out), "--workers", "1", "--json", "--no-figures"])
    assert rc == 0
    t = read_results(out)
    assert len(set(t.column("config_hash").to_pylist())) == N_CASES
    assert t.num_rows == N_CASES * N_OUTPUTS * N_HORIZONS  # no duplicate rows
    assert not list((out / "results").glob(".*.tmp"))
    assert t.equals(read_results(pool_dir))


def test_rerun_of_a_complete_sweep_runs_nothing(pool_dir, sweep_file, capsys):
    capsys.readouterr()
    assert cli_main(["sweep", str(sweep_file), "--out", str(pool_dir), "--json", "--no-figures"]) == 0
    doc = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert doc == {"cases": N_CASES, "completed": 0, "skipped": N_CASES, "failed": 0,
                   "table": str(pool_dir / "results")}


def test_failing_case_is_recorded_and_retried(sweep_file, tmp_path, monkeypatch):
    sweep = load_sweep(sweep_file)
    cases = sweep.cases[:3]
    real = sweep_runner.run_scenario
    bad = cases[1].config_hash

    def flaky(scn, **kw):
        if scn.config_hash() == cases[1].scenario.config_hash():
            raise RuntimeError("injected failure\nsecond line")
        return real(scn, **kw)

    monkeypatch.setattr(sweep_runner, "run_scenario", flaky)
    sink = CaseWriter(tmp_path, sweep_name=sweep.name)
    counts = run_cases(cases, sink=sink, workers=1)
    assert (counts.completed, counts.failed) == (2, 1)
    t = read_results(tmp_path).to_pydict()
    i = t["config_hash"].index(bad)
    assert t["status"][i] == "failed" and t["error"][i] == "RuntimeError: injected failure second line"
    assert case_status(tmp_path)[bad] == "failed"
    monkeypatch.setattr(sweep_runner, "run_scenario", real)
    done = {h for h, s in case_status(tmp_path).items() if s == "ok"}
    counts = run_cases(cases, sink=sink, workers=1, skip=done)
    assert (counts.completed, counts.skipped, counts.failed) == (1, 2, 0)
    assert set(read_results(tmp_path).column("status").to_pylist()) == {"ok"}


def test_operability_weights_the_scatter_diagram(pool_dir, sweep_file):
    sweep = load_sweep(sweep_file)
    t = read_results(pool_dir).to_pydict()
    op = operability(t, limits=sweep.limits, seas=sweep.seas)
    w = op.cells.within_limits  # (sea, speed, heading) fraction of seeds within limits
    # independent recomputation from the table's rows: a case is within limits when roll, pitch RMS and the
    # deck's heave-velocity RMS are all under the STANAG 4154 example limits
    rows = {}
    for k in range(len(t["case_index"])):
        d = rows.setdefault(t["case_index"][k], {"sea": t["sea_index"][k], "speed": t["speed_m_s"][k]})
        if t["horizon_s"][k] == 2.0:
            d[t["output"][k]] = (t["truth_rms"][k], t["truth_vel_rms"][k])
    ok = {}
    for d in rows.values():
        within = (d["roll"][0] <= np.radians(2.5) and d["pitch"][0] <= np.radians(1.5)
                  and d["deck.vertical"][1] <= 1.0)
        ok.setdefault((d["sea"], d["speed"]), []).append(within)
    speeds = sorted({k[1] for k in ok})
    for (i, U), v in ok.items():
        assert w[i, speeds.index(U), 0] == pytest.approx(np.mean(v), abs=1e-15)
    expect = 0.7 * w[0] + 0.3 * w[1]  # the mean over seeds of the weighted indicator = weighted mean fractions
    np.testing.assert_allclose(op.polar, expect, rtol=0, atol=1e-15)
    assert op.overall[0] == pytest.approx(float(np.mean(expect)), abs=1e-15)
