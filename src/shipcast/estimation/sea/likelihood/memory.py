"""Which data the sea fit sees: the stored windows' weights (forgetting), the record after a change,
and the short-record change test's inputs (adaptive-kf, :mod:`shipcast.estimation.sea.estimator`).

The sea fit (:mod:`shipcast.estimation.sea.likelihood.whittle`) averages the Hann periodogram of the current window
with stored periodograms of earlier windows ("the memory").  In a steady sea every stored window is as
good as the current one and equal weights give the smallest Cramér–Rao bound; in a sea that drifts the
old windows bias the estimate towards the past.  Two tools trade the two:

* **Forgetting**: stored window i, ending a_i seconds before now, gets the weight e^{−a_i/τ}.  The
  Whittle likelihood of the weighted average Ī = Σ w_i I_i / Σ w_i is scaled by the *effective* number
  of windows n_eff = (Σ w_i)² / Σ w_i², so that the curvature of the likelihood (the reported bound) is
  the variance of the weighted estimate (its sandwich), not the larger information Σ w_i.
* **After a change** (declared by a likelihood-ratio test), the fit uses only data since the change:
  the longest record the lattice supports (``min_samples``·2^k or the whole window) that starts after
  the change.

Pure numpy; times in s.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .whittle import HANN_INFLATION, FrequencyBins, LatticeFit, SeaLattice, periodogram

LOG = logging.getLogger(__name__)

__all__ = ["memory_weights", "weighted_segments", "record_samples", "SeaMemory", "Selection"]


def memory_weights(ages_s: Sequence[float], tau_s: float | None) -> np.ndarray:
    """Weights (K,) of stored windows of ages ``ages_s`` (s, ≥ 0: now minus the window's end):
    e^{−age/τ}, or 1 for ``tau_s`` None (no forgetting)."""
    a = np.asarray(ages_s, dtype=float)
    if tau_s is None:
        return np.ones(a.shape)
    return np.exp(-np.maximum(a, 0.0) / float(tau_s))


def weighted_segments(d_cur: np.ndarray, frac: float, mem: Sequence[np.ndarray], w_mem: np.ndarray,
                      inflation: float) -> tuple[np.ndarray, float, float]:
    """The stack D (K, J, p) whose plain mean periodogram is the weighted one, its Whittle weight and n_eff.

    ``d_cur`` (J, p) the current record's Fourier coefficients and ``frac`` its data fraction (its own
    weight, ≤ 1); ``mem`` the stored windows' coefficients with weights ``w_mem`` (K − 1,).  Each
    segment is scaled by √(K a_i / Σ a) (a = (frac, w_mem)), so that mean_i d_i d_iᴴ = Σ a_i I_i / Σ a.
    The Whittle weight is n_eff / ``inflation`` with n_eff = (Σ a)² / Σ a² (the taper's variance
    inflation as in :data:`~shipcast.estimation.sea.likelihood.whittle.HANN_INFLATION`); with equal weights
    (w_mem = 1, frac = 1) D is the plain stack and n_eff = K, the fit without forgetting exactly."""
    if not len(mem):
        return d_cur[None], frac / inflation, frac
    a = np.concatenate([[frac], np.asarray(w_mem, dtype=float)])
    K = a.size
    D = np.stack([d_cur] + list(mem))
    if np.all(a == 1.0):
        return D, K / inflation, float(K)
    D = D * np.sqrt(K * a / a.sum())[:, None, None]
    n_eff = float(a.sum() ** 2 / np.sum(a * a))
    return D, n_eff / inflation, n_eff


def record_samples(avail: int, *, n_window: int, min_samples: int) -> int:
    """The record length (samples) to fit from ``avail`` usable samples: the whole window once it is
    full, else the longest ``min_samples``·2^k ≤ avail (a few lengths only, each its own taper's
    spectral window for every lattice model), at least ``min_samples``."""
    if avail >= n_window:
        return n_window
    return min_samples * 2 ** int(math.floor(math.log2(max(avail, min_samples) / min_samples)))


@dataclass(frozen=True, eq=False)
class Selection:
    """The data of one refit: the lattice fit on it, the segment stack D (K, J, p) and its Whittle weight,
    the current record ``win`` (m, p), the low-frequency memory for the whole current window (every stored
    window, weighted by age but not cut at a change: the drift below the wave band is not the sea; scaled
    as D, ``lf_scale`` the current window's factor, ``lf_weight`` its Whittle weight), n_eff, and the change tests' log-likelihood ratios (NaN: not run)."""

    fit: LatticeFit
    D: np.ndarray
    weight: float
    win: np.ndarray
    lf_mem: list
    lf_scale: float
    lf_weight: float
    n_eff: float
    glr: float
    glr_short: float


class SeaMemory:
    """The stored windows of adaptive-kf's sea fit and the change tests that reset them (SI, s).

    Every ``window_s``/2 the periodogram of the last window is stored (at most ``memory_s`` back).  A
    refit (:meth:`select`) fits the current record averaged with the stored windows at least half a
    window older than it, since the last change, weighted by :func:`memory_weights` (``forget_s``).

    Change tests (each a generalised likelihood ratio: the record's own lattice fit against the fit in
    use, evaluated on the record):

    * the current window against the memory, threshold ``change_threshold``; the change is placed at
      the window's centre;
    * with ``short_test_s``: the last ``short_test_s`` (rounded down to a supported record length)
      against the fit in use, threshold ``short_threshold``; the change is placed at that record's start.
      The short record's own fit climbs at most ``short_steps`` moves from the fit's node (1: its 3 × 3
      neighbourhood and the best neighbour's), so its ratio is a lower bound of the full search's: cheaper,
      and fewer false alarms (notes/validation_adaptive.md, *Changing sea*).
      Why: a 600-s Hann window weights its last minutes little, so a step is seen late; the short record
      is all new data a few minutes after a step.

    With ``post_change`` the fits after a change use only data since it (:func:`record_samples`), and
    the stored windows that are averaged in must start after it."""

    def __init__(self, *, window_s: float, memory_s: float, dt: float, n_window: int, min_samples: int,
                 change_threshold: float, forget_s: float | None = None, short_test_s: float | None = None,
                 short_threshold: float = 12.0, post_change: bool = False, inflation: float = HANN_INFLATION,
                 short_every: int = 1, short_steps: int = 1):
        self.window_s, self.memory_s, self.dt = window_s, memory_s, dt
        self.n_window, self.min_samples = n_window, min_samples
        self.change_threshold, self.forget_s = change_threshold, forget_s
        self.short_test_s, self.short_threshold = short_test_s, short_threshold
        self.post_change, self.inflation = post_change, inflation
        self.short_every, self._n_select = int(short_every), 0  # the short test at every short_every-th refit
        self.short_steps = int(short_steps)  # the short record's hill-climb: at most this many moves
        self.segments: list[tuple[float, np.ndarray, np.ndarray | None]] = []  # (end s, d (J, p), low-freq d)
        self.start = -math.inf  # the last change, s
        self.n_resets = 0
        self.short_evaluated = 0  # nodes the short test's searches evaluated (its cost)
        self.reset_times: list[float] = []
        self.history: list[tuple[float, float, float]] = []  # (t s, window test's ratio, short test's) per refit

    def store(self, t: float, win: np.ndarray, bins: FrequencyBins, lf_bins: FrequencyBins | None) -> float:
        """Store the periodogram of the window ``win`` (m, p) ending at ``t``; returns the next store time."""
        d, _ = periodogram(win, bins)
        d_lf = periodogram(win, lf_bins)[0] if lf_bins is not None else None
        self.segments.append((t, d, d_lf))
        keep = t - self.memory_s
        self.segments = [s for s in self.segments if s[0] >= keep]
        return t + 0.5 * self.window_s

    def _record(self, t: float, window, n_seen: int, bins: FrequencyBins, n_max: int | None = None):
        avail = min(n_seen, self.n_window)
        if self.post_change and math.isfinite(self.start):
            avail = min(avail, int(round((t - self.start) / self.dt)))
        if n_max is not None:
            avail = min(avail, n_max)
        m = record_samples(avail, n_window=self.n_window, min_samples=self.min_samples)
        win = window(min(m, n_seen))
        d, frac = periodogram(win, bins)
        return win, d, frac

    def _reset(self, t: float, at: float) -> None:
        self.start = at
        self.n_resets += 1
        self.reset_times.append(t)

    def select(self, t: float, lattice: SeaLattice, window, *, n_seen: int, node, global_search: bool) -> Selection:
        """The refit's data and lattice fit at ``t`` s; ``window(m)`` returns the last m samples (m, p);
        ``node`` the previous fit's lattice node (None before the first)."""
        bins = lattice.bins
        win, d_cur, frac = self._record(t, window, n_seen, bins)
        lattice.set_record_length(win.shape[0])
        w_cur = frac / self.inflation
        eps = 1e-9
        if self.post_change:
            use = [s for s in self.segments if s[0] <= t - 0.5 * self.window_s + eps
                   and s[0] - self.window_s >= self.start - eps]
        else:
            use = [s for s in self.segments if s[0] <= t - 0.5 * self.window_s + eps and s[0] >= self.start]
        w = memory_weights([t - s[0] for s in use], self.forget_s)
        D, weight, n_eff = weighted_segments(d_cur, frac, [s[1] for s in use], w, self.inflation)
        lf_use = [s for s in self.segments if s[0] <= t - 0.5 * self.window_s + eps and s[2] is not None]
        w_lf = np.concatenate([[1.0], memory_weights([t - s[0] for s in lf_use], self.forget_s)])
        lf_sc = np.sqrt(w_lf.size * w_lf / w_lf.sum())
        lf_mem, lf_scale = [sc * s[2] for sc, s in zip(lf_sc[1:], lf_use)], float(lf_sc[0])
        lf_weight = float(w_lf.sum() ** 2 / np.sum(w_lf * w_lf)) / self.inflation
        fit = lattice.search(D, weight=weight, start=node, global_search=global_search)
        glr = glr_s = math.nan
        reset = False
        if use:  # the current window alone: its own fit against the memory's
            cur = lattice.search(d_cur[None], weight=w_cur, start=(fit.i_wm, fit.i_phi), global_search=False)
            glr = cur.loglik - lattice.loglik_at(fit.i_wm, fit.i_phi, fit.s, d_cur[None], w_cur)
            if glr > self.change_threshold:
                LOG.debug("sea memory: change at t = %.0f s (window test, log-likelihood ratio %.1f)", t, glr)
                self._reset(t, t - 0.5 * self.window_s + 1e-6)
                reset = True
                fit, D, weight, n_eff = cur, d_cur[None], w_cur, frac
                if self.post_change:  # refit on the data since the change
                    win, d_cur, frac = self._record(t, window, n_seen, bins)
                    lattice.set_record_length(win.shape[0])
                    w_cur = frac / self.inflation
                    fit = lattice.search(d_cur[None], weight=w_cur, start=(cur.i_wm, cur.i_phi), global_search=True)
                    D, weight, n_eff = d_cur[None], w_cur, frac
        self._n_select += 1
        if self.short_test_s is not None and not reset and (self._n_select - 1) % self.short_every == 0:
            m_s = record_samples(int(round(self.short_test_s / self.dt)), n_window=self.n_window,
                                 min_samples=self.min_samples)
            if m_s < win.shape[0] or D.shape[0] > 1:
                m_used = lattice.m
                z_s = window(min(m_s, n_seen))
                d_s, frac_s = periodogram(z_s, bins)
                lattice.set_record_length(z_s.shape[0])
                w_s = frac_s / self.inflation
                cur_s = lattice.search(d_s[None], weight=w_s, start=(fit.i_wm, fit.i_phi), global_search=False,
                                       max_steps=self.short_steps)
                self.short_evaluated += cur_s.n_evaluated
                glr_s = cur_s.loglik - lattice.loglik_at(fit.i_wm, fit.i_phi, fit.s, d_s[None], w_s)
                if glr_s > self.short_threshold:
                    LOG.debug("sea memory: change at t = %.0f s (short test, log-likelihood ratio %.1f)", t, glr_s)
                    self._reset(t, t - z_s.shape[0] * self.dt)
                    fit = lattice.search(d_s[None], weight=w_s, start=(cur_s.i_wm, cur_s.i_phi), global_search=True)
                    D, weight, n_eff, win = d_s[None], w_s, frac_s, z_s
                else:
                    lattice.set_record_length(m_used)
        if not self.post_change:  # without the change tracking the drift fit keeps the sea's own selection
            # (the stored windows since the last change, none at a reset, the sea's weight), as before it:
            # the whole-history drift fit moved the report-physics changing sea's NEES from 7.47 to 8.17
            lf_mem = [] if reset else [sg[2] for sg in use if sg[2] is not None]
            lf_scale, lf_weight = 1.0, weight
        self.history.append((t, glr, glr_s))
        return Selection(fit=fit, D=D, weight=weight, win=win, lf_mem=lf_mem, lf_scale=lf_scale, lf_weight=lf_weight,
                         n_eff=n_eff,
                         glr=glr, glr_short=glr_s)
