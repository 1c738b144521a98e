"""Database vessels at zero speed with horizontal DOFs: the station keeping (shipcast.hydro.station_keeping) shared
by the Cummins truth and the filter model, the filter's slow states (shipcast.models.low_frequency), and the
end-to-end runs of the S-175 and a Capytaine box through ``run_scenario``.

Why (docs/validation_vessel.md, "Database vessels end to end"): without restoring in sway and yaw the zero-speed
Cummins truth drifts freely (S-175 sway mean 51 m after 1200 s) and the filter's roll estimate picked up a
0.07 rad offset (error/σ 118).
"""

from __future__ import annotations

import math
from pathlib import Path
import tomllib

import numpy as np
import pytest

from bem_helpers import box40_netcdf

from shipcast.hydro import load_database
from shipcast.hydro.external.station_keeping import (StationKeeping, StationKeepingError, station_keeping_matrices,
                                            with_station_keeping)
from shipcast.models.database.database_model import build_database_model
from shipcast.models.database.low_frequency import LowFrequencyError, with_low_frequency_states
from shipcast.paths import model_file
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import ScenarioError, scenario_from_dict, scenarios_dir
from shipcast.testbench.scenario.truth_adapter import truth_config
from shipcast.vessel import VesselError, get_vessel


def _s175_sry(duration: str = "400s", **truth) -> dict:
    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    d["vessel"]["group"] = "sway-roll-yaw"
    d["sensors"]["channels"] = ["sway", "roll", "yaw"]
    # sway (0.1 m)^2, roll and yaw (0.1 deg)^2 per 0.1-s sample
    d["sensors"]["noise"] = {"sway": "1e-3m^2", "roll": "3e-7rad^2", "yaw": "3e-7rad^2"}
    d["truth"]["duration"] = duration
    d["truth"].update(truth)
    d["scoring"]["skip"] = "100s"
    return d


@pytest.fixture(scope="module")
def s175():
    return load_database(model_file("s175/s175.mat"))


# ---------------------------------------------------------------------------------------------- the matrices
def test_station_keeping_matrices_are_the_spring_damper_of_the_period(s175):
    sk = StationKeeping(period_s=120.0, damping=0.5, dofs=("sway", "yaw"))
    C, B = station_keeping_matrices(s175, sk)
    wn = 2 * math.pi / 120.0
    for i in (1, 5):  # sway, yaw: C = m ω_n², B = 2 ζ m ω_n with m = M_RB + A(ω_low) (module doc)
        m = s175.mrb[i, i] + s175.added_mass[0, 0, i, i]
        assert C[i, i] == pytest.approx(m * wn ** 2, rel=1e-12)
        assert B[i, i] == pytest.approx(2 * 0.5 * m * wn, rel=1e-12)
    assert np.count_nonzero(C) == 2 and np.count_nonzero(B) == 2  # surge not held: only the named DOFs
    held = with_station_keeping(s175, sk)
    np.testing.assert_array_equal(held.restoring[0] - s175.restoring[0], C)
    assert with_station_keeping(s175, None) is s175


@pytest.fixture(scope="module")
def held_sry(s175):
    """The S-175's sway-roll-yaw model on the default station keeping (coarse fit grid, no cache)."""
    held = with_station_keeping(s175, StationKeeping())
    return build_database_model(held, group="sway-roll-yaw", heading=math.radians(45.0), hs=5.0, wm=0.56,
                                spectrum="jonswap", n_fit=100)


def test_held_sway_roll_yaw_model_has_restoring_and_no_once_integrated_dof(held_sry):
    _, rep = held_sry
    assert not any("integrated once" in n for n in rep.notes)
    assert not any(f.integrated for f in rep.forces)


@pytest.mark.parametrize("kw, match", [
    (dict(period_s=0.0), r"station_keeping\.period_s must be > 0 s, got 0\.0"),
    (dict(damping=-0.1), r"station_keeping\.damping \(a damping ratio\) must be ≥ 0, got -0\.1"),
    (dict(dofs=("heave",)), r"station_keeping\.dofs must be distinct names among surge, sway, yaw, got \['heave'\]"),
])
def test_bad_station_keeping_is_refused_naming_the_field(kw, match):
    with pytest.raises(StationKeepingError, match=match):
        StationKeeping(**kw)


def test_low_frequency_states_are_gauss_markov_on_the_outputs(held_sry):
    m, _ = held_sry
    lf = with_low_frequency_states(m, sigma={"sway": 1.0, "yaw": 0.02, "surge": 1.0}, tau_s=150.0)
    assert lf.state_names[-2:] == ("lf.sway", "lf.yaw")  # no surge output in this model: skipped
    n = m.n_states
    j = n + 1
    assert lf.A[j, j] == -1 / 150.0 and lf.C[lf.output_index("yaw"), j] == 1.0
    assert lf.C[lf.output_index("yaw.vel"), j] == -1 / 150.0 and lf.C[lf.output_index("roll"), j] == 0.0
    # stationary variance of dx = -x/τ dt + dw, E[w w] = q: q τ / 2 = σ²  (Lyapunov of a first-order system)
    assert lf.W[-1, -1] * 150.0 / 2 == pytest.approx(0.02 ** 2, rel=1e-12)
    np.testing.assert_array_equal(lf.A[:n, :n], m.A)
    with pytest.raises(LowFrequencyError, match=r"tau_s must be > 0 s, got -1"):
        with_low_frequency_states(m, sigma={"sway": 1.0}, tau_s=-1)


# ---------------------------------------------------------------------------------------------- scenario key
def test_scenario_key_parses_and_reaches_the_truth_config():
    d = _s175_sry(station_keeping={"period": "120s", "damping": 0.5})
    scn = scenario_from_dict(d, source="sk.toml")
    assert truth_config(scn).station_keeping == StationKeeping(period_s=120.0, damping=0.5)
    d["truth"]["station_keeping"] = False
    assert truth_config(scenario_from_dict(d, source="sk.toml")).station_keeping == "off"
    del d["truth"]["station_keeping"]  # unset: the vessel's default, and the scenario's hash as before the key
    scn = scenario_from_dict(d, source="sk.toml")
    assert truth_config(scn).station_keeping == "auto" and "station_keeping" not in scn.to_dict()["truth"]
    d["truth"]["station_keeping"] = {"period": "-5s"}
    with pytest.raises(ScenarioError, match=r"sk\.toml: \[truth\.station_keeping\] period: out of range"):
        scenario_from_dict(d, source="sk.toml")
    d["truth"]["station_keeping"] = {"stiffness": 3}
    with pytest.raises(ScenarioError, match=r"sk\.toml: \[truth\.station_keeping\] stiffness: unknown key"):
        scenario_from_dict(d, source="sk.toml")


def test_auto_holds_sway_roll_yaw_not_the_s175_heave_pitch_nor_the_dd963():
    s175 = get_vessel("s175")
    assert s175.station_keeping("sway-roll-yaw") == StationKeeping(100.0, 1.0)  # DP bandwidth 100 s, critical damping
    assert s175.station_keeping("heave-pitch") is None  # heave and pitch have restoring: truth unchanged
    assert s175.station_keeping("sway-roll-yaw", setting="off") is None
    d = tomllib.loads((scenarios_dir() / "dd963_sry_ss5_model.toml").read_text())
    d["truth"]["station_keeping"] = True
    with pytest.raises(VesselError, match=r"truth\.station_keeping: the DD-963 runs at forward speed"):
        get_vessel("dd963").check(truth_config(scenario_from_dict(d, source="dd.toml")), None)


# ---------------------------------------------------------------------------------------------- end to end
def _raw_error(r, ch: str, t0: float) -> float:
    sel = r.t >= t0
    return float(np.sqrt(np.nanmean((r.series("meas", ch)[sel] - r.series("truth", ch)[sel]) ** 2)))


@pytest.mark.slow
def test_s175_sway_roll_yaw_end_to_end_roll_beats_the_measurement():
    r = run_scenario(scenario_from_dict(_s175_sry("400s"), source="s175_sry.toml"))
    assert r.meta["truth_info"]["station_keeping"]["period_s"] == 100.0
    sel = r.t >= 100.0
    # held: no free drift (free hull: sway mean 51 m, yaw −0.56 rad after 1200 s); 5 m and 0.1 rad are ~10× what
    # a 150-s station keeping left (0.37 m, 0.013 rad over 200-1200 s), and the default is stiffer
    assert abs(r.series("truth", "sway")[sel].mean()) < 5.0 and abs(r.series("truth", "yaw")[sel].mean()) < 0.1
    est = r.scores.to_dict()["estimation"]
    raw = _raw_error(r, "roll", 100.0)  # 0.1 deg white noise: 0.00173 rad
    assert est["roll"]["rms_error"] < 0.7 * raw, (est["roll"], raw)
    # error/σ: 1.00 over 1200 s (docs).  Over 300 scored s with a ~5-s error correlation (~60 independent samples)
    # the RMS has a sampling SE of ~1/sqrt(2·60) ≈ 9 %; a reduced-order model on a Cummins truth misses the
    # database by its fit errors (force fits ≤ 20 %, spectrum-weighted), which can raise the error above σ by as
    # much: 0.6-1.6 is the sampling band widened by that model error, and far below the free hull's 118
    for dof in ("sway", "roll", "yaw"):
        assert 0.6 < est[dof]["ratio"] < 1.6, (dof, est[dof])


@pytest.fixture(scope="module")
def box_file(tmp_path_factory):
    """The coarse Capytaine box of tests/bem_helpers.py, as a NetCDF file (a lightly damped roll)."""
    return box40_netcdf(tmp_path_factory.mktemp("boxrun"))


def _box_scenario(path, group: str) -> dict:
    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    del d["vessel"]["name"]
    d["vessel"].update(file=path.name, group=group)
    d["truth"]["duration"] = "400s"
    d["truth"]["sea"].update(hs="2m", wm="0.8rad/s", spreading=0)
    d["scoring"]["skip"] = "100s"
    ch = ["heave", "pitch"] if group == "heave-pitch" else ["sway", "roll", "yaw"]
    d["sensors"]["channels"] = ch
    d["sensors"]["noise"] = {c: ("1e-3m^2" if c in ("heave", "sway") else "3e-7rad^2") for c in ch}
    return d


@pytest.mark.parametrize("group", [pytest.param("heave-pitch", marks=pytest.mark.slow), "sway-roll-yaw"])
@pytest.mark.slow
def test_capytaine_box_end_to_end(box_file, group):
    """Scores are printed (pytest -s); measured (docs): heave-pitch error/σ 1.07/1.20, sway-roll-yaw 1.04/1.72/1.30
    with roll 0.0015 rad against the 0.00175 rad measurement.  heave-pitch is marked slow: its model build (the
    heave, pitch and surge force fits of a hull with undamped resonances) takes ~25 s."""
    r = run_scenario(scenario_from_dict(_box_scenario(box_file, group), source=str(box_file.parent / "box.toml")))
    # the waterline reference point couples surge to pitch, so even heave-pitch gets the station keeping (surge)
    assert r.meta["truth_info"]["station_keeping"] is not None
    est = r.scores.to_dict()["estimation"]
    print()
    for ch, s in est.items():
        raw = _raw_error(r, ch, 100.0)
        print(f"  box {group} {ch}: rms error {s['rms_error']:.4g}, σ {s['sigma']:.4g}, error/σ {s['ratio']:.3g}, "
              f"raw {raw:.4g}")
        # every measured DOF is estimated better than measured (the filter adds information, not error); the
        # undamped box roll is the hardest case: 0.88 x raw at this seed and 400 s (1.00 x at 300 s), a
        # seeded, deterministic margin of ~1 sampling SE (300 scored s, ~10 %)
        assert s["rms_error"] < raw, (ch, s, raw)
        # a reduced-order model (4th-6th order force fits, fitted radiation) of a hull with no viscous damping: its
        # lightly damped roll resonance makes the model's errors the largest of the tests here (1.7 at 400 s);
        # 2.5 leaves the sampling band of a 200-s scored record (~±15 %) above it
        assert s["ratio"] < 2.5, (ch, s)


# ---------------------------------------------------------------------------------------------- truth cache
def test_cached_truth_radiation_equals_the_cummins_models_own_fit_bit_for_bit(s175, tmp_path):
    from shipcast.models.cache.model_cache import ModelCache
    from shipcast.models.cache.radiation_cache import cached_radiation_model
    from shipcast.truth.database.cummins import CumminsModel, fit_truth_radiation

    ref = CumminsModel.from_database(s175).radiation  # the truth's fit with from_database's own defaults
    store = ModelCache(tmp_path)

    def cached():
        return cached_radiation_model(s175, lambda: fit_truth_radiation(s175), recipe="test", cache=store)

    first = cached()
    again = cached()
    assert (store.misses, store.hits) == (1, 1)
    for rad in (first, again):
        for k in ("A_r", "B_r", "C_r", "D_r", "A_inf", "K"):
            np.testing.assert_array_equal(getattr(rad, k), getattr(ref, k))
        assert [(f.i, f.j, f.order, f.D) for f in rad.fits] == [(f.i, f.j, f.order, f.D) for f in ref.fits]
        np.testing.assert_array_equal(rad.freq_response(np.array([0.5])), ref.freq_response(np.array([0.5])))
    next(tmp_path.glob("*.npz")).write_bytes(b"not an npz")  # an unreadable entry is refitted, not trusted
    np.testing.assert_array_equal(cached().A_r, ref.A_r)


# ---------------------------------------------------------------------------------------------- supply vessel
def _supply_sry(wm: str) -> dict:
    """The MSS supply vessel (tests/data/supply.mat, MIT, tests/data/LICENSE-MSS.txt) at zero speed on the default
    station keeping, sway-roll-yaw, JONSWAP Hs 3 m, report heading 60°, 1500 s scored after 300 s."""
    d = _s175_sry("1500s")
    del d["vessel"]["name"]
    d["vessel"]["file"] = str(Path(__file__).parent / "data" / "supply.mat")
    d["truth"]["sea"].update(hs="3m", wm=wm, heading="60deg", spreading=0)
    d["scoring"]["skip"] = "300s"
    return d


def test_supply_vessel_held_and_consistent_in_every_dof():
    """error/σ within the issue's [0.8, 1.25] in sway, roll and yaw (measured 0.92 / 1.01 / 0.89 at ωp 0.6 rad/s,
    0.92 / 0.97 / 0.89 at 0.75).  Sampling: 1200 scored s with a ~5-s error correlation, ~240 independent samples,
    a standard error of the RMS of ~1/√480 ≈ 5 %, so the band is ≥ 2 SE from each figure.  At the roll resonance
    (ωp 0.6 rad/s) the slow sway is largest (mean 6.7 m, slow std 5.5 m on the default)."""
    r = run_scenario(scenario_from_dict(_supply_sry("0.6rad/s"), source="supply.toml"))
    assert r.meta["truth_info"]["station_keeping"] == {"period_s": 100.0, "damping": 1.0,
                                                        "dofs": ["surge", "sway", "yaw"]}
    for dof, e in r.scores.to_dict()["estimation"].items():
        assert 0.8 <= e["ratio"] <= 1.25, (dof, e)
    sel = r.t >= 300.0
    assert abs(r.series("truth", "sway")[sel]).max() < 82.8  # held within a hull length


def test_supply_vessel_inconsistency_was_the_slow_state_allowance():
    """The cause, on one record: the former 150-s, ζ 0.7 station keeping at ωp 0.6 rad/s leaves sway 15 m mean and
    12.5 m slow std; the former 1-m allowance lies far under it (sway error/σ 1.87 measured), the allowance from the
    hull length (4.1 m) does not (0.93 measured).  Bounds as above (5 % SE)."""
    from shipcast.testbench.scenario.schema import vessel_object

    d = _supply_sry("0.6rad/s")
    d["truth"]["station_keeping"] = {"period": "150s", "damping": 0.7}
    scn = scenario_from_dict(d, source="supply.toml")
    r = run_scenario(scn)
    assert 0.8 <= r.scores.to_dict()["estimation"]["sway"]["ratio"] <= 1.25, r.scores.to_dict()["estimation"]
    v = vessel_object(scn)
    try:
        v.low_frequency_sigma = {"surge": 1.0, "sway": 1.0, "yaw": 0.02}
        old = run_scenario(scn, truth=r.truth_data)
    finally:
        v.low_frequency_sigma = "auto"
    assert old.scores.to_dict()["estimation"]["sway"]["ratio"] > 1.5, old.scores.to_dict()["estimation"]


def test_supply_vessel_consistent_off_resonance():
    r = run_scenario(scenario_from_dict(_supply_sry("0.75rad/s"), source="supply.toml"))
    for dof, e in r.scores.to_dict()["estimation"].items():
        assert 0.8 <= e["ratio"] <= 1.25, (dof, e)
