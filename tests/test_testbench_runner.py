"""The runner end to end: scenario → truth adapter → MuJoCo truth → filter → predictor → scores → files.

* the adapter maps every scenario field the truth needs (sea, swell, changes, physics switches, sensors);
* ``shipcast run`` on a short MuJoCo case writes summary.json (scores, scenario as run, seed, versions,
  config hash), timeseries.npz (only documented names), PNGs, a .rrd and an MP4;
* Ctrl-C in the filter stage leaves a readable partial result that says so (runner and CLI);
* a TruthData can be reused to score a second filter design on the same record (the mismatch gate's pairing).
"""

import json
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from shipcast.testbench.run import runner
from shipcast.testbench.run.result import undocumented_names
from shipcast.testbench.scenario.schema import ScenarioError, load_scenario, scenario_from_dict, scenarios_dir
from shipcast.testbench.scenario.truth_adapter import truth_config
from shipcast.io.results import read_summary, read_timeseries
from shipcast.units import FT


def _short(name: str, duration: float):
    s = load_scenario(name)
    return replace(s, truth=replace(s.truth, duration_s=duration))


def test_truth_config_of_the_default_scenario():
    from shipcast.truth import Fidelity, Physics

    cfg = truth_config(load_scenario("dd963_sry_ss5_model"))
    assert cfg.group == "sway-roll-yaw" and cfg.fidelity is Fidelity.MODEL_CONSISTENT
    assert cfg.speed == pytest.approx(15.5 * FT, rel=1e-12)
    assert cfg.heading == pytest.approx(math.radians(45), rel=1e-12)
    assert cfg.sea.hs == pytest.approx(10 * FT, rel=1e-12) and cfg.sea.wm == pytest.approx(0.72, rel=1e-12)
    assert cfg.dt == 0.01 and cfg.duration == 3600.0 and cfg.physics == Physics.linear()
    assert cfg.sensors.channels == ("sway", "roll", "yaw") and cfg.sensors.dt == pytest.approx(0.1)
    assert cfg.sensors.noise_intensity["sway"] == pytest.approx(0.1 * FT**2, rel=1e-12)  # report V, ft² → m²
    assert cfg.sensors.deck_point is None and cfg.sensor_stride() == 10


def test_truth_config_maps_swell_spreading_changes_and_dropouts():
    cfg = truth_config(load_scenario("dd963_sry_shortcrested_swell"))
    sea = cfg.sea
    assert cfg.fidelity.value == "realistic-sea" and sea.spectrum == "two-peak" and sea.spreading_s == 4
    assert sea.swell_hs == pytest.approx(6 * FT) and sea.swell_wm == pytest.approx(0.40)
    assert sea.swell_heading == pytest.approx(math.radians(80)) and sea.n_components == 256
    (ch,) = sea.changes  # at 900 s, ramp 300 s, to Hs 12 ft, wm 0.62 rad/s
    assert (ch.t_start, ch.t_end) == (900.0, 1200.0)
    assert ch.hs == pytest.approx(12 * FT) and ch.wm == pytest.approx(0.62)
    assert cfg.sensors.dropout_probability == 0.01


def test_deck_point_goes_to_the_sensors():
    cfg = truth_config(load_scenario("dd963_hp_ss5_model"))
    assert cfg.sensors.deck_point == pytest.approx((-190 * FT, 0.0, 20 * FT))


def _physics_dict(**truth):
    d = tomllib.loads((scenarios_dir() / "dd963_sry_ss5_physics.toml").read_text())
    d["truth"].update(truth)
    return d


def test_keep_approximations_become_physics_switches():
    s = scenario_from_dict(_physics_dict(keep_approximations=["quadratic_roll_damping"]), source="k.toml")
    ph = truth_config(s).physics
    assert ph.quadratic_roll_damping is False
    assert ph.exact_spectrum and ph.force_at_wave_frequency and ph.nonlinear_rigid_body


def test_unknown_approximation_names_file_and_key():
    s = scenario_from_dict(_physics_dict(keep_approximations=["small_angles"]), source="k.toml")
    with pytest.raises(ScenarioError, match=r"k\.toml: \[truth\] keep_approximations: unknown approximation "
                                            r"'small_angles'"):
        truth_config(s)


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``shipcast run`` on the heave-pitch case shortened to 300 s, with every output."""
    from shipcast.cli import main

    out = tmp_path_factory.mktemp("run")
    src = (scenarios_dir() / "dd963_hp_ss5_model.toml").read_text().replace('duration = "3600s"',
                                                                               'duration = "300s"')
    scn_path = out / "hp_short.toml"
    scn_path.write_text(src.replace('name = "dd963_hp_ss5_model"', 'name = "hp_short"'))
    argv = ["run", str(scn_path), "--out", str(out / "res"), "--rerun", str(out / "res" / "run.rrd"),
            "--video", str(out / "res" / "run.mp4"), "--video-seconds", "3", "--json"]
    return main(argv), out / "res"


@pytest.mark.slow
def test_cli_writes_summary_timeseries_figures_recording_video(cli_run, capsys):
    status, res = cli_run
    assert status == 0
    s = read_summary(res)
    assert s["partial"] is False and s["scenario"] == "hp_short"
    assert len(s["config_hash"]) == 16 and s["meta"]["seed"] == 1963
    assert s["meta"]["versions"]["mujoco"] != "not installed" and s["meta"]["engine"] == "mujoco"
    assert s["scenario_as_run"]["truth"]["duration_s"] == 300.0
    for sect in ("estimation", "prediction", "horizon_s", "consistency", "deck"):
        assert sect in s["scores"]
    ts = read_timeseries(res)
    assert undocumented_names(ts) == []
    n = 3000  # 300 s at the 0.1 s sensor period
    assert ts["t"].shape == (n,) and np.allclose(np.diff(ts["t"]), 0.1)
    for name in ("truth.heave", "meas.pitch", "est.heave", "sigma.pitch", "pred.heave.5s", "truth.deck.vertical",
                 "nees", "nis"):
        assert ts[name].shape == (n,), name
    # a τ-ahead prediction exists only from t = τ on; before that it is NaN
    assert np.isnan(ts["pred.heave.5s"][:50]).all() and np.isfinite(ts["pred.heave.5s"][50:]).all()
    assert ts["pose.qpos"].shape == (n, 7)
    pngs = sorted(p.name for p in res.glob("*.png"))
    assert "fig4.1_heave_estimate.png" in pngs and "fig5.8_heave_prediction.png" in pngs
    assert "prediction_error_vs_horizon.png" in pngs
    assert (res / "run.rrd").stat().st_size > 10_000 and (res / "run.mp4").stat().st_size > 1_000


def test_video_shows_the_hull_moving(cli_run):
    imageio = pytest.importorskip("imageio.v2")
    _, res = cli_run
    with imageio.get_reader(res / "run.mp4", format="FFMPEG") as rd:
        frames = np.stack([f for f in rd]).astype(int)
    assert len(frames) == 31  # 3 s of sea time at the 10 Hz pose rate, both ends included
    assert frames.std() > 10  # not blank
    diff = np.abs(frames[-1] - frames[0]).sum(axis=2)
    assert (diff > 30).mean() > 1e-3  # the hull moved between the first and the last frame


def test_ctrl_c_in_the_filter_leaves_a_partial_result():
    scn = _short("dd963_sry_ss5_model", 600.0)

    def progress(stage, done, total):
        if stage == "filter" and done >= 2048:
            raise KeyboardInterrupt

    with pytest.raises(runner.Interrupted) as info:
        runner.run_scenario(scn, engine="linear", progress=progress, chunk=2048)
    r = info.value.result
    assert r.partial and "filter stage" in r.partial_reason and "2048 samples" in r.partial_reason
    assert {len(v) for k, v in r.store.items() if k.on_t} == {2048}


def test_cli_ctrl_c_writes_partial_files(tmp_path, monkeypatch):
    from shipcast.cli import main
    from shipcast.cli.runs import run as cli_run_mod

    class Bar:
        def __call__(self, stage, done, total):
            if stage == "filter" and done >= 4096:
                raise KeyboardInterrupt

        def close(self):
            pass

    monkeypatch.setattr(cli_run_mod, "ProgressReporter", Bar)
    out = tmp_path / "res"
    status = main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "1000s", "--out", str(out)])
    assert status == 130
    s = json.loads((out / "summary.json").read_text())
    assert s["partial"] is True and "Ctrl-C" in s["partial_reason"]
    ts = read_timeseries(out)
    assert bool(ts["partial"]) and ts["t"].shape == (4096,)


def test_reusing_a_truth_scores_another_design_on_the_same_record():
    scn = _short("dd963_sry_wm_mismatch", 400.0)
    a = runner.run_scenario(scn, engine="linear")
    matched = replace(scn, filter=replace(scn.filter, design=replace(scn.filter.design, wm_rad_s=0.52)))
    b = runner.run_scenario(matched, engine="linear", truth=a.truth_data)
    np.testing.assert_array_equal(a.series("truth", "roll"), b.series("truth", "roll"))
    np.testing.assert_array_equal(a.series("meas", "roll"), b.series("meas", "roll"))
    assert not np.array_equal(a.series("est", "roll"), b.series("est", "roll"))
