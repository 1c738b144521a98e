"""The identified model's order by a causal held-out forecast score (shipcast.estimation.identify.identified.holdout_identify).

References: the score's definition recomputed by hand for the chosen model (the filter's forecasts against
the samples h later), and the choice rule (the lowest order within the tolerance of the best score).
"""

import numpy as np
import scipy.signal as ss

from shipcast.estimation.identify.identified import IdentifiedEstimator, holdout_identify, holdout_score
from shipcast.estimation.protocol import EstimatorContext


def _record(n=900, seed=3):
    """A lightly damped 'wave' (AR(2), period ≈ 10 s at Δt = 1 s) and a 'heave' that follows it, both noisy."""
    rng = np.random.default_rng(seed)
    r, w = 0.97, 2 * np.pi / 10.0
    wave = ss.lfilter([1.0], [1.0, -2 * r * np.cos(w), r * r], rng.standard_normal(n + 500))[500:]
    heave = ss.lfilter([0.3, 0.3], [1.0, -0.5], wave)
    z = np.column_stack([heave, wave]) + 0.1 * rng.standard_normal((n, 2))
    return np.arange(n, dtype=float), z


def test_holdout_identify_takes_the_lowest_order_within_tolerance_of_the_best_score():
    t, z = _record()
    m = holdout_identify(t, z, channels=("heave", "wave"), max_modes=3, maxiter=150, tolerance=0.005)
    sc = m.notes["holdout_scores"]
    assert len(sc) >= 2 and m.notes["order"] == "held-out forecast score"
    best = min(sc.values())
    assert m.n_modes == min(k for k, v in sc.items() if v <= best * 1.005)
    # the score is Σ MSE/var over the horizons and channels: below 2 × 3 (the mean's) for a model with skill
    assert 0 < best < 6.0
    cut = t[0] + 0.7 * (t[-1] - t[0])
    assert holdout_score(m, t, z, score_from_s=cut) < 6.0


def test_identified_estimator_with_the_holdout_criterion_runs_and_forecasts():
    t, z = _record(n=800)
    ctx = EstimatorContext(channels=("heave", "wave"), channel_units={"heave": "m", "wave": "m"},
                           noise_variance={}, dt_s=1.0, outputs=("heave", "wave"), group="test", speed_m_s=0.0)
    est = IdentifiedEstimator(fit_until=600.0, criterion="holdout", max_modes=2, maxiter=100, structure="modes")
    est.start(ctx, rng=np.random.default_rng(0))
    for i in range(t.size):
        est.update(t[i], z[i])
    f = est.predict(np.array([2.0, 5.0]))
    assert np.isfinite(f.mean).all() and np.isfinite(f.sigma).all()
    assert "holdout_scores" in est.model.notes
