"""A database vessel at zero speed on its station keeping in a realistic sea: the filter's error/σ per DOF,
the truth's slow (below 0.2 rad/s) and wave-frequency RMS, and the drift.

    OPENBLAS_NUM_THREADS=1 nice .venv/bin/python bench/vessel_station_keeping.py [--file tests/data/supply.mat]
        [--group sway-roll-yaw] [--hs 3] [--wm 0.75] [--heading 60] [--duration 1500] [--seeds 175,176]
        [--period S --damping Z]

Each case is one ``shipcast run`` in-process (``--no-figures``) of a scenario like the shipped database ones:
JONSWAP γ 3.3, long-crested, report heading φ (deg; database β = 180° − φ), sensors at 0.1 s with (0.1 m)² and
(0.1°)² noise, scored after 300 s.  ``--period``/``--damping`` give ``[truth] station_keeping``; without them
the vessel's default.  Prints Markdown.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
from pathlib import Path

import numpy as np

from shipcast.cli import main as shipcast_main

GROUPS = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw"),
          "five-dof": ("sway", "heave", "roll", "pitch", "yaw")}
NOISE = {"heave": "1e-3m^2", "sway": "1e-3m^2", "pitch": "3e-7rad^2", "roll": "3e-7rad^2", "yaw": "3e-7rad^2"}
SKIP_S = 300.0


def scenario_text(*, file: Path, group: str, hs: float, wm: float, heading_deg: float, duration_s: float, seed: int,
                  station_keeping: str = "") -> str:
    ch = GROUPS[group]
    noise = ", ".join(f'{c} = "{NOISE[c]}"' for c in ch)
    return f"""name = "station_keeping"
[vessel]
file = "{file}"
group = "{group}"
[truth]
fidelity = "realistic-sea"
speed = "0m/s"
duration = "{duration_s:g}s"
dt = "0.01s"
seed = {seed}
{station_keeping}
[truth.sea]
spectrum = "jonswap"
gamma = 3.3
hs = "{hs:g}m"
wm = "{wm:g}rad/s"
heading = "{heading_deg:g}deg"
components = 300
[sensors]
channels = [{", ".join(f'"{c}"' for c in ch)}]
period = "0.1s"
noise = {{ {noise} }}
[filter]
mode = "steady"
[predictor]
horizons = ["2s", "5s", "10s"]
[scoring]
skip = "{SKIP_S:g}s"
"""


def slow_part(x: np.ndarray, dt: float, *, cutoff: float = 0.2) -> np.ndarray:
    """The part of ``x`` below ``cutoff`` rad/s (FFT brick-wall; the mean kept)."""
    X = np.fft.rfft(x)
    w = 2 * np.pi * np.fft.rfftfreq(x.size, dt)
    X[w > cutoff] = 0.0
    return np.fft.irfft(X, n=x.size)


def run_case(work: Path, **kw) -> dict:
    toml = work / "case.toml"
    toml.write_text(scenario_text(**kw))
    out = work / "out"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        rc = shipcast_main(["run", str(toml), "--out", str(out), "--no-figures"])
    if rc not in (0, None):
        raise SystemExit(f"shipcast run exited {rc}")
    s = json.loads((out / "summary.json").read_text())
    a = np.load(out / "timeseries.npz")
    t = a["t"]
    sel = t >= SKIP_S
    dt = float(t[1] - t[0])
    res = {"estimation": s["scores"]["estimation"], "motion_check": s["meta"].get("motion_check"), "truth": {},
           "fit_reports": s["meta"].get("vessel", {}).get("fit_reports")}
    for c in GROUPS[kw["group"]]:
        x = a[f"truth.{c}"]
        lf = slow_part(x[sel], dt)
        res["truth"][c] = {"rms": float(np.sqrt(np.mean(x[sel] ** 2))), "lf_rms": float(np.sqrt(np.mean(lf ** 2))),
                           "mean": float(np.mean(x[sel])), "lf_std": float(np.std(lf)),
                           "wf_rms": float(np.sqrt(np.mean((x[sel] - lf) ** 2))), "max_abs": float(np.abs(x).max())}
    return res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, default=Path(__file__).resolve().parents[1] / "tests" / "data" / "supply.mat")
    ap.add_argument("--group", default="sway-roll-yaw", choices=tuple(GROUPS))
    ap.add_argument("--hs", type=float, default=3.0)
    ap.add_argument("--wm", type=float, default=0.75, help="JONSWAP peak frequency, rad/s")
    ap.add_argument("--heading", type=float, default=60.0, help="report heading phi, deg (0 head seas)")
    ap.add_argument("--duration", type=float, default=1500.0, help="sea time, s")
    ap.add_argument("--seeds", default="175")
    ap.add_argument("--period", type=float, default=None, help="station keeping natural period, s")
    ap.add_argument("--damping", type=float, default=None, help="station keeping damping ratio")
    args = ap.parse_args(argv)
    sk = ""
    if args.period is not None or args.damping is not None:
        parts = ([f'period = "{args.period:g}s"'] if args.period is not None else []) + (
            [f"damping = {args.damping:g}"] if args.damping is not None else [])
        sk = f"station_keeping = {{ {', '.join(parts)} }}"
    print(f"{args.file.name} {args.group}, JONSWAP Hs {args.hs:g} m, wp {args.wm:g} rad/s, phi {args.heading:g} deg, "
          f"{args.duration:g} s scored after {SKIP_S:g} s; station keeping: {sk or 'default'}\n")
    print("| seed | DOF | error/σ | truth RMS | mean | slow std | wave RMS | max abs |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in (int(s) for s in args.seeds.split(",")):
        with tempfile.TemporaryDirectory() as tmp:
            r = run_case(Path(tmp), file=args.file.resolve(), group=args.group, hs=args.hs, wm=args.wm,
                         heading_deg=args.heading, duration_s=args.duration, seed=seed, station_keeping=sk)
        for c, e in r["estimation"].items():
            tr = r["truth"][c]
            print(f"| {seed} | {c} | {e['ratio']:.3f} | {tr['rms']:.4g} | {tr['mean']:.4g} | {tr['lf_std']:.4g} | {tr['wf_rms']:.4g} | "
                  f"{tr['max_abs']:.4g} |", flush=True)
        if r["motion_check"]:
            print(f"| {seed} | motion check | {r['motion_check']} ||||||")


if __name__ == "__main__":
    main()
