"""Sea spectra, encounter transform and the shaping filter (report chapter 2)."""

import math

import numpy as np
import pytest
from scipy import integrate

from shipcast.sea.encounter import encounter_frequency, encounter_spectrum, fold_frequency
from shipcast.sea.shaping import (DELTA, ZETA, effective_encounter_modal_frequency, peak_match_coefficients,
                                  shaping_filter, table_2_1)
from shipcast.sea.spectra import SpectrumError, bretschneider, jonswap, spectral_moment, two_peak
from shipcast.units import FT
from shipcast.models.dd963.tables import PRINTED_2_1

G = 32.2 * FT


@pytest.mark.parametrize("hs, wm", [(3.048, 0.72), (1.0, 0.4), (12.0, 1.2)])
def test_bretschneider_m0_is_hs2_over_16(hs, wm):
    m0 = spectral_moment(lambda w: bretschneider(w, hs=hs, wm=wm))
    assert m0 == pytest.approx(hs**2 / 16, rel=1e-8)  # analytic: eq (39)/(40)
    w = np.linspace(0.05, 3, 20001)
    assert w[np.argmax(bretschneider(w, hs=hs, wm=wm))] == pytest.approx(wm, abs=2e-4)


def test_jonswap_and_two_peak_variances():
    assert spectral_moment(lambda w: jonswap(w, hs=5.0, wp=0.56, gamma=3.3)) == pytest.approx(25 / 16, rel=1e-7)
    S = lambda w: two_peak(w, hs_wind=3.0, wm_wind=0.8, hs_swell=2.0, wm_swell=0.4)  # noqa: E731
    assert spectral_moment(S, points=[0.4, 0.8]) == pytest.approx((9 + 4) / 16, rel=1e-7)


@pytest.mark.parametrize("heading_deg, speed", [(0, 6.4), (45, 4.72), (90, 6.4), (135, 4.72), (180, 6.4), (180, 12.0)])
def test_encounter_spectrum_conserves_m0(heading_deg, speed):
    """Variance is the same in both domains, every following-sea branch included (< 0.5 %)."""
    hs, wm = 3.048, 0.72
    S = lambda w: bretschneider(w, hs=hs, wm=wm)  # noqa: E731
    h = math.radians(heading_deg)
    Se = lambda we: float(encounter_spectrum(np.array([we]), S, speed=speed, heading=h, g=G)[0])  # noqa: E731
    fold = fold_frequency(speed=speed, heading=h, g=G)
    edges = [0.0] + ([fold[1]] if fold else []) + [30.0, np.inf]
    m0e = sum(integrate.quad(Se, a, b, limit=500)[0] for a, b in zip(edges[:-1], edges[1:]))
    assert m0e == pytest.approx(hs**2 / 16, rel=5e-3)


def test_encounter_frequency_branches():
    we = encounter_frequency([0.5, 1.0], speed=10.0, heading=0.0, g=9.81)
    assert we == pytest.approx([0.5 + 0.25 * 10 / 9.81, 1 + 10 / 9.81])
    fold = fold_frequency(speed=10.0, heading=math.pi, g=9.81)
    assert fold == pytest.approx((9.81 / 20, 9.81 / 40))
    assert fold_frequency(speed=10.0, heading=0.3, g=9.81) is None


@pytest.mark.parametrize("alpha, gamma, beta", [r for r in PRINTED_2_1 if r[0] >= 0.2])
def test_table_2_1_rows_from_0_2(alpha, gamma, beta):
    _, g, b = peak_match_coefficients(alpha)
    assert g == pytest.approx(gamma, rel=1e-3)  # Table 2.1, printed to 4-5 digits
    assert b == pytest.approx(beta, rel=1e-3)


def test_table_2_1_rows_0_and_0_1_are_printing_errors():
    """At α = 0 the root of 5(1 − x⁴) = 0 is x* = 1, so γ = 1 and β = 6.744 e^-1.25; printed 0.9538 / 1.8861."""
    (a0, g0, b0), (a1, g1, b1) = table_2_1([0.0, 0.1])
    assert g0 == pytest.approx(1.0, abs=1e-12)
    assert b0 == pytest.approx(6.7442 * math.exp(-1.25), rel=1e-4)
    assert abs(g0 / 0.9538 - 1) > 0.04  # documented disagreement, not a tolerance
    assert b1 == pytest.approx(1.6110, rel=1e-3) and abs(g1 / 1.0982 - 1) > 0.005


def test_delta_is_peak_of_rational_shape():
    y = np.linspace(0.5, 1.2, 200001)
    H2 = y**4 / ((1 - y**2) ** 2 + 4 * ZETA**2 * y**2) ** 3
    assert y[np.argmax(H2)] == pytest.approx(DELTA, abs=1e-5)
    assert DELTA == pytest.approx(2**-0.25, rel=1e-4)


@pytest.mark.parametrize("variant", ["peak-match", "listing"])
def test_shaping_filter_variance_and_transfer(variant):
    f = shaping_filter(hs=3.048, wm=0.72, speed=4.7244, heading=math.pi / 4, g=G, variant=variant)
    assert f.variance() == pytest.approx(3.048**2 / 16, rel=1e-10)
    # eq (45) with the cube of eq (51): x1/w = (s/ω0)²/(1 + 2ζ s/ω0 + (s/ω0)²)³
    w = np.linspace(0.1, 3, 50)
    s = 1j * w
    direct = (s / f.omega0) ** 2 / (1 + 2 * ZETA * s / f.omega0 + (s / f.omega0) ** 2) ** 3
    numeric = np.array([np.linalg.solve(si * np.eye(6) - f.A, f.b)[0, 0] for si in s])
    np.testing.assert_allclose(numeric, direct, rtol=1e-9)
    # the one-sided model spectrum integrates to the variance
    assert integrate.quad(lambda x: float(f.spectrum(np.array([x]))[0]), 0, np.inf, limit=400)[0] == pytest.approx(
        f.variance(), rel=1e-6)


def test_listing_variant_reproduces_table_4_4_sea_pole():
    f = shaping_filter(hs=3.048, wm=0.72, speed=15.5 * FT, heading=math.pi / 4, g=G, variant="listing")
    assert f.omega0 * ZETA == pytest.approx(0.754, rel=2e-3)  # Table 4.4: −0.754 ± 0.754i


def test_peak_s0_scaling_follows_eq_46():
    f = shaping_filter(hs=3.048, wm=0.72, speed=0.0, heading=math.pi / 2, g=G, scaling="peak-S0")
    _, _, beta = peak_match_coefficients(0.0)
    assert f.intensity == pytest.approx(math.pi * 1.25 / (4 * 0.72) * 3.048**2 * beta, rel=1e-12)
    with pytest.raises(ValueError, match="peak-S0"):
        shaping_filter(hs=3.048, wm=0.72, speed=5.0, heading=math.pi, g=G, scaling="peak-S0")


def test_following_seas_use_folded_mean_frequency_and_are_continuous_at_beam():
    wm = 0.72
    beam = effective_encounter_modal_frequency(speed=6.0, heading=math.pi / 2 + 1e-9, wm=wm, g=G)
    assert beam == pytest.approx(wm, rel=1e-4)  # continuous with ωm(1 + α) at α = 0 (quadrature error ~2e-5)
    speeds = [0.5, 1.0, 2.0, 4.0, 6.0]
    vals = [effective_encounter_modal_frequency(speed=u, heading=math.pi, wm=wm, g=G) for u in speeds]
    assert all(a > b for a, b in zip([wm] + vals[:-1], vals))  # the faster the ship, the lower the encounter
    assert all(v > 0.3 * wm for v in vals)
    f = shaping_filter(hs=3.048, wm=wm, speed=6.0, heading=math.pi, g=G)
    assert f.alpha < 0 and f.variance() == pytest.approx(3.048**2 / 16, rel=1e-10)


@pytest.mark.parametrize("kw, msg", [
    (dict(hs=0.0, wm=0.7), "hs must be > 0"), (dict(hs=1.0, wm=-1.0), "wm must be > 0"),
    (dict(hs=float("nan"), wm=0.7), "hs must be finite"),
])
def test_bad_sea_parameters(kw, msg):
    with pytest.raises(SpectrumError, match=msg):
        bretschneider([0.5], **kw)


@pytest.mark.parametrize("speed, heading_deg", [(4.72, 135.0), (6.4, 180.0), (2.0, 100.0), (10.0, 170.0)])
def test_folded_mean_frequency_equals_encounter_domain_integral(speed, heading_deg):
    """The wave-domain moments of effective_encounter_modal_frequency equal ∫ωe^k S_e(ωe) dωe over the
    folded encounter spectrum (eq 41, every branch), integrated in the encounter domain."""
    wm, h = 0.72, math.radians(heading_deg)
    S = lambda w: bretschneider(w, hs=4.0, wm=wm)  # noqa: E731
    Se = lambda we: float(encounter_spectrum(np.array([we]), S, speed=speed, heading=h, g=G)[0])  # noqa: E731
    fold = fold_frequency(speed=speed, heading=h, g=G)
    edges = sorted({0.0, 40.0 * wm, *([fold[1]] if fold else [])}) + [np.inf]
    m0 = sum(integrate.quad(Se, a, b, limit=400)[0] for a, b in zip(edges[:-1], edges[1:]))
    m1 = sum(integrate.quad(lambda x: x * Se(x), a, b, limit=400)[0] for a, b in zip(edges[:-1], edges[1:]))
    m0w = integrate.quad(lambda w: float(S(np.array([w]))[0]), 0, np.inf, limit=200)[0]
    m1w = integrate.quad(lambda w: w * float(S(np.array([w]))[0]), 0, np.inf, limit=200)[0]
    ref = wm * (m1 / m0) / (m1w / m0w)
    assert effective_encounter_modal_frequency(speed=speed, heading=h, wm=wm, g=G) == pytest.approx(ref, rel=2e-6)


def test_component_series_accepts_late_evenly_spaced_times():
    """t = k·dt late in a 24-h record is evenly spaced to the round-off of |t| (an ulp of 6e4 s is 7e-12 s):
    the series must not call it uneven (a 24-h run stopped at 70 % on this), and must equal its definition."""
    from shipcast.sea.realisation import component_series

    t = 6.048e4 + np.arange(4000) * 0.01
    c = np.array([0.3 + 0.1j, -0.2j])
    w = np.array([0.5, 1.1])
    out = component_series(t, omega_e=w, coefficients=c)
    ref = np.real(np.exp(1j * np.outer(t, w)) @ c)
    np.testing.assert_allclose(out[:, 0], ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("speed, heading_deg", [(4.72, 135.0), (6.4, 180.0), (2.0, 100.0), (10.0, 170.0)])
def test_folded_mean_frequency_closed_form_equals_wave_domain_quadrature(speed, heading_deg):
    """The closed-form (incomplete-gamma) moments equal adaptive quadrature of the wave-domain moments
    m1_e = ∫|ω + aω²| S dω, m0 = ∫S dω, split at the ride frequency and at 40 ωm (quad's error ~1e-10)."""
    wm, h = 0.72, math.radians(heading_deg)
    S = lambda w: float(bretschneider(np.array([w]), hs=4.0, wm=wm)[0])  # noqa: E731
    a = speed * math.cos(h) / G
    edges = sorted({0.0, 40.0 * wm, -1.0 / a}) + [np.inf]
    m1e = sum(integrate.quad(lambda w: abs(w + a * w * w) * S(w), lo, hi, limit=400)[0]
              for lo, hi in zip(edges[:-1], edges[1:]))
    m0 = sum(integrate.quad(S, lo, hi, limit=400)[0] for lo, hi in zip(edges[:-1], edges[1:]))
    m1 = integrate.quad(lambda w: w * S(w), 0, np.inf, limit=200)[0]
    ref = wm * (m1e / m0) / (m1 / m0)
    assert effective_encounter_modal_frequency(speed=speed, heading=h, wm=wm, g=G) == pytest.approx(ref, rel=1e-8)
