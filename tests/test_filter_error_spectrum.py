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
import sys
from pathlib import Path

import numpy as np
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
    import os

    from shipcast.vessel.registry import vessel_from_file

    work = tmp_path_factory.mktemp("fes")
    old = os.environ.get("SHIPCAST_CACHE")
    os.environ["SHIPCAST_CACHE"] = str(work / "models")
    try:
        v = vessel_from_file(fes.vessel_file("tanker", work))
        phi, tp = -math.pi / 2, 8.0
        model = v.filter_model("heave-pitch", speed_m_s=0.0, heading_rad=phi, hs_m=3.5, wm_rad_s=2 * math.pi / tp)
        db = v._held_database(None)
        w, out, post = fes.spectra(model, db, phi=phi, tp=tp, hs=3.5, meas=("heave", "pitch"))
    finally:
        if old is None:
            os.environ.pop("SHIPCAST_CACHE", None)
        else:
            os.environ["SHIPCAST_CACHE"] = old
    return w, out, post, tp


def test_the_predicted_error_spectrum_sums_to_the_filters_own_variance(tanker_beam_tp8):
    w, out, post, _ = tanker_beam_tp8
    for dof, s in out.items():
        total = float(np.trapezoid(s["predicted"], w)) + s["tail"]
        # the spectrum is that of the continuous model sampled at 0.1 s (no aliasing term): a few % from the
        # discrete P_post, whose own noise Qd is the exact Van Loan integral
        assert total == pytest.approx(post[dof], rel=0.05), dof


@pytest.mark.xfail(strict=True, reason="issue 22, blocked: the tanker's heave force fit (force-spectrum, the "
                   "fallback at Tp 8-10 s) has 1.4-8.7x the database's gain below the band, where the model's "
                   "own sea has energy; it gives the model a pitch there that the filter cannot resolve, 35 % of "
                   "its predicted pitch error (notes/third_wave.md)")
def test_the_tankers_beam_sea_pitch_sigma_is_consistent_at_tp_8s(fes, tanker_beam_tp8):
    w, out, _, tp = tanker_beam_tp8
    s = out["pitch"]
    ratio = math.sqrt((np.trapezoid(s["actual"], w) + s["tail"]) / (np.trapezoid(s["predicted"], w) + s["tail"]))
    assert 0.8 <= ratio <= 1.25
