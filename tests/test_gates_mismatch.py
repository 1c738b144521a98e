"""CI gate: a filter designed for the wrong modal frequency does worse than the matched one (report Figs 4.6–4.10).

The shipped scenarios ``dd963_hp_wm_mismatch`` and ``dd963_sry_wm_mismatch`` (seed 1963 / 1982) have a
model-consistent MuJoCo truth in a sea of ωm = 0.52 rad/s and a filter designed at 0.72 rad/s.  The matched
case is the same scenario with the design ωm set to the sea's, scored on **the same truth record**
(``run_scenario(..., truth=...)``): a paired comparison, so the sea's own sampling variability cancels.

Why the gate is sound: for a model-consistent truth the matched steady Kalman filter is the linear MMSE
estimator, so every other linear filter has an expected squared error at least as large, per output and per
prediction horizon.  Measured on a finite record, the difference D = mean(e_mis² − e_matched²) has a sampling
standard error SE = std(d_k) √(τ_int / N), τ_int the integrated autocorrelation time of d_k
(``scores.integrated_autocorr_time``).  The gate asserts D > 3 SE for every DOF, for the estimate and for the
5-s prediction.  Measured on the shipped 3600-s records (``bench/bench_gates.py --part mismatch``;
notes/validation_bench.md, "ωm mismatch"): estimate D / SE = 9.1 (heave), 12.8 (pitch), 9.5 (sway), 6.7 (roll),
8.0 (yaw); 5-s prediction 7.9, 9.4, 8.0, 10.2, 9.8.

Time on the 2-core CI machine: about 30 s (two 3600-s truths, four filters).
"""

from dataclasses import replace

import numpy as np
import pytest

from shipcast.testbench.scoring import metrics as sc
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import load_scenario

pytestmark = pytest.mark.slow

CASES = ("dd963_hp_wm_mismatch", "dd963_sry_wm_mismatch")
Z_MIN = 3.0  #: the mismatched filter's extra mean squared error must exceed 3 sampling standard errors


@pytest.fixture(scope="module", params=CASES)
def pair(request):
    scn = load_scenario(request.param)
    assert scn.truth.fidelity == "model-consistent"
    assert scn.filter.design.wm_rad_s == pytest.approx(0.72) and scn.truth.sea.wm_rad_s == pytest.approx(0.52)
    mis = run_scenario(scn, engine="mujoco")
    matched_scn = replace(scn, filter=replace(scn.filter, design=replace(scn.filter.design,
                                                                         wm_rad_s=scn.truth.sea.wm_rad_s)))
    matched = run_scenario(matched_scn, engine="mujoco", truth=mis.truth_data)
    np.testing.assert_array_equal(mis.series("meas", scn.vessel.dofs[0]), matched.series("meas", scn.vessel.dofs[0]))
    return scn, mis, matched


def _paired_z(e_mis: np.ndarray, e_ok: np.ndarray) -> tuple[float, float]:
    """(D, D / SE) of D = mean(e_mis² − e_ok²), SE from the integrated autocorrelation time."""
    ok = np.isfinite(e_mis) & np.isfinite(e_ok)
    d = e_mis[ok] ** 2 - e_ok[ok] ** 2
    tau = sc.integrated_autocorr_time(d)
    se = float(np.std(d) * np.sqrt(tau / d.size))
    return float(d.mean()), float(d.mean() / se)


def test_mismatched_estimate_is_worse_than_matched(pair):
    scn, mis, ok = pair
    v = mis.t >= scn.scoring.skip_s
    for dof in scn.vessel.dofs:
        D, z = _paired_z((mis.series("est", dof) - mis.series("truth", dof))[v],
                         (ok.series("est", dof) - ok.series("truth", dof))[v])
        assert z > Z_MIN, f"{scn.name} {dof}: extra MSE {D:.3g} is only {z:.2f} standard errors"
        assert mis.scores.to_dict()["estimation"][dof]["rms_error"] > ok.scores.to_dict()["estimation"][dof]["rms_error"]


def test_mismatched_5s_prediction_is_worse_than_matched(pair):
    scn, mis, ok = pair
    v = mis.t >= scn.scoring.skip_s + 5.0  # predictions issued inside the scoring window
    for dof in scn.vessel.dofs:
        D, z = _paired_z((mis.series("pred", dof, 5.0) - mis.series("truth", dof))[v],
                         (ok.series("pred", dof, 5.0) - ok.series("truth", dof))[v])
        assert z > Z_MIN, f"{scn.name} {dof}: extra 5-s prediction MSE {D:.3g} is only {z:.2f} standard errors"
        assert mis.scores.to_dict()["prediction"]["5s"][dof]["rms_error"] > ok.scores.to_dict()["prediction"]["5s"][dof]["rms_error"]
