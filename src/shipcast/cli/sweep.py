"""Run a sweep of scenarios and tabulate the operability.

``shipcast sweep SWEEP.toml --out DIR [--workers N] [--ray auto|ADDRESS] [--json]`` runs every case of the
sweep file (a base scenario × speeds × headings × sea states × seeds × estimators; docs/scaling.md) on a
local process pool (default: one worker per CPU) or a Ray cluster, skips the cases whose results are
already in DIR (by config hash), and writes:

* ``DIR/results/case-<hash>.parquet``: the results table, one file per case (``shipcast.io.results_table``);
* ``DIR/runs/<hash>/summary.json``: each case's run folder;
* ``DIR/operability.csv``, ``DIR/operability_cells.csv`` and ``DIR/figures/*.png``: the operability
  against the sweep's ``[limits]`` and the polar diagrams per sea state.

``--json`` prints ``{"cases", "completed", "skipped", "failed", "table"}``: the counts of this invocation
and the path of the results table.  Ctrl-C stops the sweep (the finished cases keep their files; rerun to
go on) and exits with status 130.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

LOG = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="run a sweep (speed x heading x sea x seed) and tabulate operability",
                              description=__doc__.splitlines()[0])
    p.add_argument("sweep", help="sweep TOML file, or a shipped sweep's name (operability_example)")
    p.add_argument("--out", required=True, help="output folder (results table, run folders, operability)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the CPUs available); 1 runs in this process")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS",
                   help="run on Ray: 'auto' starts a local in-process cluster, else a cluster address "
                        "(needs pip install 'shipcast[ray]')")
    p.add_argument("--hulls", type=int, default=1,
                   help="run up to this many cases' truths as hulls of one MuJoCo model per task (default 1; "
                        "equal to the one-hull truth to round-off)")
    p.add_argument("--timeseries", action="store_true", help="also keep each case's timeseries.npz")
    p.add_argument("--no-figures", action="store_true", help="skip the polar PNGs")
    p.add_argument("--json", action="store_true", help="print the counts and the table path as JSON")
    p.set_defaults(func=main)


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def write_operability(sweep, out: Path, *, figures: bool = True) -> dict:
    """Operability CSVs (and figures) of the table in ``out``; returns {name: path} of what was written."""
    from ..io.results import atomic_write_bytes
    from ..io.results_table import read_results
    from ..testbench.operability import operability

    table = read_results(out)
    if table.num_rows == 0 or "ok" not in set(table.column("status").to_pylist()):
        return {}
    op = operability(table.to_pydict(), limits=sweep.limits, seas=sweep.seas)
    files = {"operability": atomic_write_bytes(out / "operability.csv", op.operability_csv().encode()),
             "cells": atomic_write_bytes(out / "operability_cells.csv", op.cells_csv().encode())}
    if figures:
        from ..viz.operability_figs import write_operability_figures

        for p in write_operability_figures(op, out / "figures"):
            files[p.stem] = p
    files["overall"] = op.overall
    return files


def main(args: argparse.Namespace) -> int:
    from ..io.results_table import TABLE_DIR, CaseWriter, case_status, clean_stale
    from ..testbench.sweep import load_sweep
    from ..testbench.sweep_runner import run_cases

    sweep = load_sweep(args.sweep)
    out = Path(args.out)
    workers = args.workers if args.workers is not None else _cpus()
    if workers < 1:
        raise ValueError(f"--workers must be ≥ 1, got {workers}")
    (out / TABLE_DIR).mkdir(parents=True, exist_ok=True)
    clean_stale(out)
    done = {h for h, s in case_status(out).items() if s == "ok"}  # failed cases run again
    sink = CaseWriter(out, sweep_name=sweep.name, timeseries=args.timeseries)
    n_todo = sum(c.config_hash not in done for c in sweep.cases)
    progress = [0]

    def on_outcome(o) -> None:
        progress[0] += 1
        if not args.json:
            tail = "" if o.status == "ok" else f"  FAILED: {o.error}"
            print(f"[{progress[0]}/{n_todo}] case {o.index} {o.config_hash} {o.status} ({o.seconds:.1f} s){tail}",
                  file=sys.stderr)

    counts = run_cases(sweep.cases, sink=sink, workers=workers, ray=args.ray, skip=done, on_outcome=on_outcome,
                        hulls=args.hulls)
    table_path = str(out / TABLE_DIR)
    written = {}
    if not counts.interrupted:
        written = write_operability(sweep, out, figures=not args.no_figures)
    doc = {"cases": counts.cases, "completed": counts.completed, "skipped": counts.skipped, "failed": counts.failed,
           "table": table_path}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"sweep {sweep.name}: {counts.cases} cases, {counts.completed} completed now, {counts.skipped} "
              f"skipped (already complete), {counts.failed} failed; table {table_path}")
        if "overall" in written:
            m, lo, hi = written["overall"]
            print(f"operability {100 * m:.1f} % (95 % CI over seeds [{100 * lo:.1f}, {100 * hi:.1f}]) -> "
                  f"{out / 'operability.csv'}")
    if counts.interrupted:
        print(f"shipcast sweep: interrupted; rerun the same command to go on ({counts.completed} cases done now)",
              file=sys.stderr)
        return 130
    return 1 if counts.failed else 0
