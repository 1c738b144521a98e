"""The on-disk series sink (io/spool.py) and the streamed timeseries.npz writer."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.io.results import read_timeseries, write_timeseries
from shipcast.io.spool import NpySpool, SpooledStore
from shipcast.testbench.run.series import TIME, SeriesKey
from shipcast.testbench.run.sink import MemorySink

ROLL = SeriesKey("truth", "roll")
POSE = SeriesKey("truth_aux", "pose.qpos")
DOF = SeriesKey("estimator", "nis_dof")


@pytest.mark.parametrize("make", [lambda p: NpySpool(p / "s", n_rows=10), lambda p: MemorySink()],
                         ids=["disk", "memory"])
def test_sinks_write_in_order_fill_gaps_and_cut_at_finish(tmp_path, make):
    s = make(tmp_path)
    s.write(TIME, 0, np.arange(4.0))
    s.write(TIME, 4, np.arange(4.0, 10.0))
    s.write(ROLL, 2, np.array([1.0, 2.0]))               # rows 0-1 are a gap: NaN
    s.write(POSE, 0, np.ones((3, 7)))
    s.write(DOF, 1, np.array([3, 4]))                      # integer gap: 0
    s.write("flags", 0, np.array([True, False]))           # the runner's own series: dropped at finish
    s.put(SeriesKey("curve_tau"), np.linspace(0, 1, 5))
    np.testing.assert_array_equal(s.read(ROLL), [np.nan, np.nan, 1.0, 2.0])
    assert s.read(DOF).dtype.kind == "i" and list(s.read(DOF)) == [0, 3, 4]
    s.rename(ROLL, SeriesKey("truth", "pitch"))
    assert ROLL not in s and s.rows(SeriesKey("truth", "pitch")) == 4
    store = s.finish(3)
    assert "flags" not in store and set(store) == {TIME, SeriesKey("truth", "pitch"), POSE, DOF,
                                                    SeriesKey("curve_tau")}
    np.testing.assert_array_equal(store[TIME], [0.0, 1.0, 2.0])
    assert store[POSE].shape == (3, 7) and store[SeriesKey("curve_tau")].shape == (5,)


@pytest.mark.parametrize("make", [lambda p: NpySpool(p / "s", n_rows=10), lambda p: MemorySink()],
                         ids=["disk", "memory"])
def test_sinks_refuse_writes_out_of_order(tmp_path, make):
    s = make(tmp_path)
    s.write(TIME, 0, np.arange(4.0))
    with pytest.raises(ValueError, match="rows from 2 written after 4 rows"):
        s.write(TIME, 2, np.arange(2.0))
    with pytest.raises(ValueError, match="needs a first \\(time\\) axis"):
        s.write(ROLL, 0, np.float64(1.0))


def test_spool_refuses_rows_of_another_shape_and_cleans_up(tmp_path):
    with NpySpool(tmp_path / "s", n_rows=4) as s:
        s.write(POSE, 0, np.zeros((2, 7)))
        with pytest.raises(ValueError, match="block rows of shape \\(6,\\), the series has \\(7,\\)"):
            s.write(POSE, 2, np.zeros((2, 6)))
    assert not (tmp_path / "s").exists()


def test_streamed_npz_of_a_spooled_store_is_the_arrays(tmp_path):
    rng = np.random.default_rng(4)
    t, roll, pose = np.arange(1000) * 0.1, rng.standard_normal(1000), rng.standard_normal((1000, 7))
    with NpySpool(tmp_path / "s", n_rows=1000) as s:
        for a in range(0, 1000, 300):
            s.write(TIME, a, t[a:a + 300])
            s.write(ROLL, a, roll[a:a + 300])
            s.write(POSE, a, pose[a:a + 300])
        store = s.finish(900)  # a partial record: the file says 900 rows
        assert isinstance(store, SpooledStore) and store.raw(ROLL).shape == (900,)
        write_timeseries(tmp_path, {"t": store.raw(TIME), "truth.roll": store.raw(ROLL)},
                         extra={"pose.qpos": store.raw(POSE), "curve.tau": np.arange(3.0)}, partial=True,
                         provenance={"config_hash": "abc", "seed": 7})
    ts = read_timeseries(tmp_path)
    np.testing.assert_array_equal(ts["t"], t[:900])
    np.testing.assert_array_equal(ts["truth.roll"], roll[:900])
    np.testing.assert_array_equal(ts["pose.qpos"], pose[:900])
    assert bool(ts["partial"]) and str(ts["config_hash"]) == "abc" and int(ts["seed"]) == 7


def test_write_timeseries_still_checks_lengths_of_spooled_series(tmp_path):
    with NpySpool(tmp_path / "s", n_rows=5) as s:
        s.write(TIME, 0, np.arange(5.0))
        s.write(ROLL, 0, np.arange(4.0))
        store = s.finish(5)
        with pytest.raises(ValueError, match="array 'truth.roll' has 4 rows, 't' has 5"):
            write_timeseries(tmp_path, {"t": store.raw(TIME), "truth.roll": store.raw(ROLL)})
