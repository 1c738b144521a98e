"""CI accuracy gates on the model-consistent nominal cases (both groups), MuJoCo truth, shipped seeds.

The shipped scenarios ``dd963_hp_ss5_model`` (heave-pitch, seed 1963) and ``dd963_sry_ss5_model``
(sway-roll-yaw, seed 1982) are run as shipped — 3600 s of sea at dt = 0.01 s, scored after 100 s, i.e.
N = 35 000 samples at the 0.1 s sensor period — through truth → filter → predictor → scores.  The truth's
linearisation is the filter's model, so the filter is optimal and honest:

* the RMS estimation error equals the filter's σ (ratio 1), gate ±8 %;
* the empirical RMS prediction error equals the bound √(c P(τ) cᵀ) of eq (80b) at 2, 5 and 10 s, gate ±10 %;
* the time-averaged NEES (motions, dof = number of DOFs) lies in its 95 % χ² band.

Why these tolerances hold for a correct pipeline (and fail for a wrong one)
--------------------------------------------------------------------------
A measured RMS over a finite, autocorrelated record scatters about its expectation.  Its relative
standard error is computed here from the *exact* autocovariance of the steady filter's output error
(``scores.estimation_error_acov``, c Fᴸ P cᵀ) and of the m-step prediction error
(``scores.prediction_error_acov``), both checked against the literal filter equations in
tests/test_bench_scores.py, via Isserlis (``scores.rms_relative_standard_error``).  For N = 35 000 it is
(measured by ``test_tolerances_are_at_least_four_sampling_sigmas``; heave-pitch / sway-roll-yaw):

    estimation   1.4–1.6 % / 1.5–1.8 %       prediction at 2, 5, 10 s   1.6–2.5 % / 1.7–2.4 %

so ±8 % and ±10 % are ≥ 4 sampling σ for every output (the test asserts this, so a shorter run that
would make the gate a coin toss fails loudly).  The remaining room covers the truth's time
discretisation: MuJoCo's semi-implicit Euler at dt = 0.01 s against the filter's exact
discretisation; over 5 seeds of the sway-roll-yaw case (1982, 1, 2, 3, 4) the estimation ratios averaged
1.011 (sway), 1.008 (roll), 1.019 (yaw), seed SD 1.3-2.0 % (``bench/bench_gates.py --part seeds``;
docs/validation_bench.md, "Model-consistent gates").
The NEES band is two-sided 95 % for the mean of χ²(d) over N_eff = N / τ_int independent samples, with τ_int
the integrated autocorrelation time of the NEES series itself (``scores.integrated_autocorr_time``).

Total time of this file on the 2-core CI machine: about 30 s (two 3600-s MuJoCo truths).
"""

import pytest

from shipcast.testbench.result import horizon_label
from shipcast.testbench.runner import run_scenario, sampling_errors
from shipcast.testbench.scenario import load_scenario

pytestmark = pytest.mark.slow

CASES = ("dd963_hp_ss5_model", "dd963_sry_ss5_model")
EST_TOL = 0.08  #: issue 5: estimation RMS error within ±8 % of the filter's σ
PRED_TOL = 0.10  #: issue 5: prediction error within ±10 % of the bound at 2, 5, 10 s
MIN_SIGMAS = 4.0  #: each tolerance must be at least this many sampling standard errors
ACOV_LAGS = 6000  #: 600 s of lags: the slowest error mode (sway–yaw, ~50 s) has decayed to < 1e-5


@pytest.fixture(scope="module", params=CASES)
def case(request):
    scn = load_scenario(request.param)
    assert scn.truth.fidelity == "model-consistent" and scn.truth.duration_s == 3600.0
    result = run_scenario(scn, engine="mujoco")
    assert not result.partial
    return scn, result


def _sampling_errors(scn, result) -> dict[str, dict[str, float]]:
    """{output: {"est": SE, "2s": SE, ...}} relative standard errors of the measured RMS values."""
    return sampling_errors(scn, result, n_lags=ACOV_LAGS)


def test_tolerances_are_at_least_four_sampling_sigmas(case):
    scn, result = case
    for name, se in _sampling_errors(scn, result).items():
        assert EST_TOL >= MIN_SIGMAS * se["est"], (name, se)
        for h in scn.predictor.horizons_s:
            assert PRED_TOL >= MIN_SIGMAS * se[horizon_label(h)], (name, h, se)


def test_estimation_error_matches_the_filter_sigma(case):
    scn, result = case
    est = result.scores["estimation"]
    assert set(scn.vessel.dofs) <= set(est)
    bad = {k: round(v["ratio"], 4) for k, v in est.items() if not abs(v["ratio"] - 1.0) <= EST_TOL}
    assert not bad, f"{scn.name}: estimation RMS error / σ outside 1 ± {EST_TOL}: {bad}"


@pytest.mark.parametrize("horizon", ["2s", "5s", "10s"])
def test_prediction_error_matches_the_bound(case, horizon):
    scn, result = case
    pred = result.scores["prediction"][horizon]
    assert set(scn.vessel.dofs) <= set(pred)
    bad = {k: round(v["ratio"], 4) for k, v in pred.items() if not abs(v["ratio"] - 1.0) <= PRED_TOL}
    assert not bad, f"{scn.name}: {horizon} prediction RMS error / bound outside 1 ± {PRED_TOL}: {bad}"


def test_nees_is_in_its_chi2_band(case):
    scn, result = case
    nees = result.scores["consistency"]["nees"]
    assert nees["dof"] == len(scn.vessel.dofs) and nees["over"].startswith("motions")
    lo, hi = nees["band"]
    assert lo < nees["dof"] < hi  # the band is about the χ² mean it tests
    assert lo <= nees["mean"] <= hi, f"{scn.name}: NEES mean {nees['mean']:.3f} outside [{lo:.3f}, {hi:.3f}]"
