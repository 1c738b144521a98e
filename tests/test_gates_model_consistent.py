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
notes/validation_bench.md, "Model-consistent gates").
The NEES band is two-sided 95 % for the mean of χ²(d) over N_eff = N / τ_int independent samples, with τ_int
the integrated autocorrelation time of the NEES series itself (``scores.integrated_autocorr_time``).

The bounds are the scenarios' own ``[gates]`` tables, evaluated by ``shipcast.testbench.scoring.gates`` — the one
implementation ``shipcast gate`` runs for users — so the project's CI gates and a user's are the same code.

Total time of this file on the 2-core CI machine: about 30 s (two 3600-s MuJoCo truths).
"""

import pytest

from shipcast.testbench.scoring.gates import gate_result, parse_gates
from shipcast.conventions import horizon_label
from shipcast.testbench.run.runner import run_scenario, sampling_errors
from shipcast.testbench.scenario.schema import load_scenario

pytestmark = pytest.mark.slow

CASES = ("dd963_hp_ss5_model", "dd963_sry_ss5_model")
MIN_SIGMAS = 4.0  #: each tolerance must be at least this many sampling standard errors
ACOV_LAGS = 6000  #: 600 s of lags: the slowest error mode (sway–yaw, ~50 s) has decayed to < 1e-5


@pytest.fixture(scope="module", params=CASES)
def case(request):
    scn = load_scenario(request.param)
    assert scn.truth.fidelity == "model-consistent" and scn.truth.duration_s == 3600.0
    result = run_scenario(scn, engine="mujoco")
    assert not result.partial
    return scn, result, parse_gates(scn.gates, source=scn.source)


def _tolerance(spec, section: str, horizon: str | None = None) -> float:
    """The half-width of the scenario's "*" range gate in ``section`` (at ``horizon``)."""
    g = next(g for g in spec.gates if g.section == section and g.output == "*" and (horizon is None or g.horizon == horizon))
    return 0.5 * (g.hi - g.lo)


def test_tolerances_are_at_least_four_sampling_sigmas(case):
    scn, result, spec = case
    est_tol = _tolerance(spec, "estimation")
    assert est_tol == pytest.approx(0.08)  # issue 5: estimation RMS error within ±8 % of the filter's σ
    for name, se in sampling_errors(scn, result, n_lags=ACOV_LAGS).items():
        assert est_tol >= MIN_SIGMAS * se["est"], (name, se)
        for h in scn.predictor.horizons_s:
            lab = horizon_label(h)
            pred_tol = _tolerance(spec, "prediction_ratio", lab)
            assert pred_tol == pytest.approx(0.10)  # issue 5: prediction error within ±10 % of the bound
            assert pred_tol >= MIN_SIGMAS * se[lab], (name, h, se)


def test_the_scenarios_gates_pass(case):
    scn, result, spec = case
    report = gate_result(spec, result)
    names = {r.name for r in report.results}
    for d in scn.vessel.dofs:
        assert f"estimation.{d}.ratio" in names
        for h in ("2s", "5s", "10s"):
            assert f"prediction.{h}.{d}.ratio" in names
    assert "consistency.nees.mean" in names
    assert report.passed, "\n".join(r.line() for r in report.failed)


def test_nees_is_over_the_motions_and_its_band_is_about_its_dof(case):
    scn, result, _ = case
    nees = result.scores.to_dict()["consistency"]["nees"]
    assert nees["dof"] == len(scn.vessel.dofs) and nees["over"].startswith("motions")
    lo, hi = nees["band"]
    assert lo < nees["dof"] < hi  # the band is about the χ² mean it tests
