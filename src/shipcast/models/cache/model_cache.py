"""An on-disk cache of database filter models, so that a run does not refit the forces every time.

A model is stored under a key, the sha256 of

* the database's **content**: every array and scalar of the loaded
  :class:`~shipcast.hydro.database.VesselDatabase` (:func:`database_digest`).  That is the content of the
  file(s) as shipcast reads them: it changes when a file changes, and also when a loader's conversion
  does, which a hash of the raw bytes would miss; two copies of one file share their models;
* the design point and build options (group, speed, heading, sea, fit options), canonically written;
* shipcast's version and a digest of the source of the modules that build the model (so an edit to the
  fitting code invalidates what it built before, even at the same version number).

Entries are ``<key>.npz`` files (no pickle: arrays, and one JSON header as a unicode array) under
``models`` under :func:`shipcast.fs.cache_root` (``$SHIPCAST_CACHE``, else ``$XDG_CACHE_HOME/shipcast``, else
``~/.cache/shipcast``), written atomically
(:func:`shipcast.fs.atomic_write_bytes`, among the foundations).  An entry that
cannot be read back, or whose header names another key, is rebuilt and overwritten, with a warning.
A hit gives the stored arrays, names, meta and fit report bit for bit.
"""

from __future__ import annotations

import enum
import hashlib
import io
import json
import logging
import math
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ... import __version__
from ...hydro.database import VesselDatabase
from ...fs import atomic_write_bytes, cache_root
from ...linear.statespace import StateSpace
from ..fit.fit_report import FitReport
from ..fit.rational_fit import ForceFit

LOG = logging.getLogger(__name__)

__all__ = ["ModelCache", "database_digest", "cache_dir", "CACHE_FORMAT"]

CACHE_FORMAT = 1
#: modules whose source decides what a build gives (relative to the shipcast package)
_BUILD_SOURCES = ("models/database/database_model.py", "models/database/force_fit.py",
                  "models/database/force_spectrum_fit.py", "models/database/motion_fit.py",
                  "models/fit/rational_fit.py", "models/database/directions.py",
                  "models/fit/fit_report.py", "models/cache/model_cache.py", "sea/shaping.py", "sea/spectra.py",
                  "sea/rational_spectrum.py",
                  "hydro/radiation.py", "hydro/database.py", "hydro/frequency_domain.py", "linear/statespace.py")
_ARRAY_FIELDS = ("freqs", "headings", "velocities", "mrb", "r_cg", "added_mass", "damping", "restoring",
                 "viscous_damping", "force_rao", "motion_rao")


def cache_dir() -> Path:
    """``models`` under :func:`shipcast.fs.cache_root` (``$SHIPCAST_CACHE``, else ``$XDG_CACHE_HOME/shipcast``,
    else ``~/.cache/shipcast``)."""
    return cache_root() / "models"


def sources_digest(rels, *extra: bytes) -> str:
    """SHA-256 over the package's source files ``rels`` (paths relative to the package, a missing one
    counted as such) and any ``extra`` bytes: the part of a cache key that changes with the fitting code."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parents[2]
    for rel in rels:
        p = pkg / rel
        h.update(rel.encode() + b"\0" + (p.read_bytes() if p.is_file() else b"missing"))
    for e in extra:
        h.update(e)
    return h.hexdigest()


def database_digest(db: VesselDatabase) -> str:
    """sha256 (hex) of the database's content: name, ρ, g, every array field (dtype, shape, bytes), ``main``."""
    h = hashlib.sha256()
    h.update(f"{db.name}\0{float(db.rho)!r}\0{float(db.g)!r}\0".encode())
    for k in _ARRAY_FIELDS:
        a = getattr(db, k)
        if a is None:
            h.update(f"{k}:none\0".encode())
            continue
        a = np.ascontiguousarray(a)
        h.update(f"{k}:{a.dtype.str}:{a.shape}\0".encode())
        h.update(a.tobytes())
    for k in sorted(db.main):
        v = np.asarray(db.main[k])
        h.update(f"main.{k}:{v.dtype.str}:{v.shape}\0".encode())
        h.update(np.ascontiguousarray(v).tobytes())
    return h.hexdigest()


def _source_digest() -> str:
    return sources_digest(_BUILD_SOURCES)


def _canon(v: Any) -> Any:
    """A JSON-able canonical form of an option value (floats by repr, enums by value)."""
    if isinstance(v, enum.Enum):
        return _canon(v.value)
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return [_canon(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _canon(x) for k, x in sorted(v.items())}
    if v is None or isinstance(v, str):
        return v
    raise TypeError(f"cannot key a model on option value {v!r} ({type(v).__name__})")


# ---------------------------------------------------------------------------------------------- meta codec
def _enc(v: Any) -> Any:
    """Meta values to JSON that keeps tuples, dicts, ints, floats (NaN/inf included) apart."""
    if isinstance(v, tuple):
        return {"__tuple__": [_enc(x) for x in v]}
    if isinstance(v, list):
        return [_enc(x) for x in v]
    if isinstance(v, Mapping):
        return {"__dict__": [[k, _enc(x)] for k, x in v.items()]}
    if isinstance(v, (np.floating, float)) and not isinstance(v, bool):
        f = float(v)
        return {"__float__": repr(f)} if not math.isfinite(f) else f
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _dec(v: Any) -> Any:
    if isinstance(v, dict):
        if "__tuple__" in v:
            return tuple(_dec(x) for x in v["__tuple__"])
        if "__dict__" in v:
            return {k: _dec(x) for k, x in v["__dict__"]}
        if "__float__" in v:
            return float(v["__float__"])
    if isinstance(v, list):
        return [_dec(x) for x in v]
    return v


class ModelCache:
    """Built models on disk under ``root`` (default :func:`cache_dir`).  ``hits``/``misses`` count this
    instance's look-ups."""

    def __init__(self, root: str | Path | None = None):
        self.root = Path(root) if root is not None else cache_dir()
        self.hits = 0
        self.misses = 0

    @classmethod
    def default(cls) -> "ModelCache":
        """A cache at :func:`cache_dir` (read from the environment at each call)."""
        return cls()

    def key(self, db: VesselDatabase, options: Mapping[str, Any]) -> str:
        """sha256 (hex) of the database content, the canonical options, shipcast's version and build sources."""
        doc = {"format": CACHE_FORMAT, "version": __version__, "sources": _source_digest(),
               "database": database_digest(db), "options": _canon(dict(options))}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def path(self, key: str) -> Path:
        return self.root / f"{key}.npz"

    def get_or_build(self, db: VesselDatabase, options: Mapping[str, Any],
                     build: Callable[..., tuple[StateSpace, FitReport]]) -> tuple[StateSpace, FitReport]:
        """The stored (model, report) of ``options`` if there is a readable entry, else ``build(db, **options)``,
        stored before it is returned."""
        key = self.key(db, options)
        return self.load_or_build(key, what="model", load=lambda p: self.load(p, key=key),
                                  build=lambda: build(db, **options),
                                  store=lambda p, out: self.store(p, key=key, model=out[0], report=out[1]))

    def load_or_build(self, key: str, *, what: str, load: Callable[[Path], Any], build: Callable[[], Any],
                      store: Callable[[Path, Any], Any]) -> Any:
        """The entry ``key``: ``load(path)`` if it is there and readable, else ``build()``, then ``store(path, it)``
        (a failed write is a warning, the built value is returned all the same).  An unreadable entry is rebuilt
        and overwritten, never trusted.  Counts ``hits`` and ``misses``; ``what`` names the entry in the log."""
        p = self.path(key)
        if p.is_file():
            try:
                out = load(p)
                self.hits += 1
                LOG.info("%s cache hit: %s", what, p)
                return out
            except Exception as exc:  # noqa: BLE001 (any unreadable entry is rebuilt, never trusted)
                LOG.warning("%s cache entry %s is unreadable (%s: %s); rebuilding it", what, p, type(exc).__name__, exc)
        self.misses += 1
        out = build()
        try:
            store(p, out)
        except OSError as exc:
            LOG.warning("could not write the %s cache entry %s (%s); continuing without it", what, p, exc)
        return out

    @staticmethod
    def store(path: Path, *, key: str, model: StateSpace, report: FitReport) -> Path:
        """Write one entry atomically."""
        fits = getattr(model, "_force_fits", ())
        header = {"key": key, "format": CACHE_FORMAT, "version": __version__,
                  "state_names": list(model.state_names), "output_names": list(model.output_names),
                  "output_units": list(model.output_units), "group": model.group,
                  "blocks": [[k, sl.start, sl.stop] for k, sl in model.blocks.items()],
                  "meta": _enc(dict(model.meta)), "report": _enc(report.to_dict()),
                  "fits": [{"dof": f.dof, "order": f.order, "omega_scale": f.omega_scale, "band": list(f.band),
                            "weighted_error": f.weighted_error, "max_rel_error": f.max_rel_error, "n_iter": f.n_iter,
                            "zero_at_origin": f.zero_at_origin} for f in fits]}
        arrays = {"A": model.A, "G": model.G, "W": model.W, "C": model.C, "header": np.array(json.dumps(header))}
        for k, f in enumerate(fits):
            arrays[f"fit{k}.num"], arrays[f"fit{k}.den"], arrays[f"fit{k}.poles"] = f.num, f.den, f.poles
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        return atomic_write_bytes(path, buf.getvalue())

    @staticmethod
    def load(path: Path, *, key: str) -> tuple[StateSpace, FitReport]:
        """Read one entry (ValueError if its header names another key or format)."""
        with np.load(path, allow_pickle=False) as z:
            header = json.loads(str(z["header"]))
            if header.get("key") != key or header.get("format") != CACHE_FORMAT:
                raise ValueError(f"entry holds key {str(header.get('key'))[:12]}…, format {header.get('format')!r}")
            model = StateSpace(A=z["A"], G=z["G"], W=z["W"], C=z["C"], state_names=header["state_names"],
                               output_names=header["output_names"], output_units=header["output_units"],
                               group=header["group"], blocks={k: slice(a, b) for k, a, b in header["blocks"]},
                               meta=_dec(header["meta"]))
            fits = tuple(ForceFit(dof=f["dof"], order=int(f["order"]), num=z[f"fit{k}.num"], den=z[f"fit{k}.den"],
                                  omega_scale=float(f["omega_scale"]), poles=z[f"fit{k}.poles"],
                                  band=tuple(float(x) for x in f["band"]), weighted_error=float(f["weighted_error"]),
                                  max_rel_error=float(f["max_rel_error"]), n_iter=int(f["n_iter"]),
                                  zero_at_origin=bool(f["zero_at_origin"])) for k, f in enumerate(header["fits"]))
        object.__setattr__(model, "_force_fits", fits)
        return model, FitReport.from_dict(_dec(header["report"]))
