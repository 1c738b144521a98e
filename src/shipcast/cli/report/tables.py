"""``shipcast tables``: the report's tables recomputed, beside the printed values."""

from __future__ import annotations

import json
from pathlib import Path

from ...fs import ensure_folder
from ...report_tables import all_tables


def _fmt(v) -> str:
    if isinstance(v, complex):
        return f"{v.real:+.4f}{v.imag:+.4f}i"
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4f}"
    return str(v)


def _rel(o, p):
    try:
        if p is None or o is None or p == 0:
            return None
        return abs(o - p) / abs(p)
    except TypeError:
        return None


def render_text(table) -> str:
    lines = [f"{table.name}: {table.title}" + (f" ({table.conditions})" if table.conditions else "")]
    if table.units:
        lines.append(f"  units: {table.units}")
    head = "  ".join(f"{c + ' ours':>18s}  {c + ' printed':>18s}  {'diff':>6s}" for c in table.columns)
    lines.append(f"  {'':<22s}{head}")
    for r in table.rows:
        cells = []
        for o, p in zip(r.ours, r.printed):
            d = _rel(o, p)
            cells.append(f"{_fmt(o):>18s}  {_fmt(p):>18s}  {'' if d is None else f'{100 * d:5.2f}%':>6s}")
        lines.append(f"  {r.label:<22s}" + "  ".join(cells) + (f"   # {r.note}" if r.note else ""))
    for n in table.notes:
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def _run(args) -> int:
    if args.plots:
        ensure_folder(args.plots, name="--plots")  # before the tables are computed
    tables = all_tables()
    if args.plots:
        out = Path(args.plots)
        from ...viz.prediction_figs import write_table_plots  # matplotlib lives in viz only
        for path in write_table_plots(out):
            print(f"wrote {path}")
    if args.json:
        print(json.dumps({"tables": [t.to_dict() for t in tables]}))
    else:
        print("\n\n".join(render_text(t) for t in tables))
    return 0


def register(sub) -> None:
    p = sub.add_parser("tables", help="print the report's tables beside shipcast's recomputation",
                       description=__doc__.strip().replace("``", ""))
    p.add_argument("--json", action="store_true", help="one JSON object; complex numbers as [re, im]")
    p.add_argument("--plots", metavar="DIR", help="also write the figures (Figs 5.6, 5.7, 5.12-5.15, pole maps) to DIR")
    p.set_defaults(func=_run)
