"""Peak memory of ``shipcast run`` against the truth duration, and of ``shipcast replay`` / ``shipcast stream``
against the length of a log.

Each duration runs in a fresh subprocess (``python -m shipcast run SCENARIO --duration D --no-figures``);
its peak resident set size comes from ``os.wait4`` (``ru_maxrss``, KiB on Linux).  A straight line
through the measured points gives the bytes per simulated hour; extrapolating to 24 h is done only from at
least three measured durations, and the fit's worst residual is printed beside it.

    PYTHONPATH=src python bench/bench_memory.py                       # default scenario, 900/1800/3600 s
    PYTHONPATH=src python bench/bench_memory.py --durations 600 1200 2400 --scenario dd963_hp_ss5_physics
    PYTHONPATH=/work/main/src python bench/bench_memory.py --label main   # the same on another checkout
    PYTHONPATH=src python bench/bench_memory.py --scenario s175_hp_jonswap --durations 3600 14400 86400  # a database vessel
    PYTHONPATH=src python bench/bench_memory.py --truth-only                 # the DD-963 truth stage alone

``--truth-only`` runs ``shipcast.testbench.run.runner.simulate_truth`` (the truth as ``shipcast run``
runs it: lazy excitation, only the sensor instants kept) instead of the whole pipeline.

    PYTHONPATH=src python bench/bench_memory.py --replay-rows 100000 1000000     # replay as a user runs it
    PYTHONPATH=src python bench/bench_memory.py --stream-rows 20000 80000        # stream: flat in the length

``--replay-rows`` writes a seeded 10-Hz log of two channels (roll and pitch, two independent narrow-band AR(2)
processes of 10-s period and 0.05 rad RMS) with each number of rows and measures the default ``shipcast
replay LOG --columns t=time,roll=R,pitch=P --no-figures`` on it: the default estimator beside the ``ar`` and
``zero`` baselines.  ``--stream-rows`` pipes the same log's lines into ``shipcast stream`` (default estimator)
and prints the peak at each length and their difference: a stream keeps no array of its length.  The bound
of both is 1 GB at 1M rows; the figures measured are in ``notes/``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def peak_rss(argv: list[str]) -> tuple[int, float, int]:
    """(peak RSS bytes, wall s, exit status) of one subprocess."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return usage.ru_maxrss * 1024, time.perf_counter() - t0, os.waitstatus_to_exitcode(status)


def write_motion_log(path: str, rows: int, *, seed: int = 7, dt_s: float = 0.1) -> None:
    """A CSV log ``time,R,P`` of ``rows`` samples every ``dt_s`` s: two independent AR(2) processes with poles at
    radius 0.995 and angle 2π·dt/10 s (a 10-s narrow-band motion), each scaled to 0.05 rad RMS."""
    rng = np.random.default_rng(seed)
    r, w = 0.995, 2 * np.pi * dt_s / 10.0
    a1, a2 = 2 * r * np.cos(w), -r * r
    burn = 2000
    e = rng.standard_normal((2, rows + burn))
    x = np.zeros_like(e)
    for i in range(2, e.shape[1]):  # a loop: rows ≤ a few million
        x[:, i] = a1 * x[:, i - 1] + a2 * x[:, i - 2] + e[:, i]
    x = x[:, burn:]
    x *= 0.05 / x.std(axis=1, keepdims=True)
    with open(path, "w") as fh:
        fh.write("time,R,P\n")
        np.savetxt(fh, np.column_stack([dt_s * np.arange(rows), x[0], x[1]]), fmt=["%.1f", "%.6g", "%.6g"],
                   delimiter=",")


def peak_rss_stdin(argv: list[str], stdin_path: str) -> tuple[int, float, int]:
    """(peak RSS bytes, wall s, exit status) of one subprocess reading ``stdin_path`` on its stdin."""
    t0 = time.perf_counter()
    with open(stdin_path, "rb") as fh:
        proc = subprocess.Popen(argv, stdin=fh, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
    return usage.ru_maxrss * 1024, time.perf_counter() - t0, os.waitstatus_to_exitcode(status)


def bench_logs(args) -> None:
    """Peak RSS of replay (``--replay-rows``) and stream (``--stream-rows``) at each log length."""
    with tempfile.TemporaryDirectory() as tmp:
        for kind, lengths in (("replay", args.replay_rows), ("stream", args.stream_rows)):
            peaks = []
            for rows in lengths or ():
                log = os.path.join(tmp, f"log{rows}.csv")
                write_motion_log(log, rows)
                if kind == "replay":
                    rss, wall, rc = peak_rss([sys.executable, "-m", "shipcast", "replay", log, "--columns",
                                              "t=time,roll=R,pitch=P", "--no-figures",
                                              "--out", os.path.join(tmp, f"r{rows}")])
                else:
                    rss, wall, rc = peak_rss_stdin([sys.executable, "-m", "shipcast", "stream", "--columns",
                                                    "t=time,roll=R,pitch=P", "--dt", "0.1s",
                                                    "--estimator", args.stream_estimator], log)
                peaks.append(rss)
                what = kind if kind == "replay" else f"stream ({args.stream_estimator})"
                print(f"{args.label}: {what} {rows:9d} rows x 2 channels  peak RSS {rss / 1e6:8.1f} MB  "
                      f"wall {wall:6.1f} s  exit {rc}", flush=True)
            if len(peaks) > 1:
                per_row = (peaks[-1] - peaks[0]) / (lengths[-1] - lengths[0])
                print(f"{args.label}: {kind} grows {per_row:.0f} B/row between {lengths[0]} and {lengths[-1]} rows",
                      flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="dd963_sry_ss5_model")
    ap.add_argument("--durations", type=float, nargs="+", default=[900.0, 1800.0, 3600.0])
    ap.add_argument("--label", default="this checkout")
    ap.add_argument("--truth-only", action="store_true", help="measure the truth stage alone")
    ap.add_argument("--replay-rows", type=int, nargs="+", help="measure shipcast replay on logs of these lengths")
    ap.add_argument("--stream-rows", type=int, nargs="+", help="measure shipcast stream on logs of these lengths")
    ap.add_argument("--stream-estimator", default="default", help="the estimator of the stream runs")
    args = ap.parse_args()
    if args.replay_rows or args.stream_rows:
        bench_logs(args)
        return
    if len(args.durations) < 3:
        ap.error("give at least three durations: the 24 h figure is extrapolated from a fit")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for d in args.durations:
            if args.truth_only:
                code = ("from shipcast.testbench.scenario.overrides import with_overrides\n"
                        "from shipcast.testbench.scenario.schema import load_scenario\n"
                        "from shipcast.testbench.run.runner import simulate_truth\n"
                        f"simulate_truth(with_overrides(load_scenario({args.scenario!r}), duration='{d:g}s'))")
                rss, wall, rc = peak_rss([sys.executable, "-c", code])
            else:
                argv = [sys.executable, "-m", "shipcast", "run", args.scenario, "--duration", f"{d:g}s",
                        "--no-figures", "--out", os.path.join(tmp, f"r{d:g}"), "--memory-budget", "100GB"]
                rss, wall, rc = peak_rss(argv)
                if rc != 0:  # an older checkout has no --memory-budget: retry without it
                    rss, wall, rc = peak_rss(argv[:-2])
            rows.append((d, rss, wall, rc))
            print(f"{args.label}{' truth only' if args.truth_only else ''}: {args.scenario} duration {d:8.0f} s  peak RSS {rss / 1e6:8.1f} MB  "
                  f"wall {wall:6.1f} s  exit {rc}", flush=True)
    d = np.array([r[0] for r in rows])
    m = np.array([r[1] for r in rows], float)
    slope, icpt = np.polyfit(d, m, 1)
    resid = np.max(np.abs(m - (slope * d + icpt)))
    print(f"{args.label}: fit peak = {icpt / 1e6:.0f} MB + {slope * 3600 / 1e6:.1f} MB per simulated hour "
          f"(worst residual {resid / 1e6:.1f} MB); extrapolated 24 h: {(icpt + slope * 86400) / 1e9:.2f} GB")


if __name__ == "__main__":
    main()
