"""rerun recordings and PNG figures from a Result-like object; the recording is opened and checked."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from shipcast.testbench.scenario.schema import load_scenario, default_scenario_path
from shipcast.viz import figures, recording


@pytest.fixture(scope="module")
def fake_result():
    """A Result-shaped object with synthetic signals (no truth or filter involved)."""
    scn = load_scenario(default_scenario_path())
    t = np.arange(0, 200, 0.1)
    arrays = {"t": t, "truth.eta": 0.5 * np.sin(0.7 * t), "nis": np.ones_like(t)}
    extra = {"curve.tau": np.linspace(0, 30, 31)}
    for i, dof in enumerate(scn.vessel.dofs):
        y = np.sin(0.5 * t + i)
        arrays[f"truth.{dof}"] = y
        arrays[f"meas.{dof}"] = y + 0.1 * np.cos(7 * t)
        arrays[f"est.{dof}"] = y + 0.02
        arrays[f"sigma.{dof}"] = np.full_like(t, 0.05)
        for tau in scn.predictor.horizons_s:
            p = np.full_like(t, np.nan)
            p[int(tau * 10):] = y[int(tau * 10):] + 0.1
            arrays[f"pred.{dof}.{tau:g}s"] = p
            arrays[f"pred_sigma.{dof}.{tau:g}s"] = np.full_like(t, 0.1)
        extra[f"curve.empirical.{dof}"] = 1 - np.exp(-extra["curve.tau"] / 8)
        extra[f"curve.theory.{dof}"] = 1 - np.exp(-extra["curve.tau"] / 8.5)
    ft = np.arange(140, 200, 0.1)
    extra["fan.t"] = ft
    for dof in scn.vessel.dofs:
        extra[f"fan.{dof}.mean"] = np.sin(0.5 * ft) * np.exp(-(ft - 140) / 20)
        extra[f"fan.{dof}.sigma"] = 1 - np.exp(-(ft - 140) / 10)
    extra["pose.t"] = t[::10]
    extra["pose.pos"] = np.stack([0 * t[::10], 0 * t[::10], 0.5 * np.sin(0.7 * t[::10])], 1)
    roll = 0.1 * np.sin(0.5 * t[::10])
    extra["pose.quat"] = np.stack([np.cos(roll / 2), np.sin(roll / 2), 0 * roll, 0 * roll], 1)
    return SimpleNamespace(scenario=scn, arrays=arrays, extra=extra, dofs=scn.vessel.dofs,
                           horizons=scn.predictor.horizons_s)


def test_recording_has_the_entities_and_sample_counts(fake_result, tmp_path):
    rrc = pytest.importorskip("rerun.chunk")
    path = recording.write_recording(fake_result, tmp_path / "run.rrd", max_frames=50)
    assert path.exists() and not list(tmp_path.glob(".*tmp"))
    rows: dict[str, int] = {}
    static: set[str] = set()
    for ch in rrc.RrdReader(path).stream():
        if ch.is_static:
            static.add(ch.entity_path)
        else:
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    n = len(fake_result.arrays["t"])
    for dof in fake_result.dofs:
        assert rows[f"/truth/{dof}"] == n
        assert rows[f"/meas/{dof}"] == n
        assert rows[f"/est/{dof}"] == n
        assert rows[f"/est_sigma/{dof}/upper"] == n
        # predictions exist from t = τ on: n − τ/dt samples
        assert rows[f"/pred/{dof}/5s"] == n - 50
        assert rows[f"/pred/{dof}/5s_upper"] == n - 50
        assert rows[f"/fan/{dof}/mean"] == len(fake_result.extra["fan.t"])
        assert rows[f"/fan/{dof}/lower"] == len(fake_result.extra["fan.t"])
    assert "/world/hull" in static  # the mesh geometry
    assert rows["/world/hull"] == 50  # one pose per frame (200 poses capped to 50 frames)
    assert rows["/world/sea"] == 50  # one sea surface per frame


def test_figures_are_written(fake_result, tmp_path):
    paths = figures.write_figures(fake_result, tmp_path)
    names = sorted(p.name for p in paths)
    # the scenario tags its figures with the report's numbers
    assert "fig4.4_roll_estimate.png" in names
    assert "fig5.10_roll_prediction.png" in names
    assert "prediction_error_vs_horizon.png" in names
    for p in paths:
        assert p.stat().st_size > 5000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*"))


def test_box_hull_mesh_is_closed():
    V, F = recording.box_hull_mesh(length=160.0, beam=17.0, draft=5.5)
    # closed surface: every edge is shared by exactly two triangles
    edges = {}
    for tri in F:
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            e = tuple(sorted((int(a), int(b))))
            edges[e] = edges.get(e, 0) + 1
    assert set(edges.values()) == {2}
    assert V[:, 0].max() - V[:, 0].min() == pytest.approx(160.0)
    assert math.isclose(V[:, 1].max() * 2, 17.0)
