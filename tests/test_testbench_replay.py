"""``replay``: scoring against the log's own future, the band with sensor noise, truth columns, and the CLI's
exit status 2 with nothing written for a bad log."""

from __future__ import annotations

import json

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.estimation import simulate_sampled
from shipcast.estimation import identify as I
from shipcast.estimation.identified import IdentifiedEstimator
from shipcast.io.logs import read_log, write_log
from shipcast.testbench.replay.log_replay import future_targets, replay_log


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


def test_future_targets_interpolate_inside_and_refuse_gaps():
    t = np.array([0.0, 1.0, 2.0, 3.0, 6.0, 7.0])
    y = (10 * t)[:, None]
    out = future_targets(t, y, np.array([1.0, 1.5]))
    np.testing.assert_array_equal(out[:, 0, 0], [10, 20, 30, np.nan, 70, np.nan])
    # 3.5 s lies in the 3 s gap (> 1.5 median steps): not scored; 6.5 s is interpolated
    np.testing.assert_array_equal(out[:, 1, 0], [15, 25, np.nan, np.nan, np.nan, np.nan])


def test_the_true_model_scores_as_theory_says(known, tmp_path):
    m, rec = known
    p = write_log(tmp_path / "known.csv", rec.t, {"roll": rec.z[:, 0], "yaw": rec.z[:, 1]},
                  truth={"roll": rec.y[:, 0], "yaw": rec.y[:, 1]})
    log = read_log(p, columns="t=t,roll=roll,yaw=yaw", truth_columns="roll=truth.roll,yaw=truth.yaw")
    res = replay_log(log, IdentifiedEstimator(model=m), horizons_s=[2.0, 10.0], score_from_s=200.0,
                     rng=np.random.default_rng(0))
    for h in ("2s", "10s"):
        for c in ("roll", "yaw"):
            cov = res.scores["prediction"][h][c]["coverage95"]
            # the model is the truth: 95 % nominal; 3800 forecasts whose errors are correlated over ~10-30 s
            # → N_eff ≥ 120, binomial SE ≤ 2 %: 3 SE
            assert 0.89 < cov < 1.0, (h, c, cov)
    # NIS: its mean is the number of channels (2) for a consistent filter; SE of a mean of 3800
    # χ²₂ draws (var 4) is 0.03: 0.2 is ~6 SE
    assert res.scores["estimation"]["nis_mean"] == pytest.approx(2.0, abs=0.2)
    assert res.scores["estimation"]["nis_expected"] == 2.0
    # against the truth columns the error is smaller (no sensor noise in the target)
    res_t = replay_log(log, IdentifiedEstimator(model=m), horizons_s=[2.0, 10.0], score_from_s=200.0,
                       truth_columns=True, rng=np.random.default_rng(0))
    for c in ("roll", "yaw"):
        assert res_t.scores["prediction"]["2s"][c]["normalised_error"] < res.scores["prediction"]["2s"][c][
            "normalised_error"]
    assert res.scores["sensor_noise_variance"] == {"roll": 1e-4, "yaw": 2e-5}


def test_cli_replay_writes_summary_and_bad_logs_exit_2_with_nothing_written(known, tmp_path, capsys):
    m, rec = known
    n = 900
    p = write_log(tmp_path / "short.csv", rec.t[:n], {"roll": rec.z[:n, 0], "yaw": rec.z[:n, 1]})
    out = tmp_path / "out"
    rc = main(["replay", str(p), "--columns", "t=t,roll=roll,yaw=yaw", "--estimator", "identified",
               "--fit-until", "600s", "--param", "max_modes=1", "--param", "maxiter=60", "--horizons", "2s,5s",
               "--out", str(out), "--no-figures", "--json"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scores"]["score_from_s"] == 600.0
    assert set(summary["scores"]["prediction"]["5s"]) == {"roll", "yaw"}
    assert (out / "timeseries.npz").exists()
    bad = tmp_path / "bad.csv"
    bad.write_text("t,roll\n0,1\n1,2\n1,3\n")
    out2 = tmp_path / "out2"
    rc = main(["replay", str(bad), "--columns", "t=t,roll=roll", "--out", str(out2)])
    err = capsys.readouterr().err
    assert rc == 2 and "bad.csv line 4: time stamp 1 s repeats the previous one" in err
    assert len(err.strip().splitlines()) == 1 and not out2.exists()
