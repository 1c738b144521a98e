"""``shipcast tables --plots``: the chapter-5 curves and the pole maps are written as PNG files."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.estimation.report.tables import chapter5_curves
from shipcast.viz.prediction_figs import write_table_plots


@pytest.mark.slow
def test_write_table_plots(tmp_path):
    paths = write_table_plots(tmp_path)
    names = {p.name for p in paths}
    for fig in ("5_6", "5_7", "5_12", "5_13", "5_14", "5_15"):
        assert f"fig_{fig}.png" in names
    assert any(n.startswith("poles_table_4_5") for n in names) and any(n.startswith("poles_table_4_1") for n in names)
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind (atomic writes)


def test_chapter5_curves_behave_as_the_report_says():
    c = chapter5_curves(tmax=20.0, dtau=0.1)
    exact, mism = c["5.13"]  # roll: 0.72 predictor in a 0.52 sea is worse (report: 30-50 % shorter horizon)
    assert mism.horizon()["roll"] < exact.horizon()["roll"]
    exact, no_zero = c["5.15"]  # omitting the NMP zero degrades pitch (and heave) prediction
    assert no_zero.horizon()["pitch"] < 0.5 * exact.horizon()["pitch"]
    assert np.all(no_zero.ratio[1:] >= exact.ratio[1:] - 1e-9)
