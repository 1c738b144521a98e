"""cProfile of one ``run_scenario`` (after a warm-up run), one BLAS thread, sorted by cumulative time.

    flock /tmp/shipcast_bench.lock .venv/bin/python bench/profile_run.py dd963_sry_ss5_physics 1200 [N_LINES]

Arguments: scenario name, sea time in s (default: as shipped), lines to print (default 28).  The profiler
slows the per-step Python code, so read the shares, not the absolute times; the timings dict printed first
is the profiled run's own.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import cProfile  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402

from shipcast.testbench.run.runner import run_scenario  # noqa: E402
from shipcast.testbench.scenario.schema import load_scenario  # noqa: E402


def main(argv) -> int:
    scn = load_scenario(argv[0])
    if len(argv) > 1:
        scn = replace(scn, truth=replace(scn.truth, duration_s=float(argv[1])))
    run_scenario(scn, engine="mujoco")
    pr = cProfile.Profile()
    pr.enable()
    r = run_scenario(scn, engine="mujoco")
    pr.disable()
    print(r.meta["timings"])
    pstats.Stats(pr).sort_stats("cumulative").print_stats(int(argv[2]) if len(argv) > 2 else 28)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
