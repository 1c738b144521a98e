"""Report-physics attribution is self-consistent (issue 4, "Done when" 4).

With every switch off, report physics (a random-phase component sea of the model's own rational
encounter spectrum, forces at the encounter frequency, linear damping, linear rigid body) must
reproduce the model's Lyapunov RMS; with only the exact spectrum switched on it must reproduce the
sampling-free spectral prediction (which for roll is 0.31 of the model: the finding of
notes/validation_truth.md).  Tolerance: 3 σ, σ the Gaussian sampling σ of a 1800-s RMS from the
model's autocovariance (shipcast.truth.stats): the record after a 300-s start is 1500 s; a
random-phase sum with fixed amplitudes fluctuates less than a Gaussian process, except for roll
whose resonance (bandwidth 2ζω ≈ 0.02 rad/s) spans only ~5 of the 1024 components, which adds a
realisation spread of the same order, so roll gets 4 σ.
"""

import math

import numpy as np
import pytest

from shipcast import models
from shipcast.truth import Physics, SeaConfig, TruthConfig, simulate
from shipcast.truth.dd963.attribution import spectral_std
from shipcast.truth.stats import rms_sampling_sigma

FT = 0.3048


@pytest.mark.parametrize("physics", [Physics.linear(), Physics(True, False, False, False)],
                         ids=["all-off", "only-exact-spectrum"])
def test_linear_switch_sets_match_spectral_prediction(physics):
    cfg = TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=15.5 * FT, heading=math.pi / 4,
                      duration=1800.0, sensors=None, sea=SeaConfig(n_components=1024), physics=physics)
    model = models.build_model(cfg.group, speed=cfg.speed, heading=cfg.heading, hs=cfg.sea.hs, wm=cfg.sea.wm)
    rms = model.rms()
    pred = spectral_std(cfg, physics)
    if physics == Physics.linear():
        for d in cfg.dofs:  # the predictor itself reproduces the Lyapunov RMS
            assert abs(pred[d] / rms[d] - 1) < 0.01, (d, pred[d], rms[d])
    rec = simulate(cfg, np.random.default_rng(5))
    i0 = int(300 / cfg.dt)
    for d in cfg.dofs:
        s = rms_sampling_sigma(model, d, cfg.duration - 300.0)
        k = 4.0 if d == "roll" else 3.0
        got = float(np.std(rec[d][i0:]))
        assert abs(got / pred[d] - 1) < k * s, f"{d}: sim {got:.4g}, predicted {pred[d]:.4g} (sigma {s:.2%})"
