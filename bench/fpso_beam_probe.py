"""The FPSO's sway-roll-yaw filter model in beam seas (φ −90 deg) at Tp 10-12 s, Hs 3.5 m, hydro "constant": which
order and which fit (band fit, refit, force-spectrum fit) each force gets, its sea-variance ratio and in-band error.

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/fpso_beam_probe.py [TP ...]

It wraps ``_fit_dof`` and ``_fit_dof_force_spectrum`` of ``shipcast.models.database.database_model`` to print each
order's attempt (a diagnostic, not a test); the force fits do not depend on ``hydro``.
"""
import math
import sys
import time
from pathlib import Path

from shipcast.hydro import load_database
from shipcast.models.database import database_model as dm

db = load_database(Path(__file__).resolve().parents[1] / "tests/data/wamit/fpso/fpso.toml")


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


dm._fit_dof = spy("band", dm._fit_dof)
dm._fit_dof_force_spectrum = spy("force-spectrum", dm._fit_dof_force_spectrum)
dm._fit_dof_refit_in_band = spy("refit-in-band", dm._fit_dof_refit_in_band)
for tp in [float(a) for a in sys.argv[1:]] or (10.0, 11.0, 12.0):
    print("== Tp", tp)
    t0 = time.perf_counter()
    try:
        m, rep = dm.build_database_model(db, group="sway-roll-yaw", heading=math.radians(-90), hs=3.5,
                                         wm=2 * math.pi / tp, spectrum="jonswap", hydro="constant")
        print(f"built: {m.n_states} states ({time.perf_counter() - t0:.1f} s)")
        for f in rep.forces:
            print(f"  {f.dof}: order {f.order} {f.status} ratio {f.sea_variance_ratio:.3g}")
        for n in rep.notes:
            print("  note:", n[:300])
    except Exception as e:
        print(f"ERR ({time.perf_counter() - t0:.1f} s)", str(e)[:300])
