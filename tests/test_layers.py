"""The package's layers, enforced: every import in src/shipcast, at module level or inside a function,
relative or absolute (and every ``importlib.import_module`` of a literal name), points down or sideways
within one layer, never up, and estimation and truth do not import each other.

The order (docs/architecture.md): the foundations (units, conventions, paths, fs, lazy, measures, report_tables,
the package root's version) → sea → hydro → linear (the LTI object and its linear recurrence) → models →
{estimation | truth} → vessel → testbench → io → viz → cli.  The package root's ``__init__`` is the public
facade: it names its API as strings and loads them on first use, so it sits on top with the command line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import shipcast

PKG = Path(shipcast.__file__).resolve().parent

#: rank of each top-level part of shipcast; a module may import only ranks ≤ its own
RANK = {
    "units": 0, "conventions": 0, "paths": 0, "fs": 0, "lazy": 0, "measures": 0, "report_tables": 0, "": 0,
    "sea": 1, "hydro": 2, "linear": 3, "models": 4, "estimation": 5, "truth": 5, "vessel": 6,
    "testbench": 7, "io": 8, "viz": 9, "cli": 10, "__main__": 10, "__init__": 10,
}
#: parts of one rank that must not import each other
SIBLINGS = {frozenset({"estimation", "truth"})}

#: edges allowed until another branch lands (file, imported module): each one is a known debt, not a design.
#: edges allowed although upward: none (a new entry needs a reason beside it).
KNOWN_DEBT: set[tuple[str, str]] = set()


def _module_name(path: Path) -> tuple[str, bool]:
    rel = path.relative_to(PKG).with_suffix("")
    parts = ["shipcast", *rel.parts]
    is_init = parts[-1] == "__init__"
    if is_init:
        parts = parts[:-1]
    return ".".join(parts), is_init


def _imports(path: Path):
    """(line, imported module) of every import in ``path``; ``from X import name`` counts name as a module when
    X is a package (``from .. import units``)."""
    mod, is_init = _module_name(path)
    pkg = mod if is_init else mod.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if node.module is None or _is_package(target):
                for a in node.names:  # from . import scores / from shipcast.testbench import runner
                    sub = f"{target}.{a.name}"
                    yield node.lineno, sub if _exists(sub) else target
            else:
                yield node.lineno, target
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module" and node.args \
                and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
            yield node.lineno, node.args[0].value


def _is_package(dotted: str) -> bool:
    return dotted.startswith("shipcast") and (PKG.parent / dotted.replace(".", "/") / "__init__.py").is_file()


def _exists(dotted: str) -> bool:
    p = PKG.parent / dotted.replace(".", "/")
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _part(dotted: str) -> str:
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_violations() -> list[str]:
    """Every forbidden edge in src/shipcast as 'file:line: importer -> imported (why)'."""
    out = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).as_posix()
        mod, _ = _module_name(path)
        me = _part(mod) if "/" in rel else Path(rel).stem
        for line, target in _imports(path):
            if target != "shipcast" and not target.startswith("shipcast."):
                continue
            them = _part(target)
            if me == them or (rel, target) in KNOWN_DEBT:
                continue
            if me not in RANK or them not in RANK:
                out.append(f"{rel}:{line}: {mod} -> {target} (a part the layer table does not know: add it to RANK)")
            elif RANK[them] > RANK[me]:
                out.append(f"{rel}:{line}: {mod} -> {target} (upward: {me} is below {them})")
            elif frozenset({me, them}) in SIBLINGS:
                out.append(f"{rel}:{line}: {mod} -> {target} (sideways: {me} and {them} do not import each other)")
    return out


def test_no_import_points_up_or_sideways():
    bad = layer_violations()
    assert not bad, "forbidden imports:\n" + "\n".join(bad)


#: the heavy stacks and the only parts that may import them: MuJoCo in the truth (and viz, which renders its
#: frames for the video), plotting and recording in viz
CONFINED = {"mujoco": {"truth", "viz"}, "matplotlib": {"viz"}, "rerun": {"viz"}}


def confinement_violations() -> list[str]:
    """Every import of MuJoCo, matplotlib or rerun outside the part that owns it, as 'file:line: module'."""
    out = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).as_posix()
        me = rel.split("/")[0] if "/" in rel else Path(rel).stem
        for line, target in _imports(path):
            top = target.split(".")[0]
            if top in CONFINED and me not in CONFINED[top]:
                out.append(f"{rel}:{line}: imports {target} (only {', '.join(sorted(CONFINED[top]))} may)")
    return out


def test_mujoco_and_plotting_stay_in_their_parts():
    """The math never imports MuJoCo, rerun or matplotlib: truth/ steps MuJoCo (viz/ renders it), viz/ plots."""
    bad = confinement_violations()
    assert not bad, "\n".join(bad)


def test_every_part_of_the_package_has_a_layer():
    parts = {p.stem if p.is_file() else p.name for p in PKG.iterdir()
             if (p.suffix == ".py" or (p / "__init__.py").is_file())}
    assert parts - set(RANK) == set()


@pytest.mark.parametrize("source, expected", [
    ("from ..io.results import write_summary\n", "upward: models is below io"),
    ("def f():\n    from shipcast.testbench.run import runner\n", "upward: models is below testbench"),
    ("import importlib\nimportlib.import_module('shipcast.cli.run')\n", "upward: models is below cli"),
])
def test_the_checker_sees_an_upward_import(tmp_path, monkeypatch, source, expected):
    """A planted upward import (relative, inside a function, by importlib) in a copy of models/ is reported
    with its file, line and edge."""
    fake = tmp_path / "shipcast"
    (fake / "models").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "models" / "__init__.py").write_text("")
    (fake / "models" / "planted.py").write_text(source)
    for sub in ("io", "testbench", "testbench/run", "cli"):
        (fake / sub).mkdir(parents=True, exist_ok=True)
        (fake / sub / "__init__.py").write_text("")
    (fake / "io" / "results.py").write_text("")
    (fake / "testbench" / "run" / "runner.py").write_text("")
    (fake / "cli" / "run.py").write_text("")
    monkeypatch.setattr(f"{__name__}.PKG", fake)
    bad = layer_violations()
    assert len(bad) == 1 and bad[0].startswith("models/planted.py:") and expected in bad[0], bad


def test_the_checker_sees_estimation_and_truth_importing_each_other(tmp_path, monkeypatch):
    fake = tmp_path / "shipcast"
    for sub in ("estimation", "truth"):
        (fake / sub).mkdir(parents=True)
        (fake / sub / "__init__.py").write_text("")
    (fake / "__init__.py").write_text("")
    (fake / "estimation" / "kf.py").write_text("from ..truth import record\n")
    (fake / "truth" / "record.py").write_text("")
    monkeypatch.setattr(f"{__name__}.PKG", fake)
    assert layer_violations() == ["estimation/kf.py:1: shipcast.estimation.kf -> shipcast.truth.record "
                                  "(sideways: estimation and truth do not import each other)"]
