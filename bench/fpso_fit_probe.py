"""The FPSO's filter model at one heading over a few peak periods, Hs 3.5 m, hydro "constant": which order and which
fit (band fit, refit, force-spectrum fit, in-band refit) each force gets, its sea-variance ratio and in-band error.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/fpso_fit_probe.py [--group heave-pitch] [--heading 0] [TP ...]

Head seas, heave-pitch (the default; Tp 9-13 s) show the force-spectrum fit of the heave at Tp 11 s; beam seas,
``--group sway-roll-yaw --heading=-90`` (Tp 10-12 s), the in-band refit of the roll.  It wraps the fits of
``shipcast.models.database.database_model`` to print each order's attempt (a diagnostic, not a test); the force
fits do not depend on ``hydro``.
"""
import argparse
import math
import time
from pathlib import Path

from shipcast.hydro import load_database
from shipcast.models.database import database_model as dm


def spy(name, orig):
    def wrapped(db_, **kw):
        try:
            r = orig(db_, **kw)
            err = dm.band_error(r[0], kw["we_fit"], kw["F"], kw["Sfit"])
            print(f"  {name} order {kw['order']} {kw['dof']}: ok, ratio {r[1]:.3g}, {r[2]}, in-band error {err:.3g}")
            return r
        except dm.FitError as e:
            print(f"  {name} order {kw['order']} {kw['dof']}: FAIL ...{str(e)[-260:]}")
            raise
    return wrapped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--group", default="heave-pitch", choices=("heave-pitch", "sway-roll-yaw"))
    ap.add_argument("--heading", type=float, default=None, help="report heading, deg (0 for heave-pitch, -90 else)")
    ap.add_argument("tp", type=float, nargs="*", help="peak periods, s")
    a = ap.parse_args()
    heading = a.heading if a.heading is not None else (0.0 if a.group == "heave-pitch" else -90.0)
    tps = a.tp or ((9.0, 10.0, 11.0, 12.0, 13.0) if a.group == "heave-pitch" else (10.0, 11.0, 12.0))
    db = load_database(Path(__file__).resolve().parents[1] / "tests/data/wamit/fpso/fpso.toml")
    dm._fit_dof = spy("band", dm._fit_dof)
    dm._fit_dof_force_spectrum = spy("force-spectrum", dm._fit_dof_force_spectrum)
    dm._fit_dof_refit_in_band = spy("refit-in-band", dm._fit_dof_refit_in_band)
    for tp in tps:
        print("== Tp", tp)
        t0 = time.perf_counter()
        try:
            m, rep = dm.build_database_model(db, group=a.group, heading=math.radians(heading), hs=3.5,
                                             wm=2 * math.pi / tp, spectrum="jonswap", hydro="constant")
            print(f"built: {m.n_states} states ({time.perf_counter() - t0:.1f} s)")
            for f in rep.forces:
                print(f"  {f.dof}: order {f.order} {f.status} ratio {f.sea_variance_ratio:.3g}")
            for n in rep.notes:
                print("  note:", n[:300])
        except Exception as e:
            print(f"ERR ({time.perf_counter() - t0:.1f} s)", str(e)[:300])


if __name__ == "__main__":
    main()
