"""The built-in estimators by name, and loading any estimator from a name, an import path or a file.

``BUILTINS`` maps a name (``[estimator] kind``) to a factory called with the run's ``params`` table as
keyword arguments.  :func:`register` adds one, as gymnasium's ``register(id, entry_point=...)`` lets a
user's class stand beside the built-in ones.  :func:`load` resolves a spec:

* a registered name: ``"report-kf"``, ``"ar"``, ``"persistence"``, ``"zero"`` … (``"oracle"`` is built by the
  testbench, which alone has the truth's model);
* ``"package.module:Class"``: a module importable from ``sys.path`` (an installed package, or a folder
  on ``PYTHONPATH``), through :func:`shipcast.estimation.protocol.load_estimator`;
* ``"path/to/file.py:Class"``: a plugin file anywhere, imported from its path (the folder need not be
  on ``sys.path``): the way a user points ``shipcast run --estimator`` at a file beside the scenario.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import re
import sys
from pathlib import Path
from typing import Any, Callable, Mapping

from .plugin_guard import GuardedEstimator, guarded_call, printable
from .protocol import EstimatorError, load_estimator

__all__ = ["BUILTINS", "register", "load", "import_file_module"]


class _Deferred:
    """A built-in's factory, imported when first called: the estimators' modules pull in statsmodels,
    filterpy and the report's model builders (~1 CPU-s of ``python -X importtime``), which a process that
    runs one estimator (``shipcast stream --estimator identified``) should not pay for the others."""

    __slots__ = ("path", "_factory")

    def __init__(self, path: str):
        self.path = path
        self._factory = None

    def resolve(self) -> Callable[..., Any]:
        if self._factory is None:
            mod, _, attr = self.path.partition(":")
            self._factory = getattr(importlib.import_module(mod), attr)
        return self._factory

    def __call__(self, **params):
        return self.resolve()(**params)

    def __repr__(self) -> str:
        return f"<built-in estimator {self.path}>"


#: name -> factory(**params) of the built-in estimators
BUILTINS: dict[str, Callable[..., Any]] = {
    "report-kf": _Deferred("shipcast.estimation.report.report_kf:ReportKF"),
    "adaptive-kf": _Deferred("shipcast.estimation.sea.estimator:make_adaptive_kf"),
    "ar": _Deferred("shipcast.estimation.baselines.estimators:ARPredictor"),
    "persistence": _Deferred("shipcast.estimation.baselines.estimators:PersistenceEstimator"),
    "zero": _Deferred("shipcast.estimation.baselines.estimators:ZeroEstimator"),
    "identified": _Deferred("shipcast.estimation.identify.identified:IdentifiedEstimator"),
    "long-ar": _Deferred("shipcast.estimation.baselines.long_ar:LongARPredictor"),
    "default": _Deferred("shipcast.estimation.baselines.combination:DefaultForecaster"),
}

_NAME = re.compile(r"^[a-z][a-z0-9_.-]*$")


def register(name: str, factory: Callable[..., Any], *, replace: bool = False) -> None:
    """Register ``factory`` (a class or a callable returning an estimator) under ``name``.

    ``name``: lower-case letters, digits, ``-``, ``_``, ``.`` (no ``:``, which marks an import path).
    Raises :class:`EstimatorError` for a bad name, a non-callable factory, or a name already taken
    (unless ``replace``).
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise EstimatorError(f"estimator name {name!r}: use lower-case letters, digits, '-', '_' or '.', "
                             "starting with a letter")
    if not callable(factory):
        raise EstimatorError(f"estimator {name!r}: the factory must be callable, got {type(factory).__name__}")
    current = BUILTINS.get(name)
    if isinstance(current, _Deferred) and current.resolve() is factory:
        return
    if name in BUILTINS and not replace and current is not factory:
        raise EstimatorError(f"estimator {name!r} is already registered ({BUILTINS[name]!r}); pass replace=True")
    BUILTINS[name] = factory


def import_file_module(path: str | Path):
    """Import a Python file as a module (named after the file and a hash of its resolved path, so two
    plugins called ``my_estimator.py`` in different folders do not collide).  Raises
    :class:`EstimatorError` naming the file when it is missing or fails to import."""
    p = Path(path).expanduser()
    if not p.is_file():
        raise EstimatorError(f"estimator file {str(path)!r}: no such file ({p.absolute()})")
    resolved = p.resolve()
    mod_name = f"shipcast_plugin_{resolved.stem}_{hashlib.sha1(str(resolved).encode()).hexdigest()[:8]}"
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, resolved)
    if spec is None or spec.loader is None:
        raise EstimatorError(f"estimator file {str(path)!r}: not an importable Python file")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod

    def execute() -> None:
        try:
            spec.loader.exec_module(mod)
        except Exception as exc:  # noqa: BLE001 - any failure inside a plugin file is the plugin's
            raise EstimatorError(f"estimator file {str(path)!r} cannot be imported: {type(exc).__name__}: "
                                 f"{printable(exc)}") from None

    try:  # an exit or a hang at import time too
        guarded_call(str(path), "import of the file", execute)
    except BaseException:
        del sys.modules[mod_name]
        raise
    return mod


def load(spec: str, params: Mapping[str, Any] | None = None):
    """An estimator instance from a registered name, ``"module:Class"`` or ``"file.py:Class"``,
    constructed with ``params``; every failure is one :class:`EstimatorError` line naming ``spec``.

    A plugin (an import path or a file, not a registered name) is imported and constructed behind
    :func:`shipcast.estimation.plugin_guard.guarded_call` and returned as a
    :class:`~shipcast.estimation.plugin_guard.GuardedEstimator`: its exits, exceptions, hangs, prints and
    invalid outputs become :class:`EstimatorError` lines."""
    if not isinstance(spec, str) or not spec:
        raise EstimatorError(f"estimator spec must be a non-empty string, got {spec!r}")
    if spec in BUILTINS:
        return load_estimator(spec, params, builtins=BUILTINS)
    return GuardedEstimator(guarded_call(spec, "loading", _load_plugin, spec, params), name=spec)


def _load_plugin(spec: str, params: Mapping[str, Any] | None):
    path, sep, attr = spec.rpartition(":")
    if sep and path.endswith(".py"):
        mod = import_file_module(path)
        if not hasattr(mod, attr):
            raise EstimatorError(f"estimator {spec!r}: file {path!r} has no attribute {attr!r}")
        return load_estimator(spec, params, builtins={spec: getattr(mod, attr)})
    return load_estimator(spec, params, builtins=BUILTINS)
