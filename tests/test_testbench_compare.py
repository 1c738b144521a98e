"""``shipcast compare`` and plugins through the testbench (issue: bring your own estimator).

* an estimator defined in a file outside the package (``examples/my_estimator.py``) is scored by
  ``shipcast run`` and ``shipcast compare`` with no change to the package;
* compare simulates each truth once and every estimator sees the same measurements (paired);
* on a model-consistent truth the report's filter (the optimal linear estimator there) is at least as good
  as ``ar`` in every DOF at 2, 5 and 10 s: ``ar`` − ``report-kf`` > −2 paired SE, and the oracle equals it;
* every bad-plugin case is one line naming the estimator (and the sample time during a run), exit 2.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.estimation.protocol import EstimatorError
from shipcast.testbench.campaign import compare as cmp
from shipcast.testbench.run import runner
from shipcast.testbench.scenario.schema import load_scenario

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "my_estimator.py"


def _short(name: str, duration: float):
    s = load_scenario(name)
    return replace(s, truth=replace(s.truth, duration_s=duration))


@pytest.fixture(scope="module")
def comparison():
    return cmp.compare_scenario(_short("dd963_sry_ss5_model", 1500.0), ["report-kf", "oracle", "ar"], engine="linear")


@pytest.mark.slow
def test_the_kalman_filter_is_at_least_as_good_as_ar_on_its_own_model(comparison):
    c = comparison
    assert set(c.rows) == {"report-kf", "oracle", "ar"}
    tds = {id(r.truth_data) for r in c.results.values()}
    assert len(tds) == 1  # one truth simulation, shared
    for h in (2.0, 5.0, 10.0):
        for d in ("sway", "roll", "yaw"):
            p = c.paired["ar"]["report-kf"]["prediction"][h][d]
            # the KF is the minimum-variance linear predictor on its own model: AR may tie, never win by > 2 SE
            assert p.diff > -2 * p.se, (h, d, p)
            o = c.paired["oracle"]["report-kf"]["prediction"][h][d]
            assert abs(o.diff) < 1e-9  # the oracle is the same filter here (design point = the truth's sea)
    j = cmp.comparison_to_dict([c])["scenarios"]["dd963_sry_ss5_model"]
    assert set(j["estimators"]["ar"]) >= {"estimation", "prediction", "horizon_s", "cost_us_per_sample"}
    assert j["estimators"]["report-kf"]["prediction"]["2s"]["roll"]["normalised_error"] > 0
    d = j["paired"]["ar"]["report-kf"]["prediction"]["5s"]["roll"]
    assert set(d) == {"diff", "se"} and d["se"] > 0
    assert j["truth_simulations"] == 1


@pytest.mark.slow
def test_the_kalman_filters_band_covers_95_percent_of_its_own_model(comparison):
    """On its own model (linear truth) the steady filter's σ from P(τ) is the exact forecast-error σ, so its
    95 % band holds 95 % of the truth: within 3 binomial SE (from the effective number of overlapping
    forecasts) at every horizon and DOF; the oracle is the same filter, so the same coverage."""
    from shipcast.cli.compare import table

    c = comparison
    for h in (2.0, 5.0, 10.0):
        for d in ("sway", "roll", "yaw"):
            cov = c.rows["report-kf"].coverage[h][d]
            assert abs(cov.value - 0.95) < 3 * cov.se, (h, d, cov)
            assert cov.n_eff < cov.n / 5  # forecasts 0.1 s apart over seconds of horizon overlap
            assert c.rows["oracle"].coverage[h][d].value == cov.value
            assert d in c.rows["ar"].coverage[h]
    j = cmp.comparison_to_dict([c])["scenarios"]["dd963_sry_ss5_model"]["estimators"]["report-kf"]
    entry = j["prediction"]["5s"]["roll"]["coverage95"]
    assert set(entry) >= {"value", "se", "n", "n_eff", "in_range"} and entry["in_range"] is True
    md = table(c)
    assert "cov95 5s roll" in md and f"{c.rows['report-kf'].coverage[5.0]['roll'].value:.3f} ± " in md


def test_a_band_outside_the_range_is_marked_and_an_estimator_without_sigma_has_none():
    from shipcast.cli.compare import table

    c = cmp.compare_scenario(_short("dd963_sry_ss5_model", 300.0), ["report-kf", "zero"], engine="linear")
    assert c.rows["zero"].coverage == {}  # zero gives no σ
    j = cmp.comparison_to_dict([c])["scenarios"]["dd963_sry_ss5_model"]["estimators"]
    assert "coverage95" not in j["zero"]["prediction"]["2s"]["roll"]
    # the same row with its band halved: coverage 2Φ(0.98) − 1 = 0.67, marked
    r = c.rows["report-kf"]
    half = {h: {d: replace(v, value=0.67) for d, v in per.items()} for h, per in r.coverage.items()}
    c.rows["report-kf"] = replace(r, coverage=half)
    md = table(c)
    assert "0.670 ± " in md and " !" in md and "| zero | " in md


def test_a_plugin_file_outside_the_package_is_scored_by_run_and_compare(tmp_path, capsys):
    spec = f"{EXAMPLE}:Smoother"
    out = tmp_path / "run"
    assert main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "400s", "--estimator", spec,
                 "--out", str(out), "--no-figures"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["scores"]["estimator"]["name"] == "smoother" and s["scores"]["estimator"]["knows"] == []
    assert s["scores"]["estimation"]["roll"]["rms_error"] > 0
    capsys.readouterr()
    assert main(["compare", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "400s", "--estimators",
                 f"report-kf,{spec}", "--out", str(tmp_path / "cmp"), "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    e = j["scenarios"]["dd963_sry_ss5_model"]["estimators"]
    assert set(e) == {"report-kf", spec}
    assert (tmp_path / "cmp" / "dd963_sry_ss5_model_prediction_error.png").stat().st_size > 10_000
    assert (tmp_path / "cmp" / "dd963_sry_ss5_model_compare.md").read_text().count("|") > 20


def test_a_variant_row_is_one_kind_with_other_params(tmp_path, capsys):
    # --variant NAME=KIND,KEY=VALUE adds a row of a known kind with its own params; on the same truth a
    # variant whose params are the defaults must give exactly the plain row's numbers (paired diff 0)
    assert main(["compare", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "300s", "--estimators",
                 "report-kf", "--variant", "kf-steady=report-kf,mode=steady", "--out", str(tmp_path / "cmp"),
                 "--no-figures", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)["scenarios"]["dd963_sry_ss5_model"]
    assert set(j["estimators"]) == {"report-kf", "kf-steady"}
    a, b = j["estimators"]["report-kf"], j["estimators"]["kf-steady"]
    assert a["estimation"] == b["estimation"] and a["prediction"] == b["prediction"]
    from shipcast.cli import build_parser

    for bad, match in (("noequals", r"--variant 'noequals': expected NAME=KIND"),
                       ("x=report-kf,mode", r"parameter 'mode' is not KEY=VALUE"),
                       ("report-kf=report-kf", r"the row name 'report-kf' is taken")):
        with pytest.raises(ValueError, match=match):
            args = build_parser().parse_args(["compare", "dd963_sry_ss5_model", "--estimators", "report-kf",
                                              "--variant", bad, "--out", str(tmp_path / "bad")])
            args.func(args)


def _plugin(tmp_path: Path, body: str) -> str:
    f = tmp_path / "plug.py"
    f.write_text(textwrap.dedent('''
        import numpy as np
        from shipcast.estimation.protocol import Estimate, EstimatorInfo, Forecast
        ''') + textwrap.dedent(body))
    return f"{f}:P"


GOOD = '''
class P:
    def start(self, ctx, *, rng):
        self.k = len(ctx.outputs)
        return EstimatorInfo(name="p", estimates=tuple(ctx.outputs))
    def update(self, t, z):
        return Estimate(mean=np.zeros(self.k))
    def predict(self, h):
        return Forecast(mean=np.zeros((len(h), self.k)))
'''


@pytest.mark.parametrize("body, match", [
    ("", r"has no attribute 'P'"),
    ("import not_a_module_anywhere\n", r"cannot be imported: ModuleNotFoundError"),
    ("class P:\n    def start(self, ctx, *, rng): pass\n", r"missing methods update, predict"),
    (GOOD.replace("np.zeros(self.k))", "np.zeros(self.k + 1))"), r"estimate of shape \(4,\), expected \(3,\) .* at t = 0 s"),
    (GOOD.replace("np.zeros((len(h), self.k))", "np.zeros((2, self.k))"), r"forecast of shape .* at t = 0 s"),
    (GOOD.replace("return Estimate(mean=np.zeros(self.k))",
                  "return Estimate(mean=np.zeros(self.k) if t < 30 else np.full(self.k, np.nan))"),
     r"'p': non-finite estimate or forecast after it declared itself ready .* at t = 30 s"),
    (GOOD.replace("return Estimate(mean=np.zeros(self.k))",
                  "if t >= 12.3: raise RuntimeError('boom')\n        return Estimate(mean=np.zeros(self.k))"),
     r"'p': raised RuntimeError: boom at t = 12.3 s"),
])
def test_bad_plugins_are_one_line_naming_the_estimator(tmp_path, capsys, body, match):
    spec = _plugin(tmp_path, body)
    scn = _short("dd963_sry_ss5_model", 300.0)
    with pytest.raises(Exception, match=match) as info:
        runner.run_scenario(scn, engine="linear", estimator=spec, per_sample=True)
    assert isinstance(info.value, (EstimatorError, ValueError)) and "\n" not in str(info.value)
    assert main(["run", "dd963_sry_ss5_model", "--engine", "linear", "--duration", "300s", "--estimator", spec,
                 "--out", str(tmp_path / "o"), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "estimator" in err, err


def test_nan_before_ready_and_in_unestimated_outputs_is_allowed(tmp_path):
    body = GOOD.replace('return EstimatorInfo(name="p", estimates=tuple(ctx.outputs))',
                        'return EstimatorInfo(name="p", estimates=tuple(ctx.outputs[1:]), ready_after_s=150.0)')
    body = body.replace("return Estimate(mean=np.zeros(self.k))",
                        "m = np.zeros(self.k); m[0] = np.nan\n        return Estimate(mean=m if t >= 150 else np.full(self.k, np.nan))")
    r = runner.run_scenario(_short("dd963_sry_ss5_model", 400.0), engine="linear", estimator=_plugin(tmp_path, body))
    assert r.scores.to_dict()["scoring_window"]["skip_s"] == 150.0  # the later of [scoring] skip (100 s) and ready_after_s
    assert "sway" not in r.scores.to_dict()["estimation"] and "roll" in r.scores.to_dict()["estimation"]
    assert np.isnan(r.series("est", "sway")).all()


def test_a_deck_point_is_derived_from_an_estimators_rigid_body_motions():
    """``persistence`` gives heave and pitch only: the testbench derives the deck motion from them (vertical =
    heave − x·pitch, the small-angle kinematics of shipcast.models.deck_point_outputs) and flags the landing
    window on the mean alone, saying so."""
    r = runner.run_scenario(_short("dd963_hp_ss5_model", 300.0), engine="linear", estimator="persistence")
    x = r.scenario.predictor.deck_point.x_m
    est = {d: r.series("est", d) for d in ("deck.vertical", "heave", "pitch")}
    np.testing.assert_allclose(est["deck.vertical"], est["heave"] - x * est["pitch"], rtol=1e-12, atol=1e-12)
    fan = {d: r.series("fan", d, part="mean") for d in ("deck.vertical", "heave", "pitch")}
    np.testing.assert_allclose(fan["deck.vertical"], fan["heave"] - x * fan["pitch"], rtol=1e-12, atol=1e-12)
    deck = r.scores.to_dict()["deck"]
    assert "mean alone" in deck["note"] and set(deck["by_margin"]) == {"0"}
    assert 0.0 <= deck["false_safe"] <= 1.0 and deck["n_issue_times"] > 1000


def test_a_turning_ship_gives_the_estimator_its_course_schedule():
    """[[truth.sea.changes]] heading = a ship turn: the estimator is told speed and course per sample
    (ctx.schedule), not the relative heading; course(t) − course(0) = −(φ(t) − φ(0))."""
    from shipcast.testbench.run.setup import make_estimator
    from shipcast.testbench.scenario.truth_adapter import truth_config

    scn = load_scenario("dd963_sry_changing_sea")
    est, ctx, rec = make_estimator(scn, runner.resolve_vessel(scn), truth_config(scn), spec="ar")
    assert ctx.sea is None and "schedule" in rec
    turn = [c for c in scn.truth.sea.changes if c.heading is not None][0]
    dphi = turn.heading - scn.truth.sea.heading_rad
    speed, course = ctx.schedule.at(turn.t_end + 1.0)
    assert course == pytest.approx(-dphi) and speed == pytest.approx(scn.truth.speed_m_s)
    assert ctx.schedule.at(turn.t_start - 1.0)[1] == 0.0
    assert ctx.schedule.at(0.5 * (turn.t_start + turn.t_end))[1] == pytest.approx(-0.5 * dphi)
    _, ctx2, _ = make_estimator(load_scenario("dd963_sry_ss5_model"), runner.resolve_vessel(scn),
                                truth_config(load_scenario("dd963_sry_ss5_model")), spec="ar")
    assert ctx2.schedule is None
