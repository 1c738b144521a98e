"""Model-consistent sampled data: x_k = Φ x_{k−1} + w_k, z_k = D H x_k + v_k (exact discretisation).

This is the linear model simulated from itself (what the Monte Carlo tests of the filter
and the bench's "model-consistent" scenarios need); the physics truth lives in ``shipcast.truth``.
:func:`simulate_piecewise` is the same for a sea that changes in time: a sequence of models (one per
block of samples, e.g. the report's model at the sea of each 10-s block of a ramp) simulated as one
time-varying linear system, exactly discretised block by block, the state carried across the switches.
Randomness only from the passed-in generator; the recursion is vectorised
(:func:`~shipcast.recurrence.linear_recurrence`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...linear.statespace import StateSpace
from ...units import check_number
from .core import EstimationError
from .design import _check_dt, _measured_names, _noise_intensity, _per_channel
from ...linear.recurrence import linear_recurrence

__all__ = ["SampledRecord", "simulate_sampled", "simulate_piecewise"]


@dataclass(frozen=True, eq=False)
class SampledRecord:
    """``t`` (N,) s; ``x`` (N, n) true states; ``y`` (N, k) noise-free outputs of the model (all of them, in
    ``output_names`` order — "eta" and the forces first for the report's models); ``z`` (N, p) measurements
    of ``measured`` (with calibration and noise).

    Index by name rather than by column: ``rec["roll"]`` is the true roll (N,), ``rec.truth(["sway", "roll"])``
    (N, 2) several outputs, ``rec.measurement("roll")`` the measured roll."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    measured: tuple[str, ...]
    output_names: tuple[str, ...] = ()

    def truth(self, names: Sequence[str]) -> np.ndarray:
        """(N, len(names)) noise-free outputs by name."""
        idx = []
        for nm in names:
            if nm not in self.output_names:
                raise EstimationError(f"no output {nm!r} in this record; outputs: {', '.join(self.output_names)}")
            idx.append(self.output_names.index(nm))
        return self.y[:, idx]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.truth([name])[:, 0]

    def measurement(self, name: str) -> np.ndarray:
        """(N,) the measurement of channel ``name``."""
        if name not in self.measured:
            raise EstimationError(f"channel {name!r} was not measured; measured: {', '.join(self.measured)}")
        return self.z[:, self.measured.index(name)]


def _psd_sqrt(Q: np.ndarray) -> np.ndarray:
    """L with L Lᵀ = Q for a positive semi-definite Q (Qd is singular when few states are driven)."""
    w, U = np.linalg.eigh(0.5 * (Q + Q.T))
    return U * np.sqrt(np.clip(w, 0.0, None))[None, :]


def _draws(model: StateSpace, x0, rng: np.random.Generator, n_steps: int, n_meas: int):
    """The initial state (drawn from the stationary covariance when ``x0`` is None, else checked), the
    process draws (n_steps − 1, n) and the measurement draws (n_steps, n_meas), in that order from ``rng``."""
    n = model.n_states
    if x0 is None:
        x0 = _psd_sqrt(model.stationary_covariance()) @ rng.standard_normal(n)
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (n,):
        raise EstimationError(f"x0 must have shape ({n},), got {x0.shape}")
    return x0, rng.standard_normal((n_steps - 1, n)), rng.standard_normal((n_steps, n_meas))


def simulate_sampled(model: StateSpace, *, dt: float, n_steps: int, rng: np.random.Generator,
                     measured: Sequence[str], V, calibration=None, x0=None) -> SampledRecord:
    """Simulate the model exactly at sample period ``dt`` (s).

    Parameters
    ----------
    model : StateSpace
    dt : float, s, > 0
    n_steps : int, number of samples N
    rng : numpy Generator (the only source of randomness)
    measured : output names measured
    V : continuous measurement-noise intensity (p, p) / (p,) / {channel: value}, SI; Rd = V/dt
    calibration : sensor gains c (z = c·y + v), default 1
    x0 : (n,) initial state; default a draw from the stationary distribution N(0, X)
    """
    dt = _check_dt(dt)
    if not isinstance(rng, np.random.Generator):
        raise EstimationError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    n_steps = check_number(n_steps, name="n_steps", kind="int", lo=1, error=EstimationError)
    names = _measured_names(model, measured)
    Vm = _noise_intensity(V, names)
    cal = _per_channel("calibration", calibration, names, 1.0)
    n = model.n_states
    Phi, Qd = model.discretize(dt)
    x0, w, v = _draws(model, x0, rng, n_steps, len(names))
    x = np.empty((n_steps, n))
    x[0] = x0
    if n_steps > 1:
        x[1:] = linear_recurrence(F=Phi, B=_psd_sqrt(Qd), u=w, x_init=x0)
    y = x @ model.C.T
    H = model.output_rows(names)
    z = (x @ H.T) * cal[None, :] + v @ np.linalg.cholesky(Vm / dt).T
    return SampledRecord(t=np.arange(n_steps) * dt, x=x, y=y, z=z, measured=names, output_names=model.output_names)


def simulate_piecewise(models: Sequence[StateSpace], *, block_steps: int, dt: float, n_steps: int,
                       rng: np.random.Generator, measured: Sequence[str], V, calibration=None,
                       x0=None) -> SampledRecord:
    """Simulate a piecewise-constant linear system exactly at sample period ``dt`` (s).

    ``models[b]`` holds for samples ``b·block_steps`` … ``(b + 1)·block_steps − 1`` (the last model to the
    end): x_k = Φ_b x_{k−1} + w_k with (Φ_b, Qd_b) the exact discretisation of block b's model, and
    y_k = C_b x_k, z_k = c·H_b x_k + v_k.  The state is carried across each switch, so the motions'
    statistics move to the new block's over the system's own relaxation time (as a ship's would); no
    switch transient is added.  All models must share the state and output names (the report's model
    of one group at different seas does).  Randomness: w (N − 1, n) and v (N, p) are drawn once, in
    that order, so the same seed gives the same bits; ``x0`` defaults to a draw from ``models[0]``'s
    stationary distribution (drawn first).

    Parameters
    ----------
    models : sequence of StateSpace, at least one
    block_steps : int ≥ 1, samples per block
    dt, n_steps, rng, measured, V, calibration, x0 : as :func:`simulate_sampled`
    """
    dt = _check_dt(dt)
    models = list(models)
    if not models:
        raise EstimationError("simulate_piecewise: models must hold at least one model, got none")
    if not isinstance(rng, np.random.Generator):
        raise EstimationError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    block_steps = check_number(block_steps, name="simulate_piecewise: block_steps", kind="int", lo=1,
                               error=EstimationError)
    n_steps = check_number(n_steps, name="n_steps", kind="int", lo=1, error=EstimationError)
    m0 = models[0]
    for b, m in enumerate(models[1:], start=1):
        if tuple(m.state_names) != tuple(m0.state_names) or tuple(m.output_names) != tuple(m0.output_names):
            raise EstimationError(f"simulate_piecewise: models[{b}] has other states or outputs than models[0] "
                                  f"({m.n_states} states, outputs {', '.join(m.output_names)})")
    names = _measured_names(m0, measured)
    Vm = _noise_intensity(V, names)
    cal = _per_channel("calibration", calibration, names, 1.0)
    n = m0.n_states
    x0, w, v = _draws(m0, x0, rng, n_steps, len(names))
    x = np.empty((n_steps, n))
    y = np.empty((n_steps, len(m0.output_names)))
    z = np.empty((n_steps, len(names)))
    x[0] = x0
    n_blocks = -(-n_steps // block_steps)
    for b in range(n_blocks):
        m = models[min(b, len(models) - 1)]
        k0, k1 = b * block_steps, min((b + 1) * block_steps, n_steps)
        Phi, Qd = m.discretize(dt)
        lo = max(k0, 1)  # x_k for k in [lo, k1) from x_{lo-1}; x_0 is given
        if k1 > lo:
            x[lo:k1] = linear_recurrence(F=Phi, B=_psd_sqrt(Qd), u=w[lo - 1:k1 - 1], x_init=x[lo - 1])
        y[k0:k1] = x[k0:k1] @ m.C.T
        z[k0:k1] = x[k0:k1] @ m.output_rows(names).T
    z = z * cal[None, :] + v @ np.linalg.cholesky(Vm / dt).T
    return SampledRecord(t=np.arange(n_steps) * dt, x=x, y=y, z=z, measured=names, output_names=m0.output_names)
