"""Real-time factor of the full testbench pipeline, with the stage breakdown, beside bare ``mj_step``.

    .venv/bin/python bench/bench_pipeline.py [--scenario NAME] [--duration 600] [--repeat 3] [--json]

For each scenario (default: the default case of ``shipcast run``, dd963_sry_ss5_model, and its report-physics
twin) at its physics step (dt = 0.01 s) it measures, in the same process and run:

* **bare mj_step** — ``mujoco.mj_step`` on the truth's own hull model (``shipcast.truth.build_hull_model``),
  no forcing: the floor any MuJoCo truth at this dt can reach;
* **truth: excitation** — ``shipcast.truth.excitation.build_excitation`` (forces and wave elevation,
  precomputed before stepping);
* **truth: hull stepping** — ``shipcast.truth.HullSimulator.run`` over those forces (MuJoCo plus the
  hydrodynamic wrench each step);
* **truth (whole)**, **filter**, **predict + score** — the runner's own stage timings
  (``Result.meta["timings"]``) of ``run_scenario``; **pipeline** — their sum, the number the issue's
  target (≥ 500× real time at dt = 0.01 s) is about.

Real-time factor = simulated sea time / wall time.  Each timing is the best of ``--repeat`` runs
(the machine is shared; the minimum is the least disturbed).  Writing files, figures, recordings and
video are not part of the pipeline figure (they are output, and optional).

``--blas-threads N`` sets ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` / ``MKL_NUM_THREADS`` before numpy is
imported (default: left as the environment has them).  Every matrix in the pipeline is at most 16 × 16 or
N × 16, so BLAS threads buy nothing; on a shared 2-core machine they cost a great deal (spinning threads
compete with the other processes): run both to see it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace


def _blas_threads_from_argv(argv) -> str | None:
    """The value of ``--blas-threads`` (it must act before numpy is imported, so before argparse runs)."""
    for i, a in enumerate(argv):
        if a == "--blas-threads" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--blas-threads="):
            return a.split("=", 1)[1]
    return None


_BLAS = _blas_threads_from_argv(sys.argv[1:])
if _BLAS is not None:
    for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[_v] = _BLAS

import numpy as np  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bare_mj_step(dt: float, n_steps: int, repeat: int) -> float:
    """Seconds for ``n_steps`` bare ``mj_step`` calls on the truth hull model at ``dt``."""
    import mujoco

    from shipcast.truth import build_hull_model

    m = build_hull_model(dt=dt)
    d = mujoco.MjData(m)

    def loop():
        mujoco.mj_resetData(m, d)
        step = mujoco.mj_step
        for _ in range(n_steps):
            step(m, d)

    return _best(loop, repeat)[0]


def truth_parts(scn, repeat: int) -> dict[str, float]:
    """Seconds of the truth's two parts: precomputed excitation, and the hull stepping loop."""
    from shipcast.testbench.scenario.truth_adapter import truth_config
    from shipcast.truth import HullSimulator
    from shipcast.truth.dd963.excitation import build_excitation

    cfg = truth_config(scn)
    t_exc, exc = _best(lambda: build_excitation(cfg, np.random.default_rng(scn.truth.seed)), repeat)
    sim = HullSimulator(group=cfg.group, speed=cfg.speed, heading=cfg.heading, dt=cfg.dt, physics=cfg.physics)
    xi0, v0 = getattr(exc, "xi0", None), getattr(exc, "v0", None)
    t_hull, _ = _best(lambda: sim.run(exc.forces, xi0=xi0, v0=v0), repeat)
    return {"excitation_s": t_exc, "hull_stepping_s": t_hull}


def pipeline(scn, repeat: int) -> dict[str, float]:
    """The runner's stage timings of the best (shortest total) of ``repeat`` runs."""
    from shipcast.testbench.run.runner import run_scenario

    best = None
    for _ in range(repeat):
        r = run_scenario(scn, engine="mujoco")
        if best is None or r.meta["timings"]["total_s"] < best["total_s"]:
            best = dict(r.meta["timings"])
    return best


def measure(name: str, duration: float, repeat: int) -> dict:
    from shipcast.testbench.scenario.schema import load_scenario

    scn = load_scenario(name)
    scn = replace(scn, truth=replace(scn.truth, duration_s=duration))
    dt = scn.truth.dt_s
    n = scn.truth.n_steps
    bare = bare_mj_step(dt, n, repeat)
    parts = truth_parts(scn, repeat)
    pipe = pipeline(scn, repeat)
    rows = {"bare mj_step": bare, "truth: excitation": parts["excitation_s"],
            "truth: hull stepping": parts["hull_stepping_s"], "truth (whole stage)": pipe["truth_s"],
            "filter": pipe["filter_s"], "predict + score": pipe["predict_score_s"], "pipeline": pipe["total_s"]}
    return {"scenario": name, "fidelity": scn.truth.fidelity, "duration_s": duration, "dt_s": dt, "n_steps": n,
            "seconds": rows, "rtf": {k: duration / v for k, v in rows.items()},
            "us_per_step": {k: 1e6 * v / n for k, v in rows.items()},
            "pipeline_over_bare": pipe["total_s"] / bare}


def _print(res: dict) -> None:
    print(f"\n{res['scenario']} ({res['fidelity']}), {res['duration_s']:g} s of sea at dt = {res['dt_s']:g} s "
          f"({res['n_steps']} physics steps)")
    print(f"  {'stage':24s} {'wall s':>9s} {'µs/step':>9s} {'real-time factor':>17s}")
    for k, v in res["seconds"].items():
        print(f"  {k:24s} {v:9.3f} {res['us_per_step'][k]:9.2f} {res['rtf'][k]:16.0f}x")
    print(f"  pipeline / bare mj_step = {res['pipeline_over_bare']:.1f}  (target: pipeline >= 500x real time)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", default=None,
                    help="scenario name (repeatable; default dd963_sry_ss5_model and dd963_sry_ss5_physics)")
    ap.add_argument("--duration", type=float, default=600.0, help="sea time per run, s (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing, best taken (default %(default)s)")
    ap.add_argument("--json", action="store_true", help="print the measurements as JSON")
    ap.add_argument("--blas-threads", default=None,
                    help="BLAS/OpenMP threads, set before numpy is imported (default: the environment's)")
    a = ap.parse_args(argv)
    names = a.scenario or ["dd963_sry_ss5_model", "dd963_sry_ss5_physics"]
    out = [measure(nm, a.duration, a.repeat) for nm in names]
    blas = {v: os.environ.get(v, "unset") for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    for r in out:
        r["blas_threads"] = blas
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"machine: {os.cpu_count()} CPUs, python {sys.version.split()[0]}, "
              + ", ".join(f"{k}={v}" for k, v in out[0]["blas_threads"].items()))
        for r in out:
            _print(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
