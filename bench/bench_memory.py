"""Peak memory of ``shipcast run`` against the truth duration (issue 11, item 5).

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="dd963_sry_ss5_model")
    ap.add_argument("--durations", type=float, nargs="+", default=[900.0, 1800.0, 3600.0])
    ap.add_argument("--label", default="this checkout")
    ap.add_argument("--truth-only", action="store_true", help="measure the truth stage alone")
    args = ap.parse_args()
    if len(args.durations) < 3:
        ap.error("give at least three durations: the 24 h figure is extrapolated from a fit")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for d in args.durations:
            if args.truth_only:
                code = ("from shipcast.testbench.scenario.schema import load_scenario, with_overrides\n"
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
