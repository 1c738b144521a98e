"""Load a Capytaine BEM dataset (NetCDF) into a ``VesselDatabase`` (optional ``bem`` extra).

Capytaine's dataset layout (``capytaine.assemble_dataset`` / ``BEMSolver.fill_dataset``,
written with ``capytaine.io.xarray.separate_complex_values(ds).to_netcdf(path)``):

* coordinates ``omega`` (rad/s), ``wave_direction`` (rad), ``radiating_dof``,
  ``influenced_dof`` (names "Surge" … "Yaw" for rigid-body DOFs), ``rotation_center`` and
  ``center_of_mass`` over ``space_coordinate``, scalars ``rho``, ``g``, ``forward_speed``;
* ``added_mass``, ``radiation_damping`` (omega, influenced_dof, radiating_dof);
* ``excitation_force`` (or ``diffraction_force`` + ``Froude_Krylov_force``)
  (omega, wave_direction, influenced_dof), complex — split over a ``complex`` = re/im
  dimension in the NetCDF file;
* optionally ``inertia_matrix`` and ``hydrostatic_stiffness`` (influenced_dof, radiating_dof).
* ``omega`` may include 0 and ``inf`` (Capytaine solves radiation there, not diffraction):
  those added masses become ``added_mass_zero``/``added_mass_inf``, and the grid is the finite,
  positive frequencies.
* particulars: dataset attributes ``Lpp``, ``B``, ``T`` (m), when present, go to ``main``
  (Capytaine itself stores no ship dimensions).

Conversions to shipcast's conventions (``database.py``):

* time: Capytaine uses e^{−iωt}; shipcast e^{+iωt} → complex conjugate;
* axes: Capytaine x forward, y port, z up → b axes with T = diag(1, −1, −1, 1, −1, −1)
  (R_x(π), as SEAWAY's eq 40);
* heading: Capytaine's wave_direction is the propagation angle from x toward y (port);
  in b axes (y starboard) that is β = −β_capytaine (mod 2π);
* reference point: the dataset's ``rotation_center``; r_cg = center_of_mass − rotation_center.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from .. import frames
from ..database import VesselDatabase, VesselDataError
from .wamit import write_wamit_frc, write_wamit_gdf

LOG = logging.getLogger(__name__)

__all__ = ["load_capytaine", "from_capytaine_dataset", "export_wamit_set", "BEM_EXTRA_HINT"]

BEM_EXTRA_HINT = "install the optional 'bem' extra: pip install 'shipcast[bem]' (capytaine, xarray, netCDF4)"
_CAPY_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")


def _xarray():
    try:
        import xarray as xr
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(f"reading Capytaine datasets needs xarray and netCDF4; {BEM_EXTRA_HINT}") from exc
    return xr


def _complex(ds, name: str):
    da = ds[name]
    if "complex" in da.dims:
        return da.sel(complex="re") + 1j * da.sel(complex="im")
    return da


def load_capytaine(path: str | Path, *, name: str | None = None) -> VesselDatabase:
    """Read a Capytaine NetCDF file (see module doc) into a ``VesselDatabase``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"Capytaine dataset not found: {path}")
    xr = _xarray()
    try:
        ds = xr.open_dataset(path).load()
    except (OSError, ValueError) as exc:
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise VesselDataError(f"{path.name}: not a readable NetCDF dataset ({first}); {BEM_EXTRA_HINT}") from exc
    return from_capytaine_dataset(ds, name=name or path.stem, source=str(path))


def from_capytaine_dataset(ds, *, name: str = "capytaine", source: str = "xarray dataset") -> VesselDatabase:
    """Convert an in-memory Capytaine ``xarray.Dataset`` (complex merged or split)."""
    for need in ("added_mass", "radiation_damping", "omega", "wave_direction", "radiating_dof", "influenced_dof"):
        if need not in ds.variables:
            raise VesselDataError(f"{source}: Capytaine dataset has no {need!r}")
    for coord in ("radiating_dof", "influenced_dof"):
        names = [str(v) for v in ds[coord].values]
        missing = [d for d in _CAPY_DOFS if d not in names]
        if missing:
            raise VesselDataError(f"{source}: {coord} lacks rigid-body DOFs {missing} (has {names})")
    sel = {"radiating_dof": list(_CAPY_DOFS), "influenced_dof": list(_CAPY_DOFS)}
    ds = ds.sortby("omega")
    omega_all = np.asarray(ds["omega"].values, dtype=float)
    if np.any(np.isnan(omega_all)) or np.any(omega_all < 0):
        raise VesselDataError(f"{source}: omega must be >= 0 rad/s (0 and inf allowed), got {omega_all.tolist()}")
    if omega_all.size > 1 and np.any(np.diff(omega_all) <= 0):
        raise VesselDataError(f"{source}: duplicate omega values {omega_all.tolist()}")
    finite = np.isfinite(omega_all) & (omega_all > 0)
    if finite.sum() < 1:
        raise VesselDataError(f"{source}: no finite, positive omega (rad/s) in {omega_all.tolist()}")
    limits = {k: ds.isel(omega=int(np.flatnonzero(m)[0])) for k, m in
              (("zero", omega_all == 0), ("inf", np.isinf(omega_all))) if m.any()}
    ds = ds.isel(omega=np.flatnonzero(finite))
    omega = omega_all[finite]
    T = frames.T_SEAWAY  # R_x(π): x fwd, y port, z up  ->  x fwd, y stbd, z down
    A = ds["added_mass"].sel(**sel).transpose("omega", "influenced_dof", "radiating_dof").values
    B = ds["radiation_damping"].sel(**sel).transpose("omega", "influenced_dof", "radiating_dof").values
    if "excitation_force" in ds.variables:
        F = _complex(ds, "excitation_force")
    elif "diffraction_force" in ds.variables and "Froude_Krylov_force" in ds.variables:
        F = _complex(ds, "diffraction_force") + _complex(ds, "Froude_Krylov_force")
    else:
        F = None
    if F is not None:
        F = F.sel(influenced_dof=list(_CAPY_DOFS)).transpose("omega", "wave_direction", "influenced_dof").values
    beta_c = np.asarray(ds["wave_direction"].values, dtype=float).reshape(-1)
    beta = np.mod(-beta_c, 2 * np.pi)
    order = np.argsort(beta)
    if np.any(np.diff(beta[order]) <= 0):
        raise VesselDataError(f"{source}: wave directions coincide modulo 2π: {beta_c.tolist()}")
    rc = np.asarray(ds["rotation_center"].values, dtype=float) if "rotation_center" in ds.variables else np.zeros(3)
    cg = np.asarray(ds["center_of_mass"].values, dtype=float) if "center_of_mass" in ds.variables else rc
    r_cg = frames.R_SEAWAY @ (cg - rc)
    if "inertia_matrix" not in ds.variables:
        raise VesselDataError(f"{source}: no 'inertia_matrix' (set body.inertia_matrix before solving)")
    M = ds["inertia_matrix"].sel(**sel).transpose("influenced_dof", "radiating_dof").values
    C = None
    if "hydrostatic_stiffness" in ds.variables:
        C = ds["hydrostatic_stiffness"].sel(**sel).transpose("influenced_dof", "radiating_dof").values
    speed = float(ds["forward_speed"].values) if "forward_speed" in ds.variables else 0.0
    rho = float(ds["rho"].values) if "rho" in ds.variables else 1025.0
    g = float(ds["g"].values) if "g" in ds.variables else 9.81
    for nm, arr in (("added_mass", A), ("radiation_damping", B), ("inertia_matrix", M), ("hydrostatic_stiffness", C),
                    ("excitation_force", F)):
        if arr is not None and not np.all(np.isfinite(arr)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            raise VesselDataError(f"{source}: {nm} contains NaN/inf at index {bad}")
    A_lim = {}
    for k, dsk in limits.items():
        Ak = dsk["added_mass"].sel(**sel).transpose("influenced_dof", "radiating_dof").values
        if not np.all(np.isfinite(Ak)):
            raise VesselDataError(f"{source}: added_mass at omega = {'0' if k == 'zero' else 'inf'} contains NaN/inf")
        A_lim[f"added_mass_{k}"] = frames.rotate_matrix(T, Ak)[None]
    main = {}
    for k in ("Lpp", "B", "T"):
        if k in ds.attrs:
            val = float(ds.attrs[k])
            if not (np.isfinite(val) and val > 0):
                raise VesselDataError(f"{source}: attribute {k} must be a length > 0 m, got {ds.attrs[k]!r}")
            main[k] = val
    force = None
    if F is not None:
        force = np.conj(frames.rotate_vector(T, F))[:, order].transpose(1, 0, 2)[None]  # (1, nh, nw, 6)
    try:
        return VesselDatabase(
            name=name, freqs=omega, headings=beta[order], velocities=[speed],
            mrb=frames.rotate_matrix(T, M), r_cg=r_cg, rho=rho, g=g,
            reference=f"Capytaine rotation_center {rc.tolist()} m (x fwd, y port, z up); b axes x fwd, y stbd, z down",
            added_mass=frames.rotate_matrix(T, A)[None], damping=frames.rotate_matrix(T, B)[None],
            restoring=None if C is None else frames.rotate_matrix(T, C)[None],
            force_rao=force, source=source, main=main, **A_lim,
            notes=("Capytaine e^{-iωt} -> e^{+iωt}: complex conjugate",
                   "Capytaine axes (x fwd, y port, z up) -> b axes with T = diag(1,-1,-1,1,-1,-1) (R_x(π))",
                   "wave_direction β_c -> β = -β_c (mod 2π)"))
    except VesselDataError as exc:
        raise VesselDataError(f"{source}: {exc}") from None


def export_wamit_set(ds, body, stem: str | Path) -> Path:
    """Write a solved Capytaine dataset as a WAMIT output set ``stem.{1,3,hst,gdf,frc}`` (ULEN = 1 m).

    The ``.1``, ``.3`` and ``.hst`` come from Capytaine's own writer
    (``capytaine.io.wamit.export_to_wamit``), the ``.gdf`` (``body.mesh``'s panels) and the
    alternative-2 ``.frc`` (``body.inertia_matrix`` about the rotation centre, ``ds.rho``) from
    ``shipcast.hydro.wamit``.  ``ds`` must be at zero speed with one rho and g.  Note: Capytaine 3.0
    writes the ``.1`` with I = radiating DOF, so ``load_wamit`` reads Aᵀ, Bᵀ of the dataset
    (docs/validation_vessel.md, Database layouts).  Returns the stem.
    """
    try:
        from capytaine.io.wamit import export_to_wamit
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(f"writing WAMIT files from Capytaine needs capytaine; {BEM_EXTRA_HINT}") from exc
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    export_to_wamit(ds, str(stem), exports=("1", "3", "hst"))
    for suf in (".1", ".3", ".hst"):
        if not stem.with_name(stem.name + suf).is_file():  # Capytaine logs a warning and goes on
            raise VesselDataError(f"{stem.name}{suf}: Capytaine's WAMIT export did not write it (see its log)")
    mesh = body.mesh
    write_wamit_gdf(stem.with_name(stem.name + ".gdf"), mesh.vertices[mesh.faces], ulen=1.0, g=float(ds["g"].values))
    M = body.inertia_matrix.sel(influenced_dof=list(_CAPY_DOFS), radiating_dof=list(_CAPY_DOFS)).values
    write_wamit_frc(stem.with_name(stem.name + ".frc"), rho=float(ds["rho"].values), r_cg=body.center_of_mass,
                    mass_matrix=M)
    return stem
