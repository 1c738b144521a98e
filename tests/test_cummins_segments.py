"""The database vessels' Cummins truth handed on in segments (issue 11, bounded memory): the same bits as one
segment, ".acc" and the sensors included, a Ctrl-C that keeps the unfinished segment, and a truth whose
memory does not grow with the record."""

from __future__ import annotations

import dataclasses
import gc
import tracemalloc

import numpy as np
import pytest

from shipcast.sea.realisation import BLOCK, RealisationError, component_series
from shipcast.testbench.run.setup import resolve_vessel
from shipcast.testbench.run.runner import Interrupted, run_scenario
from shipcast.testbench.scenario.overrides import with_overrides
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.testbench.scenario.truth_adapter import truth_config
from shipcast.truth import TruthInterrupted
from shipcast.truth.database.cummins import CumminsTruth
from shipcast.truth.database.database_sea import chunk_steps, simulate_database_sea_segments

#: one chunk of the S-175 truth's stepping loop: 8192 steps rounded up to whole excitation blocks (256) and
#: sensor strides (10): 8960 steps of 0.01 s = 89.6 s = 896 samples at the 0.1 s sensor period
CHUNK_S, CHUNK_SAMPLES = 89.6, 896


def _scn(n_chunks: float):
    return with_overrides(load_scenario("s175_hp_jonswap"), duration=f"{CHUNK_S * n_chunks:g}s")


def _cfg(n_chunks: float):
    """The scenario's truth of ``n_chunks`` chunks with every sensor draw on (noise, dropouts) and a deck point,
    so that each signal and each draw of the sensors is compared."""
    cfg = truth_config(_scn(3))
    return dataclasses.replace(cfg, duration=round(CHUNK_S * n_chunks, 6), sensors=dataclasses.replace(
        cfg.sensors, channels=("heave", "pitch", "deck.vertical"), dropout_probability=0.1,
        deck_point=(-40.0, 3.0, 8.0), noise_intensity={"heave": 1e-3, "pitch": 3e-7, "deck.vertical": 1e-3}))


@pytest.fixture(scope="module")
def vessel():
    return resolve_vessel(_scn(3))


@pytest.fixture(scope="module")
def whole(vessel):
    """A record of 3.35 chunks (3 whole and a short last one) as one segment."""
    cfg = _cfg(3.35)
    return cfg, vessel.simulate(cfg, np.random.default_rng(5))


def _cat(segs, name):
    return np.concatenate([getattr(s, name) for s in segs])


@pytest.mark.slow
def test_chunk_is_whole_blocks_and_strides(whole):
    cfg, _ = whole
    assert chunk_steps(cfg) == round(CHUNK_S / cfg.dt) == 8960


def test_a_piece_of_the_excitation_is_the_whole_records():
    """component_series over steps k0 … k1 − 1 with ``dt`` passed: the whole record's bits where k0 and k1 are
    whole blocks or k1 the record's end (the same blocks, the same products: what the chunks of the truth
    use), else the same sum from other blocks (a shorter product may round otherwise).  Bound for those: each phase ω·t (≤ 1.5 rad/s × 600 s = 900 rad) carries an
    ulp-level round-off, 900 × 2.2e-16 ≈ 2e-13 rad, so each of the K terms moves by ≤ 2e-13 of its amplitude
    and the sum by ≤ 2e-13 × Σ|c_k|; Σ|c_k| is some √K ≈ 17 times the series' peak, ≤ 4e-12 of the peak:
    1e-11 of it is the test (measured: 3.5e-14 and 5.8e-16 of the peak)."""
    rng = np.random.default_rng(0)
    K, dt, n = 300, 0.01, 60_000
    w = rng.uniform(0.3, 1.5, K)
    C = (rng.standard_normal((K, 7)) + 1j * rng.standard_normal((K, 7))) / np.sqrt(K)
    whole = component_series(np.arange(n) * dt, omega_e=w, coefficients=C)
    for k0, k1 in ((131 * BLOCK, 200 * BLOCK), (200 * BLOCK, n)):  # n = 234 blocks + 96: a short last block
        piece = component_series(np.arange(k0, k1) * dt, omega_e=w, coefficients=C, dt=dt)
        np.testing.assert_array_equal(piece, whole[k0:k1])
    for k0, k1 in ((131 * BLOCK + 100, 200 * BLOCK), (131 * BLOCK, 200 * BLOCK + 77)):  # off the blocks
        piece = component_series(np.arange(k0, k1) * dt, omega_e=w, coefficients=C, dt=dt)
        assert np.abs(piece - whole[k0:k1]).max() <= 1e-11 * np.abs(whole).max()
    with pytest.raises(RealisationError, match=r"component_series: dt must be > 0 s, got -0\.01"):
        component_series(np.arange(10) * dt, omega_e=w, coefficients=C, dt=-0.01)


def test_cummins_run_in_pieces_is_one_run(vessel, whole):
    cfg, _ = whole
    model, _ = vessel._truth_model(cfg)
    tau = np.random.default_rng(0).standard_normal((900, 6)) * np.array([1e6, 1e6, 1e7, 1e7, 1e8, 1e8])
    truth = CumminsTruth(model, dt=cfg.dt)
    truth.reset()
    _, eta1, nu1 = truth.run(tau)
    truth.reset()
    parts = [truth.run(tau[a:b], resume=True) for a, b in ((0, 1), (1, 300), (300, 900))]
    # a piece's last row is the next piece's first row, bit for bit (the loop's own float arithmetic)
    for (_, ea, na), (_, eb, nb) in zip(parts, parts[1:]):
        np.testing.assert_array_equal(ea[-1], eb[0])
        np.testing.assert_array_equal(na[-1], nb[0])
    eta2 = np.vstack([p[1][:-1] for p in parts] + [parts[-1][1][-1:]])
    nu2 = np.vstack([p[2][:-1] for p in parts] + [parts[-1][2][-1:]])
    np.testing.assert_array_equal(eta2, eta1)
    np.testing.assert_array_equal(nu2, nu1)
    # resume after a reset is a fresh run (no χ carried over)
    truth.reset()
    _, eta3, _ = truth.run(tau, resume=True)
    np.testing.assert_array_equal(eta3, eta1)


def test_segmented_truth_is_the_one_segment_truth_bit_for_bit(vessel, whole):
    cfg, full = whole
    # segment_s = 1 s is rounded up to one chunk: segments of 8960, 8960, 8960 and 3136 steps (the last short)
    segs = list(vessel.simulate_segments(cfg, np.random.default_rng(5), segment_s=1.0))
    assert len(segs) == 4 and [s.info["segment_steps"] for s in segs] == [
        [0, 8960], [8960, 17920], [17920, 26880], [26880, 30016]]
    assert full.info["segment_steps"] == [0, 30016] and full.info["physics_steps"] == 30016
    assert set(segs[0].truth) == set(full.truth) >= {"heave.acc", "pitch.acc", "deck.vertical", "eta"}
    # every signal, ".acc" included: its central differences at a segment's ends use the neighbouring steps
    # of the segments before and after, so the boundary samples are the whole record's too
    for name in full.truth:
        np.testing.assert_array_equal(np.concatenate([s.truth[name] for s in segs]), full.truth[name],
                                      err_msg=name)
    for ch in full.meas:  # noise and dropouts drawn piecewise (SensorStream), the same draws
        np.testing.assert_array_equal(np.concatenate([s.meas[ch] for s in segs]), full.meas[ch], err_msg=ch)
    assert np.isnan(full.meas["heave"]).any()  # the dropouts are drawn
    for attr in ("t", "qpos", "pose_t", "pose_pos", "pose_quat"):
        np.testing.assert_array_equal(_cat(segs, attr), getattr(full, attr), err_msg=attr)
    assert all(s.info["vessel"] == full.info["vessel"] and "eta_point_upwave_m" in s.info["sea"] for s in segs)


def test_ctrl_c_in_a_later_segment_keeps_that_segments_whole_chunks(vessel, whole):
    cfg, full = whole
    calls = []

    def stop(stage, done, total):
        calls.append(done)
        if done >= 3 * 8960:  # Ctrl-C during the 4th chunk, the 2nd of the 2nd segment
            raise KeyboardInterrupt

    got = []
    with pytest.raises(TruthInterrupted) as info:
        for td in vessel.simulate_segments(cfg, np.random.default_rng(5), segment_s=2 * CHUNK_S, progress=stop):
            got.append(td)
    exc = info.value
    assert calls == [0, 8960, 17920, 26880]  # from inside the stepping, per chunk
    assert len(got) == 1 and exc.segment_start == 17920 and exc.steps_done == 26880 and exc.steps_total == 30016
    td = exc.truth_data
    assert td.info["vessel"] == full.info["vessel"]
    rows = slice(2 * CHUNK_SAMPLES, 3 * CHUNK_SAMPLES)
    np.testing.assert_array_equal(td.t, full.t[rows])
    for name in full.truth:  # ".acc" at the partial's end too: the step after it was simulated
        np.testing.assert_array_equal(td.truth[name], full.truth[name][rows], err_msg=name)
    for ch in full.meas:
        np.testing.assert_array_equal(td.meas[ch], full.meas[ch][rows], err_msg=ch)


@pytest.mark.slow
def test_the_runner_streams_a_database_vessel_and_keeps_a_partial_result():
    scn = _scn(3)
    # filter blocks of 224 samples divide a chunk's 896, so the segmented run filters the same blocks
    one = run_scenario(scn, chunk=224)
    seg = run_scenario(scn, chunk=224, segment_s=1.0)
    assert one.meta["segments"] == 1 and seg.meta["segments"] == 3 and seg.truth_data is None
    assert set(one.store) == set(seg.store)
    for key in one.store:  # the truth is the same bits, so is every series but the error curve's sums (round-off)
        a, b = np.asarray(one.store[key]), np.asarray(seg.store[key])
        if key.kind == "curve_empirical":
            np.testing.assert_allclose(b, a, rtol=1e-12, err_msg=str(key))
        else:
            np.testing.assert_array_equal(b, a, err_msg=str(key))

    def stop(stage, done, total):
        if stage == "truth" and done >= 2 * 8960:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        run_scenario(scn, chunk=224, segment_s=1.0, progress=stop)
    r = info.value.result
    assert r.partial and isinstance(info.value.__context__, TruthInterrupted)
    # the first segment was filtered, the second (interrupted after its only chunk) is kept as truth
    assert r.t.size == CHUNK_SAMPLES and "during the truth stage" in r.partial_reason
    np.testing.assert_array_equal(r.t, one.t[:CHUNK_SAMPLES])


#: the shortest chunk: one excitation block (256 steps) and sensor stride (10) in common, 1280 steps = 12.8 s
SHORT = 1280


def _truth_peak_bytes(vessel, cfg, segment_steps) -> int:
    cummins, _ = vessel._truth_model(cfg)
    gc.collect()
    tracemalloc.start()
    try:
        for td in simulate_database_sea_segments(vessel.database, cfg, np.random.default_rng(5), cummins=cummins,
                                                 segment_steps=segment_steps, chunk=SHORT):
            del td
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_short_chunks_give_the_same_bits(vessel, whole):
    cfg, full = whole
    cummins, _ = vessel._truth_model(cfg)
    segs = list(simulate_database_sea_segments(vessel.database, cfg, np.random.default_rng(5), cummins=cummins,
                                               segment_steps=3 * SHORT, chunk=SHORT,
                                               eta_point_b=vessel.eta_point(cfg.heading)))
    assert len(segs) == 8
    for name in full.truth:
        np.testing.assert_array_equal(np.concatenate([s.truth[name] for s in segs]), full.truth[name],
                                      err_msg=name)


@pytest.mark.slow
def test_segmented_truth_memory_does_not_grow_with_the_record(vessel):
    """Traced peak of the truth of a 2-chunk and a 6-chunk record (12.8-s chunks; tracemalloc slows the
    stepping some 20-fold, hence short chunks).  In one-chunk segments nothing grows with the record (the
    wave components and the sensor generators are fixed, one segment's buffers are reused); 0.2 MB covers
    allocator noise (measured: −3 kB).  The control, one segment, holds the state and the excitation at every
    physics step: 19 doubles a step (12 + 7) × 4 × 1280 more steps = 0.78 MB, so the test
    can tell a truth that grows."""
    grow = {}
    for label, segment_steps in (("segments", SHORT), ("one", 10 ** 9)):
        p2, p6 = (_truth_peak_bytes(vessel, _cfg(k * SHORT / 8960), segment_steps) for k in (2, 6))
        grow[label] = p6 - p2
    assert grow["segments"] < 0.2e6, grow
    assert grow["one"] > 0.5e6, grow


@pytest.mark.parametrize("kw, match", [
    ({"segment_s": 0.0}, r"segment_s must be a positive number of seconds, got 0\.0"),
    ({"segment_s": True}, r"segment_s must be a positive number of seconds, got True"),
])
def test_bad_segment_length_is_refused(vessel, kw, match):
    with pytest.raises(ValueError, match=match):
        next(vessel.simulate_segments(_cfg(1), np.random.default_rng(0), **kw))


@pytest.mark.parametrize("kw, match", [
    ({"segment_steps": 0}, r"segment_steps must be ≥ 1, got 0"),
    ({"segment_steps": 10, "chunk": 2.5}, r"chunk must be an integer, got 2\.5"),
])
def test_bad_segment_or_chunk_steps_are_refused(vessel, kw, match):
    with pytest.raises(ValueError, match=match):
        next(simulate_database_sea_segments(vessel.database, _cfg(1), np.random.default_rng(0), **kw))
