"""Real-time factor of the MuJoCo truth at dt = 0.01 s, per fidelity level, against bare mj_step.

    .venv/bin/python bench/bench_truth.py [--duration 600] [--group sway-roll-yaw]

Measured in the same process on the same model: bare ``mj_step`` (no forcing), the stepping loop
alone (``HullSimulator.run`` on precomputed forces) and end to end (``simulate``: excitation,
stepping, record).  Also a per-call profile of the pieces one step of the loop is made of.
RTF = sea time / time, one core (the process is single-threaded).  Each figure is the best of
``--repeat`` runs, and is given twice: against wall time and against the process's CPU time
(``time.process_time``), which on a shared, loaded machine excludes the time the process
waited for a core; the two agree on an idle machine.
"""

from __future__ import annotations

import argparse
import math
import time
import timeit

import mujoco
import numpy as np

from shipcast.truth import HullSimulator, Physics, SeaConfig, TruthConfig, simulate
from shipcast.truth.dd963.excitation import build_excitation

FT = 0.3048


def timed(f, repeat: int) -> tuple[float, float]:
    """(best wall s, best CPU s) of ``repeat`` calls of ``f()``."""
    wall, cpu = math.inf, math.inf
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        f()
        wall, cpu = min(wall, time.perf_counter() - w0), min(cpu, time.process_time() - c0)
    return wall, cpu


def bare_mj_step(model, seconds: float) -> None:
    d = mujoco.MjData(model)
    n = int(round(seconds / model.opt.timestep))
    step = mujoco.mj_step
    for _ in range(n):
        step(model, d)


def profile(sim: HullSimulator) -> list[tuple[str, float]]:
    m, d, c = sim.model, sim.data, sim.coupling
    mujoco.mj_forward(m, d)
    a = np.zeros(6)
    K, _, _ = sim.linear_gains()
    z = np.zeros(12)
    from scipy.linalg.lapack import dgesv

    L, w, rhs = np.zeros((6, 18)), np.zeros(18), np.zeros(6)
    S = np.eye(6) * 2.0
    items = {  # the pieces of one nonlinear step (simulator._loop_nonlinear), then what it replaced
        "mj_step (bare)": lambda: mujoco.mj_step(m, d),
        "mj_step1": lambda: mujoco.mj_step1(m, d),
        "mj_step2": lambda: mujoco.mj_step2(m, d),
        "mj_fullM": lambda: mujoco.mj_fullM(m, d, c._M),
        "np.dot(L 6x18, w, out=) (right-hand side)": lambda: np.dot(L, w, out=rhs),
        "LAPACK dgesv 6x6": lambda: dgesv(S, rhs),
        "np.dot(K 6x12, z, out=) (linear loop)": lambda: np.dot(K, z, out=a),
        "replaced: coupling.apply (solve + xfrc wrench)": lambda: c.apply(a, held_acc=np.zeros(len(c.held))),
        "replaced: coupling.apply_acceleration (wrench)": lambda: c.apply_acceleration(a),
        "replaced: np.cross (3-vectors)": lambda: np.cross(a[:3], a[3:]),
    }
    n = 20000
    return [(k, timeit.timeit(f, number=n) / n * 1e6) for k, f in items.items()]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="sea time per case, s")
    ap.add_argument("--group", default="sway-roll-yaw")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the best is reported")
    args = ap.parse_args(argv)
    g = args.group
    speed, heading = (21 * FT, 0.0) if g == "heave-pitch" else (15.5 * FT, math.pi / 4)
    cases = [
        ("model-consistent", TruthConfig(group=g, speed=speed, heading=heading, duration=args.duration, sensors=None)),
        ("report-physics (all switches on)", TruthConfig(group=g, fidelity="report-physics", speed=speed,
                                                         heading=heading, duration=args.duration, sensors=None)),
        ("report-physics, linear rigid body", TruthConfig(
            group=g, fidelity="report-physics", speed=speed, heading=heading, duration=args.duration, sensors=None,
            physics=Physics(nonlinear_rigid_body=False))),
        ("realistic-sea (cos-2s, s=4)", TruthConfig(group=g, fidelity="realistic-sea", speed=speed, heading=heading,
                                                    duration=args.duration, sensors=None,
                                                    sea=SeaConfig(spreading_s=4.0))),
    ]
    print(f"group {g}, dt = 0.01 s, {args.duration:.0f} s sea time per case, best of {args.repeat}, "
          f"mujoco {mujoco.__version__}")
    rows = []
    for label, cfg in cases:
        sim = HullSimulator(group=cfg.group, speed=cfg.speed, heading=cfg.heading, dt=cfg.dt, physics=cfg.physics)
        bare = timed(lambda: bare_mj_step(sim.model, args.duration), args.repeat)
        exc = build_excitation(cfg, np.random.default_rng(1))
        loop = timed(lambda: sim.run(exc.forces, xi0=exc.xi0, v0=exc.v0), args.repeat)
        e2e = timed(lambda: simulate(cfg, np.random.default_rng(1)), args.repeat)
        rows.append((label, *(args.duration / np.array([*bare, *loop, *e2e]))))
    print("\nRTF = sea time / wall time (CPU time in brackets)\n")
    print("| fidelity | bare mj_step RTF | stepping loop RTF | simulate() RTF | loop / bare (CPU) |")
    print("|---|---:|---:|---:|---:|")
    for label, bw, bc, lw, lc, ew, ec in rows:
        print(f"| {label} | {bw:.0f} ({bc:.0f}) | {lw:.0f} ({lc:.0f}) | {ew:.0f} ({ec:.0f}) | {lc / bc:.2f} |")
    sim = HullSimulator(group=g, speed=speed, heading=heading, dt=0.01, physics=Physics())
    print("\n| per call | µs |\n|---|---:|")
    for k, us in profile(sim):
        print(f"| {k} | {us:.2f} |")


if __name__ == "__main__":
    main()
