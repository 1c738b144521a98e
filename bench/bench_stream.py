"""Throughput and per-sample latency of ``shipcast stream`` (the command's own loop, in-process).

One hour of 10 Hz roll/pitch/sway-like samples (simulated from the report's sway-roll-yaw model,
sensor noise included) is fed as CSV lines to :func:`shipcast.cli.stream.stream`, the body of
``shipcast stream``, with the ``identified`` estimator (``fit_until`` 5 min: the fit happens inside
the hour and is the latency maximum).  Reported: samples per CPU second (process time, one core: the
machine may be shared), per-line latency percentiles (read → line written, wall clock), and the
throughput without the one line that carries the fit.

    PYTHONPATH=src python bench/bench_stream.py [--minutes 60] [--fit-min 5]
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
from shipcast.cli.stream import stream  # noqa: E402
from shipcast.estimation import report_noise, simulate_sampled  # noqa: E402
from shipcast.models import build_model  # noqa: E402
from shipcast.units import DEG, FT  # noqa: E402


class _Timed:
    """stdin/stdout stand-ins that stamp when each line is read and written."""

    def __init__(self, lines):
        self.lines = lines
        self.t_read = np.empty(len(lines))
        self.c_read = np.empty(len(lines))
        self.t_write = []
        self.c_write = []

    def __iter__(self):
        for i, ln in enumerate(self.lines):
            self.t_read[i] = time.perf_counter()
            self.c_read[i] = time.process_time()
            yield ln

    def write(self, s):
        self.t_write.append(time.perf_counter())
        self.c_write.append(time.process_time())

    def flush(self):
        pass


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--fit-min", type=float, default=5.0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    dt = 0.1
    n = int(round(a.minutes * 60 / dt))
    ch = ("sway", "roll", "yaw")
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    rec = simulate_sampled(model, dt=dt, n_steps=n, rng=np.random.default_rng(2), measured=ch,
                           V={c: report_noise("sway-roll-yaw")[c] for c in ch})
    lines = ["t,sway_m,roll_deg,yaw_deg\n"] + [f"{rec.t[k]:.1f},{rec.z[k, 0]:.5f},{rec.z[k, 1] / DEG:.4f},"
                                               f"{rec.z[k, 2] / DEG:.4f}\n" for k in range(n)]
    args = build_parser().parse_args(["stream", "--estimator", "identified", "--param", f"fit_until={a.fit_min}min",
                                      "--columns", "t=t,sway=sway_m,roll=roll_deg,yaw=yaw_deg",
                                      "--units", "roll=deg,yaw=deg", "--horizons", "2s,5s,10s"])
    io_ = _Timed(lines)
    err = io.StringIO()
    c0, w0 = time.process_time(), time.perf_counter()
    stream(args, io_, io_, err)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    lat = np.asarray(io_.t_write) - io_.t_read[1:]  # line 0 is the header
    cpu_line = np.asarray(io_.c_write) - io_.c_read[1:]
    worst = float(lat.max())
    fit_cpu = float(cpu_line.max())
    res = {"samples": n, "cpu_s": cpu, "wall_s": wall, "samples_per_cpu_s": n / cpu,
           "samples_per_cpu_s_without_fit_line": (n - 1) / (cpu - fit_cpu), "fit_cpu_s": fit_cpu,
           "latency_us": {"p50": 1e6 * float(np.median(lat)), "p99": 1e6 * float(np.percentile(lat, 99)),
                          "max (the fit)": 1e6 * worst},
           "stderr_lines": len(err.getvalue().splitlines())}
    print(json.dumps(res, indent=1) if a.json else
          f"{n} samples: {res['samples_per_cpu_s']:.0f} samples/CPU-s ({res['samples_per_cpu_s_without_fit_line']:.0f} "
          f"without the fit line); latency p50 {res['latency_us']['p50']:.0f} µs, p99 {res['latency_us']['p99']:.0f} µs,"
          f" max {worst:.2f} s (the fit, {fit_cpu:.2f} CPU-s); cpu {cpu:.1f} s, wall {wall:.1f} s")
    return res


if __name__ == "__main__":
    main()
