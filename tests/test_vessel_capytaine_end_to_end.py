"""Three Capytaine hulls through ``run_scenario`` with ``[vessel] file = ...``, in heave-pitch and sway-roll-yaw.

The hulls of ``shipcast.hydro.bem_hulls`` (box barge 40 × 8 × 3 m, Wigley hull 60 × 8 × 3.5 m, ballasted vertical
cylinder R 6 m, T 8 m; their coarse default meshes with a lid, no viscous damping, roll ζ 0.6-1.2 %), solved once
per module on 12 frequencies 0.15-2.0 rad/s plus ω = 0 and ∞, β = 90/135/180°, and written as Capytaine NetCDF
(run in heave-pitch) and as an MSS .mat in the WAMIT-derived layout (run in sway-roll-yaw), so that both
loaders are driven end to end.  Sea: JONSWAP Hs 2 m, ωp 0.5 rad/s, report heading φ 45°, long-crested; 300 s
scored after 100 s (reduced from the bench's 1800 s: bench/database_vessels_end_to_end.py, whose table is in
docs/validation_vessel.md, "Database vessels end to end: the S-175 and three Capytaine hulls").

Why ωp 0.5 rad/s and not the box test's 0.8: the cylinder's roll/pitch resonance (0.83 rad/s, ζ 0.6 %) sits on a
0.8-rad/s peak; the undamped hull then rolls 0.14-0.39 rad RMS, far outside the linear models (measured: the
filter's heave error 0.8-1.4 m against a 0.1-m measurement).  At 0.5 rad/s every resonance (0.83-1.1 rad/s) is
above the peak, as for a ship in its design sea.

Cost (cold model cache, as in CI): ~42 s on the 2-core dev machine, almost all of it the six filter-model builds
(the rational force fits of ``models/rational_fit.py``); 16 frequencies instead of 12 cost the same, and one
layout for both groups saves ~2 s, so both layouts are kept.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

cpt = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")

from shipcast.hydro import load_database, write_mss_mat  # noqa: E402
from shipcast.hydro.formats import bem_hulls  # noqa: E402
from shipcast.testbench.run.runner import run_scenario  # noqa: E402
from shipcast.testbench.scenario.schema import scenario_from_dict  # noqa: E402

pytestmark = pytest.mark.slow  # three Capytaine BEM solves and end-to-end runs (module fixtures)

OMEGA = np.linspace(0.15, 2.0, 12)
SKIP_S = 100.0
CHANNELS = {"heave-pitch": ("heave", "pitch"), "sway-roll-yaw": ("sway", "roll", "yaw")}
#: which file each group runs from: both layouts are exercised without doubling the runs
LAYOUT = {"heave-pitch": "nc", "sway-roll-yaw": "mat"}


@pytest.fixture(scope="module")
def hull_files(tmp_path_factory):
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    d = tmp_path_factory.mktemp("e2e_hulls")
    out = {}
    for name, build in bem_hulls.HULLS.items():
        ds = bem_hulls.solve(build(), omega=OMEGA, limits=True)
        nc = d / f"{name}.nc"
        cpt.export_dataset(nc, ds, format="netcdf")
        out[name] = {"nc": nc, "mat": write_mss_mat(load_database(nc), d / f"{name}_wamit.mat", layout="wamit")}
    return out


def _scenario(path, group: str) -> dict:
    ch = CHANNELS[group]
    return {
        "name": f"{path.stem}_{group}",
        "vessel": {"file": path.name, "group": group},
        "truth": {"fidelity": "realistic-sea", "speed": "0m/s", "duration": "300s", "dt": "0.01s", "seed": 175,
                  "sea": {"spectrum": "jonswap", "gamma": 3.3, "hs": "2m", "wm": "0.5rad/s", "heading": "45deg",
                          "spreading": 0, "components": 300}},
        # (0.1 m)^2 and (0.1 deg)^2 white noise per 0.1-s sample
        "sensors": {"channels": list(ch), "period": "0.1s",
                    "noise": {c: ("1e-3m^2" if c in ("heave", "sway") else "3e-7rad^2") for c in ch}},
        "filter": {"mode": "steady"},
        "predictor": {"horizons": ["2s", "5s", "10s"], "threshold": 0.25, "tmax": "30s", "fan_t0": "40s"},
        "scoring": {"skip": f"{SKIP_S:g}s"},
    }


@pytest.fixture(scope="module")
def runs(hull_files):
    out = {}
    for name, files in hull_files.items():
        for group in CHANNELS:
            path = files[LAYOUT[group]]
            scn = scenario_from_dict(_scenario(path, group), source=str(path.parent / f"{name}_{group}.toml"))
            out[name, group] = run_scenario(scn)
    return out


def _raw_error(r, ch: str) -> float:
    sel = r.t >= SKIP_S
    return float(np.sqrt(np.nanmean((r.series("meas", ch)[sel] - r.series("truth", ch)[sel]) ** 2)))


@pytest.mark.parametrize("group", list(CHANNELS))
@pytest.mark.parametrize("hull", list(bem_hulls.HULLS))
def test_hull_runs_end_to_end_with_finite_scores(runs, hull, group):
    r = runs[hull, group]
    assert r.meta["truth_info"]["vessel"] == f"{hull}{'_wamit' if LAYOUT[group] == 'mat' else ''}"
    est = r.scores.to_dict()["estimation"]
    assert set(est) == set(CHANNELS[group])
    for ch, s in est.items():
        assert math.isfinite(s["rms_error"]) and math.isfinite(s["ratio"]) and s["sigma"] > 0, (ch, s)
        for h in ("2s", "5s", "10s"):
            p = r.scores.to_dict()["prediction"][h][ch]
            assert math.isfinite(p["normalised_error"]) and math.isfinite(p["normalised_bound"]), (h, ch, p)
    nees = r.scores.to_dict()["consistency"]["nees"]
    assert math.isfinite(nees["mean"]) and nees["n_samples"] > 0
    print(f"\n  {hull} {group}: " + ", ".join(f"{ch} err {s['rms_error']:.3g} (raw {_raw_error(r, ch):.3g}) "
                                            f"err/σ {s['ratio']:.2f}" for ch, s in est.items()))


@pytest.mark.parametrize("hull", list(bem_hulls.HULLS))
def test_roll_estimate_beats_the_roll_measurement(runs, hull):
    """The filter fuses the 0.1° roll measurement with the model, so its roll error must fall below the raw
    measurement error (0.00176 rad).  Measured on these coarse hulls and this seed (deterministic): 0.51 × raw
    (box), 0.65 × (Wigley), 0.78 × (cylinder, whose roll resonance is nearest the sea).  The bound is the raw
    error itself, not a fraction of it: over 200 scored s with a few-second error correlation the RMS has a
    sampling SE of ~10 %, so the cylinder's margin is about two SE, and a tighter bound would test the seed."""
    r = runs[hull, "sway-roll-yaw"]
    est = r.scores.to_dict()["estimation"]["roll"]
    assert est["rms_error"] < _raw_error(r, "roll"), (hull, est)
