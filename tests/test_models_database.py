"""The report's reduced-order filter model from any database (``shipcast.models.database_model``) and its cache.

* Heave-pitch of the S-175 through the generic entry point is the committed model (a
  **snapshot**, ``tests/data/s175_hp_longcrested_snapshot.npz``: a regression pin, not a validation).
* Sway-roll-yaw of the S-175 and both groups of a Capytaine box against the frequency-domain solution.
  The model is the constant-coefficient ship (A, B at ω*) driven by the force fits, so against the FD
  solve with the *same* constant coefficients and the database's exact forces (X_cc = Z⁻¹F) it differs
  only by the fits: X_m − X_cc = Z⁻¹ ΔF, ΔF = H − F.  By Minkowski's inequality, in the spectrum-weighted
  norm ‖x‖_S = √(Σ S |x|²) on the fit grid, ‖X_m,i − X_cc,i‖_S ≤ Σ_j max_ω |Z⁻¹_ij| ‖ΔF_j‖_S, and
  ‖ΔF_j‖_S = ε_j ‖F_j‖_S with ε_j the fit report's weighted error (checked to be that, to rounding).  The
  test asserts the sharper pointwise form ‖Σ_j |Z⁻¹_ij| |ΔF_j| ‖_S (itself ≤ that bound, which is loose where
  a lightly damped resonance makes max|Z⁻¹| large) plus 1 % of ‖X_cc‖_S for the solve's rounding, and
  prints the model's error against the full FD solution (A(ω), B(ω)), which is the report's
  constant-coefficient approximation; ``hydro="radiation"`` (A∞ + the fitted radiation memory) removes it.
* Refusals (one line naming the parameter, or the DOF, heading and band) and the on-disk cache.
Measured (``pytest -s``): S-175 SRY at φ 60°, force fits 0.65 / 1.7 / 1.6 % weighted, model vs FD
9.7 / 20.7 / 15.5 % with constant A, B (sway / roll / yaw); S-175 heave-pitch at φ 45°, model vs FD
6.5 / 8.0 % with constant A, B, 2.3 / 1.7 % with radiation states.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from bem_helpers import box40_netcdf
from s175_snapshot import FIT_RTOL, assert_is_the_snapshot, max_relative_difference

from shipcast.conventions import ShipcastError
from shipcast.estimation.kalman import dare_residual, design_discrete
from shipcast.hydro.database import DOFS
from shipcast.models import deck_point_outputs
from shipcast.models.database.database_model import (AUTO_CC_LIMIT, FIT_TARGET, REPORT_SIGN, build_database_model,
                                                     database_filter_model, fd_rao, force_fits, model_rao)
from shipcast.models.fit.fit_report import DatabaseModelError, FitError, FitReport
from shipcast.models.cache.model_cache import ModelCache
from shipcast.models.database.s175 import s175_database
from shipcast.sea.spectra import jonswap

HS, WP = 5.0, 0.56


@pytest.fixture(scope="module")
def db():
    return s175_database()


@pytest.fixture(scope="module")
def sry(db):
    return build_database_model(db, group="sway-roll-yaw", heading=math.radians(60.0), hs=HS, wm=WP, spectrum="jonswap")


def _wn(x, S):
    return math.sqrt(float(np.sum(S * np.abs(x) ** 2)))


def check_against_constant_coefficient_fd(db, model, report, *, hs, wm, phi):
    """The Minkowski bound of the module docstring on every model DOF; returns {dof: (model vs FD, bound)}."""
    dofs = report.model_dofs
    k = [DOFS.index(d) for d in dofs]
    sub = np.ix_(k, k)
    ss = np.outer(REPORT_SIGN[k], REPORT_SIGN[k])
    fits = {f.dof: f for f in force_fits(model)}
    entry = {f.dof: f for f in report.forces}
    band = next(f.band for f in report.forces if f.status == "fitted")
    w = np.linspace(band[0], band[1], 300)  # the fit grid of the "fitted" DOFs (n_fit = 300)
    S = jonswap(w, hs=hs, wp=wm)
    beta = math.pi - phi
    mats = db.matrices(omega=[model.meta["omega_star"]])
    Bv = db.matrices(omega=[db.freqs[0]])["Bv"][0]
    M = (db.mrb + mats["A"][0])[sub] * ss
    Bt = (mats["B"][0] + Bv)[sub] * ss
    C = mats["C"][sub] * ss
    Z = -w[:, None, None] ** 2 * M + 1j * w[:, None, None] * Bt + C
    Zi = np.linalg.inv(Z)
    F = REPORT_SIGN[k] * db.rao("force", omega=w, heading=beta)[:, k]  # report axes, at the reference point
    Xcc = np.einsum("wij,wj->wi", Zi, F)
    Xm = model_rao(model, w, dofs)
    Xfd = fd_rao(db, w, dofs, heading=phi)
    d_up = float(model.meta["eta_point_upwave_m"])
    dF = np.zeros_like(F)
    for j, d in enumerate(dofs):
        if d in fits:  # residual of the fit per unit elevation at the reference point
            dF[:, j] = fits[d](w) * np.exp(1j * w**2 / db.g * d_up) - F[:, j]
            if entry[d].status == "fitted":  # the report's error is this residual's norm on the fit grid
                assert _wn(dF[:, j], S) == pytest.approx(entry[d].weighted_error * _wn(F[:, j], S), rel=1e-6)
        else:
            assert entry[d].status == "not-excited"
            dF[:, j] = -F[:, j]
    out = {}
    for i, d in enumerate(dofs):
        bound = sum(np.abs(Zi[:, i, j]).max() * _wn(dF[:, j], S) for j in range(len(dofs)))
        tight = _wn(np.sum(np.abs(Zi[:, i, :]) * np.abs(dF), axis=1), S)  # |Σ_j a_j b_j| ≤ Σ_j |a_j||b_j| pointwise
        err = _wn(Xm[:, i] - Xcc[:, i], S)
        assert tight <= bound * (1 + 1e-12)
        assert err <= tight + 0.01 * _wn(Xcc[:, i], S), (d, err, tight, bound)
        out[d] = (_wn(Xm[:, i] - Xfd[:, i], S) / _wn(Xfd[:, i], S), bound / _wn(Xcc[:, i], S), err / _wn(Xcc[:, i], S))
    return out


# ---------------------------------------------------------------------------------------------- S-175
def test_s175_heave_pitch_is_the_committed_model(db):
    """The snapshot (tests/s175_snapshot.py), compared at the tolerance its fits' stopping criterion supports;
    a model one percent away in ωm is outside that tolerance (so it can fail)."""
    m, rep = database_filter_model(db, group="heave-pitch", speed=0.0, heading=math.radians(45.0), hs=HS, wm=WP,
                                   spectrum="jonswap", cache=False, hydro="constant")
    assert_is_the_snapshot(m)
    off, _ = database_filter_model(db, group="heave-pitch", speed=0.0, heading=math.radians(45.0), hs=HS,
                                   wm=1.01 * WP, spectrum="jonswap", cache=False, hydro="constant")
    assert max_relative_difference(off) > 100 * FIT_RTOL
    # the constant-coefficient approximation alone costs 6.4 / 8.0 %: above AUTO_CC_LIMIT, so "auto" (the default
    # of database_filter_model) adds radiation states here; the snapshot is the report's constant-A, B model
    assert rep.hydro == "constant" and rep.model_dofs == ("heave", "pitch") and len(rep.forces) == 2
    assert AUTO_CC_LIMIT < max(e for _, e in rep.constant_coefficient_error) < 0.10
    json.dumps(rep.to_dict())  # JSON-able as it is


def test_s175_sway_roll_yaw_against_fd(db, sry):
    m, rep = sry
    assert m.is_stable() and m.group == "sway-roll-yaw"
    for nm in ("eta", "sway", "roll", "yaw", "sway.vel", "roll.acc", "yaw.acc"):
        m.output_index(nm)
    for nm in ("sway", "roll", "yaw", "sway.vel", "roll.vel", "yaw.vel"):  # exact rates: no noise on the ship
        assert abs(m.C[m.output_index(nm)] @ m.G).max() == 0.0
    assert rep.model_dofs == ("sway", "roll", "yaw") and m.meta["free_dofs"] == ("sway", "yaw")
    print()
    print(rep.table())
    for d, (e_fd, bound, e_cc) in check_against_constant_coefficient_fd(db, m, rep, hs=HS, wm=WP,
                                                                         phi=math.radians(60.0)).items():
        print(f"  {d}: model vs constant-coefficient FD {100 * e_cc:.2f} % (bound {100 * bound:.2f} %), "
              f"vs FD {100 * e_fd:.2f} %")
    # deck-point outputs work on it (lateral motion of a point 10 m forward, 20 m up)
    dp = deck_point_outputs(m, x=10.0, y=0.0, z=20.0)
    row = dp.C[dp.output_index("deck.lateral")]
    np.testing.assert_array_equal(row, m.C[1] - 20.0 * m.C[2] + 10.0 * m.C[3])


@pytest.mark.slow
def test_s175_radiation_states_remove_the_constant_coefficient_error(db):
    kw = dict(group="heave-pitch", heading=math.radians(45.0), hs=HS, wm=WP, spectrum="jonswap")
    m_c, _ = build_database_model(db, **kw)
    m_r, rep = build_database_model(db, **kw, hydro="radiation")
    assert m_r.is_stable() and "radiation" in m_r.blocks and rep.hydro == "radiation"
    # every retardation fit met build_radiation_model's own acceptance tolerance (tol = 0.02)
    assert rep.radiation and all(r.fit_error <= 0.02 for r in rep.radiation)
    w = np.linspace(*rep.forces[0].band, 200)
    S = jonswap(w, hs=HS, wp=WP)
    X = fd_rao(db, w, rep.model_dofs, heading=math.radians(45.0))
    Xc, Xr = model_rao(m_c, w, rep.model_dofs), model_rao(m_r, w, rep.model_dofs)
    print()
    for j, d in enumerate(rep.model_dofs):
        ec, er = _wn(Xc[:, j] - X[:, j], S) / _wn(X[:, j], S), _wn(Xr[:, j] - X[:, j], S) / _wn(X[:, j], S)
        print(f"  {d}: vs FD constant A/B {100 * ec:.2f} %, radiation states {100 * er:.2f} %")
        assert er < ec, d
    # the filter's Riccati equation is solved to rounding on it (the radiation states are balanced): the DARE
    # residual relative to the solution's largest entry at the 1e-9 level (scipy's solver reaches ~1e-13 here)
    d = design_discrete(m_r, measured=["heave", "pitch"], V={"heave": 1e-3, "pitch": 3e-7}, dt=0.1)
    assert dare_residual(d.Phi, d.H, d.Qd, d.Rd, d.P_prior) <= 1e-9 * np.abs(d.P_prior).max()


def test_s175_forward_speed_interpolates_in_speed(db):
    """5 m/s lies between the database's 2.57 and 5.14 m/s: built, stable, encounter-frequency band."""
    m, rep = build_database_model(db, group="heave-pitch", heading=math.radians(45.0), hs=HS, wm=WP, speed=5.0,
                                  spectrum="jonswap", n_fit=120)
    assert m.is_stable() and rep.speed == 5.0
    we_hi = rep.forces[0].band[1]
    w_hi = float(np.linspace(db.freqs[0], db.freqs[-1], 20001)[jonswap(np.linspace(db.freqs[0], db.freqs[-1], 20001),
                                                                       hs=HS, wp=WP) >= 0.01 * jonswap(WP, hs=HS, wp=WP)][-1])
    assert we_hi == pytest.approx(w_hi + w_hi**2 * 5.0 * math.cos(math.radians(45.0)) / db.g, rel=1e-9)


def test_s175_five_dof_is_both_groups_on_one_sea(db):
    """At zero speed the S-175's vertical and lateral DOFs are uncoupled (MRB, A, B, C), so the five-DOF model's
    motions per unit wave are those of the two group models: same fits on the same grid, same ship blocks."""
    kw = dict(heading=math.radians(60.0), hs=HS, wm=WP, spectrum="jonswap", force_order=4, n_fit=100)
    m5, r5 = build_database_model(db, group="five-dof", **kw)
    assert r5.model_dofs == ("heave", "pitch", "sway", "roll", "yaw") and m5.is_stable()
    w = np.linspace(0.4, 1.3, 40)
    for group in ("heave-pitch", "sway-roll-yaw"):
        m, rep = build_database_model(db, group=group, **kw)
        np.testing.assert_allclose(model_rao(m5, w, rep.model_dofs), model_rao(m, w, rep.model_dofs), rtol=1e-7)


# ---------------------------------------------------------------------------------------------- supply vessel
SUPPLY = Path(__file__).parent / "data" / "supply.mat"  # MSS supply vessel, MIT (tests/data/LICENSE-MSS.txt)


def test_supply_head_sea_heave_force_takes_the_order_its_band_needs():
    """The supply vessel's heave force in head seas (φ 180° at zero speed, JONSWAP Hs 3 m, ωp 0.75 rad/s) has notches
    in the sea's band (λ ≈ L/n): no fit of order ≤ 6 meets FIT_TARGET there (with the order capped at 6 the heave
    falls back to a lower order), and the order chosen up to 12 does.  Checked through the Minkowski bound of the
    module docstring (which also recomputes each "fitted" error from the fit's residual), the fits' share of the
    model's heave error against the constant-coefficient FD solve is at least halved (the capped fit misses by ~5
    times the target, so a halving is a loose demand on a fit that meets it)."""
    from shipcast.hydro import load_database

    sdb = load_database(SUPPLY)
    # measured with the report's sea as the model's (sea_model "report"); with the fitted sea (the default) the heave
    # is the order-10 wide-band refit (2.9 %), so the case does not show the band fit's choice of order
    kw = dict(group="heave-pitch", heading=math.pi, hs=3.0, wm=0.75, spectrum="jonswap", hydro="constant",
              sea_model="report")
    capped, rep6 = build_database_model(sdb, max_force_order=6, **kw)
    model, rep = build_database_model(sdb, **kw)
    heave6 = next(e for e in rep6.forces if e.dof == "heave")
    heave = next(e for e in rep.forces if e.dof == "heave")
    assert heave6.order <= 6 and heave.order > 6 and heave.status == "fitted"
    assert heave.weighted_error <= FIT_TARGET < heave6.weighted_error
    assert any(n.startswith("heave force") and f"order {heave.order} (order 6 " in n for n in rep.notes), rep.notes
    r6 = check_against_constant_coefficient_fd(sdb, capped, rep6, hs=3.0, wm=0.75, phi=math.pi)
    r = check_against_constant_coefficient_fd(sdb, model, rep, hs=3.0, wm=0.75, phi=math.pi)
    print(f"\n  supply heave, fits' share of the model error: {100 * r6['heave'][2]:.1f} % (order <= 6), "
          f"{100 * r['heave'][2]:.1f} % (order {heave.order}); model vs FD {100 * r6['heave'][0]:.1f} -> "
          f"{100 * r['heave'][0]:.1f} %")
    assert r["heave"][2] < 0.5 * r6["heave"][2]


# ---------------------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("kw, match", [
    (dict(group="sway-roll-yaw", heading=0.0), r"no force on sway, roll, yaw at heading φ 0\.0 deg \(database β 180\.0 deg\) over the band"),
    (dict(group="heave-pitch", heading=0.5, speed=20.0), r"speed 20 m/s is outside the velocities of database 's175' \(\[0, 10\.2889\] m/s\); the model does not extrapolate in speed"),
    (dict(group="heave-pitch", heading=0.5, speed=2.0, hydro="radiation"), r"hydro 'radiation' is zero-speed only"),
    (dict(group="roll-only", heading=0.5), r"group must be one of heave-pitch, sway-roll-yaw, five-dof, got 'roll-only'"),
    (dict(group="heave-pitch", heading=0.5, hs=float("nan")), r"hs must be finite, got nan m"),
    (dict(group="heave-pitch", heading=0.5, force_order=7), r"force_order must be an even integer in \[2, 12\], got 7"),
    (dict(group="heave-pitch", heading=0.5, max_force_order=14), r"max_force_order must be an even integer in \[2, 12\], got 14"),
    (dict(group="heave-pitch", heading=0.5, fit_target=0.0), r"fit_target \(a fraction\) must be > 0, got 0\.0"),
])
def test_refusals_are_one_line_and_name_the_problem(db, kw, match):
    args = dict(hs=HS, wm=WP, spectrum="jonswap") | kw
    with pytest.raises(DatabaseModelError, match=match) as exc:
        build_database_model(db, **args)
    assert isinstance(exc.value, ShipcastError) and "\n" not in str(exc.value)


def test_a_fit_that_cannot_be_made_names_dof_heading_and_band(db):
    with pytest.raises(FitError, match=r"the sway force at heading φ 60\.0 deg \(database β 120\.0 deg\), band "
                                       r"0\.367-1\.41 rad/s: the order-6 rational fit misses the database by") as exc:
        build_database_model(db, group="sway-roll-yaw", heading=math.radians(60.0), hs=HS, wm=WP, spectrum="jonswap",
                             max_fit_error=1e-4)
    assert exc.value.dof == "sway" and exc.value.heading_rad == pytest.approx(math.radians(60.0))
    assert exc.value.band[0] == pytest.approx(0.367, abs=1e-3)


# ---------------------------------------------------------------------------------------------- cache
def _same(a, b):
    assert a.state_names == b.state_names and a.output_names == b.output_names and a.output_units == b.output_units
    for k in "AGWC":
        x, y = getattr(a, k), getattr(b, k)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), k
    assert dict(a.blocks) == dict(b.blocks) and dict(a.meta) == dict(b.meta) and a.group == b.group
    for f, g in zip(force_fits(a), force_fits(b), strict=True):
        assert f.num.tobytes() == g.num.tobytes() and f.den.tobytes() == g.den.tobytes() and f.band == g.band


def test_cache_hit_equals_a_fresh_build_bit_for_bit(db, tmp_path, caplog):
    cache = ModelCache(tmp_path)
    kw = dict(group="heave-pitch", speed=0.0, heading=math.radians(45.0), hs=HS, wm=WP, spectrum="jonswap",
              force_order=4, n_fit=100)
    m1, r1 = database_filter_model(db, **kw, cache=cache)
    assert (cache.hits, cache.misses) == (0, 1) and len(list(tmp_path.glob("*.npz"))) == 1
    entry = next(tmp_path.glob("*.npz"))
    m2, r2 = database_filter_model(db, **kw, cache=cache)
    assert (cache.hits, cache.misses) == (1, 1)
    fresh, rf = database_filter_model(db, **kw, cache=False)
    for m in (m1, m2):
        _same(m, fresh)
    assert json.dumps(r2.to_dict()) == json.dumps(rf.to_dict()) and isinstance(r2, FitReport)
    # another design point, another key; another database content, another key
    k0 = cache.key(db, kw)
    assert cache.key(db, kw | {"heading": math.radians(46.0)}) != k0
    assert cache.key(replace(db, restoring=db.restoring * (1 + 1e-12)), kw) != k0
    # a corrupt entry is rebuilt (and overwritten), with a warning
    entry.write_bytes(b"not a zip file")
    m3, _ = database_filter_model(db, **kw, cache=cache)
    assert cache.misses == 2 and "unreadable" in caplog.text
    _same(m3, fresh)
    assert ModelCache(tmp_path).load(entry, key=entry.stem)[0].A.tobytes() == fresh.A.tobytes()  # overwritten
    with pytest.raises(ValueError, match="entry holds key"):  # an entry under the wrong name is not trusted
        ModelCache.load(entry, key="0" * 64)


def test_cache_lives_under_shipcast_cache(db, tmp_path, monkeypatch):
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path))
    database_filter_model(db, group="heave-pitch", speed=0.0, heading=math.radians(45.0), hs=HS, wm=WP,
                          spectrum="jonswap", force_order=4, n_fit=60)
    assert len(list((tmp_path / "models").glob("*.npz"))) == 1


# ---------------------------------------------------------------------------------------------- a Capytaine body
@pytest.fixture(scope="module")
def box_db(tmp_path_factory):
    """The coarse Capytaine box of tests/bem_helpers.py (surge couples to pitch), loaded."""
    from shipcast.hydro import load_database

    return load_database(box40_netcdf(tmp_path_factory.mktemp("box")))


@pytest.mark.parametrize("group", ["heave-pitch", "sway-roll-yaw"])
@pytest.mark.slow
def test_capytaine_box_both_groups(box_db, group):
    phi = math.radians(45.0)
    m, rep = build_database_model(box_db, group=group, heading=phi, hs=2.0, wm=0.8, spectrum="jonswap", force_order=4,
                                  n_fit=300)
    assert m.is_stable() and rep.max_weighted_error <= 0.20
    # no viscous damping: the constant-coefficient approximation misses the sharp resonances by far more than the
    # 10 % of hydro "auto", which would use radiation states here
    assert max(e for _, e in rep.constant_coefficient_error) > 0.5
    if group == "heave-pitch":  # the waterline reference point couples surge to pitch: surge joins the model
        assert rep.model_dofs == ("heave", "pitch", "surge") and any("surge added" in n for n in rep.notes)
    print()
    print(rep.table())
    for d, (e_fd, bound, e_cc) in check_against_constant_coefficient_fd(box_db, m, rep, hs=2.0, wm=0.8, phi=phi).items():
        print(f"  {d}: model vs constant-coefficient FD {100 * e_cc:.2f} % (bound {100 * bound:.2f} %), "
              f"vs FD {100 * e_fd:.2f} %")
