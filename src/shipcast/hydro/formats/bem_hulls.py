"""Three Capytaine hulls of different form with lightly damped roll, for the validation gate.

* ``box_barge``: a rectangular barge (``capytaine.mesh_parallelepiped``);
* ``wigley_hull``: a ship-like Wigley hull y = ±B/2 (1 − (2x/L)²)(1 − (z/T)²), meshed here;
* ``vertical_cylinder``: a deep-draught vertical cylinder (a small spar), ``capytaine.mesh_vertical_cylinder``.

Each is a freely floating rigid body with its CG on the centreline, no viscous damping, its
inertia and hydrostatics from Capytaine, a lid for the irregular frequencies, and rotation
centre at the waterplane origin.  ``solve`` runs Capytaine's BEM on a frequency grid and
returns its dataset; write it with ``capytaine.export_dataset(path, ds, format="netcdf")``
(what ``shipcast.hydro.load_capytaine`` reads).

Optional extra: needs ``capytaine`` (the ``bem`` extra), imported lazily.  Lengths m, ω rad/s,
ρ kg/m³, g m/s².  Example data for tests and ``bench/validate_hulls.py``, not a hull designer.
"""

from __future__ import annotations

import logging

import numpy as np

LOG = logging.getLogger(__name__)

__all__ = ["HULLS", "box_barge", "wigley_hull", "vertical_cylinder", "particulars", "solve"]

RHO, G = 1025.0, 9.81


def _cpt():
    try:
        import capytaine as cpt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the Capytaine example hulls need the optional 'bem' extra: "
                          "pip install 'shipcast[bem]'") from exc
    return cpt


def rigid_body_inertia(*, mass: float, cog_z: float, gyration: tuple[float, float, float]) -> np.ndarray:
    """6×6 rigid-body inertia about the origin (Capytaine axes, z up) of ``mass`` kg with its CG at
    (0, 0, ``cog_z``) m and radii of gyration ``gyration`` (k_x, k_y, k_z) m about the CG (eq 42's form)."""
    r = np.array([0.0, 0.0, cog_z])
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[:3, 3:] = -mass * S
    M[3:, :3] = mass * S
    M[3:, 3:] = mass * np.diag(np.square(gyration)) - mass * S @ S
    return M


def _floating(mesh, *, cog_z: float, name: str, gyration: tuple[float, float, float] | None = None):
    cpt = _cpt()
    mesh = mesh.immersed_part()
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=mesh.generate_lid(z=-0.01 * max(1.0, abs(cog_z))),
                            dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.0, 0.0, cog_z), name=name)
    if gyration is None:  # Capytaine's: the displaced volume's own inertia (uniform density)
        body.inertia_matrix = body.compute_rigid_body_inertia(rho=RHO)
    else:  # a ballasted hull, whose CG is far from the centroid of its volume
        M = rigid_body_inertia(mass=RHO * float(mesh.volume), cog_z=cog_z, gyration=gyration)
        body.inertia_matrix = body.add_dofs_labels_to_matrix(M)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    return body


def box_barge(*, length: float = 40.0, beam: float = 8.0, draft: float = 3.0, cog_z: float = -1.0,
              resolution: tuple[int, int, int] = (16, 4, 4)):
    """Rectangular barge; ``cog_z`` m (z up, waterplane 0); ``resolution`` panels along (L, B, 2T)."""
    cpt = _cpt()
    mesh = cpt.mesh_parallelepiped(size=(length, beam, 2 * draft), center=(0, 0, 0), resolution=resolution)
    return _floating(mesh, cog_z=cog_z, name="box_barge")


def wigley_mesh(*, length: float, beam: float, draft: float, nx: int, nz: int):
    """Quadrilateral panels of a Wigley hull (both sides and a keel strip, from z = +``draft``/2 down to
    −``draft``, cut at the waterplane by the caller); ``nx`` (even) panels along, cosine-spaced towards the
    ends, ``nz`` down each side."""
    if nx % 2:
        raise ValueError(f"nx must be even (the hull is built fore-aft symmetric), got {nx!r}")
    cpt = _cpt()
    s = 0.5 * (1 - np.cos(np.linspace(0.0, np.pi, nx + 1)))  # finer at bow and stern
    x = length * (s - 0.5)
    z = np.linspace(0.5 * draft, -draft, nz + 1)
    zz = np.minimum(z, 0.0)
    half = 0.5 * beam * (1 - (2 * x[:, None] / length) ** 2) * (1 - (zz[None, :] / draft) ** 2)  # (nx+1, nz+1)
    half = np.maximum(half, 1e-3 * beam)  # a sliver at the ends keeps every panel non-degenerate
    verts, faces = [], []

    def vid(i, k, side):
        return (i * (nz + 1) + k) * 2 + side

    for i in range(nx + 1):
        for k in range(nz + 1):
            verts.append((x[i], +half[i, k], z[k]))
            verts.append((x[i], -half[i, k], z[k]))
    def mirror(v):  # the vertex at −x: x[nx − i] = −x[i] on the cosine spacing
        i, rest = divmod(v, 2 * (nz + 1))
        return (nx - i) * 2 * (nz + 1) + rest

    def side(v):  # the vertex on the other side (y -> −y)
        return v ^ 1

    # mirrored faces (a, b, c, d) -> (c', b', a', d'): reversed orientation with the same diagonal a–c, so that
    # non-planar quads get mirror-image panels and the hull is symmetric to round-off (port–starboard, fore–aft)
    for i in range(nx // 2, nx):  # fore half, port side (normal +y)
        for k in range(nz):
            faces.append((vid(i, k, 0), vid(i + 1, k, 0), vid(i + 1, k + 1, 0), vid(i, k + 1, 0)))
    faces += [(side(c), side(b), side(a), side(d)) for a, b, c, d in list(faces)]  # starboard (normal −y)
    for i in range(nx // 2, nx):  # keel strip, normal −z (flat)
        faces.append((vid(i, nz, 0), vid(i + 1, nz, 0), vid(i + 1, nz, 1), vid(i, nz, 1)))
    faces += [(mirror(c), mirror(b), mirror(a), mirror(d)) for a, b, c, d in list(faces)]  # aft half
    return cpt.Mesh(vertices=np.array(verts), faces=np.array(faces), name="wigley")


def wigley_hull(*, length: float = 60.0, beam: float = 8.0, draft: float = 3.5, cog_z: float = -0.45,
                nx: int = 20, nz: int = 5):
    """Ship-like Wigley hull (module doc); ``cog_z`` m (z up, waterplane 0)."""
    return _floating(wigley_mesh(length=length, beam=beam, draft=draft, nx=nx, nz=nz), cog_z=cog_z, name="wigley")


def vertical_cylinder(*, radius: float = 6.0, draft: float = 8.0, cog_z: float = -6.5,
                      gyration: tuple[float, float, float] = (6.5, 6.5, 3.5),
                      resolution: tuple[int, int, int] = (3, 16, 8)):
    """Vertical cylinder of ``radius`` and ``draft`` m (a small ballasted spar), CG at ``cog_z`` m with radii of
    gyration ``gyration`` m about it; ``resolution`` (radial, angular, vertical) panels."""
    cpt = _cpt()
    mesh = cpt.mesh_vertical_cylinder(length=2 * draft, radius=radius, center=(0, 0, 0), resolution=resolution)
    return _floating(mesh, cog_z=cog_z, name="vertical_cylinder", gyration=gyration)


#: hull name -> builder with its default (test-size) particulars
HULLS = {"box_barge": box_barge, "wigley": wigley_hull, "vertical_cylinder": vertical_cylinder}


def particulars(body) -> dict[str, float]:
    """``Lpp``, ``B``, ``T`` (m) of ``body``'s immersed mesh: its x and y extents and its depth below the
    waterplane (what an MSS ``main`` struct needs; Capytaine stores no ship dimensions)."""
    v = np.asarray(body.mesh.vertices, dtype=float)
    return {"Lpp": float(np.ptp(v[:, 0])), "B": float(np.ptp(v[:, 1])), "T": float(-v[:, 2].min())}


def solve(body, *, omega: np.ndarray, headings_rad=(np.pi / 2, 0.75 * np.pi, np.pi), limits: bool = False):
    """Capytaine dataset of ``body`` at ``omega`` (n,) rad/s for shipcast headings β ``headings_rad``
    (database convention, π = head seas; Capytaine's wave_direction is −β, see ``capytaine_io``).

    ``limits``: also solve the radiation at ω = 0 and ω = ∞ (A(0), A(∞): what an MSS file in the
    WAMIT-derived layout carries) and put the hull's ``particulars`` in the dataset's attributes (they
    become the database's ``main``)."""
    cpt = _cpt()
    import xarray as xr

    omega = np.asarray(omega, dtype=float)
    if limits:
        omega = np.concatenate([[0.0], omega[(omega > 0) & np.isfinite(omega)], [np.inf]])
    wave_direction = np.mod(-np.asarray(headings_rad, dtype=float), 2 * np.pi)
    grid = xr.Dataset(coords={"omega": omega, "wave_direction": np.sort(wave_direction),
                              "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [RHO], "g": [G]})
    ds = cpt.BEMSolver().fill_dataset(grid, body, progress_bar=False)
    if limits:
        ds.attrs.update(particulars(body))
    return ds


def export_netcdf(ds, path) -> None:
    """Write a :func:`solve` dataset as Capytaine NetCDF (what ``shipcast.hydro.load_database`` reads)."""
    _cpt().export_dataset(path, ds, format="netcdf")
