"""Run a sweep of scenarios and tabulate the operability.

``shipcast sweep SWEEP.toml --out DIR [--workers N] [--ray auto|ADDRESS] [--json]`` runs every case of the
sweep file (a base scenario × speeds × headings × sea states × seeds × estimators; notes/scaling.md) on a
local process pool (default: one worker per CPU) or a Ray cluster, skips the cases whose results are
already in DIR (by config hash), and writes:

* ``DIR/results/case-<hash>.parquet``: the results table, one file per case (``shipcast.io.results_table``);
* ``DIR/runs/<hash>/summary.json``: each case's run folder;
* ``DIR/operability.csv``, ``DIR/operability_cells.csv`` and ``DIR/figures/*.png``: the operability
  against the sweep's ``[limits]`` and the polar diagrams per sea state.

``--json`` prints ``{"cases", "completed", "skipped", "failed", "table"}``: the counts of this invocation
and the path of the results table.  Ctrl-C stops the sweep within seconds (queued cases are cancelled,
running ones stopped; the finished cases keep their files; rerun to go on) and exits with status 130.

Before any case is built the sweep's size is checked (``--max-cases``, default 100 000) and, before any
case runs, its size and simulated time are printed (with an estimate of the time left as cases finish).
DIR belongs to one sweep (``DIR/sweep.json``): a sweep file whose base, axes or overrides changed refuses
it unless ``--force-new``; the table and the operability are those of this sweep's cases only.  A damaged
case file is set aside (``….damaged``) and its case runs again.  ``--workers`` above the CPUs or the cases
to run is reduced to them, with a note.  Any case that fails (a plugin that exits, raises, hangs or
returns invalid output included) is recorded with its error and the exit status is 1.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path

LOG = logging.getLogger(__name__)
#: the default of --max-cases (shipcast.testbench.campaign.sweep.MAX_CASES, not imported here: --help stays fast)
MAX_CASES = 100_000


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="run a sweep (speed x heading x sea x seed) and tabulate operability",
                              description=__doc__.splitlines()[0])
    p.add_argument("sweep", help="sweep TOML file, or a shipped sweep's name (operability_example)")
    p.add_argument("--out", required=True, help="output folder (results table, run folders, operability)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: the CPUs available, at most the cases to run); 1 runs in "
                        "this process (a plugin estimator's cases in one worker process)")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS",
                   help="run on Ray: 'auto' starts a local in-process cluster, else a cluster address "
                        "(needs pip install 'shipcast[ray]')")
    p.add_argument("--hulls", type=int, default=1,
                   help="run up to this many cases' truths as hulls of one MuJoCo model per task (default 1; "
                        "equal to the one-hull truth to round-off)")
    p.add_argument("--engine", choices=("mujoco", "linear"), default="mujoco", help="truth engine of every case")
    p.add_argument("--max-cases", type=int, default=MAX_CASES,
                   help="refuse a sweep that expands to more cases than this (checked before building them)")
    p.add_argument("--force-new", action="store_true",
                   help="use --out even though it holds the cases of another sweep (other axes)")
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
    """Operability CSVs (and figures) of this sweep's cases in ``out`` (other files there are left out);
    returns {name: path} of what was written."""
    from ...io.results import atomic_write_bytes
    from ...io.results_table import read_results
    from ...testbench.campaign.operability import operability

    table = read_results(out, hashes=[c.config_hash for c in sweep.cases])
    if table.num_rows == 0 or "ok" not in set(table.column("status").to_pylist()):
        return {}
    op = operability(table.to_pydict(), limits=sweep.limits, seas=sweep.seas)
    files = {"operability": atomic_write_bytes(out / "operability.csv", op.operability_csv().encode()),
             "cells": atomic_write_bytes(out / "operability_cells.csv", op.cells_csv().encode())}
    if figures:
        from ...viz.operability_figs import write_operability_figures

        for p in write_operability_figures(op, out / "figures"):
            files[p.stem] = p
    files["overall"] = op.overall
    return files


def _duration(seconds: float) -> str:
    if not seconds < 1e12:
        return "unknown"
    h, rem = divmod(int(round(seconds)), 3600)
    return f"{h} h {rem // 60:02d} min" if h else f"{rem // 60} min {rem % 60:02d} s"


def _workers(requested: int | None, n_todo: int) -> int:
    """The worker count: the CPUs unless given; above the CPUs or the cases to run it is reduced, with a note."""
    cpus = _cpus()
    if requested is None:
        return max(1, min(cpus, n_todo))
    if isinstance(requested, bool) or requested < 1:
        raise ValueError(f"--workers must be an integer ≥ 1, got {requested}")
    n = max(1, min(requested, cpus, n_todo))
    if n < requested:
        print(f"shipcast sweep: note: --workers {requested} reduced to {n} (CPUs available {cpus}, cases to run "
              f"{n_todo})", file=sys.stderr)
    return n


def main(args: argparse.Namespace) -> int:
    from ...io.results_table import TABLE_DIR, CaseWriter, case_status, claim_folder, clean_stale
    from ...testbench.campaign.sweep import load_sweep
    from ...testbench.campaign.sweep_runner import run_cases

    if args.max_cases < 1:
        raise ValueError(f"--max-cases must be an integer ≥ 1, got {args.max_cases}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be an integer ≥ 1, got {args.workers}")
    sweep = load_sweep(args.sweep, max_cases=args.max_cases, engine=args.engine)
    out = Path(args.out)
    hashes = [c.config_hash for c in sweep.cases]
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    claim_folder(out, name=sweep.name, fingerprint=sweep.fingerprint, hashes=hashes, force_new=args.force_new)
    (out / TABLE_DIR).mkdir(exist_ok=True)
    clean_stale(out)
    done = {h for h, s in case_status(out, hashes).items() if s == "ok"}  # failed cases run again
    sink = CaseWriter(out, sweep_name=sweep.name, timeseries=args.timeseries)
    n_todo = sum(c.config_hash not in done for c in sweep.cases)
    workers = _workers(args.workers, n_todo) if args.ray is None else (args.workers or _cpus())
    sizes = " x ".join(f"{n} {k}" for k, n in sweep.shape.items())
    sim_s = sum(c.scenario.truth.duration_s for c in sweep.cases if c.config_hash not in done)
    print(f"sweep {sweep.name}: {len(sweep.cases)} cases ({sizes}), {n_todo} to run on {workers} worker"
          f"{'s' if workers > 1 else ''}, {_duration(sim_s)} of simulated time", file=sys.stderr)
    progress = [0]
    t_start = time.monotonic()

    def on_outcome(o) -> None:
        progress[0] += 1
        if not args.json:
            left = (time.monotonic() - t_start) / progress[0] * (n_todo - progress[0])
            tail = "" if o.status == "ok" else f"  FAILED: {o.error}"
            print(f"[{progress[0]}/{n_todo}] case {o.index} {o.config_hash} {o.status} ({o.seconds:.1f} s; about "
                  f"{_duration(left)} left){tail}", file=sys.stderr)

    counts = run_cases(sweep.cases, sink=sink, workers=workers, ray=args.ray, skip=done, on_outcome=on_outcome,
                       hulls=args.hulls, engine=args.engine)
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
