"""Frequency domain against the database's own motion RAOs: the conventions reconciled.

The S-175 .mat (ShipX/VERES via MSS) is the reference.  What is established here, and
documented in docs/validation_vessel.md:

* reference point: the RAOs are about the CG (VERES motion point, eq 38); A, B, C, MRB are
  moved there from MSS's CO.  Then heave and pitch agree to solver round-off at zero speed;
* phase sign e^{+iωt} and heading β = π − β_VERES are right (otherwise nothing would agree);
* speed: the RAO axis is the wave frequency; A, B act at the encounter frequency;
* Bv: the database RAOs contain none of MSS's Bv (its sway and yaw rows balance with the
  potential B alone); roll contains VERES's own amplitude-linearised roll damping, which
  the .mat does not carry — a property of the data, measured, not fixed.
"""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.paths import model_file
from shipcast.hydro import load_mss_mat
from shipcast.hydro.frequency_domain import band_frequencies, compare, encounter_frequency, fd_vs_db, solve_rao

HEADINGS = np.radians([90.0, 135.0, 180.0])


@pytest.fixture(scope="module")
def db():
    return load_mss_mat(model_file("s175", "s175.mat"))


def test_heave_pitch_reproduce_database_at_zero_speed(db):
    # at the data's own frequencies nothing is interpolated: the only error is the data's
    # printed precision (VERES writes 8 significant digits) -> 1e-5 relative, 1e-3 deg
    w = band_frequencies(db, lo=0.3, hi=1.5)
    assert w.size >= 12
    res = fd_vs_db(db, omega=w, headings=HEADINGS, dofs=("heave", "pitch"), viscous=False)
    for dof, per in res.items():
        for h, a in per.items():
            assert a.n_freqs >= 7
            assert a.amp_rel_err < 1e-5 and a.phase_err_deg < 1e-3, (dof, np.degrees(h), a)


def test_database_rao_contains_no_mss_bv_in_sway_yaw(db):
    """Rows 2 and 6 of [−ω²(M+A) + iωB + C] X_db − F vanish with the potential B alone."""
    w = db.freqs
    for ih in (9, 13):
        X, F = db.motion_rao[0, ih], db.force_rao[0, ih]
        H = -w[:, None, None] ** 2 * (db.mrb + db.added_mass[0]) + 1j * w[:, None, None] * db.damping[0] + db.restoring[0]
        r = np.einsum("wij,wj->wi", H, X) - F
        for k in (1, 5):
            assert np.max(np.abs(r[:, k]) / np.abs(F[:, k])) < 1e-5
        Hv = H + 1j * w[:, None, None] * db.viscous_damping[0]
        rv = np.einsum("wij,wj->wi", Hv, X) - F
        assert np.max(np.abs(rv[:, 1]) / np.abs(F[:, 1])) > 1e-2  # with MSS's Bv22 the row no longer balances


def test_roll_residual_is_a_linearised_damping_the_mat_lacks(db):
    """Roll row residual Z = (F − H X)_4 / X_4: its real part (an inertia/stiffness) is the
    same for every heading, its imaginary part (a damping ω·ΔB) depends on heading, i.e. on
    the roll amplitude — VERES's amplitude-linearised viscous roll damping."""
    w = db.freqs
    Z = []
    for ih in (9, 13):
        X, F = db.motion_rao[0, ih], db.force_rao[0, ih]
        H = -w[:, None, None] ** 2 * (db.mrb + db.added_mass[0]) + 1j * w[:, None, None] * db.damping[0] + db.restoring[0]
        Z.append((F - np.einsum("wij,wj->wi", H, X))[:, 3] / X[:, 3])
    band = (w > 0.3) & (w < 0.8)
    Z = np.array(Z)[:, band]
    np.testing.assert_allclose(Z[0].real, Z[1].real, rtol=1e-3)
    assert np.max(np.abs(Z[0].imag - Z[1].imag) / np.abs(Z[0].imag)) > 0.05
    # and so the FD roll with the .mat's Bv (or without) disagrees with the data by more than 2x at resonance
    res = fd_vs_db(db, omega=band_frequencies(db), headings=HEADINGS[:1], dofs=("roll",))
    assert res["roll"][float(HEADINGS[0])].amp_rel_err > 1.0


@pytest.mark.parametrize("iu", [1, 2, 3, 4])
def test_forward_speed_uses_encounter_frequency(db, iu):
    """At U > 0 the RAOs are per wave frequency ω; A and B belong to ω_e.  Tolerance 1 %: A, B
    are linearly interpolated to ω_e between data points Δω ≤ 0.09 rad/s apart, an O(Δω²·A'')
    error measured below 0.3 % at every speed.  Grid headings (130°, 180°): at U > 0 the
    operator depends on heading through ω_e, so heading interpolation (135° = mean of 130° and
    140°) is no longer exact — that costs up to 6 % at 10 m/s and is not what this tests."""
    U = float(db.velocities[iu])
    w = band_frequencies(db, lo=0.3, hi=1.0)
    for h in np.radians([130.0, 180.0]):
        ok = encounter_frequency(w, heading=h, speed=U) <= db.freqs[-1]
        X = solve_rao(db, omega=w[ok], heading=h, speed=U, viscous=False)
        R = db.rao("motion", omega=w[ok], heading=h, speed=U)
        for k in (2, 4):
            a = compare(X[:, k], R[:, k])
            assert a.amp_rel_err < 0.01 and a.phase_err_deg < 1.0, (U, np.degrees(h), k, a)
        # the same solve at the wave frequency misses by tens of per cent
        mats = db.matrices(omega=w[ok], speed=U)
        H = -w[ok, None, None] ** 2 * (db.mrb + mats["A"]) + 1j * w[ok, None, None] * mats["B"] + mats["C"]
        Xw = np.linalg.solve(H, db.rao("force", omega=w[ok], heading=h, speed=U)[..., None])[..., 0]
        assert compare(Xw[:, 2], R[:, 2]).amp_rel_err > 0.2


def test_beam_seas_encounter_equals_wave_frequency(db):
    w = band_frequencies(db)
    np.testing.assert_allclose(encounter_frequency(w, heading=np.pi / 2, speed=10.0), w, atol=1e-12)
    assert np.all(encounter_frequency(w, heading=np.pi, speed=5.0) > w)
