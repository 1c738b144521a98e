"""Run figures (issue 11, item 11): visible ±σ bands, legends off the data, conditions in the title, lengths in
the vessel's display unit (feet for the DD-963, like the CLI), PNGs 0644."""

import math
import stat
from types import SimpleNamespace

import numpy as np
import pytest

from shipcast.fs import default_file_mode
from shipcast.testbench.scenario.schema import default_scenario_path, load_scenario
from shipcast.units import FT
from shipcast.viz import figures

matplotlib = pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def result():
    scn = load_scenario(default_scenario_path())  # DD-963 sway-roll-yaw, U = 15.5 ft/s, 45°, Hs = 10 ft
    t = np.arange(0, 200, 0.1)
    a = {"t": t}
    extra = {"fan.t": np.arange(140, 200, 0.1)}
    for i, dof in enumerate(scn.vessel.dofs):
        y = np.sin(0.5 * t + i)
        a[f"truth.{dof}"], a[f"est.{dof}"], a[f"sigma.{dof}"] = y, y + 0.02, np.full_like(t, 0.05)
        extra[f"fan.{dof}.mean"] = np.zeros_like(extra["fan.t"])
        extra[f"fan.{dof}.sigma"] = np.full_like(extra["fan.t"], 0.2)
    return SimpleNamespace(scenario=scn, arrays=a, extra=extra, dofs=scn.vessel.dofs)


def test_figures_show_conditions_units_band_and_an_outside_legend(result, tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    seen = []
    real_close = plt.close

    def keep(fig):  # look at each figure before it is closed
        seen.append(fig)

    monkeypatch.setattr(plt, "close", keep)
    paths = figures.estimate_figures(result, tmp_path) + figures.prediction_figures(result, tmp_path)
    assert paths and len(seen) == len(paths)
    for p in paths:
        assert stat.S_IMODE(p.stat().st_mode) == default_file_mode()
    for fig in seen:
        ax = fig.axes[0]
        title = ax.get_title()
        assert "U = 15.5 ft/s" in title and "φ = 45°" in title and "Hs = 10 ft" in title, title
        # the legend lies right of the axes: its left edge is past the axes' right edge
        fig.canvas.draw()
        leg = ax.get_legend().get_window_extent()
        assert leg.x0 >= ax.get_window_extent().x1
        bands = [c for c in ax.collections if c.get_label().startswith(("estimate ±", "± σ"))]
        assert bands and all(b.get_alpha() >= 0.25 for b in bands)
        real_close(fig)
    # sway is plotted in feet for the DD-963: the σ band of 0.05 m is 0.164 ft wide on each side
    sway = next(f for f in paths if "sway_estimate" in f.name)
    assert sway.exists()
    assert figures._scale("sway", result) == (pytest.approx(1 / FT), "ft")
    assert figures._scale("roll", result) == (pytest.approx(180 / math.pi), "deg")


def test_other_vessels_plot_in_metres(result):
    from shipcast.vessel import get_vessel

    scn = result.scenario
    s175 = SimpleNamespace(scenario=scn, truth=scn.truth, meta={"vessel": get_vessel("s175").describe()})
    assert figures._scale("heave", s175) == (1.0, "m")
    assert "Hs = 3.05 m" in figures.conditions(s175)
