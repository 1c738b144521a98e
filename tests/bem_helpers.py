"""A coarse Capytaine box for the tests that need a second, BEM-solved vessel (not a test file itself)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


def box40_netcdf(folder: Path) -> Path:
    """Box 40 x 8 x 3 m, CG 1 m below the waterline (reference point at the waterline: surge couples to
    pitch), no viscous damping (so a lightly damped roll), mesh (16, 4, 4) with a lid, 12 frequencies
    0.15-2.0 rad/s, β 90/135/180°, solved by Capytaine and written as ``folder/box40.nc``."""
    cp = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
    xr = pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")
    rho, g = 1025.0, 9.81
    mesh = cp.mesh_parallelepiped(size=(40.0, 8.0, 6.0), center=(0, 0, 0), resolution=(16, 4, 4)).immersed_part()
    body = cp.FloatingBody(mesh=mesh, lid_mesh=mesh.generate_lid(z=-0.01),
                           dofs=cp.rigid_body_dofs(rotation_center=(0, 0, 0)), center_of_mass=(0, 0, -1.0))
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=rho)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=rho, g=g)
    grid = xr.Dataset(coords={"omega": np.linspace(0.15, 2.0, 12), "wave_direction": [np.pi, 1.25 * np.pi, 1.5 * np.pi],
                              "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [rho], "g": [g]})
    ds = cp.BEMSolver().fill_dataset(grid, body, progress_bar=False)
    path = Path(folder) / "box40.nc"
    cp.export_dataset(path, ds, format="netcdf")
    return path
