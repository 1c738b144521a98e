"""Vessel data: the DD-963 of the 1982 report (``dd963``) and frequency-domain databases.

Databases (``VesselDatabase``) come from MSS ``vessel`` .mat files (``load_mss_mat``), raw
ShipX/VERES ``.re1``/``.re8`` files (``load_veres``) and Capytaine NetCDF datasets
(``load_capytaine``, optional ``bem`` extra).  ``load_database(path)`` picks the loader
from the file suffix.  Conventions: ``shipcast.hydro.database``.
"""

from __future__ import annotations

from pathlib import Path

from .database import DOFS, ExtrapolationError, VesselDatabase, VesselDataError, dof_index
from .mss import load_mss_mat
from .veres import load_veres, read_veres_tf

__all__ = ["DOFS", "VesselDatabase", "VesselDataError", "ExtrapolationError", "dof_index",
           "load_mss_mat", "load_veres", "read_veres_tf", "load_capytaine", "load_database"]


def load_capytaine(path, *, name=None):
    """Capytaine NetCDF loader (imported lazily: needs the optional ``bem`` extra)."""
    from .capytaine_io import load_capytaine as _load

    return _load(path, name=name)


def load_database(path: str | Path) -> VesselDatabase:
    """Load ``path`` by suffix: ``.mat`` (MSS), ``.nc`` (Capytaine), ``.re1``/``.re8`` (VERES; the
    sibling ``.re1``, ``.re8`` and ``.hyd`` files of the same stem are used when present)."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf == ".mat":
        return load_mss_mat(p)
    if suf in (".nc", ".netcdf"):
        return load_capytaine(p)
    if suf in (".re1", ".re8"):
        sib = {s: p.with_suffix(s) for s in (".re1", ".re8", ".hyd")}
        have = {s: q for s, q in sib.items() if q.is_file()}
        if ".hyd" not in have:
            raise ValueError(f"{p.name}: a raw VERES database needs the .hyd file beside it for the mass properties")
        return load_veres(re1=have.get(".re1"), re8=have.get(".re8"), hyd=have[".hyd"])
    raise ValueError(f"unknown vessel database type {suf!r} for {p}; expected .mat, .nc, .re1 or .re8")
