"""The Vessel seam (shipcast.vessel): the runner asks a vessel object, never a name.

* a vessel kind defined here, in the test, registered by name, runs through ``run_scenario`` with no edit
  to the runner (the gymnasium-style registry);
* ``[vessel] file = "PATH"`` (relative to the scenario file) loads a database vessel end to end;
* a vessel's refusal becomes the scenario's error naming the file and the key;
* no vessel name is compared anywhere in the runner or the truth adapter (a source check).
"""

from __future__ import annotations

import re
import shutil
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from shipcast import models
from shipcast.estimation import simulate_sampled
from shipcast.testbench.run import runner
from shipcast.testbench.scenario.schema import ScenarioError, load_scenario, scenario_from_dict, scenarios_dir
from shipcast.truth.record import TruthData
from shipcast.vessel import DesignPoint, Vessel, VesselError, register
from shipcast.vessel.registry import _REGISTRY

SRC = Path(runner.__file__).parents[1]  # shipcast/testbench


class LinearTwin:
    """A vessel kind of this test: the report's sway-roll-yaw model scaled in height, whose 'truth' is
    exact samples of its own model (no MuJoCo) — enough to show the runner needs nothing else."""

    name = "linear-twin"
    groups = ("sway-roll-yaw",)

    def describe(self) -> dict:
        return {"name": self.name, "kind": "test vessel", "groups": list(self.groups)}

    def check(self, config, design: DesignPoint | None, *, engine: str = "mujoco") -> None:
        if config.group not in self.groups:
            raise VesselError("vessel.group", f"{config.group!r} is not modelled; supported: sway-roll-yaw")
        if config.speed > 10.0:
            raise VesselError("truth.speed", f"{config.speed:g} m/s is faster than this twin goes (10 m/s)")

    def filter_model(self, group, *, speed_m_s, heading_rad, hs_m, wm_rad_s, sea_variant=None, deck_point=None,
                     design=None):
        return models.build_model(group, speed=speed_m_s, heading=heading_rad, hs=hs_m, wm=wm_rad_s)

    def truth_model(self, config):
        return self.filter_model(config.group, speed_m_s=config.speed, heading_rad=config.heading,
                                 hs_m=config.sea.hs, wm_rad_s=config.sea.wm)

    def simulate(self, config, rng, *, progress=None):
        model = self.truth_model(config)
        s = config.sensors
        n = int(round(config.duration / s.dt))
        rec = simulate_sampled(model, dt=s.dt, n_steps=n, rng=rng, measured=list(s.channels),
                               V=dict(s.noise_intensity))
        return TruthData(t=rec.t, truth={nm: rec.y[:, i] for i, nm in enumerate(model.output_names)},
                         meas={c: rec.z[:, i] for i, c in enumerate(s.channels)}, states=rec.x,
                         state_names=model.state_names, info={"engine": "linear twin", "model_meta": dict(model.meta)})


@pytest.fixture
def twin():
    register("linear-twin", LinearTwin, replace=True)
    yield
    _REGISTRY.pop("linear-twin", None)


def _data(name: str) -> dict:
    return tomllib.loads((scenarios_dir() / f"{name}.toml").read_text())


def test_a_vessel_defined_in_the_test_runs_through_the_runner(twin):
    assert isinstance(LinearTwin(), Vessel)
    d = _data("dd963_sry_ss5_model")
    d["vessel"]["name"] = "linear-twin"
    d["truth"]["duration"] = "400s"
    scn = scenario_from_dict(d, source="twin.toml")
    r = runner.run_scenario(scn)  # engine "mujoco": the vessel's own simulate()
    assert r.meta["vessel"]["name"] == "linear-twin" and r.meta["truth_info"]["engine"] == "linear twin"
    # its truth is the filter's own model, so the filter's σ is honest: error/σ = 1 within sampling error
    # (400 s - 100 s skip of 0.1 s samples, error correlation ~10 s: ~30 independent samples, SE ~ 13 %)
    for dof in ("sway", "roll", "yaw"):
        assert 0.6 < r.scores.to_dict()["estimation"][dof]["ratio"] < 1.4, (dof, r.scores.to_dict()["estimation"][dof])
    d["truth"]["speed"] = "15m/s"
    with pytest.raises(ScenarioError, match=r"twin\.toml: \[truth\] speed: 15 m/s is faster"):
        runner.run_scenario(scenario_from_dict(d, source="twin.toml"))


@pytest.mark.slow
def test_vessel_file_relative_to_the_scenario_runs_a_database_end_to_end(tmp_path, monkeypatch):
    # the two vessels ("myship" from the file, "s175" by name) are two cache entries; both are fitted here,
    # in one process, so the bit-for-bit comparison below does not depend on which process (with which BLAS
    # threading) filled a shared ~/.cache entry earlier (the radiation fit's states are then equal only to
    # round-off: motions ~2e-12 relative)
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "cache"))
    shutil.copy(Path(models.__file__).parents[3] / "models" / "s175" / "s175.mat", tmp_path / "myship.mat")
    d = _data("s175_hp_jonswap")
    del d["vessel"]["name"]
    d["vessel"]["file"] = "myship.mat"
    d["truth"]["duration"] = "400s"
    src = tmp_path / "mine.toml"
    scn = scenario_from_dict(d, source=str(src))
    assert scn.vessel.file == "myship.mat" and scn.vessel.name == "myship"
    r = runner.run_scenario(scn)
    assert r.meta["vessel"]["source"] == "myship.mat" and len(r.meta["vessel"]["sha256"]) == 64
    assert r.meta["truth_info"]["vessel"] == "myship"
    ref = runner.run_scenario(replace(load_scenario("s175_hp_jonswap"), truth=scn.truth))  # same file by name
    np.testing.assert_array_equal(r.series("truth", "heave"), ref.series("truth", "heave"))
    np.testing.assert_array_equal(r.series("est", "pitch"), ref.series("est", "pitch"))
    d["vessel"]["file"] = "nope.mat"
    with pytest.raises(ScenarioError, match=r"mine\.toml: \[vessel\] file: .*nope\.mat: vessel file not found"):
        runner.run_scenario(scenario_from_dict(d, source=str(src)))


def test_unknown_vessel_name_is_refused_naming_the_known_ones():
    d = _data("dd963_sry_ss5_model")
    d["vessel"]["name"] = "titanic"
    with pytest.raises(ScenarioError, match=r"x\.toml: \[vessel\] name: unknown value 'titanic'; choose one of: "
                                            r"dd963, s175"):
        scenario_from_dict(d, source="x.toml")


def test_no_vessel_name_is_compared_in_the_runner():
    pat = re.compile(r"""(vessel\.name|\.name)\s*(==|!=|\bin\b)\s*['"(]|['"](dd963|s175)['"]\s*(==|!=)""")
    for f in ("run/runner.py", "scenario/truth_adapter.py", "run/drive.py", "run/setup.py", "run/pipeline.py"):
        text = (SRC / f).read_text()
        assert not pat.search(text), f
        assert '"s175"' not in text and "'s175'" not in text, f
