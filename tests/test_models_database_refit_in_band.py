"""The wide-band refit with its poles inside its band (``database_model._fit_dof_refit_in_band``), the force fit's
last resort, and where the database model reaches it.

The case is the MSS FPSO (``tests/data/wamit/fpso/fpso.toml``) in beam seas (φ −90 deg, database β 270 deg),
JONSWAP Hs 3.5 m, Tp 11 s: its roll moment changes sign at 0.78 rad/s, just above the sea's peak, and stays large
(4e7 N·m/m) to 1.6 rad/s, where the model's own (rational) sea still has energy.  The band fit, the refit (poles up
to 2× its band's top) and the force-spectrum fit fail at every order, and the model could not be built.  The
independent reference for the model's force variance is a quadrature of S_r(ω) |H(iω)|² on a wide geometric grid,
not the library's Lyapunov solve; the database's is the quadrature of S_r |F|² over its frequencies.  The limits
are the library's ``REFIT_RATIO`` and ``FIRST_FIT_ERROR`` (20 %), not loosened here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.hydro import load_database
from shipcast.models.database import database_model as dm
from shipcast.models.database import force_fit as ff
from shipcast.models.fit.fit_report import FitError
from shipcast.models.fit.rational_fit import fit_force_rao
from shipcast.sea.shaping import shaping_filter

FPSO = Path(__file__).parent / "data" / "wamit" / "fpso" / "fpso.toml"
HS, TP = 3.5, 11.0
WM = 2 * math.pi / TP
PHI = -math.pi / 2  # beam seas
BETA = 3 * math.pi / 2  # the database's β = π − φ
ROLL = 3  # database DOF index
#: the quadrature grid of the model's force variance: the sea filter's and the fits' poles lie in 0.02-12 rad/s
W_QUAD = np.geomspace(1e-4, 1e3, 200_001)


@pytest.fixture(scope="module")
def fpso():
    return load_database(FPSO)


@pytest.fixture(scope="module")
def roll_case(fpso):
    """What build_database_model hands the roll fit at Tp 11 s beam seas (zero speed): the keywords of
    ``_fit_dof_refit_in_band`` but the order, and the model's own sea."""
    S = dm.sea_spectrum("jonswap", hs=HS, wm=WM)
    filt = shaping_filter(hs=HS, wm=WM, speed=0.0, heading=PHI, g=fpso.g)
    w_fit = dm._band(S, fpso, 0.01, 300)
    d_up = dm.upwave_offset(fpso, BETA)
    sign = float(dm.REPORT_SIGN[ROLL])
    F = sign * fpso.rao("force", omega=w_fit, heading=BETA, speed=0.0)[:, ROLL] * np.exp(-1j * w_fit**2 / fpso.g * d_up)
    wg = np.linspace(fpso.freqs[0], fpso.freqs[-1], 20001)
    kw = dict(k=ROLL, dof="roll", sign=sign, integ=False, we_fit=w_fit, F=F, Sfit=S(w_fit), S=S,
              Smax=float(S(wg).max()), Srmax=float(filt.spectrum(wg).max()), filt=filt, beta=BETA, phi=PHI,
              speed=0.0, d_up=d_up, band=(float(w_fit[0]), float(w_fit[-1])), band_level=0.01, n_fit=300,
              w_scale=WM, max_fit_error=0.20, where_dir="")
    return kw


def _quadrature_ratio(fit, db, filt, d_up) -> float:
    """∫ S_r |H|² dω / ∫ S_r |F_db|² dω by the trapezoid rule (|F| is the same at any η point)."""
    w_db = np.linspace(db.freqs[0], db.freqs[-1], 20_001)
    F = db.rao("force", omega=w_db, heading=BETA, speed=0.0)[:, ROLL]
    return float(np.trapezoid(filt.spectrum(W_QUAD) * np.abs(fit(W_QUAD)) ** 2, W_QUAD)
                 / np.trapezoid(filt.spectrum(w_db) * np.abs(F) ** 2, w_db))


def _wide(db, c):
    """The refit's band (wave = encounter frequency at zero speed), force and weights, as ``_fit_dof`` makes them."""
    S, filt = c["S"], c["filt"]
    wide = dm._band(lambda w: S(w) / c["Smax"] + filt.spectrum(w) / c["Srmax"], db, 0.01, 300)
    Fw = c["sign"] * db.rao("force", omega=wide, heading=BETA, speed=0.0)[:, ROLL] * np.exp(
        -1j * wide**2 / db.g * c["d_up"])
    return wide, Fw, S(wide) / c["Smax"] + filt.spectrum(wide) / c["Srmax"]


def test_the_refit_of_the_fpso_roll_parks_its_spare_poles_above_its_band_and_overshoots(fpso, roll_case):
    """Why the last resort exists: the order-8 refit with poles allowed to 2× its band's top puts a lightly damped
    pair at that bound, where its weights have no points, and gives the model's sea far more than the database's
    roll-moment variance (quadrature)."""
    c = roll_case
    wide, Fw, Sw = _wide(fpso, c)
    f = fit_force_rao(wide, Fw, Sw, order=8, omega_scale=WM, dof="roll", min_pole=0.5 * wide[0],
                      max_pole=2.0 * wide[-1])
    assert _quadrature_ratio(f, fpso, c["filt"], c["d_up"]) > 10 * dm.REFIT_RATIO
    assert np.abs(f.poles).max() > 1.5 * wide[-1]


def test_the_fpso_roll_refit_with_its_poles_inside_its_band_keeps_the_variance_within_the_limit(fpso, roll_case):
    c = roll_case
    f, ratio, status, refit = dm._fit_dof_refit_in_band(fpso, order=6, **c)
    assert status == "refit-in-band" and refit is None
    wide, _, _ = _wide(fpso, c)
    cpx = f.poles[np.abs(f.poles.imag) > 1e-9]
    assert np.all(np.abs(cpx) <= wide[-1] * (1 + 1e-9))  # every section's natural frequency inside the band
    q = _quadrature_ratio(f, fpso, c["filt"], c["d_up"])
    assert 1 / dm.REFIT_RATIO <= q <= dm.REFIT_RATIO
    assert ratio == pytest.approx(q, rel=0.02)  # the Lyapunov ratio is the quadrature's (the grids differ)
    e = math.sqrt(np.sum(c["Sfit"] * np.abs(f(c["we_fit"]) - c["F"]) ** 2) / np.sum(c["Sfit"] * np.abs(c["F"]) ** 2))
    assert e <= 0.20 and f.weighted_error <= 0.20
    # at order 8 the in-band poles still leave too much gain outside the band: refused, with the figures
    with pytest.raises(FitError, match=r"order-8 wide-band refit with its poles inside its band gives a sea-variance"):
        dm._fit_dof_refit_in_band(fpso, order=8, **c)


def test_choose_order_reaches_the_last_resort_only_when_the_fallback_makes_no_order(monkeypatch):
    calls = []

    def fails(order):
        raise FitError(f"x: the roll force, order {order} fails", dof="roll", heading_rad=0.0, band=(0.1, 1.0))

    def ok(order):
        calls.append(order)
        return (order, 1.0, "refit-in-band", None)

    monkeypatch.setattr(ff, "band_error", lambda fit, *a: {6: 0.13, 8: 0.1}.get(fit, 0.5))
    # a fallback that can be made: the last resort is never called
    order, res, why = dm._choose_order(fails, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                                       fit_target=0.03, fallback=lambda order: (order, 1.0, "force-spectrum", None),
                                       last_resort=ok)
    assert calls == [] and res[2] == "force-spectrum"
    # neither band fit nor fallback: the last resort's orders, chosen by the same rule
    order, res, why = dm._choose_order(fails, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                                       fit_target=0.03, fallback=fails, last_resort=ok)
    assert calls == [6, 8, 10, 12] and order == 8 and "poles inside" in why and "order 6 fails" in why
    with pytest.raises(FitError, match=r"nor on the force spectra: .*; nor refitted with its poles inside its band"):
        dm._choose_order(fails, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                         fit_target=0.03, fallback=fails, last_resort=fails)


@pytest.mark.slow
def test_the_fpso_sway_roll_yaw_model_in_beam_seas_at_tp_11_builds_with_its_roll_variance_within_the_limit(fpso):
    """The case that raised: built now, the roll refitted with its poles inside its band, its variance ratio (by
    quadrature) within the limit and its in-band error carried as model uncertainty."""
    # the case raised with the report's sea as the model's (sea_model "report"); the fallback is tested there
    model, rep = dm.build_database_model(fpso, group="sway-roll-yaw", heading=PHI, hs=HS, wm=WM,
                                         spectrum="jonswap", hydro="constant", sea_model="report")
    roll = next(f for f in rep.forces if f.dof == "roll")
    assert roll.status == "refit-in-band"
    fit = next(f for f in dm.force_fits(model) if f.dof == "roll")
    filt = shaping_filter(hs=HS, wm=WM, speed=0.0, heading=PHI, g=fpso.g)
    q = _quadrature_ratio(fit, fpso, filt, dm.upwave_offset(fpso, BETA))
    assert 1 / dm.REFIT_RATIO <= q <= dm.REFIT_RATIO
    assert roll.sea_variance_ratio == pytest.approx(q, rel=0.02)
    assert model.meta["fit_error_q"]["roll"] > 0
    assert all(f.status in ("fitted", "refit") for f in rep.forces if f.dof != "roll")
    # every fit met FIRST_FIT_ERROR, so the default limit (MAX_FIT_ERROR) did not take part: the model built with
    # the limit at 20 % is the same bits.  (Held to 25 % or 30 % from the start, the force-spectrum fit, in-band
    # 16.5 %, would displace this one, 13.4 %: the limit takes part in the choice among fits.)
    assert dm.FIRST_FIT_ERROR < dm.MAX_FIT_ERROR
    same, _ = dm.build_database_model(fpso, group="sway-roll-yaw", heading=PHI, hs=HS, wm=WM, spectrum="jonswap",
                                      hydro="constant", max_fit_error=dm.FIRST_FIT_ERROR, sea_model="report")
    for k in "AGWC":
        assert np.array_equal(getattr(same, k), getattr(model, k)), k
