"""Ctrl-C and SIGKILL of ``shipcast run`` in a subprocess (issue 11, items 1 and 2).

SIGINT at 10 %, 50 % and 90 % of the truth stage (timed by the progress lines the run prints when stderr
is not a terminal) must leave a readable result marked partial with the reason, and exit 130.  SIGKILL at
any point must leave the previous complete result set or the new complete one, never a mix; the npz's
``config_hash``/``seed`` arrays equal the summary's, so a mix would be detected by ``read_result_set``.
"""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from shipcast.io.resultset import read_result_set, runs_dir

SRC = str(Path(__file__).resolve().parents[1] / "src")
ENV = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), "MUJOCO_GL": "egl"}
PROGRESS = re.compile(r"truth +(\d+) %")


def _start(out, *args):
    cmd = [sys.executable, "-m", "shipcast", "run", "dd963_hp_ss5_physics", "--out", str(out), "--no-figures", *args]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)


def _wait_for_truth_percent(proc, percent: float) -> list[str]:
    """Read the progress lines until the truth stage has passed ``percent``."""
    lines = []
    for line in proc.stderr:
        lines.append(line)
        m = PROGRESS.search(line)
        if m and float(m.group(1)) >= percent:
            return lines
    raise AssertionError("the run ended before reaching %s %% of the truth: %s" % (percent, "".join(lines)))


@pytest.mark.slow
def test_sigint_in_the_truth_stage_leaves_a_partial_result(tmp_path):
    # 1800 s at dt = 0.01 s: 180000 physics steps, ~4 s of truth, ~22 progress reports; the three runs
    # go in parallel to keep the test's wall time at about one run
    targets = (10, 50, 90)
    procs = {p: _start(tmp_path / f"r{p}", "--duration", "1800s") for p in targets}
    for p, proc in procs.items():
        _wait_for_truth_percent(proc, p)
        proc.send_signal(signal.SIGINT)
    for p, proc in procs.items():
        err = proc.stderr.read()
        assert proc.wait(timeout=120) == 130, err
        assert "partial result written to" in err and "Traceback" not in err
        summary, arrays = read_result_set(tmp_path / f"r{p}")
        assert summary["partial"] is True
        m = re.search(r"truth stage at (\d+) %", summary["partial_reason"])
        assert m, summary["partial_reason"]
        done = int(m.group(1))
        # interrupted after the progress line for p % and before the truth ended
        assert p <= done < 100, (p, summary["partial_reason"])
        n = len(arrays["t"])
        assert n == summary["n_samples"] and 0 < n < 18000
        # what was kept is consistent: every time series has the length of t, sampled every 0.1 s
        for name in ("truth.heave", "truth.pitch", "meas.heave", "meas.pitch"):
            assert arrays[name].shape == (n,), name
        assert np.allclose(np.diff(arrays["t"]), 0.1)
        assert abs(done / 100 - n / 18000) < 0.06  # the reason's percentage is the samples kept (one chunk)


def _kill_when(proc, ready, timeout=60.0):
    t0 = time.monotonic()
    while not ready():
        if proc.poll() is not None:
            raise AssertionError("the run ended before the kill point")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            raise AssertionError("kill point not reached")
        time.sleep(0.002)
    proc.kill()
    proc.wait()


@pytest.mark.slow
def test_sigkill_never_leaves_a_mixed_result_set(tmp_path):
    out = tmp_path / "res"
    first = _start(out, "--duration", "300s", "--seed", "1")
    first.stderr.read()
    assert first.wait(timeout=120) == 0
    assert read_result_set(out)[0]["meta"]["seed"] == 1
    store = runs_dir(out)

    def incoming(pattern):
        def ready():
            try:
                return any(store.glob(f".incoming-*/{pattern}"))
            except FileNotFoundError:  # a folder listed, then removed before it was scanned (the new run
                return False           # cleans up what the killed one left): not the kill point yet
        return ready

    # kill points: during the truth, while the npz is being written (its temporary file exists), and just
    # after the npz was published inside the new run folder (the moment that mixed the sets before)
    for ready in (lambda: any(store.glob(".incoming-*")), incoming(".timeseries.*.tmp.npz"),
                  incoming("timeseries.npz")):
        proc = _start(out, "--duration", "300s", "--seed", "2")
        _kill_when(proc, ready)
        summary, arrays = read_result_set(out)  # raises if summary and npz are from different runs
        assert summary["meta"]["seed"] == 1 and arrays["seed"].item() == 1 and summary["partial"] is False
    last = _start(out, "--duration", "300s", "--seed", "2")
    last.stderr.read()
    assert last.wait(timeout=120) == 0
    summary, arrays = read_result_set(out)
    assert summary["meta"]["seed"] == 2 and arrays["seed"].item() == 2
    assert not list(store.glob(".incoming-*"))  # what the killed runs left was cleaned up
    assert not [p for p in Path(os.path.realpath(out)).iterdir() if ".tmp" in p.name]


# ------------------------------------------------------------------ in-process, cheap (engine "linear")
def _linear(out, *extra):
    from shipcast.cli import main

    return main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "1000s", "--out", str(out), *extra])


@pytest.mark.slow
def test_ctrl_c_after_a_good_result_keeps_it_and_writes_the_partial_beside(tmp_path, monkeypatch):
    from shipcast.cli.runs import run as cli_run

    out = tmp_path / "res"
    assert _linear(out, "--no-figures", "--seed", "1") == 0

    class Bar:  # Ctrl-C once the filter has done its first chunk of 4096 samples
        def __call__(self, stage, done, total):
            if stage == "filter" and done >= 4096:
                raise KeyboardInterrupt

        def close(self):
            pass

    monkeypatch.setattr(cli_run, "ProgressReporter", Bar)
    assert _linear(out, "--no-figures", "--seed", "2") == 130
    s, a = read_result_set(out)
    assert s["partial"] is False and s["meta"]["seed"] == 1  # the good result is still DIR
    s2, a2 = read_result_set(out.with_name("res.partial"))
    assert s2["partial"] is True and s2["meta"]["seed"] == 2 and "filter stage" in s2["partial_reason"]
    assert a2["seed"].item() == 2 and len(a2["t"]) == 4096


def test_ctrl_c_while_figures_are_written_is_marked_partial(tmp_path, monkeypatch):
    from shipcast.viz import figures

    def interrupted(result, out_dir):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "write_figures", interrupted)
    out = tmp_path / "res"
    assert _linear(out) == 130
    s, _ = read_result_set(out)
    assert s["partial"] is True and "while writing the figures" in s["partial_reason"]


def test_full_disk_while_writing_leaves_the_previous_result_and_no_orphan(tmp_path, monkeypatch, capsys):
    import errno

    from shipcast.io import results

    out = tmp_path / "res"
    assert _linear(out, "--no-figures", "--seed", "1") == 0
    capsys.readouterr()

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", "summary.json")

    monkeypatch.setattr(results, "atomic_write_bytes", full)
    assert _linear(out, "--no-figures", "--seed", "2") == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln or "Traceback" in ln]
    assert err == ["shipcast run: error: summary.json: No space left on device"]
    s, a = read_result_set(out)
    assert s["meta"]["seed"] == 1 and a["seed"].item() == 1
    assert not list(runs_dir(out).glob(".incoming-*"))  # the half-written run was removed
