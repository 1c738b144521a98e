"""The Kalman core and the report's filter machinery (chapter 4), by module:

``core``       the pure functions: :func:`kf_predict`, :func:`kf_update` (Joseph form, the one update every filter
               uses), :func:`joseph_covariance`, :func:`nees`, :func:`chi2_mean_band`, :class:`EstimationError`,
               :func:`check_state` and its :class:`FilterStateError` (a state that stopped being finite),
               :func:`prior_after_s` (the gap after which a filter restarts from its prior);
``design``     :func:`design_continuous` (CARE), :func:`design_discrete` (exact discretisation, DARE), :func:`design_filter`;
``run``        :func:`run_filter` over a whole record (time-varying or steady, vectorised steady path);
``filter``     :class:`OnlineKalmanFilter`, the thin stateful filter (``step``);
``predictor``  :class:`Predictor` and the transition matrices Φ(τ);
``simulate``   exact-discretisation records from a model (:func:`simulate_sampled`, :func:`simulate_piecewise`);
``noise``      the report's measurement noise (:func:`report_noise`).

The names of ``core``, ``design`` and ``run`` are importable from here (they were one module); the others are
imported on first use, so that importing the core does not import the predictor's or the simulator's modules.
"""

from ...lazy import lazy_exports
from .core import (PRIOR_DECAYS, EstimationError, FilterMode, FilterStateError, UpdateResult, check_state,
                   chi2_mean_band, joseph_covariance, kf_predict, kf_update, nees, prior_after_s)
from .design import (ContinuousFilter, DiscreteFilter, care_residual, dare_residual, design_continuous,
                     design_discrete, design_filter)
from .run import FilterRun, run_filter

_LAZY = {"OnlineKalmanFilter": "filter", "Predictor": "predictor", "transition_matrices": "predictor",
         "SampledRecord": "simulate", "simulate_sampled": "simulate", "simulate_piecewise": "simulate",
         "report_noise": "noise"}

__all__ = ["EstimationError", "FilterMode", "FilterStateError", "check_state", "prior_after_s", "PRIOR_DECAYS",
           "UpdateResult", "chi2_mean_band", "joseph_covariance", "kf_predict",
           "kf_update", "nees", "ContinuousFilter", "DiscreteFilter", "care_residual", "dare_residual",
           "design_continuous", "design_discrete", "design_filter", "FilterRun", "run_filter", *_LAZY]


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
