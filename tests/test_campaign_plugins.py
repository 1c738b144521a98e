"""Plugins in a sweep: a plugin that exits, raises, hangs or kills its worker process becomes that case's
recorded error (exit status 1), with 1 and 2 workers; what a plugin prints stays out of ``--json``; and a
plugin edited between two runs is run again, not skipped with its stale result.

Tiny sweeps (two seeds, 200-s linear-engine records): the bookkeeping is tested, not the accuracy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from shipcast.cli import main as cli_main
from shipcast.io.results_table import read_results
from shipcast.testbench.campaign.case_identity import estimator_version
from shipcast.testbench.campaign.sweep import load_sweep

SRC = Path(__file__).resolve().parents[1] / "src"

PLUGINS = textwrap.dedent('''
    import os, sys, time
    import numpy as np
    from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast

    GAIN = 1.0

    class Const:
        def start(self, ctx, *, rng):
            self.k = len(ctx.outputs)
            return EstimatorInfo(name="const", estimates=tuple(ctx.outputs), has_sigma=True)
        def update(self, t_s, z):
            return Estimate(mean=GAIN * np.zeros(self.k) + 0.01 * GAIN, sigma=np.ones(self.k))
        def predict(self, horizons_s):
            n = len(horizons_s)
            return Forecast(mean=np.zeros((n, self.k)), sigma=np.ones((n, self.k)))

    class Exits(Const):
        def update(self, t_s, z):
            sys.exit(0)

    class Hangs(Const):
        def update(self, t_s, z):
            time.sleep(3600)

    class KillsWorker(Const):
        def update(self, t_s, z):
            os._exit(3)

    class Prints(Const):
        def update(self, t_s, z):
            print("chatter from the plugin")
            return super().update(t_s, z)
''')


def _sweep(tmp_path: Path, estimators: list[str], name: str = "plugins", seeds: str = "1, 2") -> Path:
    p = tmp_path / f"{name}.toml"
    ests = ", ".join(f'"{e}"' for e in estimators)
    p.write_text(f'name = "{name}"\nbase = "dd963_sry_ss5_model"\n[axes]\nseed = [{seeds}]\nestimator = [{ests}]\n'
                 '[overrides]\n"truth.duration" = "200s"\n')
    return p


@pytest.fixture
def plugs(tmp_path):
    p = tmp_path / "plugmod.py"
    p.write_text(PLUGINS)
    return p


def _by_estimator(out: Path) -> dict[str, set]:
    t = read_results(out).to_pydict()
    res: dict[str, set] = {}
    for est, status, err in zip(t["estimator"], t["status"], t["error"]):
        res.setdefault(est.rpartition(":")[2], set()).add((status, err))
    return res


@pytest.mark.parametrize("workers", ["1", "2"])
def test_exiting_and_hanging_plugins_are_failed_cases(plugs, tmp_path, workers, capsys, monkeypatch):
    monkeypatch.setenv("SHIPCAST_PLUGIN_TIMEOUT", "1")
    sw = _sweep(tmp_path, [f"{plugs}:Const", f"{plugs}:Exits", f"{plugs}:Hangs"])
    out = tmp_path / "out"
    rc = cli_main(["sweep", str(sw), "--out", str(out), "--engine", "linear", "--workers", workers, "--json",
                   "--no-figures"])
    stdout = capsys.readouterr().out
    assert rc == 1
    doc = json.loads(stdout)
    assert (doc["cases"], doc["completed"], doc["failed"]) == (6, 2, 4)
    res = _by_estimator(out)
    assert res["Const"] == {("ok", "")}
    (status, err), = res["Exits"]
    assert status == "failed" and "update() at t = 0 s called sys.exit(0)" in err
    (status, err), = res["Hangs"]
    assert status == "failed" and "did not return within 1 s" in err


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_plugin_that_kills_its_worker_fails_only_its_own_cases(plugs, tmp_path, workers, capsys):
    sw = _sweep(tmp_path, [f"{plugs}:Const", f"{plugs}:KillsWorker"], seeds="1")
    out = tmp_path / "out"
    rc = cli_main(["sweep", str(sw), "--out", str(out), "--engine", "linear", "--workers", workers, "--json",
                   "--no-figures"])
    assert rc == 1
    doc = json.loads(capsys.readouterr().out)
    assert (doc["completed"], doc["failed"]) == (1, 1)
    res = _by_estimator(out)
    assert res["Const"] == {("ok", "")}
    (status, err), = res["KillsWorker"]
    assert status == "failed" and "worker process died" in err


@pytest.mark.parametrize("workers", ["1", "2"])
def test_plugin_prints_stay_out_of_the_json(plugs, tmp_path, workers):
    sw = _sweep(tmp_path, [f"{plugs}:Prints"], seeds="1")
    env = dict(os.environ, PYTHONPATH=str(SRC), SHIPCAST_CACHE=str(tmp_path / "c"), XDG_CACHE_HOME=str(tmp_path / "c"))
    p = subprocess.run([sys.executable, "-m", "shipcast", "sweep", str(sw), "--out", str(tmp_path / "out"), "--engine",
                        "linear", "--workers", workers, "--json", "--no-figures"], env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    doc = json.loads(p.stdout)  # stdout is exactly the JSON document
    assert doc["completed"] == 1
    assert "chatter from the plugin" in p.stderr


def test_an_edited_plugin_module_is_run_again(tmp_path, monkeypatch, capsys):
    """A top-level module on sys.path with no distribution, its GAIN edited between runs."""
    folder = tmp_path / "plugdir"
    folder.mkdir()
    (folder / "plugmod_edit.py").write_text(PLUGINS)
    monkeypatch.syspath_prepend(str(folder))
    sw = _sweep(tmp_path, ["plugmod_edit:Const"], name="edited")
    out = tmp_path / "out"
    argv = ["sweep", str(sw), "--out", str(out), "--engine", "linear", "--workers", "1", "--json", "--no-figures"]
    assert cli_main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["completed"] == 2
    err0 = sorted(set(read_results(out).column("est_rms_error").to_pylist()))
    (folder / "plugmod_edit.py").write_text(PLUGINS.replace("GAIN = 1.0", "GAIN = 0.0"))
    sys.modules.pop("plugmod_edit", None)  # this process imported it: a new process would read the new file
    assert cli_main(argv) == 0
    second = json.loads(capsys.readouterr().out)
    assert (second["skipped"], second["completed"]) == (0, 2)
    hashes = [c.config_hash for c in load_sweep(sw, engine="linear").cases]
    new = read_results(out, hashes=hashes)  # this sweep's cases: the new ones only
    assert set(new.column("config_hash").to_pylist()) == set(hashes)
    assert sorted(set(new.column("est_rms_error").to_pylist())) != err0


def test_estimator_version_follows_every_source_file_of_a_package(tmp_path, monkeypatch):
    pkg = tmp_path / "mypkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "est.py").write_text("from .sub.helper import K\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "helper.py").write_text("K = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    v0 = estimator_version("mypkg.est:Est")
    assert v0.startswith("sha256:")
    (pkg / "sub" / "helper.py").write_text("K = 2\n")  # a module the plugin imports, not the one it names
    v1 = estimator_version("mypkg.est:Est")
    assert v1 != v0
    (pkg / "sub" / "helper.py").write_text("K = 1\n")
    assert estimator_version("mypkg.est:Est") == v0  # content, not time stamps
    plug = tmp_path / "p.py"
    plug.write_text("X = 1\n")
    f0 = estimator_version(f"{plug}:X")
    plug.write_text("X = 2\n")
    assert estimator_version(f"{plug}:X") != f0
