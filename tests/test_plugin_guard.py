"""Plugin isolation: whatever a plugin estimator does (exit, raise, hang, print, return nonsense) becomes one
error line naming it, with exit status != 0 at the command line and a JUnit <error> in ``gate``; what it prints
never reaches ``--json``; a control character in its name leaves the JUnit XML valid.

The runs are short linear-engine records (the truth is not what is tested: the plugins fail at their first
call, or return constants)."""

from __future__ import annotations

import json
import textwrap
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from shipcast.cli import main as cli_main
from shipcast.estimation import registry
from shipcast.estimation.plugin_guard import GuardedEstimator, guarded_call, plugin_timeout_s, printable
from shipcast.estimation.protocol import EstimatorError, EstimatorInfo

PLUGINS = textwrap.dedent('''
    import sys, time
    import numpy as np
    from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast

    class Const:
        """Estimates 0 with σ 1 for every output: a valid plugin."""
        name = "const"
        def start(self, ctx, *, rng):
            self.k = len(ctx.outputs)
            return EstimatorInfo(name=self.name, estimates=tuple(ctx.outputs), has_sigma=True)
        def update(self, t_s, z):
            return Estimate(mean=np.zeros(self.k), sigma=np.ones(self.k))
        def predict(self, horizons_s):
            n = len(horizons_s)
            return Forecast(mean=np.zeros((n, self.k)), sigma=np.ones((n, self.k)))

    class Exits(Const):
        def update(self, t_s, z):
            sys.exit(0)

    class Raises(Const):
        def update(self, t_s, z):
            raise RuntimeError("boom\\x1b[31m in the plugin")

    class Hangs(Const):
        def update(self, t_s, z):
            time.sleep(3600)

    class Prints(Const):
        def start(self, ctx, *, rng):
            print("starting")
            return super().start(ctx, rng=rng)
        def update(self, t_s, z):
            print("hello from the plugin")
            return super().update(t_s, z)

    class NegativeSigma(Const):
        def update(self, t_s, z):
            return Estimate(mean=np.zeros(self.k), sigma=-np.ones(self.k))

    class InfiniteForecastSigma(Const):
        def predict(self, horizons_s):
            n = len(horizons_s)
            return Forecast(mean=np.zeros((n, self.k)), sigma=np.full((n, self.k), np.inf))

    class StartNone(Const):
        def start(self, ctx, *, rng):
            super().start(ctx, rng=rng)
            return None

    class WrongShape(Const):
        def update(self, t_s, z):
            return Estimate(mean=np.zeros(self.k + 1))

    class NonFinite(Const):
        def update(self, t_s, z):
            return Estimate(mean=np.full(self.k, np.inf), sigma=np.ones(self.k))

    class ExitsHard(Const):
        def update(self, t_s, z):
            import os
            os._exit(0)

    class OddName(Const):
        name = "odd\\x1b[31m\\x07name\\x00"
''')


@pytest.fixture
def plugin_file(tmp_path):
    p = tmp_path / "plugs.py"
    p.write_text(PLUGINS)
    return p


def _run_cli(argv, capsys):
    rc = cli_main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


RUN = ["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "200s"]


# --------------------------------------------------------------------------------------------- the guard
def test_guarded_call_turns_exit_exception_and_hang_into_one_error_line():
    with pytest.raises(EstimatorError, match=r"estimator 'p': f\(\) called sys.exit\(3\)"):
        guarded_call("p", "f()", lambda: __import__("sys").exit(3))
    with pytest.raises(EstimatorError, match=r"f\(\) raised ZeroDivisionError"):
        guarded_call("p", "f()", lambda: 1 / 0)
    t0 = time.monotonic()
    with pytest.raises(EstimatorError, match=r"did not return within 0.2 s"):
        guarded_call("p", "f()", time.sleep, 30, timeout_s=0.2)
    assert time.monotonic() - t0 < 5  # the alarm, not the 30-s sleep, ended the call


def test_a_plugin_cannot_swallow_its_timeout():
    def stubborn():
        for _ in range(100):
            try:
                time.sleep(30)
            except Exception:  # noqa: BLE001 - what a careless plugin does
                pass

    with pytest.raises(EstimatorError, match="did not return within"):
        guarded_call("p", "f()", stubborn, timeout_s=0.2)


def test_nested_guarded_calls_keep_the_outer_deadline():
    t0 = time.monotonic()
    with pytest.raises(EstimatorError, match="did not return within 0.3 s"):
        guarded_call("p", "outer", lambda: (guarded_call("p", "inner", lambda: None, timeout_s=10), time.sleep(30)),
                     timeout_s=0.3)
    assert time.monotonic() - t0 < 5


def test_keyboard_interrupt_passes_through_the_guard():
    def ctrl_c():
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        guarded_call("p", "f()", ctrl_c)


def test_plugin_prints_go_to_stderr(capsys):
    assert guarded_call("p", "f()", lambda: print("noise") or 7) == 7
    out, err = capsys.readouterr()
    assert out == "" and "noise" in err


def test_timeout_from_the_environment_is_checked(monkeypatch):
    monkeypatch.setenv("SHIPCAST_PLUGIN_TIMEOUT", "2.5s")
    assert plugin_timeout_s() == 2.5
    monkeypatch.setenv("SHIPCAST_PLUGIN_TIMEOUT", "-1")
    with pytest.raises(EstimatorError, match=r"SHIPCAST_PLUGIN_TIMEOUT=-1: expected a number of seconds > 0"):
        plugin_timeout_s()


def test_printable_is_one_line_without_control_characters():
    s = printable("a\nb\x1b[31m\x00c")
    assert s == "a b\\x1b[31m\\x00c" and s.isprintable()


def test_registry_returns_plugins_guarded_and_builtins_bare(plugin_file):
    est = registry.load(f"{plugin_file}:Const")
    assert isinstance(est, GuardedEstimator) and not hasattr(est, "update_many")
    assert not isinstance(registry.load("zero"), GuardedEstimator)


def test_exit_at_import_is_an_error(tmp_path):
    p = tmp_path / "exits_at_import.py"
    p.write_text("import sys\nsys.exit(1)\n")
    with pytest.raises(EstimatorError, match=r"exits_at_import.py.*import of the file called sys.exit\(1\)"):
        registry.load(f"{p}:X")


# --------------------------------------------------------------------------------------------- run
@pytest.mark.parametrize("cls, match", [
    ("Exits", r"update\(\) at t = 0 s called sys.exit\(0\)"),
    ("Raises", r"raised RuntimeError: boom\\x1b\[31m in the plugin"),
    ("Hangs", r"update\(\) at t = 0 s did not return within 1 s"),
    ("NegativeSigma", r"sigma -1: a σ must be ≥ 0 and finite .* at t = 0 s"),
    ("InfiniteForecastSigma", r"forecast sigma inf: a σ must be ≥ 0 and finite"),
    ("StartNone", r"start\(\) returned NoneType, expected an EstimatorInfo"),
    ("WrongShape", r"estimate of shape \(4,\), expected \(3,\)"),
    ("NonFinite", r"non-finite estimate or forecast"),
])
def test_run_reports_a_bad_plugin_as_one_line_and_exit_2(plugin_file, cls, match, capsys, monkeypatch):
    monkeypatch.setenv("SHIPCAST_PLUGIN_TIMEOUT", "1")
    rc, out, err = _run_cli(RUN + ["--estimator", f"{plugin_file}:{cls}", "--json"], capsys)
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert len(lines) == 1 and lines[0].isprintable(), err
    assert __import__("re").search(match, lines[0]), lines[0]
    assert out == ""


def test_run_json_is_not_corrupted_by_plugin_prints(plugin_file, capsys):
    rc, out, err = _run_cli(RUN + ["--estimator", f"{plugin_file}:Prints", "--json"], capsys)
    assert rc == 0, err
    doc = json.loads(out)  # the whole stdout is the JSON document
    assert "scores" in doc
    assert "hello from the plugin" in err and "starting" in err


# --------------------------------------------------------------------------------------------- gate
GATE = ["gate", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "200s"]


def test_gate_turns_an_exiting_plugin_into_a_junit_error(plugin_file, tmp_path, capsys):
    xml = tmp_path / "exits.xml"
    rc, out, err = _run_cli(GATE + ["--estimator", f"{plugin_file}:Exits", "--junit", str(xml)], capsys)
    assert rc == 2, err
    root = ET.parse(xml).getroot()
    assert root.get("errors") == "1"
    e = root.find(".//error")
    assert e is not None and "called sys.exit(0)" in e.get("message")


def test_gate_junit_stays_valid_xml_with_control_characters_in_the_name(plugin_file, tmp_path, capsys):
    xml = tmp_path / "odd.xml"
    rc, out, err = _run_cli(GATE + ["--estimator", f"{plugin_file}:OddName", "--junit", str(xml)], capsys)
    assert rc in (0, 1), err  # a constant estimator may pass or fail the gates; the file is what is tested
    root = ET.parse(xml).getroot()  # raises on an invalid character
    names = [s.get("name") for s in root.iter("testsuite")]
    assert any("odd\\x1b[31m\\x07name\\x00" in n for n in names), names
    assert all(ln.isprintable() for ln in out.splitlines())


def test_gate_killed_by_its_plugin_leaves_a_junit_error(plugin_file, tmp_path):
    """os._exit(0) inside the plugin ends the process with status 0 before any result is written: the JUnit
    file written before the runs still says the gate did not finish, so a CI job does not go green."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    xml = tmp_path / "hard.xml"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    p = subprocess.run([sys.executable, "-m", "shipcast", *GATE, "--estimator", f"{plugin_file}:ExitsHard",
                        "--junit", str(xml)], env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0  # what os._exit(0) does to any process
    root = ET.parse(xml).getroot()
    assert root.get("errors") == "1" and "did not finish" in root.find(".//error").get("message")
