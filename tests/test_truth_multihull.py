"""K hulls in one MuJoCo model against the single-hull truth, hull by hull, for the same seeds."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from scipy.linalg.lapack import dgesv, dgetrf

from shipcast.truth import Physics, SeaConfig, SensorConfig, TruthConfig, simulate
from shipcast.truth.dd963.multihull import (UNUSED_STAGES, MultiHullError, MultiHullSimulator, _mass_gather_index,
                                            build_multihull_model, simulate_many, sparse_mass)
from shipcast.truth.dd963.simulator import HullSimulator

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
        # Both loops solve the same 6x6 system each step; they differ only in the order of a few sums (the
        # right-hand side as one (K, 18) x (18, 6) product against the single loop's (6, 18) x (18,), numpy's
        # arctan2/arcsin against libm's, mj_mulM against a dense product, the rearranged wrench), each a few
        # ulps per step.  With the held DOFs substituted exactly (held rows s·e_h, truth.coupling's module
        # doc; test_held_rows_are_their_own_pivots below) the solve amplifies those ulps only by the free
        # block's condition, so every signal, accelerations included, agrees to ~1e-14 (measured ≤ 7e-15 over
        # these 2000 steps).  The bound is the 1e-12; with held rows e_h (s = 1) the accelerations
        # differed by 2.3e-12 and this assertion failed.
        for name, v in ref.truth.items():
            assert _rel(recs[i].truth[name], v) <= 1e-12, name
        for name, v in ref.measured.items():
            assert _rel(recs[i].measured[name], v) <= 1e-12, name
        assert _rel(recs[i].qpos, ref.qpos) <= 1e-12


@pytest.mark.parametrize("group", ["five-dof", "heave-pitch", "sway-roll-yaw"])
def test_held_rows_are_their_own_pivots(group):
    """The held rows s·e_h of (M_RB + A) a = rhs pivot on themselves, so the 6x6 solve substitutes the prescribed
    accelerations exactly and pivots only among the free rows (truth.coupling's module doc)."""
    sim = HullSimulator(group=group, speed=5.0, heading=1.0, dt=0.01, physics=Physics())
    c, h = sim.coupling, sim.held
    s = c.held_scale
    assert s == 2.0 ** round(math.log2(s)) and s >= 64 * (np.linalg.norm(sim.M6) + np.linalg.norm(sim.A6))
    rng = np.random.default_rng(4)
    M = np.zeros((6, 6))
    for _ in range(20):  # random attitudes and right-hand sides of the loop's magnitudes
        q = rng.standard_normal(4)
        sim.data.qpos[3:7] = q / np.linalg.norm(q)
        mujoco.mj_forward(sim.model, sim.data)
        mujoco.mj_fullM(sim.model, sim.data, M)
        S = M + c.A
        S[h, :] = 0.0
        S[h, h] = s
        _, piv, _ = dgetrf(S)
        assert all(piv[i] == i for i in h), piv  # LAPACK's partial pivoting keeps each held row for its column
        a_h = rng.standard_normal(len(h)) * 1e-3
        rhs = rng.standard_normal(6) * np.array([1e5, 1e5, 1e6, 1e6, 1e8, 1e7])
        rhs[h] = s * a_h
        assert np.array_equal(dgesv(S, rhs)[2][h], a_h)  # (s·a_h) / s: exact for a power of two
    # the old held rows e_h (s = 1): surge's column pivots on the pitch row (-9.8e6 kg·m against 1), which is
    # what folded the pitch equation into every row and cost ~1e-12 in the accelerations
    S[h, h] = 1.0
    if group == "five-dof":
        assert dgetrf(S)[1][0] != 0


def test_bad_inputs_are_named():
    cfgs = _configs("model-consistent", 10.0)
    with pytest.raises(MultiHullError, match=r"configs\[1\]: every hull needs the same dt and duration"):
        simulate_many([cfgs[0], replace(cfgs[1], duration=20.0)], [np.random.default_rng(0)] * 2)
    with pytest.raises(MultiHullError, match=r"need one rng per config, got 2 configs and 1 rngs"):
        simulate_many(cfgs[:2], [np.random.default_rng(0)])
    with pytest.raises(MultiHullError, match=r"k \(the number of hulls\) must be ≥ 1, got 0"):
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
    # a length and stride that leave partial force blocks and a partial last row (493 = 70·7 + 3, stride 7)
    full = multi.run(F[:, :493])
    strided = multi.run(F[:, :493], record_stride=7)
    for a, b in zip(full, strided):
        for name in ("xi", "vel", "acc", "qpos"):
            assert np.array_equal(getattr(a, name)[::7], getattr(b, name)), name


@pytest.mark.parametrize("physics", [Physics.linear(), Physics()], ids=["linear", "nonlinear"])
def test_unused_stages_change_no_bit(physics):
    """The K-hull model skips MuJoCo stages it has nothing for (UNUSED_STAGES): the records are the same bits."""
    sims = [HullSimulator(group="five-dof", speed=U, heading=phi, dt=0.01, physics=physics) for U, phi, _, _ in CASES]
    multi = MultiHullSimulator(sims)
    assert multi.model.opt.disableflags & UNUSED_STAGES == UNUSED_STAGES
    F = np.random.default_rng(2).standard_normal((3, 400, 6)) * 1e6
    fast = multi.run(F, record_stride=3)
    multi.model.opt.disableflags &= ~UNUSED_STAGES
    full = multi.run(F, record_stride=3)
    for a, b in zip(fast, full):
        for name in ("xi", "vel", "acc", "qpos"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
