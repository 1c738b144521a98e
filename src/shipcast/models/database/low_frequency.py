"""Low-frequency (slow-drift) states beside a wave-frequency filter model: the DP observer's split of a
horizontal motion into its wave-frequency part and a slow part.

A ship held by a mooring or DP system (:mod:`shipcast.hydro.external.station_keeping`) still moves slowly in surge,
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
horizons, nearly a random walk over them.

Heave has no station keeping but the same kind of slow part: in an oblique sea the truth's roll times its
sway force and sway velocity (the body-axis wave force turned by the roll angle, the rigid body's v·p) give a
difference-frequency heave, a set-down that follows the wave groups.  The supply vessel in JONSWAP Hs 3 m at
φ 60°: 0.013 m mean and 0.017 m slow standard deviation, 0.97-0.98 correlated with v·p and φ·F_sway, its
share of the truth-minus-linear heave growing as Hs (1.8, 3.7, 8.9 % of the heave at Hs 1.5, 3, 6 m);
head seas, without roll, ~0.  Its slow state has the correlation time of the wave groups, not of a station
keeping (``tau_s`` per DOF).  Pure math.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ...linear.statespace import StateSpace
from ...units import check_number

__all__ = ["with_low_frequency_states", "LowFrequencyError"]


class LowFrequencyError(ValueError):
    """A low-frequency state that cannot be added; names the parameter and value."""


def with_low_frequency_states(model: StateSpace, *, sigma: Mapping[str, float],
                              tau_s: float | Mapping[str, float]) -> StateSpace:
    """``model`` with one slow state ``lf.<dof>`` per entry of ``sigma`` (dof → stationary σ, m or rad) of
    correlation time ``tau_s`` (s; one for all, or dof → s) (module docstring).  A DOF the model has no
    position output for is skipped.  States, noise inputs and their intensities are appended; the model's own
    are unchanged."""
    dofs = [d for d in sigma if d in model.output_names]
    taus = {d: (tau_s[d] if isinstance(tau_s, Mapping) else tau_s) for d in dofs}
    if not isinstance(tau_s, Mapping):
        check_number(tau_s, name="tau_s", kind="positive", unit="s", error=LowFrequencyError)
    for d in dofs:
        check_number(sigma[d], name=f"sigma[{d!r}] (a standard deviation)", kind="positive", unit="m or rad",
                     error=LowFrequencyError)
        check_number(taus[d], name=f"tau_s[{d!r}]", kind="positive", unit="s", error=LowFrequencyError)
    if not dofs:
        return model
    n, q, m = model.n_states, model.G.shape[1], len(dofs)
    A = np.zeros((n + m, n + m))
    A[:n, :n] = model.A
    A[n:, n:] = -np.diag([1.0 / taus[d] for d in dofs])
    G = np.zeros((n + m, q + m))
    G[:n, :q] = model.G
    G[n:, q:] = np.eye(m)
    W = np.zeros((q + m, q + m))
    W[:q, :q] = model.W
    W[q:, q:] = np.diag([2.0 * float(sigma[d]) ** 2 / taus[d] for d in dofs])
    C = np.zeros((model.C.shape[0], n + m))
    C[:, :n] = model.C
    names = list(model.output_names)
    for j, d in enumerate(dofs):
        for suffix, coef in (("", 1.0), (".vel", -1.0 / taus[d]), (".acc", 1.0 / taus[d] ** 2)):
            if d + suffix in names:
                C[names.index(d + suffix), n + j] = coef
    blocks = dict(model.blocks)
    blocks["low-frequency"] = slice(n, n + m)
    meta = dict(model.meta)
    meta["low_frequency"] = {"tau_s": float(tau_s) if not isinstance(tau_s, Mapping) else
                             {d: float(taus[d]) for d in dofs}, "sigma": {d: float(sigma[d]) for d in dofs}}
    out = StateSpace(A=A, G=G, W=W, C=C, state_names=tuple(model.state_names) + tuple(f"lf.{d}" for d in dofs),
                     output_names=model.output_names, output_units=model.output_units, group=model.group,
                     blocks=blocks, meta=meta)
    if hasattr(model, "_force_fits"):  # the database model's fits ride along (models.database_model.force_fits)
        object.__setattr__(out, "_force_fits", model._force_fits)
    return out
