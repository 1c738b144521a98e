"""K hulls in one MuJoCo model against the single-hull truth, hull by hull, for the same seeds."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from shipcast.truth import Physics, SeaConfig, SensorConfig, TruthConfig, simulate
from shipcast.truth.multihull import (MultiHullError, MultiHullSimulator, _mass_gather_index, build_multihull_model,
                                      simulate_many, sparse_mass)
from shipcast.truth.simulator import HullSimulator

FT = 0.3048
DECK = (-190 * FT, 0.0, 20 * FT)  # the flight-deck point of dd963_5dof_deck_model
SENSORS = SensorConfig(channels=("heave", "pitch", "sway", "roll", "yaw"), dt=0.1,
                       noise_intensity={"heave": 0.75 * FT**2, "pitch": 3e-4, "sway": 0.1 * FT**2, "roll": 2e-4,
                                        "yaw": 2e-4}, deck_point=DECK)
#: three different cases in one model: speed (m/s), heading φ (rad), Hs (m), ωm (rad/s)
CASES = [(3.0, 0.5, 2.0, 0.8), (5.0, 1.2, 4.0, 0.6), (7.0, 2.0, 3.0, 0.72)]


def _configs(fidelity: str, duration: float) -> list[TruthConfig]:
    physics = Physics.linear() if fidelity == "model-consistent" else Physics()
    return [TruthConfig(group="five-dof", fidelity=fidelity, speed=U, heading=phi, sea=SeaConfig(hs=hs, wm=wm),
                        duration=duration, dt=0.01, physics=physics, sensors=SENSORS) for U, phi, hs, wm in CASES]


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def test_model_has_k_independent_free_hulls_and_the_mass_gather_is_mujocos():
    m = build_multihull_model(k=4, dt=0.01)
    assert (m.nbody, m.nv, m.njnt, m.ngeom) == (5, 24, 4, 0)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    q = rng.standard_normal((4, 7))
    q[:, 3:] /= np.linalg.norm(q[:, 3:], axis=1, keepdims=True)
    d.qpos[:] = q.ravel()
    mujoco.mj_forward(m, d)
    idx = _mass_gather_index(m, d, 4)
    dense = np.zeros((24, 24))
    mujoco.mj_fullM(m, d, dense)
    for i in range(4):  # the gathered blocks are mj_fullM's own numbers, and nothing couples the hulls
        assert np.array_equal(sparse_mass(d)[idx[i]], dense[6 * i:6 * i + 6, 6 * i:6 * i + 6])
        dense[6 * i:6 * i + 6, 6 * i:6 * i + 6] = 0.0
    assert not dense.any()


def test_model_consistent_hulls_equal_the_single_hull_truth():
    cfgs = _configs("model-consistent", 60.0)
    recs = simulate_many(cfgs, [np.random.default_rng(10 + i) for i in range(len(cfgs))])
    for i, c in enumerate(cfgs):
        ref = simulate(c, np.random.default_rng(10 + i))
        assert set(recs[i].truth) == set(ref.truth) and set(recs[i].measured) == set(ref.measured)
        # the same excitation and sensor streams: the seeds are split exactly as simulate splits them
        for name in ("eta", "F.heave", "F.roll"):
            assert np.array_equal(recs[i][name], ref[name])
        # the stepping differs from the single loop only in round-off (batched products, mj_mulM and the
        # rearranged wrench, each ≤ a few ulps per step); the linear dynamics are stable or, in sway and yaw,
        # integrate that round-off: ~1e-14 after 6000 steps, well inside the 1e-12 of the issue
        for name, v in ref.truth.items():
            assert _rel(recs[i].truth[name], v) <= 1e-12, name
        for name, v in ref.measured.items():
            assert _rel(recs[i].measured[name], v) <= 1e-12, name
        assert _rel(recs[i].qpos, ref.qpos) <= 1e-12


def test_report_physics_hulls_equal_the_single_hull_truth():
    cfgs = _configs("report-physics", 20.0)[:2]
    recs = simulate_many(cfgs, [np.random.default_rng(20 + i) for i in range(len(cfgs))])
    for i, c in enumerate(cfgs):
        ref = simulate(c, np.random.default_rng(20 + i))
        for name, v in ref.truth.items():
            if name.endswith(".acc"):
                continue
            assert _rel(recs[i].truth[name], v) <= 1e-12, name
        for name, v in ref.measured.items():
            assert _rel(recs[i].measured[name], v) <= 1e-12, name
        # The recorded acceleration is MuJoCo's qacc = M_RB⁻¹(Q − b) with Q = M_RB a + b, a the solution of
        # (M_RB + A) a = rhs: a round trip through two 6x6 solves, each with a forward error of ~ε·κ
        # (Higham, Accuracy and Stability, §7.1).  The K-hull loop solves with numpy's batched LAPACK and the
        # single loop with scipy's dgesv (different builds round differently), so the two accelerations may
        # differ by up to the sum of both computations' bounds: 2·2·ε·(κ(M_RB) + κ(M_RB + A)) ≈ 3e-12
        # relative; positions and velocities, integrals of it, agree to ~1e-14 (above).
        sim = HullSimulator(group=c.group, speed=c.speed, heading=c.heading, dt=c.dt, physics=c.physics)
        f = sim.free
        kappa = np.linalg.cond(sim.M6) + np.linalg.cond((sim.M6 + sim.A6)[np.ix_(f, f)])
        tol = 4.0 * np.finfo(float).eps * kappa
        assert 1e-12 < tol < 1e-11
        for name, v in ref.truth.items():
            if name.endswith(".acc"):
                assert _rel(recs[i].truth[name], v) <= tol, name


def test_bad_inputs_are_named():
    cfgs = _configs("model-consistent", 10.0)
    with pytest.raises(MultiHullError, match=r"configs\[1\]: every hull needs the same dt and duration"):
        simulate_many([cfgs[0], replace(cfgs[1], duration=20.0)], [np.random.default_rng(0)] * 2)
    with pytest.raises(MultiHullError, match=r"need one rng per config, got 2 configs and 1 rngs"):
        simulate_many(cfgs[:2], [np.random.default_rng(0)])
    with pytest.raises(MultiHullError, match=r"k must be a positive number of hulls, got 0"):
        build_multihull_model(k=0)
    sims = [HullSimulator(group="five-dof", speed=3.0, heading=0.5, dt=0.01, physics=Physics.linear())] * 2
    multi = MultiHullSimulator(sims)
    with pytest.raises(MultiHullError, match=r"forces must be a finite \(K=2, n, 6\) array, got shape \(3, 10, 6\)"):
        multi.run(np.zeros((3, 10, 6)))
    with pytest.raises(MultiHullError, match=r"every hull needs the same dt"):
        MultiHullSimulator([sims[0], HullSimulator(group="five-dof", speed=3.0, heading=0.5, dt=0.02,
                                                   physics=Physics.linear())])


def test_record_stride_keeps_every_nth_step_of_the_full_record():
    cfgs = _configs("model-consistent", 5.0)
    sims = [HullSimulator(group=c.group, speed=c.speed, heading=c.heading, dt=c.dt, physics=c.physics) for c in cfgs]
    multi = MultiHullSimulator(sims)
    F = np.random.default_rng(1).standard_normal((3, 500, 6)) * 1e6
    full = multi.run(F)
    strided = multi.run(F, record_stride=10)
    for a, b in zip(full, strided):
        assert np.array_equal(a.xi[::10], b.xi) and np.array_equal(a.acc[::10], b.acc)
        assert math.isclose(b.xi.shape[0], 50)
