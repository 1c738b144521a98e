"""Which loader reads which vessel file, and what a file that shipcast cannot use is.

``load_database(path)`` dispatches by suffix:

* ``.mat``: an MSS ``vessel`` struct, ShipX- or WAMIT-derived (``mss.load_mss_mat``);
* ``.nc``: a Capytaine NetCDF dataset (``capytaine_io.load_capytaine``; xarray from the ``bem`` extra);
* ``.re1``/``.re8``: raw ShipX/VERES transfer functions, with the ``.hyd`` beside them (``veres.load_veres``);
* ``.1``, ``.2``, ``.3``, ``.hst``, ``.frc``, ``.gdf``: a WAMIT output set, by its stem (``wamit.load_wamit``);
* ``.toml``: a vessel file, ``[vessel] file`` and what a WAMIT set lacks in ``[vessel.wamit]``
  (``wamit.load_vessel_file``).

Any other file raises ``UnusableVesselFile``: one line saying what the file is (when the
suffix is a known one, e.g. VERES's ``.hyd``) and which file of the same set to pass instead.
"""

from __future__ import annotations

from pathlib import Path

from .capytaine_io import load_capytaine
from ..database import VesselDatabase, VesselDataError
from ..external.roll_damping import with_roll_damping
from .mss import load_mss_mat
from .veres import load_veres
from .wamit import WAMIT_SUFFIXES, load_vessel_file, load_wamit

__all__ = ["load_database", "load_capytaine", "UnusableVesselFile", "DATABASE_SUFFIXES"]

DATABASE_SUFFIXES = (".mat", ".nc", ".netcdf", ".re1", ".re8", ".toml") + WAMIT_SUFFIXES

#: suffix -> (what the file is, which files of its set shipcast reads instead)
_KNOWN = {
    ".hyd": ("a VERES data-check file (mass properties and hydrostatics), not a hydrodynamic database",
             (".mat", ".re1", ".re8")),
    ".re7": ("a VERES added-mass and damping file, which shipcast does not read", (".mat", ".re1", ".re8")),
    ".re2": ("a VERES file shipcast does not read", (".mat", ".re1", ".re8")),
    ".4": ("a WAMIT motion-RAO file (shipcast solves the motions from .1, .3 and .hst)", (".1",)),
    ".pot": ("a WAMIT input (potential control) file", (".1",)),
    ".cfg": ("a WAMIT configuration file", (".1",)),
    ".h5": ("an HDF5 file (e.g. BEMIO/WEC-Sim), which shipcast does not read", (".nc", ".mat")),
}


class UnusableVesselFile(VesselDataError):
    """A file that is not a vessel database shipcast reads; the message says what to pass instead."""


def _instead(p: Path, suffixes: tuple[str, ...]) -> str:
    here = [p.with_suffix(s) for s in suffixes if p.with_suffix(s).is_file()]
    if here:
        return "pass " + " or ".join(str(q) for q in here) + " instead"
    if suffixes:
        return "pass the " + " or ".join(suffixes) + " file of the same set instead"
    return "pass a vessel database instead"


def load_database(path: str | Path) -> VesselDatabase:
    """Load ``path`` by suffix (module doc).  ``.re1``/``.re8``: the sibling ``.re1``, ``.re8`` and
    the ``.hyd`` of the same stem are used.  Errors: ``FileNotFoundError``, ``VesselDataError``."""
    p = Path(path)
    suf = p.suffix.lower()
    if suf in _KNOWN:
        what, instead = _KNOWN[suf]
        raise UnusableVesselFile(f"{p.name} is {what}; {_instead(p, instead)}")
    if suf not in DATABASE_SUFFIXES:
        raise UnusableVesselFile(
            f"unknown vessel database type {suf!r} for {p}; expected an MSS .mat, a Capytaine .nc, VERES .re1/.re8 "
            "or a WAMIT set (.1, .3, .hst)")
    if not p.is_file():
        raise FileNotFoundError(f"vessel database not found: {p}")
    if suf == ".toml":
        target, opts, ratio = load_vessel_file(p)
        if target.suffix.lower() == ".toml":
            raise VesselDataError(f"{p.name}: vessel.file names another vessel file ({target.name}); name the database")
        db = load_wamit(target, **opts) if opts else load_database(target)
        return db if ratio is None else with_roll_damping(db, ratio, where=f"{p.name}: vessel.roll_damping_ratio")
    if suf == ".mat":
        return load_mss_mat(p)
    if suf in (".nc", ".netcdf"):
        return load_capytaine(p)
    if suf in WAMIT_SUFFIXES:
        return load_wamit(p)
    sib = {s: p.with_suffix(s) for s in (".re1", ".re8", ".hyd")}
    have = {s: q for s, q in sib.items() if q.is_file()}
    if ".hyd" not in have:
        raise VesselDataError(f"{p.name}: a raw VERES database needs {p.with_suffix('.hyd').name} beside it for the "
                              "mass properties")
    return load_veres(re1=have.get(".re1"), re8=have.get(".re8"), hyd=have[".hyd"])
