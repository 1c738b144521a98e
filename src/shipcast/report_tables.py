"""The report's tables, recomputed, beside the printed values.

Each table is a function registered with :func:`register_table`; it returns a
:class:`Table`.  ``shipcast tables`` and ``docs/validation.md`` both print from here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["Row", "Table", "register_table", "all_tables"]


@dataclass(frozen=True)
class Row:
    label: str
    ours: tuple  # numbers (or complex numbers) in the table's printed units
    printed: tuple  # the report's numbers, same units; None where the report has none
    note: str = ""


@dataclass(frozen=True)
class Table:
    name: str  # e.g. "Table 4.1"
    title: str
    columns: tuple[str, ...]  # column headings of ``ours``/``printed``
    rows: tuple[Row, ...]
    units: str = ""
    conditions: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        def enc(v):
            if isinstance(v, complex):
                return [v.real, v.imag]
            return v
        return {
            "name": self.name, "title": self.title, "columns": list(self.columns), "units": self.units,
            "conditions": self.conditions, "notes": list(self.notes),
            "rows": [{"label": r.label, "ours": [enc(v) for v in r.ours], "printed": [enc(v) for v in r.printed],
                      "note": r.note} for r in self.rows],
        }


_REGISTRY: dict[str, Callable[[], Table]] = {}

#: modules that register tables when imported
_PROVIDERS = ("shipcast.models.dd963.tables", "shipcast.estimation.report.tables")


def register_table(name: str):
    def deco(fn: Callable[[], Table]):
        _REGISTRY[name] = fn
        return fn
    return deco


def all_tables() -> list[Table]:
    for mod in _PROVIDERS:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
    order = sorted(_REGISTRY, key=lambda s: tuple(int(p) if p.isdigit() else 0 for p in s.split()[-1].split(".")))
    return [_REGISTRY[k]() for k in order]
