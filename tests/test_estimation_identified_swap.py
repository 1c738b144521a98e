"""The ``identified`` estimator's background (re)fit: the new model takes effect at a sample fixed by the
time stamps (``swap_after``), so the outputs are the same bits whether the fit runs in a worker thread,
slowly or quickly, or inline; the stream keeps serving the current model while a refit runs."""

from __future__ import annotations

import time

import numpy as np
import pytest

from shipcast.estimation import identified as identified_module
from shipcast.estimation import simulate_sampled
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.estimation.protocol import EstimatorContext, EstimatorError
from shipcast.models import build_model
from shipcast.units import DEG, FT

DT = 1.0
N_FIT = 400  # 1 Hz: a short, cheap fit (1 mode, few iterations); these tests are about timing, not accuracy
FIT = {"structure": "modes", "max_modes": 1, "maxiter": 40}  # the modal fit: slow enough to be waited for


def _ctx(channels):
    return EstimatorContext(channels=tuple(channels), channel_units={}, noise_variance={}, dt_s=DT,
                            outputs=tuple(channels), group="sway-roll-yaw", speed_m_s=15.5 * FT)


@pytest.fixture(scope="module")
def record():
    model = build_model("sway-roll-yaw", speed=15.5 * FT, heading=45 * DEG, hs=10 * FT, wm=0.72)
    return simulate_sampled(model, dt=DT, n_steps=N_FIT + 200, rng=np.random.default_rng(21), measured=("roll",),
                            V={"roll": 2e-4})


def _run(est, rec, z=None):
    z = rec.z if z is None else z
    est.start(_ctx(("roll",)), rng=np.random.default_rng(0))
    out = np.empty((rec.t.size, 6))
    for k in range(rec.t.size):
        e = est.update(rec.t[k], z[k])
        f = est.predict(np.array([2.0, 5.0]))
        out[k] = np.concatenate([e.mean, e.sigma, f.mean.ravel(), f.sigma.ravel()])
    return out


def _slow_fit(monkeypatch, delay_s):
    """Make every fit take at least ``delay_s`` s of wall clock longer (a slow machine)."""
    real = identified_module.identify_modes

    def slow(*args, **kwargs):
        time.sleep(delay_s)
        return real(*args, **kwargs)

    monkeypatch.setattr(identified_module, "identify_modes", slow)


@pytest.mark.slow
def test_the_swap_sample_is_fixed_by_the_stamps_and_the_bits_do_not_depend_on_the_worker(record, monkeypatch):
    swap = 30.0
    inline = IdentifiedEstimator(fit_until=N_FIT * DT, swap_after=swap, fit_worker="inline", **FIT)
    ref = _run(inline, record)
    _slow_fit(monkeypatch, 0.3)  # the thread finishes long after the stream reaches the swap sample
    threaded = IdentifiedEstimator(fit_until=N_FIT * DT, swap_after=swap, fit_worker="thread", **FIT)
    out = _run(threaded, record)
    assert np.array_equal(out, ref, equal_nan=True)
    # requested at the first sample at or after fit_until, in effect swap_after later: NaN before, finite after
    k_req = N_FIT
    k_swap = k_req + int(swap / DT)
    assert threaded.fits[0]["t_s"] == record.t[k_req] and threaded.fits[0]["swap_t_s"] == record.t[k_swap]
    assert np.all(np.isnan(out[:k_swap])) and np.all(np.isfinite(out[k_swap:]))
    assert threaded.fits[0]["swap_wait_s"] > 0.1  # the stream did wait for the slow worker at the swap sample
    # and the model in effect from k_swap is the inline fit's, run through (k_req, k_swap]: same as swap_after=0
    # from k_swap on (the filter state at k_swap is the same; the immediate model served k_req..k_swap−1 too)
    monkeypatch.undo()
    now = _run(IdentifiedEstimator(fit_until=N_FIT * DT, **FIT), record)
    assert np.all(np.isfinite(now[k_req:k_swap]))
    np.testing.assert_array_equal(out[k_swap:], now[k_swap:])


@pytest.mark.slow
def test_a_refit_runs_in_the_background_while_the_old_model_serves(record, monkeypatch):
    kw = dict(fit_until=200 * DT, refit_every=150 * DT, fit_window=200 * DT, swap_after=20.0, **FIT)
    ref = _run(IdentifiedEstimator(fit_worker="inline", **kw), record)
    _slow_fit(monkeypatch, 0.2)
    est = IdentifiedEstimator(fit_worker="thread", **kw)
    out = _run(est, record)
    assert np.array_equal(out, ref, equal_nan=True)
    # the refits on the clock's points k 150 s after the first fit (200 s): 300 s and 450 s
    assert [f["t_s"] for f in est.fits] == [200.0, 300.0, 450.0]
    assert [f["swap_t_s"] for f in est.fits] == [220.0, 320.0, 470.0]
    # between a refit's request (300 s) and its swap (320 s) the first model serves: the outputs equal a run
    # that never refits, up to the swap sample
    monkeypatch.undo()
    once = _run(IdentifiedEstimator(fit_until=200 * DT, swap_after=20.0, fit_worker="inline", **FIT), record)
    np.testing.assert_array_equal(out[:320], once[:320])
    assert not np.array_equal(out[320], once[320])


def test_the_outputs_stay_causal_with_a_background_fit(record):
    # every sample after k0 (inside the swap delay) replaced: the outputs up to k0 are the same bits
    k0 = N_FIT + 10
    z2 = np.where(np.arange(record.t.size)[:, None] > k0, 0.0, record.z)
    a = _run(IdentifiedEstimator(fit_until=N_FIT * DT, swap_after=30.0, **FIT), record)
    b = _run(IdentifiedEstimator(fit_until=N_FIT * DT, swap_after=30.0, **FIT), record, z2)
    assert np.array_equal(a[:k0 + 1], b[:k0 + 1], equal_nan=True)
    assert not np.array_equal(a[N_FIT + 30:], b[N_FIT + 30:])


def test_a_failed_background_fit_is_named_at_the_swap_sample():
    est = IdentifiedEstimator(fit_until=20.0, swap_after=5.0)
    est.start(_ctx(("roll",)), rng=np.random.default_rng(0))
    for k in range(25):
        est.update(float(k), np.array([0.1]))  # a constant channel cannot be identified
    with pytest.raises(EstimatorError, match=r"estimator 'identified' at t = 20 s: .*constant in the fitting window"):
        est.update(25.0, np.array([0.1]))


@pytest.mark.parametrize("kwargs, match", [
    ({"swap_after": -1}, r"estimator 'identified': swap_after must be >= 0 s, got -1"),
    ({"swap_after": "1min", "refit_every": "1min"},
     r"swap_after \(60 s\) must be shorter than refit_every \(60 s\)"),
    ({"fit_worker": "process"}, r"fit_worker must be 'thread' or 'inline', got 'process'"),
])
def test_bad_swap_parameters_are_named(kwargs, match):
    with pytest.raises(EstimatorError, match=match):
        IdentifiedEstimator(**kwargs)
