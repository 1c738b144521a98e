"""Low-frequency (slow-drift) states beside a wave-frequency filter model: the DP observer's split of a
horizontal motion into its wave-frequency part and a slow part.

A ship held by a mooring or DP system (:mod:`shipcast.hydro.station_keeping`) still moves slowly in surge,
sway and yaw: the station keeping's own period (100-200 s) is excited by what a linear wave-frequency
model does not carry (second-order mean and slow-drift forces, the rigid body's nonlinear kinematics, the
start-up transient).  Measured: the S-175 in bow-quartering JONSWAP Hs 5 m on a 150-s station keeping,
sway mean 0.37 m and yaw mean −0.013 rad over 200-1200 s (docs/validation_vessel.md, "Database vessels end
to end").  A filter whose model has zero-mean sway and yaw explains such an offset through its
cross-covariances, which puts a bias on roll (there 0.007 rad against a 0.0017 rad raw roll error).  DP
observers (Fossen's nonlinear passive observer, the DP Kalman filters of Balchen et al.) therefore carry a
slow state per horizontal DOF beside the wave-frequency model; here each is a first-order Gauss-Markov
process

    ẋ_lf = −x_lf / τ + w,   E[w w] = 2 σ² / τ   (stationary variance σ²),

added to the DOF's position output (its ".vel" and ".acc" outputs get the exact −x_lf/τ and x_lf/τ²).
Stable (so the Lyapunov and Riccati solutions of the model exist) and, for τ far above the prediction
horizons, nearly a random walk over them.  Pure math.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ...linear.statespace import StateSpace
from ...units import check_number

__all__ = ["with_low_frequency_states", "LowFrequencyError"]


class LowFrequencyError(ValueError):
    """A low-frequency state that cannot be added; names the parameter and value."""


def with_low_frequency_states(model: StateSpace, *, sigma: Mapping[str, float], tau_s: float) -> StateSpace:
    """``model`` with one slow state ``lf.<dof>`` per entry of ``sigma`` (dof → stationary σ, m or rad) of
    correlation time ``tau_s`` (s) (module docstring).  A DOF the model has no position output for is skipped.
    States, noise inputs and their intensities are appended; the model's own are unchanged."""
    check_number(tau_s, name="tau_s", kind="positive", unit="s", error=LowFrequencyError)
    dofs = [d for d in sigma if d in model.output_names]
    for d in dofs:
        s = sigma[d]
        check_number(s, name=f"sigma[{d!r}] (a standard deviation)", kind="positive", unit="m or rad",
                     error=LowFrequencyError)
    if not dofs:
        return model
    n, q, m = model.n_states, model.G.shape[1], len(dofs)
    A = np.zeros((n + m, n + m))
    A[:n, :n] = model.A
    A[n:, n:] = -np.eye(m) / tau_s
    G = np.zeros((n + m, q + m))
    G[:n, :q] = model.G
    G[n:, q:] = np.eye(m)
    W = np.zeros((q + m, q + m))
    W[:q, :q] = model.W
    W[q:, q:] = np.diag([2.0 * float(sigma[d]) ** 2 / tau_s for d in dofs])
    C = np.zeros((model.C.shape[0], n + m))
    C[:, :n] = model.C
    names = list(model.output_names)
    for j, d in enumerate(dofs):
        for suffix, coef in (("", 1.0), (".vel", -1.0 / tau_s), (".acc", 1.0 / tau_s ** 2)):
            if d + suffix in names:
                C[names.index(d + suffix), n + j] = coef
    blocks = dict(model.blocks)
    blocks["low-frequency"] = slice(n, n + m)
    meta = dict(model.meta)
    meta["low_frequency"] = {"tau_s": float(tau_s), "sigma": {d: float(sigma[d]) for d in dofs}}
    out = StateSpace(A=A, G=G, W=W, C=C, state_names=tuple(model.state_names) + tuple(f"lf.{d}" for d in dofs),
                     output_names=model.output_names, output_units=model.output_units, group=model.group,
                     blocks=blocks, meta=meta)
    if hasattr(model, "_force_fits"):  # the database model's fits ride along (models.database_model.force_fits)
        object.__setattr__(out, "_force_fits", model._force_fits)
    return out
