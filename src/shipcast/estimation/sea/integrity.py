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

    def push(self, nis: float, used: np.ndarray | None, complete: bool = False) -> tuple[bool, float]:
        """One sample's NIS (NaN when nothing was measured) and its used-channel mask (p,) bool (``complete``:
        every channel was used, and ``used`` is not looked at): :meth:`push_many` of one.  Returns (degraded, r)
        with r the window's NIS ratio (NaN until one channel was used)."""
        flags, ratios = self.push_many([nis], None if complete else np.asarray(used, dtype=bool)[None])
        return flags[0], ratios[0]

    def push_many(self, nis: list[float], used: np.ndarray | None = None) -> tuple[list[bool], list[float]]:
        """The NIS values ``nis`` (L,) of L samples in turn, with their used-channel masks ``used`` (L, p) bool
        (None: every channel of every sample was used).  Returns the per-sample (degraded, r) lists."""
        flags, ratios = [], []
        w, p = self.window, self._p
        none = self._none_missing
        nis_buf, dof_buf, miss_buf = self._nis, self._dof, self._miss
        clear_at, threshold, limit = self.clear * self.threshold, self.threshold, self.max_missing * self.window
        masks = None if used is None else used.tolist()
        for i, v in enumerate(nis):
            j = self._k % w
            if self._k >= w:
                self._sum_nis -= nis_buf[j]
                self._sum_dof -= dof_buf[j]
                old = miss_buf[j]
                if old is not none and any(old):
                    self._miss_count = [c - o for c, o in zip(self._miss_count, old)]
            if masks is None or all(masks[i]):
                miss, dof = none, p
            else:
                miss = tuple(0 if u else 1 for u in masks[i])
                dof = p - sum(miss)
                self._miss_count = [c + o for c, o in zip(self._miss_count, miss)]
            v = float(v) if dof > 0 and math.isfinite(v) else 0.0
            nis_buf[j], dof_buf[j], miss_buf[j] = v, dof, miss
            self._sum_nis += v
            self._sum_dof += dof
            self._k += 1
            r = self._sum_nis / self._sum_dof if self._sum_dof > 0 else math.nan
            if self._k >= w:  # else too few samples for a verdict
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

    def push_many(self, nis: np.ndarray, used: np.ndarray | None, R: np.ndarray, t_s: np.ndarray,
                  model_error_lr: float) -> tuple[np.ndarray, list[float]]:
        """L samples: their NIS (L,), used-channel masks (L, p) bool (None: every channel used), the innovation
        ratios after each (L, p), times (L,) s, and the last fit's model-error ratio.  Returns the degraded flags
        as floats (L,) (1: degraded) and the window's NIS ratios (L,)."""
        flags, ratios = self.monitor.push_many(np.asarray(nis, dtype=float).tolist(), used)
        me_alarm = model_error_lr > self.model_error_lr
        t_s = np.asarray(t_s, dtype=float)
        if t_s[-1] < self.matching_s:  # (t_s increases) no per-channel test yet
            return np.array([1.0 if (g or me_alarm) else 0.0 for g in flags]), ratios
        hi = (R > 1.0 + self.channel_threshold).any(axis=1).tolist()
        lo = (R > 1.0 + 0.5 * self.channel_threshold).any(axis=1).tolist()
        alarm = self.channel_alarm
        degraded = np.empty(len(hi))
        for k, tk in enumerate(t_s.tolist()):
            g = flags[k]
            if tk >= self.matching_s:  # the slow per-channel test (a channel that reads noise only)
                alarm = lo[k] if alarm else hi[k]
                g = g or alarm
            degraded[k] = 1.0 if (g or me_alarm) else 0.0
        self.channel_alarm = alarm
        return degraded, ratios
