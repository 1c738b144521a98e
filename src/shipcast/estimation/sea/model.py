"""The sea model of ``adaptive-kf``: the filter's :class:`~shipcast.statespace.StateSpace` at the sea
θ = (ωm, |φ|, Hs, the model-error intensities q, the low-frequency intensities q_lf, a second system), built by
:class:`SeaModel` from the vessel's unit-Hs model through transforms of that model, each a function:

* **spreading** (``spreading_s``, opt-in): :func:`spread_model`, a short-crested sea as Gauss directions;
* **the second wave system** (``second_system``): :func:`~.likelihood.systems.combine_systems` and
  :func:`scale_systems` (each system's inputs scaled by its Hs²);
* **the model error**: :func:`with_model_error`, white force noise of intensity q_d per DOF;
* **the low-frequency states**: :func:`with_low_frequency`, one first-order state per DOF below the wave band.

Spreading: a cos-2s sea (D(θ) ∝ cos^{2s}(θ/2) about the mean heading, the truth's spreading) as ``spreading_directions``
Gauss directions of D (:func:`shipcast.models.directions.spreading_quadrature`), each its own long-crested
report model with independent noise, their forces summed into one ship block
(:func:`~shipcast.estimation.sea.likelihood.systems.sum_directions`).  What it buys and what it does not is measured in
notes/validation_adaptive.md (*Short-crested sea in the model*).
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

import scipy.linalg as sla

from ...models.database.directions import spreading_quadrature
from ...linear.statespace import StateSpace
from .forces import AdaptiveModels
from .likelihood.systems import combine_systems, sum_directions
from .likelihood.whittle import model_error_inputs, smear

__all__ = ["SeaModel", "SeaTheta", "fold_heading", "spread_directions", "spread_model", "scale_systems",
           "with_model_error", "with_low_frequency"]


def fold_heading(phi: float, lateral: bool = True) -> float:
    """|φ| folded into [0, π] (report φ, rad): port and starboard seas give the same motion statistics.  For
    the lateral group (``lateral``) kept 2° from head and following seas, where its forces vanish (∝ sin φ)
    and its force filters degenerate."""
    a = abs(float(phi)) % (2 * math.pi)
    a = 2 * math.pi - a if a > math.pi else a
    if lateral:
        a = min(max(a, math.radians(2.0)), math.pi - math.radians(2.0))
    return a


def spread_directions(s: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(θ (n,), w (n,)): the n Gauss directions of the cos-2s spreading ``s`` about the mean heading and their
    weights, the central direction first (:func:`sum_directions` keeps its ship block)."""
    th, w = spreading_quadrature(n, s, "gauss")
    order = np.argsort(np.abs(th), kind="stable")
    return th[order], w[order]


def spread_model(build: Callable[[float, float, float], StateSpace], wm: float, phi: float, hs: float,
                 directions: tuple[np.ndarray, np.ndarray], lateral: bool = True) -> StateSpace:
    """The short-crested model at (ωm, mean |φ|, Hs): ``build(wm, phi, hs)`` at each direction φ + θ_k (folded,
    :func:`fold_heading`, which leaves an independent direction's spectral matrix unchanged: the lateral
    motions all change sign under the mirror), summed by :func:`sum_directions` with the weights."""
    th, w = directions
    return sum_directions([build(wm, fold_heading(phi + t, lateral), hs) for t in th], w)


def scale_systems(unit: StateSpace, hs: Sequence[float], sizes: Sequence[int]) -> StateSpace:
    """``unit`` (unit-Hs wave systems, their inputs in order: ``sizes[j]`` inputs for system j) with system j's
    noise intensity multiplied by Hs_j² (``hs`` m): the sea's intensity scales with Hs²."""
    blocks, r0 = [], 0
    for h, r in zip(hs, sizes):
        blocks.append(unit.W[r0:r0 + r, r0:r0 + r] * h * h)
        r0 += r
    W = blocks[0] if len(blocks) == 1 else sla.block_diag(*blocks)
    return StateSpace(A=unit.A, G=unit.G, W=W, C=unit.C, state_names=unit.state_names, output_names=unit.output_names,
                      output_units=unit.output_units, group=unit.group, blocks=unit.blocks, meta=unit.meta)


def with_model_error(model: StateSpace, dofs: Sequence[str], q: np.ndarray) -> StateSpace:
    """``model`` with a white model-error force noise on each DOF of ``dofs``, of intensity q_d ≥ 0
    (:func:`~.likelihood.whittle.model_error_inputs`: where a force would enter), as extra inputs."""
    E = model_error_inputs(model, dofs)
    return StateSpace(A=model.A, G=np.hstack([model.G, E]), W=sla.block_diag(model.W, np.diag(np.maximum(q, 0.0))),
                      C=model.C, state_names=model.state_names, output_names=model.output_names,
                      output_units=model.output_units, group=model.group, blocks=model.blocks, meta=model.meta)


def with_low_frequency(model: StateSpace, dofs: Sequence[str], corner_rad_s: float, q_lf: np.ndarray) -> StateSpace:
    """``model`` with one first-order state lf.<dof> per DOF of ``dofs`` (ẋ = −a x + w, a = ``corner_rad_s``, w of
    intensity q_lf ≥ 0, added to the DOF's output): the drift below the wave band.  With q_lf = 0 the state stays
    zero and the filter is the model's own."""
    n, r, m = model.n_states, model.G.shape[1], len(dofs)
    A = sla.block_diag(model.A, -corner_rad_s * np.eye(m))
    G = np.zeros((n + m, r + m))
    G[:n, :r] = model.G
    G[n:, r:] = np.eye(m)
    C = np.hstack([model.C, np.zeros((model.C.shape[0], m))])
    for j, dof in enumerate(dofs):
        C[model.output_index(dof), n + j] = 1.0
    blocks = dict(model.blocks)
    if m:
        blocks["low_frequency"] = slice(n, n + m)
    return StateSpace(A=A, G=G, W=sla.block_diag(model.W, np.diag(q_lf)), C=C,
                      state_names=tuple(model.state_names) + tuple(f"lf.{d}" for d in dofs),
                      output_names=model.output_names, output_units=model.output_units, group=model.group,
                      blocks=blocks, meta=model.meta)


@dataclass(frozen=True, eq=False)
class SeaTheta:
    """A point of the sea model: ``wm`` rad/s, ``phi`` |φ| rad (report convention), ``hs`` m; ``q`` (d,) the
    model-error force intensities per DOF; ``q_lf`` (n_lf,) the low-frequency states' intensities; ``sec`` the
    second wave system (ωm₂ rad/s, |φ₂| rad, Hs₂ m, its lattice node i₂, k₂) or None."""

    wm: float
    phi: float
    hs: float
    q: np.ndarray
    q_lf: np.ndarray
    sec: tuple | None = None


class SeaModel:
    """Builds the filter's models of ``adaptive-kf`` from θ (:class:`SeaTheta`).

    ``models`` the vessel's unit-Hs builder (:class:`~.forces.AdaptiveModels`); ``error_dofs`` the DOFs with a
    model-error force; ``lf_dofs`` and ``lf_corner_rad_s`` the low-frequency states; ``spread`` the spreading's
    (directions, weights) or None (long-crested); ``lateral`` whether headings fold away from 0 and π
    (:func:`fold_heading`); ``n_sea_in`` the wave inputs of one system (the directions of a short-crested sea)."""

    def __init__(self, models: AdaptiveModels, *, error_dofs: Sequence[str], lf_dofs: Sequence[str],
                 lf_corner_rad_s: float, spread: tuple[np.ndarray, np.ndarray] | None, lateral: bool):
        self.models = models
        self.error_dofs = tuple(error_dofs)
        self.lf_dofs = tuple(lf_dofs)
        self.lf_corner_rad_s = float(lf_corner_rad_s)
        self.spread = spread
        self.lateral = bool(lateral)
        self.n_sea_in: int | None = None  # set by :meth:`probe`
        self._pair: tuple | None = None  # ((primary point, secondary point), the two-system unit model)

    def probe(self, wm: float, phi: float) -> StateSpace:
        """:meth:`unit` at (ωm rad/s, |φ| rad), which also fixes :attr:`n_sea_in` (call it once, first)."""
        model = self.unit(wm, phi)
        self.n_sea_in = model.G.shape[1]
        return model

    def unit(self, wm: float, phi: float) -> StateSpace:
        """The unit-Hs model at (ωm rad/s, |φ| rad): the vessel's long-crested one, or with a spreading the sum of
        its directions φ + θ_k (:func:`spread_model`).  The lattice search of (ωm, |φ|) always uses the
        long-crested model: under report physics the spread model's likelihood along the mean heading is biased
        towards head seas (a spread-only MuJoCo sea at 45° was fitted at 7.5–15° with Hs 2.9–4.6 m for 3.05 m,
        notes/validation_adaptive.md), so the spread model is the design's (and Hs's and the model error's) only."""
        if self.spread is None:
            return self.models.build(wm, phi, 1.0)
        return spread_model(self.models.build, wm, phi, 1.0, self.spread, self.lateral)

    def two_system_unit(self, wm: float, phi: float, unit: StateSpace, sec_point: tuple) -> StateSpace:
        """The unit-Hs model of two systems: ``unit`` (the primary at (ωm, |φ|)) and the secondary at
        ``sec_point`` = (ωm₂, |φ₂|), cached for the last pair."""
        key = (wm, phi, float(sec_point[0]), float(sec_point[1]))
        if self._pair is None or self._pair[0] != key:
            self._pair = (key, combine_systems(unit, self.unit(float(sec_point[0]), float(sec_point[1]))))
        return self._pair[1]

    def filter_model(self, theta: SeaTheta, unit: StateSpace | None = None) -> StateSpace:
        """The filter's model at θ: the unit model (``unit``, else :meth:`unit` at θ's point), with the second
        system, scaled by Hs², with the model-error inputs and the low-frequency states; ``meta`` gains ``hs``,
        ``model_error_q`` and ``low_frequency_q``."""
        base = self.unit(theta.wm, theta.phi) if unit is None else unit
        if theta.sec is None:
            sea = scale_systems(base, [theta.hs], [base.G.shape[1]])
        else:
            r1 = base.G.shape[1]
            base = self.two_system_unit(theta.wm, theta.phi, base, theta.sec[:2])
            sea = scale_systems(base, [theta.hs, theta.sec[2]], [r1, base.G.shape[1] - r1])
        q_lf = np.maximum(np.asarray(theta.q_lf, dtype=float), 0.0)
        m = with_low_frequency(with_model_error(sea, self.error_dofs, theta.q), self.lf_dofs, self.lf_corner_rad_s,
                               q_lf)
        meta = {**dict(base.meta), "hs": theta.hs, "model_error_q": [float(v) for v in theta.q],
                "low_frequency_q": [float(v) for v in q_lf]}
        return StateSpace(A=m.A, G=m.G, W=m.W, C=m.C, state_names=m.state_names, output_names=m.output_names,
                          output_units=m.output_units, group=m.group, blocks=m.blocks, meta=meta)

    def input_spectra(self, kern, R: np.ndarray, n_wave: int, n_error: int) -> list[np.ndarray]:
        """Smoothed spectra of the responses ``R`` (F, p, n_wave + n_error…): one per wave system (the sum over
        its independent inputs, the directions of a short-crested sea), then one per model-error input."""
        g = self.n_sea_in
        return ([smear(kern, R[:, :, j:j + g]) for j in range(0, n_wave, g)]
                + [smear(kern, R[:, :, n_wave + a]) for a in range(n_error)])
