"""The fitted force filters (:mod:`shipcast.models.fitted_forces`) on a (heading, ωm) grid, kept in memory and on disk.

One fit costs 0.2–0.6 s (variable projection over a 300-point band, per DOF), and it depends on the speed, the
heading and ωm (the fit band and its weight follow the motion spectrum; the pitch moment's all-pass corner
ωo follows ωm).  An estimator that redesigns its model at each new sea estimate (``adaptive-kf`` with
``forces = "fitted"``) would spend most of its budget refitting, so it asks this cache instead:

* the request (heading φ rad, ωm rad/s) is **quantised** to the nearest node of :class:`ForceGrid`:
  φ in steps of ``phi_step_rad`` (2.5°), ωm on a geometric grid ``wm_ref``·``wm_ratio``^k (0.3 rad/s ·
  √1.05^k, so that every node of adaptive-kf's default (ωm, |φ|) lattice, 0.3·1.05^j and 7.5°·l, is a grid
  node).  The filters returned are those fitted *at the node*; the caller keeps the exact (φ, ωm) for its
  sea filter.  What the quantisation costs is measured in notes/validation_adaptive.md;
* a node is fitted once per process and cache (memory) and once per machine (disk): entries are
  ``<key>.npz`` files (one float array and one JSON header, no pickle) under ``$SHIPCAST_CACHE/force_filters`` or
  ``~/.cache/shipcast/force_filters``, written atomically; ``key`` is the sha256 of the group, speed, node,
  grid, fit order and options, the DD-963 data file's bytes, shipcast's version and the source of the
  modules the fit depends on (an edit to the fitting code invalidates what it built).  An unreadable entry,
  or one whose header names another key, is refitted and overwritten, with a warning.

A hit gives the stored filters bit for bit (the test shows it).  Only the shipped DD-963 data
(:func:`shipcast.hydro.dd963.load_dd963` with no path) is cached.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ... import __version__
from ...fs import atomic_write_bytes, cache_root
from ...paths import model_file
from ...units import check_number
from ..fit.fitted_forces import FORCE_ORDER, FittedForces, fitted_forces
from .model_cache import sources_digest
from ..dd963.params import ModelParameterError
from ..fit.rational_fit import ForceFit

LOG = logging.getLogger(__name__)

__all__ = ["ForceGrid", "ForceFilterCache", "force_cache_dir", "FORCE_CACHE_FORMAT"]

FORCE_CACHE_FORMAT = 2
#: modules whose source decides what a fit gives (relative to the shipcast package)
_FIT_SOURCES = ("models/fit/fitted_forces.py", "models/fit/rational_fit.py", "models/dd963/forces.py",
                "models/dd963/hydro.py", "models/cache/force_filter_cache.py", "sea/rational_spectrum.py",
                "hydro/dd963.py")


def force_cache_dir() -> Path:
    """``force_filters`` under :func:`shipcast.fs.cache_root` (``$SHIPCAST_CACHE``, else ``$XDG_CACHE_HOME/shipcast``,
    else ``~/.cache/shipcast``)."""
    return cache_root() / "force_filters"


def _source_digest() -> str:
    return sources_digest(_FIT_SOURCES, b"data\0" + model_file("dd963", "dd963.toml").read_bytes())


@dataclass(frozen=True)
class ForceGrid:
    """The quantisation of (heading, ωm): ``phi_step_rad`` (rad, > 0), ``wm_ref`` (rad/s, > 0) and
    ``wm_ratio`` (> 1) the geometric ωm grid wm_ref·wm_ratio^k (k any integer)."""

    phi_step_rad: float = math.radians(2.5)
    wm_ref: float = 0.3
    wm_ratio: float = math.sqrt(1.05)

    def __post_init__(self):
        for name, v, lo in (("phi_step_rad", self.phi_step_rad, 0.0), ("wm_ref", self.wm_ref, 0.0),
                            ("wm_ratio", self.wm_ratio, 1.0)):
            check_number(v, name=f"force grid: {name}", lo=lo, lo_open=True, error=ModelParameterError)

    def node(self, heading: float, wm: float) -> tuple[int, int]:
        """(i_phi, i_wm) of the node nearest (``heading`` rad, ``wm`` rad/s): φ by its difference, ωm by its ratio."""
        if not (math.isfinite(heading) and math.isfinite(wm) and wm > 0):
            raise ModelParameterError(f"force grid: heading must be finite (rad) and wm > 0 (rad/s), got "
                                      f"heading {heading!r}, wm {wm!r}")
        return (int(round(heading / self.phi_step_rad)),
                int(round(math.log(wm / self.wm_ref) / math.log(self.wm_ratio))))

    def point(self, i_phi: int, i_wm: int) -> tuple[float, float]:
        """(heading rad, ωm rad/s) of node (``i_phi``, ``i_wm``)."""
        return i_phi * self.phi_step_rad, self.wm_ref * self.wm_ratio ** i_wm

    def quantise(self, heading: float, wm: float) -> tuple[float, float]:
        """The node's (heading rad, ωm rad/s) nearest the request."""
        return self.point(*self.node(heading, wm))


def _pack(ff: FittedForces) -> tuple[dict, np.ndarray]:
    """(JSON header, one float64 array holding every array end to end): one npz member, because reading a
    member costs about 0.1 ms (a zip entry) and a filter set has ~20 arrays; the header names each
    array's offset and shape, and the complex poles are stored as (real, imag) pairs."""
    parts: list[np.ndarray] = []
    index: dict[str, list] = {}

    def put(name: str, a: np.ndarray) -> None:
        a = np.asarray(a)
        cplx = np.iscomplexobj(a)
        flat = np.column_stack([a.real.ravel(), a.imag.ravel()]).ravel() if cplx else a.astype(float).ravel()
        index[name] = [int(sum(p.size for p in parts)), list(a.shape), bool(cplx)]
        parts.append(flat)

    put("A", ff.A)
    put("b", ff.b)
    for d in ff.dofs:
        put(f"row.{d}", ff.rows[d])
    for d in ff.int_rows:
        put(f"int_row.{d}", ff.int_rows[d])
    for f in ff.fits.values():
        put(f"fit.{f.dof}.num", f.num)
        put(f"fit.{f.dof}.den", f.den)
        put(f"fit.{f.dof}.poles", f.poles)
    header = {"dofs": list(ff.dofs), "band": list(ff.band),
              "slices": {d: [s.start, s.stop] for d, s in ff.slices.items()},
              "int_dofs": sorted(ff.int_rows), "index": index,
              "fits": [{"dof": f.dof, "order": f.order, "omega_scale": f.omega_scale, "band": list(f.band),
                        "weighted_error": f.weighted_error, "max_rel_error": f.max_rel_error, "n_iter": f.n_iter,
                        "zero_at_origin": f.zero_at_origin} for f in ff.fits.values()]}
    return header, np.concatenate(parts) if parts else np.zeros(0)


def _unpack(header: dict, data: np.ndarray) -> FittedForces:
    def get(name: str) -> np.ndarray:
        off, shape, cplx = header["index"][name]
        n = int(np.prod(shape, dtype=int))
        if cplx:
            v = data[off:off + 2 * n].reshape(n, 2)
            return (v[:, 0] + 1j * v[:, 1]).reshape(shape)
        return data[off:off + n].reshape(shape).copy()

    fits = {f["dof"]: ForceFit(dof=f["dof"], order=int(f["order"]), num=get(f"fit.{f['dof']}.num"),
                               den=get(f"fit.{f['dof']}.den"), omega_scale=float(f["omega_scale"]),
                               poles=get(f"fit.{f['dof']}.poles"), band=tuple(float(x) for x in f["band"]),
                               weighted_error=float(f["weighted_error"]), max_rel_error=float(f["max_rel_error"]),
                               n_iter=int(f["n_iter"]), zero_at_origin=bool(f["zero_at_origin"]))
            for f in header["fits"]}
    dofs = tuple(header["dofs"])
    return FittedForces(dofs=dofs, fits=fits, A=get("A"), b=get("b"), rows={d: get(f"row.{d}") for d in dofs},
                        int_rows={d: get(f"int_row.{d}") for d in header["int_dofs"]},
                        slices={d: slice(int(a), int(b)) for d, (a, b) in header["slices"].items()},
                        band=tuple(float(x) for x in header["band"]))


class ForceFilterCache:
    """Fitted force filters of one ``group`` at one ``speed`` (m/s) on ``grid`` (module docstring).

    ``root``: the disk cache's folder (None: :func:`force_cache_dir`, read at construction; False: memory
    only).  ``hits_memory``, ``hits_disk``, ``fits`` and ``fit_seconds`` count this instance's look-ups."""

    def __init__(self, group: str, *, speed: float, grid: ForceGrid | None = None, nmp_zeros: bool = True,
                 order: int = FORCE_ORDER, root: str | Path | None | bool = None):
        check_number(speed, name="force filter cache: speed", kind="nonnegative", unit="m/s", error=ModelParameterError)
        self.group = str(group)
        self.speed = float(speed)
        self.grid = ForceGrid() if grid is None else grid
        self.nmp_zeros = bool(nmp_zeros)
        self.order = int(order)
        self.root = None if root is False else (force_cache_dir() if root is None or root is True else Path(root))
        self._mem: dict[tuple[int, int], FittedForces] = {}
        self._sources = _source_digest()
        self.hits_memory = self.hits_disk = self.fits = 0
        self.fit_seconds = 0.0

    def covers(self, heading: float, wm: float) -> bool:
        """Whether the node of (``heading``, ``wm``) is in head to beam seas (U cos φ ≥ 0), where a fit exists."""
        phi, _ = self.grid.quantise(heading, wm)
        return self.speed * math.cos(phi) >= -1e-12

    def key(self, i_phi: int, i_wm: int) -> str:
        """sha256 (hex) of the node, the grid, the fit's options, shipcast's version and the fit sources."""
        g = self.grid
        doc = {"format": FORCE_CACHE_FORMAT, "version": __version__, "sources": self._sources, "group": self.group,
               "speed": repr(self.speed), "node": [i_phi, i_wm], "nmp_zeros": self.nmp_zeros, "order": self.order,
               "grid": [repr(g.phi_step_rad), repr(g.wm_ref), repr(g.wm_ratio)]}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def get(self, heading: float, wm: float) -> FittedForces:
        """The force filters fitted at the node nearest (``heading`` rad, ``wm`` rad/s).  Raises
        :class:`ModelParameterError` where the node is in following seas (no fit exists there)."""
        node = self.grid.node(heading, wm)
        ff = self._mem.get(node)
        if ff is not None:
            self.hits_memory += 1
            return ff
        key = self.key(*node)
        path = None if self.root is None else self.root / f"{key}.npz"
        if path is not None and path.is_file():
            try:
                with np.load(path, allow_pickle=False) as z:
                    header = json.loads(str(z["header"]))
                    if header.get("key") != key or header.get("format") != FORCE_CACHE_FORMAT:
                        raise ValueError(f"entry holds key {str(header.get('key'))[:12]}…, format {header.get('format')!r}")
                    ff = _unpack(header, z["data"])
                self.hits_disk += 1
            except Exception as exc:  # noqa: BLE001 (an unreadable entry is refitted, never trusted)
                LOG.warning("force filter cache entry %s is unreadable (%s: %s); refitting it", path,
                            type(exc).__name__, exc)
                ff = None
        if ff is None:
            phi, w = self.grid.point(*node)
            t = time.perf_counter()
            ff = fitted_forces(self.group, speed=self.speed, heading=phi, wm=w, nmp_zeros=self.nmp_zeros,
                               order=self.order)
            self.fit_seconds += time.perf_counter() - t
            self.fits += 1
            if path is not None:
                header, data = _pack(ff)
                header.update(key=key, format=FORCE_CACHE_FORMAT, version=__version__)
                buf = io.BytesIO()
                np.savez(buf, header=np.array(json.dumps(header)), data=data)
                try:
                    atomic_write_bytes(path, buf.getvalue())
                except OSError as exc:
                    LOG.warning("could not write the force filter cache entry %s (%s); continuing without it", path, exc)
        self._mem[node] = ff
        return ff
