"""Irregular frequencies (shipcast.hydro.irregular): found, repaired, refused where they must be.

The data: the S-175 and the MSS supply vessel as shipped (clean: nothing may be found) and the supply vessel
with irregular frequencies injected the way a lid-less panel code shows them (a damping gone negative, a
one-frequency jump in added mass and damping) above its lowest possible irregular frequency √(gπ/B) =
1.27 rad/s.  The MSS WAMIT-derived FPSO, tanker and semi-submersible are not available here, so the WAMIT
layout is exercised on the supply vessel written in that layout (A(0), A(∞) rows, RAOs on their .w grid).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.hydro import load_database, write_mss_mat
from shipcast.hydro.irregular import (IrregularFrequencyError, find_irregular_frequencies, lowest_irregular_frequency,
                                      repair_irregular_frequencies, repaired_or_refused, with_injected_spikes)
from shipcast.hydro.radiation import (DampingDataError, added_mass_infinity, build_radiation_model, check_damping,
                                       retardation)
from shipcast.paths import model_file
from shipcast.truth.database.database_sea import sea_spectrum
from shipcast.vessel import VesselError
from shipcast.vessel.database import DatabaseVessel

SUPPLY = Path(__file__).parent / "data" / "supply.mat"


@pytest.fixture(scope="module")
def supply():
    return load_database(SUPPLY)


def _inject(db, spikes):
    """``db`` with irregular frequencies injected (``with_injected_spikes``)."""
    return with_injected_spikes(db, spikes)


INJECTED = [(2.094, "B", 1, -1.0), (1.571, "A", 2, 0.4), (1.571, "B", 3, 0.6)]


@pytest.mark.parametrize("path", [SUPPLY, model_file("s175", "s175.mat")])
def test_clean_databases_have_none(path):
    db = load_database(path)
    assert find_irregular_frequencies(db.freqs, db.added_mass, db.damping, omega_min=lowest_irregular_frequency(db)) == []
    out, rep = repair_irregular_frequencies(db)
    assert out is db and rep.method == "none" and not rep.repaired


def test_lowest_irregular_frequency_is_below_the_beam_bound(supply):
    # √(gπ/B) with B = 19.2 m is 1.267 rad/s; the test starts at 0.8 of it
    assert lowest_irregular_frequency(supply) == pytest.approx(0.8 * math.sqrt(9.81 * math.pi / 19.2), rel=1e-6)


@pytest.mark.parametrize("path", [SUPPLY, model_file("s175", "s175.mat")])
def test_injected_spikes_and_negative_damping_are_found_and_removed(path):
    supply = load_database(path)  # the S-175 has five speeds: the injection and the repair act on each
    bad = _inject(supply, INJECTED)
    assert check_damping(bad.freqs, bad.damping[0])[0]  # today's check refuses it
    with pytest.raises(DampingDataError, match=r"B_22 \(sway\) < 0 at ω = 2.09"):
        build_radiation_model(bad.freqs, bad.added_mass[0], bad.damping[0])
    found = find_irregular_frequencies(bad.freqs, bad.added_mass, bad.damping, omega_min=lowest_irregular_frequency(bad))
    assert {(f.entry, round(f.omega_rad_s, 3), f.kind) for f in found} == {
        ("B_22", 2.094, "negative damping"), ("A_33", 1.571, "spike"), ("B_44", 1.571, "spike")}
    fixed, rep = repair_irregular_frequencies(bad)
    assert rep.method == "remove" and rep.removed_rad_s == pytest.approx([1.5707963, 2.094395], rel=1e-6)
    assert fixed.freqs.size == supply.freqs.size - 2 and fixed.force_rao.shape[2] == fixed.freqs.size
    w = supply.freqs  # the kept neighbours of 1.571 and 2.094 rad/s
    k1, k2 = int(np.argmin(np.abs(w - 1.571))), int(np.argmin(np.abs(w - 2.094)))
    assert k2 == k1 + 2
    np.testing.assert_allclose(rep.intervals, [(w[k1 - 1], w[k1 + 1]), (w[k2 - 1], w[k2 + 1])], rtol=1e-12)
    # the repaired data are the clean data at every kept frequency, and pass the radiation check
    keep = np.isin(supply.freqs, fixed.freqs)
    np.testing.assert_array_equal(fixed.added_mass, supply.added_mass[:, keep])
    assert not check_damping(fixed.freqs, fixed.damping[0])[0]
    assert find_irregular_frequencies(fixed.freqs, fixed.added_mass, fixed.damping,
                                      omega_min=lowest_irregular_frequency(fixed)) == []
    assert "irregular frequencies repaired" in fixed.notes[-1] and "B_22" in rep.summary_line()
    assert any("B_44" in line and "spike" in line for line in rep.table())


def test_bad_last_frequency_cuts_the_data(supply):
    bad = _inject(supply, [(3.142, "B", 2, -0.3), (2.513, "B", 4, -0.8)])
    fixed, rep = repair_irregular_frequencies(bad)
    assert rep.method == "cut" and fixed.freqs[-1] == pytest.approx(2.094395, rel=1e-6)
    assert rep.intervals[-1][1] == math.inf
    # the radiation memory takes its β/ω³ tail from the kept data: K(t) and A∞ are built without complaint
    rad = build_radiation_model(fixed.freqs, fixed.added_mass[0], fixed.damping[0], a_inf_band=(0.3, 1.5))
    assert np.all(np.isfinite(rad.A_inf)) and rad.A_inf[2, 2] > 0


def test_repair_in_the_wave_band_is_refused_naming_the_energy(supply):
    wp = 2 * math.pi / 8.0  # JONSWAP Hs 3 m, Tp 8 s, γ 3.3
    S = sea_spectrum("jonswap", hs=3.0, wm=wp, gamma=3.3)
    far = DatabaseVessel(database=_inject(supply, [(3.142, "B", 1, -0.5)]), name="far")
    assert 0 < far.repair.energy_fraction(S) < 0.01
    assert far.check_repair_band(spectrum="jonswap", hs_m=3.0, wm_rad_s=wp, gamma=3.3) < 0.01
    near = DatabaseVessel(database=_inject(supply, [(1.047, "B", 1, -0.5)]), name="near")
    assert near.repair.energy_fraction(S) > 0.01  # the interval 0.967-1.142 rad/s, beside the peak
    with pytest.raises(VesselError, match=r"vessel.file: .* where the sea carries .* % of its energy \(>= 1 %\)"):
        near.check_repair_band(spectrum="jonswap", hs_m=3.0, wm_rad_s=wp, gamma=3.3)


def test_strict_refuses_in_one_line_naming_frequencies(supply):
    bad = _inject(supply, INJECTED)
    with pytest.raises(IrregularFrequencyError, match=r"x.mat: irregular frequencies .* at 1.57, 2.09 rad/s in A_33, "
                                                      r"B_22, B_44; strict refuses"):
        repaired_or_refused(bad, strict=True, where="x.mat")
    with pytest.raises(IrregularFrequencyError, match="strict refuses"):
        DatabaseVessel(database=bad, strict=True)
    assert repaired_or_refused(supply, strict=True)[0] is supply


@pytest.fixture(scope="module")
def wamit_file(supply, tmp_path_factory):
    """The injected supply vessel in the WAMIT-derived MSS layout (A(0) the lowest frequency's, A(∞) Ogilvie's)."""
    bad = _inject(supply, INJECTED)
    clean = build_radiation_model(supply.freqs, supply.added_mass[0], supply.damping[0])
    db = dataclasses.replace(bad, added_mass_zero=supply.added_mass[:, 0], added_mass_inf=clean.A_inf[None])
    return write_mss_mat(db, tmp_path_factory.mktemp("wamit") / "supply_wamit.mat", layout="wamit")


def test_cli_info_shows_the_repair_and_strict_exits_2(wamit_file, capsys):
    assert main(["vessel", "info", str(wamit_file)]) == 0
    out = capsys.readouterr().out
    assert "irregular frequencies: remove (2 frequencies replaced" in out and "negative damping" in out
    assert "roll   T_n" in out and "GM_T 2.144 m" in out
    assert main(["vessel", "info", str(wamit_file), "--strict"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "supply_wamit.mat: irregular frequencies" in err and "strict" in err


def test_wamit_layout_with_irregular_frequencies_validates_end_to_end(wamit_file):
    """TD (MuJoCo Cummins truth of the repaired file) against FD within the issue's 3 % / 3° (the bound of
    tests/test_cummins_truth.py) in heave, roll and pitch at beam and head seas."""
    from shipcast.cli.data.vessel import validate

    db, rep = repaired_or_refused(load_database(wamit_file))
    assert rep.repaired and db.added_mass_inf is not None
    res = validate(db, headings_deg=(90.0, 180.0))
    for d, v in res["dof"].items():
        for h, e in v["heading_deg"].items():
            if e["excited"]:
                assert e["td_vs_fd_amp_rel_err"] < 0.03 and e["td_vs_fd_phase_err_deg"] < 3.0, (d, h, e)


def test_scenario_strict_key_reaches_the_vessel(tmp_path):
    import tomllib

    from shipcast.testbench.scenario.schema import ScenarioError, scenario_from_dict, scenarios_dir, vessel_object

    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    d["vessel"] = {"file": str(SUPPLY), "group": "heave-pitch"}
    plain = scenario_from_dict(d)
    assert not plain.vessel.strict and "strict" not in plain.to_dict()["vessel"]  # the hash of old scenarios holds
    d["vessel"]["strict"] = True
    scn = scenario_from_dict(d)
    assert scn.vessel.strict and scn.to_dict()["vessel"]["strict"] is True
    assert vessel_object(scn).strict and not vessel_object(plain).strict
    d["vessel"]["strict"] = "yes"
    with pytest.raises(ScenarioError, match=r"\[vessel\] strict: expected true or false, got 'yes'"):
        scenario_from_dict(d)


def test_the_vessel_warns_in_one_line_at_load(supply, caplog):
    with caplog.at_level("WARNING", logger="shipcast.vessel.database"):
        v = DatabaseVessel(database=_inject(supply, INJECTED), name="fpso-like")
    recs = [r for r in caplog.records if r.name == "shipcast.vessel.database"]
    assert len(recs) == 1 and "\n" not in recs[0].getMessage()
    assert recs[0].getMessage().startswith("fpso-like: irregular frequencies repaired (removed and interpolated): "
                                           "2 frequencies 1.57, 2.09 rad/s")
    assert v.describe()["irregular_frequencies"]["method"] == "remove"


def test_info_plots_draw_raos_and_coefficients(tmp_path, capsys):
    assert main(["vessel", "info", str(SUPPLY), "--plots", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "added_mass_damping_123.png", "added_mass_damping_456.png", "rao_123.png", "rao_456.png"]
    capsys.readouterr()
    assert main(["vessel", "info", str(SUPPLY), "--json"]) == 0
    import json

    s = json.loads(capsys.readouterr().out)["seakeeping"]
    # GM_T of the file's own particulars (main.GM_T = 2.144 m) from C44 / (m g)
    assert s["GM_T_m"] == pytest.approx(2.144, rel=2e-3)
    # roll: the lightly damped resonance of the gate (ω_n 0.603 rad/s, ζ 0.0755 with the .mat's Bv)
    assert s["natural"]["roll"]["omega_n_rad_s"] == pytest.approx(0.6029, rel=1e-3)
    assert s["natural"]["roll"]["period_s"] == pytest.approx(2 * math.pi / 0.6029, rel=1e-3)
    assert 0.07 < s["natural"]["roll"]["zeta"] < 0.08 and s["natural"]["heave"]["zeta"] > 0.1


def test_repair_restores_the_kramers_kronig_consistency(supply):
    """Ogilvie's A∞(ω) = A(ω) + (1/ω)∫K sin ωt dt is one constant for data that satisfy Kramers–Kronig; its
    spread over 0.5-2.6 rad/s (relative to its mean) measures the inconsistency.  Measured: clean 0.018 / 0.062 /
    0.003 (sway, heave, roll: the BEM's own), injected 0.73 / 0.84 / 0.16, repaired 0.026 / 0.066 / 0.005.  The
    bounds: the injection must raise it 5-fold (it does 13-50-fold) and the repair bring it back within 1.5x
    the clean data's + 0.01 (linear interpolation over the removed frequencies, the K(t) it gives is smooth)."""
    t = np.arange(0.0, 60.0 + 1e-9, 0.05)

    def spread(d):
        w = d.freqs
        a = added_mass_infinity(w, d.added_mass[0], retardation(w, d.damping[0], t=t), t)
        sel = (w >= 0.5) & (w <= 2.6)
        return np.array([(a[sel, i, i].max() - a[sel, i, i].min()) / abs(a[sel, i, i].mean()) for i in (1, 2, 3)])

    bad = _inject(supply, INJECTED)
    fixed, _ = repair_irregular_frequencies(bad)
    clean, before, after = spread(supply), spread(bad), spread(fixed)
    assert np.all(before > 5 * clean), (clean, before)
    assert np.all(after < 1.5 * clean + 0.01), (clean, after)
