"""shipcast: real-time estimation and prediction of ship motions with Kalman filters.

The method is Triantafyllou, Bodson & Athans (1982), MIT LIDS-R-1220, for the DD-963;
frequency-dependent hydrodynamics follow Fossen & Smogeli (2004).
SI units and radians everywhere inside; see :mod:`shipcast.units`.

The public API (imported on first use, so ``import shipcast`` stays fast)::

    model = shipcast.build_model("sway-roll-yaw", speed=..., heading=..., hs=..., wm=...)   # the report's models
    design = shipcast.design_discrete(model, measured=["sway", "roll", "yaw"], V=..., dt=0.1)
    run = shipcast.run_filter(design, z)                    # z (N, p); run.outputs(["roll"]) (N, 1)
    pred = shipcast.Predictor(model, tau=[2.0, 5.0], outputs=["roll"])
    rec = shipcast.simulate_sampled(model, dt=0.1, n_steps=600, rng=..., measured=[...], V=...)
    rec["roll"], rec.measurement("roll")                    # by name, not by column
    scn = shipcast.load_scenario("dd963_sry_ss5_model"); result = shipcast.run_scenario(scn)
    shipcast.get_vessel("s175"), shipcast.vessel_from_file(PATH)   # vessels
    shipcast.Estimator, shipcast.EstimatorContext, shipcast.Estimate, shipcast.Forecast   # write your own
    shipcast.OnlinePredictor(estimator, ctx, horizons_s=[2, 5, 10], rng=...).push(t, z)   # a live stream
"""

from __future__ import annotations

import importlib

from .lazy import install_module_aliases

__version__ = "0.1.0"

#: the module paths of the flat layout, which docs, the README and users' scripts may name, and the module that
#: holds their code now (``import`` gives that module itself); each subpackage lists its own
MOVED_MODULES = {f"shipcast.{old}": f"shipcast.{new}" for old, new in {
    "statespace": "linear.statespace", "recurrence": "linear.recurrence"}.items()}
install_module_aliases(MOVED_MODULES)

_API = {
    "units": ("shipcast.units", None),
    "build_model": ("shipcast.models", "build_model"),
    "deck_point_outputs": ("shipcast.models", "deck_point_outputs"),
    "StateSpace": ("shipcast.linear.statespace", "StateSpace"),
    "design_discrete": ("shipcast.estimation", "design_discrete"),
    "design_continuous": ("shipcast.estimation", "design_continuous"),
    "run_filter": ("shipcast.estimation", "run_filter"),
    "OnlineKalmanFilter": ("shipcast.estimation", "OnlineKalmanFilter"),
    "Predictor": ("shipcast.estimation", "Predictor"),
    "simulate_sampled": ("shipcast.estimation", "simulate_sampled"),
    "report_noise": ("shipcast.estimation", "report_noise"),
    "Estimator": ("shipcast.estimation.protocol", "Estimator"),
    "EstimatorContext": ("shipcast.estimation.protocol", "EstimatorContext"),
    "EstimatorInfo": ("shipcast.estimation.protocol", "EstimatorInfo"),
    "Estimate": ("shipcast.estimation.protocol", "Estimate"),
    "Forecast": ("shipcast.estimation.protocol", "Forecast"),
    "BatchOutput": ("shipcast.estimation.protocol", "BatchOutput"),
    "OnlinePredictor": ("shipcast.estimation.online", "OnlinePredictor"),
    "ReportKF": ("shipcast.estimation.report.report_kf", "ReportKF"),
    "register_estimator": ("shipcast.estimation.registry", "register"),
    "get_vessel": ("shipcast.vessel", "get_vessel"),
    "vessel_from_file": ("shipcast.vessel", "vessel_from_file"),
    "register_vessel": ("shipcast.vessel", "register"),
    "load_database": ("shipcast.hydro", "load_database"),
    "load_scenario": ("shipcast.testbench.scenario.schema", "load_scenario"),
    "run_scenario": ("shipcast.testbench.run.runner", "run_scenario"),
    "ShipcastError": ("shipcast.conventions", "ShipcastError"),
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    try:
        mod, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'shipcast' has no attribute {name!r}") from None
    m = importlib.import_module(mod)
    value = m if attr is None else getattr(m, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
