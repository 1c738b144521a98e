"""Lightly damped roll through the validation gate on three Capytaine hulls of different form.

Hulls (``shipcast.hydro.bem_hulls``, coarse meshes with a lid, no viscous damping, written as
Capytaine NetCDF and read back with ``load_database``, and as an MSS .mat in the WAMIT-derived
layout read back with ``load_mss_mat``): a box barge 40 × 8 × 3 m, a Wigley hull 60 × 8 × 3.5 m,
a ballasted vertical cylinder R 6 m, T 8 m.  40 frequencies 0.05–2.0 rad/s, β = 90°, 135°, 180°.
Each has a roll resonance in the band with ζ < 2 % (asserted from the data below, and checked
against the half-power width of the FD roll RAO).

What is checked, and where the bound comes from:
* the gate's default frequencies put ≥ 3 within ±2ζω_n of every lightly damped resonance (the
  database grid alone, 0.05 rad/s apart, puts 0–1 in a peak 0.016–0.022 rad/s wide);
* TD (MuJoCo Cummins truth) against FD within the issue's 3 % / 3° for heave, roll, pitch at the
  three headings, over those frequencies;
* the two radiation-fit conditions at the resonance (``build_radiation_model``): damping error
  ≤ 0.5 % of the total damping, added mass equal to the data's at ω_n;
* an FD-vs-database disagreement caused by the data (RAOs with a roll damping the file lacks) is
  flagged in the table and the missing damping is recovered.
Timing: TD at dt = 0.02 s, not the command's 0.01 s, to halve the cost.  That is a coarser
variant, not a looser bound: semi-implicit Euler lags by ω dt / 2 = 0.86° at 1.5 rad/s, and at a
sharp resonance its O(dt) error is amplified (box roll, ζ = 0.006: 0.63 % at dt = 0.02 s here
against 0.35 % at 0.01 s on the bench's finer mesh), still inside 3 % / 3°.  The dt = 0.01 s figures, finer meshes and the
S-175 with a lightly damped roll are ``bench/validate_hulls.py``'s (docs/validation_vessel.md,
"Lightly damped roll").
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

cpt = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
xr = pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")

from shipcast.cli.data.vessel import format_table, sweep_frequencies, validate  # noqa: E402
from shipcast.hydro import load_database, load_mss_mat, write_mss_mat  # noqa: E402
from shipcast.hydro.formats import bem_hulls  # noqa: E402
from shipcast.hydro.frequency_domain import (compare, gate_frequencies, resonances,  # noqa: E402
                                             solve_rao, solve_with)
from shipcast.truth.database.cummins import CumminsModel  # noqa: E402

OMEGA = np.linspace(0.05, 2.0, 40)
HEADINGS_DEG = (90.0, 135.0, 180.0)
ROLL = 3


@pytest.fixture(scope="module")
def hull_files(tmp_path_factory):
    """The three hulls solved once per session (with A(0), A(∞) and the particulars) and written as Capytaine
    NetCDF (the finite frequencies only) and as an MSS .mat in the WAMIT-derived layout (ω = 0 and ∞ rows)."""
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    out = {}
    d = tmp_path_factory.mktemp("hulls")
    for name, build in bem_hulls.HULLS.items():
        ds = bem_hulls.solve(build(), omega=OMEGA, headings_rad=np.radians(HEADINGS_DEG), limits=True)
        nc = d / f"{name}.nc"
        cpt.export_dataset(nc, ds.sel(omega=OMEGA), format="netcdf")
        full = d / f"{name}_limits.nc"
        cpt.export_dataset(full, ds, format="netcdf")
        out[name] = {"nc": nc, "mat": write_mss_mat(load_database(full), d / f"{name}_wamit.mat", layout="wamit")}
    return out


@pytest.fixture(scope="module")
def dbs(hull_files):
    return {name: load_database(p["nc"]) for name, p in hull_files.items()}


@pytest.fixture(scope="module")
def models(dbs):
    return {name: CumminsModel.from_database(db) for name, db in dbs.items()}


@pytest.fixture(scope="module")
def mat_dbs(hull_files):
    """The WAMIT-layout .mat files read back with the MSS loader (as ``load_database`` dispatches them)."""
    out = {}
    for name, p in hull_files.items():
        db = load_mss_mat(p["mat"], layout="wamit")
        assert db.added_mass_inf is not None and db.added_mass_zero is not None  # the layout's ω = 0, ∞ rows
        out[name] = db
    return out


def _roll(db):
    return [r for r in resonances(db, Bv=np.zeros((6, 6))) if r.dof == ROLL][0]


@pytest.mark.slow
def test_each_hull_has_a_lightly_damped_roll_in_the_band(dbs):
    """ζ and ω_n of ``resonances`` (the roll-dominated mode of the coupled M, A, B, C) checked against
    the FD roll RAO itself: its peak and half-power width on a fine scan (ζ ≈ Δω_½/(2ω_p) for a
    single-DOF peak with slowly varying force; allowed 30 %: the force and the coupled sway vary
    over the peak)."""
    for name, db in dbs.items():
        r = _roll(db)
        assert 0.0 < r.zeta < 0.02, (name, r)
        assert 0.3 < r.omega_n < 1.5, (name, r)
        w = r.omega_n + r.half_width * np.linspace(-8, 8, 1601)
        x = np.abs(solve_rao(db, omega=w, heading=np.pi / 2, Bv=np.zeros((6, 6)))[:, ROLL])
        p = int(np.argmax(x))
        above = w[x >= x[p] / np.sqrt(2)]
        zeta_fd = (above[-1] - above[0]) / (2 * w[p])
        assert abs(w[p] - r.omega_n) < 0.5 * r.half_width, (name, w[p], r.omega_n)
        assert zeta_fd == pytest.approx(r.zeta, rel=0.3), (name, zeta_fd, r.zeta)
        assert zeta_fd < 0.02, (name, zeta_fd)
    assert len({round(_roll(db).omega_n, 3) for db in dbs.values()}) == 3  # three different hulls


def test_gate_frequencies_sample_every_lightly_damped_peak(dbs):
    for name, db in dbs.items():
        w = sweep_frequencies(db, lo=0.3, hi=1.5)
        assert w.size >= 12 and w[0] >= 0.3 - 1e-12 and w[-1] <= 1.5 + 1e-12, (name, w)
        peaks = resonances(db, Bv=np.zeros((6, 6)))
        assert peaks, name
        for r in peaks:
            if 0.3 <= r.omega_n <= 1.5:
                assert np.sum(np.abs(w - r.omega_n) <= 2 * r.half_width) >= 3, (name, r, w)
        # without the resonance points the database grid steps over the roll peak (what the gate did before)
        base = gate_frequencies(db, lo=0.3, hi=1.5)
        r = _roll(db)
        assert np.sum(np.abs(base - r.omega_n) <= 2 * r.half_width) < 3, (name, base)


@pytest.mark.slow
def test_radiation_fit_holds_damping_and_added_mass_at_the_roll_resonance(dbs, models):
    for name, db in dbs.items():
        r = _roll(db)
        rad = models[name].radiation
        Dp = rad.freq_response(np.array([r.omega_n]))[0, ROLL, ROLL]  # includes the passivity feed-through
        B_data = np.interp(r.omega_n, db.freqs, db.damping[0][:, ROLL, ROLL])
        # (a) fit_retardation's resonance tolerance, 0.5 % of the modal damping (here all potential), φ_roll = 1
        assert abs(Dp.real - B_data) <= 0.005 * r.damping + 1e-9, (name, Dp.real, B_data)
        # (b) A∞_44 chosen so that the modal added mass φᵀ(A∞ + Im K̂(iω_n)/ω_n)φ = φᵀA(ω_n)φ: exact up to round-off
        phi = np.array(r.mode)
        Dfull = rad.freq_response(np.array([r.omega_n]))[0]
        A_all = db.matrices(omega=[r.omega_n])["A"][0]
        assert phi @ (rad.A_inf + Dfull.imag / r.omega_n) @ phi == pytest.approx(phi @ A_all @ phi, rel=1e-9)
        assert any("A_inf[3,3]" in n for n in rad.notes), rad.notes


def _gate(dbs, models, headings_deg=HEADINGS_DEG):
    report = []
    for name, db in dbs.items():
        res = validate(db, headings_deg=headings_deg, dt=0.02, model=models[name] if models else None)
        r = _roll(db)
        n_near = [x["n_within_2_zeta_omega_n"] for x in res["resonances"] if x["dof"] == "roll"]
        assert n_near and n_near[0] >= 3, res["resonances"]
        n_roll_compared = 0
        for dof, v in res["dof"].items():
            for h, e in v["heading_deg"].items():
                if not e["excited"]:
                    continue
                amp, ph = e["td_vs_fd_amp_rel_err"], e["td_vs_fd_phase_err_deg"]
                report.append(f"{name} {dof} {h}: {amp:.4f} {ph:.2f} deg ({e['n_compared']}/{e['n_freqs']})")
                assert amp < 0.03 and ph < 3.0, (name, dof, h, e)  # the bound
                if dof == "roll":
                    n_roll_compared = max(n_roll_compared, e["n_compared"])
        # the roll comparison covers the peak: its three resonance points are above 10 % of the max
        assert n_roll_compared >= 3, (name, r)
        w = np.asarray(res["omega_rad_s"])
        assert np.sum((w >= 0.3 - 1e-12) & (w <= 1.5 + 1e-12)) >= 12, (name, w)  # the issue's ≥ 12 in 0.3-1.5 rad/s
    return report


@pytest.mark.slow
def test_td_matches_fd_within_3_percent_3_degrees_through_the_resonance(dbs, models):
    print("\n".join(["TD vs FD (amp rel, phase), dt = 0.02 s:"] + _gate(dbs, models)))


@pytest.mark.slow
def test_wamit_layout_mat_passes_the_same_gate(mat_dbs, dbs):
    """The same gate on the three hulls written as MSS .mat files in the WAMIT-derived layout (everything about
    CO, ω = 0 and ∞ rows, RAOs on their own .w grids) and read back with the MSS loader: the truth's radiation fit
    and the FD solution are built from the loaded file (no model passed in).  The same body, so the same roll
    resonance: ω_n equal to the NetCDF's within 1e-6 relative (the .mat moves the matrices to the CG and back, an
    exact congruence up to round-off).  Two of the three headings, to keep CI cheap: beam seas (heave, and the
    roll resonance the gate is about) and head seas (pitch); 135° repeats both and the NetCDF test covers it."""
    for name, db in mat_dbs.items():
        assert _roll(db).omega_n == pytest.approx(_roll(dbs[name]).omega_n, rel=1e-6), name
        assert _roll(db).zeta < 0.02, name
    print("\n".join(["WAMIT-layout .mat, TD vs FD (amp rel, phase), dt = 0.02 s:"]
                    + _gate(mat_dbs, None, headings_deg=(90.0, 180.0))))


def test_without_the_fit_conditions_the_linear_model_misses_more_at_the_peak(dbs, models):
    """The linear Cummins model (the exact steady state of what MuJoCo integrates) against FD at
    ω_n + (−1, 0, 1)ζω_n, Wigley hull, with and without the resonance conditions of the fit: the
    default fit's damping there is ~1.8 % off (docs/validation_vessel.md), the conditioned one ≤ 0.5 %,
    so the error at the peak must at least halve (measured 2.1 % -> 0.19 %)."""
    db = dbs["wigley"]
    r = _roll(db)
    w = r.omega_n + r.half_width * np.array([-1.0, 0.0, 1.0])
    h = np.pi / 2
    F = db.rao("force", omega=w, heading=h)
    X = solve_rao(db, omega=w, heading=h, Bv=np.zeros((6, 6)))
    errs = {}
    for label, m in (("with", models["wigley"]), ("without", CumminsModel.from_database(db, resonances=()))):
        lin = np.array([m.steady_state(float(x), f)[0] for x, f in zip(w, F)])
        errs[label] = compare(lin[:, ROLL], X[:, ROLL], threshold=0.0).amp_rel_err
    print(f"Wigley roll, linear Cummins vs FD at the peak: {errs}")
    assert errs["with"] < 0.5 * errs["without"], errs


def _with_motion_rao(db, *, extra_roll_damping: float):
    """``db`` with motion RAOs on its own grid solved with B44 + ``extra_roll_damping`` (N m s/rad)."""
    mats = db.matrices(omega=db.freqs)
    B = mats["B"].copy()
    B[:, ROLL, ROLL] += extra_roll_damping
    X = np.stack([solve_with(omega=db.freqs, M=db.mrb, A=mats["A"], B=B, C=mats["C"],
                             F=db.rao("force", omega=db.freqs, heading=float(h))) for h in db.headings])
    return dataclasses.replace(db, motion_rao=X[None])


def test_fd_vs_db_disagreement_from_the_data_is_flagged_with_its_cause(dbs):
    db = dbs["wigley"]
    r = _roll(db)
    b_extra = 2.0 * r.damping  # the database's RAOs carry three times the file's roll damping at ω_n
    res = validate(_with_motion_rao(db, extra_roll_damping=b_extra), headings_deg=(90.0, 180.0), time_domain=False)
    e = res["dof"]["roll"]["heading_deg"]["90"]
    assert e["fd_vs_db_amp_rel_err"] > 0.5  # FD is 3× the database at the peak
    data = e["fd_vs_db_data"]
    assert data["kind"] == "damping"
    # the residual of the file's roll row on the database's own grid is exactly iω b_extra X44
    assert data["missing_damping"] == pytest.approx(b_extra, rel=1e-6)
    assert res["dof"]["heave"]["heading_deg"]["90"]["fd_vs_db_data"] is None  # heave balances: no flag
    assert res["dof"]["roll"]["heading_deg"]["180"]["excited"] is False
    text = "\n".join(format_table(res, name="wigley", speed=0.0))
    roll_row = [ln for ln in text.splitlines() if ln.strip().startswith("roll") and " 90 " in ln][0]
    assert "[data 1]" in roll_row
    assert "docs/validation_vessel.md" in text and "Lightly damped roll" in text
    assert "180 = head seas" in text.splitlines()[1]

    clean = validate(_with_motion_rao(db, extra_roll_damping=0.0), headings_deg=(90.0,), time_domain=False)
    e0 = clean["dof"]["roll"]["heading_deg"]["90"]
    assert e0["fd_vs_db_amp_rel_err"] < 1e-6 and e0["fd_vs_db_data"] is None  # the file's own RAOs: no flag
    assert "[data" not in "\n".join(format_table(clean, name="wigley", speed=0.0))


def test_bad_band_is_refused(dbs):
    with pytest.raises(ValueError, match=r"band must be 0 < lo < hi rad/s, got \(1\.5, 0\.3\)"):
        validate(dbs["box_barge"], band=(1.5, 0.3), time_domain=False)


def test_bad_resonance_arguments_are_refused(dbs):
    db = dbs["box_barge"]
    with pytest.raises(ValueError, match=r"zeta_max \(a damping ratio\) must be > 0, got -0\.1"):
        resonances(db, zeta_max=-0.1)
    with pytest.raises(ValueError, match=r"offsets must hold at least three distinct values within ±2"):
        gate_frequencies(db, lo=0.3, hi=1.5, peaks=resonances(db), offsets=(-3.0, 0.0, 3.0))
    from shipcast.hydro.radiation import fit_retardation

    t = np.linspace(0.0, 10.0, 201)
    with pytest.raises(ValueError, match=r"resonance_tol \(a fraction of the damping\) must be > 0, got 0"):
        fit_retardation(t, np.exp(-t), resonance_checks=((1.0, 1.0, 1.0),), resonance_tol=0)
