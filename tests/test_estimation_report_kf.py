"""The report's filter as an estimator of the protocol (shipcast.estimation.report.report_kf).

* its batch path (``update_many``) equals ``update`` + ``predict`` per sample (the protocol's rule for a
  batch optimisation), steady and time-varying, with dropouts;
* a run through the estimator seam equals the theory where the theory is exact: on a model-consistent
  record its σ is the filter's steady posterior σ and the forecast σ is √(cP(τ)cᵀ) (eq 80b);
* the runner drives it per sample or in blocks with the same scores.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from shipcast import units
from shipcast.estimation import Predictor, design_discrete, simulate_sampled
from shipcast.estimation.protocol import Estimator, EstimatorContext, EstimatorError
from shipcast.estimation.report.report_kf import ReportKF
from shipcast.testbench.run import runner
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.vessel import get_vessel

OUTS = ("sway", "roll", "yaw")
CH = ("sway", "roll", "yaw")
V = {"sway": 0.1 * units.FT ** 2, "roll": 2e-4, "yaw": 2e-4}  # the report's sway-roll-yaw intensities
DT = 0.1


def _ctx():
    from shipcast.vessel import DesignPoint

    d = DesignPoint(15.5 * units.FT, math.radians(45), 10 * units.FT, 0.72)
    return EstimatorContext(channels=CH, channel_units={"sway": "m", "roll": "rad", "yaw": "rad"},
                            noise_variance={c: V[c] / DT for c in CH}, dt_s=DT, outputs=OUTS, group="sway-roll-yaw",
                            speed_m_s=d.speed_m_s, vessel_object=get_vessel("dd963"), design=d)


@pytest.fixture(scope="module")
def record():
    ctx = _ctx()
    d = ctx.design
    model = get_vessel("dd963").filter_model("sway-roll-yaw", speed_m_s=d.speed_m_s, heading_rad=d.heading_rad,
                                             hs_m=d.hs_m, wm_rad_s=d.wm_rad_s)
    rec = simulate_sampled(model, dt=DT, n_steps=600, rng=np.random.default_rng(7), measured=list(CH), V=V)
    z = rec.z.copy()
    z[np.random.default_rng(8).random(z.shape) < 0.05] = np.nan  # dropouts: the partial-update path too
    return model, rec, z


@pytest.mark.parametrize("mode", ["steady", "time-varying"])
def test_batch_path_equals_per_sample_path(record, mode):
    model, rec, z = record
    hz = np.array([0.0, 0.5, 2.0, 5.0])
    a, b = ReportKF(mode=mode), ReportKF(mode=mode)
    assert isinstance(a, Estimator)
    ia = a.start(_ctx(), rng=np.random.default_rng(0))
    b.start(_ctx(), rng=np.random.default_rng(0))
    assert ia.estimates == OUTS and ia.has_sigma
    t = rec.t
    outs = [b.update_many(t[i:i + 97], z[i:i + 97], hz) for i in range(0, len(t), 97)]  # odd blocks on purpose
    bm = np.concatenate([o.mean for o in outs])
    bs = np.concatenate([o.sigma for o in outs])
    bp = np.concatenate([o.pred_mean for o in outs])
    bps = np.concatenate([o.pred_sigma for o in outs])
    bn = np.concatenate([o.extras["nis"] for o in outs])
    for i in range(len(t)):
        e = a.update(float(t[i]), z[i])
        f = a.predict(hz)
        # same arithmetic in a different order (blocked products): round-off only
        np.testing.assert_allclose(e.mean, bm[i], rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(e.sigma, bs[i], rtol=1e-12)
        np.testing.assert_allclose(f.mean, bp[i], rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(f.sigma, bps[i], rtol=1e-12)
        if np.isfinite(bn[i]):
            assert e.extras["nis"] == pytest.approx(bn[i], rel=1e-9)


def test_sigma_is_the_filters_posterior_and_eq_80b(record):
    model, rec, z = record
    est = ReportKF()
    est.start(_ctx(), rng=np.random.default_rng(0))
    des = design_discrete(model, measured=list(CH), V=V, dt=DT)
    e = est.update(0.0, rec.z[0])
    Cd = model.output_rows(OUTS)
    np.testing.assert_allclose(e.sigma, np.sqrt(np.diag(Cd @ des.P_post @ Cd.T)), rtol=1e-9)
    tau = np.array([2.0, 5.0, 10.0])
    f = est.predict(tau)
    ref = Predictor(model, tau=tau, outputs=OUTS).sigma(P0=des.P_post)  # eq 80b
    np.testing.assert_allclose(f.sigma, ref, rtol=1e-12)


def test_runner_per_sample_and_block_paths_give_the_same_scores():
    scn = load_scenario("dd963_sry_ss5_model")
    scn = replace(scn, truth=replace(scn.truth, duration_s=400.0))
    a = runner.run_scenario(scn, engine="linear")
    b = runner.run_scenario(scn, engine="linear", truth=a.truth_data, per_sample=True)
    for d in OUTS:
        assert b.scores.to_dict()["estimation"][d]["rms_error"] == pytest.approx(a.scores.to_dict()["estimation"][d]["rms_error"], rel=1e-9)
        for h in ("2s", "5s", "10s"):
            assert b.scores.to_dict()["prediction"][h][d]["rms_error"] == pytest.approx(
                a.scores.to_dict()["prediction"][h][d]["rms_error"], rel=1e-9)
    assert b.scores.to_dict()["estimator"]["kind"] == "report-kf" and "sea" in b.scores.to_dict()["estimator"]["knows"]


@pytest.mark.slow
def test_oracle_is_the_filter_of_the_truths_own_model():
    """``oracle`` = the Kalman filter of the truth's linearisation: on a model-consistent truth it equals
    ``report-kf`` designed at the truth's sea (the same filter, to round-off), and with report-kf designed
    at the wrong ωm (0.72 against the sea's 0.52 rad/s) the oracle's error is smaller in every DOF, by more
    than the paired difference's noise: both are scored on one truth record, and the matched filter's error
    is the minimum-variance one (the report's Figs 4.8-4.10 show the mismatch costs 10-60 %)."""
    scn = load_scenario("dd963_sry_wm_mismatch")
    scn = replace(scn, truth=replace(scn.truth, duration_s=900.0))
    mis = runner.run_scenario(scn, engine="linear")
    ora = runner.run_scenario(scn, engine="linear", truth=mis.truth_data, estimator="oracle")
    matched = replace(scn, filter=replace(scn.filter, design=replace(scn.filter.design, wm_rad_s=0.52)))
    kf = runner.run_scenario(matched, engine="linear", truth=mis.truth_data)
    assert ora.scores.to_dict()["estimator"]["kind"] == "oracle" and "truth model" in ora.scores.to_dict()["estimator"]["knows"]
    for d in OUTS:
        o, k, m = (r.scores.to_dict()["estimation"][d]["rms_error"] for r in (ora, kf, mis))
        assert o == pytest.approx(k, rel=1e-9)
        assert o < 0.97 * m, (d, o, m)
    with pytest.raises(Exception, match="oracle.*model-consistent"):
        phys = load_scenario("dd963_sry_ss5_physics")
        runner.run_scenario(replace(phys, truth=replace(phys.truth, duration_s=300.0)), estimator="oracle")


# --------------------------------------------------------------------------- gaps in the times
@pytest.mark.parametrize("mode", ["steady", "time-varying"])
def test_a_dropped_sample_is_a_missing_step(record, mode):
    """A record with samples left out (one, and a run of 40) equals the record with those samples NaN: the filter
    is fixed-step, so a gap of k − 1 samples is k − 1 steps of missing data.  Per sample and in blocks, which cut
    across the gaps; the same recursion with the steps in other calls and products: round-off, rtol 1e-10 as above."""
    model, rec, z = record
    t = rec.t
    drop = np.zeros(len(t), dtype=bool)
    drop[[100, 101 + 50]] = True
    drop[300:340] = True
    nan = z.copy()
    nan[drop] = np.nan
    a, b, c = ReportKF(mode=mode), ReportKF(mode=mode), ReportKF(mode=mode)
    for e in (a, b, c):
        e.start(_ctx(), rng=np.random.default_rng(0))
    hz = np.array([0.0, 5.0])
    want = [a.update(float(t[i]), nan[i]) for i in range(len(t))]
    keep = np.flatnonzero(~drop)
    got = [b.update(float(t[i]), z[i]) for i in keep]
    for i, e in zip(keep, got):  # one run_filter over the missing steps and the sample against one call each
        np.testing.assert_allclose(e.mean, want[i].mean, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(e.sigma, want[i].sigma, rtol=1e-12)
    tk, zk = t[keep], z[keep]
    outs = [c.update_many(tk[i:i + 97], zk[i:i + 97], hz) for i in range(0, len(tk), 97)]
    bm = np.concatenate([o.mean for o in outs])
    np.testing.assert_allclose(bm, np.array([want[i].mean for i in keep]), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(np.concatenate([o.sigma for o in outs]), np.array([want[i].sigma for i in keep]),
                               rtol=1e-12)
    assert a.n_gap_resets == b.n_gap_resets == c.n_gap_resets == 0


def test_a_gap_of_ten_hours_restarts_from_the_prior(record, caplog):
    """10 h without samples (more than the model's memory, 36 slowest decay times, ~1 h here): the filter restarts
    from its prior, x̂ = 0 and the stationary covariance X, with a warning; the sample after the gap is then the
    pure core's update of (0, X) (kf_update, to round-off), and every output is finite.  Per sample and in a block."""
    from shipcast.estimation.kalman import kf_update

    model, rec, z = record
    t = rec.t.copy()
    t[300:] += 36_000.0
    zz = rec.z
    des = design_discrete(model, measured=list(CH), V=V, dt=DT)
    Cd = model.output_rows(OUTS)
    ref = kf_update(np.zeros(model.n_states), des.X, zz[300], des.H, des.Rd)
    for batch in (False, True):
        est = ReportKF(mode="time-varying")
        est.start(_ctx(), rng=np.random.default_rng(0))
        assert est.reset_after_s < 36_000.0
        with caplog.at_level("WARNING", logger="shipcast.estimation.report.report_kf"):
            if batch:
                o = est.update_many(t, zz, np.array([2.0]))
                mean, sig = o.mean, o.sigma
            else:
                es = [est.update(float(t[i]), zz[i]) for i in range(len(t))]
                mean, sig = np.array([e.mean for e in es]), np.array([e.sigma for e in es])
        assert "restarts from its prior" in caplog.text and est.n_gap_resets == 1
        assert np.isfinite(mean).all() and np.isfinite(sig).all()
        np.testing.assert_allclose(mean[300], Cd @ ref.x, rtol=1e-9, atol=1e-12 * np.abs(Cd @ ref.x).max())
        np.testing.assert_allclose(sig[300], np.sqrt(np.diag(Cd @ ref.P @ Cd.T)), rtol=1e-9)
        caplog.clear()


def test_a_time_not_after_the_last_is_refused():
    est = ReportKF()
    est.start(_ctx(), rng=np.random.default_rng(0))
    est.update(1.0, np.zeros(3))
    with pytest.raises(EstimatorError, match=r"t = 1.0 s is not after the previous sample \(1.0 s\)"):
        est.update(1.0, np.zeros(3))
