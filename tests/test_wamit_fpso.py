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
    scn = tmp_path / "fpso_hp.toml"
    scn.write_text(f'''name = "fpso_hp"
[vessel]
file = "{(FPSO / "fpso.toml").as_posix()}"
group = "heave-pitch"
[truth]
fidelity = "realistic-sea"
speed = "0m/s"
duration = "300s"
seed = 7
[truth.sea]
spectrum = "jonswap"
hs = "3.5m"
wm = "0.5712rad/s"
heading = "-45deg"
[sensors]
channels = ["heave", "pitch"]
period = "0.1s"
noise = {{ heave = "1e-2m^2", pitch = "3e-6rad^2" }}
[scoring]
skip = "60s"
''')
    assert main(["run", str(scn), "--out", str(tmp_path / "out"), "--no-figures"]) in (0, None)
    est = json.loads((tmp_path / "out" / "summary.json").read_text())["scores"]["estimation"]
    assert set(est) == {"heave", "pitch"}
    for dof, e in est.items():
        assert 0.5 < e["ratio"] < 2.0, (dof, e["ratio"])


@pytest.mark.slow
def test_fpso_time_domain_matches_frequency_domain_but_in_beam_sea_pitch(fpso):
    """``vessel validate``'s bound (3 %, 3 deg) in heave, roll and pitch at head, bow-quartering and beam
    seas (β 180, 225, 270: WAMIT's 180, 135, 90), on the repaired set; roll is not excited in head seas.

    Beam-sea pitch misses it (4.5 %): it is 1/7 of head-sea pitch and made mostly by heave through the
    heave-pitch radiation coupling, whose retardation fit (K_35, K_53) is off by a few per cent of the
    data.  The miss is the linear Cummins model's own (its exact steady state, no time stepping), not the
    MuJoCo stepping's: the two agree to 0.5 %, the stepping's own accuracy at this amplitude
    (``regular_wave_sweep``: a few 0.1 %)."""
    from shipcast.cli.vessel import sweep_frequencies, validate
    from shipcast.hydro.frequency_domain import compare, solve_rao
    from shipcast.hydro.irregular import repaired_or_refused
    from shipcast.truth.cummins import CumminsModel

    db, _ = repaired_or_refused(fpso)
    model = CumminsModel.from_database(db, speed=0.0, a_inf_band=(0.3, 1.5))
    res = validate(db, headings_deg=(180.0, 225.0, 270.0), dofs=("heave", "roll", "pitch"), model=model)
    for d in ("heave", "roll", "pitch"):
        for h, e in res["dof"][d]["heading_deg"].items():
            if not e["excited"] or (d, h) == ("pitch", "270"):
                continue
            assert e["td_vs_fd_amp_rel_err"] <= 0.03 and e["td_vs_fd_phase_err_deg"] <= 3.0, (d, h, e)
    assert not res["dof"]["roll"]["heading_deg"]["180"]["excited"]
    beam = res["dof"]["pitch"]["heading_deg"]["270"]
    w = sweep_frequencies(db, lo=0.3, hi=1.5, Bv=model.Bv, speed=0.0)
    h = math.radians(270.0)
    F = db.rao("force", omega=w, heading=h)
    lin = np.array([model.steady_state(wi, Fi)[0][4] for wi, Fi in zip(w, F)])
    own = compare(lin, solve_rao(db, omega=w, heading=h, Bv=model.Bv)[:, 4]).amp_rel_err
    assert abs(beam["td_vs_fd_amp_rel_err"] - own) < 0.005, (beam, own)
