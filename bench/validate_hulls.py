"""Lightly damped roll through ``shipcast vessel validate``: the diagnosis and the gate on four vessels.

Vessels: the three Capytaine hulls of ``shipcast.hydro.bem_hulls`` (box barge, Wigley hull,
vertical cylinder; finer meshes and more frequencies than the tests) written as NetCDF, and the
S-175's ShipX file with its roll Bv44 scaled by 0.15 (ζ ≈ 0.009: a strip-theory database with a
lightly damped roll, the kind of file the issue's offshore supply vessel is).

For each: the lightly damped resonances (ζ, ω_n from the database's diagonal M, A, B + Bv, C);
then the four candidate causes, each measured on its own:
  1. settling: TD phasors after 60 s against after 600 s of settling;
  2. the radiation fit at the resonance: the linear Cummins model (what MuJoCo integrates, exactly)
     against FD at ω_n + (−1, 0, 1)ζω_n, with and without the fit conditions of
     ``build_radiation_model(resonances=...)``, and what the fit's damping / added mass miss there;
  3. frequency resolution: how many gate frequencies fall within ±2ζω_n, before and after;
  4. the viscous linearisation: Bv44 at the lowest data frequency (the truth's) against Bv44(ω_n);
then the full gate, ``validate`` at dt = 0.01 s, headings β = 90, 135, 180 (database β, 180 = head seas).

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python bench/validate_hulls.py [--out DIR]

Prints Markdown (the tables of docs/validation_vessel.md, "Lightly damped roll").
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from shipcast.cli.data.vessel import validate
from shipcast.hydro import load_database
from shipcast.hydro.formats import bem_hulls
from shipcast.hydro.frequency_domain import compare, gate_frequencies, resonances, solve_rao
from shipcast.paths import model_file
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, regular_wave_sweep

ROLL = 3
BENCH_HULLS = {  # finer than the tests' (16,4,4) / 20x5 / (3,16,8) meshes
    "box_barge": dict(resolution=(24, 6, 6)),
    "wigley": dict(nx=30, nz=7),
    "vertical_cylinder": dict(resolution=(4, 24, 10)),
}
OMEGA = np.linspace(0.05, 2.0, 60)


def hull_databases(out: Path) -> dict:
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    dbs = {}
    for name, kw in BENCH_HULLS.items():
        path = out / f"{name}.nc"
        if not path.exists():
            import capytaine as cpt

            t0 = time.perf_counter()
            ds = bem_hulls.solve(bem_hulls.HULLS[name](**kw), omega=OMEGA)
            cpt.export_dataset(path, ds, format="netcdf")
            print(f"<!-- {name}: Capytaine solve {time.perf_counter() - t0:.1f} s -> {path} -->", file=sys.stderr)
        dbs[name] = load_database(path)
    s175 = load_database(model_file("s175", "s175.mat"))
    Bv = np.array(s175.viscous_damping)
    Bv[..., ROLL, ROLL] *= 0.15
    dbs["s175_light_roll"] = dataclasses.replace(s175, viscous_damping=Bv, name="s175_light_roll")
    return dbs


def diagnose(name: str, db) -> dict:
    t0 = time.perf_counter()
    model = CumminsModel.from_database(db)
    before = CumminsModel.from_database(db, resonances=())
    t_model = time.perf_counter() - t0
    r = [x for x in resonances(db, Bv=model.Bv) if x.dof == ROLL][0]
    h = np.pi / 2
    w3 = r.omega_n + r.half_width * np.array([-1.0, 0.0, 1.0])
    F = db.rao("force", omega=w3, heading=h)
    X = solve_rao(db, omega=w3, heading=h, Bv=model.Bv)
    row = {"name": name, "omega_n": r.omega_n, "zeta": r.zeta, "model_s": t_model}
    for label, m in (("before", before), ("after", model)):
        lin = np.array([m.steady_state(float(x), f)[0] for x, f in zip(w3, F)])
        a = compare(lin[:, ROLL], X[:, ROLL], threshold=0.0)
        Dp = m.radiation.freq_response(np.array([r.omega_n]))[0, ROLL, ROLL]
        B_data = np.interp(r.omega_n, db.freqs, db.damping[0][:, ROLL, ROLL])
        A_data = np.interp(r.omega_n, db.freqs, db.added_mass[0][:, ROLL, ROLL])
        fit = [f for f in m.radiation.fits if f.i == f.j == ROLL][0]
        row[label] = {"lin_vs_fd": (a.amp_rel_err, a.phase_err_deg),
                      "damping_err": (Dp.real - B_data) / r.damping,
                      "passivity_D": fit.D / r.damping,
                      "added_mass_err": (m.A_inf[ROLL, ROLL] + Dp.imag / r.omega_n - A_data) / r.inertia,
                      "order": fit.order}
    old = gate_frequencies(db, lo=0.3, hi=1.5)
    new = gate_frequencies(db, lo=0.3, hi=1.5, peaks=resonances(db, Bv=model.Bv))
    row["n_old"] = int(np.sum(np.abs(old - r.omega_n) <= 2 * r.half_width))
    row["n_new"] = int(np.sum(np.abs(new - r.omega_n) <= 2 * r.half_width))
    truth = CumminsTruth(model, dt=0.01)
    sw60 = regular_wave_sweep(truth, db, omega=new, heading=h, settle_s=60.0)
    sw600 = regular_wave_sweep(truth, db, omega=new, heading=h, settle_s=600.0, amplitude=sw60.amplitude)
    s = compare(sw60.td[:, ROLL], sw600.td[:, ROLL])
    row["settle"] = (s.amp_rel_err, s.phase_err_deg)
    row["td_vs_lin"] = compare(sw60.td[:, ROLL], sw60.linear[:, ROLL]).amp_rel_err
    Xold = solve_rao(db, omega=old, heading=h, Bv=model.Bv)
    sw_old = regular_wave_sweep(CumminsTruth(before, dt=0.01), db, omega=old, heading=h)
    row["old_gate"] = compare(sw_old.td[:, ROLL], Xold[:, ROLL])
    Xnew = solve_rao(db, omega=new, heading=h, Bv=model.Bv)
    sw_new_before = regular_wave_sweep(CumminsTruth(before, dt=0.01), db, omega=new, heading=h)
    row["new_set_before_fit"] = compare(sw_new_before.td[:, ROLL], Xnew[:, ROLL])
    bv = db.matrices(omega=[db.freqs[0], r.omega_n])["Bv"][:, ROLL, ROLL]
    row["bv"] = (float(bv[0]), float(bv[1]))
    row["gate"] = validate(db, headings_deg=(90.0, 135.0, 180.0), model=model)
    row["window_s"] = sw60.window_s
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=None, help="folder for the hull NetCDF files (default: a temporary one)")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    logging.basicConfig(level=logging.WARNING)
    out = Path(args.out or tempfile.mkdtemp(prefix="shipcast_hulls_"))
    out.mkdir(parents=True, exist_ok=True)
    rows = [diagnose(n, db) for n, db in hull_databases(out).items()]
    print("| vessel | roll ω_n rad/s | ζ | gate freqs within ±2ζω_n: before / after | settling 60 s vs 600 s (amp, deg) "
          "| TD vs its linear model | Bv44(ω_min) vs Bv44(ω_n) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['omega_n']:.4f} | {r['zeta']:.4f} | {r['n_old']} / {r['n_new']} | "
              f"{r['settle'][0]:.2e}, {r['settle'][1]:.3f} | {r['td_vs_lin']:.2e} | "
              f"{r['bv'][0]:.4g} vs {r['bv'][1]:.4g} |")
    print()
    print("| vessel | fit | K44 order | damping error at ω_n / (B + Bv) | of which passivity D | added-mass error / (M + A) "
          "| linear Cummins vs FD at ω_n ± ζω_n |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        for label in ("before", "after"):
            x = r[label]
            print(f"| {r['name']} | {label} | {x['order']} | {x['damping_err']:+.4f} | {x['passivity_D']:.4f} | "
                  f"{x['added_mass_err']:+.2e} | {x['lin_vs_fd'][0]:.4f} / {x['lin_vs_fd'][1]:.2f}° |")
    print()
    print("| vessel | TD vs FD roll at 90°: old gate (no resonance points, old fit) | new points, old fit | new gate |")
    print("|---|---|---|---|")
    for r in rows:
        g = r["gate"]["dof"]["roll"]["heading_deg"]["90"]
        o, nb = r["old_gate"], r["new_set_before_fit"]
        print(f"| {r['name']} | {o.amp_rel_err * 100:.2f} % / {o.phase_err_deg:.2f}° ({o.n_freqs} compared) | "
              f"{nb.amp_rel_err * 100:.2f} % / {nb.phase_err_deg:.2f}° ({nb.n_freqs}) | "
              f"{g['td_vs_fd_amp_rel_err'] * 100:.2f} % / {g['td_vs_fd_phase_err_deg']:.2f}° ({g['n_compared']}) |")
    print()
    print("The gate (`validate`, dt = 0.01 s; database β, 180 = head seas; TD vs FD, amplitude % / phase °, "
          "n compared / swept):")
    print()
    print("| vessel | DOF | β 90° | β 135° | β 180° | model build s | sweep window s |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        for dof, v in r["gate"]["dof"].items():
            cells = []
            for h in ("90", "135", "180"):
                e = v["heading_deg"][h]
                cells.append("not excited" if not e["excited"] else
                             f"{e['td_vs_fd_amp_rel_err'] * 100:.2f} % / {e['td_vs_fd_phase_err_deg']:.2f}° "
                             f"({e['n_compared']}/{e['n_freqs']})")
            print(f"| {r['name']} | {dof} | " + " | ".join(cells) + f" | {r['model_s'] / 2:.1f} | {r['window_s']:.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
