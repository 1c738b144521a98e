"""The tanker's heave-pitch model in beam seas below its fit band: the model's heave per unit wave and pitch per
metre of heave against the frequency-domain solve, with the heave and pitch force fits as built or replaced by a
candidate (a diagnostic, not a test).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python bench/beam_pitch_probe.py [--set tanker] [--tp 10]
        [--candidate built|spectra:LAMBDA|refit] [--dofs heave,pitch] [--run --seeds 175,176]

``--candidate``: ``built`` the model as the library builds it; ``scan`` the model as built, with each weight λ of
the force-spectrum fit at the chosen order printed for each of ``--dofs`` (its checks, |H/F| below the band); ``spectra:LAMBDA`` the chosen order's fit on the
force spectra (:mod:`shipcast.models.database.force_spectrum_fit`) at that one weight λ (1: the model's own sea and
the fit sea count alike; 256: the fit sea nearly alone); ``refit`` the chosen order's wide-band refit (weights
S/S_max + S_r/S_r,max over the band where their sum ≥ ``band_level``, poles in [0.5, 2] × that band).  The
candidate replaces the fit of each of ``--dofs`` whatever the library chose (no checks but the ones printed).
Model at hydro "constant" (the force fits do not depend on it); ``--run``: ``bench/vessel_wamit_end_to_end.py``'s
heave-pitch run (hydro "auto", the model cache in a temporary folder) with the same candidate, error/σ printed.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from vessel_wamit_end_to_end import ROLL_DAMPING, vessel_file  # noqa: E402

from shipcast.models.database import database_model as dm  # noqa: E402
from shipcast.models.database import force_fit as ff  # noqa: E402
from shipcast.models.database import force_spectrum_fit as fsf  # noqa: E402
from shipcast.models.fit.rational_fit import fit_force_rao  # noqa: E402
from shipcast.vessel.registry import vessel_from_file  # noqa: E402

LOW = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)


def install(candidate: str, dofs: set[str], log: list) -> None:
    orig = dm._choose_order
    fs_orig = ff.force_spectrum_fit

    def fs_spy(*args, **kw):  # the weight λ each force-spectrum fit keeps
        res = fs_orig(*args, **kw)
        if res[0] is not None:
            log.append((kw.get("dof"), kw["order"], f"force-spectrum λ {res[3]:g}", res[2], res[1], "candidate"))
        return res

    ff.force_spectrum_fit = fs_spy

    def choose(fit_one, **kw):
        order, res, why = orig(fit_one, **kw)
        k = fit_one.keywords
        d = k["dof"]
        if candidate == "built" or d not in dofs:
            log.append((d, order, res[2], ff.band_error(res[0], kw["we_fit"], kw["F"], kw["Sfit"]), res[1], "built"))
            return order, res, why
        if candidate == "scan":  # each weight of the force-spectrum fit: its checks and |H/F| below the band
            db = fit_one.args[0]
            w = np.array(LOW[:5])
            Fl = k["sign"] * db.rao("force", omega=w, heading=k["beta"], speed=0.0)[:, k["k"]] * np.exp(
                -1j * w**2 / db.g * k["d_up"])
            for lam in fsf.LAMBDAS:
                saved, fsf.LAMBDAS = fsf.LAMBDAS, (lam,)
                try:
                    f, r, err, _, scan = fsf.force_spectrum_fit(
                        db, k=k["k"], sign=k["sign"], order=order, integ=k["integ"], S=k["S"], filt=k["filt"],
                        beta=k["beta"], speed=0.0, d_up=k["d_up"], w_scale=k["w_scale"],
                        n_grid=ff.FORCE_SPECTRUM_GRID * k["n_fit"], dof=d,
                        ratio_of=lambda fit: ff._sea_variance_ratio(fit, db, beta=k["beta"], speed=0.0, k=k["k"],
                                                                     filt=k["filt"]),
                        in_band_error=lambda fit: ff.band_error(fit, kw["we_fit"], kw["F"], kw["Sfit"]),
                        ratio_limit=1e9, slow_pole=0.0, max_error=1e9)
                finally:
                    fsf.LAMBDAS = saved
                print(f"  {d} order {order} λ {lam:g}: ratio {r:.3g}, in-band {100 * err:.3g} %, own "
                      f"{100 * f.weighted_error:.3g} %, slowest pole {np.abs(f.poles).min():.3g} rad/s; |H/F| at "
                      + ", ".join(f"{x:g}: {abs(h / fv):.3g}" for x, h, fv in zip(w, f(w), Fl)), flush=True)
            log.append((d, order, res[2], ff.band_error(res[0], kw["we_fit"], kw["F"], kw["Sfit"]), res[1], "built"))
            return order, res, why
        if candidate.startswith("spectra:"):
            lam = float(candidate.split(":")[1])
            saved, fsf.LAMBDAS = fsf.LAMBDAS, (lam,)
            try:
                f, r, err, _, scan = fsf.force_spectrum_fit(
                    k["db"] if "db" in k else fit_one.args[0], k=k["k"], sign=k["sign"], order=order, integ=k["integ"],
                    S=k["S"], filt=k["filt"], beta=k["beta"], speed=k["speed"], d_up=k["d_up"], w_scale=k["w_scale"],
                    n_grid=ff.FORCE_SPECTRUM_GRID * k["n_fit"], dof=d,
                    ratio_of=lambda fit: ff._sea_variance_ratio(fit, fit_one.args[0], beta=k["beta"], speed=k["speed"],
                                                                 k=k["k"], filt=k["filt"]),
                    in_band_error=lambda fit: ff.band_error(fit, kw["we_fit"], kw["F"], kw["Sfit"]),
                    ratio_limit=1e9, slow_pole=0.0, max_error=1e9)
            finally:
                fsf.LAMBDAS = saved
        else:
            db = fit_one.args[0]
            we, Fw, Sw = ff._refit_band(db, k=k["k"], dof=d, sign=k["sign"], S=k["S"], Smax=k["Smax"], Srmax=k["Srmax"],
                                        filt=k["filt"], beta=k["beta"], phi=k["phi"], speed=k["speed"], d_up=k["d_up"],
                                        band=k["band"], band_level=k["band_level"], n_fit=k["n_fit"], where_dir="")
            f = fit_force_rao(we, Fw, Sw, order=order, omega_scale=k["w_scale"], dof=d, min_pole=0.5 * float(we[0]),
                              max_pole=2.0 * float(we[-1]), zero_at_origin=k["integ"])
            r = ff._sea_variance_ratio(f, db, beta=k["beta"], speed=k["speed"], k=k["k"], filt=k["filt"])
        err = ff.band_error(f, kw["we_fit"], kw["F"], kw["Sfit"])
        log.append((d, order, candidate, err, r, f"weighted {100 * f.weighted_error:.3g} %"))
        return order, (f, r, candidate, None), why

    dm._choose_order = choose


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", default="tanker")
    ap.add_argument("--tp", type=float, default=10.0)
    ap.add_argument("--heading", type=float, default=-90.0)
    ap.add_argument("--candidate", default="built")
    ap.add_argument("--dofs", default="heave,pitch")
    ap.add_argument("--run", action="store_true")
    ap.add_argument("--seeds", default="175,176")
    a = ap.parse_args(argv)
    log: list = []
    install(a.candidate, set(a.dofs.split(",")), log)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SHIPCAST_CACHE"] = str(Path(tmp) / "models")
        vf = vessel_file(a.set, Path(tmp), roll_damping_ratio=ROLL_DAMPING.get(a.set))
        v = vessel_from_file(vf)
        db = v._held_database(v.station_keeping("heave-pitch", speed_m_s=0.0))
        phi = math.radians(a.heading)
        model, _ = dm.build_database_model(db, group="heave-pitch", heading=phi, hs=3.5, wm=2 * math.pi / a.tp,
                                           spectrum="jonswap", gamma=3.3, hydro="constant")
        for d, order, status, err, r, extra in log:
            print(f"{a.set} Tp {a.tp:g} φ {a.heading:g} {d}: order {order} {status}, in-band {100 * err:.3g} %, "
                  f"ratio {r:.3g} ({extra})")
        w = np.array(LOW)
        Xm, Xf = dm.model_rao(model, w, ("heave", "pitch")), dm.fd_rao(db, w, ("heave", "pitch"), heading=phi)
        print("  ω rad/s        " + " ".join(f"{x:9.2f}" for x in w))
        print("  heave/η model  " + " ".join(f"{abs(x):9.3g}" for x in Xm[:, 0]))
        print("  heave/η FD     " + " ".join(f"{abs(x):9.3g}" for x in Xf[:, 0]))
        print("  pitch/heave m  " + " ".join(f"{abs(x):9.3g}" for x in Xm[:, 1] / Xm[:, 0]))
        print("  pitch/heave FD " + " ".join(f"{abs(x):9.3g}" for x in Xf[:, 1] / Xf[:, 0]))
        print("  pitch/η m/FD   " + " ".join(f"{abs(x):9.3g}" for x in Xm[:, 1] / Xf[:, 1]))
        if a.run:
            import database_vessels_end_to_end as dv
            from vessel_wamit_end_to_end import run_groups
            dv.GROUPS = {"heave-pitch": dv.GROUPS["heave-pitch"]}
            for seed in a.seeds.split(","):
                run_groups(a.set, duration_s=1800.0, work=Path(tmp), hs_m=3.5, tp_s=a.tp, heading_deg=a.heading,
                           roll_damping_ratio=ROLL_DAMPING.get(a.set), seed=int(seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
