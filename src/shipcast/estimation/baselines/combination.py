"""``default``: an online combination of forecasts that does not lose to the trivial baselines.

Components (``components``): the vessel's own Kalman predictor where the run has a vessel and a design
point (``"model"``: the report filter, :class:`.report_kf.ReportKF`, at ``ctx.design``: the report's
assumption, as ``report-kf``), the model identified from the measurements (``"identified"``,
:mod:`.identified`: ready after its fit, 1800 s by default), the long-memory AR (``"long-ar"``,
:mod:`.long_ar`), the AR baseline (``"ar"``) and last-value persistence (``"persistence"``); any registered
name may be added.  The running mean μ of each channel is the implicit last component: the combination is

    ŷ_{t+h|t} = μ_t + Σ_c a_c(h, t) (f_c(t+h|t) − μ_t)                                          (1)

per modelled channel, with weights a(h, t) (C,) on a grid of horizons h_g (``grid_s``, whole samples).
Weights with Σa < 1 shrink toward the mean; a = 0 *is* the mean, whose normalised error is 1.

**Causal weights.**  A forecast issued at sample n for h_g is scored at sample n + h_g (no look-ahead): the
pair (d = f − μ_n, y = z_{n+h_g} − μ_n) enters exponentially weighted moments, forgetting factor
λ = exp(−Δt/``memory_s``),

    G ← λG + d dᵀ,   b ← λb + d y,   â = G⁻¹ b,                                                  (2)

the weighted least-squares combination: in-sample it beats every component, and the mean, in weighted MSE.
Out of sample it loses the estimation error of C weights from correlated pairs, so the weights used are
shrunk toward the mean by the positive-part James-Stein factor f = 1 − q/e (clipped to [0, 1]): e the
in-sample gain of â over the mean per pair, q the gain C weights would show by chance, from the residual's
motion part (correlated over the horizon) and the sensor noise R (white).  Where a model is a component
(optimal where its model holds) they are shrunk toward the model instead (a₀ = 1 on it), as far as the
channels' pooled evidence does not show the model off: one model serves every channel, and a channel whose
measurements are noise-dominated cannot tell by itself.  The weights are re-solved every
``weights_every_s``.  A component's NaN forecast (before it is ready) would count as the mean and bias
its weight: when the set of components that forecast a channel changes, that channel's moments restart
from n₀ = ``prior_s``/Δt pseudo-samples of the weights in force, the pairs issued before are dropped, and
σ's moments restart.
The mean μ is the EW mean (``mean_memory_s``), shrunk toward 0 by the same positive-part rule.

**σ from its own residuals.**  The combination's matured errors e = y − ŷ give, per channel and grid
horizon, an EW mean square (memory ``sigma_memory_s``; the channel's variance v, the mean's error, until
10 pairs have matured) minus the sensor noise R (the target is a noisy measurement; σ is
of the motion), floored at 5 % of the mean square.  Other horizons interpolate the weights linearly in h and
ln σ² linearly in ln h between grid points (flat beyond; the grid holds the samples on both sides of each
``grid_s``), and a horizon off the sample grid interpolates the components'
forecasts at the two samples around it.  Horizon 0 is the estimate: the first component's that has a σ,
else the measurement.

Gaps: a sample Δ after the previous one is round(Δ/Δt) samples later; the samples between are missing (no
target, no forecast issued; a sample where every channel is NaN issues none either), as the AR takes them.  A
gap longer than the longest grid horizon is crossed in closed form (every moment decays over it; no pair
issued before it can mature), so a 10-h gap costs one step, not 10 h of missing samples.
``update_many`` is the per-sample recursion run on arrays (equal to it to round-off;
tests/test_estimation_default.py and tests/test_estimation_default_paths.py); its weights of a whole block
come from one stacked Cholesky solve (:func:`spd_solve`) of every solve step's systems.  The per-sample path
(``update``, ``predict``) runs the same recursions in place on a regular sample, in one compiled call
(:mod:`.combination_step`, numba) that also forecasts the horizons last asked; across a gap, or where numba
cannot load, it runs the batch path's recursions over the gap's samples.
"""

from __future__ import annotations

import logging
import math
from typing import Any, Sequence

import numpy as np

from .combination_kernels import SPD_STACK, ew_filter, horizon_plan, mean_var, quad_form, spd_solve, stein_factor
from .estimators import ARPredictor, PersistenceEstimator, compiled, steps_between
from .long_ar import LongARPredictor
from ..protocol import (BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast,
                       positive_param)
from ..registry import load
from ..report.report_kf import ReportKF

LOG = logging.getLogger(__name__)

__all__ = ["DefaultForecaster", "DEFAULT_GRID_S"]

VERSION = "1"
#: the horizons (s) the weights and σ are kept at (besides one sample)
DEFAULT_GRID_S = (1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0)
SIGMA_FLOOR = 0.05
#: samples per slice of the batch path's combination (its temporaries are COMBINE_ROWS × H × m × C floats)
COMBINE_ROWS = 256
#: EW pairs before σ comes from the combination's own errors (before: the channel's variance, the mean's error)
MIN_PAIRS = 10.0


class DefaultForecaster:
    """The combination of the module docstring.

    Parameters
    ----------
    components : sequence of str (default ("model", "identified", "long-ar", "ar", "persistence"))
        "model" (the report filter at the run's design point; left out where the run has no vessel),
        "long-ar" (first fit at 300 s), "ar" (first fit at 300 s where its order search allows),
        "persistence", or any registered estimator name.
    grid_s : sequence of float, s (default :data:`DEFAULT_GRID_S`)
    memory_s : float, s (default 1800)  — the weights' forgetting time.
    sigma_memory_s : float, s (default 900) — σ's forgetting time.
    mean_memory_s : float, s (default 1800) — the running mean's.
    prior_s : float, s (default 10) — n₀ Δt, the prior's weight in samples of time.
    weights_every_s : float, s (default 1) — how often the weights are re-solved.
    model_prior : float (default 1) — the model component's prior weight a₀.
    component_params : {component: {param: value}} — passed to the components' constructors.
    """

    name = "default"

    def __init__(self, *, components: Sequence[str] = ("model", "identified", "long-ar", "ar", "persistence"),
                 grid_s: Sequence[float] = DEFAULT_GRID_S, memory_s: float = 1800.0, sigma_memory_s: float = 900.0,
                 mean_memory_s: float = 1800.0, prior_s: float = 10.0, weights_every_s: float = 1.0,
                 model_prior: float = 1.0, component_params: dict[str, dict[str, Any]] | None = None):
        if isinstance(components, str) or not components or not all(isinstance(c, str) for c in components):
            raise EstimatorError(f"estimator 'default': params.components must be a list of estimator names, "
                                 f"got {components!r}")
        self.components = tuple(components)
        g = np.atleast_1d(np.asarray(grid_s, dtype=float))
        if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g <= 0):
            raise EstimatorError(f"estimator 'default': params.grid_s must be positive horizons in s, got {grid_s!r}")
        self.grid_s = g
        self.memory_s = positive_param(self.name, "memory_s", memory_s, "s")
        self.sigma_memory_s = positive_param(self.name, "sigma_memory_s", sigma_memory_s, "s")
        self.mean_memory_s = positive_param(self.name, "mean_memory_s", mean_memory_s, "s")
        self.prior_s = positive_param(self.name, "prior_s", prior_s, "s")
        self.weights_every_s = positive_param(self.name, "weights_every_s", weights_every_s, "s")
        self.component_params = dict(component_params or {})
        if isinstance(model_prior, bool) or not isinstance(model_prior, (int, float)) or not 0 <= model_prior <= 1:
            raise EstimatorError(f"estimator 'default': params.model_prior must be a number in [0, 1], got {model_prior!r}")
        self.model_prior = float(model_prior)
        self._ctx: EstimatorContext | None = None

    # ------------------------------------------------------------------------------------------ start
    def _make(self, name: str, dt: float):
        params = dict(self.component_params.get(name, {}))
        if name == "model":
            return ReportKF(name="default.model", **params)
        if name == "long-ar":
            return LongARPredictor(**({"first_fit_s": 300.0} | params))
        if name == "ar":  # the baseline itself, its first fit as soon as its order search allows (by 300 s)
            first = max(300.0, 4 * (80 + 2) * dt)
            return ARPredictor(**(({"first_fit_s": first} if first <= 600.0 else {}) | params))
        if name == "persistence":
            return PersistenceEstimator()
        return load(name, params)

    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        """Start the components (the model only where ``ctx`` has a vessel and a design point)."""
        dt = float(ctx.dt_s)
        self._dt = dt
        self._out_idx = np.array([j for j, o in enumerate(ctx.outputs) if o in ctx.channels], dtype=np.int64)
        modelled = tuple(ctx.outputs[j] for j in self._out_idx)
        self._ch_idx = np.array([ctx.channels.index(o) for o in modelled], dtype=np.int64)
        self._k, self._p, m = len(ctx.outputs), len(ctx.channels), len(modelled)
        self._comps, self._comp_names, self._comp_cols = [], [], []
        rngs = rng.spawn(len(self.components))
        for name, r in zip(self.components, rngs):
            if name == "model" and (ctx.vessel_object is None or ctx.design is None):
                LOG.info("estimator 'default': no vessel model in this run: combining %s",
                         [c for c in self.components if c != "model"])
                continue
            est = self._make(name, dt)
            try:
                info = est.start(ctx, rng=r)
            except EstimatorError as exc:
                if name == "model":
                    LOG.warning("estimator 'default': the model component cannot start (%s): left out", exc)
                    continue
                raise
            self._comps.append(est)
            self._comp_names.append(name)
            # which of ctx.outputs this component gives for each modelled channel
            self._comp_cols.append(np.array([o in info.estimates for o in modelled]))
        C = len(self._comps)
        if C == 0:
            raise EstimatorError("estimator 'default': no component could start")
        # the samples on either side of each grid horizon (a horizon off the sample grid lies between two)
        steps = np.unique(np.concatenate([[1], np.maximum(1, np.floor(self.grid_s / dt + 1e-9)),
                                          np.ceil(self.grid_s / dt - 1e-9)]).astype(np.int64))
        self._gsteps = steps
        Gn, M = steps.size, int(steps.max())
        self._M = M
        self._lam = math.exp(-dt / self.memory_s)
        self._lam_s = math.exp(-dt / self.sigma_memory_s)
        self._lam_mu = math.exp(-dt / self.mean_memory_s)
        self._n0 = self.prior_s / dt
        self._K = max(1, int(round(self.weights_every_s / dt)))
        self._R = np.array([float(ctx.noise_variance.get(o, 0.0)) for o in modelled])
        # the prior weights: on the vessel's own predictor where there is one (optimal where its model
        # holds), else the mean
        self._a0 = np.array([self.model_prior if n == "model" else 0.0 for n in self._comp_names])
        # state: ring of what was issued (index = step mod M), moments, mean sums, the step counter
        self._ring_d = np.zeros((M, Gn, m, C))
        self._ring_c = np.zeros((M, Gn, m))  # the combination's deviation forecast
        self._ring_mu = np.zeros((M, m))
        self._ring_ok = np.zeros((M, m), bool)
        # the ring slots of the pairs maturing at step n, by n mod M
        self._slots = (np.arange(M)[:, None] - steps[None, :]) % M  # (n − g) mod M
        # the weights' moments G, b, Y and the pair count cw are blocks of one augmented Gram matrix of
        # u = (d, y, 1) per grid horizon and channel, so that one sample updates them all at once
        A = self._A = np.zeros((Gn, m, C + 2, C + 2))
        self._G, self._b, self._Y, self._cw = A[..., :C, :C], A[..., :C, C], A[..., C, C], A[..., C + 1, C + 1]
        self._SC = np.zeros((Gn, m, 2))  # σ's EW sums: the squared errors and their count, decayed together
        self._S2, self._cnt = self._SC[..., 0], self._SC[..., 1]
        self._W = np.zeros((m, 3))  # EW Σ1, Σz, Σz²
        self._a = np.broadcast_to(self._a0, (Gn, m, C)).copy()
        self._pattern = np.zeros((m, C), bool)  # which components forecast each channel
        self._step = -1
        self._t_last: float | None = None
        self._state = None  # (μ (m,), v (m,), est (m,), est σ (m,), σ² grid (Gn, m), comp. mean at 0 (C, m))
        self._cache: dict[bytes, tuple] = {}
        # the components' query times at each update: the grid's, then those of the horizons last asked
        # (a replay or a stream asks the same ones after every update), whose forecasts predict() reuses
        self._gq = steps * dt
        self._ask: tuple | None = None  # (key, plan) of the horizons last asked
        self._q_all = self._gq
        self._fq_ask: np.ndarray | None = None  # (Q, C, m) the components' forecasts at the asked query times
        self._cols = np.stack(self._comp_cols)  # (C, m)
        self._all_cols = bool(self._cols.all())
        self._g1 = (steps + 1.0)[:, None]  # (Gn, 1) the span, in samples, of an h-step residual's correlation
        self._eye, self._ridge, self._has_a0 = np.eye(C), 1e-9 * self._n0, bool(np.any(self._a0))
        self._out_all = bool(np.array_equal(self._out_idx, np.arange(self._k)))  # no index needed
        self._ch_all = bool(np.array_equal(self._ch_idx, np.arange(self._p)))
        self._nan_k = np.full(self._k, np.nan)
        # the compiled per-sample step (combination_step): its constants, outputs (μ, v, σ² (Gn, m), estimate,
        # its σ) and the asked horizons' plan (none yet)
        self._jit = True
        self._jit_fc = False
        self._sqrt_R, self._g1v = np.sqrt(self._R), self._g1[:, 0].copy()
        self._jit_par = np.array([self._lam, self._lam_s, self._lam_mu, 30.0 / dt, self._ridge, SIGMA_FLOOR, MIN_PAIRS])
        self._jit_buf = (np.empty(m), np.empty(m), np.empty((Gn, m)), np.empty(m), np.empty(m))
        self._jit_ask(horizon_plan(np.zeros(0), dt, steps))
        self._ctx = ctx
        self._modelled = modelled
        return EstimatorInfo(name=self.name, version=VERSION, estimates=modelled, has_sigma=True, ready_after_s=0.0,
                             notes={"components": list(self._comp_names) + ["mean"],
                                    "grid_steps": steps.tolist(), "memory_s": self.memory_s,
                                    "sigma_memory_s": self.sigma_memory_s, "prior_s": self.prior_s,
                                    "sigma": "the combination's own causal residuals per channel and horizon"})

    # ------------------------------------------------------------------------------------------ horizons
    def _plan(self, horizons_s) -> tuple:
        """For asked horizons (H,): the component query times (Q,) s, and per horizon the two query columns,
        the interpolation weight between them, the grid points around it with their weight, and the step-0
        mask."""
        h = np.atleast_1d(np.asarray(horizons_s, dtype=float))
        key = h.tobytes()
        hit = self._cache.get(key) if h.ndim == 1 else None  # a cached set was checked when it was planned
        if hit is not None:
            return hit
        if h.ndim != 1 or not np.all(np.isfinite(h)) or np.any(h < 0):
            raise EstimatorError(f"estimator 'default': horizons must be a 1-D array of finite times >= 0 s, got {h!r}")
        hit = horizon_plan(h, self._dt, self._gsteps)
        if len(self._cache) > 16:
            self._cache.clear()
        self._cache[key] = hit
        return hit

    # ------------------------------------------------------------------------------------------ the core
    def _core(self, Z: np.ndarray, Fg: np.ndarray) -> tuple:
        """Advance over N regular samples.  ``Z`` (N, m) measured (NaN missing); ``Fg`` (N, Gn, m, C) the
        components' forecasts at the grid (NaN = none).  Returns (μ (N, m), v (N, m), a (N, Gn, m, C),
        σ² (N, Gn, m)).

        Where the set of components that forecast a channel changes (one becomes ready), that channel's
        moments restart from κ pseudo-samples of its current weights (the newcomer's at 0), and the pairs
        issued before the change are dropped: a component's forecast counted as the mean while it was not
        ready would bias its weight for a whole memory."""
        pattern = np.isfinite(Fg).all(axis=1)  # (N, m, C)
        # a sample with no finite measurement issues no pair: a dropout of every channel is a gap's sample
        issued = np.isfinite(Fg).any(axis=(1, 2, 3)) & np.isfinite(Z).any(axis=1)
        rows = np.flatnonzero(issued)
        seq = np.concatenate([self._pattern[None], pattern[rows]])  # the patterns in issue order
        moved = np.flatnonzero((seq[1:] != seq[:-1]).any(axis=(1, 2)))
        cuts = [(int(rows[k]), seq[k + 1] != seq[k]) for k in moved]
        if not cuts:
            return self._segment(Z, Fg, issued)
        parts, a0 = [], 0
        for i, changed in cuts:
            if i > a0:
                parts.append(self._segment(Z[a0:i], Fg[a0:i], issued[a0:i]))
            self._restart(np.flatnonzero(changed.any(axis=1)), pattern[i])
            a0 = i
        parts.append(self._segment(Z[a0:], Fg[a0:], issued[a0:]))
        return tuple(np.concatenate(x) for x in zip(*parts))

    def _restart(self, channels: np.ndarray, pattern: np.ndarray) -> None:
        """Restart the weight moments of ``channels`` at the current weights (see :meth:`_core`)."""
        _, v = mean_var(self._R, self._dt, self._W)
        v = v[channels]
        C = len(self._comps)
        a = np.where(pattern[channels][None], self._a[:, channels], 0.0)  # (Gn, mc, C)
        kap = (self._n0 * v)[None, :, None]
        self._G[:, channels] = kap[..., None] * np.eye(C)
        self._b[:, channels] = kap * a
        self._Y[:, channels] = 0.0
        self._cw[:, channels] = 0.0
        self._S2[:, channels] = 0.0  # σ too: the errors before the change were another combination's
        self._cnt[:, channels] = 0.0
        self._a[:, channels] = a
        self._ring_ok[:, channels] = False
        self._pattern = pattern.copy()

    def _shrink(self, a: np.ndarray, G: np.ndarray, rhs: np.ndarray, Y: np.ndarray, cw: np.ndarray,
                ridge: np.ndarray | float = 0.0) -> np.ndarray:
        """The weights used (…, Gn, m, C) from the least-squares ones ``a`` (``(G + ridge I) a = rhs``): shrunk toward the
        mean, and, where a model is a component, toward the model as far as the channels' pooled evidence (the
        gain over the model and its chance value, each relative to the channel's mean square) does not show the
        model off: one model serves every channel, and a channel whose measurements are noise-dominated cannot
        tell by itself.

        Per pair (n = ``cw`` EW pairs), the fitted weights explain e = (a − a₀)ᵀG(a − a₀)/n more of the
        target's mean square Y/n than a₀ does, in-sample; C weights fitted to targets with no relation to the
        components beyond the prior would show q = C ((g + 1) r_m + R)/n, with the residual's motion part
        r_m = max((Y − aᵀGa)/n − R, 0), whose products with the h-step deviations stay correlated over about
        g + 1 samples, and the sensor noise R, white.  The factor toward a₀ is the positive-part (James-Stein)
        1 − q/e clipped to [0, 1] (NaN to 0) where Y > 0 and n > 0, else 1.  Toward the mean (a₀ = 0),
        aᵀGa = aᵀ rhs (the solve's own equations: one product, not a quadratic form) and q/e = C((g + 1) r_m
        + R)/aᵀGa (n cancels).  The caller silences the floating-point warnings (n = 0 before any pair)."""
        C = a.shape[-1]
        aGa = np.einsum("...i,...i->...", a, rhs)
        Q = Y - aGa  # → C ((g + 1) r_m + R), in place
        Q /= cw
        Q -= self._R
        np.maximum(Q, 0.0, out=Q)
        Q *= self._g1
        Q += self._R
        Q *= C
        ok = (Y > 0) & (cw > 0)
        toward_mean = stein_factor(Q / aGa, ok)[..., None] * a
        if not self._has_a0:
            return toward_mean
        q = Q / cw
        da = a - self._a0
        e = quad_form(da, G)
        if not (isinstance(ridge, float) and ridge == 0.0):  # G without its ridge: (a − a₀)ᵀ(G + ridge I)(a − a₀)
            e += ridge * np.einsum("...i,...i->...", da, da)
        e /= cw
        fm = stein_factor(q / e, ok)
        s2 = Y / cw
        x, y = q / s2, e / s2
        f_pool = 1.0 - np.sum(np.where(np.isnan(x), 0.0, x), axis=-1) / np.sum(np.where(np.isnan(y), 0.0, y), axis=-1)
        off = np.where(np.isnan(f_pool), 0.0, np.clip(f_pool, 0.0, 1.0))[..., None, None]  # (…, Gn, 1, 1)
        toward_model = self._a0 + fm[..., None] * (a - self._a0)
        return (1.0 - off) * toward_model + off * toward_mean

    def _solve(self, G: np.ndarray, b: np.ndarray, Y: np.ndarray, cw: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The weights used (…, Gn, m, C) from the moments (``G`` (…, Gn, m, C, C), ``b`` (…, Gn, m, C), ``Y``,
        ``cw`` (…, Gn, m), the channels' variance ``v`` (…, m)), at one step or stacked over S solve steps:
        eq (2) with a vanishing ridge toward the prior weights, all of them in one batched solve, then
        :meth:`_shrink`."""
        eps = (self._ridge * v + 1e-200)[..., None, :, None]
        rhs = b + eps * self._a0 if self._has_a0 else b  # (b + 0 is b)
        if b[..., 0].size < SPD_STACK:
            Gs = G + eps[..., None] * self._eye
            sol = np.linalg.solve(Gs, rhs[..., None])[..., 0]
        else:  # the batch path's stacks: the Cholesky factor over the whole stack at once (spd_solve)
            Gs = None
            sol = spd_solve(G, rhs, eps[..., 0])
        with np.errstate(invalid="ignore", divide="ignore"):
            return self._shrink(sol, G if Gs is None else Gs, rhs, Y, cw, eps[..., 0] if Gs is None else 0.0)

    def _segment(self, Z: np.ndarray, Fg: np.ndarray, issued: np.ndarray) -> tuple:
        """:meth:`_core` on a stretch with one pattern of components."""
        N, m = Z.shape
        Gn, C, M = self._gsteps.size, len(self._comps), self._M
        fin = np.isfinite(Z)
        z0 = np.where(fin, Z, 0.0)
        u = np.stack([fin, z0, z0 * z0], axis=-1).astype(float)
        W = ew_filter(u, self._lam_mu, self._W)  # (N, m, 3)
        mu, v = mean_var(self._R, self._dt, W)
        d = np.nan_to_num(Fg - mu[:, None, :, None], nan=0.0, posinf=0.0, neginf=0.0)  # (N, Gn, m, C)
        n_idx = self._step + 1 + np.arange(N)  # the regular step of each sample
        # matured pairs: issued at n − g (in the ring or earlier in this stretch)
        Dm = np.zeros((N, Gn, m, C))
        MUm = np.zeros((N, Gn, m))
        OKm = np.zeros((N, Gn, m), bool)
        src = n_idx[:, None] - self._gsteps[None, :] - (self._step + 1)  # index into this stretch, < 0: ring
        inb = src >= 0
        ii, gg = np.nonzero(inb)
        Dm[ii, gg] = d[src[ii, gg], gg]
        MUm[ii, gg] = mu[src[ii, gg]]
        OKm[ii, gg] = issued[src[ii, gg]][:, None]
        ii, gg = np.nonzero(~inb)
        slot = (n_idx[ii] - self._gsteps[gg]) % M
        Dm[ii, gg] = self._ring_d[slot, gg]
        MUm[ii, gg] = self._ring_mu[slot]
        OKm[ii, gg] = self._ring_ok[slot] & (n_idx[ii] - self._gsteps[gg] >= 0)[:, None]
        valid = OKm & fin[:, None, :]
        vf = valid.astype(float)
        y = np.where(valid, z0[:, None, :] - MUm, 0.0)  # (N, Gn, m)
        G = ew_filter(vf[..., None, None] * Dm[..., :, None] * Dm[..., None, :], self._lam, self._G)
        b = ew_filter(vf[..., None] * Dm * y[..., None], self._lam, self._b)
        Y = ew_filter(y * y, self._lam, self._Y)
        cw = ew_filter(vf, self._lam, self._cw)
        # weights at the solve steps, held between them; a vanishing ridge toward the mean (a = 0)
        solve_at = np.flatnonzero(n_idx % self._K == 0)
        if solve_at.size == N:  # a solve at every sample (Δt ≥ weights_every_s): no gather, no hold
            a = self._solve(G, b, Y, cw, v)
        elif solve_at.size:
            sol = self._solve(G[solve_at], b[solve_at], Y[solve_at], cw[solve_at], v[solve_at])
            # each sample holds the weights of the last solve at or before it (before the first: those in force)
            held = np.searchsorted(solve_at, np.arange(N), side="right")  # 0: none yet in this stretch
            a = np.concatenate([self._a[None], sol])[held]
        else:
            a = np.broadcast_to(self._a, (N, Gn, m, C)).copy()
        comb = np.sum(a * d, axis=-1)  # (N, Gn, m) the combination's deviation forecasts
        # the combination's matured errors (its own forecasts, issued n − g)
        Cm = np.zeros((N, Gn, m))
        ii, gg = np.nonzero(inb)
        Cm[ii, gg] = comb[src[ii, gg], gg]
        ii, gg = np.nonzero(~inb)
        Cm[ii, gg] = self._ring_c[(n_idx[ii] - self._gsteps[gg]) % M, gg]
        e2 = np.where(valid, (y - Cm) ** 2, 0.0)
        S2 = ew_filter(e2, self._lam_s, self._S2)
        cnt = ew_filter(vf, self._lam_s, self._cnt)
        with np.errstate(invalid="ignore", divide="ignore"):
            mse = np.where(cnt >= MIN_PAIRS, S2 / cnt, v[:, None, :])
        sig2 = np.maximum(mse - self._R, SIGMA_FLOOR * mse)
        # carry the state; the ring takes the last M rows
        keep = np.arange(max(0, N - M), N)
        slot = n_idx[keep] % M
        self._ring_d[slot] = d[keep]
        self._ring_c[slot] = comb[keep]
        self._ring_mu[slot] = mu[keep]
        self._ring_ok[slot] = issued[keep][:, None]
        self._W = W[-1]
        self._S2[...], self._cnt[...] = S2[-1], cnt[-1]  # views of SC
        self._G[...], self._b[...], self._Y[...], self._cw[...] = G[-1], b[-1], Y[-1], cw[-1]  # blocks of A
        self._a = a[-1].copy()
        self._step = int(n_idx[-1])
        return mu, v, a, sig2

    # ------------------------------------------------------------------------------------------ protocol
    def _require_started(self) -> None:
        if self._ctx is None:
            raise EstimatorError("estimator 'default': start(ctx, rng=...) must be called before update/predict")

    def _check_z(self, z: np.ndarray, t_s: float) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        if z.shape != (self._p,):
            raise EstimatorError(f"estimator 'default': measurement at t = {t_s:.6g} s has shape {z.shape}, "
                                 f"expected ({self._p},) (one value per channel)")
        return z

    def _steps_between(self, t: np.ndarray) -> np.ndarray:
        return steps_between(self.name, t, self._t_last, self._dt)

    def _estimate(self, comp_mean: np.ndarray, comp_sig: np.ndarray, zc: np.ndarray, mu, v):
        """(estimate (N, m), σ (N, m)) from the components' estimates (N, C, m) and σ: the first finite one,
        else the measurement (σ √R), else the mean (σ √v)."""
        est = np.where(np.isfinite(zc), zc, mu)
        sig = np.where(np.isfinite(zc), np.sqrt(self._R), np.sqrt(v))
        for c in range(comp_mean.shape[1] - 1, -1, -1):
            ok = np.isfinite(comp_mean[:, c]) & np.isfinite(comp_sig[:, c])
            est = np.where(ok, comp_mean[:, c], est)
            sig = np.where(ok, comp_sig[:, c], sig)
        return est, sig

    def _gather(self, means, sigmas) -> tuple[np.ndarray, np.ndarray]:
        """Components' outputs (N, k)/(N, Q, k) per component → (N, C, m) / (N, Q, C, m) of the modelled
        channels, NaN where a component does not give that channel."""
        C = len(self._comps)
        out_m = np.stack([np.where(self._comp_cols[c], means[c][..., self._out_idx], np.nan) for c in range(C)], axis=-2)
        out_s = np.stack([np.where(self._comp_cols[c], sigmas[c][..., self._out_idx], np.nan) for c in range(C)],
                         axis=-2)
        return out_m, out_s

    def _advance(self, gaps: np.ndarray, Zc: np.ndarray, Fq: np.ndarray, plan_grid: np.ndarray) -> tuple:
        """Spread N real samples onto the regular grid (gaps as missing samples) and run the core; a gap of M
        (the longest grid step) missing samples or more is crossed by :meth:`_skip` instead of spread."""
        long = np.flatnonzero(gaps - 1 >= self._M)
        if long.size:
            parts = []
            for a, b in zip(np.r_[0, long], np.r_[long, gaps.size]):
                if a == b:
                    continue
                g = gaps[a:b].copy()
                if gaps[a] - 1 >= self._M:
                    self._skip(int(g[0]) - 1)
                    g[0] = 1
                parts.append(self._advance(g, Zc[a:b], Fq[a:b], plan_grid))
            return tuple(np.concatenate(x) for x in zip(*parts))
        pos = np.cumsum(gaps) - 1
        Nf = int(pos[-1]) + 1
        m = Zc.shape[1]
        Gn, C = self._gsteps.size, len(self._comps)
        Zf = np.full((Nf, m), np.nan)
        Zf[pos] = Zc
        Fg = np.full((Nf, Gn, m, C), np.nan)
        Fg[pos] = np.moveaxis(Fq[:, plan_grid], 2, 3)  # (N, Gn, C, m) → (N, Gn, m, C)
        mu, v, a, sig2 = self._core(Zf, Fg)
        return mu[pos], v[pos], a[pos], sig2[pos]

    def _skip(self, k: int) -> None:
        """Cross ``k`` ≥ M missing samples in closed form, as the core would run them: no pair is issued or
        matures (every pair issued before the gap had its target inside it), every moment decays by its
        forgetting factor to the power k, and the weights are those solved at the gap's last solve step."""
        n0 = self._step
        last = ((n0 + k) // self._K) * self._K  # the last solve step in (n0, n0 + k], if any
        if last > n0:
            j = last - n0
            f = self._lam ** j
            _, v = mean_var(self._R, self._dt, self._W * self._lam_mu ** j)
            self._a = self._solve((f * self._G)[None], (f * self._b)[None], (f * self._Y)[None],
                                  (f * self._cw)[None], v[None])[0]
        f, fs = self._lam ** k, self._lam_s ** k
        self._W = self._W * self._lam_mu ** k
        self._G *= f  # in place: the blocks of A
        self._b *= f
        self._Y *= f
        self._cw *= f
        self._SC *= fs
        self._ring_ok[:] = False
        self._step = n0 + k

    def _combine(self, plan, Fq, mu, a, sig2, est, est_sig) -> tuple[np.ndarray, np.ndarray]:
        """Forecast (N, H, m) and σ (N, H, m) by eq (1) from the components' forecasts at the query times
        ``Fq`` (N, Q, C, m), the weights ``a`` (N, Gn, m, C) and σ² (N, Gn, m) on the grid."""
        _, col_lo, col_hi, w, _, zero, (Wg, Wl, off_grid, P, hWl, any_zero) = plan
        N, Gn, m, C = a.shape
        if N == 1 and np.isfinite(Fq).all():  # one sample: the interpolation as one product (ε-equal to below)
            if off_grid:
                F = P @ Fq[0].transpose(1, 0, 2)  # (C, H, m); no copy of the components' (Q, C, m) view
                dev = F.transpose(1, 2, 0)[None] - mu[:, None, :, None]  # (N, H, m, C)
            else:  # every horizon on the sample grid: P selects one column each
                dev = Fq[0][col_lo].transpose(0, 2, 1)[None] - mu[:, None, :, None]
            ah = (Wg @ a.reshape(N, Gn, m * C)).reshape(N, -1, m, C)  # the weights interpolated to the horizons
            pm = np.einsum("nhmc,nhmc->nhm", ah, dev)
        else:
            H = col_lo.size
            # horizons on consecutive query columns (the usual grid): a view, not a gathered copy
            cols = slice(int(col_lo[0]), int(col_lo[0]) + H) if H and np.array_equal(
                col_lo, np.arange(col_lo[0], col_lo[0] + H)) else col_lo
            pm = np.empty((N, H, m))
            # in slices of COMBINE_ROWS samples: the (n, H, m, C) temporaries stay in cache (a whole block's are
            # tens of MB, memory-bound: 24 -> 8 us/sample at H = 151, C = 5, m = 3); the same arithmetic per sample
            for s0 in range(0, N, COMBINE_ROWS):
                sl = slice(s0, min(N, s0 + COMBINE_ROWS))
                n = sl.stop - sl.start
                F = Fq[sl, cols]
                if off_grid:
                    F = (1.0 - w)[None, :, None, None] * F + w[None, :, None, None] * Fq[sl, col_hi]
                dev = F.transpose(0, 1, 3, 2) - mu[sl, None, :, None]
                dev[np.isnan(dev)] = 0.0  # a component not ready counts as the mean
                ah = (Wg @ a[sl].reshape(n, Gn, m * C)).reshape(n, -1, m, C)  # the weights at the horizons
                np.einsum("nhmc,nhmc->nhm", ah, dev, out=pm[sl])
        pm += mu[:, None, :]
        ps = np.log(np.maximum(sig2, 1e-300))
        ps = hWl @ ps  # ½ ln σ² interpolated (½ is exact in floating point)
        np.exp(ps, out=ps)
        if any_zero:
            pm[:, zero] = est[:, None]
            ps[:, zero] = est_sig[:, None]
        return pm, ps

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        """One measurement vector (p,), NaN for a dropout; the estimate (k,) and its σ."""
        self._require_started()
        t_s = float(t_s)
        z = self._check_z(z, t_s)
        d = None if self._t_last is None else t_s - self._t_last
        gap = 1 if d is None or 0.75 * self._dt <= d < 1.5 * self._dt else int(self._steps_between(np.array([t_s]))[0])
        means, sigmas, preds, q = [], [], [], self._q_all
        for est in self._comps:
            e = est.update(t_s, z)
            means.append(e.mean)
            sigmas.append(self._nan_k if e.sigma is None else e.sigma)
            preds.append(est.predict(q).mean)
        cm, cs = np.array(means, float), np.array(sigmas, float)  # (C, k)
        F = np.array(preds, float)  # (C, Q, k) the components' forecasts at the query times
        if gap == 1 and self._jit and F.shape == (cm.shape[0], self._q_all.size, self._k) and cm.shape == cs.shape:
            k = compiled("combination_step")  # the next sample on the grid: one compiled step
            if k is not None:
                return self._jit_update(k.step, t_s, z, F, cm, cs)
            self._jit = False
        fq = F.transpose(1, 0, 2)  # (Q, C, k)
        if not self._out_all:
            cm, cs, fq = cm[:, self._out_idx], cs[:, self._out_idx], fq[..., self._out_idx]
        cols = self._cols
        if not self._all_cols:  # a component that does not give a channel: NaN there
            cm, cs = np.where(cols, cm, np.nan), np.where(cols, cs, np.nan)
            fq = np.where(cols[None], fq, np.nan)
        Gq = self._gq.size
        self._fq_ask = fq[Gq:] if self._ask is not None else None
        zc = z if self._ch_all else z[self._ch_idx]
        # a gap, or no numba: the batch path's recursions over the sample (and a gap's missing ones before it)
        mu, v, a, sig2 = (x[-1] for x in self._advance(np.array([gap]), zc[None], fq[None, :Gq], np.arange(Gq)))
        est, est_sig = (x[0] for x in self._estimate(cm[None], cs[None], zc[None], mu[None], v[None]))
        self._state = (mu, v, est, est_sig, sig2, a)
        self._t_last = t_s
        self._jit_fc = False
        return self._estimate_out(est, est_sig)

    def _estimate_out(self, est: np.ndarray, est_sig: np.ndarray) -> Estimate:
        """The modelled channels' estimate and σ (m,) as an :class:`Estimate` of every output (k,)."""
        if self._out_all:
            return Estimate(mean=est.copy(), sigma=est_sig.copy())
        mean = np.full(self._k, np.nan)
        sigma = np.full(self._k, np.nan)
        mean[self._out_idx], sigma[self._out_idx] = est, est_sig
        return Estimate(mean=mean, sigma=sigma)

    def _jit_update(self, step, t_s: float, z: np.ndarray, F: np.ndarray, cm: np.ndarray, cs: np.ndarray) -> Estimate:
        """:meth:`update` of the next regular sample by :func:`.combination_step.step`, which also forecasts the
        horizons last asked (what ``predict`` then returns); a change of the components' pattern restarts the
        moments first, as :meth:`_core` does."""
        b = self._jit_buf
        n = self._step + 1
        for _ in range(2):
            r = step(z, F, cm, cs, self._out_idx, self._ch_idx, self._cols, self._pattern, self._ring_d, self._ring_c,
                     self._ring_mu, self._ring_ok, self._slots, self._gsteps, self._A, self._SC, self._W, self._a,
                     self._R, self._sqrt_R, self._a0, self._g1v, self._jit_par, n, self._K, self._has_a0,
                     self._gq.size, *self._jit_plan, *b, *self._jit_fc_buf)
            if r == 0:  # combination_step.OK
                break
            fg = np.where(self._cols.T[None], np.swapaxes(F[:, :self._gq.size][..., self._out_idx], 0, 1)
                          .transpose(0, 2, 1), np.nan)  # (Gn, m, C)
            pattern = np.isfinite(fg).all(axis=0)
            self._restart(np.flatnonzero((pattern != self._pattern).any(axis=1)), pattern)
        self._step = n
        mu, v, sig2, est, est_sig = b
        self._state = (mu, v, est, est_sig, sig2, self._a)
        self._t_last = t_s
        self._fq_ask = None
        self._jit_fc = self._ask is not None
        return self._estimate_out(est.copy(), est_sig.copy())

    def _jit_ask(self, plan: tuple) -> None:
        """The compiled step's copy of the asked horizons' plan and its forecast buffers (H, m)."""
        _, col_lo, col_hi, w, _, zero, (Wg, _, _, _, hWl, _) = plan
        m = self._out_idx.size
        self._jit_plan = tuple(np.ascontiguousarray(x) for x in (col_lo.astype(np.int64), col_hi.astype(np.int64),
                                                                  w.astype(float), Wg, hWl, zero.astype(bool)))
        self._jit_fc_buf = (np.empty((col_lo.size, m)), np.empty((col_lo.size, m)))

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        """Forecast (H, k) and σ (H, k) at ``horizons_s`` (H,) s from the last update."""
        self._require_started()
        plan = self._plan(horizons_s)
        if self._state is None:
            H = plan[5].size
            return Forecast(mean=np.full((H, self._k), np.nan), sigma=np.full((H, self._k), np.nan))
        mu, v, est, est_sig, sig2, a = self._state
        if self._jit_fc and self._ask[1] is plan:  # the compiled step forecast these horizons already
            return self._forecast_out(plan, *(x.copy() for x in self._jit_fc_buf))
        if self._ask is not None and self._ask[1] is plan and self._fq_ask is not None:
            Fq = self._fq_ask[None]  # the components' forecasts the last update asked for (the same horizons)
        else:
            fq = [np.asarray(c.predict(plan[0]).mean, float) for c in self._comps]
            Fq = np.stack([f[:, self._out_idx] for f in fq], axis=-2)[None]  # (1, Q, C, m)
            Fq = np.where(self._cols[None, None], Fq, np.nan)
            self._ask = (None, plan)
            self._q_all = np.concatenate([self._gq, plan[0]])
            self._fq_ask = None
            self._jit_ask(plan)
        pm, ps = self._combine(plan, Fq, mu[None], a[None], sig2[None], est[None], est_sig[None])
        return self._forecast_out(plan, pm[0], ps[0])

    def _forecast_out(self, plan: tuple, pm: np.ndarray, ps: np.ndarray) -> Forecast:
        """The modelled channels' forecast and σ (H, m) as a :class:`Forecast` of every output (H, k)."""
        if self._out_all:
            return Forecast(mean=pm, sigma=ps)
        H = plan[5].size
        mean = np.full((H, self._k), np.nan)
        sigma = np.full((H, self._k), np.nan)
        mean[:, self._out_idx], sigma[:, self._out_idx] = pm, ps
        return Forecast(mean=mean, sigma=sigma)

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` updates each followed by ``predict(horizons_s)``: the components' own batch paths
        (where they have one) and the core's recursions on arrays."""
        self._require_started()
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        N = t.size
        if Z.shape != (N, self._p):
            raise EstimatorError(f"estimator 'default': update_many needs Z of shape ({N}, {self._p}), got {Z.shape}")
        plan = self._plan(horizons_s)
        H = plan[5].size
        out_m = np.full((N, self._k), np.nan)
        out_s = np.full((N, self._k), np.nan)
        pred_m = np.full((N, H, self._k), np.nan)
        pred_s = np.full((N, H, self._k), np.nan)
        if N == 0:
            return BatchOutput(mean=out_m, sigma=out_s, pred_mean=pred_m, pred_sigma=pred_s)
        gaps = self._steps_between(t)
        gq = self._gsteps * self._dt
        q_all = np.concatenate([gq, plan[0]])
        means, sigmas, fq = [], [], []
        for est in self._comps:
            many = getattr(est, "update_many", None)
            if many is not None:
                o = many(t, Z, q_all)
                means.append(np.asarray(o.mean, float))
                sigmas.append(np.full((N, self._k), np.nan) if o.sigma is None else np.asarray(o.sigma, float))
                fq.append(np.asarray(o.pred_mean, float))
            else:
                mm, sg, ff = np.empty((N, self._k)), np.full((N, self._k), np.nan), np.empty((N, q_all.size, self._k))
                for i in range(N):
                    e = est.update(float(t[i]), Z[i])
                    mm[i] = e.mean
                    if e.sigma is not None:
                        sg[i] = e.sigma
                    ff[i] = est.predict(q_all).mean
                means.append(mm)
                sigmas.append(sg)
                fq.append(ff)
        cm, cs = self._gather(means, sigmas)
        Fall = np.stack([f[..., self._out_idx] for f in fq], axis=-2)  # (N, Gq + Q, C, m)
        Fall = np.where(np.stack(self._comp_cols)[None, None], Fall, np.nan)
        zc = Z[:, self._ch_idx]
        Gq = gq.size
        mu, v, a, sig2 = self._advance(gaps, zc, Fall, np.arange(Gq))
        est, est_sig = self._estimate(cm, cs, zc, mu, v)
        self._state = (mu[-1], v[-1], est[-1], est_sig[-1], sig2[-1], a[-1])
        self._t_last = float(t[-1])
        self._fq_ask = None  # a predict() after a batch asks the components afresh
        self._jit_fc = False
        pm, ps = self._combine(plan, Fall[:, Gq:], mu, a, sig2, est, est_sig)
        out_m[:, self._out_idx], out_s[:, self._out_idx] = est, est_sig
        pred_m[:, :, self._out_idx], pred_s[:, :, self._out_idx] = pm, ps
        return BatchOutput(mean=out_m, sigma=out_s, pred_mean=pred_m, pred_sigma=pred_s)
