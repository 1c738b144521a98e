"""Cost of the ``identified`` estimator: the first fit (CPU s), the cost after it (µs per sample, its refits included)
and the whole record's (µs per sample, every fit amortised).

The buoy extract ``tests/data/measured/waverider_00-01h.csv`` (heave, north, west at 1.28 Hz, 1 h) is fed through
``update_many`` in blocks of 256 samples at the horizons a replay asks for (2/5/10 s and the error curve's
half-second grid to 20 s).  The fit is the CPU time (``time.process_time``) of the block in which the fit
happens, less that block's streaming share; the streaming cost is the CPU time per sample of every block after
it (the online refits fall in these blocks); the amortised cost is the whole record's CPU time per sample.  Each
number is the best of ``--repeat`` runs.  Run with OPENBLAS_NUM_THREADS=1 for comparable numbers.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/identified_cost.py [--param structure=modes]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_replay import log_context

from identified_window import json_params  # bench/ is on the path of a script run from it

ROOT = Path(__file__).resolve().parents[1]
BLOCK = 256


def horizons(dt: float) -> np.ndarray:
    step = max(1, int(round(0.5 / dt)))
    grid = step * np.arange(int(np.floor(20.0 / (step * dt) + 0.5)) + 1)
    return np.union1d(np.rint(np.array([2.0, 5.0, 10.0]) / dt), grid) * dt


def once(t, Z, ctx, params, fit_until_s):
    est = IdentifiedEstimator(fit_until=fit_until_s, **params)
    est.start(ctx, rng=np.random.default_rng(0))
    h = horizons(ctx.dt_s)
    fit_cpu, stream_cpu, stream_n, total = None, 0.0, 0, 0.0
    for i in range(0, t.size, BLOCK):
        c0 = time.process_time()
        est.update_many(t[i:i + BLOCK], Z[i:i + BLOCK], h)
        c = time.process_time() - c0
        total += c
        if fit_cpu is None and est.filter is not None:
            fit_cpu = c
        elif fit_cpu is not None:
            stream_cpu += c
            stream_n += min(BLOCK, t.size - i)
    per = stream_cpu / max(stream_n, 1)
    return fit_cpu - BLOCK * per, per * 1e6, est, total / t.size * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--param", action="append", default=[], help="KEY=VALUE for IdentifiedEstimator (JSON value)")
    ap.add_argument("--fit-until", type=float, default=1800.0, help="s")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    params = json_params(a.param)
    log = read_log(ROOT / "tests" / "data" / "measured" / "waverider_00-01h.csv",
                   columns="t=time_s,heave=heave_m,north=north_m,west=west_m")
    t, Z, ctx = log.t, log.matrix(), log_context(log)
    runs = [once(t, Z, ctx, params, a.fit_until) for _ in range(a.repeat)]
    fit = min(r[0] for r in runs)
    stream = min(r[1] for r in runs)
    amortised = min(r[3] for r in runs)
    print(f"identified {params or '(defaults)'} on the buoy (3 channels, fit at t = {a.fit_until:g} s, "
          f"{len(runs[0][2].fits)} fit(s)): first fit {fit:.3f} CPU-s, after it {stream:.1f} us/sample, "
          f"amortised {amortised:.1f} us/sample (best of {a.repeat})")


if __name__ == "__main__":
    main()
