"""adaptive-kf's short-crested sea in the filter model (``spreading_s``, opt-in): the params, the model builder
and the spectra of its independent wave inputs (a mixin of :class:`~shipcast.estimation.adaptive.AdaptiveKF`).

A cos-2s sea (D(θ) ∝ cos^{2s}(θ/2) about the mean heading, the truth's spreading) as ``spreading_directions``
Gauss directions of D (:func:`shipcast.models.directions.spreading_quadrature`), each its own long-crested
report model with independent noise, their forces summed into one ship block
(:func:`~shipcast.estimation.sea_systems.sum_directions`).  What it buys and what it does not is measured in
docs/validation_adaptive.md (*Short-crested sea in the model*).
"""

from __future__ import annotations

import math

from typing import Any, Callable

import numpy as np

from ...models.directions import MAX_DIRECTIONS, spreading_quadrature
from ...statespace import StateSpace
from ..protocol import EstimatorError
from .likelihood.whittle import smear
from .likelihood.systems import sum_directions

__all__ = ["Spreading", "fold_heading", "spread_directions", "spread_model"]

NAME = "adaptive-kf"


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


class Spreading:
    """The ``spreading_s`` / ``spreading_directions`` params, :meth:`_model` and :meth:`_input_spectra`."""

    def _init_spreading(self, p: dict[str, Any], positive: Callable) -> None:
        # a short-crested sea in the model (opt-in): N_d long-crested directions of a cos-2s spreading
        sp, nd = p.pop("spreading_s", None), p.pop("spreading_directions", 3)
        self.spreading_s = None if sp is None else positive("spreading_s", sp, "")
        if isinstance(nd, bool) or not isinstance(nd, int) or not 1 <= nd <= MAX_DIRECTIONS:
            raise EstimatorError(f"estimator {NAME!r}: param spreading_directions must be a whole number 1 .. "
                                 f"{MAX_DIRECTIONS}, got {nd!r}")
        self.spreading_directions = nd
        self._spread = None
        if self.spreading_s is not None and self.second_system:
            raise EstimatorError(f"estimator {NAME!r}: params spreading_s and second_system cannot be combined "
                                 "(one short-crested sea, or a long-crested sea plus a second system)")
        if self.spreading_s is not None and nd > 1:
            self._spread = spread_directions(self.spreading_s, nd)

    def _model(self, wm: float, phi: float, hs: float) -> StateSpace:
        """The filter's model at (ωm, |φ|, Hs): the vessel's long-crested one, or with ``spreading_s`` the sum
        of the spreading quadrature's directions φ + θ_k (each folded into [0, π] by the port/starboard
        mirror, which leaves an independent direction's spectral matrix unchanged, :func:`fold_heading`).
        The lattice search of (ωm, |φ|) always uses the long-crested model: under report physics the spread
        model's likelihood along the mean heading is biased towards head seas (a spread-only MuJoCo sea at
        45° was fitted at 7.5–15° with Hs 2.9–4.6 m for 3.05 m, docs/validation_adaptive.md), so the spread
        model is the design's (and Hs's and the model error's) only."""
        if self._spread is None:
            return self._models.build(wm, phi, hs)
        return spread_model(self._models.build, wm, phi, hs, self._spread, self._lateral)

    def _input_spectra(self, kern, R: np.ndarray, n_wave: int, n_error: int) -> list[np.ndarray]:
        """Smoothed spectra of the responses ``R`` (F, p, n_wave + n_error…): one per wave system (the sum over
        its ``self._n_sea_in`` independent inputs, the directions of a short-crested sea), then one per
        model-error input."""
        g = self._n_sea_in
        return ([smear(kern, R[:, :, j:j + g]) for j in range(0, n_wave, g)]
                + [smear(kern, R[:, :, n_wave + a]) for a in range(n_error)])
