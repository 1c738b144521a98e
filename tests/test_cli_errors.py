"""Every case of issue 11 items 4-8 and 12: one line naming the file or option and the problem, exit status 2,
nothing written, and no earlier good result destroyed.  All in-process and cheap (nothing is simulated)."""

import logging
import re

import pytest

from shipcast.cli import main
from shipcast.testbench.scenario.schema import default_scenario_path, load_scenario


def _err(capsys, argv, pattern):
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own errors exit from parse_args
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err  # one line, no traceback
    assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


def _scn_text(**subs) -> str:
    text = default_scenario_path().read_text()
    for old, new in subs.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


# ------------------------------------------------------------------ tracebacks before (item 7)
@pytest.mark.parametrize("argv, pattern", [
    (["model", "--hs", "1e300m"], r"--hs: '1e300m' is 1e\+300 m .*at most 30 m"),
    (["model", "--heading", "400"], r"--heading: '400' is 400 deg; it must be at least -360 deg"),
    (["model", "--hs=-3ft"], r"--hs: '-3ft' is -0\.9144 m \(-3 ft\)"),  # rounded, not -0.9144000000000001
    (["filter", "--dt", "1e9s"], r"--dt: '1e9s' is 1e\+09 s; it must be above 0 s and at most 10 s"),
    (["filter", "--noise", "roll=abc"], r"--noise roll: cannot parse 'abc' as a noise intensity"),
    (["filter", "--noise", "roll=1e-20rad2"], r"--noise roll: the intensity must be ≥ 1e-12"),
    (["filter", "--calibration", "roll=-1"], r"--calibration roll: '-1' is -1; it must be at least 0"),
    (["predict", "--tmax", "1e9s"], r"--tmax: '1e9s' is 1e\+09 s; it must be above 0 s and at most 600 s"),
    (["predict", "--dtau", "1e-9s"], r"--dtau: '1e-9s' is 1e-09 s; it must be at least 0\.001 s"),
    (["run", "--seed", "-1"], r"--seed: '-1' must be an integer ≥ 0"),
    (["run", "--duration", "1e9s"], r"--duration: '1e9s' must be .* at most 86400 s \(24 h\)"),
    (["run", "--duration", "200000s"], r"--duration: .*at most 86400 s"),
    (["run", "--video-seconds", "-1"], r"--video-seconds: '-1' must be > 0 s and ≤ 600 s"),
    (["run", "--video-seconds", "1e6"], r"--video-seconds: .*≤ 600 s"),
    (["run", "--out", ""], r"--out: empty path"),
    (["run", "--memory-budget", "1MB"], r"would need about .* of memory, over the budget of 1 MB"),
    (["vessel", "validate", "x.mat", "--viscous-omega", "nan"], r"--viscous-omega: must be finite, got 'nan'"),
    (["vessel", "validate", "x.mat", "--dt=-1"], r"--dt: must be > 0 s, got '-1'"),
    (["vessel", "validate", "x.mat", "--dt", "abc"], r"--dt: must be a number in s, got 'abc'"),
])
def test_bad_arguments_are_one_line(capsys, tmp_path, monkeypatch, argv, pattern):
    monkeypatch.chdir(tmp_path)
    _err(capsys, argv, pattern)
    assert not list(tmp_path.iterdir())  # nothing written, not even an output folder


def test_out_is_a_file_and_plots_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("keep")
    _err(capsys, ["run", "--out", str(f), "--duration", "300s"], r"--out .*file: is a file, not a folder")
    _err(capsys, ["tables", "--plots", str(f)], r"--plots .*file: is a file, not a folder")
    _err(capsys, ["run", "--out", str(tmp_path / "r"), "--video", str(tmp_path), "--duration", "300s"],
         r"--video .*: is a folder")
    assert f.read_text() == "keep"
    assert not (tmp_path / "r").exists()  # refused before anything was published


def test_vessel_validate_plots_file_is_one_line(tmp_path):
    from shipcast.fs import ensure_folder
    from shipcast.conventions import ShipcastError

    f = tmp_path / "file"
    f.write_text("x")
    # write_radiation_figures (what `vessel validate --plots` calls) checks its folder first
    from shipcast.viz.vessel_figs import write_radiation_figures

    with pytest.raises(ShipcastError, match=r"--plots .*file: is a file, not a folder"):
        write_radiation_figures(None, None, f)
    with pytest.raises(ShipcastError, match=r"--plots: empty path"):
        ensure_folder("")


def test_scenario_path_is_a_folder_or_unreadable(capsys, tmp_path):
    _err(capsys, ["run", str(tmp_path)], r": is a folder, not a scenario file")
    p = tmp_path / "s.toml"
    p.write_bytes(_scn_text().encode("utf-16"))
    _err(capsys, ["run", str(p)], r"s\.toml: the file is UTF-16 text; TOML must be UTF-8")
    p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00binary")
    _err(capsys, ["run", str(p)], r"s\.toml: not a text file")
    p.write_bytes(b"name = \"caf\xe9\"\n")
    _err(capsys, ["run", str(p)], r"s\.toml: not UTF-8 text \(byte 0xe9 at offset 11\)")


@pytest.mark.parametrize("subs, pattern", [
    ({'hs = "10ft"': 'hs = "1e-20m"'}, r"\[truth\.sea\] hs: out of range: '1e-20m' .* ≥ 0\.01"),
    ({'mode = "steady"': 'mode = "steady"\nsea_variant = "bogus"'},
     r"\[filter\] sea_variant: unknown value 'bogus'; choose one of: peak-match, listing"),
    ({'mode = "steady"': 'mode = "steady"\nstates = ["x1"]'}, r"\[filter\] states: reduced-state prediction is not"),
    ({'roll = "2e-4rad^2"': 'roll = "1e-20rad^2"'}, r"\[sensors\.noise\] roll: out of range: .*≥ 1e-12"),
    ({'heading = "45deg"': 'heading = "45deg"\ncomponents = 100000'},
     r"\[truth\.sea\] components: out of range: 100000 .* ≤ 4000"),
    ({'duration = "3600s"': 'duration = "200000s"'}, r"\[truth\] duration: out of range: .* ≤ 86400"),
    ({'horizons = ["2s", "5s", "10s"]': 'horizons = ["0.001s", "5s"]'},
     r"\[predictor\] horizons: 0\.001 s is not a whole multiple of the sensor period 0\.1 s"),
    ({'horizons = ["2s", "5s", "10s"]': 'horizons = ["2.05s", "5s"]'}, r"2\.05 s is not a whole multiple"),
    ({'horizons = ["2s", "5s", "10s"]': 'horizons = ["2s", "2000ms"]'},
     r"\[predictor\] horizons: 2 s and 2 s are the same horizon"),
    ({'fan_t0 = "40s"': 'fan_t0 = "3500s"'}, r"\[predictor\] fan_t0: 3500 s after the scoring start .* past the end"),
    ({'name = "dd963_sry_ss5_model"': 'name = ".."'}, r"\] ?name: expected a file-name-safe name|: name: expected"),
    ({'roll = "5.10"': 'roll = "s/../../../escaped"'},
     r"\[report_figures\.prediction\] roll: expected a figure number such as '4\.4'"),
])
def test_bad_scenario_is_one_line_naming_file_and_key(capsys, tmp_path, monkeypatch, subs, pattern):
    p = tmp_path / "bad.toml"
    p.write_text(_scn_text(**subs))
    monkeypatch.chdir(tmp_path)
    line = _err(capsys, ["run", str(p)], pattern)
    assert str(p) in line  # the file is named
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bad.toml"]  # nothing escaped or written


def test_implausible_bare_numbers_warn(caplog, tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(_scn_text(**{'speed = "15.5ft/s"': "speed = 25", 'hs = "10ft"': "hs = 20"}))
    with caplog.at_level(logging.WARNING, logger="shipcast.testbench.scenario.schema"):
        s = load_scenario(p)
    assert s.truth.speed_m_s == 25.0  # SI, as documented
    text = caplog.text
    assert "[truth] speed = 25 is taken as 25 m/s" in text and "48.6 kn" in text
    assert "[truth.sea] hs = 20 is taken as 20 m" in text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="shipcast.testbench.scenario.schema"):
        load_scenario(default_scenario_path())  # units everywhere: no warning
    assert caplog.text == ""


# ------------------------------------------------------------------ help (item 12)
def test_version_and_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and re.match(r"shipcast \S+", capsys.readouterr().out)
    from shipcast.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        text = p.format_help()
        assert p.description and p.description.strip(), name
        assert "``" not in text and ":func:" not in text, name
        has_default = any(a.default not in (None, False, "==SUPPRESS==") and a.option_strings
                          for a in p._actions if a.dest != "help")
        assert ("default" in text) or not has_default, name  # defaults are shown
    assert "``" not in parser.format_help()
    predict = sub.choices["predict"].format_help()
    assert '"horizon_s"' in predict and '"tau_s"' in predict  # the --json schema is in the help


def test_empty_description_prints_no_header():
    from types import SimpleNamespace

    from shipcast.cli.runs.run import _table

    scn = load_scenario(default_scenario_path())
    from dataclasses import replace

    r = SimpleNamespace(scenario=replace(scn, description=""), scores=None, partial=False, dofs=scn.vessel.dofs,
                        meta={})
    assert _table(r).splitlines()[0] == "scenario dd963_sry_ss5_model"


def test_filter_prints_parameters_in_the_users_units(capsys):
    assert main(["filter"]) == 0
    out = capsys.readouterr().out
    assert "parameters speed 15.5 ft/s (4.724 m/s), heading 45 deg, Hs 10 ft (3.048 m), wm 0.72 rad/s" in out
    assert "{" not in out.splitlines()[1]  # not a raw dict
