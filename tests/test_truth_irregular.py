"""Irregular sea, model-consistent: RMS of every DOF against the model's Lyapunov RMS (issue 4,
"Done when" 2), with the sampling uncertainty computed from the model's autocovariance.

σ_rel of an RMS over T seconds is √(T_int/T) (shipcast.truth.stats).  At 2 h it is 1.7 % (heave),
1.9 % (pitch), 1.8 % (sway, yaw) and 5.5 % (roll: ζ ≈ 0.02, T_int = 22 s).  The 5 % criterion is
only a test where it is several σ, so every group runs N independent 2-h records (independent
seeds, each started in the model's stationary distribution, so the pooled mean square is an
unbiased estimate over N·2 h) with N the smallest number for which 5 % ≥ 2 σ_pooled for every
DOF (test time budget: 2 σ, not 3): heave-pitch N = 1, sway-roll-yaw N = 5 (for roll).  Each individual 2-h record is also
checked, against 5 % where that is ≥ 2.5 σ (heave, pitch, sway, yaw), and against 2.5 σ for roll.
"""

import math

import numpy as np
import pytest

from shipcast import models
from shipcast.truth import TruthConfig, simulate
from shipcast.truth.stats import correlation_time, rms_sampling_sigma

FT = 0.3048
T_RUN = 7200.0
CASES = {"heave-pitch": (21.0 * FT, 0.0), "sway-roll-yaw": (15.5 * FT, math.pi / 4)}


@pytest.mark.parametrize("group", [pytest.param(g, marks=pytest.mark.slow) if g == "sway-roll-yaw" else g for g in CASES])
def test_irregular_rms_matches_lyapunov(group):
    speed, heading = CASES[group]
    model = models.build_model(group, speed=speed, heading=heading, hs=10 * FT, wm=0.72)
    rms = model.rms()
    cfg = TruthConfig(group=group, speed=speed, heading=heading, duration=T_RUN, sensors=None)
    sig = {d: rms_sampling_sigma(model, d, T_RUN) for d in cfg.dofs}
    n_runs = max(math.ceil((2.0 * s / 0.05) ** 2) for s in sig.values())
    ms = {d: [] for d in cfg.dofs}
    for seed in np.random.SeedSequence(20260413).spawn(n_runs):
        rec = simulate(cfg, np.random.default_rng(seed))
        for d in cfg.dofs:
            ms[d].append(float(np.mean(rec[d] ** 2)))
    lines = []
    for d in cfg.dofs:
        per_run = np.sqrt(ms[d]) / rms[d] - 1.0
        pooled = math.sqrt(np.mean(ms[d])) / rms[d] - 1.0
        s_pool = sig[d] / math.sqrt(n_runs)
        lines.append(f"{d}: Lyapunov RMS {rms[d]:.4g}, T_int {correlation_time(model, d):.2f} s; "
                     f"pooled {pooled:+.2%} (sigma {s_pool:.2%}, {n_runs} x 2 h), "
                     f"first 2 h {per_run[0]:+.2%} (sigma {sig[d]:.2%})")
        assert 0.05 >= 2.0 * s_pool
        assert abs(pooled) < 0.05, lines[-1]
        bound = 0.05 if 0.05 >= 2.5 * sig[d] else 2.5 * sig[d]
        assert np.all(np.abs(per_run) < bound), (d, per_run, bound)
    print(f"\n{group}: " + "; ".join(lines))
