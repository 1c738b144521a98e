"""Running sufficient statistics of a record delivered in blocks: the scores' sums, not their series.

:class:`Moments` is the count, mean and sum of squared deviations per column, merged block by block
(Chan, Golub & LeVeque's pairwise update), so the standard deviation of a record is the same to
round-off whether it is seen whole or in pieces; a test checks it against ``np.std``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Moments"]


class Moments:
    """Count, mean and M2 (Σ (x − mean)²) of ``k`` columns, over the rows added so far; NaN rows of a column
    are left out of that column where ``skip_nan`` (else they make it NaN, as ``np.std`` does)."""

    def __init__(self, k: int, *, skip_nan: bool = False):
        self.n = np.zeros(k)
        self.mean = np.zeros(k)
        self.m2 = np.zeros(k)
        self.skip_nan = skip_nan

    def add(self, x: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Add the rows of ``x`` (n, k), or only those where ``mask`` ((n,) or (n, k) bool) is True."""
        x = np.asarray(x, float)
        if x.ndim == 1:
            x = x[:, None]
        m = np.ones(x.shape, bool) if mask is None else np.broadcast_to(
            mask[:, None] if np.ndim(mask) == 1 else mask, x.shape)
        if self.skip_nan:
            m = m & np.isfinite(x)
        nb = m.sum(axis=0).astype(float)
        if not nb.any():
            return
        xs = np.where(m, x, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            mb = np.where(nb > 0, xs.sum(axis=0) / np.maximum(nb, 1), 0.0)
            m2b = np.where(m, (x - mb) ** 2, 0.0).sum(axis=0)
            n = self.n + nb
            delta = mb - self.mean
            self.mean = np.where(n > 0, self.mean + delta * nb / np.maximum(n, 1), 0.0)
            self.m2 = self.m2 + m2b + delta ** 2 * self.n * nb / np.maximum(n, 1)
        self.n = n

    def std(self) -> np.ndarray:
        """(k,) population standard deviation (``np.std``, ddof 0); NaN for a column with no rows."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 0, np.sqrt(self.m2 / np.maximum(self.n, 1)), np.nan)
