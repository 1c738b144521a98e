"""The ARX model kept learning: its normal equations accumulated as the samples arrive, refitted from them.

:class:`NormalEquations` holds, for the clock t₀ + kΔ of the model (Δ s the step, t₀ the record's first sample),
the sums over every complete regression row of w wᵀ, w = [1, v_t, v_{t−1}, …, v_{t−P}] ((P + 1) p + 1), on a fixed
reference scale v = (z − c) / s (c, s the first fit's mean and standard deviation: the sums stay well conditioned
whatever the channels' offsets), and each channel's count, Σ v and Σ v² over its finite slots.  Samples are added
in blocks (:meth:`NormalEquations.add`, O(n d²) for n samples); a row whose target or lags hold a missing slot is
left out, as in :func:`~.arx.identify_arx`.  The standardised normal equations of the window seen so far follow in
O(d²): with m, σ the window's mean and standard deviation on the v scale, u = (v − m) / σ is an affine map of w,
so Σ w_u w_uᵀ = A (Σ w wᵀ) Aᵀ (:meth:`NormalEquations.standardised`).  They equal those of a direct fit on the same
samples to round-off (tests/test_estimation_identified_online.py).

:func:`refit_arx` refits at a point s of the refit schedule on every sample before s (an expanding window): the
candidates (λ, lags) are fitted on the normal equations of the samples before the previous schedule point s′ (a
snapshot, kept from that refit), scored on the rolling origins of [s′, s) (forecasts of the score's horizons whose
targets lie before s: causal), weighted by :func:`~.arx.candidate_weights` and refitted on the normal equations to
s.  The cost is O(n d²) for the block's rows, O(C n_o d) for the C candidates' held-out forecasts from n_o ≤
:data:`MAX_ORIGINS` origins (every stride-th of the block's: the batch-means standard error of the weights keeps
their time order) and O(p d³) for the factorisations, whatever the length of the record before it.  Where the
previous point holds too few rows to fit the candidates (the first refit after a short first fit), the caller
fits directly on every past sample, as the first fit does.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .arx import (RIDGES, ARXModel, N_BLOCKS, _holdout, _regression, _solve_orders, candidate_lags, candidate_weights,
                  fit_from_gram)

__all__ = ["NormalEquations", "refit_arx"]

#: the most held-out origins a refit scores (every stride-th beyond): the re-weighting's cost is bounded per refit
MAX_ORIGINS = 400


class NormalEquations:
    """The accumulated normal equations of an ARX regression of ``lags`` P lags (module docstring).

    ``channels`` (p,) and ``inputs`` as in :class:`~.arx.ARXModel`; ``t0_s`` (s) the clock's origin and ``dt_s``
    (s) its step; ``ref_mean`` (p,) and ``ref_scale`` (p,) SI, the fixed reference scale of the sums.
    """

    def __init__(self, *, channels: Sequence[str], inputs: Sequence[str], t0_s: float, dt_s: float, lags: int,
                 ref_mean: np.ndarray, ref_scale: np.ndarray):
        self.channels, self.inputs = tuple(channels), tuple(inputs)
        self.p, self.P = len(self.channels), int(lags)
        self.t0_s, self.dt_s = float(t0_s), float(dt_s)
        self.c = np.asarray(ref_mean, dtype=float).copy()
        self.s = np.asarray(ref_scale, dtype=float).copy()
        d = (self.P + 1) * self.p + 1
        self.M = np.zeros((d, d))
        self.count = np.zeros(self.p)
        self.s1 = np.zeros(self.p)
        self.s2 = np.zeros(self.p)
        self.tail = np.full((self.P, self.p), np.nan)  # the last P slots added (v scale), oldest first
        self.next_slot = 0  # the first slot of the clock not yet added
        self.until_s = self.t0_s  # every sample before this time has been added

    def copy(self) -> "NormalEquations":
        out = object.__new__(NormalEquations)
        out.__dict__.update({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()})
        return out

    def slots(self, t_s: np.ndarray) -> np.ndarray:
        """The clock's slot of each time (s): the nearest, as :func:`~.arx.lag_grid` places samples."""
        return np.rint((np.asarray(t_s, dtype=float) - self.t0_s) / self.dt_s).astype(np.int64)

    def add(self, t_s: np.ndarray, z: np.ndarray, *, until_s: float) -> None:
        """Add the samples ``z`` (n, p) SI at ``t_s`` (n,) s that lie in [``self.until_s``, ``until_s``) (the
        others are ignored), through the slot of the last of them; a sample whose slot was already added (an
        irregular stamp across two blocks) is ignored."""
        t_s = np.asarray(t_s, dtype=float)
        sel = (t_s >= self.until_s) & (t_s < until_s)
        self.until_s = max(self.until_s, float(until_s))
        if not sel.any():
            return
        k = self.slots(t_s[sel])
        v = (np.asarray(z, dtype=float)[sel] - self.c) / self.s
        keep = k >= self.next_slot
        k, v = k[keep], v[keep]
        if k.size == 0:
            return
        n_new = int(k[-1]) + 1 - self.next_slot
        grid = np.full((self.P + n_new, self.p), np.nan)
        grid[:self.P] = self.tail
        grid[self.P + k - self.next_slot] = v
        new = grid[self.P:]
        fin = np.isfinite(new)
        self.count += fin.sum(axis=0)
        self.s1 += np.where(fin, new, 0.0).sum(axis=0)
        self.s2 += np.where(fin, new * new, 0.0).sum(axis=0)
        X, Y, valid = _regression(grid, self.P)  # rows: the new slots' targets
        W = np.hstack([np.ones((int(valid.sum()), 1)), Y[valid], X[valid]])
        self.M += W.T @ W
        self.tail = grid[-self.P:].copy()
        self.next_slot += n_new

    @property
    def n_rows(self) -> int:
        return int(round(self.M[0, 0]))

    def moments(self) -> tuple[np.ndarray, np.ndarray]:
        """(mean, standard deviation) (p,) SI of every finite slot added (the population form, as ``np.nanstd``)."""
        m = self.s1 / self.count
        sd = np.sqrt(np.maximum(self.s2 / self.count - m * m, 0.0))
        return self.c + self.s * m, self.s * sd

    def standardised(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
        """(G = XᵀX (P p, P p), b = XᵀY (P p, p), YᵀY (p, p), rows, mean (p,), scale (p,)) of the rows on the scale
        u = (z − mean) / scale of the window's own moments (:meth:`moments`)."""
        m = self.s1 / self.count
        sd = np.sqrt(np.maximum(self.s2 / self.count - m * m, 0.0))
        d = self.M.shape[0]
        A = np.zeros((d, d))
        A[0, 0] = 1.0
        ms, sds = np.tile(m, self.P + 1), np.tile(sd, self.P + 1)
        A[np.arange(1, d), np.arange(1, d)] = 1.0 / sds
        A[1:, 0] = -ms / sds
        Mu = A @ self.M @ A.T
        p = self.p
        mean, scale = self.moments()
        return Mu[1 + p:, 1 + p:], Mu[1 + p:, 1:1 + p], Mu[1:1 + p, 1:1 + p], self.n_rows, mean, scale


def refit_arx(now: NormalEquations, before: NormalEquations, t_s: np.ndarray, z: np.ndarray, *,
              horizons_s: Sequence[float] = (2.0, 5.0, 10.0), ridge: Sequence[float] = RIDGES, average: bool = True,
              se_rule: float = 1.0, lag_decay: float = 0.0, cross: float = 1.0) -> ARXModel | None:
    """The refit on the samples ``now`` holds (module docstring), its candidates weighted by their held-out score
    on the samples between ``before`` (the snapshot at the previous schedule point) and ``now``: ``t_s`` (n,) s,
    ``z`` (n, p) SI, at least every sample of that block and the P slots before it.  None where the snapshot or
    the block is too short to score the candidates (the caller fits directly then)."""
    p, P = now.p, now.P
    is_input = np.array([c in now.inputs for c in now.channels])
    outputs = np.flatnonzero(~is_input)
    steps = np.unique(np.maximum(1, np.rint(np.asarray(horizons_s, dtype=float) / now.dt_s))).astype(np.int64)
    k_a, k_b = before.next_slot, now.next_slot  # the block's slots [k_a, k_b)
    if before.n_rows <= 2 * P * p or k_b - k_a <= int(steps.max()) + 2 * N_BLOCKS:
        return None
    Gp, bp, _, n_prev, mean_p, scale_p = before.standardised()
    t_s = np.asarray(t_s, dtype=float)
    sel = t_s < now.until_s
    k = now.slots(t_s[sel])
    inside = (k >= k_a - P) & (k < k_b)
    U = np.full((k_b - k_a + P, p), np.nan)
    U[k[inside] - (k_a - P)] = (np.asarray(z, dtype=float)[sel][inside] - mean_p) / scale_p
    X, _, valid = _regression(U, P)
    stride = max(1, -(-(k_b - k_a) // MAX_ORIGINS))  # every stride-th origin scored: the cost per refit is bounded
    lags = candidate_lags(P)
    losses = {}
    for lam in tuple(float(r) for r in ridge):
        fits = _solve_orders(Gp, bp, lags, p, is_input, lam * n_prev, lag_decay, cross)
        for kk, v in _holdout(U, X, valid, fits, p=p, n_fit=P, steps=steps, outputs=outputs, stride=stride).items():
            losses[(lam, kk)] = v
    if not np.all([np.isfinite(v) for v in losses.values()], axis=0).sum() > 2 * N_BLOCKS:
        return None
    weights, means, se, best = candidate_weights(losses, average=average, se_rule=se_rule)
    G, b, yy, n, mean, scale = now.standardised()
    notes = {"structure": "arx", "inputs": list(now.inputs), "dt_s": now.dt_s, "ridges": [float(r) for r in ridge],
             "order": "held-out forecast score of the last refit period, candidates fitted before it",
             "weights": {f"{lam:g}/{kk}": w for (lam, kk), w in weights.items()}, "best": f"{best[0]:g}/{best[1]}",
             "score_steps": steps.tolist(), "window_rows": n}
    if not math.isfinite(float(G.sum())):
        return None
    return fit_from_gram(G, b, yy, n, weights, channels=now.channels, inputs=now.inputs, dt_s=now.dt_s, mean=mean,
                         scale=scale, lag_decay=lag_decay, cross=cross, notes=notes)
