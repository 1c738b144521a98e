"""adaptive-kf's ``forces`` param: the fitted force filters from the vessel's grid cache, end to end.

A short (200 s) report-physics record keeps it cheap; the consistency figures (6 seeds × 60 min) are
bench/bench_adaptive.py --only physics_seeds (notes/validation_adaptive.md).  The lattice is narrowed
(ωm 0.62–0.82 rad/s, |φ| every 22.5°) so that the first run fits few grid nodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipcast.estimation import report_noise
from shipcast.estimation.sea.estimator import AdaptiveKF
from shipcast.estimation.protocol import EstimatorContext, EstimatorError
from shipcast.models import build_model
from shipcast.truth import simulate
from shipcast.truth.config import SeaConfig, SensorConfig, TruthConfig
from shipcast.vessel.dd963 import DD963Vessel

DT = 0.1
U_SRY = 15.5 * 0.3048
DOFS = ("sway", "roll", "yaw")
NARROW = dict(wm_range_rad_s=(0.62, 0.82), phi_step_rad=math.radians(22.5))


class ReportOnlyVessel:
    """A vessel with the report model and no fitted force filters."""

    def filter_model(self, group, *, speed_m_s, heading_rad, hs_m, wm_rad_s, sea_variant=None, deck_point=None):
        return build_model(group, speed=speed_m_s, heading=heading_rad, hs=hs_m, wm=wm_rad_s)


def _ctx(vessel):
    V = report_noise("sway-roll-yaw")
    return EstimatorContext(channels=DOFS, channel_units={"sway": "m", "roll": "rad", "yaw": "rad"},
                            noise_variance={c: V[c] / DT for c in DOFS}, dt_s=DT, outputs=DOFS, group="sway-roll-yaw",
                            speed_m_s=U_SRY, vessel_object=vessel)


def test_bad_forces_value_is_named():
    with pytest.raises(EstimatorError, match=r"param forces must be one of 'report', 'fitted', got 'exact'"):
        AdaptiveKF(forces="exact")
    with pytest.raises(EstimatorError, match=r"param force_cache must be a folder .* got 3"):
        AdaptiveKF(forces="fitted", force_cache=3)


def test_fitted_needs_a_vessel_that_offers_it():
    est = AdaptiveKF(forces="fitted")
    with pytest.raises(EstimatorError, match="needs a vessel that offers fitted force filters.*ReportOnlyVessel"):
        est.start(_ctx(ReportOnlyVessel()), rng=np.random.default_rng(0))


@pytest.fixture(scope="module")
def record():
    cfg = TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=U_SRY, heading=math.radians(45),
                      sea=SeaConfig(hs=3.048, wm=0.72), duration=200.0, dt=0.01,
                      sensors=SensorConfig(channels=DOFS, dt=DT, noise_intensity=report_noise("sway-roll-yaw")))
    rec = simulate(cfg, np.random.default_rng(5))
    return np.column_stack([rec.measured[d] for d in DOFS])


def _run(z, cache):
    est = AdaptiveKF(forces="fitted", force_cache=str(cache), **NARROW)
    est.start(_ctx(DD963Vessel()), rng=np.random.default_rng(0))
    out = est.update_many(np.arange(z.shape[0]) * DT, z, np.array([2.0]))
    return est, out


@pytest.mark.slow
def test_fitted_runs_end_to_end_and_the_cache_gives_the_same_bits(record, tmp_path):
    est, out = _run(record, tmp_path)
    fm = est.sea_estimate()["force_model"]
    assert fm["forces"] == "fitted" and fm["builds_fitted"] > 0 and fm["fits"] > 0
    assert est.n_redesigns >= 1  # the sea fits (t = 120, 180 s) moved the design from the default guess
    assert est.filter.design.model.meta["forces"] == "fitted"  # the current design carries the fitted filters
    assert np.all(np.isfinite(out.mean)) and np.all(out.sigma > 0)
    # a second run on the same disk cache fits nothing and gives the same bits
    est2, out2 = _run(record, tmp_path)
    fm2 = est2.sea_estimate()["force_model"]
    assert fm2["fits"] == 0 and fm2["hits_disk"] == fm["fits"]
    assert np.array_equal(out.mean, out2.mean) and np.array_equal(out.sigma, out2.sigma)
