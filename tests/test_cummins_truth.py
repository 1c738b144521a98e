"""The S-175 Cummins truth in MuJoCo against the frequency-domain solution of the same database.

Tolerances (issue 6):
* TD vs FD: 3 % amplitude, 3° phase where |RAO| > 10 % of its max.  Budget, measured on the
  S-175: MuJoCo vs the exact steady state of the same linear Cummins model < 0.3 % / 0.4°
  (semi-implicit Euler at dt = 0.01 s lags by ω·dt/2 ≤ 0.43° at 1.5 rad/s); that linear
  model vs the FD solve ≤ 2.2 % / 2°, set by the database itself: A(ω) and B(ω) of the .mat
  are not Kramers–Kronig consistent (Ogilvie's A∞(ω) spreads by 7 % in heave and pitch over
  0.3–1.5 rad/s), so no causal model reproduces both to better than that.
* K(t) fits: normalised L2 error < 5 % for every diagonal term; A∞ by Ogilvie (eq 63) and by
  the fitted state space (eq 71) within 2 %.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from shipcast.paths import model_file
from shipcast.sea.spectra import jonswap
from shipcast.truth.database.cummins import (CumminsModel, CumminsTruth, decay_metrics, free_decay,
                                             irregular_wave_forces, regular_wave_sweep)
from shipcast.hydro import load_mss_mat
from shipcast.hydro.frequency_domain import compare, free_decay_fd, solve_rao
from shipcast.hydro.radiation import added_mass_infinity_ss

HEADINGS_DEG = (90.0, 135.0, 180.0)
DOFS = {"heave": 2, "roll": 3, "pitch": 4}


@pytest.fixture(scope="module")
def db():
    return load_mss_mat(model_file("s175", "s175.mat"))


@pytest.fixture(scope="module")
def model(db):
    return CumminsModel.from_database(db)


@pytest.fixture(scope="module")
def truth(model):
    return CumminsTruth(model, dt=0.01)


@pytest.fixture(scope="module")
def sweeps(db, truth):
    from shipcast.cli.data.vessel import sweep_frequencies

    w = sweep_frequencies(db, lo=0.3, hi=1.5)
    return {h: regular_wave_sweep(truth, db, omega=w, heading=np.radians(h)) for h in HEADINGS_DEG}


@pytest.mark.slow
def test_retardation_fits_and_a_inf_routes(db, model):
    rad = model.radiation
    diag = {f.i: f for f in rad.fits if f.i == f.j}
    assert sorted(diag) == [0, 1, 2, 3, 4, 5]
    for i, f in diag.items():
        assert f.fit_error < 0.05, (i, f.fit_error)
        assert f.stable and f.passive
    assert np.all(np.linalg.eigvals(rad.A_r).real < 0)
    w = db.freqs
    band = (w >= 0.3) & (w <= 1.5)
    a_ss = added_mass_infinity_ss(rad, w, db.added_mass[0])[band].mean(axis=0)
    for i in range(6):
        assert abs(a_ss[i, i] / rad.A_inf[i, i] - 1) < 0.02, (i, a_ss[i, i], rad.A_inf[i, i])


@pytest.mark.slow
def test_td_matches_fd_within_3_percent_3_degrees(db, model, sweeps):
    for h, sw in sweeps.items():
        assert sw.omega.size >= 12 and sw.omega[0] >= 0.3 and sw.omega[-1] <= 1.5
        X = solve_rao(db, omega=sw.omega, heading=np.radians(h), Bv=model.Bv)
        for name, k in DOFS.items():
            a = compare(sw.td[:, k], X[:, k])
            assert a.n_freqs >= 3
            assert a.amp_rel_err < 0.03 and a.phase_err_deg < 3.0, (name, h, a)


def test_td_matches_its_own_linear_model(sweeps):
    """MuJoCo (nonlinear kinematics, exact added-mass coupling, ZOH memory) against the exact
    linear steady state of the same model: 0.5 % / 0.5° covers the Euler phase lag ω·dt/2."""
    for h, sw in sweeps.items():
        for name, k in DOFS.items():
            a = compare(sw.td[:, k], sw.linear[:, k])
            assert a.amp_rel_err < 0.005 and a.phase_err_deg < 0.5, (name, h, a)


def test_sweep_from_rest_agrees_with_steady_start(db, truth, sweeps):
    """No shortcut from the steady-state start: from rest, after 150 s (> 6 heave/pitch decay
    times; roll is not excited in head seas), the same phasors to 0.5 %."""
    w = sweeps[180.0].omega[[6, 9]]
    sw = regular_wave_sweep(truth, db, omega=w, heading=np.pi, start="rest", settle_s=150.0, window_s=200.0)
    ref = sweeps[180.0].td[[6, 9]]
    for k in (2, 4):
        np.testing.assert_allclose(np.abs(sw.td[:, k]), np.abs(ref[:, k]), rtol=0.005)


@pytest.mark.parametrize("dof, x0, dur", [("heave", 0.5, 60.0), ("roll", 0.1, 200.0)])
def test_free_decay_matches_fd_model(db, model, truth, dof, x0, dur):
    """Period within 1 %, log-decrement within 5 %: the decay's amplitudes one period apart each
    carry the ≤ 2.2 % TD-vs-FD amplitude error above, the phase error ≤ 2° per cycle is < 1 %
    of the period.  Measured: heave 0.4 % / 0.05 %, roll 0.01 % / 0.2 %."""
    k = DOFS[dof]
    td = free_decay(truth, dof=k, x0=x0, duration_s=dur)
    t = np.arange(1, int(dur / 0.05) + 1) * 0.05
    x = free_decay_fd(db, dof=dof, x0=x0, t=t, Bv=model.Bv)
    T_fd, d_fd, n = decay_metrics(t, x)
    assert td.n_peaks >= 5 and n >= 5
    assert abs(td.period_s / T_fd - 1) < 0.01, (dof, td.period_s, T_fd)
    assert abs(td.log_decrement / d_fd - 1) < 0.05, (dof, td.log_decrement, d_fd)


def test_irregular_sea_is_reproducible_and_bounded(db, truth):
    """The seed's case: JONSWAP Hs = 5 m, ωp = 0.56 rad/s, beam seas, spreading exponent 4."""
    omega = np.linspace(0.25, 1.6, 80)
    t = np.arange(0, 2000) * truth.dt
    spec = partial(jonswap, hs=5.0, wp=0.56)
    tau1, eta1 = irregular_wave_forces(db, spectrum=spec, omega=omega, mean_heading=np.pi / 2, spreading_exponent=4,
                                       n_headings=9, t=t, rng=np.random.default_rng(7))
    tau2, _ = irregular_wave_forces(db, spectrum=spec, omega=omega, mean_heading=np.pi / 2, spreading_exponent=4,
                                    n_headings=9, t=t, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(tau1, tau2)
    truth.reset()
    _, eta, _ = truth.run(tau1)
    assert np.all(np.isfinite(eta)) and np.abs(eta[:, 3]).max() < 0.5  # roll stays far below capsizing


def test_input_errors(db, model):
    with pytest.raises(ValueError, match="speed must be 0 m/s"):
        CumminsModel.from_database(db, speed=2.572222, radiation=model.radiation)
    with pytest.raises(ValueError, match=r"dt must be > 0 s, got"):
        CumminsTruth(model, dt=0.0)
    tr = CumminsTruth(model, dt=0.01)
    with pytest.raises(ValueError, match="tau_exc must be a finite"):
        tr.run(np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"amplitude \(of the wave\) must be > 0 m, got"):
        regular_wave_sweep(tr, db, omega=[0.5], heading=0.0, amplitude=-1.0)
    with pytest.raises(ValueError, match="start must be"):
        regular_wave_sweep(tr, db, omega=[0.5], heading=0.0, start="cold")


def test_state_is_the_database_point_when_the_cg_is_offset(model):
    """η is the motion of the database point (the body origin), as M, A, B, C and F are: with
    the CG 2 m below it (r_cg = (0, 0, 2) in b axes) the rest pose reads η = 0 and stays there
    (reading the CG instead gave η3 = 2 m at rest, a 2 m x C33 heave force and a transient that
    still biased a Capytaine box's head-sea heave by 3.9 % after 60 s)."""
    m_ = model.M[0, 0]
    r = np.array([0.0, 0.0, 2.0])
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    M = model.M.copy()
    M[:3, 3:], M[3:, :3] = -m_ * S, m_ * S
    M[3:, 3:] = M[3:, 3:] - m_ * S @ S  # parallel axis: I_o = I_g − m S(r)²
    off = CumminsModel(M=M, A_inf=model.A_inf, C=model.C, Bv=model.Bv, radiation=model.radiation,
                       particulars=model.particulars)
    tr = CumminsTruth(off, dt=0.01)
    tr.reset()
    _, eta, _ = tr.run(np.zeros((500, 6)))
    assert np.abs(eta).max() < 1e-12
    eta0 = np.array([0.0, 0.0, 0.3, 0.02, -0.01, 0.0])
    tr.reset(eta0=eta0)
    _, eta, _ = tr.run(np.zeros((1, 6)))
    np.testing.assert_allclose(eta[0], eta0, atol=1e-12)
