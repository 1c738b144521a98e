"""Kalman filtering, prediction and the report's covariance analyses (chapters 4–5), and the estimators.

Everything works on a :class:`shipcast.statespace.StateSpace`; all quantities SI.  The package by subject:

``protocol``, ``registry``, ``online``  the estimator protocol, the estimators by name, sample-at-a-time running;
``kalman/``     the pure core (``kf_predict``, ``kf_update`` in Joseph form), design, ``run_filter``, the online
                filter, the predictor, simulation and the report's noise;
``report/``     the report's estimator (``report-kf``), its analyses and tables;
``sea/``        ``adaptive-kf``, the filter that learns the sea, and the Whittle likelihood it fits;
``identify/``   models identified from data and the ``identified`` estimator;
``baselines/``  ``ar``, ``persistence`` and ``zero``.

Design (``kalman.design``)
    ``design_continuous(model, *, measured, V, calibration=None) -> ContinuousFilter``
        steady-state continuous filter (CARE); ``.poles()`` (Table 4.5), ``.P``, ``.K``, ``.error_rms()``.
    ``design_discrete(model, *, measured, V, dt, calibration=None) -> DiscreteFilter``
        exact discretisation Φ = e^{AΔt}, Qd (Van Loan), Rd = V/dt; DARE ``.P_prior``, ``.K``, ``.P_post``.
    ``design_filter(...)``: either of the above (``dt=None`` → continuous).
    ``V`` is the continuous measurement-noise intensity, (p, p) or (p,) or {channel: value}, m²·s / rad²·s.
    ``report_noise(group)``: the report's V for "heave-pitch" / "sway-roll-yaw", SI.

Running (``kalman.run``, ``kalman.filter``)
    ``run_filter(design, z, *, mode="time-varying"|"steady", x0=None, P0=None, store_P=False) -> FilterRun``
        z (N, p) with NaN = missing channel; result ``.x`` (N, n), ``.P_diag`` (N, n), ``.P`` (N, n, n) if stored,
        ``.output_sigma(names)`` (N, k), ``.innovations`` (N, p), ``.S`` (N, p, p), ``.nis`` (N,),
        ``.n_used`` (N,), ``.loglik`` (N,), ``.outputs(names)`` (N, k).
    ``kf_predict(x, P, Phi, Qd)``, ``kf_update(x, P, z, H, R) -> UpdateResult``: the pure core.
    ``OnlineKalmanFilter(design, mode=...)``: stateful ``.step(z)`` (the pure core inside; filterpy is its cross-check in the tests).
    ``nees(x_true, x_hat, P)``, ``chi2_mean_band(dof=, n_samples=)``: consistency scores.

Simulation (``kalman.simulate``)
    ``simulate_sampled(model, *, dt, n_steps, rng, measured, V, calibration=None) -> SampledRecord``
        exact-discretisation data from the model itself: ``.t``, ``.x`` (N, n), ``.y`` (N, k), ``.z`` (N, p).

Prediction (``kalman.predictor``)
    ``Predictor(model, *, tau, outputs=None, C_extra=None, extra_names=())``: Φ(τ) precomputed;
        ``.predict(x_hat)`` → (N, n_h, k); ``.covariance(P0)`` → (n_h, k, k);
        ``.sigma(P0=None)`` → (n_h, k) with P(τ) = X − e^{Aτ}(X − P0)e^{Aᵀτ} (eq 80a: P0 = 0; eq 80b: filter P).

Analyses (``report.analyses``)
    ``prediction_error_curve(model, *, tau, outputs, P0=None) -> PredictionCurve`` (Figs 5.6, 5.7) and
        ``horizon_at(tau, ratio, threshold=0.25)``.
    ``mismatch_prediction_curve(*, truth, predictor, tau, outputs, ...)``: predictor model ≠ truth
        (eqs 81–86, Figs 5.12–5.14; omitted zeros, Fig 5.15).
    ``reduced_state_model(model, *, keep)``, ``reduced_prediction_curve(...)``: eqs 90–100.
    ``filter_sensitivity(filt, *, truth, outputs, calibration=None)``: Table 4.3, augmented Lyapunov.
    ``discrete_filter_sensitivity(...)``: the same for a DiscreteFilter.
"""

# The names below are imported on first use (PEP 562), so that importing one submodule, e.g.
# ``shipcast.estimation.identify.identified`` for ``shipcast stream``, does not pull in filterpy, scipy.stats and
# the covariance analyses: they cost ~0.5 CPU-s of a stream process's start-up (python -X importtime).
from ..lazy import install_module_aliases, lazy_exports

_LAZY = {
    **{n: "kalman" for n in ("ContinuousFilter", "DiscreteFilter", "EstimationError", "FilterMode", "FilterRun",
                             "UpdateResult", "care_residual", "chi2_mean_band", "dare_residual", "design_continuous",
                             "design_discrete", "design_filter", "joseph_covariance", "kf_predict", "kf_update", "nees",
                             "run_filter")},
    "OnlineKalmanFilter": "kalman.filter",
    "report_noise": "kalman.noise",
    "Predictor": "kalman.predictor",
    "SampledRecord": "kalman.simulate", "simulate_sampled": "kalman.simulate",
    **{n: "report.analyses" for n in ("PredictionCurve", "ReducedModel", "SensitivityResult",
                                      "discrete_filter_sensitivity", "filter_sensitivity", "horizon_at",
                                      "mismatch_prediction_curve", "prediction_error_curve",
                                      "reduced_prediction_curve", "reduced_state_model", "state_map_by_name")},
}

__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())

#: the module paths of the flat layout, which docs, scenario files (``module:Class`` estimator specs) and users'
#: scripts may name, and the module that holds their code now (``import`` gives that module itself)
MOVED_MODULES = {f"{__name__}.{old}": f"{__name__}.{new}" for old, new in {
    "filter": "kalman.filter", "predictor": "kalman.predictor", "simulate": "kalman.simulate",
    "noise": "kalman.noise", "report_kf": "report.report_kf", "analyses": "report.analyses",
    "tables": "report.tables", "identified": "identify.identified", "identify_bounds": "identify.bounds",
    "autoregression": "baselines.autoregression", "adaptive": "sea.estimator", "adaptive_forces": "sea.forces",
    "adaptive_spread": "sea.model", "adaptive_second": "sea.identifier", "adaptive_batch": "sea.filter",
    "adaptive_lowfreq": "sea.identifier", "adaptive_report": "sea.estimator", "integrity": "sea.integrity",
    "sea_fit": "sea.likelihood.whittle", "sea_memory": "sea.likelihood.memory",
    "sea_systems": "sea.likelihood.systems"}.items()}
MOVED_MODULES[f"{__name__}.recurrence"] = "shipcast.linear.recurrence"
install_module_aliases(MOVED_MODULES)
