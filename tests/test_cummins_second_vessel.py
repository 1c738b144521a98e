"""Issue 6 for a second, physically different vessel: a Capytaine box solved inside the test.

Box L = 40 m, B = 8 m, T = 3 m, CG 1 m below the waterline (r_cg ≠ 0, unlike the S-175 whose
database point is its CG), no viscous roll damping (Bv = 0: its roll resonance at 1.1 rad/s
is ~20x sharper than the S-175's), mesh (16, 4, 4) with a lid (144 immersed panels, no
irregular frequencies up to 2 rad/s), 40 frequencies 0.05-2.0 rad/s.  Everything the S-175
uses, unchanged: ``load_database``, ``CumminsModel.from_database`` defaults,
``sweep_frequencies``, ``regular_wave_sweep`` defaults, ``solve_rao``, ``compare``.

Bound: TD vs FD 3 % / 3° on heave, roll, pitch at 90°, 135°, 180° where |RAO| > 10 % of its
max.  Roll at 180° and pitch at 90° are zero by the box's symmetry (the FD "RAO" there is
BEM round-off, ~1e-9 of the excited value); they are checked to stay at that level in the
TD too instead of being compared as ratios of noise.
Measured (``pytest -s``): heave ≤ 1.46 % / 0.74°, roll ≤ 2.19 % / 0.97° (at the resonance),
pitch ≤ 0.85 % / 0.41°; TD vs its own linear model ≤ 0.4 % / 0.2°.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from bem_helpers import box40_netcdf

cpt = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
xr = pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")

from shipcast.cli.data.vessel import sweep_frequencies  # noqa: E402
from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, regular_wave_sweep  # noqa: E402
from shipcast.hydro import load_database  # noqa: E402
from shipcast.hydro.frequency_domain import compare, solve_rao  # noqa: E402
from shipcast.hydro.radiation import DampingDataWarning  # noqa: E402

pytestmark = pytest.mark.slow  # a Capytaine BEM solve of the box and its Cummins truth (module fixtures)

RHO, G = 1025.0, 9.81
L, B_, T = 40.0, 8.0, 3.0
HEADINGS_DEG = (90.0, 135.0, 180.0)
DOFS = {"heave": 2, "roll": 3, "pitch": 4}
SYMMETRY_ZERO = {(180.0, "roll"), (90.0, "pitch")}


@pytest.fixture(scope="module")
def box_file(tmp_path_factory):
    # the package's box barge (L, B_, T above), shipcast headings 180°, 135°, 90°
    return box40_netcdf(tmp_path_factory.mktemp("box"), omega=np.linspace(0.05, 2.0, 40))


@pytest.fixture(scope="module")
def db(box_file):
    return load_database(box_file)


@pytest.fixture(scope="module")
def model(db):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DampingDataWarning)  # the lidded solve passes the damping check
        return CumminsModel.from_database(db)


@pytest.fixture(scope="module")
def sweeps(db, model):
    truth = CumminsTruth(model, dt=0.01)
    w = sweep_frequencies(db, lo=0.3, hi=1.5)
    return {h: regular_wave_sweep(truth, db, omega=w, heading=np.radians(h)) for h in HEADINGS_DEG}


def test_box_is_a_different_vessel(db, model):
    np.testing.assert_allclose(db.r_cg, [0.0, 0.0, 1.0])
    assert np.all(model.Bv == 0)
    # the coarse mesh is not reciprocal (A24 vs A42 ~1 %): sway-roll memory fitted both ways
    pairs = {(f.i, f.j) for f in model.radiation.fits}
    assert {(1, 3), (3, 1)} <= pairs
    f24, f42 = ([f for f in model.radiation.fits if (f.i, f.j) == p][0] for p in ((1, 3), (3, 1)))
    assert f24.A is not f42.A and model.radiation.A_inf[1, 3] != model.radiation.A_inf[3, 1]
    for f in model.radiation.fits:
        if f.i == f.j:
            assert f.fit_error < 0.05 and f.stable and f.passive


def test_td_matches_fd_within_3_percent_3_degrees(db, model, sweeps):
    report = []
    for h, sw in sweeps.items():
        assert sw.omega.size >= 12 and sw.omega[0] >= 0.3 - 1e-9 and sw.omega[-1] <= 1.5 + 1e-9
        X = solve_rao(db, omega=sw.omega, heading=np.radians(h), Bv=model.Bv)
        for name, k in DOFS.items():
            if (h, name) in SYMMETRY_ZERO:
                continue
            a = compare(sw.td[:, k], X[:, k])
            report.append(f"{h:g} {name}: {a.amp_rel_err:.4f} {a.phase_err_deg:.2f} deg n={a.n_freqs} amp={sw.amplitude:.4g} m")
            assert a.n_freqs >= 1
            assert a.amp_rel_err < 0.03 and a.phase_err_deg < 3.0, (name, h, a)
    print("\n".join(["TD vs FD (amp rel, phase):"] + report))


def test_symmetry_zero_motions_stay_zero(db, model, sweeps):
    peak = {name: max(np.abs(solve_rao(db, omega=sw.omega, heading=np.radians(h), Bv=model.Bv)[:, k]).max()
                      for h, sw in sweeps.items()) for name, k in DOFS.items()}
    for h, name in SYMMETRY_ZERO:
        k = DOFS[name]
        X = solve_rao(db, omega=sweeps[h].omega, heading=np.radians(h), Bv=model.Bv)[:, k]
        assert np.abs(X).max() < 1e-6 * peak[name], (h, name)
        assert np.abs(sweeps[h].td[:, k]).max() < 1e-3 * peak[name], (h, name)


def test_td_matches_its_own_linear_model(sweeps):
    for h, sw in sweeps.items():
        for name, k in DOFS.items():
            if (h, name) in SYMMETRY_ZERO:
                continue
            a = compare(sw.td[:, k], sw.linear[:, k])
            assert a.amp_rel_err < 0.005 and a.phase_err_deg < 0.5, (name, h, a)


def test_longer_settle_and_window_change_nothing(db, model, sweeps):
    """The lightly damped roll (decay time ~50 s) is settled: from the linear steady state only
    the TD-vs-linear mismatch decays, and 60 s + 200 s and 200 s + 400 s give the same roll
    to 0.05 % / 0.09° at the resonance (0.5 % at the smallest roll), far inside 3 % / 3°."""
    truth = CumminsTruth(model, dt=0.01)
    sw = regular_wave_sweep(truth, db, omega=sweeps[90.0].omega, heading=np.pi / 2, settle_s=200.0, window_s=400.0,
                            amplitude=sweeps[90.0].amplitude)
    ref = sweeps[90.0].td
    a = compare(sw.td[:, 3], ref[:, 3])
    a0 = compare(sw.td[:, 3], ref[:, 3], threshold=0.0)
    print(f"roll 90 deg, 200 s + 400 s vs 60 s + 200 s: {a.amp_rel_err:.2e} {a.phase_err_deg:.3f} deg where |RAO| > 10 %; "
          f"{a0.amp_rel_err:.2e} {a0.phase_err_deg:.3f} deg at all 13")
    assert a.amp_rel_err < 2e-3 and a.phase_err_deg < 0.2, a  # measured 5e-4, 0.09°
    assert a0.amp_rel_err < 0.01 and a0.phase_err_deg < 0.2, a0
