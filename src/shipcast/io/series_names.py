"""The names of a run's series in ``timeseries.npz`` and ``summary.json``: made here, and only here.

The testbench keys every series by a typed :class:`~shipcast.testbench.run.series.SeriesKey`; the file names
(``truth.roll``, ``pred.roll.2s``, ``pred_sigma.deck.vertical.5s``, ``curve.empirical.heave``,
``fan.pitch.mean`` …, listed as patterns in :data:`shipcast.testbench.run.result.TIMESERIES_PATTERNS`) are
built by :func:`series_name` and read back by :func:`parse_series_name`, its inverse on every name a run
writes.  :func:`named_series` is the read-only name view of a Result that the writers and viz use.
"""

from __future__ import annotations

import re
from types import MappingProxyType
from typing import Any, Iterable, Mapping

import numpy as np

from ..conventions import horizon_label
from ..testbench.run.series import FAN_PARTS, SeriesKey

__all__ = ["series_name", "parse_series_name", "named_series", "series_names", "replay_file_arrays",
           "NamedSeries"]

#: names a result set reserves for its provenance and flag (never a series)
RESERVED = ("partial", "config_hash", "seed")



_FIXED = {"t": "t", "nees": "nees", "curve_tau": "curve.tau", "fan_t": "fan.t", "fan_t0": "fan.t0"}
_FIXED_BACK = {v: k for k, v in _FIXED.items()}
_PRED = re.compile(r"(pred|pred_sigma)\.(.+?)\.([0-9]+(?:\.[0-9]+)?(?:e[-+]?[0-9]+)?)s")
_DOTTED = re.compile(r"(truth|meas|est|sigma)\.(.+)")
_CURVE = re.compile(r"curve\.(empirical|theory)\.(.+)")
_FAN = re.compile(r"fan\.(.+)\.(" + "|".join(FAN_PARTS) + r")")
_TRUTH_AUX = re.compile(r"(pose|hull|components)\..+")


def series_name(key: SeriesKey) -> str:
    """The file name of the series ``key`` (the one place such names are made)."""
    k = key.kind
    if k in _FIXED:
        return _FIXED[k]
    if k in ("truth", "meas", "est", "sigma"):
        return f"{k}.{key.name}"
    if k in ("pred", "pred_sigma"):
        return f"{k}.{key.name}.{horizon_label(key.horizon_s)}"
    if k in ("curve_empirical", "curve_theory"):
        return f"curve.{k[len('curve_'):]}.{key.name}"
    if k == "fan":
        return f"fan.{key.name}.{key.part}"
    return str(key.name)  # "estimator" / "truth_aux": named by the estimator or the truth itself


def parse_series_name(name: str) -> SeriesKey:
    """The :class:`SeriesKey` of a file name; ``series_name(parse_series_name(n)) == n`` for every name a run
    writes.  A reserved name (``partial``, ``config_hash``, ``seed``) or an empty one is a ValueError."""
    if not isinstance(name, str) or not name or name in RESERVED:
        raise ValueError(f"parse_series_name: {name!r} is not the name of a series")
    if name in _FIXED_BACK:
        return SeriesKey(_FIXED_BACK[name])
    m = _PRED.fullmatch(name)
    if m:
        return SeriesKey(m[1], m[2], horizon_s=float(m[3]))
    m = _CURVE.fullmatch(name)
    if m:
        return SeriesKey(f"curve_{m[1]}", m[2])
    m = _FAN.fullmatch(name)
    if m:
        return SeriesKey("fan", m[1], part=m[2])
    m = _DOTTED.fullmatch(name)
    if m:
        return SeriesKey(m[1], m[2])
    if _TRUTH_AUX.fullmatch(name):
        return SeriesKey("truth_aux", name)
    return SeriesKey("estimator", name)


def series_names(keys: Iterable[SeriesKey]) -> list[str]:
    """The sorted file names of ``keys``; two keys with one name are a ValueError naming both."""
    seen: dict[str, SeriesKey] = {}
    for key in keys:
        n = series_name(key)
        if n in seen and seen[n] != key:
            raise ValueError(f"series {seen[n]} and {key} would both be written as {n!r}")
        if n in RESERVED:
            raise ValueError(f"series {key} would be written under the reserved name {n!r}")
        seen[n] = key
    return sorted(seen)


class NamedSeries(Mapping):
    """A read-only view of a Result's store by file name: ``view[name]`` is the series (loaded from disk for a
    spooled store), :meth:`raw` the store's own entry (a :class:`~shipcast.io.spool.SpooledArray` is copied
    into the file without being loaded)."""

    def __init__(self, store: Mapping, keys: dict[str, SeriesKey]):
        self._store, self._keys = store, keys

    def __getitem__(self, name: str) -> np.ndarray:
        return self._store[self._keys[name]]

    def raw(self, name: str):
        raw = getattr(self._store, "raw", None)
        return raw(self._keys[name]) if raw is not None else self._store[self._keys[name]]

    def __iter__(self):
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)

    def __contains__(self, name) -> bool:
        return name in self._keys


def named_series(result: Any) -> tuple[Mapping[str, np.ndarray], Mapping[str, np.ndarray]]:
    """(arrays on ``t``, arrays on other axes) of ``result`` by file name, read-only.

    A :class:`~shipcast.testbench.run.result.Result` is named from its typed store (:class:`NamedSeries`); an
    object that already carries named ``arrays`` / ``extra`` mappings (a test's stand-in) is passed through.
    """
    store = getattr(result, "store", None)
    if store is None:
        return MappingProxyType(dict(result.arrays)), MappingProxyType(dict(getattr(result, "extra", {}) or {}))
    series_names(store)  # refuses two keys with one name
    on_t = {series_name(k): k for k in store if k.on_t}
    other = {series_name(k): k for k in store if not k.on_t}
    return NamedSeries(store, on_t), NamedSeries(store, other)


def replay_file_arrays(res: Any) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(arrays on t, extra arrays) of ``shipcast replay``'s ``timeseries.npz`` for a measured log
    (:class:`~shipcast.testbench.replay.log_replay.ReplayResult`), in that file's own documented layout
    (notes/measured_motions.md): ``meas.<ch>``, ``est.<ch>``, ``est.<ch>.sigma``, and the forecast *at its
    issue time* ``pred.<ch>.<H>`` / ``pred.<ch>.<H>.sigma``, ``nis``; ``curve.tau``, ``curve.<ch>``."""
    arr: dict[str, np.ndarray] = {"t": res.t, "nis": res.nis}
    for j, c in enumerate(res.channels):
        arr[f"meas.{c}"] = res.z[:, j]
        arr[f"est.{c}"] = res.est[:, j]
        arr[f"est.{c}.sigma"] = res.est_sigma[:, j]
        for h, hs in enumerate(res.horizons_s):
            arr[f"pred.{c}.{horizon_label(hs)}"] = res.pred[:, h, j]
            arr[f"pred.{c}.{horizon_label(hs)}.sigma"] = res.pred_sigma[:, h, j]
    extra = {"curve.tau": res.curve_tau}
    for j, c in enumerate(res.channels):
        extra[f"curve.{c}"] = res.curve[:, j]
    return arr, extra
