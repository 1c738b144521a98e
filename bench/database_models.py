"""Fit errors of the database filter model (notes/validation_models.md, "Reduced-order models from a database").

For the S-175 (MSS, both groups, zero speed and 5 m/s) and a Capytaine box (40 x 8 x 3 m, CG 1 m below the
waterline, mesh (16, 4, 4) with a lid, 40 frequencies 0.05-2.0 rad/s, no viscous damping) prints, per model,
the fit report (order, band, spectrum-weighted error of each force fit) and the model's JONSWAP-weighted
error against the database's frequency-domain solution (``solve_rao``, exact A(ω), B(ω)) with constant
A, B and with radiation states; then the build time against a warm cache hit.

    PYTHONPATH=src .venv/bin/python bench/database_models.py
"""

from __future__ import annotations

import math
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from shipcast.models.database.database_model import build_database_model, database_filter_model, fd_rao, model_rao
from shipcast.models.fit.fit_report import FitError
from shipcast.models.cache.model_cache import ModelCache
from shipcast.models.database.s175 import s175_database
from shipcast.sea.spectra import jonswap


def box_database(folder: Path):
    """The package's box barge (shipcast.hydro.bem_hulls), 40 frequencies 0.05-2.0 rad/s, β 90/135/180°."""
    from shipcast.hydro import load_database
    from shipcast.hydro.formats.bem_hulls import box_barge, export_netcdf, solve

    path = folder / "box40.nc"
    export_netcdf(solve(box_barge(), omega=np.linspace(0.05, 2.0, 40)), path)
    return load_database(path)


def weighted(Xm, X, S):
    return [math.sqrt(np.sum(S * np.abs(Xm[:, j] - X[:, j]) ** 2) / np.sum(S * np.abs(X[:, j]) ** 2))
            for j in range(X.shape[1])]


def case(db, group, *, phi_deg, hs, wm, speed=0.0, radiation=True, **kw):
    phi = math.radians(phi_deg)
    try:
        m, rep = build_database_model(db, group=group, heading=phi, hs=hs, wm=wm, speed=speed, spectrum="jonswap", **kw)
    except FitError as exc:
        print(f"| {db.name} | {group} | {phi_deg:g} | {speed:g} | refused: {exc} |")
        return
    w = np.linspace(*[f.band for f in rep.forces if f.status == "fitted"][0], 300)
    if speed:  # wave frequencies of the encounter band (β = π − φ): solve ω_e = ω − ω²U cos β / g
        c = speed * math.cos(math.pi - phi) / db.g
        w = (1 - np.sqrt(1 - 4 * c * w)) / (2 * c) if abs(c) > 1e-12 else w
    S = jonswap(w, hs=hs, wp=wm)
    X = fd_rao(db, w, rep.model_dofs, heading=phi, speed=speed)
    e_c = weighted(model_rao(m, w, rep.model_dofs), X, S)
    e_r = [float("nan")] * len(e_c)
    if radiation and speed == 0.0:
        mr, _ = build_database_model(db, group=group, heading=phi, hs=hs, wm=wm, spectrum="jonswap", hydro="radiation", **kw)
        e_r = weighted(model_rao(mr, w, rep.model_dofs), X, S)
    cc = dict(rep.constant_coefficient_error)
    for j, d in enumerate(rep.model_dofs):
        f = rep.force(d)
        print(f"| {db.name} | {group} | {phi_deg:g} | {speed:g} | {d} | {f.order} | {f.band[0]:.3f}-{f.band[1]:.3f} | "
              f"{100 * f.weighted_error:.2f} | {f.status} | {100 * cc[d]:.1f} | {100 * e_c[j]:.1f} | {100 * e_r[j]:.1f} |")


def main() -> None:
    warnings.simplefilter("ignore")
    s175 = s175_database()
    print("| vessel | group | φ deg | U m/s | DOF | order | band rad/s | fit error % | status | "
          "constant A/B alone vs FD % | model vs FD %, constant A/B | model vs FD %, radiation |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for group, phi in (("heave-pitch", 45.0), ("sway-roll-yaw", 60.0), ("sway-roll-yaw", 90.0)):
        case(s175, group, phi_deg=phi, hs=5.0, wm=0.56)
    for group, phi in (("heave-pitch", 45.0), ("sway-roll-yaw", 60.0)):
        case(s175, group, phi_deg=phi, hs=5.0, wm=0.56, speed=5.0)
    with tempfile.TemporaryDirectory() as tmp:
        box = box_database(Path(tmp))
        for group in ("heave-pitch", "sway-roll-yaw"):
            case(box, group, phi_deg=45.0, hs=2.0, wm=0.8, force_order=4)
        cache = ModelCache(Path(tmp) / "cache")
        kw = dict(group="heave-pitch", speed=0.0, heading=math.radians(45.0), hs=5.0, wm=0.56, spectrum="jonswap")
        for label in ("cold (build + store)", "warm (hit)"):
            t = time.perf_counter()
            database_filter_model(s175, **kw, cache=cache)
            print(f"S-175 heave-pitch model, cache {label}: {time.perf_counter() - t:.3f} s")


if __name__ == "__main__":
    main()
