"""``shipcast gate``: a scenario's [gates] with an examples/ estimator passes where it should, and fails (exit
1, a JUnit <failure>) once a bound is tightened below the measured value; bad input is exit 2."""

from __future__ import annotations

import re
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from shipcast.cli import main
from shipcast.testbench.scenario.schema import scenarios_dir

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "my_estimator.py"


@pytest.fixture
def scenario(tmp_path):
    """The shipped model-consistent scenario, 600 s, scored with the examples/ smoother, gated on its 2-s roll
    prediction error (a ceiling) and its roll horizon (a floor)."""
    text = (scenarios_dir() / "dd963_sry_ss5_model.toml").read_text()
    text = text[: text.index("[gates]")].replace('duration = "3600s"', 'duration = "600s"')
    assert 'duration = "600s"' in text

    def write(ceiling) -> Path:
        p = tmp_path / "gated.toml"
        p.write_text(text + f"""
[estimator]
kind = "{EXAMPLE.as_posix()}:Smoother"
params = {{ alpha = 0.3 }}

[gates]
k = 4

[gates.prediction."2s"]
roll = {{ max = {ceiling} }}

[gates.horizon]
roll = {{ min = "0s" }}
""")
        tomllib.loads(p.read_text())
        return p

    return write


def test_gate_passes_then_fails_when_tightened(scenario, tmp_path, capsys):
    p = scenario(5.0)
    junit = tmp_path / "g.xml"
    assert main(["gate", str(p), "--engine", "linear", "--junit", str(junit)]) == 0
    out = capsys.readouterr().out
    m = re.search(r"PASS prediction\.2s\.roll\.normalised_error = ([0-9.]+); bound <= 5", out)
    assert m, out
    measured = float(m.group(1))
    root = ET.parse(junit).getroot()
    assert root.get("failures") == "0" and int(root.get("tests")) == 2
    p = scenario(0.5 * measured)
    assert main(["gate", str(p), "--engine", "linear", "--junit", str(junit)]) == 1
    out = capsys.readouterr().out
    assert re.search(rf"FAIL prediction\.2s\.roll\.normalised_error = {re.escape(m.group(1))}; bound <= ", out), out
    fails = ET.parse(junit).getroot().findall(".//failure")
    assert len(fails) == 1 and "prediction.2s.roll" in fails[0].get("message")


def test_gate_bad_input_is_exit_2(scenario, tmp_path, capsys):
    assert main(["gate", "dd963_hp_ss5_physics", "--engine", "linear"]) == 2
    assert "no [gates] table" in capsys.readouterr().err
    p = scenario('"lots"')
    assert main(["gate", str(p), "--engine", "linear"]) == 2
    err = capsys.readouterr().err
    assert "gated.toml" in err and "max" in err and err.count("\n") == 1, err
