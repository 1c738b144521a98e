"""A database vessel through ``shipcast run`` end to end, real-time factor beside bare ``mj_step``, one run.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/bench_database_run.py [--duration 1800] [--repeat 3] [--figures]

The S-175 (``models/s175/s175.mat``) in the shipped ``s175_hp_jonswap`` scenario (JONSWAP Hs 5 m, ωp 0.56 rad/s,
bow-quartering, cos-2s s = 4, dt 0.01 s, sensors at 0.1 s) in heave-pitch, and the same sea in sway-roll-yaw
(sway (0.1 m)², roll and yaw (0.1°)² per sample; the default 150-s station keeping).  Each scenario is written as
a TOML file and run by the command-line entry point (``shipcast run FILE --out DIR --no-figures``; ``--figures``
keeps the PNGs) after one warm-up run of the same scenario, so the model cache is WARM and the imports are done.
Reported: the best of ``--repeat`` wall times and process CPU times (``time.process_time``; on a shared,
oversubscribed machine the CPU time is the cost of the run itself, the wall time adds the wait for a core), the
runner's stage timings of the best run, and RTF = sea time / time.  Bare ``mj_step`` (no forcing, no Python
work) of the same compiled MuJoCo hull, same dt and number of steps, is timed in the same process as the
ceiling.  The load average is printed with the table.  "fresh process" is one more run of the same command as a
new ``python -m shipcast run`` process (imports, the vessel file, the cached models read from disk included):
its wall time and its CPU time (user + sys of the child).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco

from shipcast.cli import main as shipcast_main
from shipcast.testbench.scenario.schema import scenarios_dir
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth
from shipcast.hydro import load_database
from shipcast.paths import model_file

SRY_EDITS = (('group = "heave-pitch"', 'group = "sway-roll-yaw"'),
             ('channels = ["heave", "pitch"]', 'channels = ["sway", "roll", "yaw"]'),
             ('noise = { heave = "1e-3m^2", pitch = "3e-7rad^2" }',
              'noise = { sway = "1e-3m^2", roll = "3e-7rad^2", yaw = "3e-7rad^2" }'),
             ('name = "s175_hp_jonswap"', 'name = "s175_sry_jonswap"'))


def _scenario_text(group: str, duration_s: float) -> str:
    text = (scenarios_dir() / "s175_hp_jonswap.toml").read_text()
    if group == "sway-roll-yaw":
        for old, new in SRY_EDITS:
            if old not in text:
                raise SystemExit(f"s175_hp_jonswap.toml changed: cannot find {old!r}")
            text = text.replace(old, new)
    return text.replace('duration = "1800s"', f'duration = "{duration_s:g}s"')


def _bare_mj_step(truth: CumminsTruth, n: int) -> tuple[float, float]:
    m = truth.mj_model
    d = mujoco.MjData(m)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return time.perf_counter() - t0, time.process_time() - c0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1800.0, help="sea time, s")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per scenario (best is reported)")
    ap.add_argument("--figures", action="store_true", help="also write the PNG figures (not timed by default)")
    args = ap.parse_args(argv)
    dt = 0.01
    n = int(round(args.duration / dt))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for group in ("heave-pitch", "sway-roll-yaw"):
            path = Path(tmp) / f"s175_{group}.toml"
            path.write_text(_scenario_text(group, args.duration))
            out = Path(tmp) / f"out_{group}"
            cmd = ["run", str(path), "--out", str(out)] + ([] if args.figures else ["--no-figures"])
            with contextlib.redirect_stdout(io.StringIO()):
                shipcast_main(cmd)  # warm-up: model cache, imports
            best, best_cpu, timings = float("inf"), float("inf"), {}
            for _ in range(args.repeat):
                with contextlib.redirect_stdout(io.StringIO()):
                    t0, c0 = time.perf_counter(), time.process_time()
                    shipcast_main(cmd)
                    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                best_cpu = min(best_cpu, cpu)
                if wall < best:
                    best = wall
                    timings = json.loads((out / "summary.json").read_text())["meta"]["timings"]
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "shipcast", *cmd], check=True, stdout=subprocess.DEVNULL)
            fresh = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            fresh_cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            rows.append((group, best, best_cpu, timings, fresh, fresh_cpu))
    truth = CumminsTruth(CumminsModel.from_database(load_database(model_file("s175", "s175.mat"))), dt=dt)
    bare = [_bare_mj_step(truth, n) for _ in range(2)]
    t_bare, c_bare = min(b[0] for b in bare), min(b[1] for b in bare)
    print(f"S-175, {args.duration:g} s of sea at dt = {dt:g} s ({n} steps), shipcast run "
          f"{'with' if args.figures else 'without'} figures, warm model cache, best of {args.repeat}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'':16s}{'wall s':>8s}{'RTF':>7s}{'CPU s':>8s}{'RTF':>7s}   runner stages, wall (s)")
    for group, wall, cpu, tm, fresh, fresh_cpu in rows:
        st = ", ".join(f"{k[:-2]} {v:.2f}" for k, v in tm.items())
        print(f"{group:16s}{wall:8.2f}{args.duration / wall:7.0f}{cpu:8.2f}{args.duration / cpu:7.0f}   {st}")
        print(f"{'  fresh process':16s}{fresh:8.2f}{args.duration / fresh:7.0f}{fresh_cpu:8.2f}"
              f"{args.duration / fresh_cpu:7.0f}")
    print(f"{'bare mj_step':16s}{t_bare:8.2f}{args.duration / t_bare:7.0f}{c_bare:8.2f}{args.duration / c_bare:7.0f}")


if __name__ == "__main__":
    main()
