"""The example operability sweep on 1 and on N workers (and on Ray): wall time, speed-up, identical tables.

    python bench/bench_sweep.py [--sweep bench/sweeps/operability_example.toml] [--workers 2] [--ray]
                                [--cases N] [--out DIR] [--json]

Runs every case of the sweep (``--cases N``: the first N only, for a quick look) into ``DIR/w1`` with one
worker (in this process), ``DIR/w<N>`` with the local process pool and, with ``--ray``, ``DIR/ray`` on an
in-process Ray cluster of N CPUs; checks that the results tables are identical, writes the operability
CSVs and polar PNGs of the pool run, and reports the speed-up t(1) / t(N) (target ≥ 1.8 for N = 2).  The
load average is printed with it: on a shared machine the other processes' load takes cores from the
workers.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

from shipcast.cli.runs.sweep import write_operability  # noqa: E402
from shipcast.io.results_table import CaseWriter, read_results  # noqa: E402
from shipcast.testbench.campaign.sweep import load_sweep  # noqa: E402
from shipcast.testbench.campaign.sweep_runner import run_cases  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def timed(cases, out: Path, name: str, **kw) -> tuple[float, object]:
    if out.exists():
        shutil.rmtree(out)
    t0 = time.perf_counter()
    counts = run_cases(cases, sink=CaseWriter(out, sweep_name=name), **kw)
    return time.perf_counter() - t0, counts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default=str(REPO / "bench" / "sweeps" / "operability_example.toml"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ray", action="store_true", help="also run on an in-process Ray cluster")
    ap.add_argument("--cases", type=int, default=None, help="only the first N cases")
    ap.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--hulls-scan", default=None, metavar="K,K,...",
                    help="instead: CPU seconds per case, one worker, for each --hulls value (e.g. 1,4,8)")
    a = ap.parse_args()
    sweep = load_sweep(a.sweep)
    cases = sweep.cases if a.cases is None else sweep.cases[:a.cases]
    if a.hulls_scan:
        res = {}
        for h in (int(x) for x in a.hulls_scan.split(",")):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.process_time()
                c = run_cases(cases, sink=CaseWriter(d, sweep_name=sweep.name), workers=1, hulls=h)
                res[h] = (time.process_time() - t0) / len(cases)
            print(f"--hulls {h}: {res[h]:.2f} CPU-s per case ({len(cases)} cases, {c.failed} failed)")
        if a.json:
            print(json.dumps({"cpu_s_per_case": res, "cases": len(cases)}))
        return 0
    if a.cases is not None:
        sweep = replace(sweep, cases=tuple(cases))
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    load0 = os.getloadavg()
    t1, c1 = timed(cases, out / "w1", sweep.name, workers=1)
    tn, cn = timed(cases, out / f"w{a.workers}", sweep.name, workers=a.workers)
    ref = read_results(out / "w1")
    same = read_results(out / f"w{a.workers}").equals(ref)
    res = {"sweep": sweep.name, "cases": len(cases), "duration_s": cases[0].scenario.truth.duration_s,
           "t1_s": t1, f"t{a.workers}_s": tn, "workers": a.workers, "speedup": t1 / tn,
           "failed": c1.failed + cn.failed, "identical_tables": same, "rows": ref.num_rows,
           "cpus": os.cpu_count(), "loadavg_before": load0, "loadavg_after": os.getloadavg(), "out": str(out)}
    if a.ray:
        tr, cr = timed(cases, out / "ray", sweep.name, workers=a.workers, ray="auto")
        res.update(t_ray_s=tr, ray_speedup=t1 / tr, ray_identical_tables=read_results(out / "ray").equals(ref))
        res["failed"] += cr.failed
    written = write_operability(sweep, out / f"w{a.workers}")
    if "overall" in written:
        res["operability"] = dict(zip(("mean", "ci95_lo", "ci95_hi"), written["overall"]))
    if a.json:
        print(json.dumps(res))
    else:
        print(f"{sweep.name}: {len(cases)} cases of {res['duration_s']:g} s; load average {load0[0]:.1f} before")
        print(f"1 worker {t1:.1f} s; {a.workers} workers {tn:.1f} s: speed-up {res['speedup']:.2f}x "
              f"(target >= 1.8x); tables identical: {same}")
        if a.ray:
            print(f"Ray ({a.workers} CPUs) {res['t_ray_s']:.1f} s: speed-up {res['ray_speedup']:.2f}x; "
                  f"tables identical: {res['ray_identical_tables']}")
        if "operability" in res:
            o = res["operability"]
            print(f"operability {100 * o['mean']:.1f} % [{100 * o['ci95_lo']:.1f}, {100 * o['ci95_hi']:.1f}] "
                  f"-> {out / f'w{a.workers}'}")
    return 0 if same and not res["failed"] and res.get("ray_identical_tables", True) else 1


if __name__ == "__main__":
    sys.exit(main())
