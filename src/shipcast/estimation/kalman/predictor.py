"""The state-space predictor of report chapter 5.

x_p(t+τ) = e^{Aτ} x̂(t)                               (eqs 76–78)
P(τ) = X − e^{Aτ} (X − P0) e^{Aᵀτ}                    (closed-form solution of eq 79)

with X the stationary covariance (A X + X Aᵀ + G W Gᵀ = 0): P0 = 0 is perfect state
knowledge (eq 80a), P0 = the filter's error covariance uses the Kalman estimate (eq 80b).
C Φ(τ) = C e^{Aτ} is computed once per horizon on the grid (Φ itself only when asked for).
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ...linear.statespace import StateSpace
from .core import EstimationError

LOG = logging.getLogger(__name__)

__all__ = ["Predictor", "output_transition_rows", "transition_matrices"]


#: restart the power recurrence from scipy's expm every this many steps of Δ, so that the product's
#: round-off cannot accumulate over hundreds of steps
_BLOCK = 32
#: a power plan walks at most this many steps of Δ per horizon asked for (plus one block); beyond that
#: (horizons far apart on a fine common step) one batched expm is cheaper
_MAX_STEPS_PER_HORIZON = 8


def _power_plan(tau: np.ndarray) -> tuple[float, np.ndarray] | None:
    """(Δ, m) with τ = m Δ to round-off for integers m ≥ 0, when the grid is a union of uniform grids on a
    common step Δ (the smallest positive spacing or a small fraction of it: a prediction fan, or the testbench's curve grid ∪ scored
    horizons ∪ deck lags, all whole numbers of samples), it has more than ``_BLOCK`` horizons and walking
    0 … max(m) is cheap; else None (one batched expm)."""
    n_h = tau.size
    if n_h <= _BLOCK:
        return None
    u = np.unique(tau)
    gaps = np.diff(u)
    if gaps.size == 0 or not gaps[0] > 0:
        return None
    atol = 1e-12 * max(1.0, float(u[-1]))
    for q in range(1, 9):  # the common step may be a fraction of the smallest spacing (0.25-s grid ∪ 2.1 s: 0.05 s)
        d = float(gaps.min()) / q
        m = np.rint(tau / d)
        if np.allclose(m * d, tau, rtol=0.0, atol=atol):
            if m.max() > _MAX_STEPS_PER_HORIZON * n_h + _BLOCK:
                return None
            # Δ from the longest horizon, not from a difference of two (which loses ~1e-15 relative, walked up
            # to 32 times and amplified by ‖A‖τ): 0.1 × 600 = 60.0 gives back 0.1 exactly
            return float(u[-1]) / m.max(), m.astype(np.int64)
    return None


def _walk(A: np.ndarray, L: np.ndarray, d: float, m: np.ndarray) -> np.ndarray:
    """L e^{A m_i Δ} for every i, shape (n_h, *L.shape): powers of e^{AΔ} applied from the left factor ``L``
    (k, n) (the identity for whole transition matrices, output rows for a predictor), restarted from
    ``L expm(A jΔ)`` at every multiple j of ``_BLOCK`` up to max(m).

    Hand-written rather than n_h calls of scipy's expm for speed: a k × n row block times e^{AΔ} per step
    costs k n² against ~n³ for one expm; docs/validation_vessel.md, "Speed", has the benchmark."""
    m_max = int(m.max())
    step = sla.expm(A * d)
    starts = np.arange(0, m_max + 1, _BLOCK)
    start_rows = L[None] @ sla.expm((starts * d)[:, None, None] * A[None, :, :])  # (n_s, k, n)
    walked = np.empty((m_max + 1,) + L.shape)
    walked[starts] = start_rows
    for j in range(1, _BLOCK):
        idx = starts + j
        idx = idx[idx <= m_max]
        if idx.size == 0:
            break
        walked[idx] = walked[idx - 1] @ step
    return walked[m]


def transition_matrices(A: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """e^{Aτ} for every τ of the grid, shape (n_h, n, n).

    A grid of more than 32 horizons that is a union of uniform grids on a common step Δ (``_power_plan``:
    a prediction fan 0, Δ, 2Δ, …, or a curve grid with scored horizons and deck lags added, all whole
    numbers of samples) is built as powers e^{AΔ}ᵏ in blocks that restart from scipy's expm every 32
    steps, so the product's round-off cannot accumulate: equal to expm per τ within 1e-12 relative
    (tests/test_estimation_predictor.py).  Any other grid is one batched scipy expm.
    """
    tau = np.asarray(tau, dtype=float).reshape(-1)
    plan = _power_plan(tau)
    if plan is not None:
        return _walk(A, np.eye(A.shape[0]), *plan)
    return sla.expm(tau[:, None, None] * A[None, :, :])  # scipy's expm is batched over leading axes


def output_transition_rows(A: np.ndarray, C: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """C e^{Aτ} for every τ of the grid, shape (n_h, k, n), for output rows C (k, n).

    What a predictor needs (the mean C e^{Aτ} x̂ and the output covariance C P(τ) Cᵀ use only these rows):
    on a ``_power_plan`` grid the k rows are walked by e^{AΔ} (k n² a step instead of n³), so the full
    (n_h, n, n) transition matrices are never formed; else C times one batched expm.
    """
    tau = np.asarray(tau, dtype=float).reshape(-1)
    C = np.asarray(C, dtype=float)
    plan = _power_plan(tau)
    if plan is not None:
        return _walk(A, C, *plan)
    return np.einsum("kn,hnm->hkm", C, sla.expm(tau[:, None, None] * A[None, :, :]))


def _check_tau(tau) -> np.ndarray:
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    if tau.ndim != 1 or tau.size == 0:
        raise EstimationError(f"tau must be a non-empty 1-D grid of horizons in s, got shape {tau.shape}")
    if not np.all(np.isfinite(tau)) or np.any(tau < 0):
        raise EstimationError(f"tau must be finite horizons >= 0 s, got min {np.nanmin(tau)!r}")
    return tau


class Predictor:
    """Predict named outputs (or extra output rows, e.g. a deck point) on a horizon grid.

    Parameters
    ----------
    model : StateSpace
        The prediction model (A, and its stationary covariance X for the error bars).
    tau : (n_h,) array
        Horizons in s, ≥ 0.
    outputs : sequence of str, optional
        Model outputs to predict (default: all).
    C_extra : (k_extra, n) array, optional
        Further output rows (e.g. from ``shipcast.models.deck_point_outputs``), named by ``extra_names``.
    """

    def __init__(self, model: StateSpace, *, tau, outputs: Sequence[str] | None = None,
                 C_extra=None, extra_names: Sequence[str] = ()):
        if not isinstance(model, StateSpace):
            raise EstimationError(f"model must be a StateSpace, got {type(model).__name__}")
        self.model = model
        self.tau = _check_tau(tau)
        names = tuple(model.output_names if outputs is None else outputs)
        C = model.output_rows(names) if names else np.empty((0, model.n_states))
        if C_extra is not None:
            C_extra = np.atleast_2d(np.asarray(C_extra, dtype=float))
            if C_extra.shape[1] != model.n_states or C_extra.shape[0] != len(extra_names):
                raise EstimationError(f"C_extra must be (len(extra_names)={len(extra_names)}, {model.n_states}), "
                                      f"got {C_extra.shape}")
            C = np.vstack([C, C_extra])
            names = names + tuple(extra_names)
        if not names:
            raise EstimationError("the predictor needs at least one output")
        self.output_names = names
        self.C = C
        self.CPhi = output_transition_rows(model.A, C, self.tau)  # (n_h, k, n)
        self._Phi = None
        self._X = model.stationary_covariance()

    @property
    def Phi(self) -> np.ndarray:
        """Transition matrices e^{Aτ} (n_h, n, n), formed on first use (only ``state_covariance`` needs them)."""
        if self._Phi is None:
            self._Phi = transition_matrices(self.model.A, self.tau)
        return self._Phi

    @property
    def X(self) -> np.ndarray:
        """Stationary state covariance (n, n)."""
        return self._X

    def rms(self) -> np.ndarray:
        """Stationary RMS of each predicted output (k,), SI."""
        return np.sqrt(np.maximum(np.einsum("kn,nm,km->k", self.C, self._X, self.C), 0.0))

    def predict(self, x_hat) -> np.ndarray:
        """Predicted outputs C e^{Aτ} x̂: x_hat (N, n) → (N, n_h, k); (n,) → (n_h, k)."""
        x_hat = np.asarray(x_hat, dtype=float)
        if x_hat.shape[-1] != self.model.n_states or x_hat.ndim > 2:
            raise EstimationError(f"x_hat must be (n,) or (N, n) with n={self.model.n_states}, got {x_hat.shape}")
        if x_hat.ndim == 1:
            return self.CPhi @ x_hat
        return np.einsum("hkn,Nn->Nhk", self.CPhi, x_hat)

    def state_covariance(self, P0=None) -> np.ndarray:
        """P(τ) = X − Φ(τ)(X − P0)Φ(τ)ᵀ, (n_h, n, n)."""
        n = self.model.n_states
        P0 = np.zeros((n, n)) if P0 is None else np.asarray(P0, dtype=float)
        if P0.shape != (n, n):
            raise EstimationError(f"P0 must be ({n}, {n}), got {P0.shape}")
        D = self._X - P0
        return self._X[None] - self.Phi @ D @ np.transpose(self.Phi, (0, 2, 1))

    def covariance(self, P0=None) -> np.ndarray:
        """Output prediction-error covariance C P(τ) Cᵀ, (n_h, k, k)."""
        n = self.model.n_states
        P0 = np.zeros((n, n)) if P0 is None else np.asarray(P0, dtype=float)
        if P0.shape != (n, n):
            raise EstimationError(f"P0 must be ({n}, {n}), got {P0.shape}")
        CXC = self.C @ self._X @ self.C.T
        CPhiD = self.CPhi @ (self._X - P0)
        return CXC[None] - CPhiD @ np.transpose(self.CPhi, (0, 2, 1))

    def sigma(self, P0=None) -> np.ndarray:
        """RMS prediction error of each output at each horizon, (n_h, k), SI."""
        return np.sqrt(np.maximum(np.diagonal(self.covariance(P0), axis1=1, axis2=2), 0.0))
