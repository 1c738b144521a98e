"""``adaptive-kf``: the Kalman filter that learns the sea, by part (:mod:`.estimator` describes the method).

``estimator``   :class:`AdaptiveKF`, the protocol estimator: it coordinates the parts below;
``config``      :class:`~.config.AdaptiveConfig`, the frozen, validated parameters;
``model``       :class:`~.model.SeaModel`: the filter's StateSpace from θ, with spreading, the second wave system,
                the model error and the low-frequency states as transforms of the vessel's model;
``forces``      the wave-force models those are built with (the report's, or fitted force filters);
``identifier``  :class:`~.identifier.SeaIdentifier`, ``fit(…) → SeaFit``: the lattice and the memory of windows;
``filter``      :class:`~.filter.SeaFilter`, the one filter (steady or time-varying; ``update`` and ``run``);
``matching``    :class:`~.matching.CovarianceMatcher`, the innovation ratios and the σ factors;
``integrity``   the integrity monitors;
``likelihood``  the Whittle likelihood of the sea: the lattice, the stored windows, two systems.
"""

from ...lazy import lazy_exports

_LAZY = {"AdaptiveKF": "estimator", "DEFAULT_GUESS": "config", "make_adaptive_kf": "estimator",
         "AdaptiveConfig": "config", "SeaModel": "model", "SeaTheta": "model", "SeaIdentifier": "identifier",
         "SeaFit": "identifier", "SeaFilter": "filter", "SteadyDesign": "filter", "CovarianceMatcher": "matching",
         "IntegrityMonitor": "integrity", "SeaIntegrity": "integrity"}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
