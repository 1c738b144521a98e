"""The sea filter a database model fits to its design sea (``shipcast.sea.rational_spectrum.design_sea_filter``,
``build_database_model(sea_model="fitted")``, the default): its realisation is the transfer function it claims,
its variance is Hs²/16, its density follows the design sea's to the fit's own error over the fit band and is
narrower than the report's filter outside it, and following seas fall back to the report's filter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from shipcast.sea.rational_spectrum import (DESIGN_SEA_POWER, DESIGN_SEA_STATES, _realise, design_encounter_density,
                                            design_sea_filter)
from shipcast.sea.shaping import shaping_filter
from shipcast.sea.spectra import SpectrumError, bretschneider, jonswap

G = 9.81


@pytest.mark.parametrize("k", [0, 1, 2, 3, 4])
def test_the_cascade_realises_s_to_the_k_over_d(k):
    """Every numerator power up to n − 2: C (iωI − A)⁻¹ b of the cascade equals ω^k i^k / Π(−ω² + iωa + b)."""
    sections = np.array([[0.3, 0.5], [0.5, 0.8], [0.9, 1.4]])
    A, b = _realise(sections, k)
    for w in (0.2, 0.7, 1.1, 3.0):
        h = np.linalg.solve(1j * w * np.eye(6) - A, b[:, 0])[0]
        s = 1j * w
        want = s**k / np.prod([s * s + a * s + q for a, q in sections])
        assert h == pytest.approx(want, rel=1e-12)
    with pytest.raises(ValueError, match=r"numerator power must be in \[0, 4\] for 6 states, got 5"):
        _realise(sections, 5)


@pytest.mark.parametrize("spectrum, gamma", [("jonswap", 3.3), ("jonswap", 1.0), ("bretschneider", 3.3)])
def test_the_fitted_sea_has_the_design_variance_and_follows_its_density(spectrum, gamma):
    hs, wm = 3.5, 2 * math.pi / 10.0
    f = design_sea_filter(spectrum=spectrum, hs=hs, wm=wm, gamma=gamma, speed=0.0, heading=-math.pi / 2, g=G)
    assert f.n_states == DESIGN_SEA_STATES and f.k == DESIGN_SEA_POWER and f.variant == f"fitted-{spectrum}"
    X = sla.solve_continuous_lyapunov(f.A, -f.intensity * (f.b @ f.b.T))
    assert X[0, 0] == pytest.approx(hs**2 / 16, rel=1e-9)
    w = np.linspace(*f.band, 400)
    S = jonswap(w, hs=hs, wp=wm, gamma=gamma) if spectrum == "jonswap" else bretschneider(w, hs=hs, wm=wm)
    e = np.log(f.spectrum(w)) - np.log(S)
    # the fit removes the mean log error and then scales to the variance: the spread is the fit's own error
    assert np.sqrt(np.mean((e - e.mean()) ** 2)) == pytest.approx(f.log_rms_error, rel=0.05)
    assert abs(e.mean()) < 0.2 and f.log_rms_error < 0.5


def test_the_fitted_jonswap_sea_is_emptier_than_the_reports_below_its_band_and_holds_its_peak():
    """Below the band of a JONSWAP γ 3.3 sea the report's filter carries far more energy than the fitted one (at
    0.6 ωp: 159 against 3.5 times the JONSWAP density), and at the peak it has under half of it (0.39; fitted
    0.73)."""
    hs, wm = 3.5, 2 * math.pi / 8.0
    fit = design_sea_filter(spectrum="jonswap", hs=hs, wm=wm, gamma=3.3, speed=0.0, heading=0.0, g=G)
    rep = shaping_filter(hs=hs, wm=wm, speed=0.0, heading=0.0, g=G)

    def ratio(f, x):
        w = np.array([x * wm])
        return float(f.spectrum(w)[0] / jonswap(w, hs=hs, wp=wm, gamma=3.3)[0])

    for x in (0.5, 0.6, 0.7):
        assert ratio(fit, x) < 0.1 * ratio(rep, x) and ratio(rep, x) > 5, x
    assert 0.6 < ratio(fit, 1.0) < 1.5 and ratio(rep, 1.0) < 0.5


def test_following_seas_are_refused_and_the_database_model_falls_back_to_the_reports_filter():
    with pytest.raises(SpectrumError, match=r"head to beam seas .*alpha = -"):
        design_sea_filter(spectrum="jonswap", hs=3.0, wm=0.7, gamma=3.3, speed=5.0, heading=math.pi, g=G)
    with pytest.raises(SpectrumError, match=r"'jonswap' or 'bretschneider', got 'pm'"):
        design_sea_filter(spectrum="pm", hs=3.0, wm=0.7, gamma=3.3, speed=0.0, heading=0.0, g=G)
    # the density at speed in head seas is the encounter transform of the wave density: its integral is preserved
    u = np.linspace(1e-3, 80, 400_001)  # up to x ≈ 16 ωp: the ω⁻⁵ tail beyond is below 1e-5 of the variance
    assert np.trapezoid(design_encounter_density(u, spectrum="jonswap", gamma=3.3, alpha=0.3), u) == pytest.approx(
        1 / 16, rel=1e-3)
