"""A database vessel in heave-pitch at zero speed in an oblique sea: the filter's heave slow state
(``shipcast.models.low_frequency``, ``shipcast.vessel.database.LOW_FREQUENCY_SIGMA_HEAVE_PER_HS``) and the supply
vessel's consistency at report heading 60° (``bench/vessel_heave_pitch.py``).

Why: in an oblique sea the Cummins truth's roll turns its body-axis sway force into heave and adds the rigid
body's v·p, a difference-frequency set-down that follows the wave groups (0.97-0.98 correlated with v·p and
φ·F_sway on the supply vessel, 0.013 m mean, 0.017 m slow std at Hs 3 m, φ 60°) and that no linear
heave-pitch model carries: heave error/σ was 1.30-1.37 there, against 0.98/0.93 in head seas.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import shipcast.vessel.database as vessel_database
from shipcast.models.database.low_frequency import LowFrequencyError, with_low_frequency_states
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import scenario_from_dict, scenarios_dir
from shipcast.vessel.database import DatabaseVessel

SUPPLY = Path(__file__).parent / "data" / "supply.mat"  # MSS, MIT (tests/data/LICENSE-MSS.txt)


@pytest.fixture(scope="module")
def supply():
    return DatabaseVessel(SUPPLY)


def test_heave_slow_state_has_its_own_correlation_time(supply):
    """The default: σ = 0.01 Hs |sin φ|, τ = one peak period 2π/ωm, beside the surge slow state of the station
    keeping's 100 s; its stationary variance q τ/2 = σ² (Lyapunov of a first-order system).  In head seas, where
    the lateral excitation behind the set-down is nil, there is none."""
    m = supply.filter_model("heave-pitch", speed_m_s=0.0, heading_rad=math.radians(60.0), hs_m=3.0, wm_rad_s=0.75)
    assert m.state_names[-2:] == ("lf.surge", "lf.heave")
    j = m.n_states - 1
    tau = 2 * math.pi / 0.75
    assert m.A[j, j] == pytest.approx(-1 / tau, rel=1e-12) and m.A[j - 1, j - 1] == pytest.approx(-1 / 100.0)
    assert m.W[-1, -1] * tau / 2 == pytest.approx((0.03 * math.sin(math.radians(60.0))) ** 2, rel=1e-12)
    assert m.C[m.output_index("heave"), j] == 1.0 and m.C[m.output_index("pitch"), j] == 0.0
    assert m.meta["low_frequency"]["tau_s"] == pytest.approx({"surge": 100.0, "heave": tau})
    head = supply.filter_model("heave-pitch", speed_m_s=0.0, heading_rad=0.0, hs_m=3.0, wm_rad_s=0.75)
    assert "lf.heave" not in head.state_names and "lf.surge" in head.state_names
    with pytest.raises(LowFrequencyError, match=r"tau_s\['heave'\] must be > 0 s, got -1"):
        with_low_frequency_states(m, sigma={"heave": 0.1}, tau_s={"heave": -1.0})


def _supply_hp(heading: str) -> dict:
    """The supply vessel, heave-pitch, JONSWAP Hs 3 m, ωp 0.75 rad/s, long-crested, 1500 s scored after 300 s, the
    sensors of the shipped heave-pitch scenario ((0.1 m)², (0.1°)² per 0.1-s sample), the bench's case."""
    d = tomllib.loads((scenarios_dir() / "s175_hp_jonswap.toml").read_text())
    del d["vessel"]["name"]
    d["vessel"]["file"] = str(SUPPLY)
    d["truth"]["duration"] = "1500s"
    d["truth"]["sea"].update(hs="3m", wm="0.75rad/s", heading=heading, spreading=0)
    d["scoring"]["skip"] = "300s"
    return d


@pytest.mark.slow
def test_supply_heave_pitch_consistent_in_an_oblique_sea(monkeypatch):
    """error/σ within the issue's [0.8, 1.25] at φ 60° (measured 1.18 / 1.10, seed 175; 1.17 / 1.08 seed 176).
    Sampling: 1200 scored s with a ~5-s error correlation, ~240 independent samples, a standard error of the RMS
    of ~1/√480 ≈ 5 %, so the band is ≥ 1 SE from 1.19 and the figure without the heave slow state (1.37 on the same
    record) is 2 SE above the band."""
    scn = scenario_from_dict(_supply_hp("60deg"), source="supply_hp.toml")
    r = run_scenario(scn)
    est = r.scores.to_dict()["estimation"]
    for dof in ("heave", "pitch"):
        assert 0.8 <= est[dof]["ratio"] <= 1.25, (dof, est[dof])
    monkeypatch.setattr(vessel_database, "LOW_FREQUENCY_SIGMA_HEAVE_PER_HS", 0.0)
    old = run_scenario(scn, truth=r.truth_data)
    assert old.scores.to_dict()["estimation"]["heave"]["ratio"] > 1.3, old.scores.to_dict()["estimation"]
    assert np.isfinite(old.scores.to_dict()["estimation"]["pitch"]["ratio"])
