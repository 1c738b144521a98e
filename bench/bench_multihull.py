"""K hulls per MuJoCo model against one: aggregate real-time factor of the truth's stepping loop.

    python bench/bench_multihull.py [--k 64] [--seconds 120] [--fidelity model-consistent] [--json]
    python bench/bench_multihull.py --equality --seconds 20     # per-hull agreement with the single hull

From one run (one process, one core, one BLAS thread): the K-hull loop (``shipcast.truth.multihull``), the
single-hull loop (``HullSimulator.run``) on the first hull's forces, and bare ``mj_step`` of the K-hull
model with no forces (the ceiling), each as an aggregate real-time factor = hulls × sea seconds / wall
seconds, where the seconds are this process's CPU time (``time.process_time``: the figure per core, not
diluted by other processes on a shared machine).  The excitation is precomputed before timing (it is the
same for both loops); the end-to-end figure of ``simulate_many`` (excitation and records included) is
printed as well.  Best of ``--repeat`` (the medians too).  ``--json`` prints {"k", "aggregate_rtf",
"single_rtf", "bare_rtf", ...}; ``--breakdown`` adds the CPU µs per step (min and median over ``--repeat``)
of the linear loop's pieces (forced ``mj_step1``/``mj_step2``, a = K z + aF, Q = M a + b, the wrench into
``xfrc_applied``, z, and the records and loop overhead of the loop as run).
"""

from __future__ import annotations

import argparse
import json
import os
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from shipcast.truth import Physics, SeaConfig, SensorConfig, TruthConfig, simulate  # noqa: E402
from shipcast.truth.dd963.excitation import build_excitation  # noqa: E402
from shipcast.truth.dd963.multihull import MultiHullSimulator, simulate_many  # noqa: E402
from shipcast.truth.dd963.simulator import HullSimulator  # noqa: E402


def configs(k: int, seconds: float, fidelity: str, dt: float) -> list[TruthConfig]:
    """K five-dof configs of one case (speed 15.5 ft/s, 45°, sea state 5), no sensors: the seeds of one case."""
    physics = Physics.linear() if fidelity == "model-consistent" else Physics()
    return [TruthConfig(group="five-dof", fidelity=fidelity, speed=15.5 * 0.3048, heading=np.pi / 4,
                        sea=SeaConfig(hs=10 * 0.3048, wm=0.72), duration=seconds, dt=dt, physics=physics,
                        sensors=None) for _ in range(k)]


def cpu_times(fn, repeat: int) -> tuple[float, float]:
    """(least, median) CPU time (s) of this process over ``repeat`` calls: on a shared machine the wall clock
    also counts the time other processes hold the core, the process's CPU time does not."""
    t = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        t.append(time.process_time() - t0)
    return min(t), float(np.median(t))


def breakdown(multi: MultiHullSimulator, sim: HullSimulator, n: int, repeat: int) -> dict[str, dict[str, float]]:
    """CPU µs per step (min and median over ``repeat``) of the linear K-hull loop's pieces, added one at a time
    to a copy of the loop's calls on the model's own buffers (shared gains; the forces are random, small and
    non-zero); each piece is the difference between two levels (of their minima, and of their medians), and
    "loop_as_run" is ``MultiHullSimulator.run`` itself (recording every 10th step, the sensor clock), so
    "records_and_loop_overhead" holds the records, the loop's Python and the per-block aF products."""
    m, d, K = multi.model, multi.data, multi.k
    Kg, _, _ = sim.linear_gains()
    KsT = np.ascontiguousarray(Kg[:, 0:6].T) * multi.dt
    KvT = np.ascontiguousarray(Kg[:, 6:12].T)
    aF = np.random.default_rng(0).standard_normal((n, K, 6)) * 1e-3
    zs, a, av, Q = (np.zeros((K, 6)) for _ in range(4))
    qvel, bias = d.qvel.reshape(K, 6), d.qfrc_bias.reshape(K, 6)
    wb = multi._wrench_buffers()
    R, RT, QT, P, T, t, xfrc = wb.R, wb.RT, wb.QT, wb.P, wb.T, wb.t, wb.xfrc
    RT_lin, QT_lin, P_lin, RT3, QT_rot, P_rot = wb.RT_lin, wb.QT_lin, wb.P_lin, wb.RT3, wb.QT_rot, wb.P_rot
    af, Qf = a.reshape(-1), Q.reshape(-1)
    step1, step2, mulM = mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_mulM
    dot, add, mul = np.dot, np.add, np.multiply

    def run(level: int, forced: bool = True) -> None:
        mujoco.mj_resetData(m, d)
        zs[:] = 0.0
        d.xfrc_applied[1:] = 1e-3 if forced else 0.0
        for k in range(n):
            step1(m, d)
            if level >= 1:  # a = K z + aF_k
                dot(zs, KsT, a)
                dot(qvel, KvT, av)
                add(a, av, a)
                add(a, aF[k], a)
            if level >= 2:  # Q = M_RB(q) a + b
                mulM(m, d, Qf, af)
                add(Q, bias, Q)
            if level >= 3:  # the wrench into xfrc_applied
                RT[:] = R.T
                QT[:] = Q.T
                mul(RT_lin, QT_lin, P_lin)
                mul(RT3, QT_rot, P_rot)
                dot(T, P, t)
                xfrc[:] = QT.T
            step2(m, d)
            if level >= 4:  # z: Σq += q
                add(zs, qvel, zs)
        d.xfrc_applied[:] = 0.0

    def us(fn) -> tuple[float, float]:
        lo, med = cpu_times(fn, repeat)
        return 1e6 * lo / n, 1e6 * med / n

    zero = us(lambda: run(0, forced=False))
    lv = [us(lambda lv=lv: run(lv)) for lv in range(5)]
    F = np.ascontiguousarray(np.random.default_rng(1).standard_normal((K, n, 6)))
    loop = us(lambda: multi.run(F, record_stride=max(1, int(round(0.1 / multi.dt)))))
    names = ["step1_step2_forced", "a_Kz_aF", "Q_mulM_bias", "wrench_xfrc", "z_update"]
    out = {"step1_step2_zero_xfrc": {"min": zero[0], "median": zero[1]}}
    for i, name in enumerate(names):
        out[name] = {"min": lv[i][0] - (lv[i - 1][0] if i else 0.0), "median": lv[i][1] - (lv[i - 1][1] if i else 0.0)}
    out["sum"] = {"min": lv[4][0], "median": lv[4][1]}
    out["loop_as_run"] = {"min": loop[0], "median": loop[1]}
    out["records_and_loop_overhead"] = {"min": loop[0] - lv[4][0], "median": loop[1] - lv[4][1]}
    return out


def equality(seconds: float) -> dict[str, dict[str, float]]:
    """Max relative difference (max |K-hull − single| / max |single| per signal, then the max over the signals
    of a kind) between ``simulate_many`` and ``simulate`` for three different five-dof cases in one model
    (the cases and sensors of tests/test_truth_multihull.py, the flight-deck point included), seeds 10-12,
    per fidelity: {"model-consistent": {"positions_velocities_qpos", "measurements", "accelerations"}, ...}."""
    ft = 0.3048
    sensors = SensorConfig(channels=("heave", "pitch", "sway", "roll", "yaw"), dt=0.1,
                           noise_intensity={"heave": 0.75 * ft**2, "pitch": 3e-4, "sway": 0.1 * ft**2, "roll": 2e-4,
                                            "yaw": 2e-4}, deck_point=(-190 * ft, 0.0, 20 * ft))
    cases = [(3.0, 0.5, 2.0, 0.8), (5.0, 1.2, 4.0, 0.6), (7.0, 2.0, 3.0, 0.72)]

    def rel(x, y) -> float:
        return float(np.max(np.abs(x - y)) / max(float(np.max(np.abs(y))), 1e-300))

    out = {}
    for fidelity, physics in (("model-consistent", Physics.linear()), ("report-physics", Physics())):
        cfgs = [TruthConfig(group="five-dof", fidelity=fidelity, speed=U, heading=phi, sea=SeaConfig(hs=hs, wm=wm),
                            duration=seconds, dt=0.01, physics=physics, sensors=sensors) for U, phi, hs, wm in cases]
        recs = simulate_many(cfgs, [np.random.default_rng(10 + i) for i in range(len(cfgs))])
        worst = {"positions_velocities_qpos": 0.0, "measurements": 0.0, "accelerations": 0.0}
        for i, c in enumerate(cfgs):
            ref = simulate(c, np.random.default_rng(10 + i))
            for name, v in ref.truth.items():
                key = "accelerations" if name.endswith(".acc") else "positions_velocities_qpos"
                worst[key] = max(worst[key], rel(recs[i].truth[name], v))
            for name, v in ref.measured.items():
                worst["measurements"] = max(worst["measurements"], rel(recs[i].measured[name], v))
            worst["positions_velocities_qpos"] = max(worst["positions_velocities_qpos"], rel(recs[i].qpos, ref.qpos))
        out[fidelity] = worst
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, default=64)
    ap.add_argument("--seconds", type=float, default=120.0, help="sea time per hull, s")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--fidelity", default="model-consistent", choices=("model-consistent", "report-physics"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--breakdown", action="store_true", help="also time the linear loop's pieces per step")
    ap.add_argument("--equality", action="store_true",
                    help="instead: per-hull agreement with the single-hull truth (three cases, both fidelities)")
    a = ap.parse_args()
    if a.equality:
        eq = equality(a.seconds)
        if a.json:
            print(json.dumps(eq))
        else:
            for fid, w in eq.items():
                print(f"{fid}, {a.seconds:g} s: max relative difference " + ", ".join(f"{k} {v:.1e}" for k, v in w.items()))
        return
    cfgs = configs(a.k, a.seconds, a.fidelity, a.dt)
    excs = [build_excitation(c, np.random.default_rng(i).spawn(2)[0]) for i, c in enumerate(cfgs)]
    F = np.stack([e.forces for e in excs])
    xi0 = np.stack([np.zeros(6) if e.xi0 is None else e.xi0 for e in excs])
    v0 = np.stack([np.zeros(6) if e.v0 is None else e.v0 for e in excs])
    sims = [HullSimulator(group=c.group, speed=c.speed, heading=c.heading, dt=c.dt, physics=c.physics) for c in cfgs]
    multi = MultiHullSimulator(sims)
    n = F.shape[1]
    stride = max(1, int(round(0.1 / a.dt)))  # the sensor clock: what a sweep keeps
    t_multi = cpu_times(lambda: multi.run(F, xi0=xi0, v0=v0, record_stride=stride), a.repeat)
    single = sims[0]
    t_single = cpu_times(lambda: single.run(F[0], xi0=xi0[0], v0=v0[0]), a.repeat)
    m, d = multi.model, multi.data

    def bare():
        mujoco.mj_resetData(m, d)
        for _ in range(n):
            mujoco.mj_step(m, d)

    t_bare = cpu_times(bare, a.repeat)
    m1, d1 = single.model, single.data

    def bare1():
        mujoco.mj_resetData(m1, d1)
        for _ in range(n):
            mujoco.mj_step(m1, d1)

    t_bare1 = cpu_times(bare1, a.repeat)
    t_e2e = cpu_times(lambda: simulate_many(cfgs, [np.random.default_rng(i) for i in range(a.k)]), 1)
    sea = a.seconds
    out = {"k": a.k, "fidelity": a.fidelity, "dt_s": a.dt, "seconds_per_hull": sea, "repeat": a.repeat,
           "aggregate_rtf": a.k * sea / t_multi[0], "single_rtf": sea / t_single[0], "bare_rtf": a.k * sea / t_bare[0],
           "bare_single_rtf": sea / t_bare1[0], "aggregate_rtf_end_to_end": a.k * sea / t_e2e[0],
           "median": {"aggregate_rtf": a.k * sea / t_multi[1], "single_rtf": sea / t_single[1],
                      "bare_rtf": a.k * sea / t_bare[1], "bare_single_rtf": sea / t_bare1[1]},
           "us_per_hull_step": {"k_hull_loop": 1e6 * t_multi[0] / (a.k * n), "single_loop": 1e6 * t_single[0] / n,
                                "bare_k": 1e6 * t_bare[0] / (a.k * n), "bare_single": 1e6 * t_bare1[0] / n,
                                "k_hull_end_to_end": 1e6 * t_e2e[0] / (a.k * n)},
           "mujoco": mujoco.__version__}
    if a.breakdown and not multi.nonlinear:
        out["breakdown_us_per_step"] = breakdown(multi, single, n, a.repeat)
    if a.json:
        print(json.dumps(out))
        return
    u = out["us_per_hull_step"]
    print(f"{a.fidelity}, five-dof, dt = {a.dt} s, {sea:g} s of sea per hull, best of {a.repeat} "
          f"(median: aggregate {out['median']['aggregate_rtf']:.0f}x, single {out['median']['single_rtf']:.0f}x)")
    print(f"K = {a.k} hulls in one model: aggregate {out['aggregate_rtf']:.0f}x real time "
          f"({u['k_hull_loop']:.3f} us per hull-step); end to end (excitation, records) "
          f"{out['aggregate_rtf_end_to_end']:.0f}x")
    print(f"one hull (HullSimulator.run):  {out['single_rtf']:.0f}x ({u['single_loop']:.3f} us per step)")
    print(f"bare mj_step, K = {a.k}: {out['bare_rtf']:.0f}x ({u['bare_k']:.3f} us per hull-step); "
          f"one hull: {out['bare_single_rtf']:.0f}x ({u['bare_single']:.3f} us)")
    if "breakdown_us_per_step" in out:
        print("per step, all hulls (CPU us, min / median): " + ", ".join(
            f"{k} {v['min']:.1f} / {v['median']:.1f}" for k, v in out["breakdown_us_per_step"].items()))


if __name__ == "__main__":
    main()
