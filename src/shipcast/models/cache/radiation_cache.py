"""The Cummins truth's fitted radiation memory on disk, beside the filter models (:mod:`.model_cache`).

A database vessel's truth needs the retardation fits of its database (:func:`shipcast.hydro.radiation.
build_radiation_model`, ~2 s for the S-175) in every new process: with the filter model cached that fit was
the largest one-off cost of ``shipcast run`` (docs/validation_vessel.md, "Database vessels end to end").  An
entry is keyed like a filter model (:meth:`ModelCache.key`: the database's content, the options, shipcast's
version and the digest of the fitting sources, ``hydro/radiation.py`` among them) with ``kind`` =
``"cummins-radiation"`` in the options, so the two kinds never share a key; it holds every array of the
:class:`~shipcast.hydro.radiation.RadiationModel` and its SISO fits (no pickle), given back bit for bit.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Callable

import numpy as np

from ...hydro.database import VesselDatabase
from ...hydro.radiation import RadiationModel, SisoFit
from ...fs import atomic_write_bytes
from .model_cache import ModelCache


__all__ = ["cached_radiation_model"]

RADIATION_FORMAT = 2


def _store(path: Path, key: str, rad: RadiationModel) -> None:
    arrays = {"A_r": rad.A_r, "B_r": rad.B_r, "C_r": rad.C_r, "D_r": rad.D_r, "A_inf": rad.A_inf, "t": rad.t,
              "K": rad.K}
    fits = []
    for k, f in enumerate(rad.fits):
        arrays[f"fit{k}.A"], arrays[f"fit{k}.B"], arrays[f"fit{k}.C"] = f.A, f.B, f.C
        fits.append({"i": f.i, "j": f.j, "order": f.order, "fit_error": repr(float(f.fit_error)),
                     "stable": bool(f.stable), "passive": bool(f.passive), "D": repr(float(f.D)),
                     "errors_by_order": [[int(o), repr(float(e))] for o, e in f.errors_by_order.items()]})
    arrays["header"] = np.array(json.dumps({"key": key, "format": RADIATION_FORMAT, "fits": fits}))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _load(path: Path, key: str) -> RadiationModel:
    with np.load(path, allow_pickle=False) as z:
        header = json.loads(str(z["header"]))
        if header.get("key") != key or header.get("format") != RADIATION_FORMAT:
            raise ValueError(f"entry holds key {str(header.get('key'))[:12]}…, format {header.get('format')!r}")
        fits = tuple(SisoFit(i=int(f["i"]), j=int(f["j"]), A=z[f"fit{k}.A"], B=z[f"fit{k}.B"], C=z[f"fit{k}.C"],
                             order=int(f["order"]), fit_error=float(f["fit_error"]), stable=bool(f["stable"]),
                             passive=bool(f["passive"]), D=float(f["D"]),
                             errors_by_order={int(o): float(e) for o, e in f["errors_by_order"]})
                     for k, f in enumerate(header["fits"]))
        return RadiationModel(fits=fits, A_r=z["A_r"], B_r=z["B_r"], C_r=z["C_r"], D_r=z["D_r"], A_inf=z["A_inf"],
                              t=z["t"], K=z["K"])


def cached_radiation_model(db: VesselDatabase, build: Callable[[], RadiationModel], *, recipe: str,
                           cache: ModelCache | bool = True) -> RadiationModel:
    """The radiation model ``build()`` fits for ``db`` (its recipe named by ``recipe``: the caller's fitting
    function and options, with the digest of its source where the caller's code decides the fit, part of the
    key with the database's content and the fitting sources' digest), from
    ``cache`` (a :class:`ModelCache`, True = the default one, False = always fit) when an entry exists, else
    fitted and stored.  An unreadable entry is refitted and overwritten, with a warning."""
    if cache is False or cache is None:
        return build()
    store = cache if isinstance(cache, ModelCache) else ModelCache.default()
    key = store.key(db, {"kind": "cummins-radiation", "format": RADIATION_FORMAT, "recipe": recipe})
    return store.load_or_build(key, what="radiation", load=lambda p: _load(p, key), build=build,
                               store=lambda p, rad: _store(p, key, rad))
