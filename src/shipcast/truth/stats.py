"""Sampling statistics of RMS estimates from a linear model's autocovariance (no mujoco here).

For a zero-mean stationary Gaussian output y with autocovariance R(τ) the time-average
s² = (1/T)∫₀ᵀ y² dt has, for T much longer than the correlation time,

    Var(s²) ≈ (2/T) ∫_{−∞}^{∞} R(τ)² dτ = (4/T) ∫₀^∞ R(τ)² dτ,

so the relative standard deviation of the RMS estimate s is

    σ_rel = ½ √Var(s²) / σ² = √( ∫₀^∞ R(τ)² dτ / T ) / σ².

With R(τ) = c e^{Aτ} X cᵀ (X the stationary covariance), ∫₀^∞ R² dτ = c Y cᵀ where
A Y + Y Aᵀ + (X cᵀ)(X cᵀ)ᵀ = 0 (a Lyapunov equation, scipy).  T_int = ∫₀^∞ R²/σ⁴ dτ is the
"integrated autocorrelation time" of y²/2: σ_rel = √(T_int / T).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ..units import check_number

__all__ = ["rms_sampling_sigma", "correlation_time"]


def correlation_time(model, name: str) -> float:
    """T_int = ∫₀^∞ R(τ)² dτ / σ⁴ (s) of output ``name`` of a stable StateSpace ``model``."""
    X = model.stationary_covariance()
    c = model.C[model.output_index(name)]
    v = X @ c
    Y = scipy.linalg.solve_continuous_lyapunov(model.A, -np.outer(v, v))
    var = float(c @ X @ c)
    return float(c @ Y @ c) / var**2


def rms_sampling_sigma(model, name: str, duration: float) -> float:
    """Relative standard deviation of the RMS of output ``name`` estimated over ``duration`` s of record."""
    check_number(duration, name="duration", kind="positive", unit="s")
    return math.sqrt(correlation_time(model, name) / duration)
