"""CI gate on the sway-roll-yaw nominal case in report physics: how far ahead roll can be predicted.

Scenario ``dd963_sry_ss5_physics`` (seed 1983, as shipped) shortened to 1800 s of sea (scored after 100 s):
MuJoCo truth with the report's approximations removed (exact Bretschneider spectrum in 256 components,
forces at each component's wave frequency, quadratic roll damping, nonlinear rigid body); the filter is the
report's model at the nominal point.

What the issue asked, and why this gate is different
----------------------------------------------------
Issue 5 asks for "roll horizon at 25 % ≥ a floor = measured value − 3 standard errors".  Measured with the
current truth, the roll horizon at 25 % (first τ where the RMS prediction error reaches 25 % of the true RMS
roll) is **0 s for every seed** (6 seeds: 1983, 1, 2, 3, 4, 5 at 1800 s): with the exact spectrum the true
roll RMS is 0.0218 rad (1.25°), 3.6× less than the model's 0.0795 rad, because the Bretschneider sea has
almost no energy at the roll resonance (encounter 0.48 rad/s ↔ wave 0.42 rad/s) where the model's rational
spectrum fit has plenty (switching ``exact_spectrum`` off alone brings roll back to 0.056 rad).  The filter's
roll error stays at its σ ≈ 0.0096 rad (0.55°, set by the report's roll-noise intensity), so already at
τ = 0 the normalised error is 0.426 ± 0.007 > 0.25.  A floor of "0 s − 3 SE" would assert nothing.

So the gate bounds the normalised roll prediction-error curve from *above* at the scored horizons, which is
the same statement as a floor on the horizon at any threshold the curve crosses there (the horizon at
threshold θ is where the curve first reaches θ; a curve under its ceiling reaches θ no earlier):

    normalised RMS roll prediction error at τ  ≤  ceiling(τ) = mean + 3 SD over the 6 seeds

Measured (the 6-seed loop, now ``bench/bench_gates.py --part physics``; notes/validation_bench.md, "Report
physics"), 1800-s records, when the constants were pinned (a re-measurement on 2026-12-15 gave
0.5828 ± 0.0130, 0.9748 ± 0.0134, 1.2565 ± 0.0099 and 0.967 ± 0.015: ceilings within 0.005 of these):

    τ = 2 s:  0.5832 ± 0.0123  → ceiling 0.620
    τ = 5 s:  0.9759 ± 0.0114  → ceiling 1.010
    τ = 10 s: 1.2572 ± 0.0089  → ceiling 1.284

(mean ± sample SD of one run's value; the SD is the standard error of the single fixed-seed run this test
makes).  The filter's roll estimate error stays honest: RMS/σ = 0.967 ± 0.015 → gate [0.92, 1.01].
The horizon at 25 % itself is reported in the summary (``scores.horizon_s.roll``) and in the docs.

Time on the 2-core CI machine: about 10 s.
"""

from dataclasses import replace

import pytest

from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import load_scenario

pytestmark = pytest.mark.slow

DURATION_S = 1800.0
#: mean + 3 SD of the normalised roll prediction error over seeds 1983, 1, 2, 3, 4, 5 (1800 s each)
CEILING = {"2s": 0.5832 + 3 * 0.0123, "5s": 0.9759 + 3 * 0.0114, "10s": 1.2572 + 3 * 0.0089}
#: mean ∓ 3 SD of the roll estimation RMS error / filter σ over the same seeds: 0.967 ± 0.015
EST_RATIO_BAND = (0.967 - 3 * 0.015, 0.967 + 3 * 0.015)


@pytest.fixture(scope="module")
def result():
    scn = load_scenario("dd963_sry_ss5_physics")
    assert scn.truth.fidelity == "report-physics" and scn.truth.seed == 1983
    r = run_scenario(replace(scn, truth=replace(scn.truth, duration_s=DURATION_S)), engine="mujoco")
    assert not r.partial
    return r


@pytest.mark.parametrize("horizon", ["2s", "5s", "10s"])
def test_roll_prediction_error_stays_under_its_ceiling(result, horizon):
    e = result.scores.to_dict()["prediction"][horizon]["roll"]["normalised_error"]
    assert e <= CEILING[horizon], f"roll {horizon}: normalised prediction error {e:.4f} > ceiling {CEILING[horizon]:.4f}"


def test_roll_estimate_error_matches_its_sigma_within_the_seed_spread(result):
    r = result.scores.to_dict()["estimation"]["roll"]["ratio"]
    lo, hi = EST_RATIO_BAND
    assert lo <= r <= hi, f"roll estimation RMS error / σ = {r:.4f} outside [{lo:.3f}, {hi:.3f}]"


def test_roll_horizon_is_reported(result):
    h = result.scores.to_dict()["horizon_s"]["roll"]
    assert h["threshold"] == 0.25 and h["empirical"] >= 0.0
    assert h["perfect_state_theory"] > h["theory"] > 0.0  # the model's own curves (eq 80a/b) do cross 25 %
