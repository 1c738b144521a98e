"""Results on disk: ``summary.json`` and ``timeseries.npz``, written atomically.

Every file is written with :func:`shipcast.fs.atomic_write_bytes` (a unique temporary file in
the destination folder, then :func:`os.replace`): a reader (or a Ctrl-C) sees either the previous
complete file or the new complete one, never half a file.  :mod:`shipcast.io.resultset` makes the
pair (and the figures) one result set.

A run that was interrupted is still written, with ``"partial": true`` and the reason in the
summary and a ``partial`` flag inside the ``.npz``; :func:`read_summary` and
:func:`read_timeseries` give it back as it was written.
"""

from __future__ import annotations

import json
import logging
import math
import zipfile
import os  # noqa: F401  (tests patch os.replace through this module)
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.lib import format as npy

from ..fs import atomic_path, atomic_write_bytes
from .series_names import named_series

LOG = logging.getLogger(__name__)

__all__ = ["atomic_write_bytes", "write_summary", "write_timeseries", "read_summary", "read_timeseries",
           "result_summary", "write_result_timeseries", "SUMMARY_NAME", "TIMESERIES_NAME", "PROVENANCE_NAMES", "to_jsonable"]

SUMMARY_NAME = "summary.json"
TIMESERIES_NAME = "timeseries.npz"


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, paths and non-finite floats to plain JSON values.

    NaN and ±inf become ``null`` (JSON has no NaN), so the file is strict JSON.
    """
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, (str, int)):
        return obj
    return str(obj)


def write_summary(out_dir: str | Path, summary: Mapping[str, Any], *, partial: bool = False,
                  reason: str = "") -> Path:
    """Write ``out_dir/summary.json`` atomically.

    ``partial`` and ``reason`` are recorded as ``"partial"`` and ``"partial_reason"`` keys (they
    override keys of the same name in ``summary``).
    """
    doc = dict(summary)
    doc["partial"] = bool(partial)
    doc["partial_reason"] = reason if partial else ""
    text = json.dumps(to_jsonable(doc), indent=2, sort_keys=False, allow_nan=False) + "\n"
    path = atomic_write_bytes(Path(out_dir) / SUMMARY_NAME, text.encode("utf-8"))
    LOG.info("wrote %s%s", path, " (partial)" if partial else "")
    return path


#: scalar provenance arrays of ``timeseries.npz`` (equal to summary.json's ``config_hash`` and ``meta.seed``)
PROVENANCE_NAMES = ("config_hash", "seed")


def write_timeseries(out_dir: str | Path, arrays: Mapping[str, np.ndarray], *, partial: bool = False,
                     extra: Mapping[str, np.ndarray] | None = None,
                     provenance: Mapping[str, str | int] | None = None) -> Path:
    """Write ``out_dir/timeseries.npz`` atomically: one named array per signal, plus ``partial``.

    ``arrays`` must hold ``"t"``; every other array's first axis has the length of ``t``.
    ``extra`` holds arrays on other axes (the horizon grid ``curve.tau``, the prediction fan
    ``fan.*``), written as they are.  Names may contain dots (``"truth.roll"``).  ``provenance``
    (``{"config_hash": str, "seed": int}``) is stored as 0-d arrays of those names, so the file says
    which run it belongs to.
    """
    if "t" not in arrays:
        raise ValueError("write_timeseries: arrays must include the time vector 't'")
    raw_a = getattr(arrays, "raw", arrays.__getitem__)  # a spooled series is copied, not loaded
    raw_x = getattr(extra, "raw", extra.__getitem__) if extra else None
    n = _shape(raw_a("t"))[0]
    payload: dict[str, Any] = {}
    for name in arrays:
        a = _entry(raw_a(name))
        if len(a.shape) < 1 or a.shape[0] != n:
            raise ValueError(f"write_timeseries: array {name!r} has {a.shape[0] if a.shape else 0} rows, 't' has {n}")
        if name == "partial" or name in PROVENANCE_NAMES:
            raise ValueError(f"write_timeseries: {name!r} is a reserved name")
        payload[name] = a
    for name in (extra or {}):
        if name in payload or name == "partial" or name in PROVENANCE_NAMES:
            raise ValueError(f"write_timeseries: extra array {name!r} collides with a time series name")
        payload[name] = _entry(raw_x(name))
    payload["partial"] = np.array(bool(partial))
    for name, value in (provenance or {}).items():
        if name not in PROVENANCE_NAMES:
            raise ValueError(f"write_timeseries: unknown provenance {name!r}; known: {', '.join(PROVENANCE_NAMES)}")
        payload[name] = np.array(value)
    path = Path(out_dir) / TIMESERIES_NAME
    # streamed to the file one array at a time, each a member NAME.npy of a deflated zip (the layout of
    # np.savez_compressed, which needs every array in memory at once): a spooled series is copied piecewise
    with atomic_path(path) as tmp, open(tmp, "wb") as fh, \
            zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        for name, a in payload.items():
            with zf.open(name + ".npy", "w", force_zip64=True) as member:
                if hasattr(a, "write_npy"):
                    a.write_npy(member)
                else:
                    npy.write_array(member, a, allow_pickle=False)
    LOG.info("wrote %s (%d arrays, %d samples)%s", path, len(payload), n, " (partial)" if partial else "")
    return path


def _shape(a) -> tuple[int, ...]:
    return tuple(a.shape) if hasattr(a, "shape") else np.shape(a)


def _entry(a):
    """A spooled series as it is (it writes itself), anything else as an ndarray."""
    return a if hasattr(a, "write_npy") else np.asanyarray(a)


def result_summary(result: Any) -> dict[str, Any]:
    """``result.summary()`` with its ``arrays``: the file names of every series, made from the typed keys."""
    arrays, extra = named_series(result)
    return dict(result.summary(), arrays=sorted(arrays) + sorted(extra))


def write_result_timeseries(out_dir: str | Path, result: Any, *,
                            provenance: Mapping[str, str | int] | None = None) -> Path:
    """:func:`write_timeseries` of a run's Result, its series named from their typed keys."""
    arrays, extra = named_series(result)
    if "t" not in arrays:  # nothing simulated yet: an empty time axis, still a readable result set
        arrays = {"t": np.zeros(0)}
    return write_timeseries(out_dir, arrays, extra=extra, partial=result.partial, provenance=provenance)


def read_summary(path: str | Path) -> dict:
    """Read a ``summary.json`` (a folder or the file itself)."""
    p = Path(path)
    if p.is_dir():
        p = p / SUMMARY_NAME
    return json.loads(p.read_text(encoding="utf-8"))


def read_timeseries(path: str | Path) -> dict[str, np.ndarray]:
    """Read a ``timeseries.npz`` (a folder or the file itself) into a dict of arrays."""
    p = Path(path)
    if p.is_dir():
        p = p / TIMESERIES_NAME
    with np.load(p, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}
