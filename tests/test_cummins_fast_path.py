"""CumminsTruth.run (the rearranged fast loop) against the plain loop it replaced (_run_reference).

The fast loop solves the constant body-axis system (M_b + A∞) a_b = τ − Pᵀb, writes the
COM wrench into xfrc_applied in float arithmetic, and fuses the force and the ZOH radiation update into one product; the
reference is the step-by-step loop on AddedMassCoupling.apply (mj_fullM, dgesv, xfrc_applied
wrench) and the 144x144 update.  Both must give the same trajectory to round-off.
"""

from __future__ import annotations

from functools import partial

import mujoco
import numpy as np
import pytest

from shipcast.paths import model_file
from shipcast.sea.spectra import jonswap
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, irregular_wave_forces
from shipcast.hydro import load_mss_mat


@pytest.fixture(scope="module")
def setup():
    db = load_mss_mat(model_file("s175", "s175.mat"))
    truth = CumminsTruth(CumminsModel.from_database(db), dt=0.01)
    t = np.arange(2000) * 0.01
    tau, _ = irregular_wave_forces(db, spectrum=partial(jonswap, hs=5.0, wp=0.56), omega=np.linspace(0.25, 1.6, 60),
                                   mean_heading=np.pi / 3, spreading_exponent=4, n_headings=5, t=t,
                                   rng=np.random.default_rng(7))
    return truth, tau


def _relmax(a, b):
    return float(np.max(np.abs(a - b).max(axis=0) / np.maximum(np.abs(b).max(axis=0), 1e-300)))


@pytest.mark.slow
def test_fast_loop_equals_reference_irregular_sea(setup):
    truth, tau = setup
    eta0 = np.array([0.3, -0.4, 0.5, 0.08, -0.03, 0.2])  # all DOFs moving, attitude off zero
    nu0 = np.array([0.6, 0.2, -0.3, 0.02, 0.03, -0.02])
    chi0 = np.random.default_rng(3).normal(size=truth.model.radiation.n_states) * 1e3
    out = {}
    for name in ("_run_reference", "run"):
        truth.reset(eta0=eta0, nu0=nu0, chi0=chi0)
        t1, e1, v1 = getattr(truth, name)(tau[:1200])
        c1 = truth.chi.copy()
        t2, e2, v2 = getattr(truth, name)(tau[1200:])  # continues: χ and the MuJoCo state carry over
        out[name] = (np.concatenate([e1, e2[1:]]), np.concatenate([v1, v2[1:]]), c1, truth.chi.copy(), t1, t2)
        assert not np.any(truth.mj_data.qfrc_applied)
        if name == "run":  # the fast loop leaves no wrench behind (the reference keeps its last one)
            assert not np.any(truth.mj_data.xfrc_applied)
    ref, fast = out["_run_reference"], out["run"]
    np.testing.assert_array_equal(fast[4], ref[4])
    np.testing.assert_array_equal(fast[5], ref[5])
    assert np.degrees(np.abs(ref[0][:, 3]).max()) > 1.0  # a real sea state, not a rest run
    for a, b in zip(fast[:4], ref[:4]):
        assert _relmax(a, b) < 1e-12


def test_zero_steps_and_initial_state(setup):
    truth, _ = setup
    eta0 = np.array([0.0, 0.0, 0.2, 0.05, 0.01, -0.1])
    nu0 = np.array([0.1, 0.0, 0.0, 0.0, 0.01, 0.0])
    truth.reset(eta0=eta0, nu0=nu0)
    chi = truth.chi.copy()
    t, eta, nu = truth.run(np.zeros((0, 6)))
    np.testing.assert_array_equal(t, [0.0])
    np.testing.assert_allclose(eta[0], eta0, atol=1e-14)
    np.testing.assert_allclose(nu[0], nu0, atol=1e-14)
    np.testing.assert_array_equal(truth.chi, chi)


def test_body_mass_matrix_is_constant_in_body_axes(setup):
    """The fast loop's premise: a free body's M_RB(q) = P M_b Pᵀ, P = diag(R, I₃)."""
    truth, _ = setup
    m = truth.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    Mb = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, Mb)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.normal(size=4)
        d.qpos[3:7] = q / np.linalg.norm(q)
        d.qpos[:3] = rng.normal(size=3)
        mujoco.mj_forward(m, d)
        M = np.zeros((6, 6))
        mujoco.mj_fullM(m, d, M)
        P = np.eye(6)
        P[:3, :3] = d.xmat[truth.body].reshape(3, 3)
        assert np.abs(M - P @ Mb @ P.T).max() <= 1e-14 * np.abs(Mb).max()
