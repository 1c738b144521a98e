"""Accuracy gates (shipcast.testbench.scoring.gates) and their JUnit XML (shipcast.io.junit).

Scores are dicts of the runner's shape (``result.scores.to_dict()``).  The "auto" tolerance is exercised on a real
filter: the report's heave-pitch Kalman filter on 1200 s of data from its own model, where the RMS
estimation error equals the filter's σ in expectation (the filter is optimal and honest), so the ratio
lies within k = 4 sampling SEs of 1 unless the SE is wrong (a too-small SE makes the gate flaky, a
too-large one makes it toothless: the test checks the SE against the theoretical one of
``scores.estimation_error_acov`` + ``scores.rms_relative_standard_error``).

The last test gates a 400-s run of a shipped scenario (linear engine) scored with the examples/ plugin.

Total time: about 3 s.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import tomllib

from shipcast.estimation import design_discrete, report_noise, run_filter, simulate_sampled
from shipcast.io.junit import junit_xml, write_junit
from shipcast.models import build_model
from shipcast.testbench.scoring.gates import GateError, evaluate_gates, gate_result, parse_gates, series_from_result
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import load_scenario
from shipcast.testbench.scoring.metrics import estimation_error_acov, rms_relative_standard_error

FT = 0.3048

TABLE = tomllib.loads("""
[gates]
k = 4
[gates.estimation]
"*" = { target = 1.0, tol = 0.1 }
pitch = { lo = 0.5, hi = 0.9 }
[gates.nees]
band = "auto"
[gates.prediction."5s"]
heave = { max = 0.8 }
pitch = { max = 0.5, tol = 0.05 }
[gates.horizon]
"*" = { min = "2s" }
[gates.landing]
false_safe = { max = 0.02 }
""")["gates"]


def _scores(**over):
    s = {"estimation": {"heave": {"ratio": 1.05}, "pitch": {"ratio": 0.95}},
         "prediction": {"2s": {"heave": {"normalised_error": 0.5}, "pitch": {"normalised_error": 0.4}},
                        "5s": {"heave": {"normalised_error": 0.79}, "pitch": {"normalised_error": 0.56}}},
         "horizon_s": {"heave": {"empirical": 2.5}, "pitch": {"empirical": math.inf}},
         "consistency": {"nees": {"mean": 2.1, "band": [1.8, 2.2], "in_band": True, "n_eff": 700.0}},
         "deck": {"false_safe": 0.01}}
    for k, v in over.items():
        node = s
        *path, leaf = k.split("__")
        for p in path:
            node = node[p]
        node[leaf] = v
    return s


def test_parse_and_evaluate_pass_and_fail():
    spec = parse_gates(TABLE, source="bench/x.toml")
    assert spec.k == 4.0
    rep = evaluate_gates(spec, _scores(), suite="x/report-kf")
    got = {r.name: r.passed for r in rep.results}
    assert got == {"estimation.heave.ratio": True,  # "*": 1.05 within 1 ± 0.1
                   "estimation.pitch.ratio": False,  # explicit range [0.5, 0.9] overrides "*": 0.95 outside
                   "consistency.nees.mean": True,
                   "prediction.5s.heave.normalised_error": True,  # 0.79 <= 0.8
                   "prediction.5s.pitch.normalised_error": False,  # 0.56 > 0.5 + 0.05
                   "horizon_s.heave.empirical": True, "horizon_s.pitch.empirical": True,  # inf passes a floor
                   "deck.false_safe": True}
    assert not rep.passed and rep.exit_code == 1 and len(rep.failed) == 2
    r = {x.name: x for x in rep.results}
    assert r["prediction.5s.pitch.normalised_error"].bound == (-math.inf, pytest.approx(0.55))
    assert r["estimation.heave.ratio"].bound == (pytest.approx(0.9), pytest.approx(1.1))
    line = r["estimation.pitch.ratio"].line()
    assert line == "FAIL estimation.pitch.ratio = 0.95; bound [0.5, 0.9]; fixed range"
    ok = evaluate_gates(spec, _scores(estimation__pitch__ratio=0.7, prediction__5s__pitch__normalised_error=0.54))
    assert ok.passed and ok.exit_code == 0


def test_nan_and_missing_nees_fail_but_missing_outputs_are_errors():
    spec = parse_gates(TABLE)
    rep = evaluate_gates(spec, _scores(estimation__heave__ratio=math.nan, consistency={}))
    r = {x.name: x for x in rep.results}
    assert not r["estimation.heave.ratio"].passed and "not measured" in r["estimation.heave.ratio"].detail
    assert not r["consistency.nees.mean"].passed and "without a covariance" in r["consistency.nees.mean"].detail
    s = _scores()
    del s["deck"]
    with pytest.raises(GateError, match=r"gate deck.false_safe: the run has no 'deck'"):
        evaluate_gates(spec, s)
    roll = parse_gates({"estimation": {"roll": {"target": 1.0, "tol": 0.1}}}, source="s.toml")
    with pytest.raises(GateError, match=r"s.toml: gate estimation.roll.ratio: the run has no 'estimation.roll' "
                                        r"\(estimation holds: heave, pitch\)"):
        evaluate_gates(roll, _scores())
    h7 = parse_gates({"prediction": {"7s": {"heave": {"max": 0.5}}}})
    with pytest.raises(GateError, match="the run has no 'prediction.7s'"):
        evaluate_gates(h7, _scores())
    auto = parse_gates({"estimation": {"heave": {"target": 1.0, "tol": "auto"}}})
    with pytest.raises(GateError, match="needs the error series 'estimation.heave.error'"):
        evaluate_gates(auto, _scores())


@pytest.mark.parametrize("table, match", [
    ({"estimaton": {}}, r"\[gates\] estimaton: unknown key \(allowed: k, estimation"),
    ({"k": 0}, r"k: must be > 0 standard errors, got 0"),
    ({"k": "four"}, r"k: expected a number, got 'four'"),
    ({}, r"no gates"),
    ({"estimation": {"heave": {"target": 1.0}}}, r"\[gates.estimation.heave\] tol: missing"),
    ({"estimation": {"heave": {"target": 1.0, "tol": "x"}}}, r"tol: expected a number >= 0 or \"auto\", got 'x'"),
    ({"estimation": {"heave": {"target": 1.0, "tol": -0.1}}}, r"tol: out of range: -0.1 \(= -0.1 SI\) must be ≥ 0"),
    ({"estimation": {"heave": {"lo": 1.2, "hi": 1.0}}}, r"lo = 1.2 is above hi = 1"),
    ({"estimation": {"heave": {"lo": 0.9}}}, r"hi: missing"),
    ({"estimation": {"heave": {"lo": 0.9, "hi": 1.1, "tol": 0.1}}}, r"either lo and hi, or target and tol"),
    ({"estimation": {"heave": 1.0}}, r"\[gates.estimation.heave\] expected a table, got float 1.0"),
    ({"estimation": {"heave": {"target": 1.0, "tol": 0.1, "max": 2}}}, r"max: unknown key"),
    ({"nees": {"band": [3, 1]}}, r"band: need 0 <= lo <= hi, got \[3, 1\]"),
    ({"nees": {"band": "wide"}}, r"band: expected \"auto\" or \[lo, hi\], got 'wide'"),
    ({"prediction": {"soon": {"heave": {"max": 0.5}}}}, r"\[gates.prediction\] 'soon': not a horizon"),
    ({"prediction": {"5s": {"heave": {"min": 0.5}}}}, r"\[gates.prediction.5s.heave\] min: unknown key"),
    ({"prediction": {"5s": {"heave": {"max": True}}}}, r"max: expected a number, got True"),
    ({"prediction": {"5s": {"heave": {"max": float("inf")}}}}, r"max: not finite: inf"),
    ({"horizon": {"roll": {"min": "3ft"}}}, r"\[gates.horizon.roll\] min: '3ft' is not a time"),
    ({"horizon": {"roll": {"min": 3, "tol": "auto"}}}, r"tol: 'auto' is not available here"),
    ({"landing": {"false_safe": {"max": 1.5}}}, r"max: a rate must lie in \[0, 1\], got 1.5"),
    ({"landing": {}}, r"false_safe: missing"),
    ({"prediction_ratio": {"2s": {"heave": {"target": 1.0}}}}, r"\[gates.prediction_ratio.2s.heave\] tol: missing"),
])
def test_parse_errors_name_the_key(table, match):
    with pytest.raises(GateError, match=match):
        parse_gates(table, source="bench/x.toml")


def test_horizon_labels_are_normalised():
    spec = parse_gates({"prediction": {"5.0 s": {"heave": {"max": 0.8}}}, "horizon": {"heave": {"min": 2}}})
    assert [g.horizon for g in spec.gates if g.section == "prediction"] == ["5s"]
    assert evaluate_gates(spec, _scores()).passed


def _kf_run(seed=7, n=12000, skip=1000):
    """The report's heave-pitch filter on data from its own model: scores and series of the runner's shape."""
    model = build_model("heave-pitch", speed=21 * FT, heading=0.0, hs=10 * FT, wm=0.72)
    V = report_noise("heave-pitch")
    ch = tuple(V)
    dt = 0.1
    rec = simulate_sampled(model, dt=dt, n_steps=n, rng=np.random.default_rng(seed), measured=ch, V=V)
    des = design_discrete(model, measured=ch, V=V, dt=dt)
    run = run_filter(des, rec.z, mode="steady")
    scores, series, theory_se = {"estimation": {}}, {}, {}
    for c in ch:
        row = model.output_rows([c])[0]
        err = (run.x @ row - rec.x @ row)[skip:]
        sigma = math.sqrt(row @ des.P_post @ row)
        scores["estimation"][c] = {"ratio": math.sqrt(np.mean(err**2)) / sigma}
        series[f"estimation.{c}.error"] = err
        series[f"estimation.{c}.sigma"] = np.full(err.size, sigma)
        acov = estimation_error_acov(F=des.F, P=des.P_post, c=row, n_lags=3000)
        theory_se[c] = scores["estimation"][c]["ratio"] * rms_relative_standard_error(acov, err.size)
    return scores, series, theory_se


def test_auto_tolerance_on_an_honest_filter_passes_and_tightened_fails():
    scores, series, theory_se = _kf_run()
    spec = parse_gates({"k": 4, "estimation": {"*": {"target": 1.0, "tol": "auto"}}})
    rep = evaluate_gates(spec, scores, series=series)
    assert rep.passed, rep.lines()
    for r in rep.results:
        dof = r.name.split(".")[1]
        # the measured SE is the theoretical SE of the steady filter's error to within the SE estimate's own
        # scatter: over seeds 7-10 the ratio SE / theory ranged 0.89-1.16 (SD 8 %), so 0.25 is 3 of those SDs
        assert r.se == pytest.approx(theory_se[dof], rel=0.25), (r.name, r.se, theory_se[dof])
        assert r.bound[1] - 1.0 == pytest.approx(4 * r.se)
    # a bound tightened below the measured deviation fails, with k = 0.01 SE
    tight = parse_gates({"k": 0.01, "estimation": {"*": {"target": 1.0, "tol": "auto"}}})
    assert not evaluate_gates(tight, scores, series=series).passed
    # and a biased filter (σ claimed 20 % too small: ratio ≈ 1.25) fails the 4-SE gate
    biased = {"estimation": {c: {"ratio": v["ratio"] * 1.25} for c, v in scores["estimation"].items()}}
    ser = {k: (v / 1.25 if k.endswith(".sigma") else v) for k, v in series.items()}
    assert not any(r.passed for r in evaluate_gates(spec, biased, series=ser).results)


def test_junit_xml_round_trip(tmp_path):
    spec = parse_gates(TABLE)
    reports = [evaluate_gates(spec, _scores(), suite="dd963_hp_ss5_model/report-kf"),
               evaluate_gates(spec, _scores(estimation__pitch__ratio=0.7,
                                            prediction__5s__pitch__normalised_error=0.5), suite="b/ar")]
    path = write_junit(tmp_path / "out" / "gates.xml", reports, errors={"c/zero": "c.toml: [gates] k: bad"})
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites"
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("17", "2", "1")
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == ["dd963_hp_ss5_model/report-kf", "b/ar", "c/zero"]
    first = suites[0]
    assert (first.get("tests"), first.get("failures")) == ("8", "2")
    cases = first.findall("testcase")
    assert [c.get("name") for c in cases] == [r.name for r in reports[0].results]
    assert cases[0].get("classname") == "shipcast.gates.dd963_hp_ss5_model_report-kf"
    failed = {c.get("name"): c.find("failure") for c in cases}
    assert failed["estimation.heave.ratio"] is None
    f = failed["estimation.pitch.ratio"]
    assert f is not None and f.get("message").startswith("FAIL estimation.pitch.ratio = 0.95; bound [0.5, 0.9]")
    assert cases[0].find("system-out").text == "PASS estimation.heave.ratio = 1.05; bound [0.9, 1.1]; target 1 ± 0.1"
    assert all(c.find("failure") is None for c in suites[1].findall("testcase"))
    err = suites[2].find("testcase").find("error")
    assert err.get("message") == "c.toml: [gates] k: bad"
    assert junit_xml(reports).startswith(b"<?xml version='1.0' encoding='utf-8'?>")


def test_gates_on_a_run_of_the_example_plugin_pass_and_fail_when_tightened(tmp_path):
    """A shipped scenario scored with the examples/ plugin (a file outside the package), gated from its Result:
    ceilings just above the measured values pass, ceilings below them fail (exit code 1, JUnit failures);
    "auto" ceilings at the measured value pass (measured ≤ ceiling + 4 SE) and at half of it fail."""
    scn = load_scenario("dd963_sry_ss5_model")
    scn = replace(scn, truth=replace(scn.truth, duration_s=400.0))
    plugin = Path(__file__).resolve().parents[1] / "examples" / "my_estimator.py"
    result = run_scenario(scn, engine="linear", estimator=f"{plugin}:Smoother")
    measured = {d: result.scores.to_dict()["prediction"]["2s"][d]["normalised_error"] for d in ("sway", "roll", "yaw")}
    series = series_from_result(result)
    n_issue = result.scores.to_dict()["scoring_window"]["n_samples"] - 20  # issue times with t + 2 s inside the record
    assert series["prediction.2s.roll.error"].size == n_issue
    # the series reproduce the runner's score (the same samples, the same normaliser up to its window)
    rms = math.sqrt(np.mean(series["prediction.2s.roll.error"] ** 2))
    assert rms / result.scores.to_dict()["prediction"]["2s"]["roll"]["rms_error"] == pytest.approx(1.0, rel=1e-12)

    def gates(factor, tol=0.0):
        return parse_gates({"prediction": {"2s": {d: {"max": v * factor, "tol": tol} for d, v in measured.items()}}})

    ok = gate_result(gates(1.01), result)
    assert ok.passed and ok.suite == "dd963_sry_ss5_model/smoother"
    bad = gate_result(gates(0.99), result)
    assert bad.exit_code == 1 and len(bad.failed) == 3
    assert gate_result(gates(1.0, "auto"), result).passed
    assert not gate_result(gates(0.5, "auto"), result).passed
    root = ET.parse(write_junit(tmp_path / "g.xml", [ok, bad])).getroot()
    assert [s.get("failures") for s in root.findall("testsuite")] == ["0", "3"]


MODEL_CONSISTENT_GATES = tomllib.loads("""
[gates]
k = 4
[gates.estimation]
"*" = { target = 1.0, tol = "auto" }
[gates.prediction_ratio.2s]
"*" = { target = 1.0, tol = "auto" }
[gates.prediction_ratio.5s]
"*" = { target = 1.0, tol = "auto" }
[gates.prediction_ratio.10s]
"*" = { target = 1.0, tol = "auto" }
[gates.nees]
band = "auto"
""")["gates"]


def test_the_projects_model_consistent_gates_as_a_gates_table():
    """tests/test_gates_model_consistent.py's three gates (estimation error = σ, prediction error = the eq-80b
    bound at 2/5/10 s, NEES in its band) as a [gates] table with "auto" tolerances, on a 1200-s run of the
    shipped heave-pitch model-consistent scenario (exact linear samples of the truth's model, the report's
    filter): all pass; the same table on a filter told a 2x smaller measurement noise than the truth's fails."""
    scn = load_scenario("dd963_hp_ss5_model")
    scn = replace(scn, truth=replace(scn.truth, duration_s=1200.0))
    spec = parse_gates(MODEL_CONSISTENT_GATES, source="MODEL_CONSISTENT_GATES")
    rep = gate_result(spec, run_scenario(scn, engine="linear"))
    names = [r.name for r in rep.results]
    assert "estimation.deck.vertical.ratio" in names and "prediction.10s.pitch.ratio" in names
    assert rep.passed, rep.lines()
    assert all(r.se is not None and 0 < r.se < 0.05 for r in rep.results if r.name != "consistency.nees.mean")
    wrong = replace(scn, filter=replace(scn.filter, noise={c: v / 2 for c, v in scn.sensors.noise.items()}))
    bad = gate_result(spec, run_scenario(wrong, engine="linear"))
    assert not bad.passed and "consistency.nees.mean" in [r.name for r in bad.failed]
