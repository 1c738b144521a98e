"""Database vessels through ``shipcast run`` end to end: the S-175 and three Capytaine hulls, both groups, scored.

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python bench/database_vessels_end_to_end.py [--duration 1800] [--out DIR]

Vessels, each given to the scenario as ``[vessel] file = "..."``:

* the S-175 (``models/s175/s175.mat``, ShipX-derived MSS file) in the shipped ``s175_hp_jonswap`` sea
  (JONSWAP Hs 5 m, ωp 0.56 rad/s, report heading φ 45° = database β 135°, cos-2s s = 4);
* the three hulls of ``shipcast.hydro.bem_hulls`` (box barge, Wigley hull, vertical cylinder; bench-size meshes,
  those of ``bench/validate_hulls.py``; 40 frequencies 0.05-2.0 rad/s plus ω = 0 and ∞, β = 90/135/180°, no
  viscous damping: roll ζ 0.6-1.2 %), each solved by Capytaine and written twice, as Capytaine NetCDF and as an
  MSS .mat in the WAMIT-derived layout (``write_mss_mat(layout="wamit")``); both files are run.  Sea: JONSWAP
  Hs 2 m, ωp 0.5 rad/s, φ 45°, long-crested (the hulls' resonances lie at 0.83-1.1 rad/s, above the peak).

Per vessel and group (heave-pitch: heave, pitch measured; sway-roll-yaw: sway, roll, yaw measured; noise
(0.1 m)² and (0.1°)² per 0.1-s sample), one ``shipcast run FILE --out DIR --no-figures`` in-process (cold model
cache, so the build is included), then the same command again with the cache warm, whose wall and CPU time
give the real-time factor.  Scores from the warm run's ``summary.json``: estimation error/σ per DOF, the
normalised prediction error (RMS error / truth RMS) at 2, 5, 10 s, NEES mean against its DOF count, and the
raw measurement error (RMS of meas − truth) beside the estimate's.  Prints Markdown.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shipcast.cli import main as shipcast_main
from shipcast.hydro import load_database, write_mss_mat
from shipcast.hydro.formats import bem_hulls
from shipcast.paths import model_file

BENCH_HULLS = {  # the meshes of bench/validate_hulls.py (finer than the tests')
    "box_barge": dict(resolution=(24, 6, 6)),
    "wigley": dict(nx=30, nz=7),
    "vertical_cylinder": dict(resolution=(4, 24, 10)),
}
OMEGA = np.linspace(0.05, 2.0, 40)
GROUPS = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw")}
SKIP_S = 200.0
NOISE = {"heave": "1e-3m^2", "sway": "1e-3m^2", "pitch": "3e-7rad^2", "roll": "3e-7rad^2", "yaw": "3e-7rad^2"}


def scenario_text(*, name: str, file: Path, group: str, duration_s: float, hs: str, wm: str, spreading: int) -> str:
    ch = GROUPS[group]
    noise = ", ".join(f'{c} = "{NOISE[c]}"' for c in ch)
    return f"""name = "{name}"
[vessel]
file = "{file}"
group = "{group}"
[truth]
fidelity = "realistic-sea"
speed = "0m/s"
duration = "{duration_s:g}s"
dt = "0.01s"
seed = 175
[truth.sea]
spectrum = "jonswap"
gamma = 3.3
hs = "{hs}"
wm = "{wm}"
heading = "45deg"
spreading = {spreading}
components = 300
[sensors]
channels = [{", ".join(f'"{c}"' for c in ch)}]
period = "0.1s"
noise = {{ {noise} }}
[filter]
mode = "steady"
[predictor]
horizons = ["2s", "5s", "10s"]
threshold = 0.25
tmax = "30s"
fan_t0 = "40s"
[scoring]
skip = "{SKIP_S:g}s"
"""


def build_hulls(out: Path) -> dict[str, dict[str, Path]]:
    import capytaine as cpt

    logging.getLogger("capytaine").setLevel(logging.ERROR)
    files = {}
    for name, kw in BENCH_HULLS.items():
        nc, mat = out / f"{name}.nc", out / f"{name}_wamit.mat"
        if not nc.exists():
            t0 = time.perf_counter()
            ds = bem_hulls.solve(bem_hulls.HULLS[name](**kw), omega=OMEGA, limits=True)
            cpt.export_dataset(nc, ds, format="netcdf")
            print(f"<!-- {name}: Capytaine solve {time.perf_counter() - t0:.1f} s -> {nc} -->", file=sys.stderr)
        if not mat.exists():
            write_mss_mat(load_database(nc), mat, layout="wamit")
        files[name] = {"NetCDF": nc, "WAMIT .mat": mat}
    return files


def run_one(toml: Path, out: Path, duration_s: float) -> dict:
    cmd = ["run", str(toml), "--out", str(out), "--no-figures"]
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        shipcast_main(cmd)  # cold: the model build and the truth's radiation fit are cached here
    cold = time.perf_counter() - t0
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        t0, c0 = time.perf_counter(), time.process_time()
        rc = shipcast_main(cmd)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if rc not in (0, None):
        raise SystemExit(f"shipcast {' '.join(cmd)} exited {rc}")
    s = json.loads((out / "summary.json").read_text())
    a = np.load(out / "timeseries.npz")
    sel = a["t"] >= SKIP_S
    raw = {c: float(np.sqrt(np.nanmean((a[f"meas.{c}"][sel] - a[f"truth.{c}"][sel]) ** 2)))
           for c in s["scores"]["estimation"]}
    return {"scores": s["scores"], "raw": raw, "cold_s": cold, "wall_s": wall, "cpu_s": cpu,
            "rtf_wall": duration_s / wall, "rtf_cpu": duration_s / cpu, "timings": s["meta"].get("timings", {})}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1800.0, help="sea time, s")
    ap.add_argument("--out", type=Path, default=None, help="folder for the hull files (kept; default: temporary)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = args.out or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        cases = [("S-175", "ShipX .mat", model_file("s175", "s175.mat"), "5m", "0.56rad/s", 4)]
        for name, files in build_hulls(work).items():
            for layout, path in files.items():
                cases.append((name, layout, path, "2m", "0.5rad/s", 0))
        rows = []
        for vessel, layout, path, hs, wm, spreading in cases:
            for group in GROUPS:
                stem = f"{vessel}_{layout}_{group}".replace(" ", "_").replace(".", "").replace("-", "_")
                toml = work / f"{stem}.toml"
                toml.write_text(scenario_text(name=stem, file=Path(path).resolve(), group=group,
                                              duration_s=args.duration, hs=hs, wm=wm, spreading=spreading))
                r = run_one(toml, work / f"out_{stem}", args.duration)
                rows.append((vessel, layout, group, r))
                st = ", ".join(f"{k[:-2]} {v:.2f}" for k, v in r["timings"].items())
                print(f"<!-- {vessel} {layout} {group}: cold {r['cold_s']:.1f} s, warm {r['wall_s']:.1f} s wall "
                      f"{r['cpu_s']:.1f} s CPU (stages, wall s: {st}) -->", file=sys.stderr, flush=True)
    print(f"{args.duration:g} s of sea at dt = 0.01 s, sensors at 0.1 s, scored after 200 s; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores\n")
    print("| vessel | file | group | DOF | est. RMS error | raw error | error/σ | pred. error / truth RMS "
          "2 / 5 / 10 s | NEES mean (dof) | RTF wall / CPU (warm) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for vessel, layout, group, r in rows:
        sc = r["scores"]
        nees = sc.get("consistency", {}).get("nees") or {}
        nees_s = f"{nees['mean']:.2f} ({nees['dof']:g})" if nees.get("mean") is not None else "-"
        rtf = f"{r['rtf_wall']:.0f} / {r['rtf_cpu']:.0f}"
        for i, (dof, e) in enumerate(sc["estimation"].items()):
            pred = " / ".join(f"{sc['prediction'][h][dof]['normalised_error']:.3f}" for h in ("2s", "5s", "10s"))
            first = i == 0
            print(f"| {vessel if first else ''} | {layout if first else ''} | {group if first else ''} | {dof} | "
                  f"{e['rms_error']:.4g} | {r['raw'][dof]:.4g} | {e['ratio']:.2f} | {pred} | "
                  f"{nees_s if first else ''} | {rtf if first else ''} |")


if __name__ == "__main__":
    main()
