"""Ctrl-C and SIGKILL of a running sweep: a SIGINT to the sweep's process group (what a terminal's Ctrl-C
sends) ends it within 10 s with status 130, whatever its cases are doing, and no process it started
(workers, fork server, resource tracker) outlives it, also when its main process is killed with SIGKILL.

The sweep runs in a subprocess in a session of its own; its processes are found by their session id in
/proc (an orphan re-parented to init keeps its session).  The cases are a plugin that sleeps in every update,
so they are always mid-case when the signal comes; it marks each start with a file, which is how the test
knows the workers are busy."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")

SRC = Path(__file__).resolve().parents[1] / "src"
#: the brief's bound on the exit after Ctrl-C (s)
SIGINT_BOUND_S = 10.0
#: the workers' parent watch polls every 0.5 s; the kernel's parent-death signal is immediate
ORPHAN_BOUND_S = 5.0

SLOW = textwrap.dedent('''
    import os, time
    import numpy as np
    from pathlib import Path
    from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast

    class Slow:
        def start(self, ctx, *, rng):
            self.k = len(ctx.outputs)
            Path(os.environ["SLOW_MARKS"], f"started-{os.getpid()}-{time.monotonic_ns()}").touch()
            return EstimatorInfo(name="slow", estimates=tuple(ctx.outputs))
        def update(self, t_s, z):
            time.sleep(0.5)
            return Estimate(mean=np.zeros(self.k))
        def predict(self, h):
            return Forecast(mean=np.zeros((len(h), self.k)))
''')


def session_processes(sid: int) -> list[int]:
    """Live (not zombie) processes whose session id is ``sid``."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_bytes()
        except OSError:
            continue
        fields = stat[stat.rfind(b")") + 2:].split()
        state, session = fields[0], int(fields[3])
        if session == sid and state not in (b"Z", b"X"):
            out.append(int(d))
    return out


def wait_gone(sid: int, bound_s: float) -> list[int]:
    t_end = time.monotonic() + bound_s
    while time.monotonic() < t_end:
        left = session_processes(sid)
        if not left:
            return []
        time.sleep(0.1)
    return session_processes(sid)


def _in_truth(pid: int) -> bool:
    """Whether the sweep's process has been busy for a while (its CPU time, from /proc: past its imports)."""
    fields = Path(f"/proc/{pid}/stat").read_bytes().rsplit(b")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK") > 6.0


def _terminal_signals() -> None:
    """In the child before exec: Ctrl-C's default action, as under a terminal (a test runner started in the
    background may have SIGINT ignored, which the child would inherit)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_sweep(tmp_path: Path, workers: int, n_seeds: int, *, builtin: bool = False) -> tuple[subprocess.Popen, Path]:
    """The slow plugin's sweep; ``builtin``: the ``zero`` estimator on 24-h MuJoCo records instead (its cases
    run in the sweep's own process with one worker), started once the first case runs."""
    plug = tmp_path / "slow.py"
    plug.write_text(SLOW)
    marks = tmp_path / "marks"
    marks.mkdir()
    sweep = tmp_path / "slow.toml"
    seeds = ", ".join(str(i) for i in range(1, n_seeds + 1))
    est, duration, engine = ("zero", "86400s", "mujoco") if builtin else (f"{plug.as_posix()}:Slow", "200s", "linear")
    sweep.write_text(f'base = "dd963_sry_ss5_model"\n[axes]\nseed = [{seeds}]\nestimator = ["{est}"]\n'
                     f'[overrides]\n"truth.duration" = "{duration}"\n')
    env = dict(os.environ, PYTHONPATH=str(SRC), SLOW_MARKS=str(marks), SHIPCAST_CACHE=str(tmp_path / "cache"),
               XDG_CACHE_HOME=str(tmp_path / "cache"))
    proc = subprocess.Popen([sys.executable, "-m", "shipcast", "sweep", str(sweep), "--out", str(tmp_path / "out"),
                             "--engine", engine, "--workers", str(workers), "--no-figures"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=_terminal_signals)
    t_end = time.monotonic() + 120
    while (len(list(marks.iterdir())) < workers) if not builtin else not _in_truth(proc.pid):
        if proc.poll() is not None or time.monotonic() > t_end:
            proc.kill()
            out, err = proc.communicate()
            pytest.fail(f"the sweep did not start its cases (rc {proc.returncode}): {err.decode()[-2000:]}")
        time.sleep(0.1)
    time.sleep(0.5)  # mid-update
    return proc, marks


@pytest.mark.parametrize("workers, builtin", [(1, False), (2, False), (1, True)])
def test_ctrl_c_ends_the_sweep_within_10_s_and_leaves_no_process(tmp_path, workers, builtin):
    proc, marks = start_sweep(tmp_path, workers, n_seeds=6, builtin=builtin)
    started = len(list(marks.iterdir()))
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C: the whole foreground group
    try:
        out, err = proc.communicate(timeout=SIGINT_BOUND_S + 20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("the sweep did not exit after Ctrl-C")
    elapsed = time.monotonic() - t0
    print(f"SIGINT with {workers} worker(s){' in-process' if builtin else ''}: exit after {elapsed:.2f} s")
    text = err.decode()
    assert proc.returncode == 130, text[-2000:]
    assert elapsed < SIGINT_BOUND_S, f"exit took {elapsed:.1f} s"
    assert "interrupted; rerun the same command" in text
    assert wait_gone(proc.pid, ORPHAN_BOUND_S) == []
    # queued cases were cancelled, not started after the interrupt
    assert len(list(marks.iterdir())) == started
    # nothing half-written: a case file for each case reported done, none for a case cut short
    n_done = int(re.search(r"\((\d+) cases done now\)", text).group(1))
    files = list((tmp_path / "out" / "results").glob("case-*.parquet"))
    assert len(files) == n_done
    assert all(set(pq.read_table(f, columns=["status"]).column("status").to_pylist()) == {"ok"} for f in files)
    if not builtin:
        assert n_done == 0  # each slow case needs ~1000 s


def test_the_fork_server_preload_exists():
    """The fork server ignores a preload that does not import: a renamed module would silently lose its
    parent-death signal."""
    import importlib.util

    from shipcast.testbench.campaign import lifeline

    assert importlib.util.find_spec(lifeline.PRELOAD) is not None


def test_sigkill_of_the_sweep_leaves_no_orphan(tmp_path):
    proc, _ = start_sweep(tmp_path, 2, n_seeds=4)
    helpers = [p for p in session_processes(proc.pid) if p != proc.pid]
    assert len(helpers) >= 3, helpers  # two workers and the fork server at least
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    left = wait_gone(proc.pid, ORPHAN_BOUND_S)
    print(f"SIGKILL: helpers gone after {time.monotonic() - t0:.2f} s")
    assert left == [], [Path(f"/proc/{p}/cmdline").read_bytes()[:200] for p in left]
