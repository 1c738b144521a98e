"""``shipcast filter`` and ``shipcast predict``: JSON in SI, report defaults, truth/calibration options, errors."""

from __future__ import annotations

import json

import pytest

from shipcast.cli import main
from shipcast.units import DEG, FT


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_filter_json_reproduces_table_4_3_basic_and_4_5(capsys):
    out = _json(capsys, ["filter", "--group", "sway-roll-yaw", "--speed", "15.5ft/s", "--heading", "45",
                         "--hs", "10ft", "--wm", "0.72", "--json"])
    assert set(out) >= {"poles", "error_rms", "rms"}
    assert len(out["poles"]) == 16
    # Table 4.3 basic row (0.241 ft, 0.56 deg, 0.0776 deg), printed to 3 digits
    assert out["error_rms"]["sway"] / FT == pytest.approx(0.241, rel=0.01)
    assert out["error_rms"]["roll"] / DEG == pytest.approx(0.56, rel=0.01)
    assert out["error_rms"]["yaw"] / DEG == pytest.approx(0.0776, rel=0.01)
    assert out["rms"]["roll"] / DEG == pytest.approx(4.56, rel=0.01)


def test_filter_noise_in_ft2_is_converted(capsys):
    a = _json(capsys, ["filter", "--group", "heave-pitch", "--json"])
    b = _json(capsys, ["filter", "--group", "heave-pitch", "--noise", "heave=0.75ft2,pitch=3e-4rad2", "--json"])
    assert b["noise"]["heave"] == pytest.approx(0.75 * FT ** 2, rel=1e-12)
    assert a["error_rms"] == pytest.approx(b["error_rms"], rel=1e-12)  # the report's V is the default


def test_filter_truth_and_calibration_rows(capsys):
    cal = _json(capsys, ["filter", "--calibration", "roll=0.9", "--json"])
    assert cal["error_rms"]["roll"] / DEG == pytest.approx(0.708, rel=0.01)  # Table 4.3 C(roll) = 0.9
    t = _json(capsys, ["filter", "--truth-heading", "60", "--json"])
    assert t["truth_parameters"]["heading"] == pytest.approx(60 * DEG)
    assert t["error_rms"]["sway"] / FT == pytest.approx(0.296, rel=0.02)  # Table 4.3 phi = 60 deg


def test_predict_json_shape(capsys):
    out = _json(capsys, ["predict", "--tmax", "20s", "--dtau", "0.1s", "--json"])
    assert set(out["horizon_s"]) == {"perfect", "kalman"}
    assert out["horizon_s"]["perfect"]["roll"] == pytest.approx(9.38, abs=0.02)
    assert len(out["tau_s"]) == 201 and len(out["curve"]["perfect"]["sway"]) == 201
    mm = _json(capsys, ["predict", "--truth-wm", "0.52", "--tmax", "20s", "--json"])
    assert {"model_error", "kalman_model_error"} <= set(mm["curve"])
    # the 0.72 predictor in a 0.52 sea predicts worse (Figs 5.12-5.14)
    for dof in ("sway", "roll", "yaw"):
        assert mm["horizon_s"]["model_error"][dof] < mm["horizon_s"]["perfect"][dof]


@pytest.mark.parametrize("argv, message", [
    (["filter", "--noise", "heave=1ft2"], "--noise: ['heave'] not measured"),
    (["filter", "--noise", "sway=-0.1ft2"], "--noise sway: the intensity must be > 0"),
    (["filter", "--noise", "sway=0.1ft"], "--noise sway"),
    (["filter", "--dt", "0s"], "dt must be a positive finite time step"),
    (["filter", "--calibration", "heave=0.9"], "--calibration: 'heave' is not measured"),
    (["predict", "--threshold", "0"], "--threshold must be > 0"),
])
def test_cli_errors_are_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err
