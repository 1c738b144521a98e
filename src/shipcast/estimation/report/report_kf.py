"""``report-kf``: the report's Kalman filter and predictor e^{Aτ}x̂ (eqs 80a-b) as an estimator of the
protocol (:mod:`shipcast.estimation.protocol`); ``oracle`` is the same filter on the truth's own model.

The filter is the exact discretisation at the sample period (``design_discrete``), steady-state gain or
time-varying covariance, designed at the run's design point (``ctx.design``, by default the truth's sea:
the report assumes the sea known) with the noise intensities V the run gives it (Rd = V/Δt).

The filter is fixed-step: a sample ``k`` steps after the previous one (a gap of k − 1 missing samples, found
from the times ``t_s``) follows the prediction over k − 1 steps of missing data, in closed form (Φᵏ⁻¹), as in the
record with those samples NaN.  A gap longer than the model's memory
(:func:`~shipcast.estimation.kalman.core.prior_after_s`, 36 slowest decay times, where that prediction is the
prior to round-off) restarts the filter from its prior (x̂ = 0, the stationary covariance X) with a warning;
``n_gap_resets`` counts them.  A time that is not after the previous sample is refused.

``update_many`` filters a block of samples with :func:`shipcast.estimation.run_filter` (the vectorised
steady path where no sample is missing) and forecasts all horizons with one product per block; it equals
``update`` + ``predict`` per sample to round-off (tests/test_estimation_report_kf.py).
"""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from typing import Mapping

import numpy as np

from ...linear.statespace import StateSpace
from ..kalman import DiscreteFilter, FilterMode, design_discrete, prior_after_s, run_filter
from ..kalman.predictor import Predictor
from ..protocol import BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast

LOG = logging.getLogger(__name__)

__all__ = ["ReportKF"]


class ReportKF:
    """The report's filter.  ``mode``: "steady" | "time-varying"; ``model``: a StateSpace to filter with
    (default: ``ctx.vessel_object.filter_model`` at ``ctx.design``); ``noise_intensity``: {channel: V} SI
    (default: V = Rd·Δt from ``ctx.noise_variance``); ``sea_variant``: the shaping-filter recipe;
    ``keep_states``: record x̂ (N, n) in ``self.states`` (the testbench's full-state NEES); ``spectrum`` /
    ``forces``: the filter model's sea and force filters where the vessel offers a choice (the DD-963:
    "report" | "order8" | "order10" and "report" | "fitted"; None = the design point's, by default the
    scenario's ``[filter] spectrum`` / ``forces``)."""

    VERSION = "1"

    def __init__(self, *, mode: str = "steady", model: StateSpace | None = None,
                 noise_intensity: Mapping[str, float] | None = None, sea_variant: str | None = None,
                 keep_states: bool = False, name: str = "report-kf", spectrum: str | None = None,
                 forces: str | None = None):
        try:
            self.mode = FilterMode(mode)
        except ValueError:
            raise EstimatorError(f"estimator {name!r}: mode must be 'steady' or 'time-varying', got {mode!r}") from None
        self._model_given = model
        self._noise = None if noise_intensity is None else dict(noise_intensity)
        self.sea_variant = sea_variant
        self.keep_states = keep_states
        self.name = name
        for key, value in (("spectrum", spectrum), ("forces", forces)):
            if value is not None and not isinstance(value, str):
                raise EstimatorError(f"estimator {name!r}: {key} must be a model name (a string), got {value!r}")
        self.spectrum = spectrum
        self.forces = forces
        self.model: StateSpace | None = None
        self.design: DiscreteFilter | None = None

    def with_model_options(self, design):
        """``design`` (a :class:`~shipcast.vessel.DesignPoint`) with this filter's ``spectrum`` / ``forces`` where given."""
        if design is None:
            return None
        kw = {k: v for k, v in (("sea_model", self.spectrum), ("force_model", self.forces)) if v is not None}
        return replace(design, **kw) if kw else design

    # ------------------------------------------------------------------------------------------ start
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        model = self._model_given
        if model is None:
            d = self.with_model_options(ctx.design)
            if d is None or ctx.vessel_object is None:
                raise EstimatorError(f"estimator {self.name!r}: needs a design point and a vessel to build its model")
            dp = ctx.deck_points[0] if ctx.deck_points else None
            model = ctx.vessel_object.filter_model(
                ctx.group, speed_m_s=d.speed_m_s, heading_rad=d.heading_rad, hs_m=d.hs_m, wm_rad_s=d.wm_rad_s,
                sea_variant=self.sea_variant, deck_point=None if dp is None else (dp.x_m, dp.y_m, dp.z_m), design=d)
        self.model = model
        V = self._noise if self._noise is not None else {c: ctx.noise_variance[c] * ctx.dt_s for c in ctx.channels}
        self.design = design_discrete(model, measured=list(ctx.channels), V=V, dt=ctx.dt_s)
        have = set(model.output_names)
        self.outputs = tuple(ctx.outputs)
        self.estimates = tuple(o for o in self.outputs if o in have)
        self._C = np.zeros((len(self.outputs), model.n_states))
        for j, o in enumerate(self.outputs):
            if o in have:
                self._C[j] = model.C[model.output_index(o)]
        self._est_mask = np.array([o in have for o in self.outputs])
        self._out_idx = [model.output_index(o) if o in have else None for o in self.outputs]
        self._x_prior = np.zeros(model.n_states)
        self._P_prior = self.design.X
        self._x_post = None
        self._P_post = None
        self._pred_cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._states: list[np.ndarray] = []
        self._dt = float(ctx.dt_s)
        self._t_last: float | None = None
        self.reset_after_s = prior_after_s(model.A)
        self.n_gap_resets = 0
        return EstimatorInfo(name=self.name, version=self.VERSION, estimates=self.estimates, has_sigma=True,
                             ready_after_s=0.0,
                             notes={"mode": self.mode.value, "n_states": model.n_states,
                                    "model": dict(model.meta) if _jsonable(model.meta) else str(model.meta)})

    # ------------------------------------------------------------------------------------------ helpers
    def _forecast_rows(self, horizons_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(CΦ(τ) (H, k, n), σ(τ) (H, k)) for the horizons, cached; σ from the steady posterior P (eq 80b)."""
        key = tuple(np.round(np.asarray(horizons_s, float), 12))
        hit = self._pred_cache.get(key)
        if hit is None:
            names = self.estimates
            pred = Predictor(self.model, tau=np.asarray(horizons_s, float), outputs=names)
            sig = pred.sigma(P0=self.design.P_post)  # (H, k_est)
            H = len(key)
            CPhi = np.zeros((H, len(self.outputs), self.model.n_states))
            S = np.full((H, len(self.outputs)), np.nan)
            CPhi[:, self._est_mask] = pred.CPhi
            S[:, self._est_mask] = sig
            hit = (CPhi, S)
            if len(self._pred_cache) > 16:
                self._pred_cache.clear()
            self._pred_cache[key] = hit
        return hit

    def _outputs_of(self, x: np.ndarray, ovar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean = x @ self._C.T
        sig = np.full(mean.shape, np.nan)
        for j, i in enumerate(self._out_idx):
            if i is not None:
                sig[..., j] = np.sqrt(np.maximum(ovar[..., i], 0.0))
        mean[..., ~self._est_mask] = np.nan
        return mean, sig

    def _filter(self, Z: np.ndarray):
        """run_filter over ``Z`` (m, p) from the present prior; the prior moves to after its last row."""
        r = run_filter(self.design, Z, mode=self.mode, x0=self._x_prior, P0=self._P_prior,
                       store_P=self.mode is FilterMode.TIME_VARYING)
        d = self.design
        self._x_post = r.x[-1]
        self._x_prior = d.Phi @ r.x[-1]
        if self.mode is FilterMode.TIME_VARYING:
            self._P_post = r.P[-1]
            self._P_prior = d.Phi @ r.P[-1] @ d.Phi.T + d.Qd
        if self.keep_states:
            self._states.append(r.x)
        return r

    def _filter_at(self, t: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Filter the samples ``Z`` (N, p) at times ``t`` (N,) s, each gap as the prediction over its missing steps
        or, past the model's memory, a restart from the prior (module docstring).  Returns x̂ (N, n),
        diag(C P Cᵀ) (N, n_out), the NIS (N,) and the channels used (N,)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        dt = np.diff(t, prepend=t[0] - self._dt if self._t_last is None else self._t_last)
        if not (dt > 0).all():
            k = int(np.flatnonzero(~(dt > 0))[0])
            raise EstimatorError(f"estimator {self.name!r}: t = {float(t[k])!r} s is not after the previous sample "
                                 f"({float(t[k] - dt[k])!r} s)")
        missing = np.maximum(np.rint(dt / self._dt), 1).astype(np.int64) - 1
        self._t_last = float(t[-1])
        gaps = np.flatnonzero(missing)
        if gaps.size == 0:
            r = self._filter(Z)
            return r.x, r.output_var, r.nis, r.n_used
        parts = []
        starts = np.unique(np.concatenate([[0], gaps]))  # each segment starts at 0 or after a gap
        for a, b in zip(starts, np.concatenate([starts[1:], [len(t)]])):
            if missing[a]:
                self._skip(int(missing[a]), float(t[a]))
            r = self._filter(Z[a:b])
            parts.append((r.x, r.output_var, r.nis, r.n_used))
        return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))

    def _skip(self, m: int, t_s: float) -> None:
        """The prior of the sample at ``t_s`` s after ``m`` missing steps: the prediction over them, exactly (no
        update in a missing step): x̂ ← Φᵐ x̂ and P ← Φᵐ (P − X) Φᵐᵀ + X (the steps' noise, Σ Φʲ Qd Φʲᵀ, is
        X − Φᵐ X Φᵐᵀ for the stationary X = Φ X Φᵀ + Qd).  Past the model's memory, where Φᵐ is below round-off,
        the prior itself (x̂ = 0, P = X), with a warning."""
        d = self.design
        if m * self._dt > self.reset_after_s:
            LOG.warning("estimator %r: a gap of %.6g s before t = %.6g s, longer than the model's memory (%.4g s): "
                        "the filter restarts from its prior (the stationary covariance)", self.name, m * self._dt,
                        t_s, self.reset_after_s)
            self._x_prior = np.zeros(self.model.n_states)
            self._P_prior = d.X
            self.n_gap_resets += 1
            return
        Phi_m = np.linalg.matrix_power(d.Phi, m)
        self._x_prior = Phi_m @ self._x_prior
        if self.mode is FilterMode.TIME_VARYING:
            P = Phi_m @ (self._P_prior - d.X) @ Phi_m.T + d.X
            self._P_prior = 0.5 * (P + P.T)

    @property
    def states(self) -> np.ndarray | None:
        """x̂ (N, n) of every sample so far (``keep_states=True``)."""
        return np.concatenate(self._states) if self._states else None

    # ------------------------------------------------------------------------------------------ protocol
    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        x, ovar, nis, n_used = self._filter_at(np.array([float(t_s)]), np.asarray(z, float).reshape(1, -1))
        mean, sig = self._outputs_of(x[0], ovar[0])
        return Estimate(mean=mean, sigma=sig, extras={"nis": float(nis[0]), "nis_dof": float(n_used[0])})

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        CPhi, S = self._forecast_rows(horizons_s)
        return Forecast(mean=np.where(self._est_mask, CPhi @ self._x_post, np.nan), sigma=S)

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        x, ovar, nis, n_used = self._filter_at(t_s, np.asarray(Z, float))
        mean, sig = self._outputs_of(x, ovar)
        CPhi, S = self._forecast_rows(horizons_s)
        Hn, k, n = CPhi.shape
        pm = (x @ CPhi.reshape(Hn * k, n).T).reshape(len(x), Hn, k)
        pm[:, :, ~self._est_mask] = np.nan
        ps = np.broadcast_to(S, pm.shape)
        return BatchOutput(mean=mean, sigma=sig, pred_mean=pm, pred_sigma=ps,
                           extras={"nis": nis, "nis_dof": n_used.astype(float)})


def _jsonable(meta) -> bool:
    try:
        json.dumps(dict(meta))
        return True
    except (TypeError, ValueError):
        return False
