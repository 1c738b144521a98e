"""rerun-sdk recordings (``.rrd``) of a run, to scrub through in the rerun viewer.

Entities (timeline ``time``, seconds):

* ``truth/<dof>``, ``meas/<channel>``, ``est/<dof>`` — scalars; ``est_sigma/<dof>/{upper,lower}`` the
  estimate ± σ;
* ``pred/<dof>/<τ>s`` — the prediction for t issued at t − τ, with ``pred/<dof>/<τ>s_{upper,lower}`` ± σ;
* ``fan/<dof>/{mean,upper,lower,truth}`` — the prediction fan issued at ``fan.t0`` with ±σ;
* ``world/hull`` — the hull as a 3-D mesh (static geometry, posed by a ``Transform3D`` per frame);
* ``world/sea`` — the sea surface: a grid mesh per frame, its elevation from ``sea.eta`` when the run
  has a wave field, otherwise a flat patch at the wave elevation at the ship (``truth.eta``).

The file is written to a temporary name and moved into place, so a reader never sees half a file.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from ..fs import atomic_path
from ..io.series_names import named_series

LOG = logging.getLogger(__name__)

__all__ = ["write_recording", "box_hull_mesh", "sea_grid_mesh"]


def box_hull_mesh(*, length: float, beam: float, draft: float, freeboard: float | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A simple closed hull shape (m): parallel body aft, a wedge bow; (10, 3) vertices, (16, 3) triangles.

    Used only when the truth supplies no hull mesh. x forward, y to port, z up, origin at the waterline.
    """
    fb = draft if freeboard is None else freeboard
    L2, B2 = length / 2, beam / 2
    verts = []
    for z in (-draft, fb):  # per level: stern port, stern starboard, mid port, mid starboard, bow
        verts += [[-L2, B2, z], [-L2, -B2, z], [0.3 * L2, B2, z], [0.3 * L2, -B2, z], [L2, 0.0, z]]
    V = np.array(verts, float)
    T = 5  # offset of the deck level
    F = [[0, 2, 2 + T], [0, 2 + T, T],            # port side, aft
         [2, 4, 4 + T], [2, 4 + T, 2 + T],        # port side, bow
         [1, 1 + T, 3 + T], [1, 3 + T, 3],        # starboard side, aft
         [3, 3 + T, 4 + T], [3, 4 + T, 4],        # starboard side, bow
         [0, 1, 3], [0, 3, 2], [2, 3, 4],         # bottom
         [T, 2 + T, 3 + T], [T, 3 + T, 1 + T], [2 + T, 4 + T, 3 + T],  # deck
         [0, T, 1 + T], [0, 1 + T, 1]]            # transom
    return V, np.array(F, dtype=np.uint32)


def sea_grid_mesh(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Triangles (F, 3) of a regular grid with len(y) rows and len(x) columns (row-major vertices)."""
    nx, ny = len(x), len(y)
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.uint32)


def _scalar(rec, rr, path: str, t: np.ndarray, v: np.ndarray):
    ok = np.isfinite(v)
    if ok.any():
        rec.send_columns(path, indexes=[rr.TimeColumn("time", duration=t[ok])],
                         columns=rr.Scalars.columns(scalars=v[ok]))


def write_recording(result: Any, path: str | Path, *, max_frames: int = 600, sea_half_size: float = 150.0,
                    sea_cells: int = 24) -> Path:
    """Write ``result`` (anything with ``arrays``, ``extra``, ``dofs``, ``horizons``, ``scenario.name``)
    to the rerun file ``path``; returns the path.

    ``max_frames`` caps the number of 3-D frames (hull pose and sea surface); the scalars are complete.
    ``sea_half_size`` (m) and ``sea_cells`` set the flat-patch sea surface used without a wave field.
    """
    import rerun as rr  # lazy: only recordings need rerun

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays, extra = named_series(result)
    name = getattr(getattr(result, "scenario", None), "name", "shipcast")
    rec = rr.RecordingStream("shipcast", recording_id=f"{name}")
    with atomic_path(path) as tmp:  # unique temporary name, mode 0644, removed on failure
        rec.save(str(tmp))
        t = np.asarray(arrays["t"], float)
        for key, v in arrays.items():
            if key == "t" or np.ndim(v) != 1:
                continue
            kind, _, rest = key.partition(".")
            if kind in ("truth", "meas", "est"):
                _scalar(rec, rr, f"{kind}/{rest}", t, np.asarray(v, float))
            elif kind in ("nis", "nees"):
                _scalar(rec, rr, f"consistency/{kind}", t, np.asarray(v, float))
        for dof in result.dofs:
            est, sig = arrays.get(f"est.{dof}"), arrays.get(f"sigma.{dof}")
            if est is not None and sig is not None:
                _scalar(rec, rr, f"est_sigma/{dof}/upper", t, est + sig)
                _scalar(rec, rr, f"est_sigma/{dof}/lower", t, est - sig)
            for tau in result.horizons:
                lab = f"{tau:g}s"
                p, ps = arrays.get(f"pred.{dof}.{lab}"), arrays.get(f"pred_sigma.{dof}.{lab}")
                if p is None:
                    continue
                _scalar(rec, rr, f"pred/{dof}/{lab}", t, p)
                if ps is not None:
                    _scalar(rec, rr, f"pred/{dof}/{lab}_upper", t, p + ps)
                    _scalar(rec, rr, f"pred/{dof}/{lab}_lower", t, p - ps)
            if "fan.t" in extra and f"fan.{dof}.mean" in extra:
                ft = np.asarray(extra["fan.t"], float)
                m, s = extra[f"fan.{dof}.mean"], extra[f"fan.{dof}.sigma"]
                _scalar(rec, rr, f"fan/{dof}/mean", ft, m)
                _scalar(rec, rr, f"fan/{dof}/upper", ft, m + s)
                _scalar(rec, rr, f"fan/{dof}/lower", ft, m - s)
                if f"fan.{dof}.truth" in extra:
                    _scalar(rec, rr, f"fan/{dof}/truth", ft, extra[f"fan.{dof}.truth"])
        _write_world(rec, rr, result, arrays, extra, max_frames, sea_half_size, sea_cells)
        rec.flush()
        rr.disconnect(recording=rec)
        del rec
    LOG.info("wrote recording %s", path)
    return path


def _write_world(rec, rr, result, arrays, extra, max_frames, half, cells):
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if "hull.vertices" in extra:
        V, F = np.asarray(extra["hull.vertices"], float), np.asarray(extra["hull.faces"], np.uint32)
    else:
        V, F = box_hull_mesh(length=161.2, beam=16.8, draft=5.5)  # DD-963 main particulars, m
    rec.log("world/hull", rr.Mesh3D(vertex_positions=V, triangle_indices=F, albedo_factor=[170, 170, 180, 255]),
            static=True)
    if "pose.t" not in extra:
        return
    pt = np.asarray(extra["pose.t"], float)
    step = max(1, int(np.ceil(len(pt) / max_frames)))
    sel = np.arange(0, len(pt), step)
    pos = np.asarray(extra["pose.pos"], float)[sel]
    quat_wxyz = np.asarray(extra["pose.quat"], float)[sel]
    rec.send_columns("world/hull", indexes=[rr.TimeColumn("time", duration=pt[sel])],
                     columns=rr.Transform3D.columns(translation=pos, quaternion=quat_wxyz[:, [1, 2, 3, 0]]))
    if "sea.eta" in extra:  # a wave field on a grid: (P, ny, nx)
        gx, gy = np.asarray(extra["sea.x"], float), np.asarray(extra["sea.y"], float)
        field = np.asarray(extra["sea.eta"], float)[sel]
    else:  # flat patch at the wave elevation at the ship
        gx = gy = np.linspace(-half, half, cells + 1)
        eta = np.interp(pt[sel], arrays["t"], arrays["truth.eta"]) if "truth.eta" in arrays else np.zeros(len(sel))
        field = np.broadcast_to(eta[:, None, None], (len(sel), len(gy), len(gx)))
    F = sea_grid_mesh(gx, gy)
    X, Y = np.meshgrid(gx, gy)
    for k, tk in enumerate(pt[sel]):
        rec.set_time("time", duration=float(tk))
        verts = np.stack([X.ravel(), Y.ravel(), np.asarray(field[k]).ravel()], axis=1)
        rec.log("world/sea", rr.Mesh3D(vertex_positions=verts, triangle_indices=F,
                                        albedo_factor=[40, 90, 160, 160]))
