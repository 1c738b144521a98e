"""adaptive-kf's optional second wave system (``second_system = true``, :mod:`shipcast.estimation.sea.likelihood.systems`).

References: the combined model's responses against the single models' (exact where the ship blocks are the
same); the threshold against the χ̄² tail it is defined by; the search's fast likelihood ratio against the
full Whittle likelihood; on records simulated from the model itself (no MuJoCo), the kept system's
(ωm₂, |φ₂|) against the truth's within a bound from the Cramér–Rao bound of the record's Whittle
likelihood (computed here, independently of the estimator, by finite differences of the models' spectra).
The full-size runs (6 seeds × 60 min, and the MuJoCo swell) are bench/bench_adaptive.py's ``two_systems`` and
``physics_seeds`` sections (notes/validation_adaptive.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from shipcast.estimation import report_noise, simulate_sampled
from shipcast.estimation.sea.estimator import AdaptiveKF
from shipcast.estimation.kalman import EstimationError
from shipcast.estimation.protocol import EstimatorError
from shipcast.estimation.sea.likelihood.whittle import (FrequencyBins, SeaLattice, periodogram, unit_response,
                                         whittle_loglik)
from shipcast.estimation.sea.likelihood.systems import (_dominant, _whitened_ratio, combine_systems, secondary_lr_threshold)
from shipcast.models import build_model

from estimation_helpers import sway_roll_yaw_context

DT = 0.1
U = 15.5 * 0.3048
G = "sway-roll-yaw"
DOFS = ("sway", "roll", "yaw")
WIND = (0.72, math.radians(45.0), 3.0)  # ωm rad/s, φ rad, Hs m
SWELL = (0.40, math.radians(110.0), 2.0)


def _model(wm, phi, hs=1.0):
    return build_model(G, speed=U, heading=phi, hs=hs, wm=wm)


def _ctx():
    return sway_roll_yaw_context(dt=DT, speed=U)


def _run(z, **params):
    est = AdaptiveKF(**params)
    est.start(_ctx(), rng=np.random.default_rng(0))
    out = est.update_many(DT * np.arange(z.shape[0]), z, np.array([5.0]))
    return est, out


def _scores(out, y, skip=6000):
    e = out.mean[skip:] - y[skip:]
    cov = out.cov[skip:]
    nees = float(np.einsum("ni,ni->n", e, np.linalg.solve(cov, e[:, :, None])[:, :, 0]).mean())
    return nees, np.sqrt(np.mean((e / out.sigma[skip:]) ** 2, axis=0))


def _two_system_record(minutes, seed):
    m = combine_systems(_model(WIND[0], WIND[1], WIND[2]), _model(SWELL[0], SWELL[1], SWELL[2]))
    rec = simulate_sampled(m, dt=DT, n_steps=int(minutes * 600), rng=np.random.default_rng(seed), measured=DOFS,
                           V=report_noise(G))
    return m, rec.z, rec.y[:, [m.output_index(d) for d in DOFS]]


# --------------------------------------------------------------------------- the combined model
def test_combined_model_responses_are_the_single_models():
    a, b = _model(0.72, math.radians(45)), _model(0.40, math.radians(80))
    c = combine_systems(a, b)
    assert c.n_states == a.n_states + b.blocks["ship"].start and c.G.shape[1] == 2
    assert c.blocks["swell"] == slice(a.blocks["ship"].start, a.blocks["ship"].start + b.blocks["ship"].start)
    w = np.linspace(0.2, 2.0, 50)
    rows = c.output_rows(DOFS)
    R = unit_response(c, rows, w)
    # the first input drives the primary's own excitation and ship block: its response is the primary's exactly
    np.testing.assert_allclose(R[:, :, 0], unit_response(a, a.output_rows(DOFS), w)[:, :, 0], rtol=1e-10, atol=1e-14)
    # at one design point the ship blocks are the same, so the second input's response is the second model's
    cc = combine_systems(a, _model(0.72, math.radians(45), 2.0))
    Rc = unit_response(cc, rows, w)
    np.testing.assert_allclose(Rc[:, :, 1], 2.0 * R[:, :, 0], rtol=1e-10, atol=1e-14)  # √W ∝ Hs = 2 m
    with pytest.raises(EstimationError, match="same outputs"):
        combine_systems(a, build_model("heave-pitch", speed=U, heading=0.0, hs=1.0, wm=0.72))


def test_secondary_threshold_is_the_bonferroni_chi_bar_tail():
    # ½ P(χ²₁ > 2c) = p / n: the boundary test's tail at each node, Bonferroni over the nodes
    for n, p in ((1, 2e-3), (805, 2e-3), (805, 1e-2)):
        c = secondary_lr_threshold(n, p_false=p)
        assert 0.5 * chi2.sf(2.0 * c, df=1) == pytest.approx(p / n, rel=1e-9)
    assert secondary_lr_threshold(805) == pytest.approx(10.42, abs=0.01)
    with pytest.raises(EstimationError, match="n_nodes >= 1"):
        secondary_lr_threshold(0)


def test_search_ratio_equals_the_whittle_likelihood_of_the_dominant_component():
    """The search's closed form (whitened by the base B = N + s₁M₁) against the full Whittle likelihood with
    M₂ = v vᴴ (the node's dominant component), and its s the maximiser."""
    _, z, _ = _two_system_record(10, seed=3)
    bins = FrequencyBins.make(n=6000, dt=DT, lo=0.2, hi=3.0)
    V = report_noise(G)
    Nd = np.array([V[c] / DT for c in DOFS]) * DT / (2 * math.pi)
    lat = SeaLattice(build=lambda w, f: _model(w, f), rows=lambda m: m.output_rows(DOFS), bins=bins, noise_density=Nd,
                     wm_nodes=0.3 * 1.05 ** np.arange(35), phi_nodes=np.radians(np.arange(7.5, 180, 7.5)))
    d = periodogram(z, bins)[0][None]
    M1, s1 = lat.spectrum(18, 5), 9.0  # (0.72 rad/s, 45°)
    B = np.diag(Nd)[None] + s1 * M1
    Li = np.linalg.inv(np.linalg.cholesky(B))
    s, lr = _whitened_ratio(lat, [(6, 14)], Li, Li @ np.transpose(d, (1, 2, 0)), 1.0)
    v = _dominant(lat, 6, 14)
    M2 = v[:, :, None] * v.conj()[:, None, :]

    def ll(s2):
        return whittle_loglik([M1, M2], [s1, s2], Nd, d, weight=1.0) - whittle_loglik([M1], [s1], Nd, d, weight=1.0)

    assert lr[0] == pytest.approx(ll(s[0]), rel=1e-9, abs=1e-9)
    assert ll(s[0]) >= max(ll(0.97 * s[0]), ll(1.03 * s[0]))
    # the dominant component is the smoothed spectrum's largest eigen-part: M₂ ≤ M (psd difference)
    assert np.linalg.eigvalsh(lat.spectrum(6, 14) - M2).min() > -1e-12 * np.abs(M2).max()


# --------------------------------------------------------------------------- the estimator
@pytest.mark.slow
def test_one_system_record_keeps_one_system_and_the_same_estimates():
    m = _model(WIND[0], WIND[1], WIND[2])
    rec = simulate_sampled(m, dt=DT, n_steps=12000, rng=np.random.default_rng(21), measured=DOFS, V=report_noise(G))
    est1, out1 = _run(rec.z)
    est2, out2 = _run(rec.z, second_system=True)
    sec = est2.sea_estimate()["second_system"]
    assert sec["kept"] is False and sec["threshold"] == pytest.approx(10.42, abs=0.01)
    assert np.all(np.isnan(out2.extras["sea2.wm"]))
    # never kept: the estimator is the one-system one (the same arithmetic)
    np.testing.assert_allclose(out2.mean, out1.mean, rtol=0, atol=0)
    np.testing.assert_allclose(out2.sigma, out1.sigma, rtol=0, atol=0)
    assert "sea2.wm" not in out1.extras and est1.sea_estimate()["second_system"] is None


def _crb_two_systems(T_s):
    """Cramér–Rao bounds of (ωm₁, φ₁, s₁, ωm₂, φ₂, s₂) for a T_s-long record of the two-system sea, from the
    Whittle information F_ab = (T/T_w) Σ_j tr(S⁻¹ ∂_aS S⁻¹ ∂_bS) over the bins of a T_w = 600 s window
    (the model spectra unsmoothed: a 600-s window's bins, independent over T/T_w windows), ∂S by central
    differences of the models' spectra (steps 0.5 % in ωm, 0.5° in φ)."""
    bins = FrequencyBins.make(n=6000, dt=DT, lo=0.2, hi=3.0)
    V = report_noise(G)
    Nd = np.array([V[c] / DT for c in DOFS]) * DT / (2 * math.pi)
    w = bins.omega

    def S(th):
        wm1, p1, s1, wm2, p2, s2 = th
        c = combine_systems(_model(wm1, p1), _model(wm2, p2))
        R = unit_response(c, c.output_rows(DOFS), w)
        return (np.diag(Nd)[None] + s1 * R[:, :, 0, None] * R[:, :, 0].conj()[:, None, :]
                + s2 * R[:, :, 1, None] * R[:, :, 1].conj()[:, None, :])

    th0 = np.array([WIND[0], WIND[1], WIND[2] ** 2, SWELL[0], SWELL[1], SWELL[2] ** 2])
    h = np.array([0.005 * WIND[0], math.radians(0.5), 0.01 * th0[2], 0.005 * SWELL[0], math.radians(0.5), 0.01 * th0[5]])
    dS = []
    for a in range(6):
        e = np.zeros(6)
        e[a] = h[a]
        dS.append((S(th0 + e) - S(th0 - e)) / (2 * h[a]))
    Si = np.linalg.inv(S(th0))
    X = [Si @ d for d in dS]
    F = np.array([[np.real(np.einsum("jpq,jqp->", X[a], X[b])) for b in range(6)] for a in range(6)]) * T_s / 600.0
    return np.sqrt(np.diag(np.linalg.inv(F)))


@pytest.mark.slow
def test_two_system_record_keeps_and_recovers_the_second_system():
    """30 min of a wind sea (0.72 rad/s, 45°, Hs 3 m) plus a swell (0.40 rad/s, 110°, Hs 2 m), simulated from
    the combined model: the second system is kept, both systems' (ωm, |φ|) are within 3 CRB of the truth's plus
    half a lattice step (the kept systems are lattice nodes: ωm ratio 1.05, φ 7.5°), and the filter is
    consistent where the one-system filter is not."""
    _, z, y = _two_system_record(30, seed=5)
    est1, out1 = _run(z)
    est2, out2 = _run(z, second_system=True)
    se = est2.sea_estimate()
    sec = se["second_system"]
    assert sec["kept"] is True and sec["loglik_ratio"] > sec["threshold"]
    crb = _crb_two_systems(1800.0)
    half_wm, half_phi = 0.5 * math.log(1.05), 0.5 * math.radians(7.5)
    assert abs(math.log(se["wm_rad_s"] / WIND[0])) <= 3 * crb[0] / WIND[0] + half_wm
    assert abs(se["heading_rad"] - WIND[1]) <= 3 * crb[1] + half_phi
    assert abs(math.log(sec["wm_rad_s"] / SWELL[0])) <= 3 * crb[3] / SWELL[0] + half_wm
    assert abs(sec["heading_rad"] - SWELL[1]) <= 3 * crb[4] + half_phi
    # NEES over the last 20 min (12 000 samples, correlation times of a few wave periods: ~200 independent
    # values, so its sampling SE is ~√(2·3/200) ≈ 0.17): the two-system filter within the issue's ±25 % of
    # dof 3, the one-system filter outside it (4.2–5.1 on such records over 6 seeds × 60 min, bench)
    n1, _ = _scores(out1, y)
    n2, es2 = _scores(out2, y)
    assert 2.25 <= n2 <= 3.75, n2
    assert n1 > 3.75, n1
    assert np.all((es2 > 0.85) & (es2 < 1.2)), es2


@pytest.mark.parametrize("params, match", [({"second_system_threshold": -1.0}, "second_system_threshold"),
                                           ({"second_every_s": 0.0}, "second_every_s"),
                                           ({"second_system": "yes"}, "second_system must be true or false, got 'yes'"),
                                           ({"second_system": 1}, "second_system must be true or false, got 1")])
def test_bad_second_system_params_name_the_param(params, match):
    with pytest.raises(EstimatorError, match=match):
        AdaptiveKF(**params)


def test_second_system_from_the_command_line_text():
    assert AdaptiveKF(second_system="true").config.second_system is True
    assert AdaptiveKF(second_system="False").config.second_system is False
