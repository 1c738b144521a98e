"""The sweep file: axes into cases, one-line errors naming the key, the resume hash."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from shipcast.testbench.campaign import sweep as sw
from shipcast.paths import models_dir
from shipcast.testbench.campaign.sweep import SweepError, load_sweep, sweep_from_dict

REPO = Path(__file__).resolve().parents[1]
BASE = "dd963_5dof_deck_model"


def _sweep(**over):
    d = {"base": BASE, "axes": {"speed": ["10kn"], "seed": [1]}, "overrides": {"truth.duration": "200s"}}
    d.update(over)
    return d


def test_example_sweep_has_224_cases_with_the_axes_written_in():
    s = load_sweep(REPO / "bench" / "sweeps" / "operability_example.toml")
    assert len(s.cases) == 4 * 7 * 2 * 4
    # heading range 15..165 step 25: end point included (15 + 6·25 = 165)
    heads = sorted({round(math.degrees(c.heading_rad), 9) for c in s.cases})
    assert heads == [15.0, 40.0, 65.0, 90.0, 115.0, 140.0, 165.0]
    c = s.cases[-1]
    assert c.scenario.truth.speed_m_s == pytest.approx(20 * 1852 / 3600, rel=1e-15)
    assert c.scenario.truth.sea.hs_m == 4.0 and c.scenario.truth.seed == 4
    assert c.scenario.truth.duration_s == 1800.0
    # the filter's design point follows the truth (the base scenario sets no [filter.design])
    assert c.scenario.filter.design.heading_rad == c.scenario.truth.sea.heading_rad
    assert c.scenario.predictor.deck_point is not None
    assert s.weighted and sum(x.probability for x in s.seas) == pytest.approx(1.0, abs=1e-12)
    assert len({c.config_hash for c in s.cases}) == len(s.cases)
    assert s.limits.roll_rad == pytest.approx(math.radians(2.5), rel=1e-15)


def test_tp_is_converted_to_the_modal_frequency():
    s = sweep_from_dict(_sweep(axes={"sea": [{"hs": "3m", "tp": "10s"}]}))
    # Bretschneider: modal = peak frequency, ωm = 2π/Tp
    assert s.cases[0].scenario.truth.sea.wm_rad_s == pytest.approx(2 * math.pi / 10.0, rel=1e-15)
    assert not s.weighted


@pytest.mark.parametrize("data, match", [
    (_sweep(axes={"speeds": ["10kn"]}), r"axes\.speeds: unknown axis"),
    (_sweep(axes={"speed": []}), r"axes\.speed: empty axis"),
    (_sweep(axes={"seed": []}), r"axes\.seed: empty axis"),
    (_sweep(axes={"sea": []}), r"axes\.sea: empty axis"),
    (_sweep(axes={"sea": [{"hs": "2m", "wm": "0.8rad/s", "p": 0.5}, {"hs": "4m", "wm": "0.6rad/s", "p": 0.4}]}),
     r"axes\.sea: probabilities p sum to 0\.9, not 1"),
    (_sweep(axes={"sea": [{"hs": "2m", "wm": "0.8rad/s", "p": 0.5}, {"hs": "4m", "wm": "0.6rad/s"}]}),
     r"axes\.sea: a scatter diagram gives p for every sea state"),
    (_sweep(axes={"sea": [{"hs": "2m", "wm": "0.8rad/s", "tp": "8s"}]}), r"axes\.sea\[0\]: give hs and exactly one"),
    (_sweep(axes={"heading": {"from": "15deg", "to": "165deg"}}), r"axes\.heading: a range needs exactly"),
    (_sweep(axes={"speed": ["10 parsecs"]}), r"axes\.speed\[0\]: wrong unit or value"),
    (_sweep(base="no_such_scenario"), r"base: the base scenario 'no_such_scenario' does not load"),
    (_sweep(overrides={"truth.durationn": "200s"}), r"overrides: .*durationn: unknown key"),
    (_sweep(overrides={"truth.speed": "3m/s"}, axes={"speed": ["10kn"]}), r"overrides\.truth\.speed: also set by"),
    (_sweep(limits={"yaw": "3deg"}), r"limits\.yaw: unknown key"),
    (_sweep(extra=1), r"extra: unknown key"),
    (_sweep(axes={"estimator": ["mystery"]}), r"axes\.estimator\[0\]: unknown estimator 'mystery'"),
])
def test_bad_sweep_files_name_the_key(data, match):
    with pytest.raises(SweepError, match=match) as info:
        sweep_from_dict(data, source="s.toml")
    assert "\n" not in str(info.value) and str(info.value).startswith("s.toml: ")


def test_base_that_does_not_parse_is_named(tmp_path):
    (tmp_path / "bad.toml").write_text('name = "x"\n[vessel]\ngroup = "nine-dof"\n')
    (tmp_path / "s.toml").write_text('base = "bad.toml"\n')
    with pytest.raises(SweepError, match=r"s\.toml: base: the base scenario 'bad\.toml' does not load: .*bad\.toml"):
        load_sweep(tmp_path / "s.toml")


def test_hash_covers_the_vessel_data_content_and_the_version(tmp_path, monkeypatch):
    scn = sweep_from_dict(_sweep()).cases[0].scenario
    h0 = sw.case_hash(scn, estimator="report-kf")
    models = tmp_path / "models"
    shutil.copytree(models_dir() / "dd963", models / "dd963")
    monkeypatch.setenv("SHIPCAST_MODELS", str(models))
    assert sw.case_hash(scn, estimator="report-kf") == h0  # same content elsewhere: same hash
    with open(models / "dd963" / "dd963.toml", "a") as fh:
        fh.write("\n# edited\n")
    assert sw.case_hash(scn, estimator="report-kf") != h0
    monkeypatch.delenv("SHIPCAST_MODELS")
    monkeypatch.setattr(sw, "shipcast_version", lambda: "9.9.9")
    assert sw.case_hash(scn, estimator="report-kf") != h0


def test_cli_bad_sweep_file_is_one_line(tmp_path, capsys):
    from shipcast.cli import main

    p = tmp_path / "bad.toml"
    p.write_text('base = "dd963_5dof_deck_model"\n[axes]\nspeed = []\n')
    assert main(["sweep", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"shipcast sweep: error: {p}: axes.speed: empty axis: give at least one value (or leave the axis out)"


def test_estimator_axis_sets_each_cases_estimator_and_its_hash():
    s = sweep_from_dict(_sweep(axes={"seed": [1], "estimator": ["report-kf", "zero"]}))
    assert [c.scenario.estimator.kind for c in s.cases] == ["report-kf", "zero"]
    assert [c.estimator for c in s.cases] == ["report-kf", "zero"]
    assert s.cases[0].config_hash != s.cases[1].config_hash
    assert sw.estimator_version("report-kf") == sw.shipcast_version()
