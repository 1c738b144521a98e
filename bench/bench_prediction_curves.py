"""A/B in one process: the runner's predict+score stage with the per-horizon gather that prediction_curves used before
(kept here verbatim as ``old``) against the blocked one now in shipcast.testbench.scoring.metrics, on the same truth record.

    flock /tmp/shipcast_bench.lock .venv/bin/python bench/bench_prediction_curves.py dd963_sry_ss5_model dd963_hp_ss5_model

Best of 3 alternating runs each; also checks that the curves and the scores are the same.
"""
import sys
import numpy as np
from shipcast.testbench.scoring import metrics as sc
from shipcast.testbench.run.runner import run_scenario
from shipcast.testbench.scenario.schema import load_scenario

new = sc.prediction_curves
def old(*, x_hat, C, truth, phis, lags, valid, truth_rms=None):  # the previous implementation, verbatim
    N = x_hat.shape[0]
    if truth_rms is None:
        truth_rms = np.std(truth[valid], axis=0)
    out = np.empty((len(lags), C.shape[0]))
    idx_all = np.flatnonzero(valid)
    for j, lag in enumerate(lags):
        idx = idx_all[idx_all + lag < N]
        pred = x_hat[idx] @ (C @ phis[j]).T
        err = pred - truth[idx + lag]
        out[j] = np.sqrt(np.nanmean(err**2, axis=0)) / truth_rms
    return out

for name in sys.argv[1:]:
    scn = load_scenario(name)
    base = run_scenario(scn, engine="mujoco")
    td = base.truth_data
    res = {}
    for label, fn in (("old", old), ("new", new), ("old", old), ("new", new), ("old", old), ("new", new)):
        sc.prediction_curves = fn
        r = run_scenario(scn, engine="mujoco", truth=td)
        res.setdefault(label, []).append((r.meta["timings"]["predict_score_s"], r))
    sc.prediction_curves = new
    o = min(res["old"], key=lambda x: x[0]); n = min(res["new"], key=lambda x: x[0])
    d = max(float(np.max(np.abs(o[1].store[k] - n[1].store[k]))) for k in o[1].keys("curve_empirical"))
    same = o[1].scores.to_dict()["horizon_s"] == n[1].scores.to_dict()["horizon_s"] and o[1].scores.to_dict()["prediction"] == n[1].scores.to_dict()["prediction"]
    print(f"{name} ({scn.truth.duration_s:g} s): predict+score best of 3: old {o[0]:.3f} s, new {n[0]:.3f} s; "
          f"max |Δ curve| {d:.2e}; horizon/prediction scores identical: {same}")
