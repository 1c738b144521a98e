"""Typed series keys inside the testbench, file names only at the io edge (issue 10, last item)."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import shipcast.testbench as testbench_pkg
from shipcast.io.results import read_timeseries, result_summary, write_result_timeseries
from shipcast.io.series_names import named_series, parse_series_name, series_name, series_names
from shipcast.testbench.run import runner
from shipcast.testbench.run.result import TIMESERIES_PATTERNS, undocumented_names
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.testbench.run.series import SeriesKey

#: one example name per array a run may write (hand-written from the table in shipcast.testbench.run.result);
#: the test below checks that every pattern of TIMESERIES_PATTERNS has at least one
EXAMPLES = (
    "t", "truth.heave", "truth.eta", "truth.deck.vertical", "truth.deck.lateral", "meas.roll", "meas.roll.vel",
    "meas.pitch.acc", "est.yaw", "sigma.sway", "est.deck.vertical", "sigma.deck.lateral", "est.deck.vertical.vel",
    "pred.roll.2s", "pred.heave.0.5s", "pred_sigma.deck.vertical.5s", "pred_sigma.yaw.12.5s", "pred.pitch.10s",
    "nis", "nis_dof", "nees", "curve.tau", "curve.empirical.roll", "curve.theory.deck.vertical", "fan.t", "fan.t0",
    "fan.roll.mean", "fan.deck.vertical.sigma", "fan.heave.truth", "fan.pitch.perfect_mean", "fan.yaw.perfect_sigma",
    "pose.t", "pose.pos", "pose.quat", "pose.qpos", "hull.vertices", "hull.faces", "components.omega",
    "components.omega_e", "components.amplitude", "components.phase", "components.heading", "sea.wm", "sea.hs.sigma",
    "sea.heading", "sea.fit_segments", "integrity", "integrity.nis_window", "innovation_ratio.roll",
)
#: names of a result set that are not series (the partial flag and the provenance)
NOT_SERIES = ("partial", "config_hash", "seed")


def test_every_pattern_has_an_example_and_every_example_is_documented():
    assert undocumented_names(EXAMPLES) == []
    for pat in TIMESERIES_PATTERNS:
        rx = re.compile(pat)
        assert any(rx.fullmatch(n) for n in EXAMPLES + NOT_SERIES), f"no example of pattern {pat!r}"


@pytest.mark.parametrize("name", EXAMPLES)
def test_names_to_keys_to_names_is_the_identity(name):
    key = parse_series_name(name)
    assert isinstance(key, SeriesKey)
    assert series_name(key) == name
    assert parse_series_name(series_name(key)) == key


def test_parsed_keys_are_typed():
    assert parse_series_name("pred_sigma.deck.vertical.5s") == SeriesKey("pred_sigma", "deck.vertical", horizon_s=5.0)
    assert parse_series_name("pred.heave.0.5s") == SeriesKey("pred", "heave", horizon_s=0.5)
    assert parse_series_name("fan.deck.vertical.sigma") == SeriesKey("fan", "deck.vertical", part="sigma")
    assert parse_series_name("curve.empirical.roll") == SeriesKey("curve_empirical", "roll")
    assert parse_series_name("meas.roll.vel") == SeriesKey("meas", "roll.vel")
    assert parse_series_name("nis") == SeriesKey("estimator", "nis")
    assert parse_series_name("pose.qpos") == SeriesKey("truth_aux", "pose.qpos")
    assert not SeriesKey("fan", "roll", part="mean").on_t and SeriesKey("pred", "roll", horizon_s=2).on_t


@pytest.mark.parametrize("args, match", [
    (("bogus", "roll"), "kind 'bogus' is not one of"),
    (("pred", "roll"), r"kind 'pred': horizon_s must be a number in s, got None"),
    (("est", "roll", 2.0), "kind 'est' takes no horizon_s"),
    (("truth",), "kind 'truth' needs a name"),
    (("t", "roll"), "kind 't' takes no name"),
    (("pred", "roll", float("nan")), r"kind 'pred': horizon_s must be finite, got nan s"),
    (("pred", "roll", -1.0), r"kind 'pred': horizon_s must be ≥ 0 s, got -1\.0"),
    (("fan", "roll"), "a fan's part must be one of"),
])
def test_bad_keys_are_refused_with_the_field_and_the_value(args, match):
    with pytest.raises(ValueError, match=match):
        SeriesKey(*args)


@pytest.mark.parametrize("name", NOT_SERIES + ("",))
def test_reserved_names_are_not_series(name):
    with pytest.raises(ValueError, match="is not the name of a series"):
        parse_series_name(name)


def test_two_keys_with_one_name_are_refused():
    with pytest.raises(ValueError, match="would both be written as 'nees'"):
        series_names([SeriesKey("nees"), SeriesKey("estimator", "nees")])


#: the kinds whose file names start with ``<kind>.``
_KINDS = "truth|meas|est|sigma|pred|pred_sigma|curve|fan|pose|hull|components"
#: a series name made from parts: ``f"pred.{o}.{lab}"``, ``"truth." + dof``
_BUILT = re.compile(rf"""f["']({_KINDS})\.[\w.]*\{{|["']({_KINDS})\.["']\s*\+""")
_LITERAL = re.compile(r"""["']([A-Za-z_][\w.]*)["']""")
#: names the estimator gives its own extras (the protocol's ``Estimate.extras``), looked up by those names
_ESTIMATORS_OWN = re.compile(r"nis|nis_dof|sea\..*|integrity(\..*)?|innovation_ratio\..*")


def test_testbench_builds_no_series_names():
    """No module of shipcast.testbench builds or spells a series' file name (an f-string, a concatenation, or a
    literal that is one of TIMESERIES_PATTERNS): series are typed keys there, the names are made by
    shipcast.io.series_names only.  Docstrings (the tables that document the names) and comments are prose."""
    found = []
    for path in sorted(Path(testbench_pkg.__file__).parent.rglob("*.py")):
        code = re.sub(r'"""[\s\S]*?"""', '""', path.read_text(encoding="utf-8"))
        for line in code.splitlines():
            line = line.split("  #", 1)[0]
            if _BUILT.search(line):
                found.append(f"{path.relative_to(Path(testbench_pkg.__file__).parent)}: {line.strip()}")
                continue
            for lit in _LITERAL.findall(line):
                if "." in lit and not undocumented_names([lit]) and not _ESTIMATORS_OWN.fullmatch(lit):
                    found.append(f"{path.name}: {lit!r} in {line.strip()}")
    assert found == [], "series names built in testbench/:\n" + "\n".join(found)


def test_a_runs_series_round_trip_through_the_file(tmp_path):
    """A real (short, linear-engine) run: every key's name parses back to the key, the file holds exactly
    those names (all documented), and the arrays come back unchanged."""
    s = load_scenario("dd963_hp_ss5_model")
    r = runner.run_scenario(replace(s, truth=replace(s.truth, duration_s=200.0)), engine="linear")
    for key in r.store:
        assert parse_series_name(series_name(key)) == key
    write_result_timeseries(tmp_path, r, provenance={"config_hash": r.meta["config_hash"], "seed": r.meta["seed"]})
    ts = read_timeseries(tmp_path)
    names = set(series_names(r.store))
    assert set(ts) == names | set(NOT_SERIES) and undocumented_names(ts) == []
    assert result_summary(r)["arrays"] == sorted(n for n in names if parse_series_name(n).on_t) + \
        sorted(n for n in names if not parse_series_name(n).on_t)
    on_t, other = named_series(r)
    for n in names:
        np.testing.assert_array_equal(ts[n], on_t[n] if n in on_t else other[n])
    with pytest.raises(TypeError):
        on_t["t"] = np.zeros(3)  # the name view is read-only
