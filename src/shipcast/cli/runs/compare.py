"""Compare estimators on the same truth: paired differences with their sampling errors.

``shipcast compare SCENARIO... --estimators report-kf,ar,persistence[,module:Class] --out DIR [--json]``
simulates each scenario's truth once, runs every estimator on the same measurements, and writes per
scenario a table (``DIR/<scenario>_compare.md``) and a figure of normalised prediction error against
horizon (``DIR/<scenario>_prediction_error.png``), and ``DIR/compare.json``.  Each difference carries its
paired standard error: "A beats B" means diff < −2 se.  Beside each normalised error, for an estimator that
gives a σ: the coverage of its 95 % band (the share of targets inside forecast ± 1.96 σ) ± its binomial SE,
marked ``!`` outside 0.90–0.98.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from ..checks import param_value


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="compare estimators on the same truth, with paired standard errors",
                              description=__doc__.splitlines()[0],
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("scenarios", nargs="*", help="scenario TOML files or shipped names (none with --log)")
    p.add_argument("--estimators", default=None,
                   help="comma-separated estimators: built-in names or plugins 'module:Class' / 'file.py:Class' "
                        f"(default {DEFAULT_ESTIMATORS}; with --log: {','.join(log_estimators())})")
    p.add_argument("--log", default=None, metavar="LOG",
                   help="compare on a recorded motion log (CSV or Parquet), scored against its own future, "
                        "instead of scenarios")
    p.add_argument("--columns", default=None, help="with --log: shipcast name=file column, with t for time")
    p.add_argument("--units", default=None, help="with --log: name=unit per column (default SI)")
    p.add_argument("--frames", default=None, help="with --log: name=shipcast|ned per channel, *=ned for all")
    p.add_argument("--horizons", default="2s,5s,10s", help="with --log: the scored horizons")
    p.add_argument("--inputs", default=None, metavar="NAME,…",
                   help="with --log: channels the identified and default rows take as exogenous inputs")
    p.add_argument("--score-from", default=None,
                   help="with --log: first forecast time scored (default: the first sample plus the longest "
                        "fit window of the estimators)")
    p.add_argument("--variant", action="append", default=[], metavar="NAME=KIND,KEY=VALUE,…",
                   help="one more row: estimator KIND with these params, named NAME (repeatable), e.g. "
                        "'adaptive-kf+fitted=adaptive-kf,forces=fitted'")
    p.add_argument("--out", default="out/compare", help="output folder")
    p.add_argument("--json", action="store_true", help="print the comparison as one JSON object (SI)")
    p.add_argument("--engine", choices=("mujoco", "linear"), default="mujoco", help="truth engine")
    p.add_argument("--duration", default=None, help="override every scenario's truth duration, e.g. 900s")
    p.add_argument("--seed", type=int, default=None, help="override every scenario's truth seed")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=main)


#: --estimators on scenarios when not given
DEFAULT_ESTIMATORS = "report-kf,ar,persistence"


def log_estimators() -> list[str]:
    """--estimators on a log when not given: the built-ins that need no vessel model (``default`` first where it
    is registered)."""
    from ...estimation.registry import BUILTINS

    return [n for n in ("default", "identified", "ar", "persistence", "zero") if n in BUILTINS]


def _fmt(v: float, nd: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    return f"{v:.{nd}g}"


def _coverage_cell(c) -> str:
    """A :class:`~shipcast.testbench.scoring.typed.CoverageScore` as ``0.951 ± 0.004`` (``!`` outside its range)."""
    if c is None:
        return "-"
    return f"{c.value:.3f} ± {c.se:.3f}{'' if c.in_range else ' !'}"


def table(comp) -> str:
    """The comparison as a Markdown table (SI; errors normalised by the RMS motion where so named), with the
    95 % band's coverage beside each normalised error where some estimator gives a σ."""
    rows = comp.rows
    names = list(rows)
    first = next(iter(rows.values()))
    hs = list(first.prediction)
    dofs = list(first.estimation) or list(dict.fromkeys(d for per in first.prediction.values() for d in per))
    lines = [f"### {comp.name}", "", comp.description, "",
             f"Scored over t ≥ {comp.window['start_s']:g} s ({comp.window['n_samples']} samples), {comp.basis}", ""]
    est_dofs = list(first.estimation)  # none on a log scored against its own future
    cov = any(r.coverage for r in rows.values())
    pred_hdr = [x for h in hs for d in dofs
                for x in ([f"pred {h:g}s {d}"] + ([f"cov95 {h:g}s {d}"] if cov else []))]
    hdr = ["estimator", "knows"] + [f"est RMS {d}" for d in est_dofs] + pred_hdr \
        + [f"horizon {d} (s)" for d in dofs] + ["NEES (band)", "µs/sample"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    for n in names:
        r = rows[n]
        nees = "-" if r.nees is None else (f"{r.nees['mean']:.3g} [{r.nees['band'][0]:.3g}, {r.nees['band'][1]:.3g}]")
        cells = [n, ", ".join(r.knows) or "-"] + [_fmt(r.estimation.get(d, math.nan), 4) for d in est_dofs] \
            + [x for h in hs for d in dofs
               for x in ([_fmt(r.prediction[h].get(d, math.nan))]
                         + ([_coverage_cell(r.coverage.get(h, {}).get(d))] if cov else []))] \
            + [_fmt(r.horizon_s[d]) for d in dofs] \
            + [nees, f"{r.cost_us_per_sample:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    ref = names[0]
    if len(names) > 1:
        lines += ["", f"Paired differences of normalised prediction error, X − {ref} (± paired SE; "
                      f"negative by more than 2 SE: X beats {ref}):", ""]
        hdr = ["estimator"] + [f"{h:g}s {d}" for h in hs for d in dofs]
        lines.append("| " + " | ".join(hdr) + " |")
        lines.append("|" + "---|" * len(hdr))
        for n in names[1:]:
            pe = comp.paired[n][ref]["prediction"]
            cells = [n]
            for h in hs:
                for d in dofs:
                    p = pe[h].get(d)
                    cells.append("-" if p is None else f"{p.diff:+.3f} ± {p.se:.3f}{' *' if abs(p.diff) > 2 * p.se else ''}")
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        lines.append("`*`: |diff| > 2 SE.")
    if cov:
        lines += ["", "cov95: the share of targets inside the forecast's 95 % band ± its binomial SE (from the "
                      "effective number of independent, overlapping forecasts); `!`: outside 0.90–0.98; "
                      "`-`: no σ."]
    return "\n".join(lines) + "\n"


def parse_variant(text: str) -> tuple[str, str, dict]:
    """``"NAME=KIND,KEY=VALUE,…"`` → (row name, estimator kind, params); numbers become numbers.

    >>> parse_variant("adaptive-kf+fitted=adaptive-kf,forces=fitted")
    ('adaptive-kf+fitted', 'adaptive-kf', {'forces': 'fitted'})
    """
    head, *items = [x.strip() for x in text.split(",")]
    name, sep, kind = (x.strip() for x in head.partition("="))
    if not sep or not name or not kind:
        raise ValueError(f"--variant {text!r}: expected NAME=KIND[,KEY=VALUE…], e.g. "
                         "'adaptive-kf+fitted=adaptive-kf,forces=fitted'")
    params = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise ValueError(f"--variant {text!r}: parameter {item!r} is not KEY=VALUE")
        params[k.strip()] = param_value(v.strip())
    return name, kind, params


def main(args: argparse.Namespace) -> int:
    from ...io.results import atomic_write_bytes, to_jsonable
    from ...testbench.campaign.compare import compare_scenario, comparison_to_dict
    from ...testbench.scenario.schema import load_scenario
    from ...units import parse_duration

    if args.log is not None and args.scenarios:
        raise ValueError(f"compare: give scenarios or --log, not both (got --log {args.log} and "
                         f"{' '.join(args.scenarios)})")
    if args.log is None and not args.scenarios:
        raise ValueError("compare: give at least one scenario, or --log LOG")
    if args.log is None:
        for opt in ("columns", "units", "frames", "score_from", "inputs"):
            if getattr(args, opt) is not None:
                raise ValueError(f"--{opt.replace('_', '-')} is for --log (a recorded log); scenarios set their own")
    text = args.estimators if args.estimators is not None else (
        ",".join(log_estimators()) if args.log is not None else DEFAULT_ESTIMATORS)
    names = [e.strip() for e in text.split(",") if e.strip()]
    if not names:
        raise ValueError(f"--estimators: give at least one estimator, got {text!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"--estimators: {text!r} names an estimator twice")
    kinds, params = {}, {}
    for text in args.variant:
        name, kind, p = parse_variant(text)
        if name in names:
            raise ValueError(f"--variant {text!r}: the row name {name!r} is taken; give the variant its own name")
        names.append(name)
        kinds[name], params[name] = kind, p
    if args.log is not None:
        return _main_log(args, names, kinds, params)
    scns = []
    for s in args.scenarios:  # every file is read and checked before any simulation starts
        scn = load_scenario(s)
        truth = scn.truth
        if args.duration is not None:
            truth = replace(truth, duration_s=parse_duration(args.duration, name="--duration"))
        if args.seed is not None:
            truth = replace(truth, seed=int(args.seed))
        scns.append(replace(scn, truth=truth))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    comps = []
    for scn in scns:
        comp = compare_scenario(scn, names, engine=args.engine, params=params, kinds=kinds)
        comps.append(comp)
        atomic_write_bytes(out / f"{scn.name}_compare.md", table(comp).encode())
        if not args.no_figures:
            from ...viz.compare_figs import prediction_error_comparison

            prediction_error_comparison(comp, out / f"{scn.name}_prediction_error.png")
        if not args.json:
            print(table(comp))
    obj = to_jsonable(comparison_to_dict(comps))
    atomic_write_bytes(out / "compare.json", json.dumps(obj, indent=2).encode())
    if args.json:
        json.dump(obj, sys.stdout, indent=2)
        print()
    else:
        print(f"results in {out}/")
    return 0


def _main_log(args: argparse.Namespace, names: list[str], kinds: dict, params: dict) -> int:
    """``compare --log``: every estimator replayed on one log (:func:`shipcast.testbench.replay.log_compare.compare_log`),
    the same table, figure and JSON as on scenarios (under ``"logs"``)."""
    from ...io.logs import LogError, read_log
    from ...io.results import atomic_write_bytes, to_jsonable
    from ...testbench.campaign.compare import comparison_to_dict
    from ...testbench.replay.log_compare import compare_log, plan_fit
    from ...testbench.replay.log_replay import horizons_on_clock, log_context
    from ...units import parse_duration
    from ..progress import ProgressReporter
    from ..data.replay import with_inputs

    if args.columns is None:
        raise LogError(f"{args.log}: --columns is needed with --log, e.g. t=time,roll=ROLL")
    if args.duration is not None:
        raise ValueError("--duration is for scenarios (a simulated truth); a log has its own")
    horizons = [parse_duration(h, name="--horizons") for h in args.horizons.split(",") if h.strip()]
    if not horizons:
        raise ValueError(f"--horizons: give at least one horizon, got {args.horizons!r}")
    log = read_log(args.log, columns=args.columns, units=args.units, frames=args.frames)
    horizons, moved = horizons_on_clock(log, horizons)
    if moved:
        print(f"shipcast compare: {moved}", file=sys.stderr)
    score_from = parse_duration(args.score_from, name="--score-from") if args.score_from is not None else None
    if args.inputs is not None:
        params = {n: with_inputs(kinds.get(n, n), params.get(n, {}), args.inputs) if kinds.get(n, n) in
                  ("identified", "default") else params.get(n, {}) for n in names}
    plan = plan_fit(log, names, params=params, kinds=kinds, score_from_s=score_from)
    if plan.note:
        print(f"shipcast compare: {plan.note}", file=sys.stderr)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    reporter = ProgressReporter(prefix="shipcast compare") if log.t.size >= 100_000 else None
    try:
        comp = compare_log(log, names, horizons_s=horizons, score_from_s=plan.score_from_s, params=plan.params,
                           kinds=kinds, ctx=log_context(log), progress=reporter,
                           rng_seed=0 if args.seed is None else int(args.seed))
    finally:
        if reporter is not None:
            reporter.close()
    stem = Path(args.log).stem
    atomic_write_bytes(out / f"{stem}_compare.md", table(comp).encode())
    if not args.no_figures:
        from ...viz.compare_figs import log_prediction_error_comparison

        log_prediction_error_comparison(comp, out / f"{stem}_prediction_error.png")
    obj = to_jsonable(comparison_to_dict([comp], key="logs"))
    atomic_write_bytes(out / "compare.json", json.dumps(obj, indent=2).encode())
    if args.json:
        json.dump(obj, sys.stdout, indent=2)
        print()
    else:
        print(table(comp))
        print(f"results in {out}/")
    return 0
