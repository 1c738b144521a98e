"""The report's chapter-4/5 numbers, recomputed by the filter, predictor and sensitivity analysis.

Printed values: Triantafyllou, Bodson & Athans (1982), Tables 4.2, 4.3, 4.5 and chapter 5's text
("roll ... predictable up to ten seconds ahead. The remaining four motions are predictable up to
five seconds ahead"); Figs 5.6/5.7 themselves are not in the OCR text.
"""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.estimation import Predictor, prediction_error_curve
from shipcast.estimation.report.tables import (
    PRINTED_4_2, PRINTED_4_5, TABLE_4_3_CASES, hp_filter, pole_match_error, sry_filter, table_4_2, table_4_3,
    table_4_3_values, table_4_5,
)
from shipcast.models.dd963.tables import match_poles
from shipcast.report_tables import all_tables

TAU = np.linspace(0.0, 30.0, 3001)  # 0.01 s grid: interpolation error of the horizon << 1 ms


@pytest.fixture(scope="module")
def sry():
    return sry_filter()


@pytest.fixture(scope="module")
def hp():
    return hp_filter()


def test_care_residual_on_ship_models(sry, hp):
    for name, f in (("sway-roll-yaw", sry), ("heave-pitch", hp)):
        print(f"analytic: CARE residual / |P| = {f.care_residual() / np.linalg.norm(f.P):.2e} ({name} filter)")
        assert f.care_residual() < 1e-9 * np.linalg.norm(f.P)


def test_table_4_5_filter_poles_within_1_percent(sry):
    """Printed to 3 digits; 1 % of |p| (issue 3). Measured worst: 0.48 % (the -0.0203 real part)."""
    err = pole_match_error(sry.poles(), PRINTED_4_5)
    assert err.size == 8
    assert err.max() < 0.01, err


def test_table_4_3_basic_row_within_2_percent():
    values = {label: (ours, printed) for label, ours, printed in table_4_3_values()}
    ours, printed = values["Basic case"]
    assert ours == pytest.approx(printed, rel=0.02)  # measured 0.2 %, 0.0 %, 0.1 %


def test_table_4_3_sensitivity_rows_within_10_percent():
    """Nine rows × three columns within 10 %; the one entry that misses is asserted as a known miss.

    Measured: every other entry within 1.3 %; the ωm = 0.52 roll error is 0.599° against the printed
    0.91° (see test_table_4_3_wm052_roll_alternatives: we believe 0.91 is a misprint of 0.61).
    """
    known_miss = {("wm=0.52 rad/sec", 1)}
    for label, ours, printed in table_4_3_values()[1:len(TABLE_4_3_CASES)]:
        for j, (o, p) in enumerate(zip(ours, printed)):
            if (label, j) in known_miss:
                assert o == pytest.approx(0.599, rel=0.01)  # pins our value; printed 0.91 not reproduced
                continue
            assert o == pytest.approx(p, rel=0.10), f"{label} column {j}: {o:.4g} vs {p}"


def test_table_4_3_wm052_roll_alternatives():
    """Why ωm = 0.52 roll misses: each candidate truth change is computed, none gives the printed row.

    Printed (0.314 ft, 0.91°, 0.0858°). Measured: ours (0.311, 0.599, 0.0851); the roll damping
    that gives 0.91° (FBV 1.34 instead of 3) moves sway +9 % and yaw +7 %, while every other entry of
    Table 4.3 agrees to ≤ 1.3 %; the listing's π·S0 sea intensity gives roll 0.926° but sway +83 %.
    5 % is ~4x the worst deviation of the reproduced entries, so "moves sway or yaw by > 5 %" is a
    real disagreement, not rounding. Our 0.599° is 1.8 % from 0.61, the misprint we believe.
    """
    from shipcast.estimation.report.tables import PRINTED_WM052, wm052_roll_alternatives
    alts = wm052_roll_alternatives()
    assert len(alts) == 9
    for label, v in alts:
        rel = [abs(o / p - 1) for o, p in zip(v, PRINTED_WM052)]
        assert max(rel) > 0.05, f"{label} reproduces the row: {v}"
        if rel[1] < 0.05:  # reaches the printed roll ...
            assert max(rel[0], rel[2]) > 0.05, label  # ... only by breaking sway or yaw
    ours = dict(alts)["ours (truth wm = 0.52, all else nominal)"]
    fbv = next(v for label, v in alts if label.startswith("truth roll damping FBV = 1."))
    assert fbv[1] == pytest.approx(0.91, abs=1e-3) and fbv[0] / PRINTED_WM052[0] - 1 > 0.05
    assert ours[1] == pytest.approx(0.61, rel=0.02)  # the misprint hypothesis: 0.599 vs 0.61


def test_table_4_3_rms_row(sry):
    rms = table_4_3_values()[-1]
    assert rms[1] == pytest.approx(rms[2], rel=0.03)  # 0.611 ft / 4.56° / 0.227° vs 0.60 / 4.56 / 0.227


def test_table_4_2_is_reported_as_not_reproduced(hp):
    t = table_4_2()
    assert len(t.rows) == 8 and all(r.note.startswith("not reproduced") for r in t.rows)
    assert t.columns == ("pole nominal (1/s)", "pole A01EL VP3 (1/s)")
    err = pole_match_error(hp.poles(), PRINTED_4_2)
    # our nominal heave-pitch filter: median pole 9 % off, worst (the slow pair) 142 %: documented, not tuned
    assert err.max() > 0.5
    assert "NOT REPRODUCED" in t.notes[0]


def test_table_4_2_a01el_vp3_hypothesis():
    """Listing A01EL: A(14,1) = VP3 = ω0²√S0 with S0 = 1.25/4 H² β/ωm⁵ and noise intensity π (eq 50).

    The equivalent sea intensity is π S0_eq46 · (ω0/ωm)⁴ = π S0_eq46 · 2γ(α)⁴, computed from Table 2.1's
    construction (γ, β at α = 0.4696), not fitted. Measured: 7.32x our H²/16 intensity; poles
    p1..p8 off by 5.8, 8.7, 0.2, 20.3, 7.1, 3.2, 4.7, 48.5 % (nominal: 7.5, 3.4, 10.1, 20.3, 8.5, 9.0, 4.5, 142 %).
    So: higher SNR moves most poles towards the print, the slow pair still misses by ~half, and the
    p4 pair does not move with the sea intensity at all. The hypothesis is documented, not adopted.
    """
    from shipcast.models import heave_pitch
    from shipcast.sea.shaping import peak_match_coefficients
    from shipcast.estimation.report.tables import HP_NOMINAL, a01el_vp3_intensity_ratio, a01el_vp3_model, \
        slow_pair_intensity_factor
    base = heave_pitch(**HP_NOMINAL)
    _, gamma, _ = peak_match_coefficients(base.meta["alpha"])
    pk = heave_pitch(**HP_NOMINAL, noise_scaling="peak-S0")
    # (ω0/ωm)⁴ = (2^¼ γ)⁴ = 2γ⁴ exactly: the model's W is the peak-S0 W times that, to rounding
    assert a01el_vp3_model().W[0, 0] == pytest.approx(pk.W[0, 0] * 2 * gamma ** 4, rel=1e-12)
    ratio = a01el_vp3_intensity_ratio()
    assert ratio == pytest.approx(7.32, abs=0.01)
    f = hp_filter(model=a01el_vp3_model())
    assert f.care_residual() < 1e-9 * np.linalg.norm(f.P)
    dev = {p: abs(o - p) / abs(p) for o, p in match_poles(f.poles(), PRINTED_4_2) if p.imag >= 0}
    nom = {p: abs(o - p) / abs(p) for o, p in match_poles(hp_filter().poles(), PRINTED_4_2) if p.imag >= 0}
    assert dev[-1.340 + 0j] < 0.005  # the real pole: 0.24 % (printed to 4 digits)
    assert np.median(list(dev.values())) < np.median(list(nom.values()))  # 6.5 % < 8.8 %
    assert 0.4 < dev[-0.0936 + 0.094j] < 0.6  # slow pair: 48.5 %, still not reproduced
    assert abs(dev[-0.903 + 0.728j] - nom[-0.903 + 0.728j]) < 0.005  # p4: 20.3 % either way
    # the slow pair needs ~36x our intensity, ~5x more than the listing's scaling gives
    assert slow_pair_intensity_factor() / ratio > 4.0
    assert any("A01EL hypothesis, per printed pole" in n for n in table_4_2().notes)


def test_tables_are_registered():
    names = [t.name for t in all_tables()]
    for nm in ("Table 4.2", "Table 4.3", "Table 4.5"):
        assert nm in names
    assert table_4_5().rows[0].printed and table_4_3().rows[-1].label == "Measurement noise intensity"


def test_perfect_state_horizons_at_25_percent(sry, hp):
    """Perfect state knowledge (eq 80a), horizon where RMS error reaches 25 % of the RMS motion.

    Obtained (this code): sway 3.12 s, roll 9.38 s, yaw 5.07 s (U = 15.5 ft/s, 45°);
    heave 5.04 s, pitch 6.63 s (U = 21 ft/s, 0°); H = 10 ft, ωm = 0.72 rad/s.
    The reconstruction notes quote 3.3 / 9.5 / 5.3 / 5.3 / 6.8 s (our values are 1–6 % shorter).
    Chapter 5: roll is the most predictable, "up to ten seconds"; the other four "up to five seconds".
    """
    h = prediction_error_curve(sry.model, tau=TAU, outputs=("sway", "roll", "yaw")).horizon(0.25)
    h.update(prediction_error_curve(hp.model, tau=TAU, outputs=("heave", "pitch")).horizon(0.25))
    got = {k: round(v, 2) for k, v in h.items()}
    print("horizons: perfect state, 25 %: " + ", ".join(f"{k} {v:.2f} s" for k, v in got.items()))
    assert got == {"sway": 3.12, "roll": 9.38, "yaw": 5.07, "heave": 5.04, "pitch": 6.63}
    assert 8.0 <= h["roll"] <= 10.5 and h["roll"] == max(h.values())  # "up to ten seconds"
    assert all(2.5 <= h[k] <= 7.0 for k in ("sway", "yaw", "heave", "pitch"))  # "about five seconds"


def test_prediction_covariance_tends_to_X_on_ship_model(sry):
    # slowest ship pole (sway-yaw) decays at 0.0204/s: e^{-0.0204·2000} ≈ 2e-18
    pr = Predictor(sry.model, tau=[2000.0], outputs=("sway", "roll", "yaw"))
    assert np.allclose(pr.sigma()[0], pr.rms(), rtol=1e-9)
    assert np.allclose(pr.sigma(sry.P)[0], pr.rms(), rtol=1e-9)
