"""Vessels by name or by file (anchor: gymnasium's ``register(id, entry_point)``).

``register("myship", factory)`` puts a user's vessel beside the built-in ones with no edit to the
library; ``factory`` is a zero-argument callable (a class) or a ``"module:Class"`` string.  ``vessel_from_file``
loads any database file :func:`shipcast.hydro.load_database` reads as a :class:`DatabaseVessel`.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Callable

from ..conventions import ShipcastError
from ..paths import model_file
from .base import Vessel
from .database import DatabaseVessel
from .dd963 import DD963Vessel

__all__ = ["register", "get_vessel", "vessel_from_file", "registered", "VesselLookupError"]


class VesselLookupError(ShipcastError):
    """An unknown vessel name or a vessel file that cannot be used."""


_REGISTRY: dict[str, Callable[[], Vessel] | str] = {
    "dd963": DD963Vessel,
    "s175": lambda: DatabaseVessel(model_file("s175", "s175.mat"), name="s175"),
}
_CACHE: dict[str, Vessel] = {}


def register(name: str, factory: Callable[[], Vessel] | str, *, replace: bool = False) -> None:
    """Register a vessel kind under ``name``: a zero-argument factory or a ``"module:Class"`` path."""
    if not isinstance(name, str) or not name.strip():
        raise VesselLookupError(f"vessel name must be a non-empty string, got {name!r}")
    if name in _REGISTRY and not replace:
        raise VesselLookupError(f"vessel {name!r} is already registered (pass replace=True to replace it)")
    _REGISTRY[name] = factory
    _CACHE.pop(name, None)


def registered() -> tuple[str, ...]:
    return tuple(sorted(_REGISTRY))


def get_vessel(name: str) -> Vessel:
    """The vessel registered as ``name`` (one instance per name, reused: its models and data are cached)."""
    if name in _CACHE:
        return _CACHE[name]
    if name not in _REGISTRY:
        raise VesselLookupError(f"unknown vessel {name!r}; known: {', '.join(registered())} "
                                "(or give [vessel] file = \"PATH\" for a database file)")
    factory = _REGISTRY[name]
    if isinstance(factory, str):
        mod, _, attr = factory.partition(":")
        try:
            factory = getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError) as exc:
            raise VesselLookupError(f"vessel {name!r}: cannot import {factory!r}: {exc}") from None
    v = factory()
    _CACHE[name] = v
    return v


def vessel_from_file(path: str | Path, *, strict: bool = False, wamit: dict[str, float] | None = None,
                     roll_damping_ratio: float | None = None, max_fit_error: float | None = None) -> Vessel:
    """A :class:`DatabaseVessel` of the database file ``path`` (loaded when first used); ``strict``: refuse a
    file with irregular frequencies instead of repairing them; ``wamit``: ``load_wamit``'s arguments for a
    WAMIT set that lacks scales or particulars (``[vessel.wamit]``); ``roll_damping_ratio``: external roll damping
    (-, a fraction of critical, ``[vessel] roll_damping_ratio``); ``max_fit_error``: the largest force-fit error its
    filter models accept (-, a fraction; ``[vessel] max_fit_error`` of a vessel file)."""
    p = Path(path)
    if not p.is_file():
        raise VesselLookupError(f"{p}: vessel file not found")
    key = f"file:{p.resolve()}" + (":strict" if strict else "") + (f":{sorted(wamit.items())}" if wamit else "")
    key += "" if roll_damping_ratio is None else f":roll{roll_damping_ratio!r}"
    key += "" if max_fit_error is None else f":fit{max_fit_error!r}"
    if key not in _CACHE:
        _CACHE[key] = DatabaseVessel(p, strict=strict, wamit=wamit, roll_damping_ratio=roll_damping_ratio,
                                     max_fit_error=max_fit_error)
    return _CACHE[key]
