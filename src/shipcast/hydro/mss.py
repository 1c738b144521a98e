"""Load a Marine Systems Simulator (MSS) ``vessel`` struct from a MATLAB .mat file.

What an MSS ``vessel`` struct holds and how shipcast converts it (established for the
S-175 file against the raw VERES output it was made from; see docs/validation_vessel.md
and tests/test_vessel_mss.py):

* ``MRB`` (6×6), ``A``/``B``/``C`` (6×6×nw or 6×6×nw×nu) are in Fossen's b axes about
  the MSS origin CO (Lpp/2, centre line, at the height of the CG: MRB has z_g = 0).
  The CG offset is read from MRB itself (eq 42): x_g = MRB[1,5]/m, z_g = MRB[0,4]/m.
* ``forceRAO``/``motionRAO`` are cells {amp, phase} per DOF of shape (nw, nh, n_last),
  phases in rad (unwrapped), in b axes (VERES signs already flipped by T of eq 36) and
  **about the CG** (the VERES motion point).  Their last dimension may be longer than
  ``velocities``: the S-175 file has 10 slots of which 0–4 are the 5 speeds of the raw
  files (bit-identical) and 5–9 are all zeros (unfilled preallocation).  The loader keeps
  the first nu slots and raises if any further slot holds non-zero data.
* ``headings`` (rad) follow the MSS convention β (0 following, π head seas), which is
  π − β_VERES.  ``Bv`` (6×6×nw) is speed independent.  ``roll`` is kept in ``extras``.

The database returned is moved to the CG, so that every quantity shares one point.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from .database import VesselDatabase, VesselDataError, _axis
from . import frames

LOG = logging.getLogger(__name__)

__all__ = ["load_mss_mat"]

_REQUIRED = ("MRB", "freqs", "headings")


def _field(s, name: str, path: Path):
    if not hasattr(s, name):
        raise VesselDataError(f"{path.name}: the vessel struct has no field {name!r}")
    return getattr(s, name)


def _rao(cell, *, name: str, nw: int, nh: int, nu: int, path: Path) -> np.ndarray:
    amp_c, ph_c = _field(cell, "amp", path), _field(cell, "phase", path)
    amp_c = np.atleast_1d(amp_c)
    ph_c = np.atleast_1d(ph_c)
    if amp_c.size != 6 or ph_c.size != 6:
        raise VesselDataError(f"{path.name}: {name}.amp/phase must be cells of 6 DOFs, got {amp_c.size}/{ph_c.size}")
    out = np.zeros((nu, nh, nw, 6), dtype=complex)
    for k in range(6):
        a = np.asarray(amp_c[k], dtype=float)
        p = np.asarray(ph_c[k], dtype=float)
        if a.ndim == 2:
            a, p = a[:, :, None], p[:, :, None]
        if a.shape != p.shape:
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} {a.shape} and .phase{{{k + 1}}} {p.shape} differ")
        if a.shape[:2] != (nw, nh):
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} has shape {a.shape}, expected ({nw}, {nh}, speeds)")
        if a.shape[2] < nu:
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} has {a.shape[2]} speed slots for {nu} velocities")
        if a.shape[2] > nu:
            extra = np.abs(a[:, :, nu:]).max() + np.abs(p[:, :, nu:]).max()
            if extra != 0.0:
                raise VesselDataError(
                    f"{path.name}: {name}.amp{{{k + 1}}} has {a.shape[2]} speed slots for {nu} velocities and slots "
                    f"{nu}..{a.shape[2] - 1} are not empty (max |value| {extra:g}): cannot tell which slot is which speed")
        for arr, what in ((a, "amp"), (p, "phase")):
            if not np.all(np.isfinite(arr[:, :, :nu])):
                raise VesselDataError(f"{path.name}: {name}.{what}{{{k + 1}}} contains NaN/inf")
        if np.any(a[:, :, :nu] < 0):
            raise VesselDataError(f"{path.name}: {name}.amp{{{k + 1}}} has negative amplitudes")
        out[..., k] = np.transpose(a[:, :, :nu] * np.exp(1j * p[:, :, :nu]), (2, 1, 0))
    return out


def _speed_matrix(X, *, name: str, nw: int, nu: int, path: Path) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim == 3:
        X = X[..., None]
    if X.shape[:2] != (6, 6) or X.shape[2] != nw or X.shape[3] not in (1, nu):
        raise VesselDataError(f"{path.name}: {name} has shape {X.shape}, expected (6, 6, {nw}) or (6, 6, {nw}, {nu})")
    if not np.all(np.isfinite(X)):
        raise VesselDataError(f"{path.name}: {name} contains NaN/inf")
    X = np.broadcast_to(X, (6, 6, nw, nu))
    return np.ascontiguousarray(np.transpose(X, (3, 2, 0, 1)))  # (nu, nw, 6, 6)


def load_mss_mat(path: str | Path, *, name: str | None = None) -> VesselDatabase:
    """Read an MSS ``vessel`` .mat file into a ``VesselDatabase`` about the CG (see module doc)."""
    import scipy.io as sio  # scipy is a core dependency; imported here to keep module import light

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"MSS vessel file not found: {path}")
    try:
        mat = sio.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # scipy raises several types for a non-.mat file
        raise VesselDataError(f"{path.name}: not a readable MATLAB .mat file ({exc})") from exc
    if "vessel" not in mat:
        raise VesselDataError(f"{path.name}: no variable 'vessel' (found {sorted(k for k in mat if not k.startswith('__'))})")
    v = mat["vessel"]
    for f in _REQUIRED:
        _field(v, f, path)
    freqs = np.atleast_1d(np.asarray(v.freqs, dtype=float))
    headings = np.atleast_1d(np.asarray(v.headings, dtype=float))
    velocities = np.atleast_1d(np.asarray(getattr(v, "velocities", 0.0), dtype=float))
    nw, nh, nu = freqs.size, headings.size, velocities.size
    for nm, arr, unit in (("freqs", freqs, "rad/s"), ("headings", headings, "rad"), ("velocities", velocities, "m/s")):
        try:
            _axis(nm, arr, unit=unit)  # the axes first: every later shape check relies on them
        except VesselDataError as exc:
            raise VesselDataError(f"{path.name}: {exc}") from None
    if np.any(np.abs(headings) > 2 * np.pi + 1e-9):
        raise VesselDataError(f"{path.name}: headings must be in rad; max {np.abs(headings).max():g} looks like degrees")
    mrb = np.asarray(v.MRB, dtype=float)
    if mrb.shape != (6, 6):
        raise VesselDataError(f"{path.name}: MRB has shape {mrb.shape}, expected (6, 6)")
    m = mrb[0, 0]
    if not m > 0:
        raise VesselDataError(f"{path.name}: MRB[0,0] (mass) must be > 0 kg, got {m!r}")
    r_g = np.array([mrb[1, 5] / m, -mrb[0, 5] / m, mrb[0, 4] / m])  # eq (42)
    notes = [f"MSS .mat: CG read from MRB (eq 42) as r_g = {r_g.round(4).tolist()} m from CO"]

    mats = {}
    for key, fld in (("added_mass", "A"), ("damping", "B"), ("restoring", "C")):
        if hasattr(v, fld):
            mats[key] = _speed_matrix(getattr(v, fld), name=fld, nw=nw, nu=nu, path=path)
    if "restoring" in mats:
        Cw = mats["restoring"]
        spread = np.abs(Cw - Cw[:, :1]).max()
        if spread > 1e-9 * max(np.abs(Cw).max(), 1.0):
            raise VesselDataError(f"{path.name}: C varies with frequency (max spread {spread:g}); expected constant")
        mats["restoring"] = Cw[:, 0]
    if hasattr(v, "Bv"):
        Bv = np.asarray(v.Bv, dtype=float)
        if Bv.ndim == 2:
            Bv = np.repeat(Bv[:, :, None], nw, axis=2)
        mats["viscous_damping"] = _speed_matrix(Bv, name="Bv", nw=nw, nu=nu, path=path)
    raos = {}
    for key, fld in (("force_rao", "forceRAO"), ("motion_rao", "motionRAO")):
        if hasattr(v, fld):
            cell = getattr(v, fld)
            raos[key] = _rao(cell, name=fld, nw=nw, nh=nh, nu=nu, path=path)
            if hasattr(cell, "w") and not np.allclose(np.atleast_1d(cell.w), freqs, rtol=1e-6):
                raise VesselDataError(f"{path.name}: {fld}.w differs from freqs")
    nslots = None
    if hasattr(v, "motionRAO"):
        nslots = np.asarray(np.atleast_1d(v.motionRAO.amp)[0]).shape[-1]
    if nslots is not None and nslots != nu:
        notes.append(f"RAO arrays had {nslots} speed slots for {nu} velocities; slots {nu}..{nslots - 1} were all zero "
                     "and were dropped (slots 0..nu-1 equal the raw VERES speeds)")
    main = {}
    if hasattr(v, "main"):
        for k in v.main._fieldnames:
            val = getattr(v.main, k)
            if isinstance(val, str):
                continue
            arr = np.asarray(val, dtype=float)
            main[k] = float(arr) if arr.ndim == 0 else arr
    rho = float(main.pop("rho", 1025.0))
    g = float(main.pop("g", 9.81))
    extras = {}
    if hasattr(v, "roll"):
        for k in v.roll._fieldnames:
            extras[f"roll.{k}"] = np.asarray(getattr(v.roll, k), dtype=float)
    # matrices about CO -> CG (RAOs are already about the CG)
    to_cg = lambda X: frames.matrix_to_point(X, r_g)  # noqa: E731
    db = VesselDatabase(
        name=name or path.stem, freqs=freqs, headings=headings, velocities=velocities,
        mrb=to_cg(mrb), r_cg=np.zeros(3), rho=rho, g=g,
        reference="CG (MSS CO + r_g); b axes x fwd, y stbd, z down",
        added_mass=to_cg(mats["added_mass"]) if "added_mass" in mats else None,
        damping=to_cg(mats["damping"]) if "damping" in mats else None,
        restoring=to_cg(mats["restoring"]) if "restoring" in mats else None,
        viscous_damping=to_cg(mats["viscous_damping"]) if "viscous_damping" in mats else None,
        main=main, extras=extras, source=str(path),
        notes=tuple(notes + ["MRB, A, B, C, Bv moved from CO to the CG with H(r_g) (eqs 13-14); RAOs are about the CG"]),
        **raos,
    )
    LOG.info("loaded %s: %d freqs, %d headings, %d speeds", path.name, nw, nh, nu)
    return db
