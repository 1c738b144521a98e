"""Write the validation evidence as one Markdown file: a build artefact, not a committed page.

    .venv/bin/python bench/make_validation_doc.py --out site/validation-evidence.md
    .venv/bin/python bench/make_validation_doc.py --out site/validation-evidence.md --gates \\
        --bench "bench/bench_filter.py --steps 5000"

Always: every table of the report that shipcast recomputes (the registry behind ``shipcast tables``), each
printed value beside shipcast's and their relative difference.  ``--gates``: ``shipcast gate`` on every
shipped scenario that has a ``[gates]`` table (a simulated hour each), its output verbatim.  ``--bench CMD``
(repeatable): a benchmark script run as given, its output verbatim under the command line.  The header names
the machine, Python and the package versions, so that every figure comes with where it was measured.

The user guide's validation page (``docs/validation.md``) includes the report's tables by the same function,
:func:`tables_markdown`, at every docs build.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, complex):
        return f"{v.real:.4f} {'+' if v.imag >= 0 else '−'} {abs(v.imag):.4f}i"
    if isinstance(v, float):
        return f"{v:.5g}"
    return str(v)


def _diff(o, p) -> str:
    try:
        if o is None or p is None or p == 0:
            return ""
        return f"{100 * abs(o - p) / abs(p):.2f} %"
    except TypeError:
        return ""


def table_markdown(t, level: int = 3) -> str:
    """One report table (a :mod:`shipcast.report_tables` table) as Markdown: ours, printed, difference."""
    out = [f"{'#' * level} {t.name}: {t.title}", ""]
    if t.conditions:
        out += [f"Conditions: {t.conditions}." + (f" Units: {t.units}." if t.units else ""), ""]
    head = ["row"]
    for c in t.columns:
        head += [f"{c} (shipcast)", f"{c} (printed)", "diff"]
    head.append("note")
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    for r in t.rows:
        cells = [r.label]
        for o, p in zip(r.ours, r.printed):
            cells += [_fmt(o), _fmt(p), _diff(o, p)]
        cells.append(r.note)
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    for n in t.notes:
        out += ["", f"*{n}*"]
    return "\n".join(out)


def tables_markdown(level: int = 3) -> str:
    """Every reproduced report table, recomputed now."""
    from shipcast.report_tables import all_tables

    parts = ["Printed values are from Triantafyllou, Bodson & Athans (1982), MIT LIDS-R-1220. "
             "`diff` is |shipcast − printed| / |printed|.", ""]
    for t in all_tables():
        parts += [table_markdown(t, level), ""]
    return "\n".join(parts)


def machine() -> str:
    """The kind of machine, for the figures measured on it."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = []
    for mod in ("shipcast", "numpy", "scipy", "mujoco"):
        try:
            versions.append(f"{mod} {__import__(mod).__version__}")
        except (ImportError, AttributeError):
            continue
    return (f"{platform.system()} {platform.machine()}, {os.cpu_count()} logical CPUs ({cpu}); "
            f"Python {platform.python_version()}; " + ", ".join(versions))


def _scenarios_dir() -> Path:
    """The shipped scenarios' folder, from the module of the public ``shipcast.load_scenario``."""
    import importlib

    import shipcast

    module = importlib.import_module(shipcast.load_scenario.__module__)
    finder = getattr(module, "scenarios_dir", None) or importlib.import_module("shipcast.paths").scenarios_dir
    return finder()


def _gated_scenarios() -> list[Path]:
    out = []
    for p in sorted(_scenarios_dir().glob("*.toml")):
        if "gates" in tomllib.loads(p.read_text(encoding="utf-8")):
            out.append(p)
    return out


def _run(cmd: list[str]) -> tuple[int, str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    return proc.returncode, (proc.stdout + proc.stderr).strip()


def gates_markdown() -> str:
    parts = ["Each shipped scenario with a `[gates]` table, run and judged by `shipcast gate` "
             "(exit status 1 when a gate fails).", ""]
    for p in _gated_scenarios():
        rc, text = _run([sys.executable, "-m", "shipcast", "gate", p.stem])
        parts += [f"### `shipcast gate {p.stem}` (exit {rc})", "", "```text", text, "```", ""]
    return "\n".join(parts)


def bench_markdown(commands: list[str]) -> str:
    parts = []
    for command in commands:
        argv = shlex.split(command)
        if argv and argv[0].endswith(".py"):
            argv = [sys.executable, *argv]
        rc, text = _run(argv)
        parts += [f"### `{command}` (exit {rc})", "", "```text", text, "```", ""]
    return "\n".join(parts)


def document(*, gates: bool, bench: list[str]) -> str:
    line = " ".join(shlex.quote(a) for a in sys.argv[1:])
    parts = ["# Validation evidence", "",
             f"Written by `python bench/make_validation_doc.py {line}`.", "",
             f"Machine: {machine()}.", "",
             "## The report's tables beside shipcast's", "", tables_markdown()]
    if gates:
        parts += ["## Accuracy gates", "", gates_markdown()]
    if bench:
        parts += ["## Benchmarks", "", "Timings are of this machine, under whatever else it ran at the time.", "",
                  bench_markdown(bench)]
    return "\n".join(parts).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the Markdown file to write (e.g. site/validation-evidence.md)")
    ap.add_argument("--gates", action="store_true", help="also run `shipcast gate` on every gated shipped scenario")
    ap.add_argument("--bench", action="append", default=[], metavar="CMD",
                    help="also run this benchmark command (repeatable), e.g. 'bench/bench_filter.py --steps 5000'")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if out.exists() and out.is_dir():
        print(f"make_validation_doc: error: --out {out}: is a folder", file=sys.stderr)
        return 2
    text = document(gates=args.gates, bench=args.bench)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
