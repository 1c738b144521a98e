"""The S-175 through ``shipcast run`` (issue 6): its filter model, its Cummins truth path and the errors.

Filter model (``shipcast.models.s175``) at the shipped scenario's sea (JONSWAP Hs 5 m, ωp 0.56 rad/s,
report heading 45° = database β 135°):

* stable; force fits (6th order, weighted by the JONSWAP spectrum over the band where it holds
  ≥ 1 % of its peak) with weighted error < 3 % — a design target: well below the
  constant-coefficient error, so that the model's error is the report's approximation and not the fit's;
* the model's heave/pitch per unit wave vs ``frequency_domain.solve_rao`` of the database: the
  JONSWAP-weighted relative error ε_w = ‖X_m − X_fd‖_S / ‖X_fd‖_S below 10 %.  Budget: the
  constant-coefficient approximation alone (FD solve with A, B frozen at ωp, exact forces) is
  measured here and printed; the fit adds at most its own weighted error times the motion gain;
* stationary RMS (Lyapunov) vs the spectral integral of the FD RAOs with the model's own (rational)
  spectrum: by Minkowski's inequality |RMS_m − RMS_fd| ≤ ‖X_m − X_fd‖_S for that spectrum, so the
  test asserts exactly that bound (plus 1 % for the quadrature) and prints both RMS values.

End to end: a 400 s copy of the shipped scenario through ``shipcast run`` with the directional
(short-crested) filter model, N_d = DEFAULT_DIRECTIONS.  The one-direction model was over-confident in
this sea (est err/σ 17.6 heave, 13.0 pitch, NEES 830 over 1800 s: it makes heave and pitch fully
coherent); the directional one measures 1.06 / 1.10 (NEES 2.35) over 1800 s, like the long-crested
filter in a long-crested sea (1.14 / 1.15).  Gate: 0.7 ≤ err/σ ≤ 1.5 — the model's own error (constant
A, B: 6–8 % in the RAO, a rational sea instead of JONSWAP) makes ~1.1, and over the 200 s scored here
(error correlation time ~2.4 s, n_eff ~ 80) the RMS ratio's sampling error is ~1/√(2·80) ≈ 8 %, so
1.5 is ~4 SE above the measured 1.1; a one-direction model fails it by a factor 10.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla
from s175_snapshot import assert_is_the_snapshot

from shipcast.testbench.scenario.schema import ScenarioError, load_scenario, scenario_from_dict, scenarios_dir
from shipcast.models.database.s175 import (HP_DOFS, database_heading, fd_response, force_fits, heave_pitch_model,
                                           model_response, s175_database)
from shipcast.models.database.database_model import model_sea_filter
from shipcast.sea.spectra import jonswap

HS, WP, HEADING = 5.0, 0.56, math.radians(45.0)
SCENARIO = scenarios_dir() / "s175_hp_jonswap.toml"


@pytest.fixture(scope="module")
def db():
    return s175_database()


@pytest.fixture(scope="module")
def model(db):
    return heave_pitch_model(db, heading=HEADING, hs=HS, wm=WP)


def _wnorm(x, S, w):
    return math.sqrt(np.trapezoid(S * np.abs(x) ** 2, w))


def test_model_is_stable_and_named_like_the_dd963_models(model):
    assert np.all(np.linalg.eigvals(model.A).real < 0)
    for nm in ("eta", "heave", "pitch", "heave.vel", "pitch.vel", "heave.acc", "pitch.acc"):
        model.output_index(nm)
    assert model.group == "heave-pitch" and model.n_states == 6 + 12 + 2 * 2 + 4  # sea, forces, fit errors, ship
    # velocities/accelerations exact: the noise enters only the sea filter and the fit-error sections
    for nm in ("heave", "pitch", "heave.vel", "pitch.vel"):
        assert abs(model.C[model.output_index(nm)] @ model.G).max() == 0.0


def test_force_fits_small_over_the_band(model):
    fits = force_fits(model)
    print()
    for f in fits:
        print(f"  force fit {f.dof}: order {f.order}, band {f.band[0]:.3f}-{f.band[1]:.3f} rad/s, weighted error "
              f"{100 * f.weighted_error:.2f} %, max rel. error (S >= 10 % peak) {100 * f.max_rel_error:.1f} %, "
              f"poles {np.round(f.poles, 3).tolist()}")
        assert np.all(f.poles.real < 0)
        assert f.weighted_error < 0.03, (f.dof, f.weighted_error)


def test_frequency_response_vs_fd_solution(db, model):
    f0 = force_fits(model)[0]
    w = np.linspace(*f0.band, 300)
    S = jonswap(w, hs=HS, wp=WP)
    Xm = model_response(model, w)
    Xf = fd_response(db, w, heading=HEADING)
    # the constant-coefficient approximation alone: A, B at wp, the database's exact forces
    from shipcast.hydro.frequency_domain import solve_with

    idx = list(HP_DOFS.values())
    beta = database_heading(HEADING)
    mats = db.matrices(omega=[WP])
    Bv = db.matrices(omega=[db.freqs[0]])["Bv"][0]
    n = w.size
    Xcc = -solve_with(omega=w, M=db.mrb, A=np.repeat(mats["A"], n, 0), B=np.repeat(mats["B"] + Bv[None], n, 0),
                      C=mats["C"], F=db.rao("force", omega=w, heading=beta))[:, idx]
    print()
    for j, d in enumerate(HP_DOFS):
        e_m = _wnorm(Xm[:, j] - Xf[:, j], S, w) / _wnorm(Xf[:, j], S, w)
        e_cc = _wnorm(Xcc[:, j] - Xf[:, j], S, w) / _wnorm(Xf[:, j], S, w)
        print(f"  {d}: model vs FD weighted error {100 * e_m:.2f} % (constant coefficients alone {100 * e_cc:.2f} %)")
        assert e_m < 0.10, (d, e_m, e_cc)


def test_stationary_rms_vs_spectral_integration(db, model):
    filt = model_sea_filter(model)  # the model's own sea: fitted to the design JONSWAP
    w = np.linspace(db.freqs[0], db.freqs[-1], 6000)
    Sr = filt.spectrum(w)
    X = sla.solve_continuous_lyapunov(model.A, -model.G @ model.W @ model.G.T)
    Xm = model_response(model, w)
    Xf = fd_response(db, w, heading=HEADING)
    print()
    assert X[0, 0] == pytest.approx(HS**2 / 16, rel=1e-9)  # Var(η) = Hs²/16
    for j, d in enumerate(HP_DOFS):
        c = model.C[model.output_index(d)]
        rms_m = math.sqrt(c @ X @ c)
        rms_quad = _wnorm(Xm[:, j], Sr, w)
        rms_fd = _wnorm(Xf[:, j], Sr, w)
        bound = _wnorm(Xm[:, j] - Xf[:, j], Sr, w)
        print(f"  {d}: RMS Lyapunov {rms_m:.5g}, FD spectral integral {rms_fd:.5g} (ratio {rms_m / rms_fd:.4f}), "
              f"Minkowski bound {bound:.4g}; JONSWAP FD RMS {_wnorm(Xf[:, j], jonswap(w, hs=HS, wp=WP), w):.5g}")
        assert rms_quad == pytest.approx(rms_m, rel=0.01)  # the quadrature reproduces the Lyapunov RMS
        assert abs(rms_m - rms_fd) <= bound + 0.01 * rms_fd


# ---------------------------------------------------------------------------------------------- pipeline
def _data():
    return tomllib.loads(SCENARIO.read_text())


def test_shipped_scenario_loads_and_builds_its_own_filter_model():
    from shipcast.testbench.run.runner import build_filter_model

    scn = load_scenario("s175_hp_jonswap")
    m = build_filter_model(scn)
    assert m.meta["vessel"] == "s175" and m.meta["heading_db"] == pytest.approx(0.75 * math.pi)


@pytest.mark.parametrize("path, value, key", [
    (("truth", "speed"), "5m/s", "[truth] speed"),
    (("truth", "sea", "spectrum"), "two-peak", "[truth.sea] spectrum"),
    (("truth", "fidelity"), "report-physics", "[truth] fidelity"),
    (("truth", "sea", "omega_max"), "2.5rad/s", "[truth.sea] omega_max"),
])
def test_unsupported_s175_cases_are_rejected_naming_file_and_key(tmp_path, path, value, key):
    from shipcast.testbench.run.runner import run_scenario

    data = _data()
    t = data
    for p in path[:-1]:
        t = t[p]
    t[path[-1]] = value
    if path[-1] == "group":
        data["sensors"]["channels"] = ["sway", "roll"]
        data["sensors"]["noise"] = {"sway": "1e-3m^2", "roll": "3e-7rad^2"}
    if value == "two-peak":
        data["truth"]["sea"]["swell"] = {"hs": "2m", "wm": "0.4rad/s"}
    src = str(tmp_path / "bad.toml")
    scn = scenario_from_dict(data, source=src)
    with pytest.raises(ScenarioError) as exc:
        run_scenario(replace(scn, truth=replace(scn.truth, duration_s=300.0)))
    msg = str(exc.value)
    assert msg.startswith(src) and key in msg, msg
    if path[-1] != "omega_max":  # the message names the value (omega_max: says the key is DD-963 only)
        assert str(value).split("m/s")[0] in msg, msg


@pytest.mark.slow
def test_shipcast_run_end_to_end(tmp_path):
    from shipcast.cli import main

    out = tmp_path / "run"
    status = main(["run", str(SCENARIO), "--duration", "400s", "--out", str(out)])
    assert status in (0, None)
    s = json.loads((out / "summary.json").read_text())
    ts = np.load(out / "timeseries.npz")
    assert s["meta"]["truth_info"]["vessel"] == "s175" and s["meta"]["truth_info"]["engine"] == "mujoco"
    t = ts["t"]
    sel = t >= s["scores"]["scoring_window"]["skip_s"]
    print()
    for d in ("heave", "pitch"):
        est = s["scores"]["estimation"][d]
        tr, es, me = ts[f"truth.{d}"][sel], ts[f"est.{d}"][sel], ts[f"meas.{d}"][sel]
        err = float(np.sqrt(np.mean((es - tr) ** 2)))
        noise = float(np.sqrt(np.nanmean((me - tr) ** 2)))
        print(f"  {d}: est RMS error {err:.4g}, filter sigma ratio (err/sigma) {est['ratio']:.3f}, "
              f"raw measurement error {noise:.4g}, open-loop RMS motion {tr.std():.4g}")
        assert err < tr.std() and err < noise
        assert 0.7 <= est["ratio"] <= 1.5, (d, est["ratio"])


# ---------------------------------------------------------------------------------------------- short-crested model
SPREAD = 4.0  #: the shipped scenario's cos-2s exponent


@pytest.fixture(scope="module")
def model3(db):
    from shipcast.models.database.s175 import DEFAULT_DIRECTIONS

    return heave_pitch_model(db, heading=HEADING, hs=HS, wm=WP, directions=DEFAULT_DIRECTIONS, spreading_s=SPREAD)


def test_one_direction_is_the_long_crested_model(model, db):
    """N_d = 1 (with or without a spreading) is the committed long-crested model (the snapshot of
    tests/s175_snapshot.py, compared at the tolerance its fits' stopping criterion supports)."""
    m1 = heave_pitch_model(db, heading=HEADING, hs=HS, wm=WP, directions=1, spreading_s=SPREAD)
    for m in (model, m1):
        assert_is_the_snapshot(m)
        assert m.meta["directions"] == 1 and m.meta["force_refits"] == ()


def test_spreading_quadrature_is_the_truths_cos2s():
    from shipcast.models.database.s175 import spreading_density, spreading_quadrature

    th = np.linspace(-math.pi, math.pi, 20001)
    D = spreading_density(th, SPREAD)
    assert np.trapezoid(D, th) == pytest.approx(1.0, rel=1e-6)
    for n in (2, 3, 5):
        x, w = spreading_quadrature(n, SPREAD)
        assert w.sum() == pytest.approx(1.0) and np.allclose(x, -x[::-1])
        for p in range(0, 2 * n, 2):  # Gauss: exact moments up to degree 2n - 1 (odd ones vanish)
            assert np.sum(w * x**p) == pytest.approx(np.trapezoid(D * th**p, th), rel=1e-5)


@pytest.mark.slow
def test_directional_model_covariance_vs_directional_fd_integral(db, model3):
    """The directional model's stationary heave/pitch covariance against the FD solution integrated over
    the same directions with the model's own (rational) sea, and against the fine (721-direction) integral.

    Gate, exact (no tolerance chosen): Minkowski's inequality in L²(ω, θ) with weight Sr(ω) D(θ):
    |σ_m − σ_fd| ≤ √(Σ_i w_i ‖X_m,i − X_fd,i‖²_Sr), per DOF (+1 % for the frequency quadrature); the
    bound is the constant-coefficient + fit error of each direction's model (6–8 % for N_d = 1).  The
    quadrature error of the N_d-direction rule itself (FD on the rule vs the fine integral) is printed.
    And the point of the model: heave is no longer coherent with pitch — the coherent fraction κ of heave
    (share of heave variance a linear filter of the whole pitch record explains) is 1 for one direction and
    0.42 for the fine FD sea; the directional model's must be within 0.1 of the FD on its own rule
    (a measured 0.03; an N_d = 1 model is 0.5 away)."""
    from shipcast.models.database.s175 import (fd_directional_spectra, model_spectra, spectral_summary,
                                               spreading_quadrature)

    filt = model_sea_filter(model3)
    w = np.linspace(db.freqs[0], db.freqs[-1], 1200)
    Sr = filt.spectrum(w)
    nd = model3.meta["directions"]
    th, wt = spreading_quadrature(nd, SPREAD)
    S_m = model_spectra(model3, w)
    S_fd = fd_directional_spectra(db, w, heading=HEADING, spectrum=filt.spectrum, spreading_s=SPREAD, thetas=th, weights=wt)
    S_fine = fd_directional_spectra(db, w, heading=HEADING, spectrum=filt.spectrum, spreading_s=SPREAD)
    X = sla.solve_continuous_lyapunov(model3.A, -model3.G @ model3.W @ model3.G.T)
    sm, sf, sfine = spectral_summary(S_m, w), spectral_summary(S_fd, w), spectral_summary(S_fine, w)
    print(f"\n  N_d = {nd}: directions {np.round(np.degrees(th), 1).tolist()} deg, weights {np.round(wt, 4).tolist()}, "
          f"refits {model3.meta['force_refits']}")
    for key in ("sigma_heave", "sigma_pitch", "rho", "coherent_fraction_heave"):
        print(f"  {key}: model {sm[key]:.4g}, FD on the rule {sf[key]:.4g}, FD fine {sfine[key]:.4g}")
    for j, d in enumerate(HP_DOFS):
        c = model3.C[model3.output_index(d)]
        sig_lyap = math.sqrt(c @ X @ c)
        sig_m = math.sqrt(np.trapezoid(S_m[:, j, j].real, w))
        sig_fd = math.sqrt(np.trapezoid(S_fd[:, j, j].real, w))
        err2 = 0.0
        for i in range(nd):
            Xm = model_response(model3, w, direction=i)[:, j]
            Xf = fd_response(db, w, heading=HEADING + th[i])[:, j]
            err2 += wt[i] * _wnorm(Xm - Xf, Sr, w) ** 2
        bound = math.sqrt(err2)
        print(f"  {d}: sigma Lyapunov {sig_lyap:.5g}, spectral {sig_m:.5g}, FD on the rule {sig_fd:.5g}, "
              f"Minkowski bound {bound:.4g} ({100 * bound / sig_fd:.1f} %)")
        assert sig_m == pytest.approx(sig_lyap, rel=0.01)  # nothing outside the database band
        assert abs(sig_lyap - sig_fd) <= bound + 0.01 * sig_fd
    assert abs(sm["coherent_fraction_heave"] - sf["coherent_fraction_heave"]) < 0.1


@pytest.mark.parametrize("vessel, directions, spreading, key_text", [
    ("dd963", 3, 4, "S-175 only"),
    ("s175", 3, 0, "short-crested"),
    ("s175", 0, 4, "directions"),
    ("s175", 16, 4, "directions"),
])
def test_filter_directions_key_is_validated(tmp_path, vessel, directions, spreading, key_text):
    data = _data()
    data["filter"]["directions"] = directions
    data["truth"]["sea"]["spreading"] = spreading
    if vessel == "dd963":
        data["vessel"]["name"] = "dd963"
    src = str(tmp_path / "bad.toml")
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data, source=src)
    msg = str(exc.value)
    assert msg.startswith(src) and "[filter] directions" in msg and key_text in msg, msg


def test_directions_default_and_hash():
    """Unset, the key is derived (1 long-crested, DEFAULT_DIRECTIONS short-crested) and leaves the scenario's
    dict — so every DD-963 scenario and hash is as before the key existed."""
    from shipcast.testbench.run.runner import s175_directions
    from shipcast.models.database.s175 import DEFAULT_DIRECTIONS

    scn = load_scenario("s175_hp_jonswap")
    assert scn.filter.directions is None and s175_directions(scn) == DEFAULT_DIRECTIONS
    assert "directions" not in scn.to_dict()["filter"]
    lc = replace(scn, truth=replace(scn.truth, sea=replace(scn.truth.sea, spreading_s=0.0)))
    assert s175_directions(lc) == 1
    d = _data()
    d["filter"]["directions"] = 1
    one = scenario_from_dict(d)
    assert s175_directions(one) == 1 and one.to_dict()["filter"]["directions"] == 1
