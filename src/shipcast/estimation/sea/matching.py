"""σ matching of ``adaptive-kf``: :class:`CovarianceMatcher`, the per-channel innovation ratios and the variance
factor λ they imply for each estimated DOF.

Two EWMAs of ν²/S per channel over ``matching_s`` (α = Δt/``matching_s``; 1 when the filter is consistent): the
channel test's (:attr:`CovarianceMatcher.ratio`, never restarted) and the matching's
(:attr:`CovarianceMatcher.mratio`, restarted at each redesign from the new design's innovations, so that it
measures the current design only).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from scipy.signal import lfilter

__all__ = ["CovarianceMatcher"]


class CovarianceMatcher:
    """The innovation ratios of ``n_channels`` channels and the σ factors of the DOFs they measure.

    ``alpha`` the EWMA's weight Δt/``matching_s``; ``matching`` "prior" (covariance matching of the prior error)
    or "innovation" (λ = r); ``matching_z`` the significance of the prior matching; ``sigma_matching`` False: no
    factors; ``matching_s`` s, the time before which the factors are 1; ``dof_channel`` (k,) the channel that
    measures each estimated DOF (−1: none)."""

    def __init__(self, *, n_channels: int, alpha: float, matching: Literal["prior", "innovation"], matching_z: float,
                 sigma_matching: bool, matching_s: float, dof_channel: np.ndarray):
        self.alpha = float(alpha)
        self.matching = matching
        self.matching_z = float(matching_z)
        self.sigma_matching = bool(sigma_matching)
        self.matching_s = float(matching_s)
        self.dof_channel = np.asarray(dof_channel, dtype=int)
        self.ratio = np.ones(n_channels)
        self.mratio = np.ones(n_channels)
        self.k0, self.n0 = 0, 1.0  # the matching EWMA's restart: the sample count then, and its samples' number
        self._measured = self.dof_channel >= 0
        self._dof_index = np.maximum(self.dof_channel, 0)

    def push_many(self, u2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """L samples' ν²/S (L, p) in turn, into both EWMAs (r ← r + α(ν²/S − r), by ``scipy.signal.lfilter``).
        Returns the two EWMAs after each sample, (R (L, p), Rm (L, p))."""
        a = self.alpha
        if u2.shape[0] == 1:  # lfilter's first step, b₀u + zᵢ with zᵢ = (1 − α)r, without its call overhead
            R, Rm = a * u2 + (1.0 - a) * self.ratio, a * u2 + (1.0 - a) * self.mratio
        else:
            R, _ = lfilter([a], [1.0, a - 1.0], u2, axis=0, zi=((1.0 - a) * self.ratio)[None])
            Rm, _ = lfilter([a], [1.0, a - 1.0], u2, axis=0, zi=((1.0 - a) * self.mratio)[None])
        self.ratio, self.mratio = R[-1].copy(), Rm[-1].copy()
        return R, Rm

    def restart(self, mratio: np.ndarray, *, k0: int, n0: float) -> None:
        """Restart the matching EWMA at ``mratio`` (p,), the mean of ``n0`` samples, at sample count ``k0``."""
        self.mratio = mratio
        self.k0, self.n0 = k0, float(n0)

    def ratio_se(self, k) -> np.ndarray | float:
        """Standard error of the matching EWMA ``k`` samples after its restart from the mean of ``n0`` samples,
        under a right model (ν²/S has variance 2): √(2[(1 − α)^{2k}/n₀ + α/(2 − α)(1 − (1 − α)^{2k})]);
        k = None: the EWMA's steady value √(2α/(2 − α))."""
        a = self.alpha
        if k is None:
            return math.sqrt(2.0 * a / (2.0 - a))
        decay = (1.0 - a) ** (2.0 * np.asarray(k, dtype=float))
        return np.sqrt(2.0 * (decay / self.n0 + a / (2.0 - a) * (1.0 - decay)))

    def gain_of(self, ratio: np.ndarray, amp: np.ndarray, k=None) -> np.ndarray:
        """The variance factor λ of each channel's estimate from its innovation ratio r (…, p) (the
        ``matching_s`` EWMA of ν²/S); ``amp`` (p,) the design's S/(HP⁻Hᵀ); ``k`` the samples since the restart
        (None: the EWMA's steady state).

        ``matching = "prior"`` (covariance matching of the prior error, after Mehra): E[ν²] = HP⁻Hᵀ + R, so an
        excess (r − 1)·S of the innovation variance is an excess of the prediction error, whose variance is
        then λ = 1 + (r − 1)·S/(HP⁻Hᵀ) times the filter's; applied where it is significant, r − 1 > z·SE
        (z = ``matching_z``, 3: P ≈ 0.13 % per sample under a right model.  Measured, roll error/σ on the
        20-min ωm-mismatch record through the runner / on the short-crested swell: z = 2: 0.75 / 1.16;
        2.5: 0.85 / 1.20; 3: 0.94 / 1.20; 3.5: 1.02 / 1.22; 4.5: 1.04 / 1.24)
        (SE the EWMA's standard error under a right model, :meth:`ratio_se`: √(2α/(2 − α)) in steady state,
        larger ``k`` samples after a redesign restarted it), and only on channels that can resolve it,
        S/(HP⁻Hᵀ)·SE ≤ 1 (the steady SE) (a channel whose noise dominates its innovation, the DD-963 yaw sensor:
        S/HP⁻Hᵀ ≈ 1500, would turn the EWMA's sampling noise into σ factors of ten); elsewhere λ = r, the
        innovation ratio itself (``matching = "innovation"``)."""
        if self.matching == "innovation":
            return ratio
        se = self.ratio_se(k)
        if np.ndim(se):
            se = np.asarray(se)[:, None]
        prior = np.where(ratio - 1.0 > self.matching_z * se, 1.0 + (ratio - 1.0) * amp, 1.0)
        return np.where(amp * self.ratio_se(None) <= 1.0, prior, ratio)

    def inflation(self, t_s: float, n_seen: int, amp: np.ndarray) -> np.ndarray:
        """σ factor per estimated DOF (k,) now, at time ``t_s`` s after ``n_seen`` samples: :meth:`inflation_many`
        of one, from the matching EWMA's present value."""
        return self.inflation_many(np.array([t_s], dtype=float), np.array([n_seen]), self.mratio[None], amp)[0]

    def inflation_many(self, t_s: np.ndarray, n_seen: np.ndarray, Rm: np.ndarray, amp: np.ndarray) -> np.ndarray:
        """σ factor per estimated DOF (L, k) at each of L samples, times ``t_s`` (L,) s, counts ``n_seen`` (L,),
        from the matching EWMA's values ``Rm`` (L, p) after each (:meth:`push_many`): √max(1, λ) of the channel
        that measures the DOF (1 for a DOF no channel measures, before ``matching_s``, or with
        ``sigma_matching`` off)."""
        if not self.sigma_matching or t_s[-1] < self.matching_s:  # (t_s increases)
            return np.ones((t_s.size, self.dof_channel.size))
        r = np.sqrt(np.maximum(self.gain_of(Rm, amp, n_seen - self.k0), 1.0))
        G = np.where(self._measured[None], r[:, self._dof_index], 1.0)
        G[t_s < self.matching_s] = 1.0
        return G
