"""adaptive-kf: the filter that learns the sea (issue 12), on model-consistent data and on the MuJoCo truth.

References: the matched filter (the report's filter designed at the true sea, run on the same record)
is the optimum the adaptive filter is held to; the sea estimates are held to their Cramér–Rao bounds,
whose calibration against the spread over seeds is measured in bench/bench_adaptive.py
(notes/validation_adaptive.md).  Records are 20 min (scored after 10 min) to keep the file cheap.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipcast.estimation import design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.estimation.sea.estimator import DEFAULT_GUESS, AdaptiveKF, make_adaptive_kf
from shipcast.estimation.sea.integrity import IntegrityMonitor
from shipcast.estimation.kalman import EstimationError, FilterStateError
from shipcast.estimation.protocol import Estimator, EstimatorContext, EstimatorError, load_estimator
from shipcast.models import build_model

DT = 0.1
U_SRY = 15.5 * 0.3048
U_HP = 21.0 * 0.3048
HS = 10.0 * 0.3048
DOFS = {"sway-roll-yaw": ("sway", "roll", "yaw"), "heave-pitch": ("heave", "pitch")}


class StandInVessel:
    """The Vessel interface's filter_model, as the lead's DD963Vessel will offer it."""

    def filter_model(self, group, *, speed_m_s, heading_rad, hs_m, wm_rad_s, sea_variant=None, deck_point=None):
        return build_model(group, speed=speed_m_s, heading=heading_rad, hs=hs_m, wm=wm_rad_s)


def _ctx(group, speed, outputs=None):
    dofs = DOFS[group]
    V = report_noise(group)
    return EstimatorContext(channels=dofs, channel_units={d: ("m" if d in ("heave", "sway") else "rad") for d in dofs},
                            noise_variance={c: V[c] / DT for c in dofs}, dt_s=DT, outputs=outputs or dofs, group=group,
                            speed_m_s=speed, vessel_object=StandInVessel())


def _record(group, *, speed, heading, wm, minutes, seed, calibration=None):
    model = build_model(group, speed=speed, heading=heading, hs=HS, wm=wm)
    dofs = DOFS[group]
    rec = simulate_sampled(model, dt=DT, n_steps=int(minutes * 60 / DT), rng=np.random.default_rng(seed),
                           measured=dofs, V=report_noise(group), calibration=calibration)
    y = rec.y[:, [model.output_index(d) for d in dofs]]
    return model, rec, y


def _run(est, ctx, z):
    est.start(ctx, rng=np.random.default_rng(0))
    N, k = z.shape[0], len(ctx.outputs)
    mean, sig = np.empty((N, k)), np.empty((N, k))
    extras = []
    for i in range(N):
        e = est.update(i * DT, z[i])
        mean[i], sig[i] = e.mean, e.sigma
        extras.append(e.extras)
    return mean, sig, extras


def _fixed(group, *, speed, heading, wm, z):
    """The report's steady filter at (heading, wm), Hs = 10 ft, run on z: (N, k) estimates."""
    m = build_model(group, speed=speed, heading=heading, hs=HS, wm=wm)
    f = design_discrete(m, measured=DOFS[group], V=report_noise(group), dt=DT)
    return run_filter(f, z, mode="steady").outputs(DOFS[group])


@pytest.fixture(scope="module")
def sry():
    """Sway-roll-yaw at 45°, ωm 0.72 rad/s, 20 min, started from the default guess."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=20, seed=11)
    est = AdaptiveKF()
    mean, sig, extras = _run(est, _ctx("sway-roll-yaw", U_SRY), rec.z)
    matched = _fixed("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, z=rec.z)
    return dict(rec=rec, y=y, est=est, mean=mean, sig=sig, extras=extras, matched=matched)


def _after_10_min(a):
    return a[int(600 / DT):]


def test_default_guess_is_not_the_shipped_seas():
    # the shipped scenarios' seas: 0.72 / 0.52 rad/s, 10 ft, 0 / 45 deg
    assert DEFAULT_GUESS["wm_rad_s"] not in (0.72, 0.52)
    assert abs(DEFAULT_GUESS["hs_m"] - HS) > 0.5
    assert all(abs(DEFAULT_GUESS["heading_rad"] - math.radians(h)) > math.radians(10) for h in (0, 45, 90))


def test_sry_rms_within_5_percent_of_matched_and_sigma_honest(sry):
    e_a = _after_10_min(sry["mean"] - sry["y"])
    e_m = _after_10_min(sry["matched"] - sry["y"])
    ratio = np.sqrt((e_a**2).mean(0) / (e_m**2).mean(0))
    # issue 12: within 5 % of the matched filter in every DOF after 10 min
    assert np.all(ratio <= 1.05), ratio
    # error/σ per DOF: the criterion band [0.85, 1.2]; its sampling error over 6000 correlated samples
    # (correlation times of a few wave periods, ~100 independent samples) is ~7 %, inside the band
    es = np.sqrt(((e_a / _after_10_min(sry["sig"])) ** 2).mean(0))
    assert np.all((es >= 0.85) & (es <= 1.2)), es


def test_sry_sea_estimate_within_its_bounds(sry):
    ex = sry["extras"][-1]
    # 3 σ of the Cramér–Rao bound at the end of the record (the bench shows the bound is the spread
    # over seeds); and the absolute bounds where a 20-min record supports them
    assert abs(ex["sea.wm"] - 0.72) <= 3 * ex["sea.wm.sigma"]
    assert abs(ex["sea.hs"] - HS) <= 3 * ex["sea.hs.sigma"]
    assert abs(ex["sea.heading"] - math.radians(45)) <= max(3 * ex["sea.heading.sigma"], math.radians(10))
    assert ex["sea.wm.sigma"] < 0.05 * 0.72  # the bound itself is below the 5 %
    assert abs(ex["sea.heading"] - math.radians(45)) <= math.radians(10)
    fin = sry["est"].sea_estimate()
    assert fin["wm_rad_s"] == ex["sea.wm"] and fin["heading_rad"] == ex["sea.heading"]
    assert set(fin) >= {"wm_rad_s", "hs_m", "heading_rad", "heading_crb_rad"}


def test_sry_extras_and_no_false_alarm(sry):
    keys = {"sea.wm", "sea.wm.sigma", "sea.hs", "sea.hs.sigma", "sea.heading", "sea.heading.sigma", "integrity",
            "integrity.nis_window", "nis"}
    assert keys <= set(sry["extras"][0])
    # before the first fit the default guess is reported, with no σ
    assert sry["extras"][0]["sea.wm"] == DEFAULT_GUESS["wm_rad_s"] and math.isnan(sry["extras"][0]["sea.wm.sigma"])
    flags = np.array([x["integrity"] for x in sry["extras"]])
    assert flags.sum() == 0  # a model-consistent record never trips the 2x NIS-ratio test
    r = np.array([x["integrity.nis_window"] for x in sry["extras"]])[int(600 / DT):]
    # window NIS ratio of 300 samples x 3 channels: mean 1, σ ≈ √(2/900) = 0.05
    assert abs(r.mean() - 1.0) < 0.1


def test_heave_pitch_head_seas_reports_heading_bound_not_value():
    # seed 100: the 95 % interval holds the truth for 95 % of seeds, not all (bench/bench_adaptive.py
    # measures the rate over seeds)
    model, rec, y = _record("heave-pitch", speed=U_HP, heading=0.0, wm=0.72, minutes=20, seed=100)
    est = AdaptiveKF()
    mean, sig, extras = _run(est, _ctx("heave-pitch", U_HP), rec.z)
    matched = _fixed("heave-pitch", speed=U_HP, heading=0.0, wm=0.72, z=rec.z)
    e_a, e_m = _after_10_min(mean - y), _after_10_min(matched - y)
    assert np.all(np.sqrt((e_a**2).mean(0) / (e_m**2).mean(0)) <= 1.05)
    es = np.sqrt(((e_a / _after_10_min(sig)) ** 2).mean(0))
    assert np.all((es >= 0.85) & (es <= 1.2)), es
    ex = extras[-1]
    # head seas: the heading is barely identifiable; its bound is reported, the value is not
    assert math.isnan(ex["sea.heading"]) and ex["sea.heading.sigma"] > math.radians(15)
    fin = est.sea_estimate()
    assert fin["heading_rad"] is None and fin["heading_interval_rad"][0] == 0.0
    assert abs(ex["sea.wm"] - 0.72) <= 3 * ex["sea.wm.sigma"] and abs(ex["sea.hs"] - HS) <= 3 * ex["sea.hs.sigma"]


def test_wm_mismatch_gap_closed():
    # the sea at 0.52 rad/s; the fixed filter assumes 0.72 (dd963_sry_wm_mismatch)
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.52, minutes=20, seed=3)
    mean, sig, extras = _run(AdaptiveKF(), _ctx("sway-roll-yaw", U_SRY), rec.z)
    rms = lambda est: np.sqrt((_after_10_min(est - y) ** 2).mean(0))  # noqa: E731
    wrong = rms(_fixed("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, z=rec.z))
    right = rms(_fixed("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.52, z=rec.z))
    closed = (wrong - rms(mean)) / (wrong - right)
    assert np.all(wrong > right)
    assert np.all(closed >= 0.75), closed  # issue 12: >= 75 % of the gap in every DOF


def test_integrity_flags_a_disconnected_roll_sensor():
    # roll reads noise only (calibration 0, dd963_sry_roll_disconnected) from t = 10 min
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=20, seed=7)
    _, rec0, _ = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=20, seed=7,
                         calibration={"roll": 0.0})
    k0 = int(600 / DT)
    z = rec.z.copy()
    z[k0:, 1] = rec0.z[k0:, 1]
    mean, sig, extras = _run(AdaptiveKF(), _ctx("sway-roll-yaw", U_SRY), z)
    flags = np.array([x["integrity"] for x in extras])
    assert flags[:k0].sum() == 0
    fired = np.flatnonzero(flags[k0:])
    # the per-channel test averages ν²/S over 300 s: a ratio that steps to ~1.15 crosses 1.10 after
    # ~300·ln 3 ≈ 330 s; allow one averaging time more
    assert fired.size and fired[0] * DT <= 600.0, fired[:1]
    assert flags[k0 + fired[0]:].mean() > 0.9


def test_missing_channel_is_skipped_and_flagged():
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=4, seed=8)
    z = rec.z.copy()
    z[1200:, 1] = np.nan  # roll disconnected (NaN) after 2 min
    mean, sig, extras = _run(AdaptiveKF(), _ctx("sway-roll-yaw", U_SRY), z)
    assert np.all(np.isfinite(mean)) and np.all(np.isfinite(sig))
    # on one design (no sea fit) the time-varying covariance of the skipped channel can only grow:
    # less information, never a smaller σ (the report's roll sensor is weak, σ_v = 0.045 rad, and sway
    # and yaw inform roll through the model, so it grows by a little)
    _, s_miss, _ = _run(AdaptiveKF(first_fit_s=1e9), _ctx("sway-roll-yaw", U_SRY), z)
    _, s_full, _ = _run(AdaptiveKF(first_fit_s=1e9), _ctx("sway-roll-yaw", U_SRY), rec.z)
    assert np.all(s_miss[1300:, 1] > s_full[1300:, 1])
    np.testing.assert_allclose(s_miss[:1200], s_full[:1200], rtol=1e-12)
    assert extras[-1]["integrity"] == 1.0


def test_same_input_same_bits():
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=3, seed=9)
    a = _run(AdaptiveKF(first_fit_s=60.0, refit_s=30.0), _ctx("sway-roll-yaw", U_SRY), rec.z)
    b = _run(AdaptiveKF(first_fit_s=60.0, refit_s=30.0), _ctx("sway-roll-yaw", U_SRY), rec.z)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_predict_shapes_and_deck_outputs_nan():
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=1, seed=10)
    est = load_estimator("shipcast.estimation.sea.estimator:AdaptiveKF")
    assert isinstance(est, Estimator)  # the runtime-checkable protocol
    outputs = ("sway", "roll", "yaw", "deck.lateral")
    info = est.start(_ctx("sway-roll-yaw", U_SRY, outputs=outputs), rng=np.random.default_rng(0))
    assert info.estimates == ("sway", "roll", "yaw") and info.has_sigma
    for i in range(50):
        e = est.update(i * DT, rec.z[i])
    assert e.mean.shape == (4,) and math.isnan(e.mean[3]) and np.all(np.isfinite(e.mean[:3]))
    fc = est.predict(np.array([0.0, 2.0, 5.0, 60.0]))
    assert fc.mean.shape == (4, 4) and fc.sigma.shape == (4, 4)
    np.testing.assert_allclose(fc.mean[0, :3], e.mean[:3], rtol=1e-12)  # τ = 0 is the estimate
    s = fc.sigma[:, :3]
    assert np.all(np.diff(s, axis=0) >= -1e-12)  # σ grows with the horizon


def test_bad_params_and_context():
    with pytest.raises(EstimatorError, match="window_s"):
        AdaptiveKF(window_s=-1.0)
    with pytest.raises(EstimatorError, match="unknown param"):
        make_adaptive_kf(windw_s=600.0)
    with pytest.raises(EstimatorError, match="vessel_object"):
        ctx = _ctx("sway-roll-yaw", U_SRY)
        AdaptiveKF().start(EstimatorContext(**{**ctx.__dict__, "vessel_object": None}), rng=np.random.default_rng(0))
    est = AdaptiveKF()
    est.start(_ctx("sway-roll-yaw", U_SRY), rng=np.random.default_rng(0))
    with pytest.raises(EstimatorError, match="shape"):
        est.update(0.0, np.zeros(2))
    with pytest.raises(EstimationError, match="integrity threshold"):
        IntegrityMonitor(window=10, n_channels=3, threshold=0.5)


@pytest.mark.slow
def test_report_physics_sigma_closer_to_honest():
    """MuJoCo truth, report physics, sway-roll-yaw nominal (dd963_sry_ss5_physics), 20 min."""
    from shipcast.truth import simulate
    from shipcast.truth.config import SeaConfig, SensorConfig, TruthConfig

    dofs = DOFS["sway-roll-yaw"]
    V = report_noise("sway-roll-yaw")
    cfg = TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=U_SRY, heading=math.radians(45),
                      sea=SeaConfig(hs=HS, wm=0.72), duration=1200.0, dt=0.01,
                      sensors=SensorConfig(channels=dofs, dt=DT, noise_intensity=V))
    rec = simulate(cfg, np.random.default_rng(1983))
    z = np.column_stack([rec.measured[d] for d in dofs])
    y = np.column_stack([rec.truth[d][::10] for d in dofs])
    mean, sig, extras = _run(AdaptiveKF(), _ctx("sway-roll-yaw", U_SRY), z)
    es = np.sqrt(((_after_10_min(mean - y) / _after_10_min(sig)) ** 2).mean(0))
    # the report filter at the nominal sea: error/σ of yaw 1.82 (notes/validation_bench.md); sway and roll
    # meet the band, yaw does not yet (notes/validation_adaptive.md)
    assert 0.85 <= es[0] <= 1.2 and 0.85 <= es[1] <= 1.2, es
    assert es[2] < 1.6, es


def test_unit_response_schur_path_equals_batched_solve():
    from shipcast.estimation.sea.likelihood.whittle import unit_response

    m = build_model("sway-roll-yaw", speed=U_SRY, heading=0.8, hs=1.0, wm=0.72)
    w = np.linspace(0.05, 3.2, 400)
    rows = m.output_rows(DOFS["sway-roll-yaw"])
    # the naive reference: one LU solve per frequency
    M = 1j * w[:, None, None] * np.eye(m.n_states)[None] - m.A[None]
    X = np.linalg.solve(M, np.broadcast_to(m.G.astype(complex), (w.size,) + m.G.shape))
    ref = np.einsum("pn,jnq->jpq", rows, X) * np.sqrt(np.diag(m.W) / (2 * math.pi))
    np.testing.assert_allclose(unit_response(m, rows, w), ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_lattice_profile_likelihood_equals_the_full_whittle_likelihood():
    """The rank-≤p eigen form of the lattice (fast path) against the full Whittle likelihood
    −Σ_j [log det S_j + tr(S_j⁻¹ Ī_j)] (reference): their differences between models agree."""
    from shipcast.estimation.sea.likelihood.whittle import FrequencyBins, SeaLattice, periodogram, whittle_loglik

    dofs = DOFS["sway-roll-yaw"]
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=10, seed=12)
    V = report_noise("sway-roll-yaw")
    Nd = np.array([V[c] for c in dofs]) / (2 * math.pi)
    bins = FrequencyBins.make(n=rec.z.shape[0], dt=DT, lo=0.2, hi=3.0)
    lat = SeaLattice(build=lambda w, f: build_model("sway-roll-yaw", speed=U_SRY, heading=f, hs=1.0, wm=w),
                     rows=lambda m: m.output_rows(dofs), bins=bins, noise_density=Nd,
                     wm_nodes=np.array([0.6, 0.72]), phi_nodes=np.radians([45.0, 60.0]))
    d, frac = periodogram(rec.z, bins)
    D = d[None]
    nodes = [(1, 0), (0, 1)]
    s, ll = lat._evaluate(nodes, D, 1.0)
    ref = [whittle_loglik([lat.spectrum(*n)], [si], Nd, D, weight=1.0) for n, si in zip(nodes, s)]
    np.testing.assert_allclose(ll[0] - ll[1], ref[0] - ref[1], rtol=1e-9)
    # and the profiled s is the maximiser of the reference likelihood along s
    for n, si in zip(nodes, s):
        f = [whittle_loglik([lat.spectrum(*n)], [si * c], Nd, D, weight=1.0) for c in (0.99, 1.0, 1.01)]
        assert f[1] >= max(f[0], f[2])


def test_profile_scale_equals_the_scoring_fit_of_hs_alone():
    """Hs² by the eigen-form Newton iteration (fast path, what the refit uses) against Fisher scoring of
    the full Whittle likelihood with one component (reference, ``fit_scale_and_model_error``, which stops
    at a relative step of 1e-7): equal to that tolerance, on one and on several averaged segments."""
    from shipcast.estimation.sea.likelihood.whittle import (FrequencyBins, SeaLattice, fit_scale_and_model_error, periodogram,
                                             profile_scale)

    dofs = DOFS["sway-roll-yaw"]
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=10, seed=13)
    V = report_noise("sway-roll-yaw")
    Nd = np.array([V[c] for c in dofs]) / (2 * math.pi)
    n = rec.z.shape[0] // 2
    bins = FrequencyBins.make(n=n, dt=DT, lo=0.2, hi=3.0)
    lat = SeaLattice(build=lambda w, f: build_model("sway-roll-yaw", speed=U_SRY, heading=f, hs=1.0, wm=w),
                     rows=lambda m: m.output_rows(dofs), bins=bins, noise_density=Nd,
                     wm_nodes=np.array([0.66, 0.72]), phi_nodes=np.radians([45.0, 52.5]))
    D = np.stack([periodogram(rec.z[:n], bins)[0], periodogram(rec.z[n:], bins)[0]])
    for node in ((1, 0), (0, 1)):
        M = lat.spectrum(*node)
        for d in (D[:1], D):
            ref = fit_scale_and_model_error([M], Nd, d, weight=0.7, s0=1.0)[0][0]
            assert profile_scale(M, Nd, d, weight=0.7) == pytest.approx(ref, rel=1e-6)


@pytest.mark.slow
def test_the_runner_scores_adaptive_kf_by_import_path():
    """Through the testbench's estimator seam (run_scenario, DD963Vessel.filter_model): the ωm-mismatch
    scenario, 20 min of the linear engine, scored after 10 min."""
    import dataclasses

    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import load_scenario, scenarios_dir

    scn = load_scenario(scenarios_dir() / "dd963_sry_wm_mismatch.toml")
    scn = scn.with_(truth=dataclasses.replace(scn.truth, duration_s=1200.0),
                    scoring=dataclasses.replace(scn.scoring, skip_s=600.0))
    def scores(res):
        sc = res.scores
        return sc.to_dict() if hasattr(sc, "to_dict") else sc

    fixed = scores(run_scenario(scn, engine="linear"))
    adapt = scores(run_scenario(scn, engine="linear", estimator="shipcast.estimation.sea.estimator:AdaptiveKF"))
    for dof in ("sway", "roll", "yaw"):
        assert adapt["estimation"][dof]["rms_error"] < fixed["estimation"][dof]["rms_error"]
    nees = adapt["consistency"]["nees"]
    assert nees["in_band"], nees  # the band from the NEES series' own autocorrelation (scores.nees_score)


@pytest.mark.parametrize("outputs", [None, ("sway", "roll", "yaw", "deck.lateral")])
@pytest.mark.slow
def test_update_many_equals_the_per_sample_path(outputs):
    """The batch path (what the testbench calls) against update + predict per sample, on a record that
    goes through every branch: fits and redesigns (short window and refit period), stored windows,
    dropouts (the time-varying covariance and back to steady), the per-channel test after matching_s,
    a roll channel that reads noise (the alarms), blocks of uneven length, and an output the estimator
    leaves NaN.  The two paths differ only in the order of floating-point operations (F x + K z against
    Φx + K(z − HΦx), one matmul against many mat-vecs), and the filter is stable, so they agree to
    round-off: rtol 1e-9 (and 1e-9 of each quantity's scale near zero) leaves 10⁶ ulps of room for
    that and is far below any modelling effect."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=8, seed=21)
    z = rec.z.copy()
    z[[700, 701, 2300], 0] = np.nan
    z[3000:3040, 2] = np.nan
    z[3500:, 1] = 0.05 * np.random.default_rng(3).standard_normal(z.shape[0] - 3500)
    params = dict(window_s=120.0, first_fit_s=60.0, refit_s=30.0, matching_s=60.0)
    horizons = np.array([0.0, 2.0, 5.0])
    ctx = _ctx("sway-roll-yaw", U_SRY, outputs=outputs)
    t = np.arange(z.shape[0]) * DT
    a = AdaptiveKF(**params)
    a.start(ctx, rng=np.random.default_rng(0))
    N, k = z.shape[0], len(ctx.outputs)
    mean, sig, pm, ps = np.empty((N, k)), np.empty((N, k)), np.empty((N, 3, k)), np.empty((N, 3, k))
    ext: dict[str, np.ndarray] = {}
    cov = np.full((N, 3, 3), np.nan)
    for i in range(N):
        e = a.update(t[i], z[i])
        f = a.predict(horizons)
        mean[i], sig[i], pm[i], ps[i] = e.mean, e.sigma, f.mean, f.sigma
        if e.cov is not None:
            cov[i] = e.cov
        for key, v in e.extras.items():
            ext.setdefault(key, np.empty(N))[i] = v
    b = AdaptiveKF(**params)
    b.start(ctx, rng=np.random.default_rng(0))
    outs = [b.update_many(t[i0:i1], z[i0:i1], horizons) for i0, i1 in zip([0, 1, 777, 2500, 4001],
                                                                         [1, 777, 2500, 4001, N])]
    cat = lambda name: np.concatenate([getattr(o, name) for o in outs])  # noqa: E731
    for got, want in ((cat("mean"), mean), (cat("sigma"), sig), (cat("pred_mean"), pm), (cat("pred_sigma"), ps)):
        # atol: 1e-9 of the quantity's scale (a forecast crossing zero has no relative precision)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.nanmax(np.abs(want)))
    if outputs is None:  # the covariance of the motions, where update gives one
        np.testing.assert_allclose(cat("cov"), cov, rtol=1e-9, atol=1e-9 * np.abs(cov).max())
    else:
        assert all(o.cov is None for o in outs)
    assert set(outs[-1].extras) == set(ext)
    for key, want in ext.items():
        got = np.concatenate([o.extras[key] for o in outs])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.nanmax(np.abs(want)), err_msg=key)
    assert ext["integrity"].any() and not ext["integrity"].all()  # both states were exercised
    assert b.n_fits == a.n_fits > 5 and b.n_redesigns == a.n_redesigns > 0
    assert b.n_bulk > 0.75 * N  # the bulk path did most of the work (not the start-up and the dropouts)
    # the sea fits see the same buffer up to the dropouts' imputed values (the prediction, to round-off)
    sa, sb = a.sea_estimate(), b.sea_estimate()
    assert sa.keys() == sb.keys()
    for key in ("wm_rad_s", "hs_m", "heading_rad", "wm_sigma_rad_s", "hs_sigma_m", "heading_crb_rad",
                "heading_interval_rad"):
        np.testing.assert_allclose(np.asarray(sb[key], float), np.asarray(sa[key], float), rtol=1e-9, err_msg=key)
    assert sb["n_sea_changes"] == sa["n_sea_changes"]


def _run_many(est, ctx, t, z, horizons, cuts):
    """update_many over the blocks [cuts[i], cuts[i + 1]) of (t, z): mean, sigma, pred_mean (N, …) and extras."""
    est.start(ctx, rng=np.random.default_rng(0))
    outs = [est.update_many(t[i0:i1], z[i0:i1], horizons) for i0, i1 in zip(cuts[:-1], cuts[1:])]
    cat = lambda name: np.concatenate([getattr(o, name) for o in outs])  # noqa: E731
    return cat("mean"), cat("sigma"), cat("pred_mean"), {k: np.concatenate([o.extras[k] for o in outs])
                                                        for k in outs[-1].extras}


@pytest.mark.slow
def test_a_value_that_is_no_measurement_is_taken_as_missing(caplog):
    """±inf, 1e308 (an overflow code) and NaN in the middle of a record, in update and in update_many: each is
    taken as missing, so the outputs after it are finite and those of the record with that value NaN: the same
    bits per sample (the same arithmetic on the same NaN), and 1e-9 (the batch test's round-off) on the batch
    path.  Fits at 60 s and every 30 s, so that fits and redesigns follow the faults."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=4, seed=5)
    params = dict(window_s=120.0, first_fit_s=60.0, refit_s=30.0, matching_s=60.0)
    ctx = _ctx("sway-roll-yaw", U_SRY)
    faults = {(900, 1): np.inf, (1300, 0): 1e308, (1310, 2): -np.inf, (1500, 2): np.nan}
    bad, missing = rec.z.copy(), rec.z.copy()
    for (i, j), v in faults.items():
        bad[i, j], missing[i, j] = v, np.nan
    with caplog.at_level("WARNING", logger="shipcast.estimation.sea.estimator"):
        est = AdaptiveKF(**params)
        got = _run(est, ctx, bad)
    assert "not a measurement" in caplog.text and est.n_bad.tolist() == [1, 1, 1]
    want = _run(AdaptiveKF(**params), ctx, missing)
    assert np.isfinite(got[0]).all() and np.isfinite(got[1]).all()
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    t = np.arange(bad.shape[0]) * DT
    horizons = np.array([0.0, 5.0])
    cuts = [0, 1, 800, 1305, bad.shape[0]]
    gb = _run_many(AdaptiveKF(**params), ctx, t, bad, horizons, cuts)
    gm = _run_many(AdaptiveKF(**params), ctx, t, missing, horizons, cuts)
    assert all(np.isfinite(a).all() for a in gb[:3])
    for a, b in zip(gb[:3], gm[:3]):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(gb[0], got[0], rtol=1e-9, atol=1e-9 * np.abs(got[0]).max())
    np.testing.assert_allclose(gb[1], got[1], rtol=1e-9)


@pytest.mark.slow
def test_a_dropped_sample_is_a_missing_step():
    """Samples left out of the times (one, and a run of 40) give the outputs of the record with them NaN: the filter
    is fixed-step, so a gap of k − 1 samples is k − 1 steps of missing data (fits, stored windows and imputed rows
    included).  Per sample: the same arithmetic on the same NaN, 1e-12 for the times' round-off (t₀ + jΔt against
    iΔt; the gaps are away from the fit times, so no event moves); update_many, in blocks cut across the gaps,
    against it to the batch test's 1e-9."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=4, seed=6)
    params = dict(window_s=120.0, first_fit_s=60.0, refit_s=30.0, matching_s=60.0)
    ctx = _ctx("sway-roll-yaw", U_SRY)
    z, t = rec.z, np.arange(rec.z.shape[0]) * DT
    drop = np.zeros(len(t), dtype=bool)
    drop[1234] = True
    drop[2000:2040] = True
    nan = z.copy()
    nan[drop] = np.nan
    want = _run(AdaptiveKF(**params), ctx, nan)
    keep = np.flatnonzero(~drop)
    a = AdaptiveKF(**params)
    a.start(ctx, rng=np.random.default_rng(0))
    got = [a.update(t[i], z[i]) for i in keep]
    np.testing.assert_allclose([e.mean for e in got], want[0][keep], rtol=1e-12, atol=1e-12 * np.abs(want[0]).max())
    np.testing.assert_allclose([e.sigma for e in got], want[1][keep], rtol=1e-12)
    b = _run_many(AdaptiveKF(**params), ctx, t[keep], z[keep], np.array([0.0, 5.0]), [0, 1, 1000, 1990, len(keep)])
    np.testing.assert_allclose(b[0], want[0][keep], rtol=1e-9, atol=1e-9 * np.abs(want[0]).max())
    np.testing.assert_allclose(b[1], want[1][keep], rtol=1e-9)
    assert a.n_gap_resets == 0 and a.n_fits > 3


@pytest.mark.slow
def test_a_gap_of_ten_hours_restarts_from_the_prior(caplog):
    """10 h without samples, far past the filter's memory (~1 h: the sea memory, 36 slowest decay times): it
    restarts from its prior (x̂ = 0, the stationary covariance X of the design in use) with a warning, so the sample
    after the gap is the pure core's update of (0, X) (kf_update, to round-off); every output after it is finite,
    through the fits that follow.  Per sample and in update_many."""
    from shipcast.estimation.kalman import kf_update

    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=4, seed=7)
    params = dict(window_s=120.0, first_fit_s=60.0, refit_s=30.0, matching_s=60.0)
    ctx = _ctx("sway-roll-yaw", U_SRY)
    z, t = rec.z, np.arange(rec.z.shape[0]) * DT
    t[1500:] += 36_000.0
    for batch in (False, True):
        est = AdaptiveKF(**params)
        est.start(ctx, rng=np.random.default_rng(0))
        with caplog.at_level("WARNING", logger="shipcast.estimation.sea.estimator"):
            if batch:
                o = [est.update_many(t[:1500], z[:1500], np.array([2.0]))]
                d = est.filter.design
                o.append(est.update_many(t[1500:1501], z[1500:1501], np.array([2.0])))
            else:
                o = [est.update(t[i], z[i]) for i in range(1500)]
                d = est.filter.design
                o.append(est.update(t[1500], z[1500]))
        assert "restarts from its prior" in caplog.text and est.n_gap_resets == 1
        assert est.filter.design is d  # no fit between: the prior is this design's
        ref = kf_update(np.zeros(d.model.n_states), d.filt.X, z[1500], d.filt.H, d.filt.Rd)
        np.testing.assert_allclose(est.filter.x, ref.x, rtol=1e-9, atol=1e-12 * np.abs(ref.x).max())
        np.testing.assert_allclose(est.filter.P, 0.5 * (ref.P + ref.P.T), rtol=1e-9, atol=1e-12 * np.abs(ref.P).max())
        rest = (est.update_many(t[1501:], z[1501:], np.array([2.0])) if batch else
                [est.update(t[i], z[i]) for i in range(1501, len(t))])
        means = rest.mean if batch else np.array([e.mean for e in rest])
        sigmas = rest.sigma if batch else np.array([e.sigma for e in rest])
        assert np.isfinite(means).all() and np.isfinite(sigmas).all() and est.n_fits > 3
        caplog.clear()


def test_a_time_not_after_the_last_is_refused():
    est = AdaptiveKF()
    est.start(_ctx("sway-roll-yaw", U_SRY), rng=np.random.default_rng(0))
    est.update(1.0, np.zeros(3))
    with pytest.raises(EstimatorError, match=r"t = 1.0 s is not after the previous sample \(1.0 s\)"):
        est.update(1.0, np.zeros(3))


def test_a_non_finite_state_is_refused_not_carried():
    """The last line of defence behind the bad-value screen: a state that becomes non-finite raises
    FilterStateError naming the sample, in the per-sample step and in the block run."""
    est = AdaptiveKF()
    est.start(_ctx("sway-roll-yaw", U_SRY), rng=np.random.default_rng(0))
    f = est.filter
    f.redesign(f.design, np.zeros((8, 3)))  # on the steady gain: no kf_update to refuse the inf first
    with pytest.raises(FilterStateError, match="non-finite at sample 0"), np.errstate(invalid="ignore"):
        f.update(np.array([np.inf, 0.0, 0.0]), True)
    f.redesign(f.design, np.zeros((8, 3)))
    with pytest.raises(FilterStateError, match="non-finite at sample 3"), np.errstate(invalid="ignore"):
        f.run(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [np.inf, 0.0, 0.0]]))


@pytest.mark.parametrize("bad", [0, 1.5, "2", True])
def test_bad_blas_threads_names_the_param(bad):
    with pytest.raises(EstimatorError, match=r"blas_threads must be a whole number >= 1 or None, got"):
        AdaptiveKF(blas_threads=bad)


@pytest.mark.slow
def test_blas_threads_none_leaves_the_pool_and_gives_the_same_estimates():
    """blas_threads only scopes the BLAS pool: with None (no limit) the estimates are the same to round-off
    (a threaded BLAS may sum in another order: rtol 1e-9, as the batch test)."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=3, seed=9)
    a = _run(AdaptiveKF(first_fit_s=60.0, refit_s=30.0), _ctx("sway-roll-yaw", U_SRY), rec.z)
    b = _run(AdaptiveKF(first_fit_s=60.0, refit_s=30.0, blas_threads=None), _ctx("sway-roll-yaw", U_SRY), rec.z)
    np.testing.assert_allclose(b[0], a[0], rtol=1e-9, atol=1e-9 * np.abs(a[0]).max())
    np.testing.assert_allclose(b[1], a[1], rtol=1e-9)


@pytest.mark.slow
def test_the_runner_gives_the_same_scores_on_the_batch_and_the_per_sample_path():
    """run_scenario drives adaptive-kf through update_many unless told per_sample: the scores, the NEES
    from the estimator's own covariance included, must not depend on the path (rtol 1e-9, the batch test's
    round-off).  10 min of the linear engine, scored after 5 min (the first fits at 2 min are in)."""
    import dataclasses

    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import load_scenario, scenarios_dir

    scn = load_scenario(scenarios_dir() / "dd963_sry_wm_mismatch.toml")
    scn = scn.with_(truth=dataclasses.replace(scn.truth, duration_s=600.0),
                    scoring=dataclasses.replace(scn.scoring, skip_s=300.0))
    spec = "shipcast.estimation.sea.estimator:AdaptiveKF"
    a = run_scenario(scn, engine="linear", estimator=spec)
    b = run_scenario(scn, engine="linear", estimator=spec, truth=a.truth_data, per_sample=True)
    sa, sb = (r.scores.to_dict() if hasattr(r.scores, "to_dict") else r.scores for r in (a, b))
    for dof in ("sway", "roll", "yaw"):
        assert sb["estimation"][dof]["rms_error"] == pytest.approx(sa["estimation"][dof]["rms_error"], rel=1e-9)
        for h in ("2s", "5s", "10s"):
            assert sb["prediction"][h][dof]["rms_error"] == pytest.approx(sa["prediction"][h][dof]["rms_error"],
                                                                         rel=1e-9)
    na, nb = sa["consistency"]["nees"], sb["consistency"]["nees"]
    assert "covariance" in na["over"] and na["over"] == nb["over"]
    assert nb["mean"] == pytest.approx(na["mean"], rel=1e-9)


# --------------------------------------------------------------------------- model error below the wave band
def _lf_bins_and_density(n_bins=14):
    from shipcast.estimation.sea.likelihood.whittle import FrequencyBins, low_frequency_density

    bins = FrequencyBins.make(n=6000, dt=DT, lo=0.005, hi=0.15)
    assert bins.omega.size == n_bins  # 600-s window: ω_j = 2πj/600 s, j = 1 … 14
    return bins, low_frequency_density(bins, 6000, 0.02)


def _complex_gaussian(rng, S, K):
    """K independent draws of d ~ CN(0, S_j) per bin: (K, J, p)."""
    L = np.linalg.cholesky(S)  # (J, p, p)
    w = (rng.standard_normal((K,) + S.shape[:2]) + 1j * rng.standard_normal((K,) + S.shape[:2])) / math.sqrt(2)
    return np.einsum("jab,kjb->kja", L, w)


def test_fit_low_frequency_recovers_the_intensity_and_ignores_the_models_own_coherent_power():
    """Synthetic Whittle data (exact complex Gaussian periodogram ordinates, K = 40 windows of 14 bins):
    S_j = N + B_j + q g_j e_0 e_0ᵀ with B a rank-one coherent density across the three channels, as the
    report's model puts at low frequency in quartering seas.  (a) q is recovered within 4 of its
    standard errors from the Fisher information Σ_j K g_j² |S⁻¹_00|²; (b) with q = 0 the fit keeps
    nothing (ratio below the estimator's threshold 6: P ≈ 1e-3 under the χ̄² law, seeded) although B puts
    many times the noise in the sway channel — the test of a per-channel fit would have kept it."""
    from shipcast.estimation.sea.likelihood.whittle import fit_low_frequency

    bins, g = _lf_bins_and_density()
    rng = np.random.default_rng(5)
    Nd = np.array([1.4e-3, 3.2e-5, 3.2e-5])
    u = np.array([1.0, 0.05, 0.01])[None, :] * np.sqrt(50 * Nd[0] * np.exp(-bins.omega / 0.05))[:, None]
    B = u[:, :, None] * u[:, None, :]  # (J, 3, 3), rank one
    q = 2e-4  # sway: q g ≈ 28 N at 0.02 rad/s, 4 N at 0.06 rad/s (B: 41 N and 13 N there)
    S = B + np.diag(Nd)[None]
    S1 = S.copy()
    S1[:, 0, 0] += q * g
    K = 40
    qh, lr = fit_low_frequency(_complex_gaussian(rng, S1, K), Nd, g, [0, 2], weight=1.0, base=B)
    se = 1.0 / math.sqrt(K * np.sum(g * g * np.abs(np.linalg.inv(S1)[:, 0, 0]) ** 2))
    assert abs(qh[0] - q) < 4 * se, (qh, q, se)
    assert lr[0] > 6
    qh0, lr0 = fit_low_frequency(_complex_gaussian(rng, S, K), Nd, g, [0, 2], weight=1.0, base=B)
    assert np.all(B[:, 0, 0] > Nd[0])  # the model's own power dominates the sway noise at these bins
    assert lr0[0] < 6, (qh0, lr0)


def test_low_frequency_states_leave_a_right_model_unchanged(sry):
    """On the model-consistent record the low-frequency error is never kept (q_lf = 0): its states stay
    zero and the estimates equal those of the filter without them, to round-off of the larger Riccati
    solution (rtol 1e-7)."""
    fin = sry["est"].sea_estimate()
    assert all(v == 0.0 for v in fin["low_frequency_q"].values()), fin
    mean, sig, _ = _run(AdaptiveKF(lf_dofs=()), _ctx("sway-roll-yaw", U_SRY), sry["rec"].z)
    np.testing.assert_allclose(mean, sry["mean"], rtol=1e-7, atol=1e-7 * float(np.abs(sry["mean"]).max()))
    np.testing.assert_allclose(sig, sry["sig"], rtol=1e-7)


@pytest.mark.slow
def test_a_sway_drift_is_taken_by_the_low_frequency_state():
    """A drift the report's model lacks (a first-order process, corner 0.02 rad/s, σ 0.3 m: at 0.02 rad/s
    ~500 times the sensor's noise density) added to the truth's sway and its measurement, 20 min: the
    low-frequency term is kept, and every DOF's error/σ is in the issue's band [0.85, 1.2] (sampling
    error ~7 %, as above).  Without the term the filter reads the drift as wave motion and carries it, by
    the model's sway–yaw coupling, into its yaw estimate: yaw error/σ ≈ 3 (the changing sea's failure)."""
    model, rec, y = _record("sway-roll-yaw", speed=U_SRY, heading=math.radians(45), wm=0.72, minutes=20, seed=11)
    rng = np.random.default_rng(8)
    a, sd = 0.02, 0.3
    phi = math.exp(-a * DT)
    w = rng.standard_normal(y.shape[0]) * sd * math.sqrt(1 - phi * phi)
    drift = np.empty(y.shape[0])
    drift[0] = sd * rng.standard_normal()
    for k in range(1, drift.size):
        drift[k] = phi * drift[k - 1] + w[k]
    y = y.copy()
    z = rec.z.copy()
    y[:, 0] += drift
    z[:, 0] += drift
    res = {}
    for label, params in (("lf", {}), ("none", {"lf_dofs": ()})):
        est = AdaptiveKF(**params)
        mean, sig, _ = _run(est, _ctx("sway-roll-yaw", U_SRY), z)
        e = _after_10_min(mean - y)
        res[label] = (np.sqrt((e**2).mean(0)), np.sqrt(((e / _after_10_min(sig)) ** 2).mean(0)), est.sea_estimate())
    rms, es, fin = res["lf"]
    assert fin["low_frequency_q"]["sway"] > 0 and fin["low_frequency_loglik_ratio"]["sway"] > 6
    assert np.all((es >= 0.85) & (es <= 1.2)), es
    assert res["none"][1][2] > 2.0, res["none"][1]
    assert rms[2] < 0.5 * res["none"][0][2], (rms, res["none"][0])


def test_prior_matching_is_gated_by_significance_and_resolution():
    """λ = 1 + (r − 1)·S/(HP⁻Hᵀ) only where r − 1 exceeds ``matching_z`` (3) of the EWMA's standard errors
    and the channel resolves it (S/(HP⁻Hᵀ)·SE ≤ 1); elsewhere the innovation ratio itself.  Just after a
    restart from n₀ samples the standard error is √(2/n₀), and it relaxes to the EWMA's √(2α/(2 − α))."""
    est = AdaptiveKF()
    est.start(_ctx("sway-roll-yaw", U_SRY), rng=np.random.default_rng(0))
    m = est.matcher
    amp = est.filter.design.amp
    se = m.ratio_se(None)
    assert se == pytest.approx(math.sqrt(2 * m.alpha / (2 - m.alpha)))
    assert amp[0] * se <= 1 and amp[1] * se <= 1 and amp[2] * se > 1  # the DD-963 yaw sensor's noise dominates
    r = np.array([1.0 + 4 * se, 1.0 + 2 * se, 1.0 + 4 * se])
    np.testing.assert_allclose(m.gain_of(r, amp), [1 + (r[0] - 1) * amp[0], 1.0, r[2]], rtol=1e-12)
    m.restart(m.mratio, k0=0, n0=600.0)
    assert m.ratio_se(0) == pytest.approx(math.sqrt(2 / 600)) and m.ratio_se(10**7) == pytest.approx(se)
    # right after a restart from 600 samples the same excess is not significant
    np.testing.assert_allclose(m.gain_of(r[None], amp, np.array([0]))[0], [1.0, 1.0, r[2]], rtol=1e-12)
    est_i = AdaptiveKF(matching="innovation")
    est_i.start(_ctx("sway-roll-yaw", U_SRY), rng=np.random.default_rng(0))
    np.testing.assert_allclose(est_i.matcher.gain_of(r, est_i.filter.design.amp), r)


@pytest.mark.parametrize("params, match", [({"matching": "mehra"}, "matching must be"),
                                           ({"lf_dofs": "sway"}, "lf_dofs must be a list"),
                                           ({"lf_band_rad_s": (0.01, 0.3)}, "lf_band_rad_s must lie below"),
                                           ({"lf_corner_rad_s": 0.0}, "lf_corner_rad_s")])
def test_bad_model_error_params_name_the_param(params, match):
    with pytest.raises(EstimatorError, match=match):
        AdaptiveKF(**params)
