"""Capytaine NetCDF loader (optional ``bem`` extra): a small box solved inside the test.

Skips when capytaine is not installed (the ``test`` extra pulls in ``bem``, so CI runs it).  Expected values are
long-wave limits of linear potential theory in shipcast's conventions (b axes x fwd, y stbd,
z down; e^{+iωt}; β the direction the waves travel, from x toward starboard).
"""

from __future__ import annotations

import numpy as np
import pytest

cpt = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
xr = pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")

from shipcast.hydro import VesselDataError, load_capytaine, load_database  # noqa: E402
from shipcast.hydro.frequency_domain import solve_rao  # noqa: E402

RHO, G = 1025.0, 9.81
L, B_, T = 4.0, 2.0, 1.5


@pytest.fixture(scope="module")
def box_file(tmp_path_factory):
    mesh = cpt.mesh_parallelepiped(size=(L, B_, 2.0), center=(0.0, 0.0, 1.0 - T), resolution=(8, 4, 4))
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.0, 0.0, -0.9)).immersed_part()
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=RHO)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    grid = xr.Dataset(coords={"omega": [0.1, 0.6, 1.0, 1.5], "wave_direction": [0.0, np.pi / 2],
                              "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [RHO], "g": [G]})
    ds = cpt.BEMSolver().fill_dataset(grid, body)
    path = tmp_path_factory.mktemp("capy") / "box.nc"
    cpt.export_dataset(path, ds, format="netcdf")
    return path


def test_box_loads_in_shipcast_conventions(box_file):
    db = load_database(box_file)
    assert db.added_mass.shape == (1, 4, 6, 6) and db.force_rao.shape == (1, 2, 4, 6)
    np.testing.assert_allclose(db.headings, [0.0, 1.5 * np.pi])  # wave_direction π/2 (toward port) -> β = 270°
    np.testing.assert_allclose(db.mass, RHO * L * B_ * T, rtol=1e-9)
    np.testing.assert_allclose(db.r_cg, [0.0, 0.0, 0.9])  # CG 0.9 m below the waterplane: +z in b axes
    np.testing.assert_allclose(db.restoring[0, 2, 2], RHO * G * L * B_, rtol=1e-9)  # C33 = ρ g A_wp
    # added mass symmetric up to the coarse mesh's discretisation (A15 vs A51 differ by ~1 %:
    # within 2 % of sqrt(A_ii A_jj)).  (Capytaine's surge-pitch *damping* is asymmetric by
    # 10-20 % at this and at a 4x finer mesh, so B is checked against the raw file instead.)
    X = db.added_mass[0]
    d = np.sqrt(np.abs(np.einsum("wii->wi", X)))
    assert np.all(np.abs(X - np.transpose(X, (0, 2, 1))) <= 0.02 * np.einsum("wi,wj->wij", d, d))
    # the axis change is exactly T X T with T = diag(1, -1, -1, 1, -1, -1) (eq 40's R_x(π))
    raw = xr.open_dataset(box_file).load()
    order = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    Braw = raw["radiation_damping"].sel(influenced_dof=order, radiating_dof=order).values
    s = np.array([1, -1, -1, 1, -1, -1.0])
    np.testing.assert_allclose(db.damping[0], s[None, :, None] * Braw * s[None, None, :], rtol=1e-12)
    assert np.all(np.einsum("wii->wi", db.damping[0])[:, :3] >= -1e-6 * np.abs(db.damping).max())


def test_long_wave_limits(box_file):
    db = load_capytaine(box_file)
    k0 = 0.1 ** 2 / G  # kT = 1.5e-3: the long-wave limit to 0.2 %
    F0 = db.force_rao[0, :, 0]  # ω = 0.1 rad/s, both headings
    # heave: a crest (ζ > 0) lifts the box: force −ρ g A_wp along z down, in phase with ζ
    np.testing.assert_allclose(F0[:, 2], -RHO * G * L * B_ * np.exp(-k0 * T), rtol=5e-3, atol=5e-3 * RHO * G * L * B_)
    # horizontal force ∝ particle acceleration, +i along the direction the waves travel (e^{+iωt})
    assert F0[0, 0].imag > 0 and abs(F0[0, 0].real) < 1e-3 * abs(F0[0, 0])  # β = 0: toward +x
    assert F0[1, 1].imag < 0  # β = 270°: toward port, i.e. −y in b axes
    X = solve_rao(db, omega=[0.1], heading=0.0, viscous=False)[0]
    np.testing.assert_allclose(X[2], -1.0, atol=0.01)  # heave follows the wave: η3 = −ζ with z down


def test_bad_dataset_names_the_field(box_file, tmp_path):
    ds = xr.open_dataset(box_file).load().drop_vars("inertia_matrix")
    p = tmp_path / "noinertia.nc"
    ds.to_netcdf(p)
    with pytest.raises(VesselDataError, match="no 'inertia_matrix'"):
        load_capytaine(p)
