"""The MSS supply vessel (``tests/data/supply.mat``, MIT, see ``tests/data/LICENSE-MSS.txt``): beam-sea roll of the
Cummins truth against the frequency-domain solution of the same database.

Why this vessel: its sway-roll memory K_24(t) is small in the time domain (max|K_24| 4.5 % of √(max|K_22| max|K_44|),
under the 5 % significance of ``build_radiation_model``) while its frequency response |B_24 + iω(A_24 − A∞_24)| is
11 % of its diagonals' (``memory_response_peak``): a model that leaves K_24 out carries A_24 frozen at A∞ and missed
the beam-sea roll RAO by 5.9 % above the resonance (0.9-1.1 rad/s).  The bound is the issue's 3 % / 3° for the MuJoCo
truth; the linear model (the exact steady state of what MuJoCo integrates) must hold 1 %, the radiation fit's own
budget (K fits to 0.5 % of their norm, damping at the resonance to 0.5 %), so that the integrator's O(dt) error has
the rest of the 3 %.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli.data.vessel import sweep_frequencies, validate
from shipcast.hydro import load_database
from shipcast.hydro.frequency_domain import compare, solve_rao
from shipcast.hydro.radiation import memory_response_peak, retardation, added_mass_infinity
from shipcast.truth.database.cummins import CumminsModel

SUPPLY = Path(__file__).parent / "data" / "supply.mat"
ROLL, SWAY = 3, 1


@pytest.fixture(scope="module")
def db():
    return load_database(SUPPLY)


@pytest.fixture(scope="module")
def model(db):
    return CumminsModel.from_database(db, a_inf_band=(0.3, 1.5))


def test_sway_roll_memory_is_significant_in_frequency_not_in_time(db):
    w, A, B = db.freqs, db.added_mass[0], db.damping[0]
    t = np.arange(0.0, 60.0 + 1e-9, 0.05)
    K = retardation(w, B, t=t)
    a_inf = added_mass_infinity(w, A, K, t)[w >= np.median(w)].mean(axis=0)
    km, hm = np.abs(K).max(axis=0), memory_response_peak(w, A, B, a_inf)
    assert km[SWAY, ROLL] / math.sqrt(km[SWAY, SWAY] * km[ROLL, ROLL]) < 0.05
    assert hm[SWAY, ROLL] / math.sqrt(hm[SWAY, SWAY] * hm[ROLL, ROLL]) > 0.10


def test_linear_cummins_model_holds_the_beam_sea_roll_within_1_percent(db, model):
    assert any(f.i == SWAY and f.j == ROLL for f in model.radiation.fits)
    w = sweep_frequencies(db, lo=0.3, hi=1.5, Bv=model.Bv)
    h = math.radians(90.0)
    X = solve_rao(db, omega=w, heading=h, Bv=model.Bv)
    F = db.rao("force", omega=w, heading=h)
    Xm = np.array([model.steady_state(wk, F[k])[0] for k, wk in enumerate(w)])
    a = compare(Xm[:, ROLL], X[:, ROLL])
    assert a.amp_rel_err < 0.01 and a.phase_err_deg < 1.0, a


def test_td_vs_fd_roll_within_3_percent_3_degrees(db, model):
    res = validate(db, headings_deg=(90.0, 135.0), dofs=("roll",), model=model)
    for h, e in res["dof"]["roll"]["heading_deg"].items():
        assert e["excited"] and e["n_compared"] >= 5, (h, e)
        assert e["td_vs_fd_amp_rel_err"] < 0.03 and e["td_vs_fd_phase_err_deg"] < 3.0, (h, e)
