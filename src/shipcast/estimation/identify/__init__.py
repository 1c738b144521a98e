"""Models identified from measured data, by module:

``arx``           :func:`identify_arx`: a joint ARX model of the measured channels (and exogenous inputs) by ridge least
                  squares, every order from one factorisation, lags and ridge by a held-out forecast score;
``modes``         :func:`identify_modes`: a state-space model of the measured channels by Whittle likelihood;
``model_filter``  the Kalman filters and predictors of either model at any time stamps (gaps as missing data);
``identified``    :class:`IdentifiedEstimator` (``identified``): the identified model's Kalman filter, refitted online;
``bounds``        what the identified model's prediction can lose against the optimum (sampling bounds).
"""

from ...lazy import lazy_exports

_LAZY = {**{n: "modes" for n in ("IdentificationError", "IdentifiedModel", "identify_modes", "whittle_nll",
                                 "regular_window")},
         "ARXModel": "arx", "identify_arx": "arx",
         "IdentifiedEstimator": "identified", "ModelFilter": "model_filter", "ARXFilter": "model_filter"}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
