"""The MSS FPSO's exciting forces (``tests/data/wamit/fpso/fpso.3.gz``, a subset of ``fpso.3``) and the
vessel file that gives the set what it lacks (``fpso.toml``, ``[vessel.wamit]``).

Independent references: the lines of ``fpso.3`` themselves (|X| and arg X are printed beside Re X and Im X,
so a line mis-copied in one of them is caught), the periods of ``fpso.1`` (the two files come from one
WAMIT run), and the long-wave limit of the heave force, which is the hydrostatic stiffness of ``fpso.hst``.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.hydro import VesselDataError, load_database, load_wamit
from shipcast.hydro.formats.wamit import load_vessel_file, wamit_options
from shipcast.testbench.scenario.schema import ScenarioError, scenario_from_dict

from bem_helpers import vessel_run_scenario

FPSO = Path(__file__).parent / "data" / "wamit" / "fpso"
RHO, G = 1025.0, 9.81
#: fpso.out: "Gravity: 9.81000  Length scale: 1.00000", "Volumes (VOLX,VOLY,VOLZ): 97960.9 …"; fpso.pot's title
KW = dict(ulen=1.0, g=G, rho=RHO, mass_kg=RHO * 97960.9, lpp=200.0, beam=44.0, draught=12.0)
HEADINGS_W = (90.0, 130.0, 140.0, 180.0)  # WAMIT's β_W of the lines kept


def _lines():
    raw = gzip.decompress((FPSO / "fpso.3.gz").read_bytes())
    assert raw.count(b"\r\n") == raw.count(b"\n")  # CRLF kept, as in fpso.1
    return raw.decode().splitlines()


@pytest.fixture(scope="module")
def fpso():
    return load_wamit(FPSO / "fpso.1", **KW)


def test_the_subset_is_whole_for_its_headings_and_its_lines_are_self_consistent():
    lines = _lines()
    assert len(lines) == 58 * len(HEADINGS_W) * 6 and all(len(ln) == 90 for ln in lines)
    rows = np.array([[float(t) for t in ln.split()] for ln in lines])
    per1 = {float(ln.split()[0]) for ln in (FPSO / "fpso.1").read_text().splitlines() if float(ln.split()[0]) > 0}
    assert set(rows[:, 0]) == per1  # every period of the .1 (58), no other
    assert tuple(sorted(set(rows[:, 1]))) == HEADINGS_W
    for per, beta, mode, mod, pha, re, im in rows:
        assert math.hypot(re, im) == pytest.approx(mod, rel=2e-6, abs=1e-12), (per, beta, mode)
        if mod > 1e-3:  # the phase of a value near 0 is noise; 7 digits of Re, Im give arg to ~1e-4 deg
            assert abs((math.degrees(math.atan2(im, re)) - pha + 180) % 360 - 180) < 1e-3, (per, beta, mode)


def test_the_reader_scales_and_turns_the_forces(fpso):
    """X = X̄ ρ g L^m (L = 1 m), WAMIT's heave up -> b's heave down, β = 360 - β_W; fpso.3, PER 10.44 s,
    β_W 180, I 3: Re -4.200754E+02, Im 7.111783E+01; I 5 (pitch, flipped too): 4.411668E+04, -3.694961E+04."""
    assert fpso.force_rao.shape == (1, 4, 58, 6)
    np.testing.assert_allclose(np.degrees(fpso.headings), [180, 220, 230, 270])
    k = int(np.argmin(np.abs(fpso.freqs - 2 * np.pi / 10.44)))
    h = int(np.argmin(np.abs(np.degrees(fpso.headings) - 180)))
    np.testing.assert_allclose(fpso.force_rao[0, h, k, 2], -RHO * G * (-4.200754e2 + 7.111783e1j), rtol=1e-12)
    np.testing.assert_allclose(fpso.force_rao[0, h, k, 4], -RHO * G * (4.411668e4 - 3.694961e4j), rtol=1e-12)


def test_long_waves_heave_the_hull_by_its_waterplane(fpso):
    """As kL -> 0 the heave force per unit amplitude tends to C33 = ρ g A_wp (the wave only lifts the
    waterplane).  At the longest period, 163.88 s, k = ω²/g = 1.5e-4 1/m, so kL = 0.03 and kT = 0.002:
    the Froude-Krylov decay and diffraction change |X3| by well under 1 %."""
    C33 = fpso.restoring[0, 2, 2]
    k = int(np.argmin(fpso.freqs))
    np.testing.assert_allclose(np.abs(fpso.force_rao[0, :, k, 2]) / C33, 1.0, atol=0.01)


def test_the_vessel_file_gives_the_set_what_it_lacks(fpso):
    target, opts, _ = load_vessel_file(FPSO / "fpso.toml")
    assert target == FPSO / "fpso.1"
    assert opts == pytest.approx(KW, rel=1e-8)  # the .toml's mass is 1025 × 97960.9 to 9 digits
    db = load_database(FPSO / "fpso.toml")
    np.testing.assert_allclose(db.mrb, fpso.mrb, rtol=1e-8)
    np.testing.assert_array_equal(db.force_rao, fpso.force_rao)


@pytest.mark.parametrize("table, match", [
    ({"ulen": "1kg"}, r"vessel\.wamit\.ulen: '1kg' is not a length"),
    ({"mass": "-3kg"}, r"vessel\.wamit\.mass: must be > 0, got '-3kg'"),
    ({"draft": "12m"}, r"vessel\.wamit\.draft: unknown key; allowed keys here: ulen, g, rho, mass, lpp, beam, draught"),
    ({"g": "9.81m/s"}, r"vessel\.wamit\.g: '9\.81m/s' is not an acceleration"),
])
def test_a_bad_wamit_option_is_one_named_line(table, match):
    with pytest.raises(VesselDataError, match=match):
        wamit_options(table)


def test_a_vessel_file_without_a_database_says_what_it_needs(tmp_path):
    (tmp_path / "v.toml").write_text('[vessel]\nname = "dd963"\n')
    with pytest.raises(VesselDataError, match=r"v\.toml: a vessel file needs a \[vessel\] table with file = "):
        load_database(tmp_path / "v.toml")
    (tmp_path / "w.toml").write_text('[vessel]\nfile = "ship.mat"\nwamit = { ulen = "1m" }\n')
    with pytest.raises(VesselDataError, match=r"w\.toml: vessel\.wamit: only for a WAMIT set"):
        load_database(tmp_path / "w.toml")


def test_cli_info_reads_the_vessel_file_and_refuses_a_bad_one_in_one_line(tmp_path, capsys):
    assert main(["vessel", "info", str(FPSO / "fpso.toml")]) == 0
    out = capsys.readouterr().out
    assert "fpso.3.gz" in out and "headings: 4 from 180 to 270 deg" in out
    bad = tmp_path / "bad.toml"
    bad.write_text(f'[vessel]\nfile = "{(FPSO / "fpso.1").as_posix()}"\n[vessel.wamit]\nlpp = "200kg"\n')
    assert main(["vessel", "info", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.toml: vessel.wamit.lpp" in err and "200kg" in err


def _scenario(**vessel):
    return {"name": "t", "vessel": {"group": "heave-pitch", **vessel},
            "truth": {"fidelity": "realistic-sea", "speed": "0kn", "duration": "10min",
                      "sea": {"spectrum": "jonswap", "hs": "3.5m", "wm": "0.57rad/s", "heading": "180deg"}},
            "sensors": {"channels": ["heave", "pitch"], "period": "0.1s",
                        "noise": {"heave": "1e-3m^2", "pitch": "3e-7rad^2"}}}


def test_a_scenario_carries_the_wamit_keys_into_its_vessel_and_its_dict():
    scn = scenario_from_dict(_scenario(file=str(FPSO / "fpso.1"),
                                       wamit={"ulen": "1m", "g": "9.81m/s^2", "lpp": "200m", "beam": "44m",
                                              "draught": "12m", "mass": "1.00409922e8kg"}))
    assert dict(scn.vessel.wamit) == pytest.approx({k: v for k, v in KW.items() if k != "rho"}, rel=1e-8)
    assert scn.to_dict()["vessel"]["wamit"]["lpp"] == 200.0
    plain = scenario_from_dict(_scenario(file=str(FPSO / "fpso.1")))
    assert "wamit" not in plain.to_dict()["vessel"]  # no key: the dict (and hash) as before the key existed
    with pytest.raises(ScenarioError, match=r"\[vessel\] wamit: only with file = a WAMIT set"):
        scenario_from_dict(_scenario(file="ship.mat", wamit={"ulen": "1m"}))
    with pytest.raises(ScenarioError, match=r"<dict>: vessel\.wamit\.beam: must be > 0, got .-44m."):
        scenario_from_dict(_scenario(file=str(FPSO / "fpso.1"), wamit={"beam": "-44m"}))


@pytest.mark.slow
def test_cli_runs_a_scenario_on_the_vessel_file(tmp_path, monkeypatch, capsys):
    """``shipcast run`` with ``[vessel] file = "fpso.toml"``, 300 s of a JONSWAP sea at zero speed
    (Hs 3.5 m, Tp 11 s, bow-quartering): it runs and scores.  The error/σ bound is the bench's
    (1800 s, bench/vessel_wamit_end_to_end.py --run); 300 s is too short a record to hold it, so only a
    loose sanity bound is asserted here: a filter whose σ were off by 2x either way fails it."""
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "cache"))
    scn = vessel_run_scenario(tmp_path / "fpso_hp.toml", FPSO / "fpso.toml", heading_deg=-45.0, seed=7,
                                   noise='heave = "1e-2m^2", pitch = "3e-6rad^2"')
    assert main(["run", str(scn), "--out", str(tmp_path / "out"), "--no-figures"]) in (0, None)
    est = json.loads((tmp_path / "out" / "summary.json").read_text())["scores"]["estimation"]
    assert set(est) == {"heave", "pitch"}
    for dof, e in est.items():
        assert 0.5 < e["ratio"] < 2.0, (dof, e["ratio"])


@pytest.mark.slow
def test_fpso_time_domain_matches_frequency_domain_within_the_gate(fpso):
    """``vessel validate``'s bound (3 %, 3 deg) in heave, roll and pitch at head, bow-quartering and beam
    seas (β 180, 225, 270: WAMIT's 180, 135, 90), on the repaired set with its potential damping only (the
    sharpest roll resonance, ζ 0.0047); roll is not excited in head seas.  Beam-sea pitch, 1/7 of head-sea
    pitch and made mostly by heave through the A_35/A_53 coupling, missed it (5.6 %) while the refit of
    that coupling was pulled off by the set's non-reciprocal data at 1.06-1.5 rad/s; the robust refit
    (``refit_residues``) holds it.  The linear Cummins model's exact steady state is checked too, so that a
    miss says whether the model or the MuJoCo stepping made it."""
    from shipcast.cli.vessel import sweep_frequencies, validate
    from shipcast.hydro.frequency_domain import compare, solve_rao
    from shipcast.hydro.irregular import repaired_or_refused
    from shipcast.truth.cummins import CumminsModel

    db, _ = repaired_or_refused(fpso)
    model = CumminsModel.from_database(db, speed=0.0, a_inf_band=(0.3, 1.5))
    w = sweep_frequencies(db, lo=0.3, hi=1.5, Bv=model.Bv, speed=0.0)
    h = math.radians(270.0)
    F = db.rao("force", omega=w, heading=h)
    lin = np.array([model.steady_state(wi, Fi)[0][4] for wi, Fi in zip(w, F)])
    assert compare(lin, solve_rao(db, omega=w, heading=h, Bv=model.Bv)[:, 4]).amp_rel_err <= 0.03
    res = validate(db, headings_deg=(180.0, 225.0, 270.0), dofs=("heave", "roll", "pitch"), model=model)
    for d in ("heave", "roll", "pitch"):
        for h, e in res["dof"][d]["heading_deg"].items():
            if not e["excited"]:
                continue
            assert e["td_vs_fd_amp_rel_err"] <= 0.03 and e["td_vs_fd_phase_err_deg"] <= 3.0, (d, h, e)
    assert not res["dof"]["roll"]["heading_deg"]["180"]["excited"]
    assert res["dof"]["pitch"]["heading_deg"]["270"]["excited"]


# ------------------------------------------------------------------ external roll damping ([vessel] roll_damping_ratio)
def test_the_vessel_file_adds_its_roll_damping_ratio_to_the_roll_resonance(fpso):
    """fpso.toml's ``roll_damping_ratio = 0.05`` raises the roll resonance's damping ratio (the coupled
    sway-roll-yaw mode, ``frequency_domain.resonances``) from the set's potential 0.0047 by 0.05, and leaves
    ω_n (which does not depend on damping) alone.  B_44 is of the size MSS's tanker of the same size carries
    (1.56e9 N m s, ζ ~ 0.05): within 20 %, the two hulls differing in inertia and GM."""
    from shipcast.hydro.external.roll_damping import roll_resonance

    _, _, ratio = load_vessel_file(FPSO / "fpso.toml")
    assert ratio == 0.05
    damped = load_database(FPSO / "fpso.toml")
    r0, r1 = roll_resonance(fpso), roll_resonance(damped)
    assert r0.zeta < 0.01  # potential damping only
    # the .toml's mass is 1025 × 97960.9 to 9 digits, the fixture's exact: ω_n and ζ agree to ~1e-9
    assert r1.omega_n == pytest.approx(r0.omega_n, rel=1e-7)
    assert r1.zeta - r0.zeta == pytest.approx(0.05, rel=1e-6)  # the added term is linear in B_44
    b44 = damped.viscous_damping[0, :, 3, 3]
    assert np.ptp(b44) == 0.0 and b44[0] == pytest.approx(1.56e9, rel=0.2)
    assert "roll_damping_ratio" in damped.notes[-1]


@pytest.mark.slow
def test_the_roll_free_decay_of_the_truth_shows_the_added_damping(fpso):
    """Independent of the modal formula: the MuJoCo Cummins truth released at 2 deg roll, its damping ratio
    from the log decrement δ (ζ = δ/√(4π² + δ²)), with and without ``roll_damping_ratio = 0.05``.  The
    difference is the key to 3 % (1.5e-3): the decay's ζ is the free mode's (B(ω) and the radiation memory
    over the decay's band, the coupled sway and yaw), not the modal value at ω_n exactly; on the potential
    damping alone the two differ by 2.5e-4, and the log decrement over ~20 extrema scatters by ~1e-4."""
    from shipcast.hydro.irregular import repaired_or_refused
    from shipcast.hydro.external.roll_damping import with_roll_damping
    from shipcast.truth.database.cummins import CumminsModel, CumminsTruth, free_decay

    zeta = []
    for db in (fpso, with_roll_damping(fpso, 0.05)):
        db, _ = repaired_or_refused(db)
        truth = CumminsTruth(CumminsModel.from_database(db, speed=0.0), dt=0.02)
        d = free_decay(truth, dof=3, x0=math.radians(2.0), duration_s=150.0)
        assert d.period_s == pytest.approx(2 * math.pi / 0.4646, rel=0.03)
        zeta.append(d.log_decrement / math.hypot(2 * math.pi, d.log_decrement))
    assert zeta[0] < 0.01
    assert zeta[1] - zeta[0] == pytest.approx(0.05, rel=0.03)


@pytest.mark.parametrize("value, match", [
    ('"0.05"', r"v\.toml: vessel\.roll_damping_ratio: expected a number .*got '0\.05'"),
    ("-0.01", r"v\.toml: vessel\.roll_damping_ratio: must be >= 0 and < 1 \(critical\), got -0\.01"),
    ("1.5", r"v\.toml: vessel\.roll_damping_ratio: must be >= 0 and < 1 \(critical\), got 1\.5"),
    ("true", r"v\.toml: vessel\.roll_damping_ratio: expected a number .*got True"),
    ("nan", r"v\.toml: vessel\.roll_damping_ratio: expected a number .*got nan"),
])
def test_a_bad_roll_damping_ratio_is_one_named_line(tmp_path, capsys, value, match):
    (tmp_path / "v.toml").write_text(f'[vessel]\nfile = "{(FPSO / "fpso.1").as_posix()}"\n'
                                     f"roll_damping_ratio = {value}\n")
    with pytest.raises(VesselDataError, match=match):
        load_database(tmp_path / "v.toml")
    assert main(["vessel", "info", str(tmp_path / "v.toml")]) == 2  # before any work, in one line
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "vessel.roll_damping_ratio" in err


def test_a_scenario_carries_the_roll_damping_ratio_and_refuses_a_bad_one():
    scn = scenario_from_dict(_scenario(file=str(FPSO / "fpso.1"), roll_damping_ratio=0.05))
    assert scn.vessel.roll_damping_ratio == 0.05 and scn.to_dict()["vessel"]["roll_damping_ratio"] == 0.05
    plain = scenario_from_dict(_scenario(file=str(FPSO / "fpso.1")))
    assert "roll_damping_ratio" not in plain.to_dict()["vessel"]  # unset: the dict (and hash) as before
    with pytest.raises(ScenarioError, match=r"vessel\.roll_damping_ratio: must be >= 0 and < 1 .*got 2"):
        scenario_from_dict(_scenario(file=str(FPSO / "fpso.1"), roll_damping_ratio=2))
    with pytest.raises(ScenarioError, match=r"roll_damping_ratio: only with file = a database file"):
        scenario_from_dict(_scenario(name="s175", roll_damping_ratio=0.05))


def test_a_roll_damping_ratio_given_twice_is_refused():
    from shipcast.vessel import vessel_from_file
    from shipcast.vessel.base import VesselError

    v = vessel_from_file(FPSO / "fpso.toml", roll_damping_ratio=0.03)
    with pytest.raises(VesselError, match=r"roll_damping_ratio.*fpso\.toml gives roll_damping_ratio already"):
        v.database  # noqa: B018


def test_vessel_info_warns_on_potential_roll_damping_only(tmp_path, capsys):
    bare = tmp_path / "bare.toml"
    bare.write_text((FPSO / "fpso.toml").read_text().replace('file = "fpso.1"', f'file = "{(FPSO / "fpso.1").as_posix()}"')
                    .replace("roll_damping_ratio = 0.05\n", ""))
    assert main(["vessel", "info", str(bare)]) == 0
    out = capsys.readouterr().out
    assert "roll damping ratio 0.0047 of critical" in out and "warning: roll damping ratio 0.0047 < 0.01" in out
    assert main(["vessel", "info", str(FPSO / "fpso.toml")]) == 0
    out = capsys.readouterr().out
    assert "roll damping ratio 0.0547 of critical" in out and "warning: roll" not in out


@pytest.fixture(scope="module")
def beam_hp(fpso):
    """The FPSO's heave-pitch filter model in its beam sea (JONSWAP Hs 4 m, Tp 12 s, φ −90°), constant A, B (the
    fit-error sections do not depend on the hydro choice; constant keeps the build short)."""
    from shipcast.models.database.database_model import build_database_model
    return build_database_model(fpso, group="heave-pitch", heading=math.radians(-90.0), hs=4.0, wm=2 * math.pi / 12,
                                spectrum="jonswap", hydro="constant")


def test_each_fit_error_section_carries_its_fit_error_times_the_modelled_force(beam_hp, fpso):
    """The section on DOF j (module docstring of the database model) has Var ṙ = e_j² Var F_j: Var F_j here the
    integral of the fit's |H(iω)|² times the sea filter's one-sided spectrum (the builder solves a Lyapunov
    equation), e_j the fit's in-band error (the report's weighted error for a band fit).  The sea filter is the
    model's own, fitted to the JONSWAP design sea (built here again from its definition).  0.2 %: the trapezoid on
    2·10⁵ log-spaced points over 10⁻³-10² ω0 (the sea spectrum falls as ω⁶ below and ω⁻⁶ above its peak)."""
    from shipcast.models.database import database_model as dm
    from shipcast.models.database.database_model import force_fits
    from shipcast.sea.rational_spectrum import design_sea_filter
    m, rep = beam_hp
    q = m.meta["fit_error_q"]
    assert set(q) == {"heave", "pitch"} and "surge" in rep.model_dofs  # surge has no restoring: no section
    sl = m.blocks["fit_error"]
    X = m.stationary_covariance()
    filt = design_sea_filter(spectrum="jonswap", hs=4.0, wm=2 * math.pi / 12, gamma=3.3, speed=0.0,
                             heading=math.radians(-90.0), g=G)
    assert m.meta["sea_variant"] == "fitted-jonswap" and m.meta["omega0"] == filt.omega0
    we = filt.omega0 * np.geomspace(1e-3, 1e2, 200_000)
    for f in force_fits(m):
        if f.dof not in q:
            continue
        var_f = float(np.trapezoid(np.abs(f(we)) ** 2 * filt.spectrum(we), we))
        # the fit's in-band error: a band fit's weighted error; a force-spectrum fit's error measured on the band
        e = (rep.force(f.dof).weighted_error if rep.force(f.dof).status == "fitted"
             else dm.band_error(f, *_band_grid(fpso, m, f.dof)))
        r = m.state_names.index(f"fit_error.{f.dof}.rate")
        assert sl.start <= r < sl.stop
        assert X[r, r] == pytest.approx(e * e * var_f, rel=2e-3), f.dof


def test_the_compensated_pitch_fit_gives_the_databases_pitch_where_its_own_fit_leaks(fpso):
    """Pitch refitted by its motion (``pitch_refit``, models/database/motion_fit.py), the beam_hp model otherwise:
    with constant A, B the model's ship is the constant-coefficient solve's exactly, so the model's pitch against
    that solve with the database's forces measures the force fits' leak alone.  In the model's own sea over the database's frequencies the refit misses
    it by 2.0 % (the build's own figure); pitch's own force fit, with the same heave fit, by 5.6 %; bounds 3 %
    and 4.5 %, between the two."""
    from shipcast.hydro.database import DOFS
    from shipcast.models.database.database_model import REPORT_SIGN, model_rao, upwave_offset
    from shipcast.models.database.motion_fit import ship_admittance
    from shipcast.sea.shaping import shaping_filter
    from shipcast.models.database.database_model import build_database_model
    # the report's sea (sea_model "report"), in which the option was measured (docs/validation_vessel.md)
    m, rep = build_database_model(fpso, group="heave-pitch", heading=math.radians(-90.0), hs=4.0, wm=2 * math.pi / 12,
                                  spectrum="jonswap", hydro="constant", pitch_refit=True, sea_model="report")
    assert rep.force("pitch").status == "compensated"
    idx = [DOFS.index(d) for d in rep.model_dofs]
    sgn = REPORT_SIGN[idx]
    ss, sub = np.outer(sgn, sgn), np.ix_(idx, idx)
    mats = fpso.matrices(omega=[m.meta["omega_star"]])
    Bv = fpso.matrices(omega=[fpso.freqs[0]])["Bv"][0]
    w = np.linspace(fpso.freqs[0], fpso.freqs[-1], 2000)
    Y = ship_admittance(w, Mt=(fpso.mrb + mats["A"][0])[sub] * ss, Bt=(mats["B"][0] + Bv)[sub] * ss,
                        Ct=mats["C"][sub] * ss)
    beta = m.meta["heading_db"]
    F = sgn * fpso.rao("force", omega=w, heading=beta)[:, idx] * np.exp(-1j * w**2 / G * upwave_offset(fpso, beta))[:, None]
    jp = list(rep.model_dofs).index("pitch")
    X = np.einsum("wj,wj->w", Y[:, jp, :], F)  # the constant-coefficient pitch per unit η at the up-wave point
    Sr = shaping_filter(hs=4.0, wm=2 * math.pi / 12, speed=0.0, heading=math.radians(-90.0), g=G).spectrum(w)
    Xm = model_rao(m, w, ["pitch"])[:, 0] * np.exp(-1j * w**2 / G * upwave_offset(fpso, beta))
    err = math.sqrt(np.sum(Sr * np.abs(Xm - X) ** 2) / np.sum(Sr * np.abs(X) ** 2))
    fits = {f.dof: f for f in m._section_fits}  # pitch's own force fit, heave's as built
    Fh = np.stack([fits[d](w) if d in fits else np.zeros(w.size) for d in rep.model_dofs], axis=1)
    Xo = np.einsum("wj,wj->w", Y[:, jp, :], Fh)
    err_own = math.sqrt(np.sum(Sr * np.abs(Xo - X) ** 2) / np.sum(Sr * np.abs(X) ** 2))
    assert err <= 0.03 < 0.045 <= err_own, (err, err_own)


def test_the_pitch_sigma_grows_with_the_fit_error(beam_hp):
    """Heave and pitch measured (the bench's (0.1 m)², (0.1°)² per 0.1-s sample): the steady filter's pitch σ grows
    with the fit error carried (× 0, 1, 2 of e, the sections' intensities × 0, 1, 4), heave's hardly (pitch is
    inferred through heave, heave is measured to 4 cm): from × 0 to × 2, pitch × 1.49 and heave × 1.0009.  With none
    carried the sections are inert."""
    from shipcast.estimation.kalman import design_discrete
    from shipcast.linear.statespace import StateSpace
    m, _ = beam_hp
    nd = m.G.shape[1] - len(m.meta["fit_error_q"])
    sig = []
    for s in (0.0, 1.0, 2.0):
        W = m.W.copy()
        W[nd:, nd:] *= s * s
        ms = StateSpace(A=m.A, G=m.G, W=W, C=m.C, state_names=m.state_names, output_names=m.output_names,
                        output_units=m.output_units, group=m.group, blocks=m.blocks, meta=m.meta)
        d = design_discrete(ms, measured=["heave", "pitch"], V={"heave": 1e-2 * 0.1, "pitch": math.radians(0.1) ** 2 * 0.1},
                            dt=0.1)
        sig.append({o: math.sqrt(ms.C[ms.output_index(o)] @ d.P_post @ ms.C[ms.output_index(o)]) for o in ("heave", "pitch")})
    assert sig[0]["pitch"] < sig[1]["pitch"] < sig[2]["pitch"]
    assert sig[2]["pitch"] / sig[0]["pitch"] > 1.3 and sig[2]["heave"] / sig[0]["heave"] < 1.01


# ---------------------------------------------------------------------------------------------- beam sea, Tp 10 s
@pytest.fixture(scope="module")
def fpso_run():
    """The database a run builds its models from: the vessel file's, roll damping added, irregular frequencies
    repaired (data cut above 2.94 rad/s)."""
    from shipcast.vessel import vessel_from_file
    return vessel_from_file(FPSO / "fpso.toml").database


def _beam_tp10(fpso, group, **kw):
    """The case as it was measured: the report's sea as the model's (sea_model "report"), whose broad flanks reach
    the heave force's long-wave gain (with the fitted sea, the default, an order-8 band fit within 3 % is made)."""
    from shipcast.models.database.database_model import build_database_model
    return build_database_model(fpso, group=group, heading=math.radians(-90.0), hs=3.5, wm=2 * math.pi / 10.0,
                                spectrum="jonswap", hydro="constant", sea_model="report", **kw)


def _steady_sigma(m, out):
    """The steady filter's posterior σ of ``out``, heave and pitch measured as the bench measures them ((0.1 m)²,
    (0.1°)² per 0.1-s sample)."""
    from shipcast.estimation.kalman import design_discrete
    d = design_discrete(m, measured=["heave", "pitch"], V={"heave": 1e-2 * 0.1, "pitch": 3e-6 * 0.1}, dt=0.1)
    c = m.C[m.output_index(out)]
    return math.sqrt(c @ d.P_post @ c)


@pytest.mark.slow
def test_the_beam_sea_heave_force_below_its_order_competes_with_the_force_spectrum_fit(fpso_run, monkeypatch):
    """FPSO heave-pitch, φ −90°, JONSWAP Hs 3.5 m, Tp 10 s: the heave band fit fails at orders 6-12 (out-of-band
    gain) and is made at order 4 only, fitted to the band alone; it is 1.5× and 47° off the database at 0.3 rad/s,
    where the model's own sea still has a third of its peak.  In long waves the heave and pitch forces balance
    hydrostatically (a beam sea barely pitches the hull: the FD solve's pitch per heave is 1.7e-5 rad/m at 0.3-0.4
    rad/s), so that misfit is a long-wave pitch in the model, which the filter cannot observe (the pitch sensor's σ
    is 0.1°, the pitch RMS 0.08°), and its pitch σ was wide (the run's error/σ 0.64).  The force-spectrum fit at order
    6 misses the band by less and now wins; the old choice is the build with the fallbacks refused."""
    from shipcast.models.database import database_model as dm
    new, rep = _beam_tp10(fpso_run, "heave-pitch")
    heave = rep.force("heave")
    assert heave.status == "force-spectrum" and heave.order == 6
    with monkeypatch.context() as mp:
        def refuse(db, **kw):
            raise dm.FitError("refused here", dof=kw["dof"], heading_rad=kw["phi"], band=kw["band"])
        mp.setattr(dm, "_fit_dof_force_spectrum", refuse)
        mp.setattr(dm, "_fit_dof_refit_in_band", refuse)
        old, rep_old = _beam_tp10(fpso_run, "heave-pitch")
    assert rep_old.force("heave").order == 4 and rep_old.force("heave").status == "fitted"
    # the in-band error each carries as uncertainty (the fit-error section of heave)
    e_new, e_old = (dm.band_error(next(f for f in dm.force_fits(m) if f.dof == "heave"), *_band_grid(fpso_run, m))
                    for m in (new, old))
    assert e_new < 0.6 * e_old, (e_new, e_old)
    # the long-wave pitch per metre of heave, model against the FD solve of the database
    w = np.linspace(0.3, 0.4, 11)
    fd = dm.fd_rao(fpso_run, w, ("heave", "pitch"), heading=math.radians(-90.0))
    ratio = {k: float(np.mean(np.abs(X[:, 1] / X[:, 0]))) for k, X in
             (("new", dm.model_rao(new, w, ("heave", "pitch"))), ("old", dm.model_rao(old, w, ("heave", "pitch"))))}
    fd_ratio = float(np.mean(np.abs(fd[:, 1] / fd[:, 0])))
    assert fd_ratio < 3e-5 and ratio["new"] < 0.7 * ratio["old"], (ratio, fd_ratio)
    print(f"\n  heave in-band error {100 * e_old:.1f} -> {100 * e_new:.1f} %; pitch/heave at 0.3-0.4 rad/s "
          f"{ratio['old']:.3g} -> {ratio['new']:.3g} rad/m (FD {fd_ratio:.3g}); steady pitch sigma "
          f"{_steady_sigma(old, 'pitch'):.3g} -> {_steady_sigma(new, 'pitch'):.3g} rad")
    assert _steady_sigma(new, "pitch") < 0.9 * _steady_sigma(old, "pitch")


def _band_grid(fpso, m, dof: str = "heave"):
    """(ω_e, F per unit η at the up-wave point, S) of the force on ``dof`` (heave or pitch, both turned by the
    report's sign −1) on the model's own fit band (300 points) of its design sea (zero speed: ω_e = ω)."""
    from shipcast.models.database import database_model as dm
    S = dm.sea_spectrum("jonswap", hs=m.meta["hs"], wm=m.meta["wm"])
    w = dm._band(S, fpso, 0.01, 300)  # the build's defaults (band_level, n_fit)
    k = {"heave": 2, "pitch": 4}[dof]
    F = (-fpso.rao("force", omega=w, heading=m.meta["heading_db"])[:, k]
         * np.exp(-1j * w**2 / G * m.meta["eta_point_upwave_m"]))
    return w, F, S(w)


@pytest.mark.slow
def test_the_beam_sea_roll_force_at_tp_10_builds_by_default_and_a_vessel_file_max_fit_error_of_0_2_refuses_it(
        tmp_path, monkeypatch):
    """The roll force at Tp 10 s beam seas misses 20 % (the in-band refit: in-band 19.8 %, its own weighted error
    21.2 %; the moment grows as ω² below the band, in quadrature with η).  Within the default limit (30 %) it is
    fitted again once no fit meets the first limit (20 %), and the roll (a DOF with restoring) carries its in-band
    error as a fit-error section; a vessel file that gives [vessel] max_fit_error = 0.2 refuses it, the refusal
    naming that key.  Measured with the report's sea as the model's (sea_model "report", set here as
    bench/vessel_wamit_end_to_end.py's --sea-model does): with the fitted sea, the default, the roll is the
    order-12 force-spectrum fit within 4.4 % and neither limit takes part."""
    import functools

    from shipcast.models.database.database_model import FIRST_FIT_ERROR, MAX_FIT_ERROR
    from shipcast.vessel import database as vessel_database
    from shipcast.vessel import vessel_from_file
    from shipcast.vessel.base import VesselError
    monkeypatch.setattr(vessel_database, "database_filter_model",
                        functools.partial(vessel_database.database_filter_model, sea_model="report"))
    kw = dict(speed_m_s=0.0, heading_rad=math.radians(-90.0), hs_m=3.5, wm_rad_s=2 * math.pi / 10.0)
    v = vessel_from_file(FPSO / "fpso.toml")
    assert v.max_fit_error is None and (FIRST_FIT_ERROR, MAX_FIT_ERROR) == (0.2, 0.3)
    m = v.filter_model("sway-roll-yaw", **kw)
    # this design point's report (a vessel from the registry is shared: other tests' models are in its reports too)
    rep = v.fit_reports[("sway-roll-yaw", kw["speed_m_s"], kw["heading_rad"], kw["hs_m"], kw["wm_rad_s"])]
    roll = next(f for f in rep["forces"] if f["dof"] == "roll")
    assert rep["max_fit_error"] == 0.3 and 0.20 < roll["weighted_error"] <= 0.30 and "roll" in m.meta["fit_error_q"]
    assert any("no fit within 20 %" in n and "held to max_fit_error 30 %" in n for n in rep["notes"])
    # the sway and yaw fits met 20 %: held to it, as before
    assert all(f["weighted_error"] <= 0.20 for f in rep["forces"] if f["dof"] != "roll")
    vf = tmp_path / "fpso_fit.toml"
    vf.write_text((FPSO / "fpso.toml").read_text().replace('file = "fpso.1"', f'file = "{(FPSO / "fpso.1").as_posix()}"')
                  .replace("roll_damping_ratio = 0.05\n", "roll_damping_ratio = 0.05\nmax_fit_error = 0.2\n"))
    with pytest.raises(VesselError, match=r"roll force .*max_fit_error 20 %.*\[vessel\] max_fit_error \(a fraction, "
                                          r"here 0\.2"):
        vessel_from_file(vf).filter_model("sway-roll-yaw", **kw)


@pytest.mark.slow
def test_the_fpso_in_beam_seas_at_tp_10_runs_sway_roll_yaw_by_default_with_a_consistent_filter(tmp_path, monkeypatch):
    """``shipcast run`` on ``fpso.toml`` in sway-roll-yaw, beam seas, JONSWAP Hs 3.5 m Tp 10 s, 1800 s at zero
    speed, seed 175, the vessel benches' sensors: every estimation error/σ within the issue's [0.8, 1.25] (the
    sampling band of tests/test_wamit_tanker.py's runs).  With the report's sea as the model's it was refused
    before the limit was 30 %."""
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "cache"))
    scn = vessel_run_scenario(tmp_path / "fpso_beam.toml", FPSO / "fpso.toml", group="sway-roll-yaw",
                              heading_deg=-90.0, seed=175, duration_s=1800.0, skip_s=200.0, tp_s=10.0,
                              noise='sway = "1e-3m^2", roll = "3e-7rad^2", yaw = "3e-7rad^2"')
    assert main(["run", str(scn), "--out", str(tmp_path / "out"), "--no-figures"]) in (0, None)
    est = json.loads((tmp_path / "out" / "summary.json").read_text())["scores"]["estimation"]
    assert set(est) == {"sway", "roll", "yaw"}
    for dof, e in est.items():
        assert 0.8 <= e["ratio"] <= 1.25, (dof, e["ratio"])


@pytest.mark.parametrize("value, match", [
    ('"0.25"', r"v\.toml: vessel\.max_fit_error: expected a number .*got '0\.25'"),
    ("0", r"v\.toml: vessel\.max_fit_error: must be > 0 and <= 0\.5 \(a fraction, not %\), got 0"),
    ("25", r"v\.toml: vessel\.max_fit_error: must be > 0 and <= 0\.5 \(a fraction, not %\), got 25"),
    ("true", r"v\.toml: vessel\.max_fit_error: expected a number .*got True"),
])
def test_a_bad_max_fit_error_is_one_named_line(tmp_path, capsys, value, match):
    (tmp_path / "v.toml").write_text(f'[vessel]\nfile = "{(FPSO / "fpso.1").as_posix()}"\nmax_fit_error = {value}\n')
    with pytest.raises(VesselDataError, match=match):
        load_vessel_file(tmp_path / "v.toml")
    assert main(["vessel", "info", str(tmp_path / "v.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "vessel.max_fit_error" in err


def test_the_vessel_file_max_fit_error_reaches_the_vessel_and_only_when_given(tmp_path):
    """Read from the vessel file (unset: None, and the model is built with the builder's default, its cache key
    unchanged); given both there and to vessel_from_file: refused."""
    from shipcast.hydro.formats.wamit import vessel_file_max_fit_error
    from shipcast.vessel import vessel_from_file
    from shipcast.vessel.base import VesselError
    vf = tmp_path / "v.toml"
    vf.write_text(f'[vessel]\nfile = "{(FPSO / "fpso.1").as_posix()}"\nmax_fit_error = 0.3\n[vessel.wamit]\n'
                  + (FPSO / "fpso.toml").read_text().split("[vessel.wamit]\n", 1)[1])
    assert vessel_file_max_fit_error(vf) == 0.3 and vessel_file_max_fit_error(FPSO / "fpso.toml") is None
    assert vessel_from_file(vf).max_fit_error == 0.3
    assert vessel_from_file(FPSO / "fpso.toml").max_fit_error is None
    assert vessel_from_file(FPSO / "fpso.1", wamit=KW, max_fit_error=0.25).max_fit_error == 0.25
    with pytest.raises(VesselError, match=r"max_fit_error.*v\.toml gives max_fit_error already"):
        vessel_from_file(vf, max_fit_error=0.25)
