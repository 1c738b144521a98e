"""One Capytaine body, two routes: a WAMIT-derived MSS .mat and Capytaine's own WAMIT export.

    PYTHONPATH=src .venv/bin/python bench/loaders_crosscheck.py [--resolution 6,3,3] [--freqs 4]

Solves a box (4 × 2 m, draught 1.5 m, CG (0.2, 0, −0.9) m off the WAMIT origin) at ω = 0, the
given number of finite frequencies in 0.5–1.7 rad/s, and ω = ∞, five headings 0–180°, then:

* NetCDF (``cpt.export_dataset``) -> ``load_capytaine`` -> ``write_mss_mat(layout="wamit")`` -> ``load_mss_mat``;
* ``export_wamit_set``: Capytaine's ``export_to_wamit`` (.1, .3, .hst) + a .gdf and .frc -> ``load_wamit``.

Prints the worst elementwise relative difference of each quantity at the WAMIT origin (entries below
1e-6 of the largest compared absolutely), the A/B ones against the transpose (Capytaine 3.0 writes
``I`` = radiating_dof in the .1 file), and what reading A as written would cost.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import capytaine as cpt
import xarray as xr

from shipcast.hydro import load_capytaine, load_mss_mat, load_wamit, write_mss_mat
from shipcast.hydro.formats.capytaine_io import export_wamit_set


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-6 * np.abs(b).max())))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="6,3,3", help="panels along x, y, z of the box (default %(default)s)")
    ap.add_argument("--freqs", type=int, default=4, help="finite frequencies (default %(default)s)")
    args = ap.parse_args()
    res = tuple(int(x) for x in args.resolution.split(","))
    rho, g = 1025.0, 9.81
    mesh = cpt.mesh_parallelepiped(size=(4.0, 2.0, 2.0), center=(0.0, 0.0, -0.5), resolution=res)
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.2, 0.0, -0.9)).immersed_part()
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=rho)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=rho, g=g)
    omega = [0.0, *np.linspace(0.5, 1.7, args.freqs), np.inf]
    grid = xr.Dataset(coords={"omega": omega, "wave_direction": np.linspace(0.0, np.pi, 5),
                              "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [rho], "g": [g]})
    ds = cpt.BEMSolver().fill_dataset(grid, body, progress_bar=False)
    ds.attrs.update(Lpp=4.0, B=2.0, T=1.5)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        cpt.export_dataset(d / "box.nc", ds, format="netcdf")
        dm = load_mss_mat(write_mss_mat(load_capytaine(d / "box.nc"), d / "box.mat", layout="wamit"))
        dw = load_wamit(export_wamit_set(ds, body, d / "box"))
    dm0 = dm.at_point(-dw.r_cg, reference="WAMIT origin")
    tr = lambda X: np.swapaxes(X, -1, -2)  # noqa: E731
    print(f"box {res} panels {body.mesh.nb_faces}, {dw.freqs.size} finite frequencies, {dw.headings.size} headings")
    print("| quantity | worst relative difference, .mat vs WAMIT set |")
    print("|---|---|")
    for name, a, b in (("A(ω) (against Aᵀ of the .1 file)", tr(dw.added_mass), dm0.added_mass),
                       ("B(ω) (against Bᵀ)", tr(dw.damping), dm0.damping),
                       ("A(0) (against Aᵀ)", tr(dw.added_mass_zero), dm0.added_mass_zero),
                       ("A(∞) (against Aᵀ)", tr(dw.added_mass_inf), dm0.added_mass_inf),
                       ("C", dw.restoring, dm0.restoring), ("excitation F(ω, β)", dw.force_rao, dm0.force_rao),
                       ("MRB", dw.mrb, dm0.mrb)):
        print(f"| {name} | {rel(a, b):.2e} |")
    asym = np.abs(dw.added_mass - dm0.added_mass).max() / np.abs(dm0.added_mass).max()
    print(f"| A(ω) read as written (no transpose): max abs difference / max abs A | {asym:.2e} |")


if __name__ == "__main__":
    main()
