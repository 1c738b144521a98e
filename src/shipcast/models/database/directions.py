"""Directions of a short-crested sea for the filter model: the cos-2s spreading and its quadrature.

The truth draws each wave component's heading from D(θ) ∝ cos^{2s}(θ/2) about the mean heading
(:func:`shipcast.sea.realisation.cos2s_headings`); the directional filter model replaces D by N_d
directions with weights (:func:`spreading_quadrature`), each its own long-crested sea.  Pure math.
"""

from __future__ import annotations

import math

import numpy as np

from ..fit.fit_report import DatabaseModelError

__all__ = ["DEFAULT_DIRECTIONS", "MAX_DIRECTIONS", "DIRECTION_RULES", "spreading_density", "spreading_quadrature"]

#: the directional model's default number of directions in a short-crested sea (``docs``: the convergence
#: table of :func:`spreading_quadrature` against a fine directional integral, tests/test_s175_run.py)
DEFAULT_DIRECTIONS = 3
MAX_DIRECTIONS = 15
DIRECTION_RULES = ("gauss", "bins")


def spreading_density(theta, s: float) -> np.ndarray:
    """D(θ) = cos^{2s}(θ/2) / ∫ on (−π, π] (θ rad from the mean heading): the truth's cos-2s spreading
    (:func:`shipcast.sea.realisation.cos2s_headings` draws each component's heading from it)."""
    th = np.linspace(-math.pi, math.pi, 4097)
    pdf = np.cos(th / 2.0) ** (2.0 * s)
    norm = float(np.sum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(th)))
    return np.cos(np.asarray(theta, float) / 2.0) ** (2.0 * s) / norm


def spreading_quadrature(n: int, s: float | None, rule: str = "gauss") -> tuple[np.ndarray, np.ndarray]:
    """(θ_i (n,), w_i (n,)): directions (rad from the mean heading) and weights (Σ w = 1) of the cos-2s sea.

    ``rule`` "gauss": the n-point Gauss rule of the weight D(θ) on (−π, π] (Golub–Welsch on the
    same 4097-point grid the truth's inverse-CDF sampling uses; nodes symmetrised, D being even):
    exact for polynomials in θ of degree 2n − 1 against D.  "bins": n equal bins of (−π, π],
    θ_i the bin centre, w_i = ∫_bin D.  n = 1 is θ = 0, w = 1 (the long-crested model) for
    either rule and any ``s`` (also None).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_DIRECTIONS:
        raise DatabaseModelError(f"directions must be an integer 1 .. {MAX_DIRECTIONS}, got {n!r}")
    if rule not in DIRECTION_RULES:
        raise DatabaseModelError(f"direction_rule must be one of {', '.join(DIRECTION_RULES)}, got {rule!r}")
    if n == 1:
        return np.zeros(1), np.ones(1)
    if s is None or not (math.isfinite(s) and s > 0):
        raise DatabaseModelError(f"directions = {n} needs a short-crested sea (cos-2s exponent s > 0), got s = {s!r}")
    th = np.linspace(-math.pi, math.pi, 4097)
    pdf = np.cos(th / 2.0) ** (2.0 * s)
    if rule == "bins":
        edges = np.linspace(-math.pi, math.pi, n + 1)
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(th))])
        cdf /= cdf[-1]
        c = np.interp(edges, th, cdf)
        return 0.5 * (edges[1:] + edges[:-1]), np.diff(c)
    wq = np.full(th.size, th[1] - th[0])
    wq[[0, -1]] *= 0.5
    wq *= pdf
    wq /= wq.sum()
    Q = np.zeros((n + 1, th.size))
    Q[0] = np.sqrt(wq)
    alpha, beta = np.zeros(n), np.zeros(n)
    for k in range(n):  # Lanczos (Stieltjes) on diag(θ) from √w, fully reorthogonalised
        v = th * Q[k]
        alpha[k] = Q[k] @ v
        v -= alpha[k] * Q[k] + (beta[k - 1] * Q[k - 1] if k else 0.0)
        v -= Q[: k + 1].T @ (Q[: k + 1] @ v)
        beta[k] = np.linalg.norm(v)
        Q[k + 1] = v / beta[k]
    x, V = np.linalg.eigh(np.diag(alpha) + np.diag(beta[:-1], 1) + np.diag(beta[:-1], -1))
    w = V[0] ** 2
    x = 0.5 * (x - x[::-1])  # D is even: exact symmetry
    w = 0.5 * (w + w[::-1])
    return x, w / w.sum()
