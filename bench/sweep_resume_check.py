"""Kill a sweep halfway and rerun it: only the rest runs, and the table has exactly every case once.

    python bench/sweep_resume_check.py --complete DIR [--sweep bench/sweeps/operability_example.toml]
                                       [--out /tmp/sweep_resume] [--keep 112] [--kill-at 130]

``DIR`` is the output folder of a complete run of the sweep.  The check copies the case files of its first
``--keep`` cases into ``--out`` (the part done before an interruption), starts ``shipcast sweep`` on it with
2 workers, SIGKILLs its whole process group once ``--kill-at`` case files exist, reruns the same command,
and compares the resulting table with DIR's (rows, distinct cases, equality).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from shipcast.io.results_table import read_results
from shipcast.testbench.campaign.sweep import load_sweep

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--complete", required=True)
    ap.add_argument("--sweep", default=str(REPO / "bench" / "sweeps" / "operability_example.toml"))
    ap.add_argument("--out", default="/tmp/sweep_resume")
    ap.add_argument("--keep", type=int, default=112)
    ap.add_argument("--kill-at", type=int, default=130)
    a = ap.parse_args()
    src, out = Path(a.complete), Path(a.out)
    shutil.rmtree(out, ignore_errors=True)
    (out / "results").mkdir(parents=True)
    sweep = load_sweep(a.sweep)
    for c in sweep.cases[:a.keep]:
        shutil.copy(src / "results" / f"case-{c.config_hash}.parquet", out / "results")
    cmd = [sys.executable, "-m", "shipcast", "sweep", a.sweep, "--out", str(out), "--workers", "2", "--json",
           "--no-figures"]
    p = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    while len(list((out / "results").glob("case-*.parquet"))) < a.kill_at and p.poll() is None:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    n = len(list((out / "results").glob("case-*.parquet")))
    print(f"after SIGKILL: {n} case files, {len(list((out / 'results').glob('.*.tmp')))} temporaries")
    r = subprocess.run(cmd, capture_output=True, text=True)
    print("rerun:", r.stdout.strip())
    t, ref = read_results(out), read_results(src)
    same = t.equals(ref)
    print(f"cases {len(set(t.column('config_hash').to_pylist()))}, rows {t.num_rows}; equal to the complete "
          f"table: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
