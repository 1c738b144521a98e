"""What keeps a long replay's memory bounded, checked against naive references: the autocorrelation time on a
zero-padded FFT of a 5-smooth length (the pairing's SE) equals the direct sum over lags, and a log without
empty slots is put on its clock without copies, with the same arrays the slot-filling path gives."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from shipcast.io.logs import MotionLog
from shipcast.testbench.replay.log_replay import _on_clock, log_clock
from shipcast.testbench.scoring.metrics import integrated_autocorr_time


def _naive_tau(x: np.ndarray, c: float = 5.0) -> tuple[float, int]:
    """τ_int and Sokal's window from the autocovariance summed directly, lag by lag (O(n²))."""
    x = x - x.mean()
    n = x.size
    acf = np.array([x[: n - L] @ x[L:] for L in range(n)])
    taus = 2.0 * np.cumsum(acf / acf[0]) - 1.0
    window = np.arange(n) >= c * taus
    m = int(np.argmax(window)) if window.any() else n - 1
    return float(max(taus[m], 1.0)), m


@pytest.mark.parametrize("n", [997, 2003, 4096])  # 2n with a large prime factor (997, 2003) and a power of 2
@pytest.mark.parametrize("a", [0.0, 0.9])
def test_autocorr_time_on_a_padded_fft_equals_the_direct_sum(n, a):
    x = lfilter([1.0], [1.0, -a], np.random.default_rng(n).standard_normal(n))
    tau, m = integrated_autocorr_time(x, with_window=True)
    ref_tau, ref_m = _naive_tau(x)
    # the same sums in another order: round-off only (n ≤ 4096 terms of O(1): ~1e-13 relative at worst)
    assert m == ref_m
    assert tau == pytest.approx(ref_tau, rel=1e-12)


def test_a_log_without_empty_slots_is_on_its_clock_as_it_is():
    t = 0.5 * np.arange(50.0)
    log = MotionLog(t=t, channels={"roll": np.sin(t), "pitch": np.cos(t)}, truth={"roll": 2 * np.sin(t)})
    dt, slot, n = log_clock(log.t)
    tt, Z, truth = _on_clock(log, ("pitch", "roll"), slot, n, dt)
    assert tt is log.t and truth["roll"] is log.truth["roll"]  # no copies of the log's own arrays
    np.testing.assert_array_equal(Z, np.column_stack([np.cos(t), np.sin(t)]))
    # with one sample missing the slot-filling path: NaN in its slot, every other value where it was
    keep = np.arange(50) != 20
    gap = MotionLog(t=t[keep], channels={"roll": np.sin(t)[keep], "pitch": np.cos(t)[keep]},
                    truth={"roll": 2 * np.sin(t)[keep]})
    dt, slot, n = log_clock(gap.t)
    tt, Zg, truth = _on_clock(gap, ("pitch", "roll"), slot, n, dt)
    assert n == 50 and np.isnan(Zg[20]).all() and np.isnan(truth["roll"][20])
    np.testing.assert_array_equal(np.delete(Zg, 20, axis=0), Z[keep])
    np.testing.assert_array_equal(tt[keep], t[keep])


def test_a_constant_channel_of_a_log_longer_than_a_segment_is_refused():
    """The log streams through the driver in segments of SEGMENT samples; a dead channel of the whole log is
    refused before any of them, however long the log."""
    from shipcast.estimation import registry
    from shipcast.testbench.replay.log_replay import SEGMENT, replay_log
    from shipcast.testbench.run.samples import BadSampleError

    n = SEGMENT + 10
    t = np.arange(float(n))
    log = MotionLog(t=t, channels={"roll": 0.1 * np.sin(0.3 * t), "pitch": np.full(n, 0.02)},
                    units={"roll": "rad", "pitch": "rad"})
    with pytest.raises(BadSampleError, match=rf"channel 'pitch' is constant \(0\.02 rad\) over all its {n} samples"):
        replay_log(log, registry.load("zero", {}), horizons_s=[2.0], score_from_s=10.0,
                   rng=np.random.default_rng(0))
