"""Run every shipped scenario through ``shipcast run`` with all outputs, and print the results table.

    .venv/bin/python bench/run_all_scenarios.py [--out out] [--only NAME ...] [--table-only]

For each ``bench/scenarios/*.toml`` it runs, as a subprocess (exactly what a user types)::

    shipcast run bench/scenarios/NAME.toml --out OUT/NAME --rerun OUT/NAME/NAME.rrd --video OUT/NAME/NAME.mp4

then reads ``OUT/NAME/summary.json`` and lists what was produced (summary, time series, PNGs, .rrd, .mp4,
with sizes) and the key scores as a markdown table (the one in notes/validation_bench.md):
estimation RMS error / filter σ per DOF, prediction RMS error / bound at each horizon, NEES mean and its
95 % band, the horizon at 25 % and the run's real-time factor.  ``--table-only`` skips the runs and
tabulates what is already in OUT.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_one(name: str, out: Path) -> tuple[int, float, str]:
    d = out / name
    cmd = [str(Path(sys.executable).with_name("shipcast")), "run", str(ROOT / "bench" / "scenarios" / f"{name}.toml"),
           "--out", str(d), "--rerun", str(d / f"{name}.rrd"), "--video", str(d / f"{name}.mp4")]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, time.perf_counter() - t0, p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""


def _fmt(x, nd=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "∞" if x is not None else "–"
    return f"{x:.{nd}f}"


def row(name: str, out: Path) -> str:
    d = out / name
    s = json.loads((d / "summary.json").read_text())
    sc = s["scores"]
    dofs = [k for k in ("heave", "pitch", "sway", "roll", "yaw") if k in sc.get("estimation", {})]
    est = ", ".join(f"{k} {_fmt(sc['estimation'][k]['ratio'])}" for k in dofs)
    pred = "; ".join(f"{h}: " + ", ".join(_fmt(sc["prediction"][h][k]["ratio"]) for k in dofs) for h in sc["prediction"])
    n = sc["consistency"]["nees"]
    nees = f"{_fmt(n['mean'])} [{_fmt(n['band'][0])}, {_fmt(n['band'][1])}] (dof {n['dof']:g})"
    hz = ", ".join(f"{k} {_fmt(sc['horizon_s'][k]['empirical'], 2)}" for k in dofs)
    files = {"summary": (d / "summary.json"), "npz": (d / "timeseries.npz"), "rrd": (d / f"{name}.rrd"),
             "mp4": (d / f"{name}.mp4")}
    have = [f"{k} {p.stat().st_size / 1e6:.1f} MB" for k, p in files.items() if p.exists()]
    pngs = len(list(d.glob("*.png")))
    rtf = s["meta"].get("real_time_factor")
    deck = f"; landing flag right {100 * sc['deck']['accuracy']:.1f} %" if "deck" in sc else ""
    return (f"| {name} | {s['scenario_as_run']['truth']['duration_s']:g} | {est} | {pred} | {nees} | {hz}{deck} | "
            f"{_fmt(rtf, 0)}× | {', '.join(have)}, {pngs} PNG |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args(argv)
    out = Path(a.out)
    names = a.only or sorted(p.stem for p in (ROOT / "bench" / "scenarios").glob("*.toml"))
    status = 0
    if not a.table_only:
        for nm in names:
            rc, wall, last = run_one(nm, out)
            print(f"{nm}: exit {rc}, {wall:.1f} s wall{'' if rc == 0 else ': ' + last}", flush=True)
            status |= rc
    print("\n| scenario | sea s | est. RMS err / σ | pred. RMS err / bound (2 s; 5 s; 10 s) | NEES mean [95 % band] | "
          "horizon at 25 % (s) | RTF | produced |")
    print("|---|---|---|---|---|---|---|---|")
    for nm in names:
        if (out / nm / "summary.json").exists():
            print(row(nm, out))
    return status


if __name__ == "__main__":
    sys.exit(main())
