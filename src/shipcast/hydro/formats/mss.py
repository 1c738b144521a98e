"""Read and write a Marine Systems Simulator (MSS) ``vessel`` struct in a MATLAB .mat file.

MSS builds the struct in two layouts; ``load_mss_mat`` reads both (``layout="auto"`` tells
them apart by ``freqs[0]``) and converts either to one ``VesselDatabase`` about the CG.

**ShipX-derived** (``veres2vessel``; the S-175 of ``models/s175/``), established for the S-175
file against the raw VERES output it was made from (docs/validation_vessel.md,
tests/test_hydro_database.py):

* ``freqs`` (nw,) > 0 is the one grid of ``A``/``B``/``C`` (6×6×nw or 6×6×nw×nu) and of the
  RAOs; ``MRB``, ``A``, ``B``, ``C``, ``Bv`` are in Fossen's b axes about the MSS origin CO
  (Lpp/2, centre line, at the height of the CG: MRB has z_g = 0).  The CG offset is read from
  MRB itself (eq 42): x_g = MRB[1,5]/m, y_g = −MRB[0,5]/m, z_g = MRB[0,4]/m.
* ``forceRAO``/``motionRAO`` are cells {amp, phase} per DOF of shape (nw, nh, n_slots), phases
  in rad, in b axes and **about the CG** (the VERES motion point).  n_slots may exceed the
  number of velocities: the S-175 file has 10 slots of which 0–4 are its 5 speeds and 5–9 are
  all zeros (unfilled preallocation).  The loader keeps the first nu slots and raises if any
  further slot holds data.

**WAMIT-derived** (``wamit2vessel``; MSS's FPSO, tanker and semi-submersible examples):

* ``freqs`` (N,) starts with ω = 0 and ends with a large ω (MSS writes 10 rad/s) that label
  WAMIT's periods −1 and 0: ``A(:,:,1)`` is A(0) and ``A(:,:,N)`` is A(∞).  The loader keeps
  them as ``added_mass_zero``/``added_mass_inf`` and the finite frequencies as the grid.
* the RAOs have their own, shorter grids ``forceRAO.w``/``motionRAO.w`` (N − 2 or fewer); each
  must be a subset of the finite ``freqs`` (else: inconsistent grids).  The database's grid is
  the frequencies where A, B and every RAO are given; any others are dropped, with a note.
* everything — MRB, A, B, C, the RAOs — is about CO, the WAMIT origin (Lpp/2, centre line,
  waterline), in b axes; ``C`` may be 6×6, or 6×6×k for any k (constant).
* ``velocities`` may be a scalar; ``roll`` and ``Bv`` may be absent; ``driftfrc`` (mean drift,
  amp{1:3} for surge, sway, yaw on ``driftfrc.w``, N/m², N·m/m², about CO; ShipX-derived
  files give amp{1:6}) is kept in ``extras`` unconverted: ``driftfrc.w`` (n,),
  ``driftfrc.amp`` (nu, nh, n, ndof) and ``driftfrc.dof_index`` (ndof,) into ``DOFS``.

Both layouts need ``main`` with ``Lpp``, ``B``, ``T`` (m); ``main.rho``/``main.g`` default to
1025 kg/m³ / 9.81 m/s² with a note.  ``headings`` (rad) are MSS's β (0 following, π head seas).

``write_mss_mat`` writes a ``VesselDatabase`` in either layout (fixtures, and a route from
Capytaine to MSS).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Literal

import numpy as np
import scipy.io as sio

from .. import frames
from ..database import VesselDatabase, VesselDataError, _axis, _grid_index

LOG = logging.getLogger(__name__)

__all__ = ["load_mss_mat", "write_mss_mat", "mss_struct", "MSS_INF_LABEL_RAD_S"]

#: the frequency (rad/s) that MSS's ``wamit2vessel`` writes for ω = ∞ (WAMIT period 0)
MSS_INF_LABEL_RAD_S = 10.0
_MAIN_REQUIRED = ("Lpp", "B", "T")
_DRIFT_DOFS = ("surge", "sway", "yaw")


def _field(s, name: str, path: Path, where: str = "the vessel struct"):
    if not hasattr(s, name):
        raise VesselDataError(f"{path.name}: {where} has no field {name!r}")
    return getattr(s, name)


def _numeric(value, *, name: str, path: Path) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise VesselDataError(f"{path.name}: {name} is not numeric ({type(value).__name__})") from None


def _checked_axis(value, *, name: str, unit: str, path: Path) -> np.ndarray:
    arr = np.atleast_1d(_numeric(value, name=name, path=path)).reshape(-1)
    try:
        return _axis(name, arr, unit=unit)
    except VesselDataError as exc:
        raise VesselDataError(f"{path.name}: {exc}") from None


def _cells(cell, *, name: str, n: int, path: Path) -> tuple[list, list | None]:
    """The amp (and phase) cells of an RAO-like struct, as lists of n arrays."""
    amp_c = np.atleast_1d(_field(cell, "amp", path, name))
    ph_c = np.atleast_1d(_field(cell, "phase", path, name)) if hasattr(cell, "phase") else None
    if amp_c.dtype != object:  # a single DOF saved as a plain array
        amp_c = np.array([amp_c], dtype=object)
    if amp_c.size != n or (ph_c is not None and ph_c.size != n):
        got = f"{amp_c.size}" + ("" if ph_c is None else f"/{ph_c.size}")
        raise VesselDataError(f"{path.name}: {name}.amp/phase must be cells of {n} DOFs, got {got}")
    return list(amp_c), None if ph_c is None else list(ph_c)


def _slots(a: np.ndarray, *, label: str, nw: int, nh: int, nu: int, path: Path) -> np.ndarray:
    """(nw, nh, nu) of an RAO-like array (nw, nh[, n_slots]) after the slot checks."""
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[:2] != (nw, nh):
        raise VesselDataError(f"{path.name}: {label} has shape {a.shape}, expected ({nw}, {nh}, speeds)")
    if a.shape[2] < nu:
        raise VesselDataError(f"{path.name}: {label} has {a.shape[2]} speed columns (its last axis) but "
                              f"vessel.velocities lists {nu} speeds: give it one column per listed speed")
    if a.shape[2] > nu and not np.all(np.isfinite(a[:, :, nu:])):
        raise VesselDataError(f"{path.name}: {label} has NaN/inf in its speed columns {nu}..{a.shape[2] - 1}, beyond "
                              f"the {nu} speeds of vessel.velocities: list every speed the RAOs were computed at in "
                              "vessel.velocities, or delete those columns")
    if a.shape[2] > nu and np.any(a[:, :, nu:] != 0.0):
        extra = float(np.nanmax(np.abs(a[:, :, nu:])))
        raise VesselDataError(
            f"{path.name}: {label} has {a.shape[2]} speed slots for {nu} velocities and slots "
            f"{nu}..{a.shape[2] - 1} are not empty (max |value| {extra:g}): cannot tell which slot is which speed")
    if not np.all(np.isfinite(a[:, :, :nu])):
        iw, ih, iu = (int(i) for i in np.argwhere(~np.isfinite(a[:, :, :nu]))[0])
        raise VesselDataError(f"{path.name}: {label} is NaN/inf at frequency index {iw}, heading index {ih}, speed "
                              f"index {iu} (of vessel.velocities): recompute the RAOs there, or remove that frequency "
                              "from the file")
    return a[:, :, :nu]


def _rao(cell, *, name: str, nw: int, nh: int, nu: int, path: Path) -> np.ndarray:
    """Complex (nu, nh, nw, 6) from an MSS {amp, phase} RAO cell on its own grid of nw frequencies."""
    amps, phs = _cells(cell, name=name, n=6, path=path)
    if phs is None:
        raise VesselDataError(f"{path.name}: {name} has no field 'phase'")
    out = np.zeros((nu, nh, nw, 6), dtype=complex)
    for k in range(6):
        a = _numeric(amps[k], name=f"{name}.amp{{{k + 1}}}", path=path)
        p = _numeric(phs[k], name=f"{name}.phase{{{k + 1}}}", path=path)
        if a.shape != p.shape:
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} {a.shape} and .phase{{{k + 1}}} {p.shape} differ")
        a = _slots(a, label=f"{name}.amp{{{k + 1}}}", nw=nw, nh=nh, nu=nu, path=path)
        p = _slots(p, label=f"{name}.phase{{{k + 1}}}", nw=nw, nh=nh, nu=nu, path=path)
        if np.any(a < 0):
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} has negative amplitudes")
        out[..., k] = np.transpose(a * np.exp(1j * p), (2, 1, 0))
    return out


def _speed_matrix(X, *, name: str, nw: int, nu: int, path: Path) -> np.ndarray:
    """(nu, nw, 6, 6) from an MSS 6×6×nw or 6×6×nw×nu array."""
    X = _numeric(X, name=name, path=path)
    if X.ndim == 3:
        X = X[..., None]
    if X.ndim != 4 or X.shape[:2] != (6, 6) or X.shape[2] != nw or X.shape[3] not in (1, nu):
        raise VesselDataError(f"{path.name}: {name} has shape {X.shape}, expected (6, 6, {nw}) or (6, 6, {nw}, {nu})")
    if not np.all(np.isfinite(X)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(X))[0])
        raise VesselDataError(f"{path.name}: {name} contains NaN/inf at index {bad}")
    X = np.broadcast_to(X, (6, 6, nw, nu))
    return np.ascontiguousarray(np.transpose(X, (3, 2, 0, 1)))


def _restoring(X, *, nu: int, path: Path) -> np.ndarray:
    """(nu, 6, 6) from a C that is 6×6, 6×6×k or 6×6×k×nu and constant over k."""
    X = _numeric(X, name="C", path=path)
    if X.ndim == 2:
        X = X[:, :, None]
    if X.ndim not in (3, 4) or X.shape[:2] != (6, 6) or X.shape[2] < 1:
        raise VesselDataError(f"{path.name}: C has shape {X.shape}, expected (6, 6), (6, 6, k) or (6, 6, k, {nu})")
    Cw = _speed_matrix(X, name="C", nw=X.shape[2], nu=nu, path=path)
    spread = np.abs(Cw - Cw[:, :1]).max()
    if spread > 1e-9 * max(np.abs(Cw).max(), 1.0):
        raise VesselDataError(f"{path.name}: C varies with frequency (max spread {spread:g}); expected constant")
    return Cw[:, 0]


def _main(v, path: Path) -> dict:
    if not hasattr(v, "main"):
        raise VesselDataError(f"{path.name}: the vessel struct has no field 'main' (the particulars: needs "
                              f"{', '.join(_MAIN_REQUIRED)} in m)")
    m = v.main
    names = getattr(m, "_fieldnames", None)
    if names is None:
        raise VesselDataError(f"{path.name}: vessel.main is not a struct ({type(m).__name__})")
    main: dict = {}
    for k in names:
        val = getattr(m, k)
        if isinstance(val, str):
            continue
        try:
            arr = np.asarray(val, dtype=float)
        except (TypeError, ValueError):
            continue  # nested structs, cells: not particulars
        main[k] = float(arr) if arr.ndim == 0 else arr
    for k in _MAIN_REQUIRED:
        if k not in main:
            raise VesselDataError(f"{path.name}: vessel.main has no field {k!r} (m); has {sorted(main)}")
        val = main[k]
        if np.ndim(val) != 0 or not (np.isfinite(val) and val > 0):
            raise VesselDataError(f"{path.name}: vessel.main.{k} must be a length > 0 m, got {val!r}")
    return main


def _drift(v, *, nh: int, nu: int, path: Path) -> dict[str, np.ndarray]:
    """Mean drift: amp{1:3} (surge, sway, yaw; WAMIT-derived) or amp{1:6} (ShipX-derived)."""
    d = v.driftfrc
    w = _checked_axis(_field(d, "w", path, "vessel.driftfrc"), name="driftfrc.w", unit="rad/s", path=path)
    n = np.atleast_1d(_field(d, "amp", path, "vessel.driftfrc")).size
    if n not in (3, 6):
        raise VesselDataError(f"{path.name}: driftfrc.amp must be a cell of 3 (surge, sway, yaw) or 6 DOFs, got {n}")
    amps, _ = _cells(d, name="driftfrc", n=n, path=path)
    out = np.zeros((nu, nh, w.size, n))
    for k in range(n):
        a = _numeric(amps[k], name=f"driftfrc.amp{{{k + 1}}}", path=path)
        out[..., k] = np.transpose(_slots(a, label=f"driftfrc.amp{{{k + 1}}}", nw=w.size, nh=nh, nu=nu, path=path),
                                   (2, 1, 0))
    dof = np.array([0, 1, 5] if n == 3 else range(6), dtype=float)
    return {"driftfrc.w": w, "driftfrc.amp": out, "driftfrc.dof_index": dof}


def load_mss_mat(path: str | Path, *, name: str | None = None,
                 layout: Literal["auto", "shipx", "wamit"] = "auto") -> VesselDatabase:
    """Read an MSS ``vessel`` .mat file into a ``VesselDatabase`` about the CG (see module doc).

    ``layout``: ``"shipx"`` (one grid, RAOs about the CG), ``"wamit"`` (A(0)/A(∞) at the ends of
    ``freqs``, RAOs on their own grids, about CO) or ``"auto"`` (``"wamit"`` when freqs[0] = 0).
    Every problem with the file is a one-line ``VesselDataError`` naming the file and the field.
    """
    path = Path(path)
    if layout not in ("auto", "shipx", "wamit"):
        raise ValueError(f"layout must be 'auto', 'shipx' or 'wamit', got {layout!r}")
    if not path.is_file():
        raise FileNotFoundError(f"MSS vessel file not found: {path}")
    try:
        mat = sio.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # scipy raises several types for a non-.mat file
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise VesselDataError(f"{path.name}: not a readable MATLAB .mat file ({first})") from exc
    if "vessel" not in mat:
        raise VesselDataError(f"{path.name}: no variable 'vessel' (found {sorted(k for k in mat if not k.startswith('__'))})")
    v = mat["vessel"]
    if not hasattr(v, "_fieldnames"):
        raise VesselDataError(f"{path.name}: 'vessel' is not a struct ({type(v).__name__})")
    for f in ("MRB", "freqs", "headings"):
        _field(v, f, path)
    main = _main(v, path)
    freqs_all = _checked_axis(v.freqs, name="freqs", unit="rad/s", path=path)
    headings = _checked_axis(v.headings, name="headings", unit="rad", path=path)
    velocities = _checked_axis(getattr(v, "velocities", 0.0), name="velocities", unit="m/s", path=path)
    nh, nu = headings.size, velocities.size
    if np.any(np.abs(headings) > 2 * np.pi + 1e-9):
        raise VesselDataError(f"{path.name}: headings must be in rad; max {np.abs(headings).max():g} looks like degrees")
    if freqs_all[0] < 0:
        raise VesselDataError(f"{path.name}: freqs must be >= 0 rad/s, got freqs[0] = {freqs_all[0]:g}")
    if layout == "auto":
        layout = "wamit" if freqs_all[0] == 0.0 else "shipx"
    if layout == "shipx" and freqs_all[0] == 0.0:
        raise VesselDataError(f"{path.name}: freqs[0] = 0 rad/s in a ShipX-derived file (layout='shipx'); "
                              "a WAMIT-derived file puts A(0) there: use layout='wamit' or 'auto'")
    mrb = _numeric(v.MRB, name="MRB", path=path)
    if mrb.shape != (6, 6):
        raise VesselDataError(f"{path.name}: MRB has shape {mrb.shape}, expected (6, 6)")
    if not np.all(np.isfinite(mrb)):
        raise VesselDataError(f"{path.name}: MRB contains NaN/inf")
    m = mrb[0, 0]
    if not m > 0:
        raise VesselDataError(f"{path.name}: MRB[0,0] (mass) must be > 0 kg, got {m!r}")
    r_g = np.array([mrb[1, 5] / m, -mrb[0, 5] / m, mrb[0, 4] / m])  # eq (42)
    notes = [f"MSS .mat ({layout.upper() if layout == 'wamit' else 'ShipX'}-derived layout): CG read from MRB "
             f"(eq 42) as r_g = {(r_g.round(4) + 0.0).tolist()} m from CO"]

    # the grid of A and B, and which of its entries are the ω = 0 and ω = ∞ limits
    nw_all = freqs_all.size
    raw = {fld: _speed_matrix(getattr(v, fld), name=fld, nw=nw_all, nu=nu, path=path)
           for fld in ("A", "B") if hasattr(v, fld)}
    rao_fields = [(key, fld) for key, fld in (("force_rao", "forceRAO"), ("motion_rao", "motionRAO")) if hasattr(v, fld)]
    i_zero = 0 if freqs_all[0] == 0.0 else None
    i_inf = None
    if layout == "wamit":
        rao_w = [np.atleast_1d(getattr(v, fld).w) for _, fld in rao_fields if hasattr(getattr(v, fld), "w")]
        top = max((float(np.max(w)) for w in rao_w if w.size), default=None)
        if top is not None:
            i_inf = nw_all - 1 if freqs_all[-1] > top * (1 + 1e-6) else None
        elif "B" in raw and np.all(raw["B"][:, -1] == 0.0):
            i_inf = nw_all - 1
    finite = np.array([i for i in range(nw_all) if i not in (i_zero, i_inf)], dtype=int)
    if finite.size < 2:
        raise VesselDataError(f"{path.name}: freqs has {finite.size} finite frequencies besides ω = 0 / ∞; need >= 2")
    grid = freqs_all[finite]

    # each RAO on its own grid (its .w, else freqs or the finite freqs), then the common grid
    raos_own: dict[str, tuple[np.ndarray, np.ndarray, str]] = {}
    for key, fld in rao_fields:
        cell = getattr(v, fld)
        if hasattr(cell, "w"):
            w_name = f"{fld}.w"
            w = _checked_axis(cell.w, name=w_name, unit="rad/s", path=path)
        else:
            w_name = f"the {fld} grid (vessel.freqs)"
            n0 = np.asarray(np.atleast_1d(_field(cell, "amp", path, fld))[0]).shape[0]
            w = freqs_all if n0 == nw_all else grid
        if w[0] <= 0:
            raise VesselDataError(f"{path.name}: {w_name} must be > 0 rad/s, got {w[0]:g} first")
        raos_own[key] = (w, _rao(cell, name=fld, nw=w.size, nh=nh, nu=nu, path=path), w_name)
    keep = np.ones(grid.size, dtype=bool)
    for w, _, w_name in raos_own.values():
        idx = _grid_index(w, grid, name=w_name, where=path.name, grid_name="the finite vessel.freqs")
        has = np.zeros(grid.size, dtype=bool)
        has[idx] = True
        keep &= has
    if keep.sum() < 2:
        raise VesselDataError(f"{path.name}: A/B and the RAOs share {int(keep.sum())} frequencies; need >= 2")
    if not keep.all():
        notes.append(f"kept the {int(keep.sum())} frequencies where A, B and every RAO are given; dropped "
                     f"{np.round(grid[~keep], 4).tolist()} rad/s (A, B only)")
    freqs = grid[keep]
    raos = {}
    for key, (w, X, _) in raos_own.items():
        sel = np.searchsorted(w, freqs * (1 - 1e-6))  # freqs ⊂ w to rtol 1e-6 by construction
        raos[key] = X[:, :, sel]

    mats: dict[str, np.ndarray] = {}
    for key, fld in (("added_mass", "A"), ("damping", "B")):
        if fld in raw:
            mats[key] = raw[fld][:, finite[keep]]
    if "A" in raw and i_zero is not None:
        mats["added_mass_zero"] = raw["A"][:, i_zero]
    if "A" in raw and i_inf is not None:
        mats["added_mass_inf"] = raw["A"][:, i_inf]
        notes.append(f"freqs[{i_inf}] = {freqs_all[i_inf]:g} rad/s read as ω = ∞ (A(∞)); freqs[0] = 0 as A(0)")
    elif i_zero is not None:
        notes.append("freqs[0] = 0 read as A(0); no ω = ∞ entry")
    if hasattr(v, "C"):
        mats["restoring"] = _restoring(v.C, nu=nu, path=path)
    if hasattr(v, "Bv"):
        Bv = _numeric(v.Bv, name="Bv", path=path)
        if Bv.ndim == 2:
            Bv = np.repeat(Bv[:, :, None], nw_all, axis=2)
        if Bv.ndim >= 3 and Bv.shape[2] == finite.size and finite.size != nw_all:
            mats["viscous_damping"] = _speed_matrix(Bv, name="Bv", nw=finite.size, nu=nu, path=path)[:, keep]
        else:
            mats["viscous_damping"] = _speed_matrix(Bv, name="Bv", nw=nw_all, nu=nu, path=path)[:, finite[keep]]
    if hasattr(v, "motionRAO") and layout == "shipx":
        nslots = np.asarray(np.atleast_1d(v.motionRAO.amp)[0]).shape[-1]
        if nslots != nu:
            notes.append(f"RAO arrays had {nslots} speed slots for {nu} velocities; slots {nu}..{nslots - 1} were all "
                         "zero and were dropped (slots 0..nu-1 equal the raw VERES speeds)")
    rho = float(main.pop("rho", np.nan))
    g = float(main.pop("g", np.nan))
    if not np.isfinite(rho):
        rho = 1025.0
        notes.append("vessel.main has no rho: 1025 kg/m^3 assumed")
    if not np.isfinite(g):
        g = 9.81
        notes.append("vessel.main has no g: 9.81 m/s^2 assumed")
    extras: dict[str, np.ndarray] = {}
    if hasattr(v, "roll"):
        for k in getattr(v.roll, "_fieldnames", ()):
            try:
                extras[f"roll.{k}"] = np.asarray(getattr(v.roll, k), dtype=float)
            except (TypeError, ValueError):
                continue
    if hasattr(v, "driftfrc"):
        extras.update(_drift(v, nh=nh, nu=nu, path=path))
    # to the CG: matrices always (about CO); RAOs only in the WAMIT layout (ShipX's are about the CG already)
    to_cg = lambda X: None if X is None else frames.matrix_to_point(X, r_g)  # noqa: E731
    if layout == "wamit":
        for key, mover in (("force_rao", frames.force_to_point), ("motion_rao", frames.motion_to_point)):
            if key in raos:
                raos[key] = mover(raos[key], r_g)
        notes.append("MRB, A, B, C, Bv and the RAOs moved from CO (the WAMIT origin) to the CG with H(r_g) (eqs 13-14)")
    else:
        notes.append("MRB, A, B, C, Bv moved from CO to the CG with H(r_g) (eqs 13-14); RAOs are about the CG")
    try:
        db = VesselDatabase(
            name=name or path.stem, freqs=freqs, headings=headings, velocities=velocities,
            mrb=to_cg(mrb), r_cg=np.zeros(3), rho=rho, g=g,
            reference="CG (MSS CO + r_g); b axes x fwd, y stbd, z down",
            main=main, extras=extras, source=str(path), notes=tuple(notes),
            **{k: to_cg(X) for k, X in mats.items()}, **raos)
    except VesselDataError as exc:
        raise VesselDataError(f"{path.name}: {exc}") from None
    LOG.info("loaded %s (%s layout): %d freqs, %d headings, %d speeds", path.name, layout, freqs.size, nh, nu)
    return db


# ----------------------------------------------------------------------------- writer
def _cell(X: np.ndarray) -> dict:
    """MSS {amp, phase, w-less} cell of complex (nu, nh, nw, 6) -> amp/phase object arrays of (nw, nh, nu)."""
    amp = np.empty(6, dtype=object)
    ph = np.empty(6, dtype=object)
    for k in range(6):
        Y = np.transpose(X[..., k], (2, 1, 0))
        amp[k], ph[k] = np.abs(Y), np.angle(Y)
    return {"amp": amp, "phase": ph}


def write_mss_mat(db: VesselDatabase, path: str | Path, *, layout: Literal["wamit", "shipx"] = "wamit",
                  inf_label_rad_s: float = MSS_INF_LABEL_RAD_S) -> Path:
    """Write ``db`` as an MSS ``vessel`` struct (``mss_struct``) to the .mat file ``path``; returns it."""
    path = Path(path)
    v = mss_struct(db, layout=layout, inf_label_rad_s=inf_label_rad_s)
    path.parent.mkdir(parents=True, exist_ok=True)
    sio.savemat(str(path), {"vessel": v})
    LOG.info("wrote %s (%s layout)", path, layout)
    return path


def mss_struct(db: VesselDatabase, *, layout: Literal["wamit", "shipx"] = "wamit",
               inf_label_rad_s: float = MSS_INF_LABEL_RAD_S) -> dict:
    """``db`` as the fields of an MSS ``vessel`` struct (a dict for ``scipy.io.savemat``), in the WAMIT-
    or ShipX-derived layout (module doc).

    ``"wamit"``: everything about ``db``'s own reference point (it becomes CO), freqs =
    [0, db.freqs, ``inf_label_rad_s``] with A(0), A(∞) there and B = 0 at both, RAOs with
    their ``.w``; needs ``added_mass_zero`` and ``added_mass_inf``.  ``"shipx"``: everything
    about the CG, on the one grid ``db.freqs``.  ``db.main`` must hold Lpp, B, T (m).
    """
    if layout not in ("wamit", "shipx"):
        raise ValueError(f"layout must be 'wamit' or 'shipx', got {layout!r}")
    db.require("added_mass", "damping", "restoring")
    db.require_main(*_MAIN_REQUIRED)
    if layout == "shipx":
        db = db.at_point(db.r_cg, reference="CG")
    else:
        db.require("added_mass_zero", "added_mass_inf")
        if not inf_label_rad_s > db.freqs[-1]:
            raise ValueError(f"inf_label_rad_s must exceed the highest frequency {db.freqs[-1]:g} rad/s, "
                             f"got {inf_label_rad_s!r}")
    nu = db.velocities.size

    def mss(X):  # (nu, nw, 6, 6) -> (6, 6, nw[, nu])
        Y = np.transpose(X, (2, 3, 1, 0))
        return Y[..., 0] if nu == 1 else Y

    A, B = db.added_mass, db.damping
    if layout == "wamit":
        A = np.concatenate([db.added_mass_zero[:, None], A, db.added_mass_inf[:, None]], axis=1)
        B = np.concatenate([np.zeros((nu, 1, 6, 6)), B, np.zeros((nu, 1, 6, 6))], axis=1)
        freqs = np.concatenate([[0.0], db.freqs, [float(inf_label_rad_s)]])
    else:
        freqs = np.asarray(db.freqs)
    C = np.repeat(db.restoring[:, None], freqs.size, axis=1)
    v: dict = {"MRB": np.asarray(db.mrb), "A": mss(A), "B": mss(B), "C": mss(C), "freqs": freqs,
               "headings": np.asarray(db.headings),
               "velocities": float(db.velocities[0]) if nu == 1 else np.asarray(db.velocities)}
    if db.viscous_damping is not None:
        Bv = db.viscous_damping
        if layout == "wamit":
            Bv = np.concatenate([Bv[:, :1], Bv, Bv[:, -1:]], axis=1)
        v["Bv"] = mss(Bv)
    for key, fld in (("force_rao", "forceRAO"), ("motion_rao", "motionRAO")):
        X = getattr(db, key)
        if X is not None:
            v[fld] = _cell(X)
            if layout == "wamit":
                v[fld]["w"] = np.asarray(db.freqs)
    main = {k: (np.asarray(val) if isinstance(val, np.ndarray) else float(val)) for k, val in db.main.items()}
    main.update(rho=float(db.rho), g=float(db.g), m=float(db.mass))
    v["main"] = main
    return v
