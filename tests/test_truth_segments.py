"""The truth handed on in segments is the same bits as one long run (issue 11, bounded memory)."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast.truth import SeaConfig, SensorConfig, TruthConfig, TruthInterrupted
from shipcast.truth.sensors import SensorStream, measure
from shipcast.truth.dd963.simulator import simulate, simulate_segments


def _cfg(fidelity: str, group: str, channels: tuple[str, ...], deck=None) -> TruthConfig:
    return TruthConfig(group=group, fidelity=fidelity, speed=6.4, heading=0.5, sea=SeaConfig(hs=3.0, wm=0.72),
                       duration=60.0, sensors=SensorConfig(channels=channels, dt=0.1, deck_point=deck,
                                                           noise_intensity={channels[0]: 0.07},
                                                           dropout_probability=0.1))


# a component sea on the linear hull with a deck point, and the shaping-filter sea (white noise drawn per block);
# dropouts on, so every draw of the sensors (noise and dropout, channel after channel) is checked
CASES = [_cfg("report-physics", "heave-pitch", ("heave", "pitch"), deck=(-40.0, 0.0, 8.0)),
         _cfg("model-consistent", "sway-roll-yaw", ("sway", "roll", "yaw"))]


@pytest.mark.parametrize("cfg", CASES, ids=["report-physics", "model-consistent"])
def test_segmented_truth_is_the_unsegmented_one_bit_for_bit(cfg):
    full = simulate(cfg, np.random.default_rng(3), keep="sensor", chunk=500)
    # 1000-step segments of 500-step chunks: six segments of a 6000-step record
    segs = list(simulate_segments(cfg, np.random.default_rng(3), segment_steps=1000, chunk=500))
    assert len(segs) == 6 and [s.meta["segment_start"] for s in segs] == list(range(0, 6000, 1000))
    for name in full.truth:
        np.testing.assert_array_equal(np.concatenate([s.truth[name] for s in segs]), full.truth[name], err_msg=name)
    for ch in full.measured:
        np.testing.assert_array_equal(np.concatenate([s.measured[ch] for s in segs]), full.measured[ch], err_msg=ch)
    for attr in ("t", "t_meas", "qpos"):
        np.testing.assert_array_equal(np.concatenate([getattr(s, attr) for s in segs]), getattr(full, attr))


def test_sensor_stream_draws_what_measure_draws():
    cfg = CASES[0].sensors
    rng = np.random.default_rng(8)
    truth = {"heave": rng.standard_normal(1234), "pitch": rng.standard_normal(1234)}
    _, whole = measure(cfg, channels=("heave", "pitch"), truth=truth, stride=1, dt=0.1, rng=np.random.default_rng(5))
    stream = SensorStream(cfg, channels=("heave", "pitch"), n_total=1234, dt=0.1, rng=np.random.default_rng(5))
    parts = [stream.take({k: v[a:b] for k, v in truth.items()}) for a, b in ((0, 1), (1, 700), (700, 1234))]
    for ch in whole:
        np.testing.assert_array_equal(np.concatenate([p[ch] for p in parts]), whole[ch])
    with pytest.raises(ValueError, match="1234 \\+ 1 samples is more than the record's 1234"):
        stream.take({"heave": np.zeros(1), "pitch": np.zeros(1)})


def test_ctrl_c_in_a_later_segment_keeps_that_segments_samples():
    def stop(done, total):
        if done >= 2500:
            raise KeyboardInterrupt

    got = []
    with pytest.raises(TruthInterrupted) as info:
        for rec in simulate_segments(CASES[0], np.random.default_rng(3), segment_steps=1000, chunk=500, progress=stop):
            got.append(rec)
    exc = info.value
    assert len(got) == 2 and exc.steps_done == 2500 and exc.segment_start == 2000
    assert exc.record.t.size == 50 and exc.record.t[0] == pytest.approx(20.0)  # step 2000 of 0.01 s
    full = simulate(CASES[0], np.random.default_rng(3), keep="sensor", chunk=500)
    np.testing.assert_array_equal(exc.record.truth["heave"], full.truth["heave"][200:250])


def test_bad_segment_length_is_refused():
    with pytest.raises(ValueError, match="segment_steps must be ≥ 1, got 0"):
        next(simulate_segments(CASES[0], np.random.default_rng(3), segment_steps=0))
