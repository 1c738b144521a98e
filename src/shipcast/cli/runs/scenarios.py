"""``shipcast scenarios``: the shipped scenarios by name, each with its one-line description."""

from __future__ import annotations

import json
import tomllib

from ... import paths


def _description(path) -> str:
    """The scenario file's ``description`` (empty if it has none or does not parse: ``shipcast run``
    reports a broken file with its own message)."""
    try:
        desc = tomllib.loads(path.read_text(encoding="utf-8")).get("description", "")
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return ""
    return " ".join(desc.split()) if isinstance(desc, str) else ""


def _run(args) -> int:
    shipped = paths.shipped_scenarios()
    rows = {name: {"description": _description(p), "path": str(p)} for name, p in shipped.items()}
    if args.json:
        print(json.dumps({"scenarios": rows, "folders": {
            "scenarios": str(paths.scenarios_dir()), "sweeps": str(paths.sweeps_dir()),
            "examples": str(paths.examples_dir())}}))
        return 0
    width = max((len(n) for n in rows), default=0)
    for name, row in rows.items():
        print(f"{name:<{width}s}  {row['description']}" + (f"\n{'':<{width}s}  {row['path']}" if args.paths else ""))
    print(f"\nrun one with `shipcast run NAME`; the files: {paths.scenarios_dir()}; sweeps: {paths.sweeps_dir()}; "
          f"examples to copy: {paths.examples_dir()}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("scenarios", help="list the shipped scenarios by name, each with its description")
    p.add_argument("--paths", action="store_true", help="also print each scenario's file")
    p.add_argument("--json", action="store_true", help='print {"scenarios": {NAME: {description, path}}, "folders": …}')
    p.set_defaults(func=_run)
