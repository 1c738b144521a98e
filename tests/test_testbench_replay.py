"""``replay``: the log on its clock, scoring against the log's own future through the run's driver, the band
with sensor noise, truth columns, and the CLI's exit status 2 with nothing written for a bad log."""

from __future__ import annotations

import json

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.estimation import simulate_sampled
from shipcast.estimation.identify import modes as I
from shipcast.estimation.identify.identified import IdentifiedEstimator
from shipcast.io.logs import read_log, write_log
from shipcast.testbench.replay.log_replay import ReplayError, log_clock, replay_log
from shipcast.testbench.run.drive import Driver


@pytest.fixture(scope="module")
def known():
    """A hand-set 2-mode model of roll and yaw and a 1 Hz log simulated from it (the model is the truth)."""
    rng = np.random.default_rng(3)
    par = I._Param(2, 2, 1, np.array([0.05, 0.02]))
    th = 0.3 * rng.standard_normal(par.size)
    th[:2], th[2:4], th[6], th[7] = np.log([0.45, 0.8]), np.log([0.03, 0.15]), np.log(0.6), np.log(0.3)
    A, G, C, R = par.unpack(th)
    R = np.array([1e-4, 2e-5])
    m = I.IdentifiedModel(channels=("roll", "yaw"), A=A, G=G, C=C, omega_rad_s=np.exp(th[:2]), zeta=np.exp(th[2:4]),
                          shaping_omega_rad_s=0.6, shaping_zeta=0.3, R=R, mean=np.zeros(2), dt_fit_s=1.0, loglik=0.0,
                          n_params=par.size, n_samples=0, bic=0.0, theta=th, n_noises=1, notes={})
    rec = simulate_sampled(m.statespace(), dt=1.0, n_steps=4000, rng=np.random.default_rng(9),
                           measured=("roll", "yaw"), V={"roll": R[0], "yaw": R[1]})  # V/dt = R at 1 s
    return m, rec


def test_the_log_clock_puts_samples_in_their_slots_and_refuses_two_clocks():
    t = np.array([0.0, 1.0, 2.0, 3.0, 6.0, 7.1])
    dt, slot, n = log_clock(t)
    assert dt == 1.0 and n == 8  # a 3 s gap: two empty slots (dropouts); 7.1 s is 0.1 step off slot 7
    np.testing.assert_array_equal(slot, [0, 1, 2, 3, 6, 7])
    with pytest.raises(ReplayError, match=r"x\.csv: the sample at t = 2\.5 s is 0\.5 s off the log's clock"):
        log_clock(np.array([0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 5.0]), name="x.csv")
    with pytest.raises(ReplayError, match=r"the samples at t = 2 s and 2\.2 s fall in one step"):
        log_clock(np.array([0.0, 1.0, 2.0, 2.2, 3.0, 4.0]))


class _Echo:
    """A persistence forecaster with a claimed σ: the forecast is the last measurement."""

    def start(self, ctx, *, rng):
        from shipcast.estimation.protocol import EstimatorInfo
        self.k, self.last = len(ctx.channels), np.full(len(ctx.channels), np.nan)
        return EstimatorInfo(name="echo", version="1", estimates=tuple(ctx.channels))

    def update(self, t, z):
        from shipcast.estimation.protocol import Estimate
        self.last = np.where(np.isfinite(z), z, self.last)
        return Estimate(mean=self.last.copy(), sigma=np.ones(self.k))

    def predict(self, horizons_s):
        from shipcast.estimation.protocol import Forecast
        h = np.asarray(horizons_s, float)
        return Forecast(mean=np.tile(self.last, (h.size, 1)), sigma=np.ones((h.size, self.k)))


def test_a_replay_scores_exactly_what_a_hand_count_gives():
    """On a ramp y = t with a gap, persistence forecasts y(t) for y(t + h): every error is −h where the target
    exists (slot i + lag holds a sample) and the issue slot holds one; the band ±1.96·1 covers h = 1 s, not
    h = 2 s.  Counted by hand: the slots, the gap, the last lag slots without a target."""
    from shipcast.io.logs import MotionLog
    t = np.concatenate([np.arange(0.0, 10.0), np.arange(12.0, 20.0)])  # slots 10, 11 empty
    log = MotionLog(t=t, channels={"sway": t.copy()}, units={"sway": "m"})
    res = replay_log(log, _Echo(), horizons_s=[1.0, 2.0], score_from_s=0.0, rng=np.random.default_rng(0))
    p1, p2 = res.scores.prediction[1.0]["sway"], res.scores.prediction[2.0]["sway"]
    # h = 1: issue slots 0..18 with a target; targets in slots 10, 11 are missing: 19 − 2 = 17.  The issue at
    # slot 10 (empty: the estimate holds 9) → target 11 is missing anyway; at slot 11 (holds 9) → target 12
    # exists with error 12 − 9 = 3, so the errors are sixteen −1 and one −3
    assert p1.n == 17 and p1.rms_error == pytest.approx(np.sqrt((16 * 1 + 9) / 17), rel=1e-12)
    # h = 2: issue slots 0..17; targets 10, 11 missing (issues 8, 9): 16 left; issue 10 → 12 (error 3), 11 → 13 (4)
    assert p2.n == 16 and p2.rms_error == pytest.approx(np.sqrt((14 * 4 + 9 + 16) / 16), rel=1e-12)
    assert p1.coverage95 == pytest.approx(16 / 17, rel=1e-12) and p2.coverage95 == 0.0
    assert res.clock == {"dt_s": 1.0, "empty_slots": 2}


def test_the_true_model_scores_as_theory_says(known, tmp_path):
    m, rec = known
    p = write_log(tmp_path / "known.csv", rec.t, {"roll": rec.z[:, 0], "yaw": rec.z[:, 1]},
                  truth={"roll": rec.y[:, 0], "yaw": rec.y[:, 1]})
    log = read_log(p, columns="t=t,roll=roll,yaw=yaw", truth_columns="roll=truth.roll,yaw=truth.yaw")
    res = replay_log(log, IdentifiedEstimator(model=m), horizons_s=[2.0, 10.0], score_from_s=200.0,
                     rng=np.random.default_rng(0))
    for h in ("2s", "10s"):
        for c in ("roll", "yaw"):
            cov = res.scores.prediction[float(h[:-1])][c].coverage95
            # the model is the truth: 95 % nominal; 3800 forecasts whose errors are correlated over ~10-30 s
            # → N_eff ≥ 120, binomial SE ≤ 2 %: 3 SE
            assert 0.89 < cov < 1.0, (h, c, cov)
    # NIS: its mean is the number of channels (2) for a consistent filter; SE of a mean of 3800
    # χ²₂ draws (var 4) is 0.03: 0.2 is ~6 SE
    assert res.scores.nis.mean == pytest.approx(2.0, abs=0.2)
    assert res.scores.nis.dof == 2.0
    # against the truth columns the error is smaller (no sensor noise in the target)
    res_t = replay_log(log, IdentifiedEstimator(model=m), horizons_s=[2.0, 10.0], score_from_s=200.0,
                       truth_columns=True, rng=np.random.default_rng(0))
    for c in ("roll", "yaw"):
        assert res_t.scores.prediction[2.0][c].normalised_error < res.scores.prediction[2.0][c].normalised_error
    assert res.scores.extra["sensor_noise_variance"] == {"roll": 1e-4, "yaw": 2e-5}
    assert set(res_t.scores.estimation) == {"roll", "yaw"} and not res.scores.estimation  # truth columns only


def test_cli_replay_writes_summary_and_bad_logs_exit_2_with_nothing_written(known, tmp_path, capsys):
    m, rec = known
    n = 900
    p = write_log(tmp_path / "short.csv", rec.t[:n], {"roll": rec.z[:n, 0], "yaw": rec.z[:n, 1]})
    out = tmp_path / "out"
    rc = main(["replay", str(p), "--columns", "t=t,roll=roll,yaw=yaw", "--estimator", "identified",
               "--fit-until", "600s", "--param", "structure=modes", "--param", "max_modes=1", "--param", "maxiter=60", "--horizons", "2s,5s",
               "--out", str(out), "--no-figures", "--json"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scores"]["scoring_window"]["skip_s"] == 600.0
    assert set(summary["scores"]["prediction"]["5s"]) == {"roll", "yaw"}
    assert (out / "timeseries.npz").exists()
    bad = tmp_path / "bad.csv"
    bad.write_text("t,roll\n0,1\n1,2\n1,3\n")
    out2 = tmp_path / "out2"
    rc = main(["replay", str(bad), "--columns", "t=t,roll=roll", "--out", str(out2)])
    err = capsys.readouterr().err
    assert rc == 2 and "bad.csv line 4: time stamp 1 s repeats the previous one" in err
    assert len(err.strip().splitlines()) == 1 and not out2.exists()
