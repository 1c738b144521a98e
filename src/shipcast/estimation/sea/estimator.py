"""``adaptive-kf``: a Kalman filter that learns the sea (ωm, Hs, |φ|) and its own model error online.

It knows the ship's speed (``ctx.speed_m_s``), the channels and their noise, and builds every model
through the vessel (``ctx.vessel_object.filter_model``).  The sea is the run's secret.

How (details and measurements in docs/validation_adaptive.md):

1. **Start** from the documented default guess :data:`DEFAULT_GUESS` (ωm 0.6 rad/s, Hs 2.5 m,
   |φ| 60°; overridable by the ``wm0_rad_s``, ``hs0_m``, ``heading0_rad`` params), a steady-state
   Kalman filter of the report's model there, started at x̂ = 0 with the stationary covariance.
2. **Every** ``refit_s`` (60 s) **fit the sea** by windowed Whittle maximum likelihood
   (:mod:`shipcast.estimation.sea_fit`): the Hann-tapered periodograms of the last ``window_s``
   (600 s) of measurements, averaged with the stored periodograms of earlier windows (every
   ``window_s``/2, at most ``memory_s`` back) unless a likelihood-ratio test says the sea has
   changed (the window against the memory, and the last ``short_test_s`` against the fit in use; after
   a change only the data since it: :class:`~shipcast.estimation.sea_memory.SeaMemory`), are fitted over a lattice of unit-Hs models in (ωm, |φ|) with Hs profiled out; then a
   parabola per axis refines the lattice node.  σ of each estimate is its Cramér–Rao bound from the
   Fisher information of the same likelihood.  **|φ|**: port and starboard seas give the same motion
   statistics (the lateral forces are ∝ sin φ), so the heading estimated is |φ| ∈ [0, π]; where its
   bound exceeds ``max_heading_sigma_rad`` (head seas for heave-pitch) ``sea.heading`` is NaN and
   ``sea.heading.sigma`` is the bound.
3. **Model error**: at the fitted design point, white force noise of intensity q_d ≥ 0 per DOF
   (:func:`~shipcast.estimation.sea_fit.model_error_inputs`) is fitted by the same likelihood, jointly
   with Hs, and kept only where its log-likelihood ratio against Hs alone exceeds
   ``model_error_threshold`` (6: under a right model twice the ratio of this boundary test is
   asymptotically a χ̄² mixture of χ²₀…χ²₃ with weights 1/8, 3/8, 3/8, 1/8, so P(ratio > 6) ≈ 2e-3 per
   fit; the largest ratio over twelve model-consistent hours was 3.6, docs/validation_adaptive.md).
   Where the model is right q = 0 and the filter is the matched one; where it is not, the fitted q
   enlarges the filter's covariance and gain to what the measured spectra support.
   **Below the wave band** (``lf_band_rad_s``, 0.005–0.15 rad/s, where the report's model has no power)
   the truth's sway and yaw can drift (second-order and nonlinear forces the model lacks).  One
   first-order state per DOF of ``lf_dofs`` (sway, yaw; ẋ = −a x + w, a = ``lf_corner_rad_s`` 0.02 rad/s,
   added to the DOF's output) takes it, its intensity fitted channel by channel by the Whittle likelihood
   of the low-frequency bins (:func:`~shipcast.estimation.sea_fit.fit_low_frequency`) and kept under the
   same threshold (for one boundary parameter P(ratio > 6) = P(χ²₁ > 12)/2 ≈ 3e-4).  Without it the
   filter read the drift as wave motion and carried it into its yaw estimate.
4. **Redesign** the filter when the estimate moved (a relative change of ``redesign_rel`` in ωm,
   Hs or q, or ``redesign_phi_rad`` in |φ|), and re-filter the last ``refilter_s`` (240 s) of data with
   the new gain so that the state is the new model's; the σ-matching EWMA restarts from the new design's
   innovations over the second half of it (the first half is the state's transient from x = K z₀: with
   120 s in all, the transient inflated the restart and roll error/σ fell to 0.69 on a 20-min
   ωm-mismatch record; with 240 s, 0.85, both at ``matching_z`` 2.5).
5. **σ matching**: each DOF's variance is multiplied by λ of the channel that measures it, from the
   channel's innovation ratio r (an EWMA of ν²/S over ``matching_s``, restarted at each redesign):
   λ = 1 + (r − 1)·S/(HP⁻Hᵀ), the prior error that the innovations' excess implies, where r − 1 is
   significant and the channel resolves it; else λ = max(1, r) (:meth:`AdaptiveKF._gain_of`).  The
   excess is added as an error independent of the other DOFs' (the correlations fall).
6. **Integrity**: degraded (``extras["integrity"]`` = 1) when the windowed NIS ratio of the last
   ``integrity_window_s`` exceeds ``integrity_threshold`` or a channel was missing for half of it
   (:class:`~shipcast.estimation.integrity.IntegrityMonitor`; the gross failures, within seconds), or
   when one channel's innovation ratio ν²/S, averaged over ``matching_s`` (300 s), exceeds
   1 + ``channel_threshold`` (0.10): the slow test for a sensor that reads noise only, which the sea
   fit would otherwise explain away as a smaller sea; or when the last sea fit needed a model-error
   term with a log-likelihood ratio above ``integrity_model_error_lr`` (100): the model had to be
   corrected far beyond what sampling explains (a broken sensor whose misfit the model error absorbs,
   a sea the reduced-order model cannot describe).  ``extras["integrity.nis_window"]`` is the
   window's ratio, ``extras["integrity.model_error_lr"]`` the fit's ratio and
   ``extras["innovation_ratio.<channel>"]`` the per-channel ones.

Missing samples (NaN) are skipped channel by channel with the time-varying covariance, which
converges back to the steady one (then the steady gain is used again).

``update_many`` (the batch path the testbench uses) equals ``update`` + ``predict`` per sample to
round-off; it filters the runs of complete steady samples between fits in bulk.

Extras per sample: ``nis``, ``integrity``, ``integrity.nis_window``, ``sea.wm``, ``sea.wm.sigma``,
``sea.hs``, ``sea.hs.sigma``, ``sea.heading``, ``sea.heading.sigma`` (rad/s, m, rad; report φ
convention, |φ|), ``sea.fit_segments``.  :meth:`AdaptiveKF.sea_estimate` gives the final values for
``scores.sea_estimate``.
"""

from __future__ import annotations

import contextlib
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from threadpoolctl import ThreadpoolController

from ...statespace import StateSpace
from ..kalman import DiscreteFilter, design_discrete
from ..kalman.predictor import transition_matrices
from ..protocol import Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast, positive_param
from .filter import BatchPath, inflate_variances
from .forces import ADAPTIVE_FORCE_MODELS, AdaptiveModels
from .integrity import IntegrityMonitor
from .second import SecondSystem
from .report import SeaReport
from .likelihood.whittle import (FrequencyBins, LatticeFit, SeaLattice, fit_scale_and_model_error, model_error_inputs,
                      profile_scale, unit_response, whittle_loglik)
from .likelihood.memory import SeaMemory
from .model import Spreading, fold_heading
from .lowfreq import LowFrequency

LOG = logging.getLogger(__name__)

__all__ = ["AdaptiveKF", "DEFAULT_GUESS", "make_adaptive_kf", "NAME"]

NAME = "adaptive-kf"
VERSION = "1"
#: the documented default guess of the sea: deliberately none of the shipped scenarios' seas
DEFAULT_GUESS = {"wm_rad_s": 0.6, "hs_m": 2.5, "heading_rad": math.radians(60.0)}
_LATERAL = ("sway", "roll", "yaw")


def _positive(name: str, value, unit: str) -> float:
    return positive_param(NAME, name, value, unit)


@dataclass(frozen=True)
class _Design:
    """One steady-state filter at a design point (SI): the model (with the model-error inputs),
    its discrete filter, and the precomputed products the per-sample step needs."""

    wm: float
    phi: float
    hs: float
    q: np.ndarray
    model: StateSpace
    filt: DiscreteFilter
    F: np.ndarray  # (I − K H) Φ
    Sinv: np.ndarray
    Sdiag_inv: np.ndarray  # 1 / diag(S)
    C_out: np.ndarray  # (k_dofs, n) output rows of the estimated DOFs
    out_var: np.ndarray  # (k_dofs,) diag(C P_post Cᵀ)
    q_lf: np.ndarray  # (n_lf,) intensities of the low-frequency error states
    amp: np.ndarray  # (p,) S_cc / (H P⁻ Hᵀ)_cc: an innovation ratio r means a prior error 1 + (r − 1)·amp larger
    sec: tuple | None = None  # the second wave system (ωm₂ rad/s, |φ₂| rad, Hs₂ m), None: one system


class AdaptiveKF(BatchPath, SecondSystem, Spreading, LowFrequency, SeaReport):
    """The ``adaptive-kf`` estimator (see the module docstring).  Keyword parameters (SI):

    ``window_s`` fit window (600 s); ``refit_s`` period of the sea fit (60 s); ``first_fit_s`` time of
    the first fit (120 s); ``memory_s`` how far back stored windows are averaged (3600 s);
    ``band_rad_s`` the fitted encounter-frequency band ([0.2, 3.0] rad/s); ``wm_range_rad_s`` and
    ``wm_ratio`` the ωm lattice (geometric, [0.3, 1.6] rad/s, ratio 1.03); ``phi_step_rad`` the |φ|
    lattice step (5°); ``global_every_s`` period of the global (coarse-lattice) search (300 s);
    ``change_threshold`` the log-likelihood ratio that declares a new sea (12, χ²₃/2 at p ≈ 1e-5);
    ``short_test_s`` (None: off, the default; 240 s follows a changing sea within 5 min where the model
    is right, for 3–4 µs a measurement and a false change alarm about every 6 h of steady sea,
    docs/validation_adaptive.md) and ``short_threshold`` (8: measured P ≈ 0.3 % per refit on steady
    model-consistent seas; 0.3 % also with the restricted climb) the short-record change test, ``short_steps`` (1)
    the moves of its lattice climb from the fit's node (a lower bound of its ratio: 60 moves cost 4 µs a
    measurement more and followed the same steps, docs/validation_adaptive.md), ``post_change`` (default: on with the short
    test) fit only the data since a change, ``forget_s`` (None: equal weights) the stored windows' forgetting time (:mod:`.sea_memory`);
    ``hold_model_error`` (True) a record cut short by a change keeps the last whole window's model-error term;
    ``model_error`` fit the model-error force noise (True) and ``model_error_threshold`` (6);
    ``lf_dofs`` (("sway", "yaw")), ``lf_corner_rad_s`` (0.02 rad/s), ``lf_band_rad_s`` ((0.005, 0.15) rad/s) the
    low-frequency error states; ``redesign_rel``, ``redesign_phi_rad``; ``refilter_s`` (240 s) the data re-filtered at a redesign;
    ``integrity_window_s`` (30 s), ``integrity_threshold`` (2.0), ``channel_threshold`` (0.10),
    ``integrity_model_error_lr`` (100),
    ``matching_s`` (300 s, the per-channel innovation average), ``sigma_matching`` (True: each DOF's
    variance × λ of its channel, :meth:`_gain_of`), ``matching`` ("prior": λ from the prior error's
    covariance matching; "innovation": λ = ν²/S) and ``matching_z`` (3) its significance, ``max_heading_sigma_rad`` (15°);
    ``wm0_rad_s``, ``hs0_m``, ``heading0_rad`` the default guess; ``second_system`` (False) a second long-crested
    wave system in the model, kept where the likelihood supports it, ``second_system_threshold`` (None: the Bonferroni
    bound of :func:`~shipcast.estimation.sea_systems.secondary_lr_threshold`) and ``second_every_s`` (600 s) its
    search period while none is kept (:mod:`~shipcast.estimation.adaptive_second`); ``spreading_s`` (None: a
    long-crested sea, the report's) the cos-2s exponent of a short-crested sea in the filter's model, as
    ``spreading_directions`` (3) Gauss directions each with its own independent excitation
    (:func:`~shipcast.estimation.sea_systems.sum_directions`; the (ωm, |φ|) search stays long-crested,
    :meth:`_model`): the measurements cannot resolve the spreading (the yaw hides under its sensor's noise), so it
    is the user's to give, from a wave radar, a buoy or a forecast; measured in docs/validation_adaptive.md
    *Short-crested sea in the model*; ``forces`` ("report", the default, or
    "fitted": the vessel's force filters fitted to the report-physics truth, from its (heading, ωm) grid cache,
    :mod:`~shipcast.estimation.adaptive_forces`; choose "fitted" where the truth is report physics or a real
    ship, "report" where it is the report's own model) and ``force_cache`` (that cache's folder; false: memory
    only); ``blas_threads`` (1) the BLAS threads
    the fits and the batch path may use (None: leave the BLAS pool as it is).  Why 1: the matrices are
    small (16 states, 3 channels, a few hundred bins), and a threaded OpenBLAS spends more time starting
    and spinning its threads than computing: on the 2-core development machine the amortised CPU cost
    was 225–247 µs per measurement with the default 2 threads against 39–45 µs with 1 (bench cost
    section).  The limit is scoped (threadpoolctl, restored on exit) and process-wide while it holds.
    """

    _estimator_name = NAME

    def __init__(self, **params: Any):
        p = dict(params)
        self.window_s = _positive("window_s", p.pop("window_s", 600.0), "s")
        self.refit_s = _positive("refit_s", p.pop("refit_s", 60.0), "s")
        self.first_fit_s = _positive("first_fit_s", p.pop("first_fit_s", 120.0), "s")
        self.memory_s = _positive("memory_s", p.pop("memory_s", 3600.0), "s")
        band = p.pop("band_rad_s", (0.2, 3.0))
        self.band = (_positive("band_rad_s[0]", band[0], "rad/s"), _positive("band_rad_s[1]", band[1], "rad/s"))
        wr = p.pop("wm_range_rad_s", (0.3, 1.6))
        self.wm_range = (_positive("wm_range_rad_s[0]", wr[0], "rad/s"), _positive("wm_range_rad_s[1]", wr[1], "rad/s"))
        self.wm_ratio = _positive("wm_ratio", p.pop("wm_ratio", 1.05), "")
        if self.wm_ratio <= 1.0:
            raise EstimatorError(f"estimator {NAME!r}: param wm_ratio must be > 1, got {self.wm_ratio!r}")
        self.phi_step = _positive("phi_step_rad", p.pop("phi_step_rad", math.radians(7.5)), "rad")
        self.global_every_s = _positive("global_every_s", p.pop("global_every_s", 600.0), "s")
        self.change_threshold = _positive("change_threshold", p.pop("change_threshold", 12.0), "")
        # the stored windows' forgetting and the short-record change test (:mod:`.sea_memory`)
        # (defaults chosen by measurement, docs/validation_adaptive.md *Changing sea*; None / False: off)
        fs, sts = p.pop("forget_s", None), p.pop("short_test_s", None)
        self.forget_s = None if fs is None else _positive("forget_s", fs, "s")
        self.short_test_s = None if sts is None else _positive("short_test_s", sts, "s")
        self.short_threshold = _positive("short_threshold", p.pop("short_threshold", 8.0), "")
        pc = p.pop("post_change", None)  # default: with the short test (the two make the change tracking)
        self.post_change = (self.short_test_s is not None) if pc is None else bool(pc)
        self.short_every = int(_positive("short_every", p.pop("short_every", 1), ""))
        self.short_steps = int(_positive("short_steps", p.pop("short_steps", 1), ""))
        self.hold_model_error = bool(p.pop("hold_model_error", True))
        self.model_error = bool(p.pop("model_error", True))
        self.model_error_threshold = _positive("model_error_threshold", p.pop("model_error_threshold", 6.0), "")
        self.matching_s = _positive("matching_s", p.pop("matching_s", 300.0), "s")
        self.sigma_matching = bool(p.pop("sigma_matching", True))
        self.matching = p.pop("matching", "prior")
        self.matching_z = _positive("matching_z", p.pop("matching_z", 3.0), "")
        if self.matching not in ("innovation", "prior"):
            raise EstimatorError(f"estimator {NAME!r}: param matching must be 'innovation' or 'prior', got {self.matching!r}")
        self.redesign_rel = _positive("redesign_rel", p.pop("redesign_rel", 0.03), "")
        self.redesign_phi = _positive("redesign_phi_rad", p.pop("redesign_phi_rad", math.radians(1.5)), "rad")
        self.refilter_s = _positive("refilter_s", p.pop("refilter_s", 240.0), "s")
        self.integrity_window_s = _positive("integrity_window_s", p.pop("integrity_window_s", 30.0), "s")
        self.integrity_threshold = _positive("integrity_threshold", p.pop("integrity_threshold", 2.0), "")
        self.channel_threshold = _positive("channel_threshold", p.pop("channel_threshold", 0.10), "")
        self.integrity_model_error_lr = _positive("integrity_model_error_lr",
                                                  p.pop("integrity_model_error_lr", 100.0), "")
        lf = p.pop("lf_dofs", ("sway", "yaw"))
        if isinstance(lf, str) or not all(isinstance(x, str) for x in lf):
            raise EstimatorError(f"estimator {NAME!r}: param lf_dofs must be a list of DOF names, got {lf!r}")
        self.lf_dofs = tuple(lf)
        self.lf_corner = _positive("lf_corner_rad_s", p.pop("lf_corner_rad_s", 0.02), "rad/s")
        lfb = p.pop("lf_band_rad_s", (0.005, 0.15))
        self.lf_band = (_positive("lf_band_rad_s[0]", lfb[0], "rad/s"), _positive("lf_band_rad_s[1]", lfb[1], "rad/s"))
        if self.lf_band[1] > self.band[0]:
            raise EstimatorError(f"estimator {NAME!r}: param lf_band_rad_s must lie below band_rad_s "
                                 f"({self.band[0]} rad/s), got {lfb!r}")
        self.max_heading_sigma = _positive("max_heading_sigma_rad", p.pop("max_heading_sigma_rad", math.radians(15.0)),
                                           "rad")
        self.guess = {"wm_rad_s": _positive("wm0_rad_s", p.pop("wm0_rad_s", DEFAULT_GUESS["wm_rad_s"]), "rad/s"),
                      "hs_m": _positive("hs0_m", p.pop("hs0_m", DEFAULT_GUESS["hs_m"]), "m"),
                      "heading_rad": float(p.pop("heading0_rad", DEFAULT_GUESS["heading_rad"]))}
        self.forces = p.pop("forces", "report")
        if self.forces not in ADAPTIVE_FORCE_MODELS:
            raise EstimatorError(f"estimator {NAME!r}: param forces must be one of "
                                 f"{', '.join(repr(f) for f in ADAPTIVE_FORCE_MODELS)}, got {self.forces!r}")
        self.force_cache = p.pop("force_cache", None)
        if self.force_cache not in (None, False) and not isinstance(self.force_cache, str):
            raise EstimatorError(f"estimator {NAME!r}: param force_cache must be a folder (a string), false (memory "
                                 f"only) or absent (the user cache folder), got {self.force_cache!r}")
        self._init_second(p, _positive)
        self._init_spreading(p, _positive)
        bt = p.pop("blas_threads", 1)
        if bt is not None and (isinstance(bt, bool) or not isinstance(bt, int) or bt < 1):
            raise EstimatorError(f"estimator {NAME!r}: param blas_threads must be a whole number >= 1 or None, got {bt!r}")
        self.blas_threads = bt
        if p:
            raise EstimatorError(f"estimator {NAME!r}: unknown param{'s' if len(p) > 1 else ''} {sorted(p)}")
        self._ctx: EstimatorContext | None = None

    # ------------------------------------------------------------------ start
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        """Build the lattice, the default-guess filter and the buffers (no randomness is used)."""
        vessel = ctx.vessel_object
        if vessel is None or not callable(getattr(vessel, "filter_model", None)):
            raise EstimatorError(f"estimator {NAME!r}: needs ctx.vessel_object with a filter_model(group, *, speed_m_s, "
                                 f"heading_rad, hs_m, wm_rad_s) method, got {type(vessel).__name__}")
        dt = float(ctx.dt_s)
        if not (math.isfinite(dt) and dt > 0):
            raise EstimatorError(f"estimator {NAME!r}: ctx.dt_s must be a positive sample period in s, got {ctx.dt_s!r}")
        self._ctx, self._vessel, self._dt = ctx, vessel, dt
        self._models = AdaptiveModels(vessel, ctx.group, speed=float(ctx.speed_m_s), forces=self.forces,
                                      cache_root=self.force_cache, name=NAME)
        self._blas = ThreadpoolController() if self.blas_threads is not None else None
        self._group = ctx.group
        self._channels = tuple(ctx.channels)
        self._dofs = ctx.dofs
        lateral = any(d in _LATERAL for d in self._dofs) or self._group != "heave-pitch"
        rd = []
        for ch in self._channels:
            v = ctx.noise_variance.get(ch)
            if v is None or not math.isfinite(float(v)) or float(v) < 0:
                raise EstimatorError(f"estimator {NAME!r}: ctx.noise_variance[{ch!r}] must be a variance >= 0 (SI^2), "
                                     f"got {v!r}")
            rd.append(float(v))
        self._lateral = lateral
        probe = self._model(self.guess["wm_rad_s"], self._clip_phi(self.guess["heading_rad"], lateral), 1.0)
        missing = [c for c in self._channels if c not in probe.output_names]
        if missing:
            raise EstimatorError(f"estimator {NAME!r}: channels {missing} are not outputs of the vessel's "
                                 f"{self._group!r} model ({', '.join(probe.output_names)})")
        nodof = [d for d in self._dofs if d not in probe.output_names]
        if nodof:
            raise EstimatorError(f"estimator {NAME!r}: outputs {nodof} are not motions of the {self._group!r} model")
        self._H = probe.output_rows(self._channels)
        self._n_sea_in = probe.G.shape[1]  # the wave inputs of one system (the directions of a short-crested sea)
        # a noise-free channel would make the innovation covariance singular: floor at 1e-12 of the
        # channel's model variance (numerically, an exact sensor)
        var = np.diag(self._H @ probe.stationary_covariance() @ self._H.T) * self.guess["hs_m"] ** 2
        self._Rd = np.maximum(np.array(rd), 1e-12 * np.maximum(var, 1e-300))
        self._Nd = self._Rd * dt / (2.0 * math.pi)  # two-sided noise density per rad/s
        self._E_dofs = tuple(d for d in self._dofs)
        # lattice
        lo, hi = self.wm_range
        n_wm = int(math.floor(math.log(hi / lo) / math.log(self.wm_ratio))) + 1
        wm_nodes = lo * self.wm_ratio ** np.arange(n_wm)
        if lateral:  # |sin φ| ≥ sin 1°: the lateral group is not excited at 0 and π
            phi_nodes = np.arange(self.phi_step, math.pi - 0.5 * self.phi_step, self.phi_step)
        else:
            phi_nodes = np.arange(0.0, math.pi + 0.5 * self.phi_step, self.phi_step)
        self._lateral = lateral
        self._n_win = max(int(round(self.window_s / dt)), 16)
        self._bins = FrequencyBins.make(n=self._n_win, dt=dt, lo=self.band[0], hi=self.band[1],
                                        min_samples=int(round(self.first_fit_s / dt)))
        # the low-frequency error states: measured DOFs among ``lf_dofs``, fitted below the wave band
        self._lf_dofs = tuple(d for d in self.lf_dofs if d in self._channels and d in self._dofs)
        self._lf_bins = None
        if self._lf_dofs:
            try:
                self._lf_bins = FrequencyBins.make(n=self._n_win, dt=dt, lo=self.lf_band[0], hi=self.lf_band[1],
                                                   min_samples=int(round(self.first_fit_s / dt)))
            except Exception as exc:  # noqa: BLE001 - too few low-frequency bins in this window: no LF states
                LOG.info("adaptive-kf: no low-frequency error states (%s)", exc)
                self._lf_dofs = ()
        self._lf_chan = np.array([self._channels.index(d) for d in self._lf_dofs], dtype=int)
        self._lf_lr = np.zeros(len(self._lf_dofs))
        self._lattice = SeaLattice(build=lambda w, f: self._models.build(w, f, 1.0), rows=lambda m: m.output_rows(self._channels),
                                   bins=self._bins, noise_density=self._Nd, wm_nodes=wm_nodes, phi_nodes=phi_nodes)
        # buffers: raw measurements (for the change test and re-filtering), imputed for the FFT
        self._buf = np.zeros((self._n_win, len(self._channels)))
        self._n_seen = 0
        self._memory = SeaMemory(window_s=self.window_s, memory_s=self.memory_s, dt=dt, n_window=self._n_win,
                                 min_samples=self._bins.min_samples, change_threshold=self.change_threshold,
                                 forget_s=self.forget_s, short_test_s=self.short_test_s,
                                 short_threshold=self.short_threshold, post_change=self.post_change,
                                 short_every=self.short_every, short_steps=self.short_steps)
        if self.short_test_s is not None:  # the window and the short record alternate: keep both lengths' spectra
            self._lattice.keep_lengths = 2
        self._next_segment = self.window_s
        self._next_fit = self.first_fit_s
        self._last_global = -math.inf
        self._node: tuple[int, int] | None = None
        self._fit: dict[str, float] = {}
        self.n_fits = 0
        self.n_redesigns = 0
        self.n_resets = 0
        self.n_bulk = 0  # samples filtered by update_many's bulk path
        self._unit_cache = None
        self._me_spectra = None  # ((wm, phi, record length), [M_sea, M_error_1 …])
        self._lf_spectra = None  # ((model id, record length), (inputs, J, p, p) densities, the model)
        self._lf_kernels: dict[int, tuple] = {}  # record length -> (the LF bins' kernel, g)
        self._start_second(wm_nodes.size * phi_nodes.size)
        # the default-guess design, started at x̂ = 0 with the stationary covariance
        self._design = self._make_design(self.guess["wm_rad_s"], self._clip_phi(self.guess["heading_rad"], lateral),
                                         self.guess["hs_m"], np.zeros(len(self._E_dofs)),
                                         q_lf=np.zeros(len(self._lf_dofs)))
        self._x = np.zeros(self._design.model.n_states)
        self._P = self._design.filt.X.copy()
        self._steady = False
        self._t = -math.inf
        self._pred_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        p = len(self._channels)
        self._monitor = IntegrityMonitor(window=max(int(round(self.integrity_window_s / dt)), 2), n_channels=p,
                                         threshold=self.integrity_threshold)
        self._out_idx = [ctx.outputs.index(d) for d in self._dofs]
        self._ratio = np.ones(p)
        # the innovation ratios for σ matching: the same EWMA, restarted at every redesign from the
        # re-filtered data (:meth:`_redesign`) so that it measures the current design only
        self._mratio = np.ones(p)
        self._mratio_k0, self._mratio_n0 = 0, 1.0
        self._channel_alarm = False
        self._me_lr = 0.0
        self._q_whole = np.zeros(len(self._E_dofs))  # the model-error q of the last whole-window fit
        self._alpha = min(1.0, dt / self.matching_s)
        self._ones = np.ones(len(self._dofs))
        self._zshape = (p,)
        self._all_used = np.ones(p, dtype=bool)
        self._dofs_only = tuple(ctx.outputs) == tuple(self._dofs)
        self._sig_cache = None
        self._ratio_keys = [f"innovation_ratio.{ch}" for ch in self._channels]
        self._ratio_cache = dict.fromkeys(self._ratio_keys, 1.0)
        self._sea_cache = self._sea_extras()
        self._dof_chan = np.array([self._channels.index(d) if d in self._channels else -1 for d in self._dofs])
        self._n_out = len(ctx.outputs)
        LOG.debug("adaptive-kf: %d x %d lattice, %d bins, window %d samples", wm_nodes.size, phi_nodes.size,
                  self._bins.omega.size, self._n_win)
        return EstimatorInfo(name=NAME, version=VERSION, estimates=self._dofs, has_sigma=True, ready_after_s=0.0,
                             notes={"default_guess": dict(self.guess), "heading": "|phi| (port/starboard mirror), "
                                    "report convention, rad", "method": "Whittle ML over a (wm, |phi|) lattice, Hs "
                                    "profiled; model-error force noise by likelihood", "forces": self.forces})

    def _clip_phi(self, phi: float, lateral: bool) -> float:
        return fold_heading(phi, lateral)

    def _make_design(self, wm: float, phi: float, hs: float, q: np.ndarray, unit: StateSpace | None = None,
                     q_lf: np.ndarray | None = None, sec: tuple | None = None) -> _Design:
        """The steady filter at (ωm rad/s, |φ| rad, Hs m) with model-error force intensities ``q`` and the
        low-frequency error states' intensities ``q_lf`` (None: the current design's).  The model is the
        vessel's, augmented by one first-order state lf.<dof> per DOF of ``lf_dofs`` (ẋ = −a x + w, added to
        the DOF's output; a = ``lf_corner_rad_s``): with q_lf = 0 it stays zero and the filter is the
        vessel model's own."""
        base = self._model(wm, phi, 1.0) if unit is None else unit
        W_sea = base.W * hs * hs
        if sec is not None:  # the second wave system (:mod:`~shipcast.estimation.sea_systems`) at Hs₂ = sec[2]
            r1 = base.G.shape[1]
            base = self._combined_unit(wm, phi, base, sec[:2])
            W_sea = sla.block_diag(W_sea, base.W[r1:, r1:] * sec[2] * sec[2])
        if q_lf is None:
            q_lf = self._design.q_lf if getattr(self, "_design", None) is not None else np.zeros(len(self._lf_dofs))
        q_lf = np.maximum(np.asarray(q_lf, dtype=float), 0.0)
        E = model_error_inputs(base, self._E_dofs)
        n, r, m = base.n_states, base.G.shape[1] + E.shape[1], len(self._lf_dofs)
        A = sla.block_diag(base.A, -self.lf_corner * np.eye(m))
        G = np.zeros((n + m, r + m))
        G[:n, :r] = np.hstack([base.G, E])
        G[n:, r:] = np.eye(m)
        W = sla.block_diag(W_sea, np.diag(np.maximum(q, 0.0)), np.diag(q_lf))
        C = np.hstack([base.C, np.zeros((base.C.shape[0], m))])
        for j, dof in enumerate(self._lf_dofs):
            C[base.output_index(dof), n + j] = 1.0
        blocks = dict(base.blocks)
        if m:
            blocks["low_frequency"] = slice(n, n + m)
        model = StateSpace(A=A, G=G, W=W, C=C, state_names=tuple(base.state_names) + tuple(f"lf.{d}" for d in self._lf_dofs),
                           output_names=base.output_names, output_units=base.output_units, group=base.group,
                           blocks=blocks, meta={**dict(base.meta), "hs": hs, "model_error_q": [float(v) for v in q],
                                                "low_frequency_q": [float(v) for v in q_lf]})
        filt = design_discrete(model, measured=self._channels, V=np.diag(self._Rd * self._dt), dt=self._dt)
        K, Pp, S = filt.steady_gain(np.ones(len(self._channels), dtype=bool))
        C_out = model.output_rows(self._dofs)
        return _Design(wm=wm, phi=phi, hs=hs, q=np.asarray(q, dtype=float).copy(), model=model, filt=filt,
                       F=np.ascontiguousarray(filt.F), Sinv=np.linalg.inv(S), Sdiag_inv=1.0 / np.diag(S), C_out=C_out,
                       out_var=np.einsum("kn,nm,km->k", C_out, filt.P_post, C_out), q_lf=q_lf.copy(),
                       amp=np.diag(S) / np.maximum(np.diag(S) - np.diag(filt.Rd), 1e-300 * np.diag(S)), sec=sec)

    # ------------------------------------------------------------------ per sample
    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        """One measurement vector ``z`` (p,) SI at ``t_s`` s (NaN = missing channel)."""
        if self._ctx is None:
            raise EstimatorError(f"estimator {NAME!r}: update before start")
        z = np.asarray(z, dtype=float)
        if z.shape != self._zshape:
            raise EstimatorError(f"estimator {NAME!r}: z must have shape {self._zshape} at t = {t_s:g} s, got {z.shape}")
        d = self._design
        f = d.filt
        x_prior = f.Phi @ self._x if self._n_seen else self._x
        zp = f.H @ x_prior
        total = float(z.sum())
        complete = total == total and total not in (math.inf, -math.inf)  # one test for no NaN and no inf
        if not complete and np.isinf(z).any():
            raise EstimatorError(f"estimator {NAME!r}: infinite measurement at t = {t_s:g} s (use NaN for a missing one)")
        nis = math.nan
        if self._steady and complete:
            nu = z - zp
            self._x = x_prior + f.K @ nu
            nis = float(nu @ d.Sinv @ nu)
            # innovation covariance matching, per channel: EWMA of ν_j² / S_jj (1 when consistent)
            self._ratio += self._alpha * (nu * nu * d.Sdiag_inv - self._ratio)
            self._mratio += self._alpha * (nu * nu * d.Sdiag_inv - self._mratio)
            self._buf[self._n_seen % self._n_win] = z
            used = self._all_used
        else:
            used = ~np.isnan(z)
            if self._steady:  # leaving the steady gain: the covariance restarts from the steady one
                self._P = f.P_post.copy()
                self._steady = False
            P = f.Phi @ self._P @ f.Phi.T + f.Qd if self._n_seen else self._P
            if used.any():
                Hs = f.H[used]
                PHt = P @ Hs.T
                S = Hs @ PHt + f.Rd[np.ix_(used, used)]
                Si = np.linalg.inv(S)
                K = PHt @ Si
                nu = z[used] - zp[used]
                self._x = x_prior + K @ nu
                IKH = np.eye(P.shape[0]) - K @ Hs
                Pn = IKH @ P @ IKH.T + K @ f.Rd[np.ix_(used, used)] @ K.T
                nis = float(nu @ Si @ nu)
            else:
                self._x, Pn = x_prior, P
            self._P = 0.5 * (Pn + Pn.T)
            if complete and np.linalg.norm(self._P - f.P_post) <= 1e-6 * np.linalg.norm(f.P_post):
                self._steady = True
            # missing channels imputed with the prediction, for the periodogram
            self._buf[self._n_seen % self._n_win] = np.where(used, z, zp)
        self._n_seen += 1
        self._t = float(t_s)
        degraded, ratio = self._monitor.push(nis, used, complete)
        if self._t >= self.matching_s:  # the slow per-channel test (a channel that reads noise only)
            if self._channel_alarm:
                self._channel_alarm = bool((self._ratio > 1.0 + 0.5 * self.channel_threshold).any())
            else:
                self._channel_alarm = bool((self._ratio > 1.0 + self.channel_threshold).any())
            degraded = degraded or self._channel_alarm
        degraded = degraded or self._me_lr > self.integrity_model_error_lr
        if self._t >= self._next_segment:
            self._store_segment()
        if self._t >= self._next_fit:
            with self._blas_limit():
                self._refit()
        d = self._design
        if self._n_seen % 10 == 0 or not self._steady or self._sig_cache is None:
            P = d.filt.P_post if self._steady else self._P
            g = self._inflation()
            self._cov_cache = inflate_variances(d.C_out @ P @ d.C_out.T, g)
            self._sig_cache = np.sqrt(np.maximum(np.diag(self._cov_cache), 0.0))
        if self._dofs_only:
            mean, sig = d.C_out @ self._x, self._sig_cache.copy()
            return Estimate(mean=mean, sigma=sig, cov=self._cov_cache.copy(), extras=self._extras(nis, degraded, ratio))
        else:
            mean = np.full(self._n_out, np.nan)
            sig = np.full(self._n_out, np.nan)
            mean[self._out_idx] = d.C_out @ self._x
            sig[self._out_idx] = self._sig_cache
        return Estimate(mean=mean, sigma=sig, extras=self._extras(nis, degraded, ratio))

    def _extras(self, nis: float, degraded: bool, ratio: float) -> dict[str, float]:
        extras = {"nis": nis, "integrity": 1.0 if degraded else 0.0, "integrity.nis_window": ratio,
                  "integrity.model_error_lr": self._me_lr}
        extras.update(self._sea_cache)
        if self._n_seen % 10 == 0:
            self._ratio_cache = dict(zip(self._ratio_keys, self._ratio.tolist()))
        extras.update(self._ratio_cache)
        return extras

    def _inflation(self) -> np.ndarray:
        """σ factor per estimated DOF from innovation covariance matching: √max(1, ν²/S) of the channel
        that measures the DOF (1 for a DOF no channel measures, or with ``sigma_matching`` off)."""
        if not self.sigma_matching or self._t < self.matching_s:
            return self._ones
        r = np.sqrt(np.maximum(self._gain_of(self._mratio, self._n_seen - self._mratio_k0), 1.0))
        return np.where(self._dof_chan >= 0, r[np.maximum(self._dof_chan, 0)], 1.0)

    def _ratio_se(self, k) -> np.ndarray | float:
        """Standard error of the matching EWMA ``k`` samples after its restart from the mean of
        ``_mratio_n0`` samples, under a right model (ν²/S has variance 2):
        √(2[(1 − α)^{2k}/n₀ + α/(2 − α)(1 − (1 − α)^{2k})]); k = None: the EWMA's steady value √(2α/(2 − α))."""
        a = self._alpha
        if k is None:
            return math.sqrt(2.0 * a / (2.0 - a))
        decay = (1.0 - a) ** (2.0 * np.asarray(k, dtype=float))
        return np.sqrt(2.0 * (decay / self._mratio_n0 + a / (2.0 - a) * (1.0 - decay)))

    def _gain_of(self, ratio: np.ndarray, k=None) -> np.ndarray:
        """The variance factor λ of each channel's estimate from its innovation ratio r (…, p) (the
        ``matching_s`` EWMA of ν²/S).

        ``matching = "prior"`` (covariance matching of the prior error, after Mehra): E[ν²] = HP⁻Hᵀ + R, so an
        excess (r − 1)·S of the innovation variance is an excess of the prediction error, whose variance is
        then λ = 1 + (r − 1)·S/(HP⁻Hᵀ) times the filter's; applied where it is significant, r − 1 > z·SE
        (z = ``matching_z``, 3: P ≈ 0.13 % per sample under a right model.  Measured, roll error/σ on the
        20-min ωm-mismatch record through the runner / on the short-crested swell: z = 2: 0.75 / 1.16;
        2.5: 0.85 / 1.20; 3: 0.94 / 1.20; 3.5: 1.02 / 1.22; 4.5: 1.04 / 1.24)
        (SE the EWMA's standard error under a right model, :meth:`_ratio_se`: √(2α/(2 − α)) in steady state,
        α = Δt/``matching_s``, larger ``k`` samples after a redesign restarted it), and only on channels that
        can resolve it, S/(HP⁻Hᵀ)·SE ≤ 1 (the steady SE) (a channel whose noise dominates its innovation,
        the DD-963 yaw sensor: S/HP⁻Hᵀ ≈ 1500, would turn the EWMA's sampling noise into σ factors of ten);
        elsewhere λ = r, the innovation ratio itself (``matching = "innovation"``)."""
        if self.matching == "innovation":
            return ratio
        amp = self._design.amp
        se = self._ratio_se(k)
        if np.ndim(se):
            se = np.asarray(se)[:, None]
        prior = np.where(ratio - 1.0 > self.matching_z * se, 1.0 + (ratio - 1.0) * amp, 1.0)
        return np.where(amp * self._ratio_se(None) <= 1.0, prior, ratio)

    def _blas_limit(self):
        """A scope in which BLAS uses ``blas_threads`` threads (see the class docstring)."""
        if self._blas is None:
            return contextlib.nullcontext()
        return self._blas.limit(limits=self.blas_threads, user_api="blas")

    def _forecast_rows(self, horizons_s) -> tuple[np.ndarray, np.ndarray]:
        """(C Φ(τ) (H, k, n), σ (H, k)) of the current design and covariance, cached per horizon set."""
        tau = np.atleast_1d(np.asarray(horizons_s, dtype=float))
        d = self._design
        key = tau.tobytes()
        hit = self._pred_cache.get(key)
        if hit is None:
            if tau.ndim != 1 or not np.all(np.isfinite(tau)) or np.any(tau < 0):
                raise EstimatorError(f"estimator {NAME!r}: horizons must be finite and >= 0 s, got {tau!r}")
            with self._blas_limit():
                Phi = transition_matrices(d.model.A, tau)
            CPhi = np.einsum("kn,hnm->hkm", d.C_out, Phi)
            X = d.filt.X
            base = np.einsum("kn,nm,km->k", d.C_out, X, d.C_out)
            hit = (CPhi, base, X)
            self._pred_cache[key] = hit
        CPhi, base, X = hit
        P0 = d.filt.P_post if self._steady else self._P
        skey = (key, "sigma")
        sig = self._pred_cache.get(skey) if self._steady else None
        if sig is None:
            M = CPhi @ (X - P0)  # (H, k, n)
            var = base[None, :] - np.einsum("hkn,hkn->hk", M, CPhi)
            sig = np.sqrt(np.maximum(var, 0.0))
            sig.setflags(write=False)
            if self._steady:
                self._pred_cache[skey] = sig
        return CPhi, sig

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        """Forecast at ``t + horizons_s`` (H,) s: mean (H, k) and σ (H, k) from P(τ) = X − Φ(X − P)Φᵀ (eq 79)."""
        CPhi, sig = self._forecast_rows(horizons_s)
        if self._dofs_only:
            return Forecast(mean=CPhi @ self._x, sigma=sig)
        H = CPhi.shape[0]
        mean = np.full((H, self._n_out), np.nan)
        sigma = np.full((H, self._n_out), np.nan)
        mean[:, self._out_idx] = CPhi @ self._x
        sigma[:, self._out_idx] = sig
        return Forecast(mean=mean, sigma=sigma)

    # ------------------------------------------------------------------ the sea fit
    def _window(self, n: int | None = None) -> np.ndarray:
        """The last ``n`` buffered samples (m, p), oldest first."""
        m = min(self._n_seen, self._n_win) if n is None else min(n, self._n_seen, self._n_win)
        end = self._n_seen % self._n_win
        idx = (end - m + np.arange(m)) % self._n_win
        return self._buf[idx]

    def _store_segment(self) -> None:
        self._next_segment = self._memory.store(self._t, self._window(), self._bins, self._lf_bins)

    def _refit(self) -> None:
        t = self._t
        self._next_fit = t + self.refit_s
        glob = t - self._last_global >= self.global_every_s or self._node is None
        if glob:
            self._last_global = t
        # the record, the stored windows and the change tests (:class:`~shipcast.estimation.sea_memory.SeaMemory`)
        sel = self._memory.select(t, self._lattice, self._window, n_seen=self._n_seen, node=self._node,
                                  global_search=glob)
        fit, D, weight, win, lf_mem = sel.fit, sel.D, sel.weight, sel.win, (sel.lf_scale, sel.lf_mem)
        self.n_resets = self._memory.n_resets
        self._node = (fit.i_wm, fit.i_phi)
        self.n_fits += 1
        # off the lattice: Fisher scoring on the local spectra; Cramér–Rao bounds from its information
        wm_r, phi_r, s_r, Fi = self._lattice.refine(fit.i_wm, fit.i_phi, D, weight=weight, s0=fit.s)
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
        nodes = self._lattice.phi_nodes
        near_head = nodes[0] <= 1e-9 and fit.phi - 3.0 * sig[1] < self.phi_step
        near_follow = nodes[-1] >= math.pi - 1e-9 and fit.phi + 3.0 * sig[1] > math.pi - self.phi_step
        if near_head or near_follow:
            phi_lo, phi_hi = self._lattice.heading_interval(D, weight=weight, i=fit.i_wm, k=fit.i_phi)
        else:
            phi_lo, phi_hi = fit.phi - 1.96 * float(sig[1]), fit.phi + 1.96 * float(sig[1])
        unresolved = (phi_lo <= 1e-9) or (phi_hi >= math.pi - 1e-9)
        phi_sigma = float(sig[1])
        if unresolved:  # report the interval's half-width as the bound, as a 1σ figure
            phi_sigma = max(phi_sigma, 0.5 * (phi_hi - phi_lo) / 1.96, self.max_heading_sigma * (1 + 1e-9))
        # model error and Hs at the refined point (its model is built only when the point moved)
        d0 = self._design
        moved = (abs(math.log(fit.wm / d0.wm)) > self.redesign_rel or abs(fit.phi - d0.phi) > self.redesign_phi
                 or self.n_redesigns == 0)
        if moved:
            unit = self._model(fit.wm, fit.phi, 1.0)
        else:
            unit = None
        wm, phi = (fit.wm, fit.phi) if moved else (d0.wm, d0.phi)
        ref = unit if unit is not None else self._unit_of(d0)
        # the smoothed spectra of the sea input and the model-error inputs at (wm, phi): the same until
        # the design point or the record length changes, so kept from the last refit that built them
        key = (wm, phi, self._lattice.m)
        if self._me_spectra is None or self._me_spectra[0] != key:
            rows = ref.output_rows(self._channels)
            kern = self._lattice.kernel()
            E = model_error_inputs(ref, self._E_dofs)
            # one solve for the sea input and the model-error inputs (unit intensity; the sea's is W)
            R = unit_response(ref, rows, self._bins.fine, inputs=np.hstack([ref.G, E]),
                              intensity=np.concatenate([np.diag(ref.W), np.ones(E.shape[1])]))
            self._me_spectra = (key, self._input_spectra(kern, R, ref.G.shape[1], E.shape[1] if self.model_error else 0))
        M_u = self._me_spectra[1][0]
        theta = np.array([profile_scale(M_u, self._Nd, D, weight=weight)])
        s, q = float(theta[0]), np.zeros(len(self._E_dofs))
        # a record cut short by a change cannot clear a model-error alarm, nor the model-error term, that a
        # whole window supported (the model's error is the model's, not the sea's)
        cut = win.shape[0] < self._n_win and math.isfinite(self._memory.start)
        me_lr_held = self._me_lr if cut else 0.0
        self._me_lr = 0.0
        if self.model_error:
            M_all = self._me_spectra[1]
            th_q, _ = fit_scale_and_model_error(M_all, self._Nd, D, weight=weight, s0=s)
            if np.any(th_q[1:] > 0):
                # keep the model-error term only where the likelihood supports it: the ratio against the
                # fit without it (Hs alone) must exceed ``model_error_threshold``
                self._me_lr = (whittle_loglik(M_all, th_q, self._Nd, D, weight=weight)
                               - whittle_loglik([M_u], theta, self._Nd, D, weight=weight))
                if self._me_lr >= self.model_error_threshold:
                    s, q = float(th_q[0]), th_q[1:].copy()
        self._me_lr = max(self._me_lr, me_lr_held)
        if cut and self.hold_model_error:
            q = np.maximum(q, self._q_whole)
        elif not cut:
            self._q_whole = q
        sec, scales, lf_unit = None, s, ref
        if self.second_system:  # a second wave system (:mod:`~shipcast.estimation.adaptive_second`)
            sec, s, q, wm, phi, ref, fit = self._fit_second(D, weight, s, q, wm, phi, ref, fit, glob)
            moved = moved or sec != d0.sec or (wm, phi) != (d0.wm, d0.phi)
            if sec is not None:
                lf_unit = self._combined_unit(wm, phi, ref, sec[:2])
                scales = np.array([s, sec[2] ** 2])
        # the drift below the wave band is not the sea: with the change tracking its fit keeps the whole window
        # and its stored windows (:meth:`~shipcast.estimation.sea_memory.SeaMemory.select`)
        q_lf = self._fit_low_frequency(self._window() if self.post_change else win, lf_mem, sel.lf_weight, lf_unit,
                                       scales, q)
        hs = math.sqrt(s)
        if sec is not None:  # two systems: the primary's point is the joint fit's
            fit = LatticeFit(i_wm=fit.i_wm, i_phi=fit.i_phi, s=s, wm=wm, phi=phi, loglik=fit.loglik,
                             n_evaluated=fit.n_evaluated)
        self._fit = {"wm": fit.wm, "wm_sigma": float(sig[0]), "phi": fit.phi, "phi_sigma": phi_sigma,
                     "phi_interval": (phi_lo, phi_hi),
                     "hs": hs, "hs_sigma": float(sig[2]) / (2.0 * hs), "segments": float(D.shape[0]), "t": t,
                     "sec": sec}
        self._sea_cache = self._sea_extras()
        q_old = d0.q
        q_moved = np.any(np.abs(q - q_old) > self.redesign_rel * np.maximum(q_old, 1e-300) + 1e-300) and (
            np.any(q > 0) or np.any(q_old > 0))
        lf_moved = bool(np.any(q_lf > 0) or np.any(d0.q_lf > 0)) and np.max(
            np.abs(np.log((q_lf + 1e-300) / (d0.q_lf + 1e-300))), initial=0.0) > math.log1p(0.25)
        if moved or abs(math.log(hs / d0.hs)) > self.redesign_rel or lf_moved or (q_moved and np.max(
                np.abs(np.log((q + 1e-300) / (q_old + 1e-300)))) > math.log1p(0.25)):
            self._redesign(wm, phi, hs, q, ref, q_lf, sec)

    def _unit_of(self, d: _Design) -> StateSpace:
        if self._unit_cache is None or self._unit_cache[0] != (d.wm, d.phi):
            self._unit_cache = ((d.wm, d.phi), self._model(d.wm, d.phi, 1.0))
        return self._unit_cache[1]

    def _redesign(self, wm: float, phi: float, hs: float, q: np.ndarray, unit: StateSpace,
                  q_lf: np.ndarray | None = None, sec: tuple | None = None) -> None:
        self._unit_cache = ((wm, phi), unit)
        new = self._make_design(wm, phi, hs, q, unit, q_lf, sec)
        self._design = new
        self._pred_cache = {}
        self.n_redesigns += 1
        # re-filter the last ``refilter_s`` of data with the new steady gain (the buffer is complete:
        # imputed), so that the state is the new model's: a short loop (the block recurrence's set-up
        # costs more than it saves at a few hundred steps)
        Z = self._window(int(round(self.refilter_s / self._dt)))
        f = new.filt
        F, K = new.F, f.K
        KZ = Z @ K.T
        X = np.empty((Z.shape[0], F.shape[0]))
        x = X[0] = KZ[0]
        for k in range(1, Z.shape[0]):
            x = X[k] = F @ x + KZ[k]
        self._x = x
        # the matching EWMA restarts from the new design's innovation ratios over the second half of the
        # re-filtered data (the first half is the state's transient from x = K z₀)
        h = Z.shape[0] // 2
        if h >= 2:
            nu = Z[h:] - X[h - 1:-1] @ (f.H @ f.Phi).T
            self._mratio = np.mean(nu * nu * new.Sdiag_inv[None], axis=0)
            self._mratio_k0, self._mratio_n0 = self._n_seen, float(Z.shape[0] - h)
        self._P = f.P_post.copy()
        self._steady = True
        LOG.debug("adaptive-kf: redesign at t = %.0f s: wm %.3f rad/s, |phi| %.1f deg, Hs %.2f m, q %s", self._t, wm,
                  math.degrees(phi), hs, q)


def make_adaptive_kf(**params: Any) -> AdaptiveKF:
    """Factory for the estimator registry: ``"adaptive-kf"`` → ``make_adaptive_kf(**params)``."""
    return AdaptiveKF(**params)
