"""``compare --log`` and ``replay``'s baseline rows, its fit window on a short log, its refusal of a replay that
scores nothing, and its memory against the log's length.

The log is an AR(2) process x_i = a1 x_{i-1} + a2 x_{i-2} + e_i sampled at 1 Hz (seeded), whose optimal
forecast errors are known in closed form (Box & Jenkins: the h-step error variance is σ² Σ_{j<h} ψ_j² with the
ψ-weights ψ_0 = 1, ψ_1 = a1, ψ_j = a1 ψ_{j-1} + a2 ψ_{j-2}, and the process variance
σ² (1 − a2) / ((1 + a2)((1 − a2)² − a1²))).
"""

from __future__ import annotations

import io
import json
import math
import sys
import tracemalloc

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.estimation import registry
from shipcast.io.logs import read_log
from shipcast.testbench.replay.log_compare import FIT_FRACTION, compare_log, not_better_than, plan_fit
from shipcast.testbench.replay.log_replay import ReplayError, replay_log
from shipcast.testbench.scoring.statistics import paired_difference, rms_error

A1, A2 = 1.5, -0.9


def _ar2(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(n + 200)
    x = np.zeros(n + 200)
    for i in range(2, x.size):
        x[i] = A1 * x[i - 1] + A2 * x[i - 2] + e[i]
    return x[200:]


def _theory_normalised_error(steps: int) -> float:
    """√(h-step error variance / process variance) of the AR(2) above (module doc)."""
    psi = [1.0, A1]
    while len(psi) < steps:
        psi.append(A1 * psi[-1] + A2 * psi[-2])
    var_x = (1 - A2) / ((1 + A2) * ((1 - A2) ** 2 - A1 ** 2))
    return math.sqrt(sum(p * p for p in psi[:steps]) / var_x)


def _write(path, n: int, seed: int = 3):
    t = np.arange(n, dtype=float)
    # scaled to a plausible roll and pitch in rad (std 0.19 rad; the screen refuses |angle| > π/2); the
    # normalised errors do not depend on the scale
    cols = np.column_stack([t, 0.05 * _ar2(n, seed), 0.05 * _ar2(n, seed + 1)])
    path.write_text("time,R,P\n" + "\n".join(f"{a:.0f},{b:.6g},{c:.6g}" for a, b, c in cols) + "\n")
    return path


COLS = "t=time,roll=R,pitch=P"


def _cli(argv):
    out, err = io.StringIO(), io.StringIO()
    old = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, err
    try:
        rc = main(argv)
    finally:
        sys.stdout, sys.stderr = old
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("log") / "ar2.csv", 3000)


def test_compare_on_a_log_pairs_the_estimators_as_on_scenarios(log_path):
    log = read_log(log_path, columns=COLS)
    names = ["ar", "persistence", "zero"]
    comp = compare_log(log, names, horizons_s=[2.0, 5.0], score_from_s=600.0)
    # the reference: each estimator replayed alone and the paired difference formed by hand from its arrays
    alone = {n: replay_log(log, registry.load(n, {}), horizons_s=[2.0, 5.0], score_from_s=600.0,
                           rng=np.random.default_rng(0)) for n in names}
    x = alone["ar"].z
    valid = alone["ar"].t >= 600.0
    rms = x[valid].std(axis=0)
    for h, lag in ((2.0, 2), (5.0, 5)):
        for j, c in enumerate(("roll", "pitch")):
            issue = np.flatnonzero(valid)[:-lag]
            ea = alone["ar"].pred[issue, [2.0, 5.0].index(h), j] - x[issue + lag, j]
            eb = alone["zero"].pred[issue, [2.0, 5.0].index(h), j] - x[issue + lag, j]
            ref = paired_difference(ea, eb, normaliser=rms[j])
            got = comp.paired["ar"]["zero"]["prediction"][h][c]
            assert got.diff == pytest.approx(ref.diff, rel=1e-12) and got.se == pytest.approx(ref.se, rel=1e-12)
            assert comp.rows["ar"].prediction[h][c] == pytest.approx(ref.a, rel=1e-12)
            # the AR forecast of an AR(2) process is near the optimal one: within 3 of its own sampling SEs,
            # plus 0.02 for its fitted coefficients (excess error of order p/N, p ≤ 60 lags, N = 600 fit samples)
            se = rms_error(ea, normaliser=rms[j]).se
            assert abs(ref.a - _theory_normalised_error(lag)) < 3 * se + 0.02
            # and it beats the zero forecast by far more than 2 SE (theory: 0.48 at 2 s against 1)
            assert got.a_beats_b()
    assert not not_better_than(comp, "ar", "zero")


def test_compare_on_a_log_scores_the_band_as_the_replay_does(log_path):
    # compare's coverage (from the kept errors and σ, with its SE) is the replay's own coverage95 (the driver's
    # running count): the same forecasts, the same band ± 1.96 √(σ² + R)
    log = read_log(log_path, columns=COLS)
    comp = compare_log(log, ["ar", "zero"], horizons_s=[2.0, 5.0], score_from_s=600.0)
    alone = replay_log(log, registry.load("ar", {}), horizons_s=[2.0, 5.0], score_from_s=600.0,
                       rng=np.random.default_rng(0))
    for h in (2.0, 5.0):
        for c in ("roll", "pitch"):
            cov = comp.rows["ar"].coverage[h][c]
            assert cov.value == pytest.approx(alone.scores.prediction[h][c].coverage95, abs=1e-12)
            assert cov.n == alone.scores.prediction[h][c].n
            # the AR's σ on an AR process is honest: 0.95 within 3 SE, plus 0.01 for its σ fitted on 600
            # samples (relative error ≈ 1/√(2·600) = 3 %, which moves the coverage by 2φ(1.96)·1.96·0.03 ≈ 0.007)
            assert abs(cov.value - 0.95) < 3 * cov.se + 0.01, (h, c, cov)
    assert comp.rows["zero"].coverage == {}


def test_compare_cli_on_a_log_prints_the_table_and_writes_json(log_path, tmp_path):
    rc, out, err = _cli(["compare", "--log", str(log_path), "--columns", COLS, "--estimators", "ar,zero",
                         "--horizons", "2s", "--score-from", "600s", "--out", str(tmp_path / "c"), "--no-figures"])
    assert rc == 0, err
    assert "| ar |" in out and "| zero |" in out and "X − ar" in out
    obj = json.loads((tmp_path / "c" / "compare.json").read_text())
    entry = obj["logs"][str(log_path)]
    p = entry["paired"]["zero"]["ar"]["prediction"]["2s"]["roll"]
    assert p["diff"] > 2 * p["se"]  # zero is worse than ar
    assert entry["estimators"]["ar"]["prediction"]["2s"]["roll"]["coverage95"]["se"] > 0
    assert "cov95 2s roll" in out
    rc, _, err = _cli(["compare", "dd963_sry_ss5_model", "--log", str(log_path), "--columns", COLS])
    assert rc == 2 and "give scenarios or --log, not both" in err


def test_replay_prints_its_row_beside_ar_and_zero_and_marks_where_it_does_not_beat_zero(log_path, tmp_path):
    # persistence on an AR(2) of period ~11 s is worse than zero at 5 s (its error is x(t+5) − x(t): √2 × RMS
    # at a lag where the autocorrelation is near −0.7), so that horizon is marked; ar beats zero everywhere
    rc, out, err = _cli(["replay", str(log_path), "--columns", COLS, "--estimator", "persistence",
                         "--horizons", "2s,5s", "--out", str(tmp_path / "r"), "--no-figures"])
    assert rc == 0, err
    lines = out.splitlines()
    rows = {ln.split()[0]: ln for ln in lines if ln.split() and ln.split()[0] in ("persistence", "ar", "zero")}
    assert set(rows) == {"persistence", "ar", "zero"}
    assert "!" in rows["persistence"]
    assert any(ln.startswith("! persistence is not significantly better than zero") and "roll 5s" in ln
               for ln in lines)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert "roll" in summary["baselines"]["not_better_than_zero"]["5s"]
    rc, out, _ = _cli(["replay", str(log_path), "--columns", COLS, "--estimator", "ar", "--horizons", "2s",
                       "--out", str(tmp_path / "r2"), "--no-figures"])
    assert rc == 0 and "ar beats zero by more than 2 paired SE at every horizon" in out
    rc, out, _ = _cli(["replay", str(log_path), "--columns", COLS, "--estimator", "zero", "--horizons", "2s",
                       "--no-baselines", "--out", str(tmp_path / "r3"), "--no-figures"])
    assert rc == 0 and "beside the baselines" not in out


def test_a_short_log_is_fitted_on_a_stated_fraction_of_itself(tmp_path):
    short = _write(tmp_path / "short.csv", 1000)
    log = read_log(short, columns=COLS)
    plan = plan_fit(log, ["identified", "ar"])  # identified's default window is 1800 s, the log lasts 999 s
    assert plan.params["identified"]["fit_until"] == pytest.approx(FIT_FRACTION * 999.0)
    # both rows are scored on the same samples: from the longer of the two windows (the AR's 600 s)
    assert plan.score_from_s == pytest.approx(max(FIT_FRACTION * 999.0, 600.0))
    assert "not longer than the default fit window (identified's 1800 s)" in plan.note and "60 %" in plan.note
    assert "fit_until" not in plan.params["ar"]
    given = plan_fit(log, ["identified"], params={"identified": {"fit_until": 300.0}})
    assert given.params["identified"]["fit_until"] == 300.0 and not given.note
    assert given.score_from_s == 300.0
    # the AR's sliding window is its fit window: on a 599-s log it becomes 60 % of it too
    ar = plan_fit(read_log(_write(tmp_path / "shorter.csv", 600), columns=COLS), ["ar"])
    assert ar.params["ar"]["window_s"] == pytest.approx(FIT_FRACTION * 599.0) and "ar's 600 s" in ar.note


def test_a_replay_that_would_score_nothing_is_refused_with_why(tmp_path):
    short = _write(tmp_path / "short.csv", 200)
    rc, out, err = _cli(["replay", str(short), "--columns", COLS, "--estimator", "ar", "--param", "window_s=100",
                         "--score-from", "195s", "--out", str(tmp_path / "r"), "--no-figures"])
    assert rc == 2 and out == ""
    assert len(err.splitlines()) == 1
    assert "nothing to score: the log runs from t = 0 s to 199 s (199 s), scoring starts at t = 195 s" in err
    assert not (tmp_path / "r").exists()
    rc, _, err = _cli(["replay", str(short), "--columns", COLS, "--estimator", "identified", "--fit-until", "1h",
                       "--out", str(tmp_path / "r"), "--no-figures"])
    assert rc == 2 and "scoring starts at t = 3600 s" in err


def _peak_bytes(path) -> int:
    log = read_log(path, columns=COLS)
    tracemalloc.start()
    try:
        replay_log(log, registry.load("zero", {}), horizons_s=[2.0, 5.0, 10.0], score_from_s=100.0,
                   rng=np.random.default_rng(0))
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_replay_memory_grows_only_by_the_per_sample_series(tmp_path):
    # 20k and 200k rows: the growth per row is what the replay keeps per sample, with its transient copies:
    # the log's t and its matrix, and both on the clock (2 + 2k); the estimate and σ, in the sink's blocks and
    # joined (4k); the forecast and σ at the S = 3 scored horizons at issue time (2Sk): 8 B × (2 + 6k + 2Sk)
    # = 208 B for k = 2 channels (+25 % for the lists and block overheads around them).  What must never be
    # kept per row is the forecasts at the error curve's 21 lags (1-s steps to 20 s at 1 Hz: another
    # 8 B × 21 × k = 336 B per row).  1M rows then stay far below 1 GB.
    small, large = _write(tmp_path / "a.csv", 20_000), _write(tmp_path / "b.csv", 200_000)
    p_small, p_large = _peak_bytes(small), _peak_bytes(large)
    per_row = (p_large - p_small) / 180_000
    k, S = 2, 3
    assert per_row <= 1.25 * 8 * (2 + 6 * k + 2 * S * k), per_row
    assert per_row * 1_000_000 < 1e9


def test_replay_summary_counts_the_bad_samples_taken_as_dropouts(tmp_path):
    """Three implausible values (2 rolls, 1 pitch: raw counts among radians, an inf) on the AR(2) log: the summary
    (summary.json and --json alike) counts them per channel, the text output says so in one line; a clean log
    counts none and prints no such line."""
    good = _write(tmp_path / "good.csv", 1200)
    lines = good.read_text().splitlines()
    for i, col, v in ((301, 1, "1088"), (640, 1, "inf"), (902, 2, "-700")):  # line i is row i - 1 (the header)
        f = lines[i].split(",")
        f[col] = v
        lines[i] = ",".join(f)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    argv = ["--columns", COLS, "--horizons", "2s,5s", "--no-figures"]
    rc, out, _ = _cli(["replay", str(bad), *argv, "--json", "--out", str(tmp_path / "b")])
    assert rc == 0
    s = json.loads(out)
    assert s["bad_samples"] == {"policy": "dropout", "dropouts": {"roll": 2, "pitch": 1}, "refused": 0}
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["bad_samples"] == s["bad_samples"]
    rc, out, _ = _cli(["replay", str(bad), *argv, "--out", str(tmp_path / "b2")])
    assert rc == 0 and ("bad samples: 3 taken as dropouts (roll 2, pitch 1), 0 refused (--bad-samples dropout)"
                        in out.splitlines())
    rc, out, _ = _cli(["replay", str(good), *argv, "--out", str(tmp_path / "g")])
    assert rc == 0 and "taken as dropouts" not in out
    s = json.loads((tmp_path / "g" / "summary.json").read_text())
    assert s["bad_samples"] == {"policy": "dropout", "dropouts": {}, "refused": 0}
