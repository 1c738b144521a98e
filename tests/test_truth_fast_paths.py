"""The fast paths of the truth against their plain definitions (issue 4, real-time factor).

* the stepping loops (HullSimulator._loop_nonlinear / _loop_linear: one product for the right-hand
  side, the COM wrench of Q in float arithmetic) against a per-step reference built from
  ``AddedMassCoupling.apply`` (dgesv solve + ``xfrc_applied`` wrench);
* the model-consistent excitation recursion (block recurrence) against the per-step loop;
* ``component_series`` (real stacked product, 256-row blocks) against the direct sum of cosines,
  with and without a time-varying amplitude factor.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from shipcast.linear.recurrence import linear_recurrence
from shipcast.models import SIX_DOF, excitation_model
from shipcast.sea.realisation import component_series
from shipcast.truth import HullSimulator, Physics, TruthConfig
from shipcast.truth.dd963.excitation import _psd_factor, build_excitation

FT = 0.3048
ROLL = SIX_DOF.index("roll")


def _reference_nonlinear(sim: HullSimulator, forces, xi0, v0):
    """The nonlinear equations stepped with AddedMassCoupling.apply (the documented coupling API)."""
    sim.reset(xi0, v0)
    m, d, c = sim.model, sim.data, sim.coupling
    negBC = -np.hstack([sim.C6, sim.B6])
    Kh = sim.K_hold[sim.held]
    n = forces.shape[0]
    Z, ACC = np.empty((n, 12)), np.empty((n, 6))
    for k in range(n):
        mujoco.mj_step1(m, d)
        R = d.xmat[c.body].reshape(3, 3)
        euler = (math.atan2(R[2, 1], R[2, 2]), -math.asin(max(-1.0, min(1.0, R[2, 0]))), math.atan2(R[1, 0], R[0, 0]))
        z = np.concatenate([d.qpos[:3], euler, d.qvel])
        tau = negBC @ z + forces[k]
        if sim.bq:
            p = d.qvel[3]
            tau[ROLL] -= sim.bq * p * abs(p)
        c.apply(tau, held_acc=Kh @ z)
        mujoco.mj_step2(m, d)
        Z[k], ACC[k] = z, d.qacc
    return Z, ACC


@pytest.mark.parametrize("group,nonlinear", [("sway-roll-yaw", True), ("heave-pitch", True), ("five-dof", True),
                                             ("sway-roll-yaw", False)])
def test_fast_loops_match_the_coupling(group, nonlinear):
    speed, heading = (21 * FT, 0.0) if group == "heave-pitch" else (15.5 * FT, math.pi / 4)
    cfg = TruthConfig(group=group, fidelity="report-physics", speed=speed, heading=heading, duration=60.0,
                      sensors=None, physics=Physics(nonlinear_rigid_body=nonlinear))
    exc = build_excitation(cfg, np.random.default_rng(11))
    sim = HullSimulator(group=group, speed=speed, heading=heading, dt=cfg.dt, physics=cfg.physics)
    raw = sim.run(exc.forces, xi0=exc.xi0, v0=exc.v0)
    assert not np.any(sim.data.xfrc_applied) and not np.any(sim.data.qfrc_applied), "the loop must leave no force behind"
    if nonlinear:
        Z, ACC = _reference_nonlinear(sim, exc.forces, exc.xi0, exc.v0)
        ref = {"xi": Z[:, :6], "vel": Z[:, 6:], "acc": ACC}
    else:  # the linear path's own definition: a = K z + Minv F + kq p|p|, integrated by MuJoCo
        sim2 = HullSimulator(group=group, speed=speed, heading=heading, dt=cfg.dt, physics=cfg.physics)
        sim2.reset(exc.xi0, exc.v0)
        K, Minv, kq = sim2.linear_gains()
        m, d = sim2.model, sim2.data
        xs = exc.xi0.copy()
        n = exc.forces.shape[0]
        ref = {"xi": np.empty((n, 6)), "vel": np.empty((n, 6)), "acc": np.empty((n, 6))}
        for k in range(n):
            ref["xi"][k], ref["vel"][k] = xs, d.qvel
            mujoco.mj_step1(m, d)
            z = np.concatenate([xs, d.qvel])
            a = K @ z + Minv @ exc.forces[k] + kq * (d.qvel[3] * abs(d.qvel[3]))
            sim2.coupling.mass_matrix()
            sim2.coupling.apply_acceleration(a)
            mujoco.mj_step2(m, d)
            ref["acc"][k] = d.qacc
            xs = xs + cfg.dt * d.qvel
    for name in ("xi", "vel", "acc"):
        got, want = getattr(raw, name), ref[name]
        scale = np.max(np.abs(want))
        err = np.max(np.abs(got - want)) / scale
        print(f"\n{group} {'nonlinear' if nonlinear else 'linear'} {name}: max |fast - reference| / max |reference| = {err:.1e}")
        # The two paths solve the same system and differ in summation order only (one product L w against
        # −[C B] z and the hold law apart; the wrench in floats against the coupling's), a few ulps per step.
        # With the held DOFs substituted exactly (held rows s·e_h, truth.coupling's module doc) the solve
        # keeps those ulps ulps: measured ≤ 5e-15 over 6000 steps; 1e-12 leaves 200x for other BLAS builds.
        # (With held rows e_h the nonlinear accelerations differed by up to 2.6e-10.)
        assert err < 1e-12, (name, err)


def test_model_consistent_recursion_matches_the_step_loop():
    exc = excitation_model("sway-roll-yaw", speed=15.5 * FT, heading=math.pi / 4, hs=3.0, wm=0.72,
                           sea_variant="listing")
    Phi, Qd = exc.discretize(0.01)
    L = _psd_factor(Qd)
    rng = np.random.default_rng(2)
    n = 20000
    x0 = rng.standard_normal(exc.n_states)
    nu = rng.standard_normal((n, exc.n_states))
    ref = np.empty((n, exc.n_states))
    x = x0
    for k in range(n):
        ref[k] = x
        x = Phi @ x + L @ nu[k]
    got = np.vstack([x0[None], linear_recurrence(F=Phi, B=L, u=nu[:n - 1], x_init=x0, block=32)])
    err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
    print(f"\nblock recurrence vs step loop, {n} steps, {exc.n_states} states: max rel. difference {err:.1e}")
    assert err < 1e-12


@pytest.mark.parametrize("scaled", [False, True])
def test_component_series_matches_the_direct_sum(scaled):
    rng = np.random.default_rng(4)
    K, n, dt = 60, 5000, 0.01
    w = rng.uniform(-1.0, 4.0, K)
    C = rng.standard_normal((K, 3)) + 1j * rng.standard_normal((K, 3))
    t = dt * np.arange(n)
    scale = (lambda tb: 1.0 + 0.5 * np.sin(0.01 * tb[:, None] * (1 + np.arange(K))[None, :])) if scaled else None
    got = component_series(t, omega_e=w, coefficients=C, amplitude_scale=scale, block=256)
    s = np.ones((n, K)) if scale is None else scale(t)
    want = np.einsum("nk,nk,km->nm", s, np.cos(np.outer(t, w)), C.real) - np.einsum(
        "nk,nk,km->nm", s, np.sin(np.outer(t, w)), C.imag)
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    print(f"\ncomponent_series vs direct sum ({'scaled' if scaled else 'constant'} amplitudes): {err:.1e}")
    assert err < 1e-11
