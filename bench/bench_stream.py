"""Throughput and per-sample latency of ``shipcast stream`` (the command's own loop, in-process), fits included.

One hour of 10 Hz sway/roll/yaw samples (simulated from the report's sway-roll-yaw model, sensor noise
included) is fed as CSV lines to :func:`shipcast.cli.stream.stream`, the body of ``shipcast stream``, with
the ``identified`` estimator (``fit_until`` 5 min, so the fit happens inside the hour; ``--refit-every``
adds sliding refits).  The lines are fed as fast as the loop takes them (far faster than 10 Hz), so the
hour's throughput counts every fit in full: with ``--swap-after`` > 0 the fit runs in a worker thread
while the loop serves the old model, and the loop waits at the swap sample for whatever of the fit is
left.  Reported:

* samples per CPU second over the whole hour, fits included (the process's CPU time, all threads: what
  one core must do), and per wall second (on a shared machine wall includes other jobs' time);
* the fits' own CPU time (the worker's thread time) and how long each swap waited (wall);
* per-line latency percentiles (line read → output line written, wall clock): the maximum is the swap
  (or, inline, the fit) line; the p99.9 and below are the steady-state loop.

``--pace`` feeds the lines at a fixed rate instead, as a sensor would (a line that arrives while the loop is
busy waits, and its latency counts from its arrival), to show what the background fit does to the lines
served meanwhile.

    PYTHONPATH=src python bench/bench_stream.py [--minutes 60] [--fit-min 5] [--swap-after 30s] [--refit-every 10min]

The same hour through the command as a process (start-up and imports included):

    PYTHONPATH=src python bench/bench_stream.py --write-csv hour.csv
    time shipcast stream --estimator identified --param fit_until=5min --param swap_after=30s \
        --columns t=t,sway=sway_m,roll=roll_deg,yaw=yaw_deg --units roll=deg,yaw=deg < hour.csv > out.jsonl
"""

from __future__ import annotations

import argparse
import io
import json
import os
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from shipcast.cli import build_parser  # noqa: E402
from shipcast.cli.data.stream import stream  # noqa: E402
from shipcast.estimation import report_noise, simulate_sampled  # noqa: E402
from shipcast.models import build_model  # noqa: E402
from shipcast.units import DEG, FT  # noqa: E402


class _Timed:
    """stdin/stdout stand-ins that stamp (wall clock) when each line is read and written."""

    def __init__(self, lines, pace_hz: float = 0.0):
        self.lines = lines
        self.pace_hz = pace_hz
        self.t_read = np.empty(len(lines))
        self.t_write = np.empty(len(lines))
        self.n_written = 0

    def __iter__(self):
        t0 = time.perf_counter()
        for i, ln in enumerate(self.lines):
            if self.pace_hz > 0:  # a sensor: line i arrives at t0 + i / pace (the loop may be late, never early)
                t_arrive = t0 + i / self.pace_hz
                wait = t_arrive - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
                self.t_read[i] = t_arrive  # a late loop's queueing counts
            else:
                self.t_read[i] = time.perf_counter()
            yield ln

    def write(self, s):
        self.t_write[self.n_written] = time.perf_counter()
        self.n_written += 1

    def flush(self):
        pass


def _estimator_of(args):
    """Reach the estimator that stream() built (for its fits' record): wrap the registry's loader."""
    from shipcast.estimation import registry

    box = {}
    real = registry.load

    def load(*a, **k):
        box["est"] = real(*a, **k)
        return box["est"]

    return box, real, load


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--fit-min", type=float, default=5.0)
    ap.add_argument("--swap-after", default="30s", help="identified's swap_after (0: the fit inline, as before)")
    ap.add_argument("--refit-every", default=None, help="identified's refit_every (default: fit once)")
    ap.add_argument("--pace", type=float, default=0.0, metavar="LINES_PER_S",
                    help="feed the lines at this rate, as a sensor would (default 0: as fast as the loop takes them)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--write-csv", default=None, metavar="FILE",
                    help="only write the input lines to FILE (to time `shipcast stream < FILE` as a process) and stop")
    a = ap.parse_args(argv)
    dt = 0.1
    n = int(round(a.minutes * 60 / dt))
    ch = ("sway", "roll", "yaw")
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    rec = simulate_sampled(model, dt=dt, n_steps=n, rng=np.random.default_rng(2), measured=ch,
                           V={c: report_noise("sway-roll-yaw")[c] for c in ch})
    lines = ["t,sway_m,roll_deg,yaw_deg\n"] + [f"{rec.t[k]:.1f},{rec.z[k, 0]:.5f},{rec.z[k, 1] / DEG:.4f},"
                                               f"{rec.z[k, 2] / DEG:.4f}\n" for k in range(n)]
    if a.write_csv:
        with open(a.write_csv, "w") as fh:
            fh.writelines(lines)
        return None
    argl = ["stream", "--estimator", "identified", "--param", f"fit_until={a.fit_min}min",
            "--param", f"swap_after={a.swap_after}",
            "--columns", "t=t,sway=sway_m,roll=roll_deg,yaw=yaw_deg", "--units", "roll=deg,yaw=deg",
            "--horizons", "2s,5s,10s"]
    if a.refit_every:
        argl += ["--param", f"refit_every={a.refit_every}"]
    args = build_parser().parse_args(argl)
    from shipcast.cli.data import stream as stream_module

    box, real, load = _estimator_of(args)
    stream_module.registry.load = load
    io_ = _Timed(lines, a.pace)
    err = io.StringIO()
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        stream(args, io_, io_, err)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    finally:
        stream_module.registry.load = real
    lat = io_.t_write[:io_.n_written] - io_.t_read[1:io_.n_written + 1]  # line 0 is the header
    fits = box["est"].fits
    fit_cpu = float(sum(f["fit_cpu_s"] for f in fits))
    res = {"samples": n, "pace_lines_per_s": a.pace, "swap_after": a.swap_after, "refit_every": a.refit_every, "cpu_s": cpu, "wall_s": wall,
           "samples_per_cpu_s": n / cpu, "samples_per_wall_s": n / wall, "fits": len(fits), "fit_cpu_s": fit_cpu,
           "samples_per_cpu_s_outside_fits": n / (cpu - fit_cpu),
           "swap_wait_s": [round(f["swap_wait_s"], 4) for f in fits], "modes": [f["n_modes"] for f in fits],
           "latency_us": {q: 1e6 * float(np.percentile(lat, float(q[1:]))) for q in ("p50", "p90", "p99", "p99.9")}
           | {"max": 1e6 * float(lat.max())},
           "stderr_lines": len(err.getvalue().splitlines())}
    L = res["latency_us"]
    print(json.dumps(res, indent=1) if a.json else
          f"{n} samples, {len(fits)} fit(s) ({fit_cpu:.2f} CPU-s, {res['modes']} modes, swap waited "
          f"{res['swap_wait_s']} s): {res['samples_per_cpu_s']:.0f} samples/CPU-s, {res['samples_per_wall_s']:.0f} "
          f"samples/wall-s over the hour ({res['samples_per_cpu_s_outside_fits']:.0f}/CPU-s outside the fits); "
          f"latency p50 {L['p50']:.0f} µs, p90 {L['p90']:.0f}, p99 {L['p99']:.0f}, p99.9 {L['p99.9']:.0f}, "
          f"max {L['max'] / 1e6:.3f} s; cpu {cpu:.2f} s, wall {wall:.2f} s")
    return res


if __name__ == "__main__":
    main()
