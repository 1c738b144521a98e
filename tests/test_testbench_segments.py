"""A run in segments: the same series and scores as one segment, and memory that does not grow with the
record (issue 11, bounded memory)."""

from __future__ import annotations

import gc
import tracemalloc

import numpy as np
import pytest

from shipcast.io.results import read_timeseries, write_result_timeseries
from shipcast.io.series_names import named_series
from shipcast.io.spool import NpySpool
from shipcast.testbench.run.setup import resolve_vessel
from shipcast.testbench.run.runner import Interrupted, run_scenario
from shipcast.testbench.scenario.overrides import with_overrides
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.testbench.run.sink import MemorySink
from shipcast.testbench.scenario.truth_adapter import truth_config

#: the DD-963 truth's shortest segment: one chunk of its stepping loop, 8200 steps of 0.01 s = 82 s = 820
#: samples at the 0.1 s sensor period; a filter block of 205 samples divides it, so a segmented run and a
#: one-segment run filter the same blocks
SEG_SAMPLES, CHUNK = 820, 205


def _scn(n_segments: int):
    return with_overrides(load_scenario("dd963_hp_ss5_physics"), duration=f"{82 * n_segments}s")


def _segments(scn):
    vessel = resolve_vessel(scn)
    return list(vessel.simulate_segments(truth_config(scn), np.random.default_rng(scn.truth.seed), segment_s=1.0))


def _flat(d, path=""):
    if isinstance(d, dict):
        return {k: v for key, val in d.items() for k, v in _flat(val, f"{path}/{key}").items()}
    return {path: float(d)} if isinstance(d, (int, float)) and not isinstance(d, bool) else {}


@pytest.fixture(scope="module")
def pair():
    scn = _scn(4)
    return run_scenario(scn, chunk=CHUNK), run_scenario(scn, chunk=CHUNK, segment_s=1.0)


def test_segmented_run_gives_the_one_segment_runs_series_and_scores(pair):
    whole, seg = pair
    assert whole.meta["segments"] == 1 and seg.meta["segments"] == 4
    assert whole.truth_data is not None and seg.truth_data is None  # a segmented run keeps no whole record
    assert set(whole.store) == set(seg.store)
    # the truth is the same bits (tests/test_truth_segments.py), the estimator sees the same blocks, so every
    # series is the same bits; only the error curve's sums are added in another order (rounding, ≤ 1e-12)
    for key in whole.store:
        a, b = np.asarray(whole.store[key]), np.asarray(seg.store[key])
        if key.kind in ("curve_empirical",):
            np.testing.assert_allclose(b, a, rtol=1e-12, err_msg=str(key))
        else:
            np.testing.assert_array_equal(b, a, err_msg=str(key))
    fa, fb = _flat(whole.scores.to_dict()), _flat(seg.scores.to_dict())
    assert set(fa) == set(fb)
    for k in fa:
        if "cost_us" not in k:  # sums in another order: round-off, far below any sampling error
            assert fb[k] == pytest.approx(fa[k], rel=1e-11, abs=1e-300, nan_ok=True), k


def test_a_spooled_run_writes_the_in_memory_runs_file(tmp_path):
    scn = _scn(2)
    segs = _segments(scn)
    mem = run_scenario(scn, truth=iter(segs), chunk=CHUNK)
    with NpySpool(tmp_path / "spool", n_rows=2 * SEG_SAMPLES) as spool:
        disk = run_scenario(scn, truth=iter(segs), chunk=CHUNK, sink=spool)
        write_result_timeseries(tmp_path / "disk", disk)
    write_result_timeseries(tmp_path / "mem", mem)
    a, b = read_timeseries(tmp_path / "mem"), read_timeseries(tmp_path / "disk")
    assert set(a) == set(b) and a["t"].shape == (2 * SEG_SAMPLES,)
    for name in a:
        np.testing.assert_array_equal(b[name], a[name], err_msg=name)
    assert not (tmp_path / "spool").exists()
    fa, fb = _flat(mem.scores.to_dict()), _flat(disk.scores.to_dict())
    assert {k: v for k, v in fa.items() if "cost_us" not in k} == {k: v for k, v in fb.items() if "cost_us" not in k}


def _peak_bytes(scn, segs, sink_of, tmp_path) -> int:
    gc.collect()
    tracemalloc.start()
    try:
        sink = sink_of(tmp_path / "spool")
        r = run_scenario(scn, truth=iter(segs), sink=sink, chunk=CHUNK)
        write_result_timeseries(tmp_path, r)
        if isinstance(sink, NpySpool):
            sink.close()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_scoring_and_writing_memory_does_not_grow_with_the_record(tmp_path):
    """Peak traced memory of estimating, scoring and writing a 2-segment and a 6-segment record (the truth
    simulated before).  On disk, what may grow is what reads a whole series back: the NEES, NIS and landing
    scores (≤ 3 series at a time) and the gates' false-"safe" indicator, 8 bytes × 3280 more samples each, about
    0.1 MB; a store in memory grows by every series (some 60 on t) × 8 B × 3280 ≈ 1.5 MB, the control."""
    grow = {}
    for kind, sink_of in (("disk", lambda p: NpySpool(p, n_rows=1)), ("memory", lambda p: MemorySink())):
        peaks = []
        for n in (2, 6):
            scn = _scn(n)
            segs = _segments(scn)
            d = tmp_path / f"{kind}{n}"
            d.mkdir()
            peaks.append(_peak_bytes(scn, segs, sink_of, d))
        grow[kind] = peaks[1] - peaks[0]
        if kind == "disk":
            assert peaks[1] < peaks[0] + 0.3e6, f"peak {peaks[0] / 1e6:.2f} -> {peaks[1] / 1e6:.2f} MB"
    assert grow["memory"] > 4 * max(grow["disk"], 0.1e6), grow  # the test can tell a growing store


def test_spooled_store_reads_back_by_name(tmp_path):
    scn = _scn(2)
    with NpySpool(tmp_path / "spool", n_rows=2 * SEG_SAMPLES) as spool:
        r = run_scenario(scn, chunk=CHUNK, sink=spool)
        on_t, other = named_series(r)
        assert on_t["truth.heave"].shape == (2 * SEG_SAMPLES,) and "curve.tau" in other
        np.testing.assert_array_equal(r.series("truth", "heave"), on_t["truth.heave"])


def test_ctrl_c_in_a_later_segments_truth_keeps_the_estimated_segments():
    """Ctrl-C while the truth of segment 3 is simulated: the partial Result holds the two segments already
    estimated, every series on t with the same length, and says so."""
    scn = _scn(4)

    def stop(stage, done, total):
        if stage == "truth" and done > 2 * 8200:  # physics steps: inside the third segment
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        run_scenario(scn, chunk=CHUNK, segment_s=1.0, progress=stop)
    r = info.value.result
    assert r.partial and "truth stage" in r.partial_reason and f"{2 * SEG_SAMPLES} samples with their estimates" \
        in r.partial_reason
    assert {len(v) for k, v in r.store.items() if k.on_t} == {2 * SEG_SAMPLES}
    assert r.series("est", "heave") is not None and np.isfinite(r.series("est", "heave")[-1])


def test_bad_segment_length_is_refused():
    with pytest.raises(ValueError, match="segment_s must be a positive number of seconds, got 0"):
        run_scenario(_scn(2), segment_s=0)
