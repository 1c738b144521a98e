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

End to end: a 400 s copy of the shipped scenario through ``shipcast run``; the estimation RMS
errors are printed per DOF.  The filter is a reduced-order, single-noise-input model against a
six-DOF Cummins truth in a short-crested sea, so its σ is not a gate (it is over-confident: heave
and pitch are fully coherent in the model, not in the truth); the gate is only what theory allows
any sensible filter: the estimation error is finite and below the open-loop RMS motion.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla

from shipcast.bench.scenario import ScenarioError, load_scenario, scenario_from_dict, scenarios_dir
from shipcast.models.s175 import (HP_DOFS, database_heading, fd_response, force_fits, heave_pitch_model,
                                  model_response, s175_database)
from shipcast.sea.shaping import shaping_filter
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
    assert model.group == "heave-pitch" and model.n_states == 6 + 12 + 4
    # velocities/accelerations exact: the noise enters only the sea filter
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
    from shipcast.vessel.frequency_domain import solve_with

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
    filt = shaping_filter(hs=HS, wm=WP, speed=0.0, heading=HEADING, g=db.g)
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
    from shipcast.bench.runner import build_filter_model

    scn = load_scenario("s175_hp_jonswap")
    m = build_filter_model(scn)
    assert m.meta["vessel"] == "s175" and m.meta["heading_db"] == pytest.approx(0.75 * math.pi)


@pytest.mark.parametrize("path, value, key", [
    (("truth", "speed"), "5m/s", "[truth] speed"),
    (("vessel", "group"), "sway-roll-yaw", "[vessel] group"),
    (("truth", "sea", "spectrum"), "two-peak", "[truth.sea] spectrum"),
    (("truth", "fidelity"), "report-physics", "[truth] fidelity"),
])
def test_unsupported_s175_cases_are_rejected_naming_file_and_key(tmp_path, path, value, key):
    from shipcast.bench.runner import run_scenario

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
    assert msg.startswith(src) and key in msg and str(value).split("m/s")[0] in msg, msg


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
        assert np.isfinite(est["ratio"]) and est["ratio"] > 0
        assert err < tr.std()
