"""bench/filter_error_spectrum.py, the diagnostic behind the tanker's beam-sea pitch σ (issue 22).

The identity that makes its breakdown by frequency trustworthy: the model-predicted error spectrum of the steady
filter, summed over all frequencies up to Nyquist, is the filter's own steady error variance c P_post cᵀ (the
Wiener-Khinchin theorem for the error process of an LTI filter on the model's own data).  And the figure it was
written for: the tanker's pitch in beam seas at Tp 8 and 10 s, whose filter σ was conservative (error/σ 0.75 and
0.73) while the model's own sea was the report's filter, far broader than the JONSWAP sea it stood for, with a
third of the predicted error below the sea's band.  With the sea filter fitted to the design sea (the default
``sea_model``) it is consistent; the issue's band is [0.8, 1.25].
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def fes():
    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location("filter_error_spectrum", BENCH / "filter_error_spectrum.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.path.remove(str(BENCH))


@pytest.fixture(scope="module")
def tanker_beam_tp8(fes, tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:  # the bench points SHIPCAST_CACHE at its folder: undone after
        mp.setenv("SHIPCAST_CACHE", os.environ.get("SHIPCAST_CACHE", ""))
        model, db = fes.run_filter("tanker", "heave-pitch", tp=8.0, heading_deg=-90.0, hs=3.5,
                                   work=tmp_path_factory.mktemp("fes"))
        return fes.spectra(model, db, phi=-math.pi / 2, tp=8.0, hs=3.5, meas=("heave", "pitch"))


def test_the_predicted_error_spectrum_sums_to_the_filters_own_variance(fes, tanker_beam_tp8):
    w, out, post = tanker_beam_tp8
    for dof, s in out.items():
        total = fes.totals(w, s)["predicted"]
        # the spectrum is that of the continuous model sampled at 0.1 s (no aliasing term): a few % from the
        # discrete P_post, whose own noise Qd is the exact Van Loan integral
        assert total == pytest.approx(post[dof], rel=0.05), dof


def test_the_tankers_beam_sea_pitch_sigma_is_consistent_at_tp_8s(fes, tanker_beam_tp8):
    """Measured 0.871 (heave 0.960); with the report's sea as the model's (``--sea-model report``) 0.753."""
    w, out, _ = tanker_beam_tp8
    for dof in ("heave", "pitch"):
        tot = fes.totals(w, out[dof])
        assert 0.8 <= math.sqrt(tot["actual"] / tot["predicted"]) <= 1.25, dof


def test_the_tankers_beam_sea_pitch_sigma_is_consistent_at_tp_10s(fes, tmp_path_factory):
    """Measured 0.890 (heave 0.970); with the report's sea 0.732."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SHIPCAST_CACHE", os.environ.get("SHIPCAST_CACHE", ""))
        model, db = fes.run_filter("tanker", "heave-pitch", tp=10.0, heading_deg=-90.0, hs=3.5,
                                   work=tmp_path_factory.mktemp("fes_tp10"))
        w, out, _ = fes.spectra(model, db, phi=-math.pi / 2, tp=10.0, hs=3.5, meas=("heave", "pitch"))
    for dof in ("heave", "pitch"):
        tot = fes.totals(w, out[dof])
        assert 0.8 <= math.sqrt(tot["actual"] / tot["predicted"]) <= 1.25, dof
