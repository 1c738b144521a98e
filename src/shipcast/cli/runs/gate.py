"""Accuracy gates for your CI: run scenarios and check their ``[gates]`` bounds.

``shipcast gate SCENARIO... [--estimator KIND] [--junit FILE]`` runs each scenario (its truth, the
estimator, the scores) and checks the scenario's ``[gates]`` table: one line per gate with the measured
value, the bound and PASS or FAIL.  Exit status 0 when every gate passes, 1 when any fails, 2 for bad
input (a scenario without a ``[gates]`` table, a malformed table, a bad estimator) and for a run that could
not be gated (an estimator that exits, raises, hangs or returns invalid output: a JUnit ``<error>``).  ``--junit FILE``
writes JUnit XML, one testcase per gate, so a CI system shows each gate as a test.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace


def register(subparsers) -> None:
    p = subparsers.add_parser("gate", help="run scenarios and check their [gates] accuracy bounds (CI)",
                              description=__doc__.splitlines()[0],
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("scenarios", nargs="+", help="scenario TOML files (or shipped names) with a [gates] table")
    p.add_argument("--estimator", default=None, help="score this estimator instead of the scenario's")
    p.add_argument("--junit", default=None, metavar="FILE.xml", help="also write JUnit XML")
    p.add_argument("--engine", choices=("mujoco", "linear"), default="mujoco", help="truth engine")
    p.add_argument("--duration", default=None, help="override the truth duration (s), e.g. 900s")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from ...estimation.plugin_guard import printable
    from ...io.junit import write_junit
    from ...testbench.scoring.gates import gate_result, parse_gates
    from ...testbench.run.runner import Interrupted, run_scenario
    from ...testbench.scenario.schema import load_scenario
    from ...units import parse_duration

    scns = []
    for s in args.scenarios:  # all inputs checked before the first run
        scn = load_scenario(s)
        if not scn.gates:
            raise ValueError(f"{scn.source}: no [gates] table: nothing to check (see notes/gates.md)")
        if args.duration is not None:
            scn = replace(scn, truth=replace(scn.truth, duration_s=parse_duration(args.duration, name="--duration")))
        scns.append((scn, parse_gates(scn.gates, source=scn.source)))
    if args.junit:
        import os
        from pathlib import Path

        folder = Path(args.junit).resolve().parent
        if Path(args.junit).is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK):
            raise ValueError(f"--junit: {args.junit}: not a writable file path (its folder must exist and be writable)")
    if args.junit:  # until the gates are written: an error, so a run that dies (os._exit, a crash) is not green
        write_junit(args.junit, [], errors={"shipcast gate": "the gate run did not finish: the process ended "
                                                               "before it wrote the gates' results"})
    reports, errors = [], {}
    for scn, spec in scns:
        try:  # a run that cannot be gated (a plugin that exits, raises, hangs or returns nonsense) is an error
            r = run_scenario(scn, engine=args.engine, estimator=args.estimator,
                             estimator_params=dict(scn.estimator.params) if args.estimator else None)
        except Interrupted:  # Ctrl-C: nothing to gate
            raise KeyboardInterrupt from None
        except Exception as exc:  # noqa: BLE001 - recorded as the run's JUnit <error>, exit status 2
            suite = f"{scn.name}/{args.estimator or scn.estimator.kind}"
            errors[suite] = printable(f"{type(exc).__name__}: {exc}" if not isinstance(exc, ValueError) else exc)
            print(f"{printable(suite)}: ERROR {errors[suite]}", file=sys.stderr)
            continue
        rep = gate_result(spec, r)
        reports.append(rep)
        print(f"{printable(rep.suite)}:")
        for line in rep.lines():
            print(f"  {printable(line)}")
    if args.junit:
        write_junit(args.junit, reports, errors=errors)
    n_fail = sum(len(r.failed) for r in reports)
    n = sum(len(r.results) for r in reports)
    print(f"{n - n_fail} passed, {n_fail} failed, {len(errors)} errors", file=sys.stderr)
    return 2 if errors else 1 if n_fail else 0
