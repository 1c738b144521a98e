"""The last-resort force fit on the force spectra (``shipcast.models.database.force_spectrum_fit``) and where the
database model reaches it.

The case is the MSS FPSO (``tests/data/wamit/fpso/fpso.toml``) in head seas, JONSWAP Hs 3.5 m, Tp 11 s: its heave
force per unit wave cancels near λ ≈ L, at the sea's peak, and is ~20x larger (ρ g A_wp) at low frequency, so
the band fit and its wide-band refit give the model's own sea several times the database's force variance at
every order and the model could not be built.  The independent reference for that variance is a quadrature of
S_r(ω) |H(iω)|² on a wide geometric grid, not the Lyapunov solve the library uses; the database's is the
quadrature of S_r |F|² over its frequencies (the definition of the ratio).  The limit is the library's
``REFIT_RATIO``, not loosened here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.hydro import load_database
from shipcast.models.database import database_model as dm
from shipcast.models.database import force_fit as ff
from shipcast.models.database.force_spectrum_fit import LAMBDAS, force_spectrum_fit
from shipcast.models.fit.fit_report import FitError
from shipcast.models.fit.rational_fit import fit_force_rao
from shipcast.sea.shaping import shaping_filter

FPSO = Path(__file__).parent / "data" / "wamit" / "fpso" / "fpso.toml"
HS, TP = 3.5, 11.0
WM = 2 * math.pi / TP
BETA = math.pi  # φ 0, head seas
HEAVE = 2  # database DOF index
#: the quadrature grid of the model's force variance: the sea filter's and the fits' poles lie in 0.02-12 rad/s
W_QUAD = np.geomspace(1e-4, 1e3, 200_001)


@pytest.fixture(scope="module")
def fpso():
    return load_database(FPSO)


def _quadrature_ratio(fit, db, filt, d_up) -> float:
    """∫ S_r |H|² dω / ∫ S_r |F_db|² dω by the trapezoid rule (F per unit η at the up-wave point, like H)."""
    w_db = np.linspace(db.freqs[0], db.freqs[-1], 20_001)
    F = db.rao("force", omega=w_db, heading=BETA, speed=0.0)[:, HEAVE]
    return float(np.trapezoid(filt.spectrum(W_QUAD) * np.abs(fit(W_QUAD)) ** 2, W_QUAD)
                 / np.trapezoid(filt.spectrum(w_db) * np.abs(F) ** 2, w_db))


@pytest.fixture(scope="module")
def heave_case(fpso):
    """What build_database_model hands the heave fit at Tp 11 s head seas: band grid, sea, filter, force."""
    S = dm.sea_spectrum("jonswap", hs=HS, wm=WM)
    filt = shaping_filter(hs=HS, wm=WM, speed=0.0, heading=0.0, g=fpso.g)
    w_fit = dm._band(S, fpso, 0.01, 300)
    d_up = dm.upwave_offset(fpso, BETA)
    sign = float(dm.REPORT_SIGN[HEAVE])
    F = (sign * fpso.rao("force", omega=w_fit, heading=BETA, speed=0.0)[:, HEAVE]
         * np.exp(-1j * w_fit**2 / fpso.g * d_up))
    return dict(S=S, filt=filt, w_fit=w_fit, F=F, Sfit=S(w_fit), d_up=d_up, sign=sign)


def test_the_band_fit_of_the_fpso_heave_in_head_seas_overshoots_the_model_sea_variance(fpso, heave_case):
    """Why the last resort exists: fitted on its band alone, the order-12 heave fit's gain outside the band gives
    the model's own sea far more than the database's force variance (quadrature, not the library's Lyapunov)."""
    c = heave_case
    f = fit_force_rao(c["w_fit"], c["F"], c["Sfit"], order=12, omega_scale=WM, dof="heave")
    assert _quadrature_ratio(f, fpso, c["filt"], c["d_up"]) > dm.REFIT_RATIO


def test_the_force_spectrum_fit_of_the_fpso_heave_keeps_the_variance_within_the_limit(fpso, heave_case):
    c = heave_case
    lyap = lambda fit: dm._sea_variance_ratio(fit, fpso, beta=BETA, speed=0.0, k=HEAVE, filt=c["filt"])  # noqa: E731
    in_band = lambda fit: dm.band_error(fit, c["w_fit"], c["F"], c["Sfit"])  # noqa: E731
    f, ratio, err, lam, scan = force_spectrum_fit(
        fpso, k=HEAVE, sign=c["sign"], order=12, integ=False, S=c["S"], filt=c["filt"], beta=BETA, speed=0.0,
        d_up=c["d_up"], w_scale=WM, n_grid=1200, ratio_of=lyap, in_band_error=in_band, ratio_limit=dm.REFIT_RATIO,
        slow_pole=dm.SLOW_POLE * WM, max_error=0.20, dof="heave")
    assert f is not None and lam in LAMBDAS and len(scan) == len(LAMBDAS)
    q = _quadrature_ratio(f, fpso, c["filt"], c["d_up"])
    assert 1 / dm.REFIT_RATIO <= q <= dm.REFIT_RATIO
    assert ratio == pytest.approx(q, rel=0.02)  # the Lyapunov ratio is the quadrature's (the db grids differ)
    # its in-band error, recomputed here on the band grid, is what it says and within max_fit_error
    e = math.sqrt(np.sum(c["Sfit"] * np.abs(f(c["w_fit"]) - c["F"]) ** 2) / np.sum(c["Sfit"] * np.abs(c["F"]) ** 2))
    assert err == pytest.approx(e, rel=1e-12) and e <= 0.20 and f.weighted_error <= 0.20
    # the fit kept is the passing λ of the smallest in-band error
    passing = [s for s in scan if 1 / dm.REFIT_RATIO <= s[1] <= dm.REFIT_RATIO and s[2] <= 0.20]
    assert err == min(s[2] for s in passing)


def _ok(order):
    return (order, 1.0, "fitted", None)


def test_choose_order_reaches_the_fallback_only_when_no_order_can_be_made(monkeypatch):
    """Stub fits whose result carries their order, and a stub in-band error per order (``band_error`` reads the
    fit from the result's first item)."""
    calls = []

    def fails(order):
        raise FitError(f"x: the heave force, order {order} fails", dof="heave", heading_rad=0.0, band=(0.1, 1.0))

    def fallback(order):
        calls.append(order)
        return _ok(order)

    monkeypatch.setattr(ff, "band_error", lambda fit, *a: {6: 0.2, 8: 0.1, 10: 0.15, 12: 0.12}.get(fit, 0.5))
    # a band fit that can be made at order 6: the fallback is never called
    order, res, why = dm._choose_order(_ok, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                                       fit_target=0.03, fallback=fallback)
    assert calls == [] and order == 8 and res[2] == "fitted"
    # no band fit at any order: the fallback's orders, chosen by the same rule (smallest in-band error)
    order, res, why = dm._choose_order(fails, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                                       fit_target=0.03, fallback=fallback)
    assert calls == [6, 8, 10, 12] and order == 8 and "force spectra" in why and "order 6 fails" in why
    # neither: one FitError naming both failures
    with pytest.raises(FitError, match=r"order 6 fails; nor on the force spectra: heave force, order 6 fails"):
        dm._choose_order(fails, we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12,
                         fit_target=0.03, fallback=fails)


@pytest.mark.slow
def test_the_fpso_heave_pitch_model_in_head_seas_at_tp_11_builds_and_its_heave_variance_is_within_the_limit(
        fpso, monkeypatch):
    """The case that raised: built now, the heave fitted on the force spectra with its variance ratio (by
    quadrature) within the limit and its in-band error carried as model uncertainty; without the last resort it
    still raises the FitError it raised before."""
    # the case raised with the report's sea as the model's (sea_model "report"), whose broad flanks reach the heave
    # force's large low-frequency gain; the fallbacks are tested where they were needed
    kw = dict(group="heave-pitch", heading=0.0, hs=HS, wm=WM, spectrum="jonswap", hydro="constant", sea_model="report")
    model, rep = dm.build_database_model(fpso, **kw)
    heave = next(f for f in rep.forces if f.dof == "heave")
    assert heave.status == "force-spectrum"  # reached only when the band fit and refit failed at every order
    fit = next(f for f in dm.force_fits(model) if f.dof == "heave")
    filt = shaping_filter(hs=HS, wm=WM, speed=0.0, heading=0.0, g=fpso.g)
    q = _quadrature_ratio(fit, fpso, filt, dm.upwave_offset(fpso, BETA))
    assert 1 / dm.REFIT_RATIO <= q <= dm.REFIT_RATIO
    assert heave.sea_variance_ratio == pytest.approx(q, rel=0.02)
    assert model.meta["fit_error_q"]["heave"] > 0  # the in-band error is carried as model uncertainty
    assert all(f.status in ("fitted", "refit") for f in rep.forces if f.dof != "heave")

    def refuse(db, **k):
        raise FitError("no last resort", dof=k["dof"], heading_rad=k["phi"], band=k["band"])

    monkeypatch.setattr(dm, "_fit_dof_force_spectrum", refuse)
    # held to the first limit alone (20 %, as every fit was before the 30 % limit): the FitError it raised before;
    # the default's second pass within 30 % would take a fit of larger error instead
    with pytest.raises(FitError, match=r"heave force .* gain outside its band"):
        dm.build_database_model(fpso, **kw, max_fit_error=dm.FIRST_FIT_ERROR)


def test_a_band_fit_made_only_below_force_order_competes_with_the_fallback(monkeypatch):
    """Orders 6-12 of the band fit fail, order 4 is made: the fallback's orders are tried too and the smaller in-band
    error wins (stub errors per order: the band fit's order 4 0.10, the fallback's 6 0.056); a fallback that misses by
    more, or makes no order, leaves the order-4 band fit, with no FitError."""
    calls = []

    def band(order):
        if order >= 6:
            raise FitError(f"x: the heave force, order {order} fails", dof="heave", heading_rad=0.0, band=(0.1, 1.0))
        return (order, 1.0, "fitted", None)

    def fallback(order):
        calls.append(order)
        if order != 6:
            raise FitError(f"x: the heave force, order {order} fails too", dof="heave", heading_rad=0.0, band=(0.1, 1.0))
        return ("fs6", 1.0, "force-spectrum", None)

    errors = {4: 0.10, "fs6": 0.056}
    monkeypatch.setattr(ff, "band_error", lambda fit, *a: errors[fit])
    kw = dict(we_fit=None, F=None, Sfit=None, force_order=6, max_force_order=12, fit_target=0.03)
    order, res, why = dm._choose_order(band, fallback=fallback, **kw)
    assert calls == [6, 8, 10, 12] and order == 6 and res[2] == "force-spectrum"
    assert "failed at order 6 and above" in why and "order-4 band fit, the only one that could be made, misses the " \
                                                    "band by 10 %" in why
    errors["fs6"] = 0.12
    order, res, why = dm._choose_order(band, fallback=fallback, **kw)
    assert order == 4 and res[2] == "fitted" and why.startswith("order 6 failed: x: the heave force, order 6 fails")

    def fails(order):
        raise FitError(f"x: the heave force, order {order} fails", dof="heave", heading_rad=0.0, band=(0.1, 1.0))

    order, res, why = dm._choose_order(band, fallback=fails, last_resort=fails, **kw)
    assert order == 4 and res[2] == "fitted"
    # without a fallback (the build always gives one) the lower order is kept as before
    order, res, why = dm._choose_order(band, **kw)
    assert order == 4
