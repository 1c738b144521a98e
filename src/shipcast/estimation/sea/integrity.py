"""A windowed NIS test: is the filter to be trusted now?

Each update's normalised innovation squared ν ᵀ S⁻¹ ν is χ²(p_k) when the filter's model and noise are
right (p_k = channels used).  :class:`IntegrityMonitor` keeps the sums of NIS and of p_k over a sliding
window of ``window`` samples and reports the ratio r = ΣNIS / Σp_k (1 when consistent).

The filter is marked *degraded* when r exceeds ``threshold`` (a sensor that reads noise, a stuck or
drifting channel, a sea the model cannot follow), or when a channel was missing for more than
``max_missing`` of the window (a disconnected sensor that the filter skips leaves the NIS of the
other channels in band, but the estimate of what it measured rests on the model alone).  The flag clears
when r falls below ``clear`` × ``threshold`` (hysteresis, so that it does not chatter at the threshold).

The threshold is a ratio, not a χ² quantile of ``window``·p independent values: the innovations of a
filter whose model is only approximately right are correlated over a few wave periods, which makes
the window's effective number of samples much smaller than its length.  notes/validation_adaptive.md
measures its false-alarm rate and detection delay.

:class:`SeaIntegrity` is ``adaptive-kf``'s integrity: the window test above, the slow per-channel test of the
innovation ratios (a sensor that reads noise only, which the sea fit would otherwise explain away as a smaller
sea) and the model-error alarm (the last sea fit needed a model-error term far beyond what sampling explains).
"""

from __future__ import annotations

import math

import numpy as np

from ...units import check_number
from ..kalman import EstimationError

__all__ = ["IntegrityMonitor", "SeaIntegrity"]


class IntegrityMonitor:
    """Sliding-window NIS ratio with a degraded flag (see the module docstring).

    ``window`` samples (≥ 2); ``n_channels`` p; ``threshold`` > 1; ``clear`` in (0, 1]; ``max_missing``
    in (0, 1].
    """

    def __init__(self, *, window: int, n_channels: int, threshold: float = 2.0, clear: float = 0.75,
                 max_missing: float = 0.5):
        if window < 2:
            raise EstimationError(f"integrity window must hold at least 2 samples, got {window}")
        check_number(threshold, name="integrity threshold (a ratio)", lo=1.0, lo_open=True, error=EstimationError)
        for name, v in (("clear", clear), ("max_missing", max_missing)):
            check_number(v, name=f"integrity {name} (a fraction)", lo=0.0, lo_open=True, hi=1.0, error=EstimationError)
        self.window = int(window)
        self.threshold = float(threshold)
        self.clear = float(clear)
        self.max_missing = float(max_missing)
        # plain Python lists and floats: this runs once per sample and numpy's per-call overhead on
        # length-p arrays (~1 µs each) would be most of the cost
        self._nis = [0.0] * self.window
        self._dof = [0] * self.window
        self._p = int(n_channels)
        self._none_missing = (0,) * n_channels
        self._miss: list[tuple[int, ...]] = [self._none_missing] * self.window
        self._miss_count = [0] * n_channels
        self._sum_nis = 0.0
        self._sum_dof = 0
        self._k = 0
        self.degraded = False

    def push(self, nis: float, used: np.ndarray, complete: bool = False) -> tuple[bool, float]:
        """Add one sample's NIS (NaN when nothing was measured) and its used-channel mask (p,) bool
        (``complete``: every channel was used, which skips looking at the mask).

        Returns (degraded, r) with r the window's NIS ratio (NaN until one channel was used).
        """
        j = self._k % self.window
        if self._k >= self.window:
            self._sum_nis -= self._nis[j]
            self._sum_dof -= self._dof[j]
            old = self._miss[j]
            if old is not self._none_missing and any(old):
                self._miss_count = [c - o for c, o in zip(self._miss_count, old)]
        if complete:
            miss, dof = self._none_missing, self._p
        else:
            miss = tuple(0 if u else 1 for u in used.tolist())
            dof = len(miss) - sum(miss)
        v = float(nis) if dof > 0 and math.isfinite(nis) else 0.0
        self._nis[j], self._dof[j], self._miss[j] = v, dof, miss
        if miss is not self._none_missing and any(miss):
            self._miss_count = [c + o for c, o in zip(self._miss_count, miss)]
        self._sum_nis += v
        self._sum_dof += dof
        self._k += 1
        r = self._sum_nis / self._sum_dof if self._sum_dof > 0 else math.nan
        if self._k < self.window:  # too few samples for a verdict
            return self.degraded, r
        missing = max(self._miss_count) > self.max_missing * self.window
        if self.degraded:
            self.degraded = missing or not (r < self.clear * self.threshold)
        else:
            self.degraded = missing or r > self.threshold
        return self.degraded, r

    def push_many_complete(self, nis: list[float]) -> tuple[list[bool], list[float]]:
        """``push(v, used, complete=True)`` for each NIS value of ``nis`` in turn (every channel used):
        the same float arithmetic in the same order, so the same bits.  Returns the per-sample
        (degraded, r) lists."""
        flags, ratios = [], []
        w, p = self.window, self._p
        none = self._none_missing
        nis_buf, dof_buf, miss_buf = self._nis, self._dof, self._miss
        clear_at, threshold, limit = self.clear * self.threshold, self.threshold, self.max_missing * self.window
        for v in nis:
            j = self._k % w
            if self._k >= w:
                self._sum_nis -= nis_buf[j]
                self._sum_dof -= dof_buf[j]
                old = miss_buf[j]
                if old is not none and any(old):
                    self._miss_count = [c - o for c, o in zip(self._miss_count, old)]
            v = v if math.isfinite(v) else 0.0
            nis_buf[j], dof_buf[j], miss_buf[j] = v, p, none
            self._sum_nis += v
            self._sum_dof += p
            self._k += 1
            r = self._sum_nis / self._sum_dof if self._sum_dof > 0 else math.nan
            if self._k >= w:
                missing = max(self._miss_count) > limit
                if self.degraded:
                    self.degraded = missing or not (r < clear_at)
                else:
                    self.degraded = missing or r > threshold
            flags.append(self.degraded)
            ratios.append(r)
        return flags, ratios



class SeaIntegrity:
    """``adaptive-kf``'s degraded flag: the :class:`IntegrityMonitor` of ``window`` samples and ``threshold``; from
    ``matching_s`` s on, the per-channel alarm, raised when a channel's innovation ratio exceeds
    1 + ``channel_threshold`` and cleared below 1 + ``channel_threshold``/2; and the model-error alarm, a sea fit's
    model-error log-likelihood ratio above ``model_error_lr``."""

    def __init__(self, *, window: int, n_channels: int, threshold: float, channel_threshold: float,
                 matching_s: float, model_error_lr: float):
        self.monitor = IntegrityMonitor(window=window, n_channels=n_channels, threshold=threshold)
        self.channel_threshold = float(channel_threshold)
        self.matching_s = float(matching_s)
        self.model_error_lr = float(model_error_lr)
        self.channel_alarm = False

    def push(self, nis: float, used: np.ndarray | None, complete: bool, ratio: np.ndarray, t_s: float,
             model_error_lr: float) -> tuple[bool, float]:
        """One sample at ``t_s`` s: its NIS, used-channel mask (p,) bool (None when ``complete``), the innovation
        ratios (p,) after it and the last fit's model-error ratio.  Returns (degraded, the window's NIS ratio)."""
        degraded, r = self.monitor.push(nis, used, complete)
        if t_s >= self.matching_s:  # the slow per-channel test (a channel that reads noise only)
            if self.channel_alarm:
                self.channel_alarm = bool((ratio > 1.0 + 0.5 * self.channel_threshold).any())
            else:
                self.channel_alarm = bool((ratio > 1.0 + self.channel_threshold).any())
            degraded = degraded or self.channel_alarm
        return degraded or model_error_lr > self.model_error_lr, r

    def push_many_complete(self, nis: np.ndarray, R: np.ndarray, t_s: np.ndarray,
                           model_error_lr: float) -> tuple[np.ndarray, list[float]]:
        """:meth:`push` for L complete samples: NIS (L,), innovation ratios (L, p), times (L,) s.  Returns the
        degraded flags as floats (L,) (1: degraded) and the window's NIS ratios (L,)."""
        flags, ratios = self.monitor.push_many_complete(nis.tolist())
        hi = (R > 1.0 + self.channel_threshold).any(axis=1).tolist()
        lo = (R > 1.0 + 0.5 * self.channel_threshold).any(axis=1).tolist()
        me_alarm = model_error_lr > self.model_error_lr
        alarm = self.channel_alarm
        degraded = np.empty(len(hi))
        for k, tk in enumerate(t_s.tolist()):
            g = flags[k]
            if tk >= self.matching_s:
                alarm = lo[k] if alarm else hi[k]
                g = g or alarm
            degraded[k] = 1.0 if (g or me_alarm) else 0.0
        self.channel_alarm = alarm
        return degraded, ratios
