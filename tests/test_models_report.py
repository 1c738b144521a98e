"""The DD-963 builders against the report's tables (4.1, 4.4, 4.3 last row) and its transfer functions."""

import math

import numpy as np
import pytest

from shipcast.models import (deck_point_outputs, excitation_model, five_dof, force_rao, heave_pitch, ship_matrices,
                             sway_roll_yaw, two_peak)
from shipcast.models.dd963.tables import PRINTED_4_1, PRINTED_4_4, match_poles
from shipcast.units import DEG, FT

HP = dict(speed=21 * FT, heading=0.0, hs=10 * FT)
SRY = dict(speed=15.5 * FT, heading=45 * DEG)


@pytest.mark.parametrize("wm", [0.72, 0.52])
def test_table_4_1_poles_within_1_percent(wm):
    pairs = match_poles(heave_pitch(**HP, wm=wm).poles(), PRINTED_4_1[wm])
    assert len(pairs) == 15
    for ours, printed in pairs:
        assert abs(ours - printed) <= 0.01 * abs(printed), (ours, printed)


@pytest.mark.parametrize("hs_ft, wm", [(10.0, 0.72), (12.0, 0.4807)])
def test_table_4_4_poles_within_1_percent(hs_ft, wm):
    pairs = match_poles(sway_roll_yaw(**SRY, hs=hs_ft * FT, wm=wm).poles(), PRINTED_4_4[(hs_ft, wm)])
    assert len(pairs) == 16
    for ours, printed in pairs:
        assert abs(ours - printed) <= 0.01 * abs(printed), (ours, printed)


def test_table_4_3_rms_motions_within_3_percent():
    rms = sway_roll_yaw(**SRY, hs=10 * FT, wm=0.72).rms()
    assert rms["sway"] / FT == pytest.approx(0.60, rel=0.03)  # Table 4.3, last row
    assert rms["roll"] / DEG == pytest.approx(4.56, rel=0.03)
    assert rms["yaw"] / DEG == pytest.approx(0.227, rel=0.03)
    assert rms["eta"] == pytest.approx(10 * FT / 4, rel=1e-7)  # Var η = H²/16


def _ship_response(group, w, speed, heading):
    m = ship_matrices(group, speed=speed, heading=heading)
    K = m.M + m.A
    return np.array([np.linalg.inv(-wi**2 * K + 1j * wi * m.B + m.C) for wi in w])


@pytest.mark.parametrize("group, kw, outs", [
    ("heave-pitch", dict(**HP, wm=0.72), ("heave", "pitch")),
    ("sway-roll-yaw", dict(**SRY, hs=10 * FT, wm=0.72), ("sway", "roll", "yaw")),
])
def test_frequency_response_equals_report_transfer_functions(group, kw, outs):
    """η → motion through eqs (20)/(22) or (27)–(29), then the ship's [−ω²(M+A) + iωB + C]⁻¹ (1e-9)."""
    build = heave_pitch if group == "heave-pitch" else sway_roll_yaw
    model = build(**kw)
    w = np.linspace(0.2, 2.0, 37)
    # input: the sea state 1 (η) driven directly, i.e. the response to η of everything downstream
    sea = model.blocks["sea"]
    A_cut = model.A.copy()
    A_cut[sea, :] = 0.0  # freeze the sea dynamics: η becomes an exogenous input through the coupling columns
    s = 1j * w
    B_in = model.A[:, [sea.start]].copy()
    B_in[sea, :] = 0.0
    B_dot = model.A[:, [sea.start + 1]].copy()
    B_dot[sea, :] = 0.0
    C = model.output_rows(outs)
    num = np.array([C @ np.linalg.solve(si * np.eye(model.n_states) - np.where(
        np.arange(model.n_states)[:, None] >= sea.stop, A_cut, 0.0), B_in + si * B_dot)[:, 0] for si in s])
    F = force_rao(group, w, speed=kw["speed"], heading=kw["heading"], wm=kw["wm"])
    direct = np.einsum("wij,wj->wi", _ship_response(group, w, kw["speed"], kw["heading"]), F)
    np.testing.assert_allclose(num, direct, rtol=1e-9, atol=1e-12 * np.abs(direct).max())


def test_velocity_and_acceleration_outputs_are_derivatives():
    m = sway_roll_yaw(**SRY, hs=10 * FT, wm=0.72)
    for dof in ("sway", "roll", "yaw"):
        c = m.output_rows([dof])[0]
        np.testing.assert_allclose(m.output_rows([f"{dof}.vel"])[0], c @ m.A, rtol=1e-12)
        np.testing.assert_allclose(m.output_rows([f"{dof}.acc"])[0], c @ m.A @ m.A, rtol=1e-12)
        assert abs(c @ m.G).max() == 0 and abs(c @ m.A @ m.G).max() == 0  # no noise feed-through
    # listing SRY: roll velocity is state 14 (CV(2,14) = 1)
    assert m.output_rows(["roll.vel"])[0][m.state_index("roll.vel")] == pytest.approx(1.0)


def test_excitation_model_matches_full_model_forces():
    ex = excitation_model("heave-pitch", **HP, wm=0.72)
    w = np.linspace(0.3, 1.5, 9)
    H_ex = ex.freq_response(w, C=ex.output_rows(["F.heave", "F.pitch"]))[:, :, 0]
    H_eta = ex.freq_response(w, C=ex.output_rows(["eta"]))[:, 0, 0]
    F = force_rao("heave-pitch", w, speed=HP["speed"], heading=0.0, wm=0.72)
    np.testing.assert_allclose(H_ex, F * H_eta[:, None], rtol=1e-9)


def test_five_dof_and_two_peak_structure():
    m5 = five_dof(**SRY, hs=10 * FT, wm=0.72)
    assert m5.n_states == 25 and m5.is_stable()
    hp = heave_pitch(**SRY, hs=10 * FT, wm=0.72, sea_variant="peak-match")
    # heave and pitch are uncoupled from the lateral group and identical to the 15-state model's
    np.testing.assert_allclose(m5.rms()["heave"], hp.rms()["heave"], rtol=1e-9)
    tp = two_peak("five-dof", **SRY, hs=10 * FT, wm=0.72, hs_swell=6 * FT, wm_swell=0.35)
    assert tp.n_states == 31
    assert tp.rms()["eta"] == pytest.approx(math.hypot(10, 6) * FT / 4, rel=1e-9)
    tp_hp = two_peak("heave-pitch", **HP, wm=0.72, hs_swell=6 * FT, wm_swell=0.35)
    assert tp_hp.n_states == 21 and tp_hp.rms()["heave"] > heave_pitch(**HP, wm=0.72).rms()["heave"]


def test_five_dof_lateral_forces_carry_the_pitch_all_pass():
    """Remark after eq (31): in the five-DOF model the lateral forces get (s − ωo)/(s + ωo)."""
    m5 = five_dof(**SRY, hs=10 * FT, wm=0.72)
    w = np.linspace(0.3, 1.6, 11)
    H = m5.freq_response(w, C=m5.output_rows(["eta"]))[:, 0, 0]
    sl = m5.blocks["force.lateral"]
    rows = np.zeros((3, m5.n_states))
    for k in range(3):
        rows[k, sl.start + 2 * k + 1] = 1.0  # states F_j / A_j
    gains = np.array(m5.meta["force_gains"])
    H_F = m5.freq_response(w, C=rows)[:, :, 0] / H[:, None] * gains[None, :]
    expect = force_rao("five-dof", w, **SRY, wm=0.72)[:, [0, 2, 4]]
    np.testing.assert_allclose(H_F, expect, rtol=1e-9)
    np.testing.assert_allclose(abs(expect), abs(force_rao("sway-roll-yaw", w, **SRY, wm=0.72)), rtol=1e-12)


def test_omitting_nmp_zeros_keeps_dimension_and_magnitude():
    a = heave_pitch(**HP, wm=0.72)
    b = heave_pitch(**HP, wm=0.72, nmp_zeros=False)
    assert a.n_states == b.n_states == 15
    w = np.linspace(0.3, 1.5, 7)
    Fa = force_rao("heave-pitch", w, speed=HP["speed"], heading=0.0, wm=0.72)
    Fb = force_rao("heave-pitch", w, speed=HP["speed"], heading=0.0, wm=0.72, nmp_zeros=False)
    np.testing.assert_allclose(abs(Fa), abs(Fb), rtol=1e-12)  # an all-pass changes only the phase
    assert not np.allclose(np.angle(Fa[:, 1]), np.angle(Fb[:, 1]))


def test_deck_point_vertical_and_lateral():
    m = five_dof(**SRY, hs=10 * FT, wm=0.72)
    d = deck_point_outputs(m, x=-60.0, y=5.0, z=10.0)
    row = d.output_rows(["deck.vertical"])[0]
    expect = m.output_rows(["heave"])[0] + 5.0 * m.output_rows(["roll"])[0] + 60.0 * m.output_rows(["pitch"])[0]
    np.testing.assert_allclose(row, expect)
    lat = d.output_rows(["deck.lateral"])[0]
    np.testing.assert_allclose(lat, m.output_rows(["sway"])[0] - 10.0 * m.output_rows(["roll"])[0]
                               - 60.0 * m.output_rows(["yaw"])[0])
    assert {"deck.vertical.acc", "deck.lateral.vel"} <= set(d.output_names)
    with pytest.raises(ValueError, match="needs roll"):
        deck_point_outputs(heave_pitch(**HP, wm=0.72), x=-60.0, y=5.0, z=0.0)
