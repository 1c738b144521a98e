"""The reference estimators any other is compared with, by module:

``estimators``      ``ar`` (:class:`ARPredictor`), ``persistence`` (:class:`PersistenceEstimator`), ``zero``
                    (:class:`ZeroEstimator`);
``autoregression``  the AR fit and its forecasts (:func:`fit_ar`, :func:`forecast_rows`).
"""

from ...lazy import lazy_exports

_LAZY = {**{n: "estimators" for n in ("ARPredictor", "PersistenceEstimator", "ZeroEstimator")},
         **{n: "autoregression" for n in ("ARFit", "select_order", "information_criteria", "fit_ar", "forecast_rows",
                                          "CRITERIA", "TRENDS")}}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
