"""adaptive-kf's short-crested sea in the filter model (``spreading_s``, :func:`shipcast.estimation.sea.likelihood.systems.sum_directions`).

References: the summed model against the single long-crested model (exact where every direction is the same
heading); the rank of the spectral matrix (one per independent direction, against one for a long-crested
sea); on a record simulated from a finer short-crested model than the filter's (7 Gauss directions of the
truth's cos-2s spreading against the filter's 3, no MuJoCo), the issue's consistency line: NEES within ±25 %
of its 3 degrees of freedom and every error/σ in [0.85, 1.2], where the long-crested filter's NEES is not.
The MuJoCo runs (6 seeds of each realistic sea) are bench/bench_adaptive.py's ``spreading`` section
(notes/validation_adaptive.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipcast.estimation import report_noise, simulate_sampled
from shipcast.estimation.sea.estimator import AdaptiveKF
from shipcast.estimation.sea.model import spread_directions, spread_model
from shipcast.estimation.kalman import EstimationError
from shipcast.estimation.protocol import EstimatorError
from shipcast.estimation.sea.likelihood.whittle import unit_response
from shipcast.estimation.sea.likelihood.systems import sum_directions
from shipcast.models import build_model
from shipcast.models.database.directions import spreading_quadrature

from estimation_helpers import sway_roll_yaw_context

DT = 0.1
U = 15.5 * 0.3048
G = "sway-roll-yaw"
DOFS = ("sway", "roll", "yaw")
HS = 10 * 0.3048


def _model(wm, phi, hs=1.0):
    return build_model(G, speed=U, heading=phi, hs=hs, wm=wm)


def _ctx():
    return sway_roll_yaw_context(dt=DT, speed=U)


def _spectral_matrix(m, omega):
    R = unit_response(m, m.output_rows(DOFS), omega)  # (F, p, inputs)
    return R @ np.swapaxes(R.conj(), 1, 2)


def _spread_truth(s, n, phi=math.radians(45.0), wm=0.72):
    """A short-crested sea of the report's model: n Gauss directions of the cos-2s spreading s."""
    return spread_model(_model, wm, phi, HS, spread_directions(s, n))


# --------------------------------------------------------------------------- the summed model
def test_directions_at_one_heading_are_the_long_crested_model():
    m = _model(0.72, math.radians(45))
    w = np.array([2 / 3, 1 / 6, 1 / 6])
    c = sum_directions([m, m, m], w)
    e = m.blocks["ship"].start
    assert c.n_states == m.n_states + 2 * e and c.G.shape[1] == 3
    assert c.blocks["direction.1"] == slice(e, 2 * e) and c.blocks["direction.2"] == slice(2 * e, 3 * e)
    assert len(set(c.state_names)) == c.n_states
    np.testing.assert_allclose(np.diag(c.W), np.diag(m.W)[0] * w, rtol=1e-15)
    omega = np.linspace(0.2, 2.0, 60)
    S1, S3 = _spectral_matrix(m, omega), _spectral_matrix(c, omega)
    np.testing.assert_allclose(S3, S1, rtol=1e-9, atol=1e-12 * np.abs(S1).max())


def test_distinct_directions_lower_the_coherence_of_the_motions():
    """One wave input makes every pair of motions fully coherent (|γ| = 1, the coherence matrix of rank one);
    independent directions do not (the matrix of rank above one, the yaw no longer one transfer-function
    ratio of the sway and roll)."""
    omega = np.array([0.6, 0.8, 1.0])
    for m, spread in ((_model(0.72, math.radians(45)), False), (_spread_truth(4.0, 3), True)):
        S = _spectral_matrix(m, omega)
        for j in range(omega.size):
            d = 1.0 / np.sqrt(np.real(np.diag(S[j])))
            Cj = S[j] * np.outer(d, d)
            lam = np.linalg.eigvalsh(Cj)
            if spread:
                assert lam[1] > 1e-2 and abs(Cj[0, 2]) < 0.98 and abs(Cj[1, 2]) < 0.99, (lam, Cj)
            else:
                assert lam[1] < 1e-12 and abs(Cj[0, 2]) == pytest.approx(1.0, abs=1e-12)


def test_sum_directions_rejects_mismatched_weights():
    m = _model(0.72, math.radians(45))
    with pytest.raises(EstimationError, match="one positive weight per model"):
        sum_directions([m, m], [1.0])
    with pytest.raises(EstimationError, match="one positive weight per model"):
        sum_directions([m, m], [1.0, 0.0])


# --------------------------------------------------------------------------- the estimator
@pytest.mark.slow
def test_spread_filter_is_consistent_on_a_short_crested_sea_the_long_crested_one_is_not():
    """Truth: 7 directions of cos-2s s = 4 (finer than the filter's 3), 30 min, scored after 10 min.  The
    band is the issue's (NEES within ±25 % of 3, error/σ in [0.85, 1.2]); the long-crested filter's NEES on
    the same record is 4.24 (bench: 4.24–4.26 over seeds 1–2), the spread filter's 3.44 (3.44–3.50)."""
    m = _spread_truth(4.0, 7)
    rec = simulate_sampled(m, dt=DT, n_steps=18000, rng=np.random.default_rng(2), measured=DOFS, V=report_noise(G))
    z, y = rec.z, rec.y[:, [m.output_index(d) for d in DOFS]]
    res = {}
    for name, params in (("long-crested", {}), ("spread", {"spreading_s": 4.0})):
        est = AdaptiveKF(**params)
        est.start(_ctx(), rng=np.random.default_rng(0))
        out = est.update_many(DT * np.arange(z.shape[0]), z, np.array([5.0]))
        e, cov = out.mean[6000:] - y[6000:], out.cov[6000:]
        nees = float(np.einsum("ni,ni->n", e, np.linalg.solve(cov, e[:, :, None])[:, :, 0]).mean())
        res[name] = (nees, np.sqrt(np.mean((e / out.sigma[6000:]) ** 2, axis=0)), est, out)
    nees, es, est, out = res["spread"]
    assert 0.75 * 3 <= nees <= 1.25 * 3, nees
    assert np.all((es >= 0.85) & (es <= 1.2)), es
    assert res["long-crested"][0] > 1.25 * 3, res["long-crested"][0]
    # the (ωm, |φ|) search is the long-crested lattice's either way: the same sea estimates
    np.testing.assert_array_equal(out.extras["sea.wm"], res["long-crested"][3].extras["sea.wm"])
    np.testing.assert_array_equal(out.extras["sea.heading"], res["long-crested"][3].extras["sea.heading"])
    # the design is the 3-direction model (16 + 2 × 12 states) plus the low-frequency states
    assert est.filter.design.model.n_states == 16 + 24 + len(est.sea_model.lf_dofs)
    assert est.filter.design.model.meta["direction_weights"] == pytest.approx(
        spreading_quadrature(3, 4.0, "gauss")[1][[1, 0, 2]].tolist())


@pytest.mark.parametrize("params, match", [
    ({"spreading_s": -1.0}, "spreading_s"),
    ({"spreading_s": 4.0, "spreading_directions": 0}, "spreading_directions"),
    ({"spreading_s": 4.0, "spreading_directions": 2.5}, "spreading_directions"),
    ({"spreading_s": 4.0, "second_system": True}, "cannot be combined"),
])
def test_bad_spreading_params_name_the_param(params, match):
    with pytest.raises(EstimatorError, match=match):
        AdaptiveKF(**params)
