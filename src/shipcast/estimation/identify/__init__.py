"""Models identified from measured data, by module:

``modes``       :func:`identify_modes`: a state-space model of the measured channels by Whittle likelihood;
``identified``  :class:`IdentifiedEstimator` (``identified``): the identified model's Kalman filter, refitted online;
``bounds``      what the identified model's prediction can lose against the optimum (sampling bounds).
"""

from ...lazy import lazy_exports

_LAZY = {**{n: "modes" for n in ("IdentificationError", "IdentifiedModel", "identify_modes", "whittle_nll",
                                 "regular_window")},
         "IdentifiedEstimator": "identified", "ModelFilter": "identified"}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
