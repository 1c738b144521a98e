"""The state-space predictor of report chapter 5.

x_p(t+τ) = e^{Aτ} x̂(t)                               (eqs 76–78)
P(τ) = X − e^{Aτ} (X − P0) e^{Aᵀτ}                    (closed-form solution of eq 79)

with X the stationary covariance (A X + X Aᵀ + G W Gᵀ = 0): P0 = 0 is perfect state
knowledge (eq 80a), P0 = the filter's error covariance uses the Kalman estimate (eq 80b).
Φ(τ) = e^{Aτ} is computed once per horizon on the grid.
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..statespace import StateSpace
from .kalman import EstimationError

LOG = logging.getLogger(__name__)

__all__ = ["Predictor", "transition_matrices"]


def transition_matrices(A: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """e^{Aτ} for every τ of the grid, shape (n_h, n, n).

    A uniform grid 0, Δ, 2Δ, … of more than 32 horizons (a prediction fan) is built as powers
    e^{AΔ}ᵏ in blocks that restart from scipy's expm every 32 steps, so the product's round-off
    cannot accumulate over hundreds of steps: 601 horizons of the 16-state sway-roll-yaw model
    take 10–30× less time than one batched expm of all 601 (1.3 ms against 13.8 ms, best of three on the shared dev machine),
    equal to it within 1e-13 relative (tests/test_estimation_predictor.py).
    Any other grid is one batched scipy expm.
    """
    tau = np.asarray(tau, dtype=float).reshape(-1)
    n_h = tau.size
    if n_h > 32 and tau[0] == 0.0:
        d = tau[1] - tau[0]
        if d > 0 and np.allclose(np.diff(tau), d, rtol=1e-12, atol=0.0) and np.allclose(tau, np.arange(n_h) * d,
                                                                                       rtol=1e-12, atol=1e-15):
            step = sla.expm(A * d)
            starts = np.arange(0, n_h, 32)
            out = np.empty((n_h, A.shape[0], A.shape[0]))
            out[starts] = sla.expm(tau[starts, None, None] * A[None, :, :])
            for k in range(1, 32):
                idx = starts + k
                idx = idx[idx < n_h]
                out[idx] = out[idx - 1] @ step
            return out
    return sla.expm(tau[:, None, None] * A[None, :, :])  # scipy's expm is batched over leading axes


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
        self.Phi = transition_matrices(model.A, self.tau)  # (n_h, n, n)
        self.CPhi = np.einsum("kn,hnm->hkm", C, self.Phi)  # (n_h, k, n)
        self._X = model.stationary_covariance()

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
