"""``adaptive-kf``: the Kalman filter that learns the sea, by module (:mod:`.estimator` describes the method).

``estimator``   :class:`AdaptiveKF`, the coordinator of the parts below (the protocol estimator);
``forces``      the wave-force models the filter's models are built with (the report's, or fitted force filters);
``model``       the filter's model at (ωm, |φ|, Hs): spreading of a short-crested sea;
``filter``      the batch path over a record;
``integrity``   the integrity monitor (the windowed NIS test);
``likelihood``  the Whittle likelihood of the sea: the lattice, the stored windows, two systems.
"""

from ..lazy import lazy_exports

_LAZY = {"AdaptiveKF": "estimator", "DEFAULT_GUESS": "estimator", "make_adaptive_kf": "estimator",
         "IntegrityMonitor": "integrity"}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
