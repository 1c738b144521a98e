"""summary.json / timeseries.npz writers: atomic, strict JSON, partial results readable and flagged."""

import json
import os

import numpy as np
import pytest

from shipcast.io import results as io


def test_round_trip(tmp_path):
    t = np.arange(5) * 0.1
    arrays = {"t": t, "truth.roll": np.sin(t), "est.roll": np.cos(t)}
    io.write_timeseries(tmp_path, arrays, extra={"curve.tau": np.arange(3.0)})
    back = io.read_timeseries(tmp_path)
    assert set(back) == {"t", "truth.roll", "est.roll", "curve.tau", "partial"}
    np.testing.assert_array_equal(back["truth.roll"], arrays["truth.roll"])
    assert not bool(back["partial"])
    io.write_summary(tmp_path, {"scores": {"roll": {"ratio": np.float64(1.01), "nan": float("nan")}}})
    s = io.read_summary(tmp_path)
    assert s["scores"]["roll"]["ratio"] == 1.01
    assert s["scores"]["roll"]["nan"] is None  # strict JSON: NaN -> null
    assert s["partial"] is False


def test_partial_result_says_it_is_partial(tmp_path):
    io.write_summary(tmp_path, {"scores": {}}, partial=True, reason="interrupted (Ctrl-C) at t = 12.3 s")
    io.write_timeseries(tmp_path, {"t": np.arange(3.0)}, partial=True)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["partial"] is True and "Ctrl-C" in s["partial_reason"]
    assert bool(io.read_timeseries(tmp_path)["partial"])


def test_interrupted_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    io.write_summary(tmp_path, {"version": 1})
    real_replace = os.replace

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(io.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        io.write_summary(tmp_path, {"version": 2})
    monkeypatch.setattr(io.os, "replace", real_replace)
    assert io.read_summary(tmp_path)["version"] == 1  # the reader still sees the complete old file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_bad_arrays_are_named(tmp_path):
    with pytest.raises(ValueError, match="must include the time vector 't'"):
        io.write_timeseries(tmp_path, {"x": np.zeros(3)})
    with pytest.raises(ValueError, match=r"array 'truth.roll' has 2 rows, 't' has 3"):
        io.write_timeseries(tmp_path, {"t": np.zeros(3), "truth.roll": np.zeros(2)})
    with pytest.raises(ValueError, match="'partial' is a reserved name"):
        io.write_timeseries(tmp_path, {"t": np.zeros(3), "partial": np.zeros(3)})
    with pytest.raises(ValueError, match="collides"):
        io.write_timeseries(tmp_path, {"t": np.zeros(3)}, extra={"t": np.zeros(1)})
