"""The fitted sea filter (sea.rational_spectrum) and the fitted force filters (models.fitted_forces), issue 12 item 3.

References are independent of the fits: the exact encounter spectrum of shipcast.sea.encounter (every
branch, eq 41) of the Bretschneider spectrum of shipcast.sea.spectra, the report's transfer functions at
the wave frequency (eq 13, what the report-physics truth uses) and the truth's sampling-free spectral
prediction (shipcast.truth.attribution.spectral_std, quadrature over wave frequencies).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shipcast import units
from shipcast.hydro.dd963 import load_dd963
from shipcast.models import ModelParameterError, build_model, force_rao
from shipcast.models.fit.fitted_forces import exact_force_transfer, fitted_forces
from shipcast.sea.encounter import encounter_spectrum
from shipcast.sea.rational_spectrum import SpectrumError, rational_sea_filter
from shipcast.sea.shaping import shaping_filter
from shipcast.sea.spectra import bretschneider

G = load_dd963().g
HS, WM = 10 * units.FT, 0.72
SRY = dict(speed=15.5 * units.FT, heading=math.radians(45.0))  # the sway-roll-yaw nominal condition
HP = dict(speed=21.0 * units.FT, heading=0.0)  # the heave-pitch nominal condition
ROLL_RESONANCE = 0.484  # rad/s, the roll pole −0.0098 ± 0.4844j of the nominal model (notes/validation_truth.md)


def _exact(we, cond):
    return encounter_spectrum(we, lambda w: bretschneider(w, hs=HS, wm=WM), g=G, **cond)


@pytest.fixture(scope="module")
def fits():
    return {m: rational_sea_filter(hs=HS, wm=WM, g=G, model=m, **SRY) for m in ("order8", "order10")}


def test_fitted_density_at_roll_resonance(fits):
    """The report's filter: ~157x the exact density at the roll resonance (notes/validation_truth.md); order 10: within 25 %."""
    report = shaping_filter(hs=HS, wm=WM, g=G, variant="listing", **SRY)
    ex = float(_exact(np.array([ROLL_RESONANCE]), SRY)[0])
    r_report = float(report.spectrum(np.array([ROLL_RESONANCE]))[0]) / ex
    r10 = float(fits["order10"].spectrum(np.array([ROLL_RESONANCE]))[0]) / ex
    print(f"density / exact at the roll resonance: report {r_report:.1f}, order8 "
          f"{float(fits['order8'].spectrum(np.array([ROLL_RESONANCE]))[0]) / ex:.3f}, order10 {r10:.3f}")
    assert 100.0 < r_report < 250.0  # the finding this option answers (157 in the doc's rounding of g)
    # Bound: the resonance sits on the exp(−1.25(ωm/ω)⁴) flank at 1.6e-3 of the peak, where a rational density can
    # follow only as ωe^{2k}: an order-n fit (k = n − 2 = 8) follows the flank with a log error that grows towards
    # the band's lower edge (its largest, ~0.5, sits at 1e-4 of the peak); at 1.6e-3 it is −0.16 (measured).
    # |log| ≤ 0.223 (a factor 1.25) keeps the roll variance that the resonance samples within 25 % (RMS ≤ 12 %),
    # against the report filter's factor 157.
    assert abs(math.log(r10)) <= math.log(1.25)


def test_fitted_density_over_the_band(fits):
    """Where the exact density is ≥ 1 % of its peak the order-10 fit is within 15 % everywhere; order 8 within 50 %;
    the report's filter misses by more than a factor 2 (its flank)."""
    we = np.linspace(0.3, 4.0, 3000)
    ex = _exact(we, SRY)
    strong = ex >= 0.01 * ex.max()
    report = shaping_filter(hs=HS, wm=WM, g=G, variant="listing", **SRY)
    err = {"report": float(np.max(np.abs(np.log(report.spectrum(we[strong]) / ex[strong]))))}
    for m, f in fits.items():
        err[m] = float(np.max(np.abs(np.log(f.spectrum(we[strong]) / ex[strong]))))
    print("max |log(S_fit/S_exact)| where S_exact >= 1 % of its peak:", {k: round(v, 3) for k, v in err.items()})
    # Bounds by order: the log residual of a least-squares fit with m = n/2 sections shrinks with n (measured 0.40
    # at n = 8, 0.11 at n = 10); the bounds leave a margin of 25-40 % over those for other conditions (the fit is
    # made in u = ωe/ωm and depends on α only) and require the order to help
    assert err["order10"] <= 0.15
    assert err["order8"] <= 0.5
    assert err["order10"] < err["order8"] < err["report"]
    assert err["report"] > math.log(2.0)


def test_fitted_filter_realisation(fits):
    """The state space (A, b) realises the fitted s^k/D(s) (fast path vs the product formula), is stable,
    and ∫S dωe (quadrature of the formula) = Var(η) = H²/16 (Lyapunov)."""
    for m, f in fits.items():
        assert np.max(np.linalg.eigvals(f.A).real) < 0
        w = np.array([0.3, ROLL_RESONANCE, 0.9, 2.0])
        H = np.array([np.linalg.solve(1j * x * np.eye(f.n_states) - f.A, f.b)[0, 0] for x in w])
        np.testing.assert_allclose(H, f.transfer(w), rtol=1e-9)
        assert f.variance() == pytest.approx(HS**2 / 16, rel=1e-9)  # eq (39), set by the scaling
        grid = np.linspace(1e-4, 60.0, 400_001)
        # the tail beyond 60 rad/s holds ∝ ω^{-3} ~ 1e-6 of the variance; the trapezoid error is smaller still
        assert np.trapezoid(f.spectrum(grid), grid) == pytest.approx(HS**2 / 16, rel=1e-3)


def test_short_crested_density_and_its_fit():
    """The cos-2s sea's encounter density (exact bin averages over directions and wave frequencies) carries the variance,
    tends to the long-crested one as s grows, and is far fuller below the peak; the order-10 filter fitted to it
    follows it at the roll resonance, where the long-crested fit would miss it by a factor ~50."""
    from shipcast.sea.rational_spectrum import exact_encounter_density, spread_encounter_density

    a0 = SRY["speed"] * WM / G
    grid = np.linspace(0.0, 12.0, 24001)
    d4 = spread_encounter_density(grid, a0=a0, heading=SRY["heading"], s=4.0)
    # ∫ S_e du = ∫ S dx = 1/16 (eq 39 over H²) less the waves outside the truth's band 0.4-6 ωm: e^{-1.25·6^-4}
    # − e^{-1.25·0.4^-4} = 0.99904 of it (the bin averages are exact; the trapezoid over 0.0005 steps adds < 1e-4)
    band_share = math.exp(-1.25 * 6.0**-4) - math.exp(-1.25 * 0.4**-4)
    assert np.trapezoid(d4, grid) * 16 == pytest.approx(band_share, rel=1e-3)
    # s = 400: directions within ~4° (σ_θ = √(2/s)); in head seas cos θ moves u by < 0.3 % (αx²θ²/2u), which moves the
    # density by < 1 % about its peak: the long-crested density
    u = np.array([1.2, 1.47, 1.8, 2.4])  # about the peak (u = 1.47) of the head-sea density, α = 0.47
    a0_hp = HP["speed"] * WM / G
    np.testing.assert_allclose(spread_encounter_density(u, a0=a0_hp, heading=0.0, s=400.0),
                               exact_encounter_density(u, a0_hp), rtol=0.01)
    u_roll = ROLL_RESONANCE / WM
    full = float(spread_encounter_density(np.array([u_roll]), a0=a0, heading=SRY["heading"], s=4.0)[0])
    long = float(exact_encounter_density(np.array([u_roll]), a0 * math.cos(SRY["heading"]))[0])
    assert full / long > 20.0  # measured 48
    f = rational_sea_filter(hs=HS, wm=WM, g=G, model="order10", spreading_s=4.0, **SRY)
    ratio = float(f.spectrum(np.array([ROLL_RESONANCE]))[0]) / (full * HS**2 / WM)
    print(f"short-crested (s = 4): spread/long-crested at the roll resonance {full / long:.1f}; fit/spread {ratio:.3f}; "
          f"fit log errors rms {f.log_rms_error:.3f}, max {f.log_max_error:.3f}")
    # the fuller flank is easier for a rational density than the exp(−1.25 x⁻⁴) cut-off: band rms log error 0.003,
    # largest 0.026 (measured); bounds 0.02 and 0.08 (a factor 3 margin, for other conditions), 5 % at the resonance
    assert f.log_rms_error <= 0.02 and f.log_max_error <= 0.08
    assert ratio == pytest.approx(1.0, abs=0.05)
    assert f.variance() == pytest.approx(HS**2 / 16, rel=1e-9)


def test_fitted_filter_refuses_following_seas_and_unknown_names():
    with pytest.raises(SpectrumError, match=r"spectrum 'order10'.*head to beam seas.*alpha = -"):
        rational_sea_filter(hs=HS, wm=WM, speed=5.0, heading=math.radians(150.0), g=G, model="order10")
    with pytest.raises(SpectrumError, match=r"spreading_s must be > 0 \(cos-2s exponent\), got -1"):
        rational_sea_filter(hs=HS, wm=WM, g=G, model="order10", spreading_s=-1.0, **SRY)
    with pytest.raises(SpectrumError, match=r"spectrum must be one of order8, order10.*'order7'"):
        rational_sea_filter(hs=HS, wm=WM, speed=5.0, heading=0.0, g=G, model="order7")
    with pytest.raises(ModelParameterError, match=r"forces must be one of report, fitted, got 'exact'"):
        build_model("heave-pitch", hs=HS, wm=WM, forces="exact", **HP)
    with pytest.raises(ModelParameterError, match=r"forces 'fitted'.*head to beam seas"):
        fitted_forces("sway-roll-yaw", speed=5.0, heading=math.radians(135.0), wm=WM)


def test_fitted_forces_match_the_truths_transfer_functions():
    """Head-sea heave at the encounter frequency of the spectral peak: the report's filter is 2.39x too small
    (notes/validation_truth.md); the fitted filter is within 2 % of the truth's transfer function, every DOF."""
    for group, cond in (("heave-pitch", HP), ("sway-roll-yaw", SRY)):
        ff = fitted_forces(group, wm=WM, **cond)
        we_peak = WM + WM**2 * cond["speed"] * math.cos(cond["heading"]) / G  # eq (12) at ωm
        w = np.array([we_peak, ROLL_RESONANCE])
        # the reference: the report's transfer functions evaluated at the wave frequency (eq 13)
        w_wave = np.array([WM, 2 * ROLL_RESONANCE / (1 + math.sqrt(1 + 4 * ROLL_RESONANCE * cond["speed"]
                                                                    * math.cos(cond["heading"]) / G))])
        exact = force_rao(group, w_wave, wm=WM, **cond)
        np.testing.assert_allclose(exact_force_transfer(group, w, wm=WM, **cond), exact, rtol=1e-9)
        model = force_rao(group, w, wm=WM, **cond)
        fit = ff.transfer(w)
        ratio_fit = np.abs(fit / exact)
        print(group, ff.dofs, "report/exact", np.round(np.abs(model / exact), 3).tolist(), "fitted/exact",
              np.round(ratio_fit, 4).tolist())
        if group == "heave-pitch":
            assert abs(exact[0, 0]) / abs(model[0, 0]) == pytest.approx(2.389, abs=0.01)
        # Bound at the peak: the order-4 fits' largest relative error where the weight is ≥ 10 % of its peak is
        # ≤ 1 % (ForceFit.max_rel_error, asserted below); 2 % allows for the weight's shape across DOFs
        np.testing.assert_allclose(ratio_fit[0], 1.0, atol=0.02)
        # the phase too: the complex error at the peak
        assert np.max(np.abs(fit[0] - exact[0]) / np.abs(exact[0])) <= 0.02
        for f in ff.fits.values():
            assert f.weighted_error <= 0.01 and max(p.real for p in f.poles) < 0
        if group == "sway-roll-yaw":  # roll at its resonance: the report's 0.757 of the truth (forces at ωe) goes
            assert abs(exact[1, 1] / model[1, 1]) == pytest.approx(0.757, abs=0.01)
            assert ratio_fit[1, 1] == pytest.approx(1.0, abs=0.03)  # band edge region: 3 %, measured 0.7 %


def test_fitted_model_matches_the_report_physics_prediction():
    """With both options the model's stationary RMS equals the report-physics truth's linear prediction
    (exact spectrum, forces at ω, linear roll damping FBV = 3, which the quadratic damping equals at the nominal
    sea by construction) within 3 %; the report's model misses it by 27-270 %."""
    from shipcast.truth.dd963.attribution import spectral_std
    from shipcast.truth.config import Physics, SeaConfig, TruthConfig

    for group, cond in (("heave-pitch", HP), ("sway-roll-yaw", SRY)):
        cfg = TruthConfig(group=group, fidelity="report-physics", sea=SeaConfig(hs=HS, wm=WM), **cond)
        pred = spectral_std(cfg, Physics(exact_spectrum=True, force_at_wave_frequency=True))
        for opts in ({}, {"spectrum": "order10", "forces": "fitted"}):
            m = build_model(group, hs=HS, wm=WM, **cond, **opts)
            X = m.stationary_covariance()
            dofs = [d for d in ("heave", "pitch", "sway", "roll", "yaw") if d in m.output_names]
            ratio = {d: math.sqrt(m.C[m.output_index(d)] @ X @ m.C[m.output_index(d)]) / pred[d] for d in dofs}
            print(group, opts or "report", {d: round(v, 4) for d, v in ratio.items()})
            if opts:
                # Tolerance: σ² is a spectrum-weighted mean of the density's and forces' squared errors; the sea
                # fit's log residual has an rms ≤ 5 % over its band and the force fits' weighted errors are ≤ 1 %,
                # so σ is within about (5 % + 2 %)/2 ≈ 3 %; measured within 0.3 %
                for d, v in ratio.items():
                    assert v == pytest.approx(1.0, abs=0.03), d
            else:
                assert max(abs(v - 1.0) for v in ratio.values()) > 0.25


def test_defaults_unchanged():
    """No option → the report's model, array for array, and no new keys in its meta."""
    for group, cond in (("heave-pitch", HP), ("sway-roll-yaw", SRY)):
        a = build_model(group, hs=HS, wm=WM, **cond)
        b = build_model(group, hs=HS, wm=WM, spectrum="report", forces="report", **cond)
        assert a.n_states == (15 if group == "heave-pitch" else 16)
        np.testing.assert_array_equal(a.A, b.A)
        np.testing.assert_array_equal(a.C, b.C)
        assert "spectrum" not in a.meta and "forces" not in a.meta
        c = build_model(group, hs=HS, wm=WM, spectrum="order10", forces="fitted", **cond)
        assert c.n_states == a.n_states + 4 + (3 if group == "heave-pitch" else 6)
        assert json.dumps(c.meta["force_fit"])  # JSON-able for summary.json


def _scenario_with(tmp_path, name, extra):
    from shipcast.testbench.scenario.schema import scenarios_dir

    text = (scenarios_dir() / "dd963_sry_ss5_physics.toml").read_text()
    text = text.replace('name = "dd963_sry_ss5_physics"', f'name = "{name}"', 1)
    text = text.replace('[filter]\nmode = "steady"', '[filter]\nmode = "steady"\n' + extra, 1)
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return p


@pytest.mark.slow
def test_options_run_end_to_end_in_shipcast_run(tmp_path, capsys):
    """`shipcast run` on a short report-physics record with both options: the filter is built on the fitted
    model (26 states), summary.json records the choice, and the estimator param route gives the same bits."""
    from shipcast.cli import main
    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.schema import load_scenario

    path = _scenario_with(tmp_path, "sry_fitted", 'spectrum = "order10"\nforces = "fitted"')
    out = tmp_path / "out"
    assert main(["run", str(path), "--duration", "150s", "--no-figures", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    est = summary["scores"]["estimator"]
    assert est["model"] == {"spectrum": "order10", "forces": "fitted"}
    nees = summary["scores"]["consistency"]["nees"]
    assert math.isfinite(nees["mean"]) and nees["mean"] > 0
    for d in ("sway", "roll", "yaw"):
        assert math.isfinite(summary["scores"]["estimation"][d]["rms_error"])
    # the same filter through the estimator's params on the default scenario: identical estimates
    base = load_scenario(_scenario_with(tmp_path, "sry_plain", ""))
    from dataclasses import replace
    short = replace(base, truth=replace(base.truth, duration_s=150.0))
    a = run_scenario(short, estimator="report-kf", estimator_params={"spectrum": "order10", "forces": "fitted"})
    fitted = load_scenario(path)
    b = run_scenario(replace(fitted, truth=replace(fitted.truth, duration_s=150.0)))
    np.testing.assert_array_equal(a.series("est", "roll"), b.series("est", "roll"))
    assert a.scores.to_dict()["estimator"]["model"] == {"spectrum": "order10", "forces": "fitted"}


def test_scenario_options_errors(tmp_path):
    from shipcast.testbench.scenario.schema import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match=r"\[filter\] spectrum: unknown value 'order7'; choose one of: report, "
                                            r"order8, order10"):
        load_scenario(_scenario_with(tmp_path, "bad_spec", 'spectrum = "order7"'))
    with pytest.raises(ScenarioError, match=r"\[filter\] forces: unknown value 'exact'; choose one of: report, fitted"):
        load_scenario(_scenario_with(tmp_path, "bad_forces", 'forces = "exact"'))
    plain = load_scenario(_scenario_with(tmp_path, "plain", ""))
    assert "spectrum" not in plain.to_dict()["filter"] and "forces" not in plain.to_dict()["filter"]  # hash unchanged


def test_vessel_refuses_fitted_options_in_following_seas():
    from shipcast.vessel import DesignPoint, VesselError
    from shipcast.vessel.dd963 import DD963Vessel
    from shipcast.truth.config import SeaConfig, TruthConfig

    cfg = TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=4.7, heading=math.radians(135.0),
                      sea=SeaConfig(hs=HS, wm=WM))
    dp = DesignPoint(speed_m_s=4.7, heading_rad=math.radians(135.0), hs_m=HS, wm_rad_s=WM, force_model="fitted")
    with pytest.raises(VesselError, match=r"filter.forces: 'fitted' is fitted for head to beam seas.*heading 135 deg"):
        DD963Vessel().check(cfg, dp)
    # the same refusal where the filter model is built (a report-kf param can ask for it after the scenario's check)
    with pytest.raises(VesselError, match=r"filter.spectrum: spectrum 'order10': the fitted sea filter covers head to "
                                          r"beam seas .*alpha = -"):
        DD963Vessel().filter_model("sway-roll-yaw", speed_m_s=4.7, heading_rad=math.radians(135.0), hs_m=HS,
                                   wm_rad_s=WM, design=DesignPoint(4.7, math.radians(135.0), HS, WM, sea_model="order10"))


def test_report_kf_option_params_are_checked():
    from shipcast.estimation.protocol import EstimatorError
    from shipcast.estimation.report.report_kf import ReportKF

    with pytest.raises(EstimatorError, match=r"estimator 'report-kf': spectrum must be a model name \(a string\), got 10"):
        ReportKF(spectrum=10)
