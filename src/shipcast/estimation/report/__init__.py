"""The report's estimator and analyses (chapters 4–5), by module:

``report_kf``  :class:`ReportKF`, the report's fixed filter and predictor as a protocol estimator (``report-kf``);
``analyses``   prediction-error curves (Figs 5.6–5.15, eqs 79–100) and the filter sensitivity (Table 4.3);
``tables``     the report's tables recomputed (registered with :mod:`shipcast.report_tables`).
"""

from ...lazy import lazy_exports

_LAZY = {"ReportKF": "report_kf",
         **{n: "analyses" for n in ("PredictionCurve", "ReducedModel", "SensitivityResult", "discrete_filter_sensitivity",
                                    "filter_sensitivity", "horizon_at", "mismatch_prediction_curve",
                                    "prediction_error_curve", "reduced_prediction_curve", "reduced_state_model",
                                    "state_map_by_name")}}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
