"""bench/filter_error_spectrum.py, the diagnostic behind the tanker's beam-sea pitch σ (issue 22).

The identity that makes its breakdown by frequency trustworthy: the model-predicted error spectrum of the steady
filter, summed over all frequencies up to Nyquist, is the filter's own steady error variance c P_post cᵀ (the
Wiener-Khinchin theorem for the error process of an LTI filter on the model's own data).  And the limit it shows,
pinned as a strict xfail so that a fix is noticed: the tanker's pitch in beam seas at Tp 8 s, whose filter σ is
conservative because a third of its predicted error lies below the sea's band.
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


@pytest.mark.xfail(strict=True, reason="issue 22, blocked: the tanker's heave force fit (force-spectrum, the "
                   "fallback at Tp 8-10 s) has 1.4-8.7x the database's gain below the band, where the model's "
                   "own sea has energy; it gives the model a pitch there that the filter cannot resolve, 35 % of "
                   "its predicted pitch error (notes/third_wave.md); pitch_refit takes the leak out but leaves "
                   "0.80 here, the filter's pitch-from-heave gain on the model's own long-wave heave")
def test_the_tankers_beam_sea_pitch_sigma_is_consistent_at_tp_8s(fes, tanker_beam_tp8):
    w, out, _ = tanker_beam_tp8
    tot = fes.totals(w, out["pitch"])
    ratio = math.sqrt(tot["actual"] / tot["predicted"])
    assert 0.8 <= ratio <= 1.25


def test_pitch_refitted_by_its_motion_makes_the_tp_10s_beam_sea_pitch_sigma_consistent(fes, tmp_path_factory):
    """``pitch_refit`` (models/database/motion_fit.py, off by default): at Tp 10 s the tanker's beam-sea pitch
    error/σ goes from 0.73 to 0.97 on the frequency-domain truth (MuJoCo runs 0.98 / 0.99, notes/third_wave.md),
    the share of the predicted pitch error below the sea's band from 36 % to 20 %.  The issue's band [0.8, 1.25]."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SHIPCAST_CACHE", os.environ.get("SHIPCAST_CACHE", ""))
        model, db = fes.run_filter("tanker", "heave-pitch", tp=10.0, heading_deg=-90.0, hs=3.5,
                                   work=tmp_path_factory.mktemp("fes_refit"), pitch_refit=True)
        w, out, _ = fes.spectra(model, db, phi=-math.pi / 2, tp=10.0, hs=3.5, meas=("heave", "pitch"))
    tot = fes.totals(w, out["pitch"])
    assert 0.8 <= math.sqrt(tot["actual"] / tot["predicted"]) <= 1.25
