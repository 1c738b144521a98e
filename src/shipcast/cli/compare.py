"""Compare estimators on the same truth: paired differences with their sampling errors.

``shipcast compare SCENARIO... --estimators report-kf,ar,persistence[,module:Class] --out DIR [--json]``
simulates each scenario's truth once, runs every estimator on the same measurements, and writes per
scenario a table (``DIR/<scenario>_compare.md``) and a figure of normalised prediction error against
horizon (``DIR/<scenario>_prediction_error.png``), and ``DIR/compare.json``.  Each difference carries its
paired standard error: "A beats B" means diff < −2 se.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from .checks import param_value


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="compare estimators on the same truth, with paired standard errors",
                              description=__doc__.splitlines()[0],
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("scenarios", nargs="+", help="scenario TOML files or shipped names")
    p.add_argument("--estimators", default="report-kf,ar,persistence",
                   help="comma-separated estimators: built-in names or plugins 'module:Class' / 'file.py:Class'")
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


def _fmt(v: float, nd: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    return f"{v:.{nd}g}"


def table(comp) -> str:
    """The comparison as a Markdown table (SI; errors normalised by the RMS motion where so named)."""
    rows = comp.rows
    names = list(rows)
    first = next(iter(rows.values()))
    hs = list(first.prediction)
    dofs = list(first.estimation) or list(dict.fromkeys(d for per in first.prediction.values() for d in per))
    lines = [f"### {comp.name}", "", comp.description, "",
             f"Scored over t ≥ {comp.window['start_s']:g} s ({comp.window['n_samples']} samples), {comp.basis}", ""]
    est_dofs = list(first.estimation)  # none on a log scored against its own future
    hdr = ["estimator", "knows"] + [f"est RMS {d}" for d in est_dofs] + [f"pred {h:g}s {d}" for h in hs for d in dofs] \
        + [f"horizon {d} (s)" for d in dofs] + ["NEES (band)", "µs/sample"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    for n in names:
        r = rows[n]
        nees = "-" if r.nees is None else (f"{r.nees['mean']:.3g} [{r.nees['band'][0]:.3g}, {r.nees['band'][1]:.3g}]")
        cells = [n, ", ".join(r.knows) or "-"] + [_fmt(r.estimation.get(d, math.nan), 4) for d in est_dofs] \
            + [_fmt(r.prediction[h].get(d, math.nan)) for h in hs for d in dofs] + [_fmt(r.horizon_s[d]) for d in dofs] \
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
    from ..io.results import atomic_write_bytes, to_jsonable
    from ..testbench.campaign.compare import compare_scenario, comparison_to_dict
    from ..testbench.scenario.schema import load_scenario
    from ..units import parse_duration

    names = [e.strip() for e in args.estimators.split(",") if e.strip()]
    if not names:
        raise ValueError(f"--estimators: give at least one estimator, got {args.estimators!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"--estimators: {args.estimators!r} names an estimator twice")
    kinds, params = {}, {}
    for text in args.variant:
        name, kind, p = parse_variant(text)
        if name in names:
            raise ValueError(f"--variant {text!r}: the row name {name!r} is taken; give the variant its own name")
        names.append(name)
        kinds[name], params[name] = kind, p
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
            from ..viz.compare_figs import prediction_error_comparison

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
