"""``shipcast filter`` and ``shipcast predict``: JSON in SI, report defaults, truth/calibration options, errors."""

from __future__ import annotations

import json

import pytest

from shipcast.cli import main
from shipcast.units import DEG, FT


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _check_filter_schema(out, outputs):
    """Issue 3: {"poles": [[re, im], ...], "error_rms": {output: value}, "rms": {output: value}}, nothing else."""
    assert set(out) == {"poles", "error_rms", "rms"}
    assert all(isinstance(p, list) and len(p) == 2 and all(isinstance(v, float) for v in p) for p in out["poles"])
    for key in ("error_rms", "rms"):
        assert set(out[key]) == set(outputs) and all(isinstance(v, float) and v > 0 for v in out[key].values())


def _check_predict_schema(out, outputs):
    """Issue 3: {"horizon_s": {"perfect": {output: s}, "kalman": {output: s}}, "tau_s": [...],
    "curve": {"perfect": {output: [...]}, "kalman": {output: [...]}}}, nothing else."""
    assert set(out) == {"horizon_s", "tau_s", "curve"}
    assert set(out["horizon_s"]) == {"perfect", "kalman"} and set(out["curve"]) == {"perfect", "kalman"}
    n = len(out["tau_s"])
    assert all(isinstance(t, float) for t in out["tau_s"]) and out["tau_s"][0] == 0.0
    for k in ("perfect", "kalman"):
        assert set(out["horizon_s"][k]) == set(outputs) and set(out["curve"][k]) == set(outputs)
        assert all(v is None or isinstance(v, float) for v in out["horizon_s"][k].values())
        assert all(len(c) == n for c in out["curve"][k].values())


def test_filter_json_reproduces_table_4_3_basic_and_4_5(capsys):
    out = _json(capsys, ["filter", "--group", "sway-roll-yaw", "--speed", "15.5ft/s", "--heading", "45",
                         "--hs", "10ft", "--wm", "0.72", "--json"])
    _check_filter_schema(out, ("sway", "roll", "yaw"))
    assert len(out["poles"]) == 16
    # Table 4.3 basic row (0.241 ft, 0.56 deg, 0.0776 deg), printed to 3 digits
    assert out["error_rms"]["sway"] / FT == pytest.approx(0.241, rel=0.01)
    assert out["error_rms"]["roll"] / DEG == pytest.approx(0.56, rel=0.01)
    assert out["error_rms"]["yaw"] / DEG == pytest.approx(0.0776, rel=0.01)
    assert out["rms"]["roll"] / DEG == pytest.approx(4.56, rel=0.01)
    hp = _json(capsys, ["filter", "--group", "heave-pitch", "--dt", "0.1s", "--json"])
    _check_filter_schema(hp, ("heave", "pitch"))
    assert len(hp["poles"]) == 15


def test_filter_noise_in_ft2_is_converted(capsys):
    from shipcast.cli.report.filter import parse_noise
    v = parse_noise("heave=0.75ft2,pitch=3e-4rad2", group="heave-pitch", measured=("heave", "pitch"))
    assert v["heave"] == pytest.approx(0.75 * FT ** 2, rel=1e-12) and v["pitch"] == pytest.approx(3e-4, rel=1e-12)
    a = _json(capsys, ["filter", "--group", "heave-pitch", "--json"])
    b = _json(capsys, ["filter", "--group", "heave-pitch", "--noise", "heave=0.75ft2,pitch=3e-4rad2", "--json"])
    c = _json(capsys, ["filter", "--group", "heave-pitch", "--noise", "heave=0.75m2", "--json"])
    assert a["error_rms"] == pytest.approx(b["error_rms"], rel=1e-12)  # the report's V is the default
    assert c["error_rms"]["heave"] > 1.2 * a["error_rms"]["heave"]  # 10.8x the noise: the unit matters


def test_filter_truth_and_calibration_rows(capsys):
    cal = _json(capsys, ["filter", "--calibration", "roll=0.9", "--json"])
    assert cal["error_rms"]["roll"] / DEG == pytest.approx(0.708, rel=0.01)  # Table 4.3 C(roll) = 0.9
    t = _json(capsys, ["filter", "--truth-heading", "60", "--json"])
    _check_filter_schema(t, ("sway", "roll", "yaw"))
    assert t["error_rms"]["sway"] / FT == pytest.approx(0.296, rel=0.02)  # Table 4.3 phi = 60 deg


def test_predict_json_shape(capsys):
    out = _json(capsys, ["predict", "--tmax", "20s", "--dtau", "0.1s", "--json"])
    _check_predict_schema(out, ("sway", "roll", "yaw"))
    assert out["horizon_s"]["perfect"]["roll"] == pytest.approx(9.38, abs=0.02)
    assert len(out["tau_s"]) == 201 and len(out["curve"]["perfect"]["sway"]) == 201
    hp = _json(capsys, ["predict", "--group", "heave-pitch", "--tmax", "10s", "--json"])
    _check_predict_schema(hp, ("heave", "pitch"))
    # the 0.72 predictor in a 0.52 sea predicts worse than the 0.52 sea's own model (Figs 5.12-5.14)
    mm = _json(capsys, ["predict", "--truth-wm", "0.52", "--tmax", "20s", "--json"])
    own = _json(capsys, ["predict", "--wm", "0.52", "--tmax", "20s", "--json"])
    _check_predict_schema(mm, ("sway", "roll", "yaw"))
    for dof in ("sway", "roll", "yaw"):
        assert mm["horizon_s"]["perfect"][dof] < own["horizon_s"]["perfect"][dof]


@pytest.mark.parametrize("argv, message", [
    (["filter", "--noise", "heave=1ft2"], "--noise: ['heave'] not measured"),
    (["filter", "--noise", "sway=-0.1ft2"], "--noise sway: the intensity must be ≥ 1e-12 (SI)"),
    (["filter", "--noise", "sway=0.1ft"], "--noise sway"),
    (["filter", "--dt", "0s"], "--dt: '0s' is 0 s; it must be above 0 s"),
    (["filter", "--calibration", "heave=0.9"], "--calibration: 'heave' is not measured"),
    (["predict", "--threshold", "0"], "--threshold must be > 0"),
    (["predict", "--tmax", "0s"], "--tmax: '0s' is 0 s; it must be above 0 s"),
    (["filter", "--hs=-1ft"], "--hs: '-1ft' is -0.3048 m (-1 ft); it must be at least 0.01 m"),
    (["filter", "--wm", "nan"], "--wm: cannot parse 'nan'"),
    (["filter", "--measure", "bogus"], "--measure: 'bogus' is not an output"),
    (["filter", "--noise", "sway"], "--noise: expected CHANNEL=VALUE"),
    (["predict", "--truth-wm", "0"], "--truth-wm: '0' is 0 rad/s; it must be at least 0.05 rad/s"),
])
def test_cli_errors_are_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["filter", "--hs", "-1ft"], "argument --hs: expected one argument (a value starting with '-' needs '='"),
    (["filter", "--group", "nope"], "argument --group: invalid choice: 'nope'"),
    (["predict", "--bogus"], "unrecognized arguments: --bogus"),
])
def test_argparse_errors_are_one_line_exit_2(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "usage:" not in err
