"""The sea identifier of ``adaptive-kf``: :class:`SeaIdentifier`, ``fit(…) → SeaFit``, holding the (ωm, |φ|)
lattice of unit-Hs models and the memory of stored windows, and the measurement buffer it fits.

At each refit (:meth:`SeaIdentifier.fit`):

1. the record and the stored windows, and the change tests (:class:`~.likelihood.memory.SeaMemory`), and the
   lattice search of (ωm, |φ|) with Hs profiled out; Fisher scoring off the lattice, with Cramér–Rao bounds; the
   heading's likelihood-ratio interval where it reaches a fold;
2. the model error: white force noise per DOF fitted jointly with Hs, kept where its log-likelihood ratio against
   Hs alone exceeds ``model_error_threshold``;
3. with ``second_system``, a second long-crested system searched on the same lattice (:meth:`_fit_second`): at
   each refit, after the one-system fit, (ωm₂, |φ₂|, Hs₂) is searched (globally when the primary's search is
   global, else locally from the last secondary node; while none is kept, only every ``second_every_s``, 600 s,
   and at the global searches, and it climbs from its first nodes only where their best ratio reaches a quarter
   of the threshold: a swell persists for hours, and on the bench's 1-h cost record the search at every 300 s
   with every climb cost 7–10 µs per measurement), the two alternately re-fitted, and θ = (Hs₁², Hs₂², q)
   fitted jointly.  It is kept only where the log-likelihood ratio against the one-system fit reaches the
   threshold (:func:`~.likelihood.systems.secondary_lr_threshold`: a Bonferroni bound over the lattice's nodes of
   the boundary test s₂ ≥ 0, ≈ 10.4 for the 35 × 23 sway-roll-yaw lattice, at 2e-3 per fit under a one-system
   truth).  Without a kept system the estimator is the one-system one exactly;
4. the low-frequency error intensities (:meth:`_fit_low_frequency`): below the wave band (``lf_band_rad_s``) the
   truth's sway and yaw can drift (second-order and nonlinear forces the report's model lacks); one first-order
   state per DOF of ``lf_dofs`` takes it, its intensity fitted channel by channel by the Whittle likelihood of the
   low-frequency bins over the fitted model's own density there
   (:func:`~.likelihood.whittle.fit_low_frequency`), kept under the same threshold;
5. whether the filter is to be redesigned: the estimate moved by ``redesign_rel`` in ωm, Hs or q, or
   ``redesign_phi_rad`` in |φ|.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ...linear.statespace import StateSpace
from .config import AdaptiveConfig
from .likelihood.memory import SeaMemory
from .likelihood.systems import fit_two_systems, secondary_lr_threshold
from .likelihood.whittle import (FrequencyBins, LatticeFit, SeaLattice, fit_low_frequency, fit_scale_and_model_error,
                                 low_frequency_density, model_error_inputs, periodogram, profile_scale, unit_response,
                                 whittle_loglik)
from .model import SeaModel, SeaTheta

LOG = logging.getLogger(__name__)

__all__ = ["MeasurementBuffer", "SeaFit", "SeaIdentifier", "low_frequency_bins", "lattice_nodes"]


class MeasurementBuffer:
    """The last ``n_window`` measurement vectors (p,) SI, a ring (the missing channels imputed by the filter).
    ``n_seen`` counts the rows pushed, ``n_valid`` those since the last :meth:`clear` (the data a fit may use)."""

    def __init__(self, n_window: int, n_channels: int):
        self.n_window = int(n_window)
        self._buf = np.zeros((self.n_window, n_channels))
        self.n_seen = 0
        self.n_valid = 0

    def push(self, row: np.ndarray) -> None:
        self.push_many(np.asarray(row)[None])

    def push_many(self, rows: np.ndarray) -> None:
        """``rows`` (L, p), L ≤ ``n_window`` (the rows written stay distinct)."""
        self._buf[(self.n_seen + np.arange(rows.shape[0])) % self.n_window] = rows
        self.n_seen += rows.shape[0]
        self.n_valid += rows.shape[0]

    def clear(self) -> None:
        """Forget the rows kept (after a gap past the filter's memory they are no data of the present sea)."""
        self.n_valid = 0

    def window(self, n: int | None = None) -> np.ndarray:
        """The last ``n`` samples (m, p) (None: all kept), oldest first."""
        kept = min(self.n_valid, self.n_window)
        m = kept if n is None else min(n, kept)
        end = self.n_seen % self.n_window
        idx = (end - m + np.arange(m)) % self.n_window
        return self._buf[idx]


def lattice_nodes(cfg: AdaptiveConfig, lateral: bool) -> tuple[np.ndarray, np.ndarray]:
    """(ωm nodes rad/s, geometric over ``wm_range_rad_s`` with ratio ``wm_ratio``; |φ| nodes rad, every
    ``phi_step_rad``, for the lateral group away from 0 and π, where it is not excited)."""
    lo, hi = cfg.wm_range_rad_s
    n_wm = int(math.floor(math.log(hi / lo) / math.log(cfg.wm_ratio))) + 1
    wm_nodes = lo * cfg.wm_ratio ** np.arange(n_wm)
    step = cfg.phi_step_rad
    if lateral:  # |sin φ| ≥ sin 1°: the lateral group is not excited at 0 and π
        phi_nodes = np.arange(step, math.pi - 0.5 * step, step)
    else:
        phi_nodes = np.arange(0.0, math.pi + 0.5 * step, step)
    return wm_nodes, phi_nodes


def low_frequency_bins(lf_dofs: Sequence[str], *, n_window: int, dt_s: float, band_rad_s: tuple[float, float],
                       min_samples: int) -> tuple[tuple[str, ...], FrequencyBins | None]:
    """The low-frequency error states' DOFs and bins: none where the window holds too few bins in the band."""
    if not lf_dofs:
        return (), None
    try:
        bins = FrequencyBins.make(n=n_window, dt=dt_s, lo=band_rad_s[0], hi=band_rad_s[1], min_samples=min_samples)
    except Exception as exc:  # noqa: BLE001 - too few low-frequency bins in this window: no LF states
        LOG.info("adaptive-kf: no low-frequency error states (%s)", exc)
        return (), None
    return tuple(lf_dofs), bins


@dataclass(frozen=True, eq=False)
class SeaFit:
    """One refit's result: ``theta`` the sea to design the filter at, ``unit`` its unit-Hs model (one system),
    ``redesign`` whether the filter is to be redesigned at ``theta``; the estimates reported: ``wm`` (rad/s),
    ``wm_sigma``, ``phi`` (|φ| rad), ``phi_sigma`` (its bound: the Cramér–Rao one, or half the likelihood-ratio
    interval over 1.96 where that reaches a fold), ``phi_interval``, ``hs`` (m), ``hs_sigma``, ``segments`` (the
    periodograms averaged), ``t`` (s), ``sec`` the second system kept (or None)."""

    theta: SeaTheta
    unit: StateSpace
    redesign: bool
    wm: float
    wm_sigma: float
    phi: float
    phi_sigma: float
    phi_interval: tuple[float, float]
    hs: float
    hs_sigma: float
    segments: float
    t: float
    sec: tuple | None


class SeaIdentifier:
    """The sea fit of ``adaptive-kf`` (module docstring).  ``cfg`` the config; ``sea_model`` builds the models;
    ``build_long_crested(wm, phi)`` the lattice's unit-Hs models; ``channels``; ``noise_density`` (p,) the
    measurement noise's two-sided density per rad/s; ``n_window`` samples of a window; ``dt_s`` s; ``lateral``;
    ``lf_bins`` the low-frequency bins (None: no low-frequency states)."""

    def __init__(self, cfg: AdaptiveConfig, sea_model: SeaModel, *, build_long_crested: Callable[[float, float], Any],
                 channels: Sequence[str], noise_density: np.ndarray, n_window: int, dt_s: float, lateral: bool,
                 lf_bins: FrequencyBins | None):
        self.cfg = cfg
        self.sea_model = sea_model
        self.channels = tuple(channels)
        self.noise_density = noise_density
        self.n_window = int(n_window)
        wm_nodes, phi_nodes = lattice_nodes(cfg, lateral)
        self.bins = FrequencyBins.make(n=self.n_window, dt=dt_s, lo=cfg.band_rad_s[0], hi=cfg.band_rad_s[1],
                                       min_samples=int(round(cfg.first_fit_s / dt_s)))
        self.lf_bins = lf_bins
        lf_dofs = sea_model.lf_dofs
        self._lf_chan = np.array([self.channels.index(d) for d in lf_dofs], dtype=int)
        self.lf_loglik_ratio = np.zeros(len(lf_dofs))
        rows = self.channels
        self.lattice = SeaLattice(build=build_long_crested, rows=lambda m: m.output_rows(rows), bins=self.bins,
                                  noise_density=noise_density, wm_nodes=wm_nodes, phi_nodes=phi_nodes)
        self.memory = SeaMemory(window_s=cfg.window_s, memory_s=cfg.memory_s, dt=dt_s, n_window=self.n_window,
                                min_samples=self.bins.min_samples, change_threshold=cfg.change_threshold,
                                forget_s=cfg.forget_s, short_test_s=cfg.short_test_s,
                                short_threshold=cfg.short_threshold, post_change=cfg.post_change,
                                short_every=cfg.short_every, short_steps=cfg.short_steps)
        if cfg.short_test_s is not None:  # the window and the short record alternate: keep both lengths' spectra
            self.lattice.keep_lengths = 2
        self.next_segment = cfg.window_s
        self.next_fit = cfg.first_fit_s
        self.last: SeaFit | None = None
        self.n_fits = 0
        self.n_redesigns = 0
        self.model_error_lr = 0.0
        self._last_global = -math.inf
        self._node: tuple[int, int] | None = None
        self._q_whole = np.zeros(len(sea_model.error_dofs))  # the model-error q of the last whole-window fit
        self._unit_cache: tuple | None = None  # ((wm, phi), the unit model of the design point)
        self._me_spectra = None  # ((wm, phi, record length), [M_sea, M_error_1 …])
        self._lf_spectra = None  # ((model id, record length), (inputs, J, p, p) densities, the model)
        self._lf_kernels: dict[int, tuple] = {}  # record length -> (the LF bins' kernel, g)
        # the second system: its last lattice node (kept or not: the next local search's start), last ratio and
        # search time, and the lattice nodes' dominant components (sea_systems._dominant)
        self._sec_node = None
        self.second_lr = 0.0
        self._sec_last = -math.inf
        self._sec_dominant: dict = {}
        self.second_threshold = (cfg.second_system_threshold if cfg.second_system_threshold is not None
                                 else secondary_lr_threshold(wm_nodes.size * phi_nodes.size))

    @property
    def n_resets(self) -> int:
        """The sea changes declared so far."""
        return self.memory.n_resets

    @property
    def next_due(self) -> float:
        """The time (s) of the next stored window or refit."""
        return min(self.next_segment, self.next_fit)

    def resume(self, t: float) -> None:
        """After a gap past the filter's memory, at ``t`` s: the next stored window and fit as at a start, a
        window and a first fit's time after ``t`` (the buffer was cleared)."""
        self.next_segment = t + self.cfg.window_s
        self.next_fit = t + self.cfg.first_fit_s

    def store(self, t: float, window: np.ndarray) -> None:
        """Store the periodograms of the window ``window`` (m, p) ending at ``t`` s."""
        self.next_segment = self.memory.store(t, window, self.bins, self.lf_bins)

    def _unit_of(self, theta: SeaTheta) -> StateSpace:
        if self._unit_cache is None or self._unit_cache[0] != (theta.wm, theta.phi):
            self._unit_cache = ((theta.wm, theta.phi), self.sea_model.unit(theta.wm, theta.phi))
        return self._unit_cache[1]

    def fit(self, t: float, buffer: MeasurementBuffer, current: SeaTheta) -> SeaFit:
        """The refit at ``t`` s on ``buffer``'s data, against the filter's current sea ``current`` (the design's:
        it decides whether to redesign and is kept where the estimate did not move)."""
        cfg = self.cfg
        self.next_fit = t + cfg.refit_s
        glob = t - self._last_global >= cfg.global_every_s or self._node is None
        if glob:
            self._last_global = t
        # the record, the stored windows and the change tests (:class:`~.likelihood.memory.SeaMemory`)
        sel = self.memory.select(t, self.lattice, buffer.window, n_seen=buffer.n_valid, node=self._node,
                                 global_search=glob)
        fit, D, weight, win, lf_mem = sel.fit, sel.D, sel.weight, sel.win, (sel.lf_scale, sel.lf_mem)
        self._node = (fit.i_wm, fit.i_phi)
        self.n_fits += 1
        # off the lattice: Fisher scoring on the local spectra; Cramér–Rao bounds from its information
        wm_r, phi_r, s_r, Fi = self.lattice.refine(fit.i_wm, fit.i_phi, D, weight=weight, s0=fit.s)
        fit = LatticeFit(i_wm=fit.i_wm, i_phi=fit.i_phi, s=s_r, wm=wm_r, phi=phi_r, loglik=fit.loglik,
                         n_evaluated=fit.n_evaluated)
        try:
            crb = np.linalg.inv(Fi)
            sig = np.sqrt(np.maximum(np.diag(crb), 0.0))
        except np.linalg.LinAlgError:
            sig = np.full(3, np.inf)
        # |φ| resolved? the likelihood-ratio interval along φ: where it reaches head (or following) seas
        # the local bound is not the whole story (|φ| is folded at 0 and π, the likelihood is flat there)
        # (walked only where the local bound reaches a fold that the lattice holds: heave-pitch's 0 and π)
        nodes = self.lattice.phi_nodes
        near_head = nodes[0] <= 1e-9 and fit.phi - 3.0 * sig[1] < cfg.phi_step_rad
        near_follow = nodes[-1] >= math.pi - 1e-9 and fit.phi + 3.0 * sig[1] > math.pi - cfg.phi_step_rad
        if near_head or near_follow:
            phi_lo, phi_hi = self.lattice.heading_interval(D, weight=weight, i=fit.i_wm, k=fit.i_phi)
        else:
            phi_lo, phi_hi = fit.phi - 1.96 * float(sig[1]), fit.phi + 1.96 * float(sig[1])
        unresolved = (phi_lo <= 1e-9) or (phi_hi >= math.pi - 1e-9)
        phi_sigma = float(sig[1])
        if unresolved:  # report the interval's half-width as the bound, as a 1σ figure
            phi_sigma = max(phi_sigma, 0.5 * (phi_hi - phi_lo) / 1.96, cfg.max_heading_sigma_rad * (1 + 1e-9))
        # model error and Hs at the refined point (its model is built only when the point moved)
        d0 = current
        moved = (abs(math.log(fit.wm / d0.wm)) > cfg.redesign_rel or abs(fit.phi - d0.phi) > cfg.redesign_phi_rad
                 or self.n_redesigns == 0)
        unit = self.sea_model.unit(fit.wm, fit.phi) if moved else None
        wm, phi = (fit.wm, fit.phi) if moved else (d0.wm, d0.phi)
        ref = unit if unit is not None else self._unit_of(d0)
        s, q = self._fit_model_error(wm, phi, ref, D, weight, win)
        sec, scales, lf_unit = None, s, ref
        if cfg.second_system:  # a second wave system
            sec, s, q, wm, phi, ref, fit = self._fit_second(t, D, weight, s, q, wm, phi, ref, fit, glob, d0.sec)
            moved = moved or sec != d0.sec or (wm, phi) != (d0.wm, d0.phi)
            if sec is not None:
                lf_unit = self.sea_model.two_system_unit(wm, phi, ref, sec[:2])
                scales = np.array([s, sec[2] ** 2])
        # the drift below the wave band is not the sea: with the change tracking its fit keeps the whole window
        # and its stored windows (:meth:`~.likelihood.memory.SeaMemory.select`)
        q_lf = self._fit_low_frequency(buffer.window() if cfg.post_change else win, lf_mem, sel.lf_weight, lf_unit,
                                       scales, q)
        hs = math.sqrt(s)
        if sec is not None:  # two systems: the primary's point is the joint fit's
            fit = LatticeFit(i_wm=fit.i_wm, i_phi=fit.i_phi, s=s, wm=wm, phi=phi, loglik=fit.loglik,
                             n_evaluated=fit.n_evaluated)
        q_old = d0.q
        q_moved = np.any(np.abs(q - q_old) > cfg.redesign_rel * np.maximum(q_old, 1e-300) + 1e-300) and (
            np.any(q > 0) or np.any(q_old > 0))
        lf_moved = bool(np.any(q_lf > 0) or np.any(d0.q_lf > 0)) and np.max(
            np.abs(np.log((q_lf + 1e-300) / (d0.q_lf + 1e-300))), initial=0.0) > math.log1p(0.25)
        redesign = bool(moved or abs(math.log(hs / d0.hs)) > cfg.redesign_rel or lf_moved or (q_moved and np.max(
            np.abs(np.log((q + 1e-300) / (q_old + 1e-300)))) > math.log1p(0.25)))
        if redesign:
            self._unit_cache = ((wm, phi), ref)
            self.n_redesigns += 1
        self.last = SeaFit(theta=SeaTheta(wm=wm, phi=phi, hs=hs, q=np.asarray(q, dtype=float).copy(),
                                          q_lf=np.maximum(np.asarray(q_lf, dtype=float), 0.0).copy(), sec=sec),
                           unit=ref, redesign=redesign, wm=fit.wm, wm_sigma=float(sig[0]), phi=fit.phi,
                           phi_sigma=phi_sigma, phi_interval=(phi_lo, phi_hi), hs=hs,
                           hs_sigma=float(sig[2]) / (2.0 * hs), segments=float(D.shape[0]), t=t, sec=sec)
        return self.last

    def _fit_model_error(self, wm: float, phi: float, ref: StateSpace, D: np.ndarray, weight: float,
                         win: np.ndarray) -> tuple[float, np.ndarray]:
        """(Hs² m², the model-error intensities q (d,)) at (ωm, |φ|) (``ref`` its unit model) on the segments ``D``;
        sets :attr:`model_error_lr`.  A record cut short by a change (``win`` shorter than a window) cannot clear
        a model-error alarm, nor the model-error term, that a whole window supported (the model's error is the
        model's, not the sea's)."""
        cfg = self.cfg
        nd = self.noise_density
        # the smoothed spectra of the sea input and the model-error inputs at (wm, phi): the same until
        # the design point or the record length changes, so kept from the last refit that built them
        key = (wm, phi, self.lattice.m)
        if self._me_spectra is None or self._me_spectra[0] != key:
            rows = ref.output_rows(self.channels)
            kern = self.lattice.kernel()
            E = model_error_inputs(ref, self.sea_model.error_dofs)
            # one solve for the sea input and the model-error inputs (unit intensity; the sea's is W)
            R = unit_response(ref, rows, self.bins.fine, inputs=np.hstack([ref.G, E]),
                              intensity=np.concatenate([np.diag(ref.W), np.ones(E.shape[1])]))
            self._me_spectra = (key, self.sea_model.input_spectra(kern, R, ref.G.shape[1],
                                                                  E.shape[1] if cfg.model_error else 0))
        M_u = self._me_spectra[1][0]
        theta = np.array([profile_scale(M_u, nd, D, weight=weight)])
        s, q = float(theta[0]), np.zeros(len(self.sea_model.error_dofs))
        cut = win.shape[0] < self.n_window and math.isfinite(self.memory.start)
        me_lr_held = self.model_error_lr if cut else 0.0
        lr = 0.0
        if cfg.model_error:
            M_all = self._me_spectra[1]
            th_q, _ = fit_scale_and_model_error(M_all, nd, D, weight=weight, s0=s)
            if np.any(th_q[1:] > 0):
                # keep the model-error term only where the likelihood supports it: the ratio against the
                # fit without it (Hs alone) must exceed ``model_error_threshold``
                lr = (whittle_loglik(M_all, th_q, nd, D, weight=weight)
                      - whittle_loglik([M_u], theta, nd, D, weight=weight))
                if lr >= cfg.model_error_threshold:
                    s, q = float(th_q[0]), th_q[1:].copy()
        self.model_error_lr = max(lr, me_lr_held)
        if cut and cfg.hold_model_error:
            q = np.maximum(q, self._q_whole)
        elif not cut:
            self._q_whole = q
        return s, q

    def _fit_second(self, t: float, D: np.ndarray, weight: float, s: float, q: np.ndarray, wm: float, phi: float,
                    ref: StateSpace, fit: LatticeFit, glob: bool, current_sec: tuple | None):
        """The second system at this refit.  ``D`` (K, J, p) the segments, ``s`` = Hs₁² and ``q`` the one-system
        fit at (``wm``, ``phi``) (its unit model ``ref``, lattice fit ``fit``); ``current_sec`` the design's.

        Returns (sec, s, q, wm, phi, ref, fit): sec = (ωm₂, |φ₂|, Hs₂, i₂, k₂) or None (not kept: the other values
        unchanged); where kept, the primary's point is its lattice node when the joint fit moved it, and s, q the
        joint fit's.  A kept secondary whose node and Hs₂ (within ``redesign_rel``) did not move is returned as
        the current design's, so that it does not force a redesign."""
        cfg = self.cfg
        if current_sec is None and t - self._sec_last < cfg.second_every_s and not glob:
            return None, s, q, wm, phi, ref, fit  # no second system now: searched every ``second_every_s``
        self._sec_last = t
        spectra = self._me_spectra[1]
        E = list(spectra[1:]) if cfg.model_error else []
        theta1 = np.concatenate([[s], q if cfg.model_error else np.zeros(0)])
        tf = fit_two_systems(self.lattice, spectra[0], E, self.noise_density, D, weight=weight, theta1=theta1,
                             node1=(fit.i_wm, fit.i_phi), start2=self._sec_node, global_search=glob,
                             rounds=8 if glob else 2, cache=self._sec_dominant, gate=0.5 * self.second_threshold)
        self.second_lr = tf.lr
        # the search starts from the last secondary node, kept or not (globally every ``global_every_s``)
        self._sec_node = tf.secondary if tf.secondary[0] >= 0 else None
        if tf.secondary[0] < 0 or tf.lr < self.second_threshold or tf.theta[1] <= 0.0:
            return None, s, q, wm, phi, ref, fit
        prim, secn, s, s2 = tf.primary, tf.secondary, float(tf.theta[0]), float(tf.theta[1])
        if s2 > s:  # the primary is the larger system (its ship block is the model's, its sea is ``sea.*``)
            prim, secn, s, s2 = secn, prim, s2, s
        self._sec_node = secn
        i2, k2 = secn
        lat = self.lattice
        hs2 = math.sqrt(s2)
        if prim != (fit.i_wm, fit.i_phi):  # the primary moved to another lattice node
            wm, phi = float(lat.wm_nodes[prim[0]]), float(lat.phi_nodes[prim[1]])
            ref = self.sea_model.unit(wm, phi)
        q = np.asarray(tf.theta[2:], dtype=float).copy() if cfg.model_error else q
        old = current_sec
        if old is not None and old[3:] == (i2, k2) and abs(math.log(hs2 / old[2])) <= cfg.redesign_rel:
            return old, s, q, wm, phi, ref, fit
        return (float(lat.wm_nodes[i2]), float(lat.phi_nodes[k2]), hs2, i2, k2), s, q, wm, phi, ref, fit

    def _fit_low_frequency(self, win: np.ndarray, lf_mem: tuple[float, list], weight: float, unit: StateSpace,
                           s, q_force: np.ndarray) -> np.ndarray:
        """The low-frequency error intensities q_lf (n_lf,) from the window ``win`` (m, p) and the stored windows
        ``lf_mem`` (the current record's scale, the stored windows scaled as the sea fit's
        :class:`~.likelihood.memory.Selection`), over the fitted model's own density there (``unit`` the unit-Hs
        model, ``s`` = Hs² m², ``q_force`` the force model error), each kept where its log-likelihood ratio
        against zero reaches ``model_error_threshold`` (the same test as the force model error).  With a second
        wave system ``unit`` is the two-system unit model and ``s`` = (Hs₁², Hs₂²)."""
        if self.lf_bins is None:
            return np.zeros(0)
        m = win.shape[0]
        if m not in self._lf_kernels:  # the taper's spectral window and g of a record length: a few lengths only
            kern = self.lf_bins.kernel(m)
            self._lf_kernels[m] = (kern, low_frequency_density(self.lf_bins, m, self.sea_model.lf_corner_rad_s,
                                                               kernel=kern))
        kern, g = self._lf_kernels[m]
        key = (id(unit), m)
        if self._lf_spectra is None or self._lf_spectra[0] != key:
            E = model_error_inputs(unit, self.sea_model.error_dofs)
            R = unit_response(unit, unit.output_rows(self.channels), self.lf_bins.fine,
                              inputs=np.hstack([unit.G, E]),
                              intensity=np.concatenate([np.diag(unit.W), np.ones(E.shape[1])]))
            self._lf_spectra = (key, np.stack(self.sea_model.input_spectra(kern, R, unit.G.shape[1], E.shape[1])),
                                unit)
        th = np.concatenate([np.atleast_1d(s), q_force])
        B = np.tensordot(th, self._lf_spectra[1], axes=1)  # (J, p, p)
        d_lf, _ = periodogram(win, self.lf_bins)
        D = np.stack([lf_mem[0] * d_lf] + lf_mem[1])
        q, lr = fit_low_frequency(D, self.noise_density, g, self._lf_chan, weight=weight, base=B)
        self.lf_loglik_ratio = lr
        return np.where(lr >= self.cfg.model_error_threshold, q, 0.0)

    def sea_extras(self, guess: dict[str, float]) -> dict[str, float]:
        """The per-sample ``sea.*`` extras of the last fit (the default ``guess`` before the first): ``sea.wm``,
        ``sea.wm.sigma``, ``sea.hs``, ``sea.hs.sigma``, ``sea.heading`` (NaN where its bound exceeds
        ``max_heading_sigma_rad``), ``sea.heading.sigma``, ``sea.fit_segments``; with ``second_system``
        ``sea2.wm``, ``sea2.hs``, ``sea2.heading`` (NaN where none is kept) and ``sea2.loglik_ratio``."""
        f = self.last
        if f is None:
            out = {"sea.wm": guess["wm_rad_s"], "sea.wm.sigma": math.nan, "sea.hs": guess["hs_m"],
                   "sea.hs.sigma": math.nan, "sea.heading": abs(guess["heading_rad"]), "sea.heading.sigma": math.nan,
                   "sea.fit_segments": 0.0}
            sec = None
        else:
            heading = f.phi if f.phi_sigma <= self.cfg.max_heading_sigma_rad else math.nan
            out = {"sea.wm": f.wm, "sea.wm.sigma": f.wm_sigma, "sea.hs": f.hs, "sea.hs.sigma": f.hs_sigma,
                   "sea.heading": heading, "sea.heading.sigma": f.phi_sigma, "sea.fit_segments": f.segments}
            sec = f.sec
        if self.cfg.second_system:
            sec = sec or (math.nan,) * 3
            out.update({"sea2.wm": sec[0], "sea2.hs": sec[2], "sea2.heading": sec[1], "sea2.loglik_ratio": self.second_lr})
        return out

    def second_summary(self, current_sec: tuple | None) -> dict | None:
        """``sea_estimate()["second_system"]`` for the design's second system ``current_sec``: kept, its ωm₂
        (rad/s), |φ₂| (rad, report convention), Hs₂ (m), the last log-likelihood ratio and the threshold; None with
        ``second_system`` off.  The primary's σ in ``sea_estimate`` stay the one-system fit's Cramér–Rao bounds."""
        if not self.cfg.second_system:
            return None
        d = current_sec
        return {"kept": d is not None, "wm_rad_s": None if d is None else d[0], "heading_rad": None if d is None else d[1],
                "hs_m": None if d is None else d[2], "loglik_ratio": float(self.second_lr),
                "threshold": float(self.second_threshold)}
