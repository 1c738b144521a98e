"""A database vessel in heave-pitch at zero speed in a realistic sea: the filter's error/σ per DOF and heading, and
the filter model's heave/pitch RAO against the frequency-domain solution over the sea's band.

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python bench/vessel_heave_pitch.py [--file tests/data/supply.mat]
        [--headings 180,135,60] [--seeds 175,176] [--hs 3] [--wm 0.75] [--duration 1500] [--no-run]
        [--no-heave-slow-state]

The runs are those of ``bench/vessel_station_keeping.py`` (one in-process ``shipcast run`` per heading and seed,
JONSWAP γ 3.3, long-crested, sensors at 0.1 s, scored after 300 s) in the heave-pitch group.  The RAO columns use
the model the run's filter uses (the vessel's ``filter_model`` at the run's sea, station keeping included, without the slow
states of the held DOFs, which add nothing at wave frequencies) against
:func:`shipcast.models.database_model.fd_rao` of the same (held) database: the JONSWAP-weighted relative error
‖X_m − X_fd‖_S / ‖X_fd‖_S over the band where S ≥ 1 % of its peak, and the largest |X_m − X_fd| / |X_fd| over
0.8–1.2 rad/s.  ``--no-run``: the RAO table only.  ``--no-heave-slow-state``: the runs without the filter's slow
heave state (``LOW_FREQUENCY_SIGMA_HEAVE_PER_HS`` = 0), the comparison of docs/validation_vessel.md.  Prints Markdown.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from vessel_station_keeping import run_case  # noqa: E402

from shipcast.models.database.database_model import fd_rao, force_fits, model_rao, sea_spectrum  # noqa: E402
import shipcast.vessel.database as vessel_database  # noqa: E402
from shipcast.vessel.database import DatabaseVessel  # noqa: E402

DOFS = ("heave", "pitch")


def rao_errors(vessel: DatabaseVessel, *, heading_deg: float, hs: float, wm: float) -> dict:
    """{dof: (S-weighted relative error, max relative error over 0.8-1.2 rad/s)} and the force fits' orders."""
    phi = math.radians(heading_deg)
    slow, vessel.low_frequency_sigma = vessel.low_frequency_sigma, None  # the wave-frequency model (one noise input)
    try:
        model = vessel.filter_model("heave-pitch", speed_m_s=0.0, heading_rad=phi, hs_m=hs, wm_rad_s=wm)
    finally:
        vessel.low_frequency_sigma = slow
    db = vessel._held_database(vessel.station_keeping("heave-pitch"))
    S = sea_spectrum("jonswap", hs=hs, wm=wm)
    w = np.linspace(0.2, min(3.0, float(db.freqs[-1])), 561)
    Sw = S(w)
    band = Sw >= 0.01 * Sw.max()
    w, Sw = w[band], Sw[band]
    Xm, Xf = model_rao(model, w, DOFS), fd_rao(db, w, DOFS, heading=phi)
    mid = (w >= 0.8) & (w <= 1.2)
    out = {}
    for j, d in enumerate(DOFS):
        e = np.abs(Xm[:, j] - Xf[:, j])
        out[d] = (math.sqrt(float(np.sum(Sw * e**2) / np.sum(Sw * np.abs(Xf[:, j]) ** 2))),
                  float(np.max(e[mid] / np.abs(Xf[mid, j]))))
    out["orders"] = {f.dof: f.order for f in force_fits(model)}
    out["hydro"] = model.meta.get("hydro")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, default=Path(__file__).resolve().parents[1] / "tests" / "data" / "supply.mat")
    ap.add_argument("--headings", default="180,135,60", help="report headings phi, deg (0 head seas)")
    ap.add_argument("--seeds", default="175,176")
    ap.add_argument("--hs", type=float, default=3.0)
    ap.add_argument("--wm", type=float, default=0.75, help="JONSWAP peak frequency, rad/s")
    ap.add_argument("--duration", type=float, default=1500.0, help="sea time, s")
    ap.add_argument("--no-run", action="store_true", help="the RAO table only")
    ap.add_argument("--no-heave-slow-state", action="store_true", help="runs without the filter's slow heave state")
    args = ap.parse_args(argv)
    if args.no_heave_slow_state:
        vessel_database.LOW_FREQUENCY_SIGMA_HEAVE_PER_HS = 0.0
    headings = [float(h) for h in args.headings.split(",")]
    vessel = DatabaseVessel(args.file.resolve())
    print(f"{args.file.name} heave-pitch, JONSWAP Hs {args.hs:g} m, wp {args.wm:g} rad/s, zero speed\n")
    print("| phi deg | hydro | force orders | heave RAO err (S-weighted) | heave max 0.8-1.2 | pitch RAO err | "
          "pitch max 0.8-1.2 |")
    print("|---|---|---|---|---|---|---|")
    for h in headings:
        r = rao_errors(vessel, heading_deg=h, hs=args.hs, wm=args.wm)
        orders = ", ".join(f"{d} {o}" for d, o in r["orders"].items())
        print(f"| {h:g} | {r['hydro']} | {orders} | {100 * r['heave'][0]:.1f} % | {100 * r['heave'][1]:.0f} % | "
              f"{100 * r['pitch'][0]:.1f} % | {100 * r['pitch'][1]:.0f} % |", flush=True)
    if args.no_run:
        return
    print("\n| phi deg | seed | heave error/σ | pitch error/σ |")
    print("|---|---|---|---|")
    for h in headings:
        for seed in (int(s) for s in args.seeds.split(",")):
            with tempfile.TemporaryDirectory() as tmp:
                r = run_case(Path(tmp), file=args.file.resolve(), group="heave-pitch", hs=args.hs, wm=args.wm,
                             heading_deg=h, duration_s=args.duration, seed=seed)
            e = r["estimation"]
            print(f"| {h:g} | {seed} | {e['heave']['ratio']:.3f} | {e['pitch']['ratio']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
