"""The package's layout: every package under src/shipcast holds a few modules, every module imports, the module
paths of the flat layout (named by docs, bench/, scenario files' ``module:Class`` specs and users' scripts) import
the modules that hold their code now, and the source files the caches hash are where their lists say."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import re
from pathlib import Path

import shipcast

PKG = Path(shipcast.__file__).resolve().parent

#: the most flat modules (besides ``__init__``) one package may hold: more, and it wants subpackages by subject
MAX_MODULES = 8


def _packages(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("__init__.py"))  # every package, nested ones too


def _flat_modules(pkg: Path) -> list[str]:
    return sorted(p.name for p in pkg.glob("*.py") if p.name != "__init__.py")


def layout_violations(root: Path) -> list[str]:
    """Each package under ``root`` with more than :data:`MAX_MODULES` flat modules, as 'package: n modules'."""
    return [f"{pkg.relative_to(root.parent).as_posix()}: {len(mods)} modules ({', '.join(mods)})"
            for pkg in _packages(root) if len(mods := _flat_modules(pkg)) > MAX_MODULES]


def test_no_package_holds_more_than_eight_modules_besides_its_init():
    bad = layout_violations(PKG)
    assert not bad, "packages to split by subject:\n" + "\n".join(bad)


def test_the_layout_check_sees_every_package(tmp_path):
    """A package nested two levels down with nine modules is reported, and eight are allowed."""
    deep = tmp_path / "shipcast" / "a" / "b"
    deep.mkdir(parents=True)
    for d in (tmp_path / "shipcast", tmp_path / "shipcast" / "a", deep):
        (d / "__init__.py").write_text("")
    for i in range(8):
        (deep / f"m{i}.py").write_text("")
    assert layout_violations(tmp_path / "shipcast") == []
    (deep / "m8.py").write_text("")
    bad = layout_violations(tmp_path / "shipcast")
    assert len(bad) == 1 and bad[0].startswith("shipcast/a/b: 9 modules"), bad


def test_every_module_imports():
    names = [m.name for m in pkgutil.walk_packages(shipcast.__path__, "shipcast.") if m.name != "shipcast.__main__"]
    assert len(names) > 100
    for name in names:
        importlib.import_module(name)
    for name in shipcast.__all__:
        assert getattr(shipcast, name) is not None, name


def _packages_with_old_paths() -> list[str]:
    """The packages that keep the module paths of their flat layout importable: those whose ``__init__``
    defines ``MOVED_MODULES`` (found in the source, so that collecting this file imports nothing)."""
    return [".".join(("shipcast", *pkg.relative_to(PKG).parts)) for pkg in _packages(PKG)
            if "\nMOVED_MODULES" in (pkg / "__init__.py").read_text(encoding="utf-8")]


def test_old_module_paths_import_the_new_modules():
    packages = _packages_with_old_paths()
    assert {"shipcast", "shipcast.estimation", "shipcast.hydro", "shipcast.models", "shipcast.truth",
            "shipcast.cli"} <= set(packages), packages
    for pkg in packages:
        moved = importlib.import_module(pkg).MOVED_MODULES
        assert moved, pkg
        for old, new in sorted(moved.items()):
            assert not (PKG.parent / (old.replace(".", "/") + ".py")).exists(), f"{old} is a file again: drop its alias"
            assert importlib.import_module(old) is importlib.import_module(new), (old, new)


def test_the_sources_the_caches_hash_exist():
    """Every package-relative ``*.py`` path written in src (the caches' source lists: a missing file would be
    hashed as 'missing', so a cache would not see its fitting code change) names a file of the package."""
    named = []
    for path in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and re.fullmatch(r"[a-z_0-9]+(/[a-z_0-9]+)*\.py", node.value):
                named.append((path.relative_to(PKG).as_posix(), node.value))
    assert len(named) >= 10, named  # the model cache's and the force-filter cache's lists, the radiation cache's
    missing = [f"{where}: {rel}" for where, rel in named if not (PKG / rel).is_file()]
    assert not missing, missing
