"""One bad sample cannot poison a run: the Driver's screen (non-finite, implausible for its unit, a constant
channel), dropout or refusal as the user chooses, a long gap resets the time-stamped filter to its prior, and the
Kalman core never carries a non-finite state forward."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from shipcast.estimation.identify.identified import ModelFilter
from shipcast.estimation.kalman.core import FilterStateError, kf_update
from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast
from shipcast.io.logs import MotionLog
from shipcast.testbench.replay.log_replay import replay_log
from shipcast.testbench.run.drive import Driver
from shipcast.testbench.run.samples import BadSampleError, SampleScreen, check_not_constant, plausible_limit

from test_testbench_replay import known  # noqa: F401 - the hand-set 2-mode model fixture


class _Naive:
    """A running mean of every value it is given: one inf makes every later output non-finite, as an unguarded
    filter does (the screen must stop the value before it)."""

    def start(self, ctx, *, rng):
        self.k, self.s, self.n = len(ctx.channels), np.zeros(len(ctx.channels)), 0
        return EstimatorInfo(name="naive", version="1", estimates=tuple(ctx.channels), has_sigma=True)

    def update(self, t, z):
        ok = ~np.isnan(z)
        self.s = self.s + np.where(ok, z, 0.0)
        self.n += 1
        return Estimate(mean=self.s / self.n, sigma=np.ones(self.k))

    def predict(self, horizons_s):
        h = np.asarray(horizons_s, float)
        return Forecast(mean=np.tile(self.s / max(self.n, 1), (h.size, 1)), sigma=np.ones((h.size, self.k)))


def test_plausibility_limits_per_dof_and_unit():
    assert plausible_limit("roll", "rad") == pytest.approx(math.pi / 2)  # beyond 90°: a capsized hull
    assert plausible_limit("heave", "m") == 50.0
    assert plausible_limit("yaw", "rad") == pytest.approx(2 * math.pi)  # the unit's: a compass heading passes
    assert plausible_limit("roll.vel", "rad/s") == 10.0
    assert plausible_limit("x", None) == math.inf  # unknown unit: only non-finite values are bad


def test_a_bad_sample_is_a_counted_dropout_by_default(caplog):
    s = SampleScreen(("roll", "heave"), {"roll": "rad", "heave": "m"})
    Z = np.array([[0.1, 1.0], [np.inf, 2.0], [0.2, 1e308], [1088.0, 3.0], [0.3, np.nan]])
    with caplog.at_level(logging.WARNING):
        out = s.apply(np.arange(5.0), Z)
    assert np.isnan(out[[1, 3], 0]).all() and np.isnan(out[2, 1]) and np.isnan(out[4, 1])  # NaN stays a dropout
    np.testing.assert_array_equal(out[[0, 2, 4], 0], [0.1, 0.2, 0.3])
    assert s.n_bad.tolist() == [2, 1]
    assert "channel 'roll' at t = 1 s is inf" in caplog.text and "channel 'heave' at t = 2 s is 1e+308" in caplog.text
    assert s.summary() == ("bad samples taken as dropouts: roll 2 (first at t = 1 s: inf), "
                           "heave 1 (first at t = 2 s: 1e+308)")
    np.testing.assert_array_equal(Z[1, 0], np.inf)  # the caller's array is not modified


def test_refuse_names_the_channel_time_and_value_and_suggests_a_unit_error():
    """A log in raw counts read as radians (|roll| up to 1088 rad) is refused at its first implausible value."""
    s = SampleScreen(("roll",), {"roll": "rad"}, policy="refuse")
    with pytest.raises(BadSampleError, match=r"channel 'roll' at t = 3 s is 1088: \|roll\| > 1\.571 rad, "
                                             r"implausible .*wrong unit"):
        s.apply(np.arange(5.0), np.array([[0.1], [0.2], [1.0], [1088.0], [0.0]]))
    with pytest.raises(BadSampleError, match="bad-samples policy 'skip'"):
        SampleScreen(("roll",), policy="skip")


def test_a_constant_channel_is_refused():
    with pytest.raises(BadSampleError, match=r"channel 'heave' is constant \(0\.5 m\) over all its 3 samples"):
        check_not_constant(np.array([[0.1, 0.5], [0.2, np.nan], [0.3, 0.5], [0.1, 0.5]]), ("roll", "heave"),
                           units={"heave": "m"})
    check_not_constant(np.array([[0.1], [0.2]]), ("roll",))  # a varying channel passes


def _log(values):
    t = np.arange(len(values), dtype=float)
    return MotionLog(t=t, channels={"heave": np.asarray(values, float)}, units={"heave": "m"})


@pytest.mark.parametrize("bad", [np.inf, -np.inf, 1e308])
def test_a_replay_with_one_bad_sample_scores_the_whole_log(bad):
    """Without the screen the naive mean is non-finite from the bad sample on and every score NaN; with it the
    sample is a dropout and the scores count the forecasts after it (the last 200 of 400 samples too)."""
    y = np.sin(0.3 * np.arange(400.0))
    y[200] = bad
    res = replay_log(_log(y), _Naive(), horizons_s=[1.0], score_from_s=0.0, rng=np.random.default_rng(0))
    p = res.scores.prediction[1.0]["heave"]
    assert np.isfinite(p.rms_error)
    # 399 issue times with a target (t + 1 s within the log); the bad sample is no target, so the forecast
    # issued at 199 s is not scored; the one issued at the dropout (200 s) is
    assert p.n == 399 - 1
    assert np.isfinite(res.est).all()
    with pytest.raises(BadSampleError, match=r"channel 'heave' at t = 200 s is"):
        replay_log(_log(y), _Naive(), horizons_s=[1.0], score_from_s=0.0, rng=np.random.default_rng(0),
                   bad_samples="refuse")


def test_the_online_path_screens_too():
    est = _Naive()
    from shipcast.estimation.protocol import EstimatorContext
    ctx = EstimatorContext(channels=("roll",), channel_units={"roll": "rad"}, noise_variance={}, dt_s=1.0,
                           outputs=("roll",), group="roll", speed_m_s=0.0)
    info = est.start(ctx, rng=np.random.default_rng(0))
    d = Driver.online(est, info, ctx.outputs, channels=ctx.channels, channel_units=dict(ctx.channel_units))
    outs = [d.step(float(k), np.array([v]), np.array([1.0]))[0] for k, v in enumerate([0.1, np.inf, 0.3, 1088.0, 0.2])]
    assert np.isfinite(outs).all() and d.screen.n_bad.tolist() == [2]
    d = Driver.online(est, info, ctx.outputs, channels=ctx.channels, channel_units=dict(ctx.channel_units),
                      bad_samples="refuse")
    with pytest.raises(BadSampleError, match=r"channel 'roll' at t = 7 s is inf"):
        d.step(7.0, np.array([np.inf]), np.array([1.0]))


def test_the_kalman_core_never_carries_a_non_finite_state():
    """An innovation that overflows (z − H x = 1.7e308 − (−1e308)) would make x ±inf: a named error instead."""
    with pytest.raises(FilterStateError, match=r"state became non-finite at an update"), np.errstate(over="ignore"):
        kf_update(np.array([-1e308]), np.array([[1.0]]), np.array([1.7e308]), np.array([[1.0]]), np.array([[1.0]]))


def test_a_long_gap_resets_the_filter_to_its_prior(known):  # noqa: F811
    """A 10-h gap is hundreds of the model's decay times: the exact prediction is the prior (x = 0, P = X);
    the filter takes it without a matrix exponential of 36000 s, stays finite and its σ grows to the prior's."""
    m, rec = known
    f = ModelFilter(m)
    Z = rec.z[:201]
    for k in range(200):
        f.step(0.0 if k == 0 else 1.0, Z[k])
    P_before = f.P.copy()
    assert f.reset_after_s < 36000.0
    f.step(36000.0, np.full(2, np.nan))  # the gap, then a dropout: the prior itself
    np.testing.assert_array_equal(f.x, 0.0)
    np.testing.assert_allclose(f.P, f.X, rtol=0, atol=0)
    assert np.trace(f.P) > np.trace(P_before) and f.n_resets == 1
    f.step(1.0, Z[200])  # and it filters on from there
    assert np.isfinite(f.x).all() and np.isfinite(f.P).all()


def test_cli_replay_refuses_a_bad_sample_in_one_line_or_counts_it(tmp_path, capsys, caplog):
    from shipcast.cli import main

    y = np.sin(0.3 * np.arange(300.0))
    y[150] = 1088.0  # a raw count among radians
    p = tmp_path / "counts.csv"
    p.write_text("t,roll\n" + "".join(f"{k},{v!r}\n" for k, v in enumerate(y.tolist())))
    args = ["replay", str(p), "--columns", "t=t,roll=roll", "--estimator", "persistence", "--horizons", "2s",
            "--no-figures", "--no-baselines"]  # no baselines: no note on their fit window, the error alone
    rc = main(args + ["--out", str(tmp_path / "o1"), "--bad-samples", "refuse"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "channel 'roll' at t = 150 s is 1088: |roll| > 1.571 rad" in err and not (tmp_path / "o1").exists()
    with caplog.at_level(logging.WARNING):  # the library's warnings (the CLI's handler prints them on stderr)
        rc = main(args + ["--out", str(tmp_path / "o2")])
    assert rc == 0 and "bad samples taken as dropouts: roll 1 (first at t = 150 s: 1088)" in caplog.text


def test_cli_stream_keeps_estimating_after_an_inf_line_or_refuses_it():
    """Without the screen a held-value estimator holds the inf and every later line carries no roll."""
    from test_cli_stream import PLUGIN, _run

    text = "time,ROLL\n0.0,0.01\n0.1,inf\n0.2,0.02\n0.3,0.03\n"
    rc, lines, err = _run(PLUGIN + ["--columns", "t=time,roll=ROLL", "--horizons", "2s"], text)
    assert rc == 0 and [ln["roll"] for ln in lines] == [0.01, 0.01, 0.02, 0.03]
    rc, lines, err = _run(PLUGIN + ["--columns", "t=time,roll=ROLL", "--horizons", "2s", "--bad-samples", "refuse"],
                          text)  # the line is refused (named on stderr, skipped) and the stream goes on
    assert rc == 0 and [ln["t"] for ln in lines] == [0.0, 0.2, 0.3]
    assert "line 3: bad sample: channel 'roll' at t = 0.1 s is inf" in err
