"""Built-in estimators by name (``[estimator] kind``, ``--estimator``); ``register`` adds one.

``report-kf`` and ``oracle`` are built by the testbench (they need the run's design point or the truth's
model); every other name maps to a factory called with the run's ``params`` as keyword arguments.
"""

from __future__ import annotations

from typing import Any, Callable

from ..conventions import ShipcastError
from .report_kf import ReportKF

__all__ = ["BUILTINS", "register"]

#: name -> factory(**params)
BUILTINS: dict[str, Callable[..., Any]] = {
    "report-kf": ReportKF,
}


def register(name: str, factory: Callable[..., Any], *, replace: bool = False) -> None:
    """Register an estimator factory under ``name`` (a class, or any callable taking the params)."""
    if not isinstance(name, str) or not name or ":" in name:
        raise ShipcastError(f"estimator name must be a non-empty string without ':', got {name!r}")
    if name in BUILTINS and not replace:
        raise ShipcastError(f"estimator {name!r} is already registered (pass replace=True to replace it)")
    BUILTINS[name] = factory
