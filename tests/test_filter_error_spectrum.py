"""bench/filter_error_spectrum.py, the diagnostic behind the tanker's beam-sea pitch σ (issue 22).

The identity that makes its breakdown by frequency trustworthy: the model-predicted error spectrum of the steady
filter, summed over all frequencies up to Nyquist, is the filter's own steady error variance c P_post cᵀ (the
Wiener-Khinchin theorem for the error process of an LTI filter on the model's own data).  And the limit it shows,
that the fix holds: the tanker's pitch in beam seas at Tp 10 s, whose filter σ was conservative (error/σ 0.73) while
a third of its predicted error lay below the sea's band, the heave fit's error leaking into pitch; with pitch's force
refitted by its motion (models/database/motion_fit.py) it is 0.97.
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
def tanker_beam_tp10(fes, tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:  # the bench points SHIPCAST_CACHE at its folder: undone after
        mp.setenv("SHIPCAST_CACHE", os.environ.get("SHIPCAST_CACHE", ""))
        model, db = fes.run_filter("tanker", "heave-pitch", tp=10.0, heading_deg=-90.0, hs=3.5,
                                   work=tmp_path_factory.mktemp("fes"))
        return fes.spectra(model, db, phi=-math.pi / 2, tp=10.0, hs=3.5, meas=("heave", "pitch"))


def test_the_predicted_error_spectrum_sums_to_the_filters_own_variance(fes, tanker_beam_tp10):
    w, out, post = tanker_beam_tp10
    for dof, s in out.items():
        total = fes.totals(w, s)["predicted"]
        # the spectrum is that of the continuous model sampled at 0.1 s (no aliasing term): a few % from the
        # discrete P_post, whose own noise Qd is the exact Van Loan integral
        assert total == pytest.approx(post[dof], rel=0.05), dof


def test_the_tankers_beam_sea_pitch_sigma_is_consistent_at_tp_10s(fes, tanker_beam_tp10):
    """The issue's band [0.8, 1.25] on the frequency-domain truth (no sampling error: the spectra are exact); the
    MuJoCo runs of docs/validation_vessel.md give 0.98 / 0.99."""
    w, out, _ = tanker_beam_tp10
    tot = fes.totals(w, out["pitch"])
    ratio = math.sqrt(tot["actual"] / tot["predicted"])
    assert 0.8 <= ratio <= 1.25
