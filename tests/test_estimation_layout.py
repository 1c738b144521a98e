"""The estimation package's layout: subpackages by subject with a few modules each, the public names of the
package, and the module paths of the flat layout (named by docs, scenario files' ``module:Class`` specs and users'
scripts) importing to the modules that hold their code now."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import pytest

import shipcast
import shipcast.estimation as E
from shipcast.estimation.protocol import load_estimator

ROOT = Path(E.__file__).parent


def _packages():
    yield ROOT
    for p in ROOT.rglob("__init__.py"):
        if p.parent != ROOT:
            yield p.parent


@pytest.mark.parametrize("pkg", list(_packages()), ids=lambda p: str(p.relative_to(ROOT.parent)))
def test_each_package_holds_at_most_eight_modules_besides_its_init(pkg):
    modules = sorted(p.name for p in pkg.glob("*.py") if p.name != "__init__.py")
    assert len(modules) <= 8, modules


def test_every_module_imports_and_the_public_names_resolve():
    for m in pkgutil.walk_packages(E.__path__, "shipcast.estimation."):
        importlib.import_module(m.name)
    for name in E.__all__:
        assert getattr(E, name) is not None, name
    for name in shipcast.__all__:
        assert getattr(shipcast, name) is not None, name


@pytest.mark.parametrize("old, new", sorted(E.MOVED_MODULES.items()))
def test_old_module_paths_import_the_new_modules(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_an_old_estimator_spec_still_loads():
    est = load_estimator("shipcast.estimation.adaptive:AdaptiveKF", {"window_s": 300.0})
    assert type(est).__module__ == "shipcast.estimation.sea.estimator" and est.config.window_s == 300.0
