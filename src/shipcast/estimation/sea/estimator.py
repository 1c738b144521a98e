"""``adaptive-kf``: a Kalman filter that learns the sea (ωm, Hs, |φ|) and its own model error online.

It knows the ship's speed (``ctx.speed_m_s``), the channels and their noise, and builds every model
through the vessel (``ctx.vessel_object.filter_model``).  The sea is the run's secret.

How (details and measurements in notes/validation_adaptive.md):

1. **Start** from the documented default guess :data:`DEFAULT_GUESS` (ωm 0.6 rad/s, Hs 2.5 m,
   |φ| 60°; overridable by the ``wm0_rad_s``, ``hs0_m``, ``heading0_rad`` params), a steady-state
   Kalman filter of the report's model there, started at x̂ = 0 with the stationary covariance.
2. **Every** ``refit_s`` (60 s) **fit the sea** by windowed Whittle maximum likelihood
   (:mod:`shipcast.estimation.sea.likelihood.whittle`): the Hann-tapered periodograms of the last ``window_s``
   (600 s) of measurements, averaged with the stored periodograms of earlier windows (every
   ``window_s``/2, at most ``memory_s`` back) unless a likelihood-ratio test says the sea has
   changed (the window against the memory, and the last ``short_test_s`` against the fit in use; after
   a change only the data since it: :class:`~shipcast.estimation.sea.likelihood.memory.SeaMemory`), are fitted over a lattice of unit-Hs models in (ωm, |φ|) with Hs profiled out; then a
   parabola per axis refines the lattice node.  σ of each estimate is its Cramér–Rao bound from the
   Fisher information of the same likelihood.  **|φ|**: port and starboard seas give the same motion
   statistics (the lateral forces are ∝ sin φ), so the heading estimated is |φ| ∈ [0, π]; where its
   bound exceeds ``max_heading_sigma_rad`` (head seas for heave-pitch) ``sea.heading`` is NaN and
   ``sea.heading.sigma`` is the bound.
3. **Model error**: at the fitted design point, white force noise of intensity q_d ≥ 0 per DOF
   (:func:`~shipcast.estimation.sea.likelihood.whittle.model_error_inputs`) is fitted by the same likelihood, jointly
   with Hs, and kept only where its log-likelihood ratio against Hs alone exceeds
   ``model_error_threshold`` (6: under a right model twice the ratio of this boundary test is
   asymptotically a χ̄² mixture of χ²₀…χ²₃ with weights 1/8, 3/8, 3/8, 1/8, so P(ratio > 6) ≈ 2e-3 per
   fit; the largest ratio over twelve model-consistent hours was 3.6, notes/validation_adaptive.md).
   Where the model is right q = 0 and the filter is the matched one; where it is not, the fitted q
   enlarges the filter's covariance and gain to what the measured spectra support.
   **Below the wave band** (``lf_band_rad_s``, 0.005–0.15 rad/s, where the report's model has no power)
   the truth's sway and yaw can drift (second-order and nonlinear forces the model lacks).  One
   first-order state per DOF of ``lf_dofs`` (sway, yaw; ẋ = −a x + w, a = ``lf_corner_rad_s`` 0.02 rad/s,
   added to the DOF's output) takes it, its intensity fitted channel by channel by the Whittle likelihood
   of the low-frequency bins (:func:`~shipcast.estimation.sea.likelihood.whittle.fit_low_frequency`) and kept under the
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
   significant and the channel resolves it; else λ = max(1, r) (:meth:`~.matching.CovarianceMatcher.gain_of`).  The
   excess is added as an error independent of the other DOFs' (the correlations fall).
6. **Integrity**: degraded (``extras["integrity"]`` = 1) when the windowed NIS ratio of the last
   ``integrity_window_s`` exceeds ``integrity_threshold`` or a channel was missing for half of it
   (:class:`~shipcast.estimation.sea.integrity.SeaIntegrity`; the gross failures, within seconds), or
   when one channel's innovation ratio ν²/S, averaged over ``matching_s`` (300 s), exceeds
   1 + ``channel_threshold`` (0.10): the slow test for a sensor that reads noise only, which the sea
   fit would otherwise explain away as a smaller sea; or when the last sea fit needed a model-error
   term with a log-likelihood ratio above ``integrity_model_error_lr`` (100): the model had to be
   corrected far beyond what sampling explains (a broken sensor whose misfit the model error absorbs,
   a sea the reduced-order model cannot describe).  ``extras["integrity.nis_window"]`` is the
   window's ratio, ``extras["integrity.model_error_lr"]`` the fit's ratio and
   ``extras["innovation_ratio.<channel>"]`` the per-channel ones.

Missing samples (NaN) are skipped channel by channel with the time-varying covariance, which
converges back to the steady one (then the steady gain is used again).  A value that is no measurement (±inf,
or beyond :data:`~.filter.OUTLIER_SIGMAS` of the channel's stationary σ: an overflow code, a corrupted row) is
taken as missing, with a warning for the first of each channel and a count (``n_bad``), in both paths; so no
such value reaches the state, and a state that still becomes non-finite raises ``FilterStateError``.  The filter
is fixed-step: a sample k steps (``ctx.dt_s``) after the previous one follows k − 1 steps of missing data, as
in the record with those samples NaN; a gap past the filter's memory restarts it from its prior instead, with a
warning (:meth:`AdaptiveKF._bridge`).  A time not after the previous sample is refused.

``update_many`` (the batch path the testbench uses) equals ``update`` + ``predict`` per sample to
round-off; it filters the runs of complete steady samples between fits in bulk.

The parts, each with its own interface, that :class:`AdaptiveKF` coordinates: the frozen
:class:`~.config.AdaptiveConfig`; the :class:`~.model.SeaModel` (the filter's StateSpace from θ); the
:class:`~.identifier.SeaIdentifier` (steps 2–3: ``fit(…) → SeaFit``, the lattice and the memory) and its
:class:`~.identifier.MeasurementBuffer`; the one :class:`~.filter.SeaFilter` (``update`` per sample, ``run`` over
a steady block: the per-sample and the batch paths share it); the :class:`~.matching.CovarianceMatcher`
(step 5) and the :class:`~.integrity.SeaIntegrity` monitor (step 6).

Extras per sample: ``nis``, ``integrity``, ``integrity.nis_window``, ``sea.wm``, ``sea.wm.sigma``,
``sea.hs``, ``sea.hs.sigma``, ``sea.heading``, ``sea.heading.sigma`` (rad/s, m, rad; report φ
convention, |φ|), ``sea.fit_segments``.  :meth:`AdaptiveKF.sea_estimate` gives the final values for
``scores.sea_estimate``.
"""


from __future__ import annotations

import contextlib
import logging
import math
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from ...units import check_number
from ..kalman.predictor import transition_matrices
from ..protocol import BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast
from .config import DEFAULT_GUESS, NAME, AdaptiveConfig
from .filter import OUTLIER_SIGMAS, SeaFilter, SteadyDesign
from .forces import AdaptiveModels
from .identifier import MeasurementBuffer, SeaIdentifier, low_frequency_bins
from .integrity import SeaIntegrity
from .matching import CovarianceMatcher
from .model import SeaModel, SeaTheta, fold_heading, spread_directions

LOG = logging.getLogger(__name__)

__all__ = ["AdaptiveKF", "DEFAULT_GUESS", "make_adaptive_kf", "NAME"]

VERSION = "1"
_LATERAL = ("sway", "roll", "yaw")


class AdaptiveKF:
    """The ``adaptive-kf`` estimator (see the module docstring).  Keyword parameters (SI):

    ``window_s`` fit window (600 s); ``refit_s`` period of the sea fit (60 s); ``first_fit_s`` time of
    the first fit (120 s); ``memory_s`` how far back stored windows are averaged (3600 s);
    ``band_rad_s`` the fitted encounter-frequency band ([0.2, 3.0] rad/s); ``wm_range_rad_s`` and
    ``wm_ratio`` the ωm lattice (geometric, [0.3, 1.6] rad/s, ratio 1.03); ``phi_step_rad`` the |φ|
    lattice step (5°); ``global_every_s`` period of the global (coarse-lattice) search (300 s);
    ``change_threshold`` the log-likelihood ratio that declares a new sea (12, χ²₃/2 at p ≈ 1e-5);
    ``short_test_s`` (None: off, the default; 240 s follows a changing sea within 5 min where the model
    is right, for 3–4 µs a measurement and a false change alarm about every 6 h of steady sea,
    notes/validation_adaptive.md) and ``short_threshold`` (8: measured P ≈ 0.3 % per refit on steady
    model-consistent seas; 0.3 % also with the restricted climb) the short-record change test, ``short_steps`` (1)
    the moves of its lattice climb from the fit's node (a lower bound of its ratio: 60 moves cost 4 µs a
    measurement more and followed the same steps, notes/validation_adaptive.md), ``post_change`` (default: on with the short
    test) fit only the data since a change, ``forget_s`` (None: equal weights) the stored windows' forgetting time (:mod:`.sea_memory`);
    ``hold_model_error`` (True) a record cut short by a change keeps the last whole window's model-error term;
    ``model_error`` fit the model-error force noise (True) and ``model_error_threshold`` (6);
    ``lf_dofs`` (("sway", "yaw")), ``lf_corner_rad_s`` (0.02 rad/s), ``lf_band_rad_s`` ((0.005, 0.15) rad/s) the
    low-frequency error states; ``redesign_rel``, ``redesign_phi_rad``; ``refilter_s`` (240 s) the data re-filtered at a redesign;
    ``integrity_window_s`` (30 s), ``integrity_threshold`` (2.0), ``channel_threshold`` (0.10),
    ``integrity_model_error_lr`` (100),
    ``matching_s`` (300 s, the per-channel innovation average), ``sigma_matching`` (True: each DOF's
    variance × λ of its channel, :meth:`~.matching.CovarianceMatcher.gain_of`), ``matching`` ("prior": λ from the prior error's
    covariance matching; "innovation": λ = ν²/S) and ``matching_z`` (3) its significance, ``max_heading_sigma_rad`` (15°);
    ``wm0_rad_s``, ``hs0_m``, ``heading0_rad`` the default guess; ``second_system`` (False) a second long-crested
    wave system in the model, kept where the likelihood supports it, ``second_system_threshold`` (None: the Bonferroni
    bound of :func:`~shipcast.estimation.sea.likelihood.systems.secondary_lr_threshold`) and ``second_every_s`` (600 s) its
    search period while none is kept (:mod:`~shipcast.estimation.sea.identifier`); ``spreading_s`` (None: a
    long-crested sea, the report's) the cos-2s exponent of a short-crested sea in the filter's model, as
    ``spreading_directions`` (3) Gauss directions each with its own independent excitation
    (:func:`~shipcast.estimation.sea.likelihood.systems.sum_directions`; the (ωm, |φ|) search stays long-crested,
    :meth:`~.model.SeaModel.unit`): the measurements cannot resolve the spreading (the yaw hides under its sensor's noise), so it
    is the user's to give, from a wave radar, a buoy or a forecast; measured in notes/validation_adaptive.md
    *Short-crested sea in the model*; ``forces`` ("report", the default, or
    "fitted": the vessel's force filters fitted to the report-physics truth, from its (heading, ωm) grid cache,
    :mod:`~shipcast.estimation.sea.forces`; choose "fitted" where the truth is report physics or a real
    ship, "report" where it is the report's own model) and ``force_cache`` (that cache's folder; false: memory
    only); ``blas_threads`` (1) the BLAS threads
    the fits and the batch path may use (None: leave the BLAS pool as it is).  Why 1: the matrices are
    small (16 states, 3 channels, a few hundred bins), and a threaded OpenBLAS spends more time starting
    and spinning its threads than computing: on the 2-core development machine the amortised CPU cost
    was 225–247 µs per measurement with the default 2 threads against 39–45 µs with 1 (bench cost
    section).  The limit is scoped (threadpoolctl, restored on exit) and process-wide while it holds.
    """

    def __init__(self, **params: Any):
        self.config = AdaptiveConfig.from_params(params)
        self._ctx: EstimatorContext | None = None

    # ------------------------------------------------------------------ start
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        """Build the parts: the sea model, the identifier (lattice, memory), the default-guess filter, the
        matcher and the integrity monitor (no randomness is used)."""
        cfg = self.config
        vessel = ctx.vessel_object
        if vessel is None or not callable(getattr(vessel, "filter_model", None)):
            raise EstimatorError(f"estimator {NAME!r}: needs ctx.vessel_object with a filter_model(group, *, speed_m_s, "
                                 f"heading_rad, hs_m, wm_rad_s) method, got {type(vessel).__name__}")
        dt = check_number(ctx.dt_s, name=f"estimator {NAME!r}: ctx.dt_s", kind="positive", unit="s",
                          error=EstimatorError)
        models = AdaptiveModels(vessel, ctx.group, speed=float(ctx.speed_m_s), forces=cfg.forces,
                                cache_root=cfg.force_cache, name=NAME)
        self._blas = ThreadpoolController() if cfg.blas_threads is not None else None
        channels, dofs = tuple(ctx.channels), tuple(ctx.dofs)
        lateral = any(d in _LATERAL for d in dofs) or ctx.group != "heave-pitch"
        rd = []
        for ch in channels:
            v = ctx.noise_variance.get(ch)
            rd.append(check_number(v, name=f"estimator {NAME!r}: ctx.noise_variance[{ch!r}] (a variance)",
                                   kind="nonnegative", unit="SI^2", error=EstimatorError))
        n_win = max(int(round(cfg.window_s / dt)), 16)
        # the low-frequency error states: measured DOFs among ``lf_dofs``, fitted below the wave band
        lf_dofs, lf_bins = low_frequency_bins(tuple(d for d in cfg.lf_dofs if d in channels and d in dofs),
                                              n_window=n_win, dt_s=dt, band_rad_s=cfg.lf_band_rad_s,
                                              min_samples=int(round(cfg.first_fit_s / dt)))
        spread = (spread_directions(cfg.spreading_s, cfg.spreading_directions)
                  if cfg.spreading_s is not None and cfg.spreading_directions > 1 else None)
        self.sea_model = SeaModel(models, error_dofs=dofs, lf_dofs=lf_dofs, lf_corner_rad_s=cfg.lf_corner_rad_s,
                                  spread=spread, lateral=lateral)
        guess = cfg.guess
        probe = self.sea_model.probe(guess["wm_rad_s"], fold_heading(guess["heading_rad"], lateral))
        missing = [c for c in channels if c not in probe.output_names]
        if missing:
            raise EstimatorError(f"estimator {NAME!r}: channels {missing} are not outputs of the vessel's "
                                 f"{ctx.group!r} model ({', '.join(probe.output_names)})")
        nodof = [d for d in dofs if d not in probe.output_names]
        if nodof:
            raise EstimatorError(f"estimator {NAME!r}: outputs {nodof} are not motions of the {ctx.group!r} model")
        H = probe.output_rows(channels)
        # a noise-free channel would make the innovation covariance singular: floor at 1e-12 of the
        # channel's model variance (numerically, an exact sensor)
        var = np.diag(H @ probe.stationary_covariance() @ H.T) * guess["hs_m"] ** 2
        self._Rd = np.maximum(np.array(rd), 1e-12 * np.maximum(var, 1e-300))
        noise_density = self._Rd * dt / (2.0 * math.pi)  # two-sided noise density per rad/s
        self.identifier = SeaIdentifier(cfg, self.sea_model, build_long_crested=lambda w, f: models.build(w, f, 1.0),
                                        channels=channels, noise_density=noise_density, n_window=n_win, dt_s=dt,
                                        lateral=lateral, lf_bins=lf_bins)
        self.buffer = MeasurementBuffer(n_win, len(channels))
        self._ctx, self._dt, self._channels, self._dofs = ctx, dt, channels, dofs
        # the default-guess design, started at x̂ = 0 with the stationary covariance
        theta = SeaTheta(wm=guess["wm_rad_s"], phi=fold_heading(guess["heading_rad"], lateral), hs=guess["hs_m"],
                         q=np.zeros(len(dofs)), q_lf=np.zeros(len(lf_dofs)))
        self.filter = SeaFilter(self._design_at(theta))
        p = len(channels)
        self.integrity = SeaIntegrity(window=max(int(round(cfg.integrity_window_s / dt)), 2), n_channels=p,
                                      threshold=cfg.integrity_threshold, channel_threshold=cfg.channel_threshold,
                                      matching_s=cfg.matching_s, model_error_lr=cfg.integrity_model_error_lr)
        self.matcher = CovarianceMatcher(n_channels=p, alpha=min(1.0, dt / cfg.matching_s), matching=cfg.matching,
                                         matching_z=cfg.matching_z, sigma_matching=cfg.sigma_matching,
                                         matching_s=cfg.matching_s,
                                         dof_channel=np.array([channels.index(d) if d in channels else -1
                                                               for d in dofs]))
        self.n_bulk = 0  # samples filtered by update_many's bulk path
        self.n_bad = np.zeros(p, dtype=int)  # values taken as missing per channel (±inf, beyond the design's z_limit)
        self.n_gap_resets = 0  # gaps past the filter's memory, restarted from the prior (_bridge)
        self._t = -math.inf
        self._pred_cache: dict = {}
        self._out_idx = [ctx.outputs.index(d) for d in dofs]
        self._zshape = (p,)
        self._dofs_only = tuple(ctx.outputs) == dofs
        self._n_out = len(ctx.outputs)
        self._sig_cache = self._cov_cache = None
        self._diag = (np.arange(len(dofs)), np.arange(len(dofs)))  # the diagonal of a (k_dofs, k_dofs) matrix
        self._col_names = ("nis", "integrity", "integrity.nis_window") + tuple(f"innovation_ratio.{ch}"
                                                                                for ch in channels)
        self._ratio_cache = np.ones(p)
        self._sea_cache = self.identifier.sea_extras(guess)
        lat = self.identifier.lattice
        LOG.debug("adaptive-kf: %d x %d lattice, %d bins, window %d samples", lat.wm_nodes.size, lat.phi_nodes.size,
                  self.identifier.bins.omega.size, n_win)
        return EstimatorInfo(name=NAME, version=VERSION, estimates=dofs, has_sigma=True, ready_after_s=0.0,
                             notes={"default_guess": dict(guess), "heading": "|phi| (port/starboard mirror), "
                                    "report convention, rad", "method": "Whittle ML over a (wm, |phi|) lattice, Hs "
                                    "profiled; model-error force noise by likelihood", "forces": cfg.forces})

    def _design_at(self, theta: SeaTheta, unit=None) -> SteadyDesign:
        """The steady filter of the sea model at θ (``unit`` its unit-Hs model, None: built)."""
        return SteadyDesign.build(theta, self.sea_model.filter_model(theta, unit), channels=self._channels,
                                  dofs=self._dofs, noise_variance=self._Rd, dt_s=self._dt)

    # ------------------------------------------------------------------ counters and parts
    @property
    def n_fits(self) -> int:
        return self.identifier.n_fits

    @property
    def n_redesigns(self) -> int:
        return self.identifier.n_redesigns

    @property
    def n_resets(self) -> int:
        return self.identifier.n_resets

    def _blas_limit(self):
        """A scope in which BLAS uses ``blas_threads`` threads (see the class docstring)."""
        if self._blas is None:
            return contextlib.nullcontext()
        return self._blas.limit(limits=self.config.blas_threads, user_api="blas")

    # ------------------------------------------------------------------ per sample
    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        """One measurement vector ``z`` (p,) SI at ``t_s`` s (NaN = missing channel).  The filter's step, then the
        bookkeeping that :meth:`update_many`'s bulk path does for a block (:meth:`_absorb`, :meth:`_report`) on a
        block of one, with the events due (a stored window, a fit, a redesign) between the two."""
        if self._ctx is None:
            raise EstimatorError(f"estimator {NAME!r}: update before start")
        z = np.asarray(z, dtype=float)
        if z.shape != self._zshape:
            raise EstimatorError(f"estimator {NAME!r}: z must have shape {self._zshape} at t = {t_s:g} s, got {z.shape}")
        if self.buffer.n_seen:
            gap = t_s - self._t
            if not gap > 0:
                raise EstimatorError(f"estimator {NAME!r}: t = {float(t_s)!r} s is not after the previous sample "
                                     f"({self._t!r} s)")
            if gap > 1.5 * self._dt:
                self._bridge(float(t_s), int(round(gap / self._dt)) - 1)
        f = self.filter
        complete = bool((np.abs(z) <= f.design.z_limit).all())  # False for a NaN, ±inf or a value beyond the limit
        if not complete:
            bad = f.bad_values(z)
            if bad.any():
                z = self._dropouts(t_s, z, bad)
        nis, used, row, u2 = f.update(z, complete)
        t = np.array([float(t_s)])
        n_seen = np.array([self.buffer.n_seen + 1])
        nis = np.array([nis])
        degraded, ratios, _, _ = self._absorb(t, nis, None if complete else used[None],
                                              None if u2 is None else u2[None], row[None])
        self._events()
        mean, sigma, cov, names, cols, fixed = self._report(t, f.x[None], n_seen, f.steady, self.matcher.ratio[None],
                                                            self.matcher.mratio[None], nis, degraded, ratios)
        extras = dict(zip(names, cols[0].tolist()))
        extras.update(fixed)
        return Estimate(mean=mean[0], sigma=sigma[0], cov=None if cov is None else cov[0], extras=extras)

    def _bridge(self, t_s: float, m: int) -> None:
        """``m`` missing samples before the one at ``t_s`` s: ``m`` per-sample steps of missing data, as the record with
        them NaN; or, past the filter's memory, the shorter of the design's ``prior_after_s`` (where the prediction is
        the prior to round-off) and ``memory_s`` (the sea memory's span, past which its stored windows have expired; it
        also bounds the steps, 36 000 at 0.1 s), a restart: the filter at its prior (x̂ = 0, the stationary
        covariance), the integrity window all missing (what those steps would end in), and the sea learnt again from the
        data after the gap (the buffer cleared, the next stored window and fit as at a start:
        :meth:`~.identifier.SeaIdentifier.resume`; fits on the imputed prior mean of a long gap would find no sea).
        Logged as a warning; ``n_gap_resets`` counts them."""
        dt = self._dt
        memory_s = min(self.filter.design.prior_after_s, self.config.memory_s)
        if m * dt <= memory_s:
            t0, row = self._t, np.full(self._zshape, np.nan)
            for j in range(1, m + 1):
                self.update(t0 + j * dt, row)
            return
        LOG.warning("estimator %r: a gap of %.6g s before t = %.6g s, longer than the filter's memory (%.4g s): the "
                    "filter restarts from its prior (the stationary covariance)", NAME, m * dt, t_s, memory_s)
        self.filter.reset()
        self.buffer.clear()
        self.identifier.resume(t_s)
        w = min(m, self.integrity.monitor.window)
        tw = t_s - dt * np.arange(w, 0, -1)
        self.integrity.push_many(np.full(w, np.nan), np.zeros((w,) + self._zshape, dtype=bool),
                                 np.repeat(self.matcher.ratio[None], w, axis=0), tw, self.identifier.model_error_lr)
        self._t = t_s - dt
        self.n_gap_resets += 1

    def _dropouts(self, t_s: float, z: np.ndarray, bad: np.ndarray) -> np.ndarray:
        """``z`` (p,) with its ``bad`` values (±inf, beyond ``z_limit``) made NaN: missing, as a dropout (the
        first of each channel logged as a warning, all counted in ``n_bad``)."""
        for j in np.flatnonzero(bad & (self.n_bad == 0)):
            LOG.warning("estimator %r: channel %r at t = %.6g s is %g, not a measurement (infinite, or beyond %.3g, "
                        "%.0e of its stationary sigma); taken as missing (further ones are counted)", NAME,
                        self._channels[j], t_s, z[j], self.filter.design.z_limit[j], OUTLIER_SIGMAS)
        self.n_bad += bad
        return np.where(bad, np.nan, z)

    def _absorb(self, t: np.ndarray, nis: np.ndarray, used: np.ndarray | None, u2: np.ndarray | None,
                rows: np.ndarray) -> tuple[np.ndarray, list[float], np.ndarray, np.ndarray | None]:
        """The bookkeeping of L filtered samples at times ``t`` (L,) s, for both paths: their ν²/S per channel
        ``u2`` (L, p) into the matcher's EWMAs (None: off the steady gain, not matched), the ``rows`` (L, p) kept
        for the sea fit into the buffer, the NIS (L,) and used-channel masks ``used`` (L, p) (None: complete)
        into the integrity monitor.  Returns the degraded flags (L,), the window's NIS ratios (L,) and the
        matcher's two EWMAs after each sample (R, Rm (L, p); Rm None when ``u2`` is)."""
        R, Rm = (self.matcher.ratio[None], None) if u2 is None else self.matcher.push_many(u2)
        self.buffer.push_many(rows)
        self._t = float(t[-1])
        degraded, ratios = self.integrity.push_many(nis, used, R, t, self.identifier.model_error_lr)
        return degraded, ratios, R, Rm

    def _report(self, t: np.ndarray, X: np.ndarray, n_seen: np.ndarray, steady: bool, R: np.ndarray,
                Rm: np.ndarray, nis: np.ndarray, degraded: np.ndarray, ratios: list[float]):
        """The outputs of L samples, for both paths: the posterior states ``X`` (L, n) of the current design and
        covariance, the sample counts ``n_seen`` (L,) after each, whether the filter is ``steady`` (its covariance
        the same for all L), the matcher's two EWMAs after each ``R``, ``Rm`` (L, p), the NIS, degraded flags and
        window ratios (L,).  σ (and the covariance, and the innovation ratios in the extras) are refreshed on
        every 10th sample and on every sample off the steady gain; between refreshes the last ones are repeated.
        Returns (mean (L, k), σ (L, k), cov (L, k_dofs, k_dofs) or None, the names of the per-sample extras,
        their values (L, m), the extras constant over the block {name: value})."""
        f = self.filter
        d = f.design
        L = t.size
        tenth = n_seen % 10 == 0
        refresh = tenth if steady and self._sig_cache is not None else np.ones(L, dtype=bool)
        prev_sig, prev_cov = self._sig_cache, self._cov_cache
        cov = None
        if refresh.any():
            base = d.C_out @ f.P @ d.C_out.T
            G = self.matcher.inflation_many(t, n_seen, Rm, d.amp)
            var = np.diag(base)[None] * (G * G)  # each DOF's variance × λ, the excess independent of the others'
            sig, before = np.sqrt(np.maximum(var, 0.0)), None
            if not refresh.all():  # each sample takes the last refreshed one (before the first: the caches)
                last = np.maximum.accumulate(np.where(refresh, np.arange(L), -1))
                idx = np.maximum(last, 0)
                sig, var = sig[idx], var[idx]
                if last[0] < 0:
                    before = last < 0
                    sig[before] = prev_sig
            self._sig_cache = sig[-1].copy()
            self._cov_cache = base.copy()
            self._cov_cache[self._diag] = var[-1]
            if self._dofs_only:
                cov = np.repeat(base[None], L, axis=0)
                cov[:, self._diag[0], self._diag[1]] = var
                if before is not None:
                    cov[before] = prev_cov
        else:
            sig = np.repeat(prev_sig[None], L, axis=0)
            if self._dofs_only:
                cov = np.repeat(prev_cov[None], L, axis=0)
        cols = np.empty((L, 3 + R.shape[1]))
        cols[:, 0], cols[:, 1], cols[:, 2] = nis, degraded, ratios
        if tenth.any():
            lastr = np.maximum.accumulate(np.where(tenth, np.arange(L), -1))
            cols[:, 3:] = R[np.maximum(lastr, 0)]
            cols[lastr < 0, 3:] = self._ratio_cache
            self._ratio_cache = R[lastr[-1]].copy()
        else:
            cols[:, 3:] = self._ratio_cache
        fixed = {"integrity.model_error_lr": self.identifier.model_error_lr, **self._sea_cache}
        est = X @ d.C_out.T
        if self._dofs_only:
            return est, sig, cov, self._col_names, cols, fixed
        mean = np.full((L, self._n_out), np.nan)
        sigma = np.full((L, self._n_out), np.nan)
        mean[:, self._out_idx] = est
        sigma[:, self._out_idx] = sig
        return mean, sigma, None, self._col_names, cols, fixed

    def _events(self) -> None:
        """The stored window and the sea fit due at the current time, and the redesign a fit asks for."""
        ident = self.identifier
        if self._t >= ident.next_segment:
            ident.store(self._t, self.buffer.window())
        if self._t < ident.next_fit:
            return
        with self._blas_limit():
            fit = ident.fit(self._t, self.buffer, self.filter.design.theta)
            self._sea_cache = ident.sea_extras(self.config.guess)
            if fit.redesign:
                self._redesign(fit)

    def _redesign(self, fit) -> None:
        """The filter at the fit's θ, the last ``refilter_s`` of data re-filtered with its steady gain, and the
        matching EWMA restarted from the new design's innovation ratios over the second half of them."""
        theta = fit.theta
        new = self._design_at(theta, fit.unit)
        self._pred_cache = {}
        restart = self.filter.redesign(new, self.buffer.window(int(round(self.config.refilter_s / self._dt))))
        if restart is not None:
            self.matcher.restart(restart[0], k0=self.buffer.n_seen, n0=float(restart[1]))
        LOG.debug("adaptive-kf: redesign at t = %.0f s: wm %.3f rad/s, |phi| %.1f deg, Hs %.2f m, q %s", self._t,
                  theta.wm, math.degrees(theta.phi), theta.hs, theta.q)

    # ------------------------------------------------------------------ forecasts
    def _forecast_rows(self, horizons_s) -> tuple[np.ndarray, np.ndarray]:
        """(C Φ(τ) (H, k, n), σ (H, k)) of the current design and covariance, cached per horizon set."""
        tau = np.atleast_1d(np.asarray(horizons_s, dtype=float))
        f = self.filter
        d = f.design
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
        P0 = f.P
        skey = (key, "sigma")
        sig = self._pred_cache.get(skey) if f.steady else None
        if sig is None:
            M = CPhi @ (X - P0)  # (H, k, n)
            var = base[None, :] - np.einsum("hkn,hkn->hk", M, CPhi)
            sig = np.sqrt(np.maximum(var, 0.0))
            sig.setflags(write=False)
            if f.steady:
                self._pred_cache[skey] = sig
        return CPhi, sig

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        """Forecast at ``t + horizons_s`` (H,) s: mean (H, k) and σ (H, k) from P(τ) = X − Φ(X − P)Φᵀ (eq 79)."""
        CPhi, sig = self._forecast_rows(horizons_s)
        x = self.filter.x
        if self._dofs_only:
            return Forecast(mean=CPhi @ x, sigma=sig)
        H = CPhi.shape[0]
        mean = np.full((H, self._n_out), np.nan)
        sigma = np.full((H, self._n_out), np.nan)
        mean[:, self._out_idx] = CPhi @ x
        sigma[:, self._out_idx] = sig
        return Forecast(mean=mean, sigma=sigma)

    # ------------------------------------------------------------------ the batch path
    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` calls of :meth:`update` each followed by :meth:`predict` (``horizons_s``), in one call.

        ``t_s`` (N,) s, ``Z`` (N, p) SI (NaN = missing).  Runs of complete samples in steady state with no fit or
        stored window due, and no gap before them, go through the same filter's :meth:`~.filter.SeaFilter.run` and
        the same bookkeeping as :meth:`update` on the block (:meth:`_steady_run`); every other sample goes through
        :meth:`update` itself.
        Equal to the per-sample path to round-off (``tests/test_estimation_adaptive.py``)."""
        if self._ctx is None:
            raise EstimatorError(f"estimator {NAME!r}: update_many before start")
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        N = t.size
        if Z.shape != (N,) + self._zshape:
            raise EstimatorError(f"estimator {NAME!r}: update_many needs Z of shape ({N}, {self._zshape[0]}), "
                                 f"got {Z.shape}")
        H = np.atleast_1d(np.asarray(horizons_s, dtype=float)).size
        k = self._n_out
        mean, sigma = np.full((N, k), np.nan), np.full((N, k), np.nan)
        pm, ps = np.full((N, H, k), np.nan), np.full((N, H, k), np.nan)
        extras: dict[str, np.ndarray] = {}
        cov = np.full((N, len(self._dofs), len(self._dofs)), np.nan) if self._dofs_only else None
        fin, fin_design = None, None  # the complete samples with no bad value (the current design's z_limit)
        with np.errstate(invalid="ignore"):  # the first sample's step from t = -inf (before any)
            one_step = np.abs(np.diff(t, prepend=self._t) - self._dt) <= 0.5 * self._dt  # no gap before
        with self._blas_limit():
            i = 0
            while i < N:
                due = self.identifier.next_due
                f = self.filter
                if f.design is not fin_design:
                    fin, fin_design = (np.abs(Z) <= f.design.z_limit).all(axis=1), f.design
                if (f.steady and f.n_seen > 0 and self._sig_cache is not None and fin[i] and one_step[i]
                        and t[i] < due):
                    bad = ~fin[i:] | ~one_step[i:] | (t[i:] >= due)
                    j = i + (int(np.argmax(bad)) if bad.any() else N - i)
                    j = min(j, i + self.buffer.n_window)  # the buffer rows written in one run stay distinct
                    self._steady_run(t[i:j], Z[i:j], horizons_s, mean[i:j], sigma[i:j], pm[i:j], ps[i:j], extras, i,
                                     N, None if cov is None else cov[i:j])
                    i = j
                    continue
                e = self.update(float(t[i]), Z[i])
                fc = self.predict(horizons_s)
                mean[i], sigma[i], pm[i], ps[i] = e.mean, e.sigma, fc.mean, fc.sigma
                if cov is not None:
                    cov[i] = e.cov
                for key, v in e.extras.items():
                    arr = extras.get(key)
                    if arr is None:
                        arr = extras[key] = np.full(N, np.nan)
                    arr[i] = v
                i += 1
        return BatchOutput(mean=mean, sigma=sigma, pred_mean=pm, pred_sigma=ps, extras=extras, cov=cov)

    def _steady_run(self, t: np.ndarray, Z: np.ndarray, horizons_s, mean: np.ndarray, sigma: np.ndarray,
                    pm: np.ndarray, ps: np.ndarray, extras: dict[str, np.ndarray], i0: int, N: int,
                    cov: np.ndarray | None = None) -> None:
        """L complete samples in steady state with no event due: what L calls of ``update`` + ``predict`` do,
        writing into the (L, …) output views.  The filter's :meth:`~.filter.SeaFilter.run` in place of L steps,
        then the same bookkeeping as :meth:`update` (:meth:`_absorb`, :meth:`_report`) on the block, and the
        forecasts of the block in one product."""
        f = self.filter
        L = t.size
        n_seen = self.buffer.n_seen + 1 + np.arange(L)
        X, nis, u2 = f.run(Z)
        degraded, ratios, R, Rm = self._absorb(t, nis, None, u2, Z)
        self.n_bulk += L
        e_mean, e_sig, e_cov, names, cols, fixed = self._report(t, X, n_seen, True, R, Rm, nis, degraded, ratios)
        CPhi, psig = self._forecast_rows(horizons_s)
        Hn, k, n = CPhi.shape
        P = (X @ CPhi.reshape(Hn * k, n).T).reshape(L, Hn, k)
        mean[:], sigma[:] = e_mean, e_sig
        if cov is not None:
            cov[:] = e_cov
        if self._dofs_only:
            pm[:] = P
            ps[:] = psig
        else:
            pm[:, :, self._out_idx] = P
            ps[:, :, self._out_idx] = psig
        for c, key in enumerate(names):
            extras.setdefault(key, np.full(N, np.nan))[i0:i0 + L] = cols[:, c]
        for key, v in fixed.items():
            extras.setdefault(key, np.full(N, np.nan))[i0:i0 + L] = v

    # ------------------------------------------------------------------ the sea reported
    def sea_estimate(self) -> dict[str, Any]:
        """Final values for ``scores.sea_estimate``: ``wm_rad_s``, ``hs_m``, ``heading_rad`` (|φ|, report
        convention; None where head or following seas cannot be excluded or its bound exceeds
        ``max_heading_sigma_rad``), their σ, the heading's bound ``heading_crb_rad`` (in head seas: half the
        95 % likelihood-ratio interval ``heading_interval_rad`` over 1.96), the model-error intensities and the
        fit counters."""
        ident = self.identifier
        e = ident.sea_extras(self.config.guess)
        theta = self.filter.design.theta
        head = e["sea.heading"]
        lf_dofs = self.sea_model.lf_dofs
        return {"wm_rad_s": e["sea.wm"], "wm_sigma_rad_s": e["sea.wm.sigma"], "hs_m": e["sea.hs"],
                "hs_sigma_m": e["sea.hs.sigma"], "heading_rad": None if not math.isfinite(head) else head,
                "heading_crb_rad": e["sea.heading.sigma"],
                "heading_interval_rad": list(ident.last.phi_interval if ident.last else (math.nan, math.nan)),
                "heading_convention": "|phi|, report (0 = head seas)",
                "model_error_q": {dof: float(v) for dof, v in zip(self.sea_model.error_dofs, theta.q)},
                "model_error_loglik_ratio": float(ident.model_error_lr),
                "low_frequency_q": {dof: float(v) for dof, v in zip(lf_dofs, theta.q_lf)},
                "low_frequency_loglik_ratio": {dof: float(v) for dof, v in zip(lf_dofs, ident.lf_loglik_ratio)},
                "second_system": ident.second_summary(theta.sec),
                "n_fits": self.n_fits, "n_redesigns": self.n_redesigns, "n_sea_changes": self.n_resets,
                "force_model": self.sea_model.models.summary(),
                "default_guess": dict(self.config.guess)}


def make_adaptive_kf(**params: Any) -> AdaptiveKF:
    """Factory for the estimator registry: ``"adaptive-kf"`` → ``make_adaptive_kf(**params)``."""
    return AdaptiveKF(**params)
