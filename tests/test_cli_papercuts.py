"""A newcomer's papercuts: each bad input is one line with exit status 2 before anything is simulated, and
an estimator without σ is scored by its RMS errors."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

import shipcast
from shipcast import units
from shipcast.cli import main
from shipcast.estimation.online import OnlinePredictor
from shipcast.estimation.protocol import EstimatorContext
from shipcast.io.logs import LogError, read_log
from shipcast.testbench.run import runner
from shipcast.testbench.scoring.gates import GateError
from shipcast.testbench.scenario.schema import default_scenario_path, load_scenario

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "my_estimator.py"


@pytest.fixture
def no_simulation(monkeypatch):
    """Any call into the runner's truth fails the test: the error must come before the simulation."""
    def boom(*a, **k):
        raise AssertionError("the truth was simulated before the bad input was refused")
    monkeypatch.setattr(runner, "_truth_segments", boom)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_readme_plugin_comment_names_the_context_fields():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    comment = re.search(r"def start\(self, ctx, \*, rng\):\s+# ctx: (.*)", text).group(1)
    named = re.findall(r"\.(\w+)", comment)
    fields = {f.name for f in dataclasses.fields(EstimatorContext)}
    assert named and set(named) <= fields, set(named) - fields
    assert "dt_s" in named


def test_missing_estimator_file_is_named_not_blamed_on_the_scenario(tmp_path, capsys, monkeypatch, no_simulation):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--estimator", "nope/my_est.py:Smoother", "--out", "o"]) == 2
    err = _one_line_error(capsys)
    assert "estimator file 'nope/my_est.py': no such file" in err and str(tmp_path / "nope" / "my_est.py") in err
    assert "[estimator] kind" not in err and ".toml" not in err
    assert not (tmp_path / "o").exists()


def _gated(tmp_path, output: str) -> Path:
    text = default_scenario_path().read_text()
    p = tmp_path / "gated.toml"
    p.write_text(text.replace('[gates.estimation]\n', f'[gates.estimation]\n{output} = {{ lo = 0.9, hi = 1.1 }}\n', 1))
    return p


def test_misspelt_gate_output_is_refused_at_load(tmp_path, capsys, no_simulation):
    p = _gated(tmp_path, "rol")
    with pytest.raises(GateError, match=r"gated\.toml: \[gates\.estimation\.rol\] 'rol' is not an output this "
                                        r"scenario scores \(it scores: sway, roll, yaw\); did you mean 'roll'\?"):
        load_scenario(p)
    assert main(["gate", str(p)]) == 2
    assert "did you mean 'roll'" in _one_line_error(capsys)
    assert load_scenario(_gated(tmp_path, "roll")).gates  # the right name loads


def test_gate_on_a_deck_output_needs_a_deck_point(tmp_path):
    with pytest.raises(GateError, match=r"'deck\.vertical' is not an output"):
        load_scenario(_gated(tmp_path, '"deck.vertical"'))


@pytest.fixture
def log_file(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text("t,roll\n" + "".join(f"{0.1 * k:.1f},{np.sin(0.1 * k):.4f}\n" for k in range(50)))
    return p


def test_unknown_channel_in_columns_is_refused_with_the_close_name(log_file, capsys):
    with pytest.raises(LogError, match=r"--columns: 'rolll' is not a channel shipcast knows .*did you mean 'roll'\?"):
        read_log(log_file, columns="t=t,rolll=roll")
    with pytest.raises(LogError, match=r"--truth-columns: 'pich' is not a channel.*did you mean 'pitch'\?"):
        read_log(log_file, columns="t=t,roll=roll", truth_columns="pich=roll")
    assert read_log(log_file, columns="t=t,roll=roll").channels["roll"].size == 50
    assert main(["replay", str(log_file), "--columns", "t=t,rolll=roll", "--estimator", "ar"]) == 2
    assert "did you mean 'roll'" in _one_line_error(capsys)


def test_stream_refuses_an_unknown_channel(capsys, monkeypatch):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("t,roll\n0,0\n"))
    assert main(["stream", "--columns", "t=t,rolll=roll", "--estimator", "ar"]) == 2
    assert "'rolll' is not a channel" in _one_line_error(capsys)


def test_online_predictor_is_exported_from_shipcast():
    assert shipcast.OnlinePredictor is OnlinePredictor
    assert "OnlinePredictor" in dir(shipcast)


@pytest.mark.parametrize("text", ["15.5kts", "15.5kt", "15.5kn", "15.5knots", "15.5 knot"])
def test_every_spelling_of_knots(text):
    assert units.parse_quantity(text, "speed", name="--speed") == pytest.approx(15.5 * 1852.0 / 3600.0, rel=1e-15)


def test_estimator_without_sigma_gets_its_rms_errors(tmp_path, capsys, monkeypatch):
    """The examples/ smoother gives no σ: the table shows RMS error / RMS motion (from summary.json's
    rms_error and truth_rms), no NaN."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--estimator", f"{EXAMPLE}:Smoother", "--engine", "linear", "--duration", "600s",
                 "--out", "o", "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "est err/RMS" in out and "no σ" in out
    est = json.loads((tmp_path / "o" / "summary.json").read_text())["scores"]["estimation"]
    for dof in ("sway", "roll", "yaw"):
        row = next(ln.split() for ln in out.splitlines() if ln.split()[:1] == [dof])
        assert float(row[1]) == pytest.approx(est[dof]["rms_error"] / est[dof]["truth_rms"], abs=5e-4)  # printed to 3 digits


def test_a_plugin_mistake_in_start_is_one_line_before_the_simulation(tmp_path, capsys, monkeypatch, no_simulation):
    """``ctx.dt`` for ``ctx.dt_s`` in a plugin's start: one line naming the estimator, the exception, the
    plugin's line and the field meant; the truth is not simulated."""
    plugin = tmp_path / "bad_est.py"
    text = EXAMPLE.read_text()
    assert "self.x[self.cols] = 0.0  #" in text
    plugin.write_text(text.replace("self.x[self.cols] = 0.0  #", "self.x[self.cols] = 0.0 * ctx.dt  #"))
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--estimator", "bad_est.py:Smoother", "--out", "o"]) == 2
    err = _one_line_error(capsys)
    assert re.search(r"estimator 'bad_est\.py:Smoother': start(?:\(\))? raised AttributeError: .*'dt' \(at .*bad_est\.py, "
                     r"line \d+\); did you mean ctx\.dt_s\?", err), err


def test_a_sweep_over_all_headings_of_the_five_dof_group_is_refused_before_running(tmp_path, capsys):
    """Head and following long-crested seas do not excite sway, roll and yaw: the sweep says so at load (before
    any case runs) instead of losing those cases from its table and polars."""
    from shipcast.testbench.campaign.sweep import SweepError, load_sweep

    p = tmp_path / "all.toml"
    p.write_text('name = "all"\nbase = "dd963_5dof_deck_model"\n[axes]\nheading = { from = "0deg", to = "180deg", '
                 'step = "45deg" }\n')
    with pytest.raises(SweepError, match=r"all\.toml case 0 \(.*heading 0 deg.*\): .*group 'five-dof' is not excited "
                                         r"in head or following long-crested seas"):
        load_sweep(p)
    assert main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "not excited in head or following" in _one_line_error(capsys)
    assert not (tmp_path / "o").exists()
    assert len(load_sweep("operability_example").cases) == 224  # a shipped sweep, by name: 15-165 deg runs
