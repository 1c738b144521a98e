"""Names of a package imported on first use (PEP 562), and old module paths that still import.

Why lazy: a process that runs one estimator (``shipcast stream --estimator identified``) should not import the
others' modules (filterpy, statsmodels, scipy.stats and the covariance analyses cost ~0.5–1 CPU-s of start-up,
``python -X importtime``).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from typing import Callable, Mapping

__all__ = ["lazy_exports", "install_module_aliases"]


def lazy_exports(package: str, table: Mapping[str, str], namespace: dict) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for ``package`` whose names ``table`` maps to the submodule (relative to
    ``package``) that defines them; a name is imported on first use and then cached in ``namespace``."""

    def __getattr__(name: str):
        try:
            sub = table[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(f"{package}.{sub}"), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(table))

    return __getattr__, __dir__


class _AliasLoader(importlib.abc.Loader):
    def __init__(self, target: str):
        self.target = target

    def create_module(self, spec):
        return importlib.import_module(self.target)

    def exec_module(self, module) -> None:  # the target module is already executed
        return None


class _AliasFinder(importlib.abc.MetaPathFinder):
    def __init__(self, aliases: Mapping[str, str]):
        self.aliases = dict(aliases)

    def find_spec(self, fullname, path=None, target=None):
        new = self.aliases.get(fullname)
        if new is None:
            return None
        return importlib.util.spec_from_loader(fullname, _AliasLoader(new))


def install_module_aliases(aliases: Mapping[str, str]) -> None:
    """Make each old module path in ``aliases`` (full dotted name → the module that now holds its code)
    importable: ``import old`` gives the new module itself (one module object, so classes and caches are
    shared).  For the module paths that docs, scenario files and users' scripts name."""
    for finder in sys.meta_path:
        if isinstance(finder, _AliasFinder):
            finder.aliases.update(aliases)
            return
    sys.meta_path.append(_AliasFinder(aliases))
