"""``identified``: an estimator that needs no vessel model. It identifies one from the measured motions.

It buffers the samples of the fitting window [t₀, t₀ + ``fit_until``) (t₀ the first sample's time),
identifies a reduced-order stochastic model from them (:func:`shipcast.estimation.identify.identify_modes`:
modes driven by shaped noise, maximum likelihood, order by AIC), and from then on filters and predicts
with it: the Kalman filter with the covariance propagated every step, the predictor e^{Aτ} x̂ with
σ²(τ) = diag C (X − e^{Aτ}(X − P)e^{Aᵀτ}) Cᵀ (report eqs 76–80).  With ``refit_every`` it refits every
so often on the last ``fit_window`` seconds (warm-started at the current order) and re-runs the filter
over that window to restart from the new model's state.

Causal: the estimate and forecast returned at time t use the samples up to t only; the first fit
happens at the first sample at or after t₀ + fit_until and uses the samples before it.

Model swap (``swap_after``, s): a (re)fit is *requested* at sample k (the first at or after its time) and
uses the samples up to k.  With ``swap_after = 0`` (the default) it runs there and then, in the caller, and
the new model serves sample k on.  With ``swap_after > 0`` it runs in a worker thread (``fit_worker =
"thread"``) while the stream keeps serving from the current model (NaN before the first model), and the new
model takes effect at the first sample at or after t_k + swap_after: it is re-run through the samples
(k, k_swap] and serves k_swap on.  The swap sample is fixed by the time stamps, not by when the worker
finishes: if the fit is not done by then, that sample waits for it.  So a given input gives the same
output bits on any machine, fast or slow, threaded or inline (``fit_worker = "inline"`` runs the fit at
k in the caller and swaps at k_swap: the reference the thread is tested against).

Irregular time stamps: every step uses the exact discretisation Φ = e^{AΔt}, Qd (Van Loan) of its own
Δt; (Φ, Qd) are cached by Δt rounded to 1 µs (a 1 µs change of Δt changes Φ by ~‖A‖·1e-6 ≲ 1e-6, below
any sensor's resolution), so a regular log costs one discretisation and a jittery one a bounded cache.
The identified outputs are the measured channels themselves: ``estimates`` is the outputs the
context asks for that are also channels (NaN for the others).

Batch path: ``update_many`` is the per-sample path, except that a run of samples the steady state serves (a
model in effect, no fit pending or due, every channel finite, one Δt) is one linear recurrence
(:func:`shipcast.recurrence.linear_recurrence`) and its estimates and forecasts matrix products of the states;
equal to the per-sample path to round-off (tests/test_estimation_identified.py).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import OrderedDict
from dataclasses import replace
from typing import Any, Callable

import numpy as np
import scipy.linalg as sla

from ...recurrence import linear_recurrence
from ...statespace import van_loan
from ...units import parse_duration
from ..kalman.core import check_state, kf_update, prior_after_s
from .modes import IdentifiedModel, identify_modes
from ..protocol import BatchOutput, Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast

LOG = logging.getLogger(__name__)

__all__ = ["IdentifiedEstimator", "ModelFilter", "holdout_identify", "holdout_score"]

_CACHE_SIZE = 512
#: the fewest samples a held-out order search fits on (below, the window is not split)
MIN_HOLDOUT_FIT = 100
_FIT_WORKERS = ("thread", "inline")
_REFIT_ORDERS = ("keep", "grow")


def _duration(value, name: str, *, allow_none: bool = False, allow_zero: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, str) and value.strip().lower() in ("none", "off", "") and allow_none:
        return None
    try:
        out = parse_duration(value, name=name)
    except ValueError as exc:
        raise EstimatorError(f"estimator 'identified': {exc}") from None
    if allow_zero and out == 0:
        return 0.0
    if not out > 0:
        raise EstimatorError(f"estimator 'identified': {name} must be {'>=' if allow_zero else '>'} 0 s, got {value!r}")
    return out


class ModelFilter:
    """Time-varying Kalman filter and predictor of an :class:`IdentifiedModel` at any time stamps.

    ``step(dt_s, z)``: propagate by ``dt_s`` (s, exact discretisation; 0 for the first sample) and
    update with ``z`` (p,) SI, NaN = dropout; returns the NIS (NaN when no channel was used).
    ``x`` (n,) and ``P`` (n, n) are the posterior state and covariance.

    Steady state: once a step with every channel and the same Δt as the step before changes P by at most
    ``steady_rtol`` × max |P| (1e-13 by default; 0 = never), the gain is frozen and the following steps of that
    Δt with every channel skip the covariance recursion (the state only).  A dropout or another Δt goes
    back to the general path from the frozen P.  Then P differs from the recursion's by at most
    steady_rtol / (1 − ρ) relative (ρ the Riccati recursion's contraction per step), ~1e-10; a test bounds the
    difference of the outputs over a record with dropouts.

    A gap longer than 36 of the slowest decay times (``reset_after_s``) resets the state to its prior
    (x = 0, P = X, the stationary covariance), which is the exact prediction over it to round-off, without the
    matrix exponential of a huge Δt (whose Van Loan blocks overflow).  The state after every step must be
    finite (:class:`~shipcast.estimation.kalman.core.FilterStateError` otherwise).
    """

    def __init__(self, model: IdentifiedModel, *, steady_rtol: float = 1e-13):
        self.model = model
        self.A, self.C, self.R, self.mu = model.A, model.C, model.R, model.mean
        self.Qc = model.G @ model.G.T
        self.X = sla.solve_continuous_lyapunov(self.A, -self.Qc)
        self.X = 0.5 * (self.X + self.X.T)
        self.n, self.p = self.A.shape[0], self.C.shape[0]
        self.x = np.zeros(self.n)
        self.P = self.X.copy()
        self._disc: OrderedDict[int, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self._horizons: dict[bytes, np.ndarray] = {}
        self._all = np.ones(self.p, dtype=bool)
        self._Rdiag = np.diag(self.R)
        self.steady_rtol = steady_rtol
        self._steady: tuple | None = None
        self._last_key: int | None = None
        self.P_version = 0  # counts the changes of P (the predictor caches σ by it)
        self.reset_after_s = prior_after_s(self.A)
        self.n_resets = 0

    def discretisation(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, Qd) for a step of ``dt_s`` s, cached by Δt rounded to 1 µs (LRU, 512 entries)."""
        key = int(round(dt_s * 1e6))
        hit = self._disc.get(key)
        if hit is None:
            hit = van_loan(self.A, self.Qc, key * 1e-6)
            self._disc[key] = hit
            if len(self._disc) > _CACHE_SIZE:
                self._disc.popitem(last=False)
        else:
            self._disc.move_to_end(key)
        return hit

    def step(self, dt_s: float, z: np.ndarray) -> float:
        used = ~np.isnan(z)
        full = bool(used.all())
        key = int(round(dt_s * 1e6)) if dt_s > 0 else None
        st = self._steady
        if st is not None and full and key == st[0]:
            # the steady state: P has stopped changing for this Δt with every channel, so has the gain
            Phi, Kt, Si = st[1], st[2], st[3]
            self.x = Phi @ self.x
            nu = z - self.mu - self.C @ self.x
            self.x = self.x + Kt.T @ nu
            if not math.isfinite(float(self.x.sum())):
                check_state(self.x, None, where=f"a step of {dt_s:g} s")
            return float(nu @ Si @ nu)
        self._steady = None
        P_prior_prev = self.P
        if dt_s > self.reset_after_s:  # a long gap: the prior, exactly (module doc)
            self.x, self.P = np.zeros(self.n), self.X.copy()
            self.n_resets += 1
            key = None
        elif dt_s > 0:
            Phi, Qd = self.discretisation(dt_s)
            self.x = Phi @ self.x
            self.P = Phi @ self.P @ Phi.T + Qd
        if not used.any():
            self.P_version += 1
            return float("nan")
        r = kf_update(self.x, self.P, z - self.mu, self.C, self._Rdiag)  # the pure core (Joseph form)
        self.x = r.x
        self.P = 0.5 * (r.P + r.P.T)
        self.P_version += 1
        if full and key is not None and key == self._last_key and self.steady_rtol > 0:
            change = np.max(np.abs(self.P - P_prior_prev))
            if change <= self.steady_rtol * np.max(np.abs(self.P)):
                self._steady = (key, Phi, r.K.T, np.linalg.inv(r.S))
        self._last_key = key if full else None
        return r.nis

    def steady_run(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The steady-state steps (:meth:`step`'s fast branch) over ``Z`` (N, p), every channel finite and each
        step of the frozen gain's Δt: x_k = (I − K C) Φ x_{k−1} + K (z_k − μ) by
        :func:`shipcast.recurrence.linear_recurrence`.  Returns the posterior states (N, n) and the NIS (N,);
        ``x`` ends at the last one.  Requires the steady state (``steady_key`` not None)."""
        _, Phi, Kt, Si = self._steady
        K = Kt.T
        F = Phi - K @ (self.C @ Phi)
        u = Z - self.mu
        X = linear_recurrence(F=F, B=K, u=u, x_init=self.x)
        prior = np.vstack([self.x[None], X[:-1]]) @ Phi.T
        nu = u - prior @ self.C.T
        if not np.isfinite(X).all():
            k = int(np.flatnonzero(~np.isfinite(X).all(axis=1))[0])
            check_state(X[k], None, where=f"step {k} of a steady-state run")
        self.x = X[-1].copy()
        return X, np.einsum("kp,pq,kq->k", nu, Si, nu)

    @property
    def steady_key(self) -> int | None:
        """The Δt (µs) of the frozen gain, None off the steady state."""
        return None if self._steady is None else self._steady[0]

    def run(self, t_s: np.ndarray, Z: np.ndarray) -> None:
        """Filter a whole record from x = 0, P = X (stationary), ending at its last sample."""
        self.x = np.zeros(self.n)
        self.P = self.X.copy()
        self._steady, self._last_key = None, None
        self.P_version += 1
        prev = None
        for k in range(t_s.size):
            self.step(0.0 if prev is None else float(t_s[k] - prev), Z[k])
            prev = float(t_s[k])

    def transitions(self, horizons_s: np.ndarray) -> np.ndarray:
        """e^{Aτ} (H, n, n) for the horizons, cached by the horizon set."""
        key = np.asarray(horizons_s, dtype=float).tobytes()
        hit = self._horizons.get(key)
        if hit is None:
            hit = sla.expm(np.asarray(horizons_s, dtype=float)[:, None, None] * self.A[None])
            self._horizons[key] = hit
        return hit


class _FitJob:
    """One (re)fit requested at ``t_request_s`` (s) and due to take effect at ``swap_at_s`` (s).

    ``work()`` runs in a daemon worker thread (``threaded``) or at once in the caller; :meth:`result`
    waits for it (the wait, s of wall clock, is kept in ``wait_s``; the work's own CPU time in ``cpu_s``)
    and re-raises its error.
    """

    def __init__(self, work: Callable[[], "ModelFilter"], *, t_request_s: float, swap_at_s: float, threaded: bool):
        self.t_request_s, self.swap_at_s = t_request_s, swap_at_s
        self._result: ModelFilter | None = None
        self._error: BaseException | None = None
        self.wait_s = 0.0
        self.cpu_s = 0.0
        self._thread = None
        if threaded:
            self._thread = threading.Thread(target=self._run, args=(work,), name="shipcast-identified-fit", daemon=True)
            self._thread.start()
        else:
            self._run(work)

    def _run(self, work) -> None:
        c0 = time.thread_time()
        try:
            self._result = work()
        except BaseException as exc:  # handed to the caller at the swap
            self._error = exc
        self.cpu_s = time.thread_time() - c0

    def result(self) -> "ModelFilter":
        if self._thread is not None:
            t0 = time.perf_counter()
            self._thread.join()
            self.wait_s = time.perf_counter() - t0
        if self._error is not None:
            raise self._error
        return self._result


class IdentifiedEstimator:
    """The ``identified`` estimator (see the module docstring).

    Parameters (``[estimator] params``; durations as seconds or strings such as ``"30min"``)
    ----------
    fit_until : duration after the first sample before which the model is fitted (default 1800 s).
    refit_every : refit period (default None: fit once and freeze).
    fit_window : length of the sliding refit window (default ``fit_until``).
    max_modes : the largest number of modes tried (default 6); ``n_noises``, ``criterion``
        (``"holdout"``, the default: the order by :func:`holdout_identify`'s held-out forecast score, which on
        measured records chose models that forecast better and moved less with the window than AIC's; or
        ``"bic"``, ``"aic"``),
        ``maxiter``, ``n_starts`` (starts per new mode, default 1): passed to :func:`identify_modes`.
    refit_order : ``"keep"`` (default: a refit keeps the current order) or ``"grow"`` (a refit also tries one
        mode more, kept where the criterion prefers it: a growing window, ``fit_window`` longer than the log,
        gathers the information for modes the first window could not afford).
    model : an :class:`IdentifiedModel` to use instead of fitting one (no buffering; ready at once).
    swap_after : delay from a fit's request to the sample at which its model takes effect (default 0:
        fitted inline, in effect at once; > 0: fitted in the background, see the module docstring).
    fit_worker : ``"thread"`` (default) or ``"inline"``: where a fit with ``swap_after > 0`` runs; the
        outputs are the same bits either way.
    """

    name = "identified"
    version = "3"  # 2: AIC counts the identifiable parameters (one fewer a mode); 3: the order by a held-out score

    def __init__(self, *, fit_until: Any = 1800.0, refit_every: Any = None, fit_window: Any = None,
                 max_modes: int = 6, n_noises: int | None = None, criterion: str = "holdout", maxiter: int = 400,
                 n_starts: int = 1, refit_order: str = "keep",
                 model: IdentifiedModel | None = None, swap_after: Any = 0.0, fit_worker: str = "thread"):
        self.fit_until_s = _duration(fit_until, "fit_until")
        self.refit_every_s = _duration(refit_every, "refit_every", allow_none=True)
        self.fit_window_s = _duration(fit_window, "fit_window", allow_none=True) or self.fit_until_s
        if int(max_modes) < 1:
            raise EstimatorError(f"estimator 'identified': max_modes must be >= 1, got {max_modes!r}")
        if criterion not in ("bic", "aic", "holdout"):
            raise EstimatorError(f"estimator 'identified': criterion must be 'bic', 'aic' or 'holdout', got {criterion!r}")
        self.holdout = criterion == "holdout"
        self.swap_after_s = _duration(swap_after, "swap_after", allow_zero=True)
        if self.refit_every_s is not None and not self.swap_after_s < self.refit_every_s:
            raise EstimatorError(f"estimator 'identified': swap_after ({self.swap_after_s:g} s) must be shorter than "
                                 f"refit_every ({self.refit_every_s:g} s)")
        if fit_worker not in _FIT_WORKERS:
            raise EstimatorError(f"estimator 'identified': fit_worker must be 'thread' or 'inline', got {fit_worker!r}")
        self.fit_worker = fit_worker
        if refit_order not in _REFIT_ORDERS:
            raise EstimatorError(f"estimator 'identified': refit_order must be 'keep' or 'grow', got {refit_order!r}")
        self.refit_order = refit_order
        if int(n_starts) < 1:
            raise EstimatorError(f"estimator 'identified': n_starts must be >= 1, got {n_starts!r}")
        self.fit_kwargs = {"max_modes": int(max_modes), "n_noises": None if n_noises is None else int(n_noises),
                           "criterion": "aic" if criterion == "holdout" else criterion, "maxiter": int(maxiter),
                           "n_starts": int(n_starts)}
        self._given_model = model
        self.filter: ModelFilter | None = None
        self._pred_cache: tuple | None = None
        self._sigma_cache: tuple | None = None
        self._est_cache: list | None = None

    # ------------------------------------------------------------------ protocol
    def start(self, ctx: EstimatorContext, *, rng: np.random.Generator) -> EstimatorInfo:
        self.ctx = ctx
        self.channels = tuple(ctx.channels)
        p = len(self.channels)
        self.outputs = tuple(ctx.outputs)
        self.est_rows = np.array([self.channels.index(o) if o in self.channels else -1 for o in self.outputs])
        self.estimated = self.est_rows >= 0
        if not self.estimated.any():
            raise EstimatorError(f"estimator 'identified': none of the outputs {list(self.outputs)} is a measured "
                                 f"channel ({list(self.channels)}); it identifies and predicts measured channels")
        cap = max(1024, int(math.ceil(self.fit_window_s / max(ctx.dt_s, 1e-3))) + 16)
        self._bt = np.empty(cap)
        self._bz = np.empty((cap, p))
        self._bn = 0
        self.t_first: float | None = None
        self.t_prev: float | None = None
        self.t_fit: float | None = None
        self.fits: list[dict] = []
        self.filter = None
        self._job: _FitJob | None = None
        if self._given_model is not None:
            if self._given_model.channels != self.channels:
                raise EstimatorError(f"estimator 'identified': the given model's channels {self._given_model.channels} "
                                     f"are not the run's {self.channels}")
            self.filter = ModelFilter(self._given_model)
        ready = 0.0 if self._given_model is not None else self.fit_until_s
        return EstimatorInfo(name=self.name, version=self.version,
                             estimates=tuple(o for o, e in zip(self.outputs, self.estimated) if e), has_sigma=True,
                             ready_after_s=ready + (self.swap_after_s if self._given_model is None else 0.0),
                             notes={"fit_until_s": self.fit_until_s, "refit_every_s": self.refit_every_s,
                                    "swap_after_s": self.swap_after_s})

    @property
    def measurement_noise_variance(self) -> dict[str, float] | None:
        """{channel: R} the identified per-sample sensor-noise variance (SI²), None before the fit."""
        m = self.model
        return None if m is None else dict(zip(m.channels, m.R.tolist()))

    @property
    def model(self) -> IdentifiedModel | None:
        return None if self.filter is None else self.filter.model

    def _append(self, t_s: float, z: np.ndarray) -> None:
        if self._bn == self._bt.size:
            keep_from = 0
            if self.filter is not None and self.refit_every_s is not None:
                # only the last fit_window (and the samples a pending fit will be re-run through) is
                # ever needed again: drop the rest before growing
                t_keep = t_s - self.fit_window_s
                if self._job is not None:
                    t_keep = min(t_keep, self._job.t_request_s)
                keep_from = int(np.searchsorted(self._bt[:self._bn], t_keep))
            n_keep = self._bn - keep_from
            if n_keep + 1 > self._bt.size // 2:
                bt, bz = np.empty(2 * self._bt.size), np.empty((2 * self._bt.size, self._bz.shape[1]))
            else:
                bt, bz = self._bt, self._bz
            bt[:n_keep] = self._bt[keep_from:self._bn]
            bz[:n_keep] = self._bz[keep_from:self._bn]
            self._bt, self._bz, self._bn = bt, bz, n_keep
        self._bt[self._bn] = t_s
        self._bz[self._bn] = z
        self._bn += 1

    def _request_fit(self, t_s: float, *, first: bool) -> None:
        """Start the (re)fit on the samples up to ``t_s`` (copied: the worker shares nothing with the stream)."""
        bt, bz = self._bt[:self._bn], self._bz[:self._bn]
        sel = bt < self.t_first + self.fit_until_s if first else bt > t_s - self.fit_window_s
        run_sel = np.ones(bt.size, dtype=bool) if first else bt > t_s - self.fit_window_s
        fit_t, fit_z, run_t, run_z = bt[sel].copy(), bz[sel].copy(), bt[run_sel].copy(), bz[run_sel].copy()
        start = None if first else self.filter.model
        channels, kwargs, holdout = self.channels, dict(self.fit_kwargs), self.holdout
        if not first:
            kwargs["grow"] = self.refit_order == "grow"

        def work() -> ModelFilter:
            try:
                if start is None and holdout:
                    model = holdout_identify(fit_t, fit_z, channels=channels, **kwargs)
                else:
                    model = identify_modes(fit_t, fit_z, channels=channels, start=start, **kwargs)
            except ValueError as exc:
                raise EstimatorError(f"estimator 'identified' at t = {t_s:.6g} s: {exc}") from None
            f = ModelFilter(model)
            f.run(run_t, run_z)  # restart from the new model over the window (past samples only), ending at t_s
            return f

        threaded = self.swap_after_s > 0 and self.fit_worker == "thread"
        self._job = _FitJob(work, t_request_s=t_s, swap_at_s=t_s + self.swap_after_s, threaded=threaded)
        self.t_fit = t_s

    def _swap(self, t_s: float) -> None:
        """Put the pending fit's model in, re-run through the samples after its request up to ``t_s``."""
        job, self._job = self._job, None
        f = job.result()
        bt, bz = self._bt[:self._bn], self._bz[:self._bn]
        k0 = int(np.searchsorted(bt, job.t_request_s, side="right"))
        prev = job.t_request_s
        for k in range(k0, self._bn):
            f.step(float(bt[k] - prev), bz[k])
            prev = float(bt[k])
        self.filter = f
        model = f.model
        self.fits.append({"t_s": job.t_request_s, "swap_t_s": t_s, "n_modes": model.n_modes, "loglik": model.loglik,
                          "bic": model.bic, "omega_rad_s": model.omega_rad_s.tolist(), "zeta": model.zeta.tolist(),
                          "swap_wait_s": job.wait_s, "fit_cpu_s": job.cpu_s})
        LOG.info("identified: fitted %d mode(s) on the samples to t = %.6g s, in effect from t = %.6g s "
                 "(ω = %s rad/s; the swap waited %.3g s)", model.n_modes, job.t_request_s, t_s,
                 np.array2string(model.omega_rad_s, precision=3), job.wait_s)
        if self.refit_every_s is None:
            self._bn = 0  # the buffer is never needed again

    def update(self, t_s: float, z: np.ndarray) -> Estimate:
        t_s = float(t_s)
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.shape != (len(self.channels),):
            raise EstimatorError(f"estimator 'identified': z must have shape ({len(self.channels)},), got {z.shape}")
        if self.t_prev is not None and not t_s > self.t_prev:
            raise EstimatorError(f"estimator 'identified': t = {t_s!r} s is not after the previous sample "
                                 f"({self.t_prev!r} s)")
        if self.t_first is None:
            self.t_first = t_s
            if self.filter is not None:
                self.t_fit = t_s  # a given model counts as fitted at the first sample (refits run from there)
        nis = float("nan")
        if self.filter is None or self.refit_every_s is not None or self._job is not None:
            self._append(t_s, z)
        if self._job is None:
            if self.filter is None and self.t_fit is None and t_s >= self.t_first + self.fit_until_s:
                self._request_fit(t_s, first=True)
            elif (self.filter is not None and self.refit_every_s is not None and self.t_fit is not None
                  and t_s - self.t_fit >= self.refit_every_s):
                self._request_fit(t_s, first=False)
        if self._job is not None and t_s >= self._job.swap_at_s:
            self._swap(t_s)  # the new model has been run through this sample
        elif self.filter is not None:
            nis = self.filter.step(0.0 if self.t_prev is None else t_s - self.t_prev, z)
        self.t_prev = t_s
        return self._estimate_now(nis)

    def _estimate_now(self, nis: float | None) -> Estimate:
        """The estimate (k,) and σ at the filter's current state."""
        k = len(self.outputs)
        if self.filter is None:
            return Estimate(mean=np.full(k, np.nan), sigma=np.full(k, np.nan), extras={"nis": nis})
        f = self.filter
        ec = self._est_cache
        if ec is None or ec[0] is not f:  # the rows of C for the estimated outputs, once per filter
            rows = self.est_rows[self.estimated]
            ec = self._est_cache = [f, f.C[rows], f.mu[rows], -1, None]
        _, Ce, mu_e = ec[:3]
        if ec[3] != f.P_version:  # σ depends on P only: unchanged in the steady state
            ec[3], ec[4] = f.P_version, np.sqrt(np.maximum(np.sum((Ce @ f.P) * Ce, axis=1), 0.0))
        mean = np.full(k, np.nan)
        sigma = np.full(k, np.nan)
        mean[self.estimated] = Ce @ f.x + mu_e
        sigma[self.estimated] = ec[4]
        return Estimate(mean=mean, sigma=sigma, extras={"nis": nis})

    def _steady_span(self, t: np.ndarray, Z: np.ndarray, i: int) -> int:
        """The end j of the samples i … j − 1 that :meth:`update` would serve by the steady state alone: a model in
        effect, no fit pending or due, every channel finite, each step of the frozen gain's Δt."""
        f = self.filter
        if f is None or self._job is not None or f.steady_key is None or self.t_prev is None or i >= t.size:
            return i
        prev = np.concatenate([[self.t_prev], t[i:-1]])
        ok = (np.rint((t[i:] - prev) * 1e6) == f.steady_key) & np.isfinite(Z[i:]).all(axis=1)
        if self.refit_every_s is not None:
            ok &= t[i:] - self.t_fit < self.refit_every_s
        bad = np.flatnonzero(~ok)
        return int(t.size if bad.size == 0 else i + bad[0])

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` updates each followed by ``predict(horizons_s)``: the per-sample path, except that a run of
        samples the steady state serves (:meth:`_steady_span`) is one linear recurrence
        (:meth:`ModelFilter.steady_run`), its estimates and forecasts matrix products of its states, and their σ
        the steady state's (constant, as P)."""
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        h = np.asarray(horizons_s, dtype=float).reshape(-1)
        N, H, k = t.size, h.size, len(self.outputs)
        if Z.shape != (N, len(self.channels)):
            raise EstimatorError(f"estimator 'identified': update_many needs Z of shape ({N}, {len(self.channels)}), "
                                 f"got {Z.shape}")
        if N and self.t_prev is not None and not t[0] > self.t_prev or np.any(np.diff(t) <= 0):
            bad = int(np.flatnonzero(np.diff(np.concatenate([[-np.inf if self.t_prev is None else self.t_prev], t]))
                                     <= 0)[0])
            raise EstimatorError(f"estimator 'identified': t = {t[bad]!r} s is not after the previous sample")
        mean, sigma = np.full((N, k), np.nan), np.full((N, k), np.nan)
        pm, ps = np.full((N, H, k), np.nan), np.full((N, H, k), np.nan)
        nis = np.full(N, np.nan)
        i = 0
        while i < N:
            j = self._steady_span(t, Z, i)
            if j - i < 2:  # the per-sample path (a run of one is not worth the recurrence's set-up)
                j = max(j, i + 1)
                for q in range(i, j):
                    e, fc = self.update(float(t[q]), Z[q]), self.predict(h)
                    mean[q], sigma[q], nis[q] = e.mean, e.sigma, e.extras["nis"]
                    pm[q], ps[q] = fc.mean, fc.sigma
                i = j
                continue
            if self.refit_every_s is not None:
                for q in range(i, j):
                    self._append(float(t[q]), Z[q])
            X, nis[i:j] = self.filter.steady_run(Z[i:j])
            self.t_prev = float(t[j - 1])
            e, fc = self._estimate_now(float("nan")), self.predict(h)  # at x_{j−1}: fills the caches, σ is the run's
            _, Ce, mu_e = self._est_cache[:3]
            mean[i:j, self.estimated] = X @ Ce.T + mu_e
            sigma[i:j] = e.sigma
            CPhi, _, mu = self._pred_cache[2:]
            pm[i:j][:, :, self.estimated] = (X @ CPhi.T + mu).reshape(j - i, H, -1)
            ps[i:j] = fc.sigma
            i = j
        return BatchOutput(mean=mean, sigma=sigma, pred_mean=pm, pred_sigma=ps, extras={"nis": nis})

    def predict(self, horizons_s: np.ndarray) -> Forecast:
        horizons_s = np.asarray(horizons_s, dtype=float).reshape(-1)
        H, k = horizons_s.size, len(self.outputs)
        mean = np.full((H, k), np.nan)
        sigma = np.full((H, k), np.nan)
        if self.filter is None:
            return Forecast(mean=mean, sigma=sigma)
        f = self.filter
        hb = horizons_s.tobytes()
        pc = self._pred_cache
        if pc is None or pc[0] is not f or pc[1] != hb:  # the filter itself, not its id (ids are reused)
            rows = self.est_rows[self.estimated]
            Ce = f.C[rows]
            CPhi = np.einsum("kn,hnm->hkm", Ce, f.transitions(horizons_s)).reshape(-1, f.n)  # (H k, n)
            cxc = np.tile(np.einsum("kn,nm,km->k", Ce, f.X, Ce), H)
            pc = self._pred_cache = (f, hb, CPhi, cxc, np.tile(f.mu[rows], H))  # one filter, one horizon set
            self._sigma_cache = None
        CPhi, cxc, mu = pc[2:]
        ke = int(self.estimated.sum())
        mean[:, self.estimated] = (CPhi @ f.x + mu).reshape(H, ke)
        if self._sigma_cache is None or self._sigma_cache[0] != f.P_version:
            var = cxc - np.sum((CPhi @ (f.X - f.P)) * CPhi, axis=1)
            self._sigma_cache = (f.P_version, np.sqrt(np.maximum(var, 0.0)).reshape(H, ke))
        sigma[:, self.estimated] = self._sigma_cache[1]  # σ depends on P only: unchanged in the steady state
        return Forecast(mean=mean, sigma=sigma)


def holdout_score(model: IdentifiedModel, t_s: np.ndarray, z: np.ndarray, *, score_from_s: float,
                  horizons_s=(2.0, 5.0, 10.0)) -> float:
    """The held-out forecast score of ``model`` on samples ``z`` (N, p) at ``t_s`` (N,) s: the model's
    filter runs over every sample (causal: the forecast issued at t_k uses the samples up to t_k), and the
    forecasts issued at t_k ≥ ``score_from_s`` are compared with the sample at t_k + h (where one lies within
    1 % of a median step of it); the score is Σ over horizons and channels of MSE / the held-out variance."""
    f = ModelFilter(model)
    h = np.asarray(horizons_s, dtype=float)
    T = f.transitions(h)  # (H, n, n)
    dt = float(np.median(np.diff(t_s)))
    lag = np.rint(h / dt).astype(np.int64)
    sse = np.zeros((h.size, z.shape[1]))
    cnt = np.zeros((h.size, z.shape[1]))
    prev = None
    for k in range(t_s.size):
        f.step(0.0 if prev is None else float(t_s[k] - prev), z[k])
        prev = float(t_s[k])
        if t_s[k] < score_from_s:
            continue
        pred = f.mu + (T @ f.x) @ f.C.T  # (H, p)
        for i, (m, hs) in enumerate(zip(lag, h)):
            j = k + m
            if j < t_s.size and abs(t_s[j] - t_s[k] - hs) <= 0.01 * dt:
                e = z[j] - pred[i]
                ok = np.isfinite(e)
                sse[i, ok] += e[ok] ** 2
                cnt[i, ok] += 1
    held = z[t_s >= score_from_s]
    var = np.nanvar(held, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(np.nansum(sse / np.maximum(cnt, 1) / var))


def holdout_identify(t_s: np.ndarray, z: np.ndarray, *, channels, horizons_s=(2.0, 5.0, 10.0),
                     holdout_frac: float = 0.3, tolerance: float = 0.005, **fit_kwargs) -> IdentifiedModel:
    """:func:`identify_modes` with the order chosen by a causal held-out forecast score (rolling origin
    inside the window): every order is fitted on the first 1 − ``holdout_frac`` of the window's time
    (its own criterion only stops the search two orders past its best), scored by :func:`holdout_score`
    on the rest, and the lowest order within ``tolerance`` (relative) of the best score is refitted on
    the whole window, warm-started from its held-out fit.  The scores are in ``notes["holdout_scores"]``.
    A window whose fitting part would hold fewer than :data:`MIN_HOLDOUT_FIT` samples is not split."""
    t_s = np.asarray(t_s, dtype=float)
    z = np.asarray(z, dtype=float)
    cut = t_s[0] + (1.0 - holdout_frac) * (t_s[-1] - t_s[0])
    train = t_s < cut
    if train.sum() < MIN_HOLDOUT_FIT:  # too short to split: the criterion on the whole window
        return identify_modes(t_s, z, channels=channels, **fit_kwargs)
    models: dict[int, IdentifiedModel] = {}
    identify_modes(t_s[train], z[train], channels=channels, all_orders=models, **fit_kwargs)
    scores = {m: holdout_score(mod, t_s, z, score_from_s=cut, horizons_s=horizons_s) for m, mod in models.items()}
    best = min(scores.values())
    m = min(k for k, v in scores.items() if v <= best * (1.0 + tolerance))
    LOG.info("identified: held-out scores by order %s: %d mode(s)", scores, m)
    final = identify_modes(t_s, z, channels=channels, start=models[m], **fit_kwargs)
    return replace(final, notes={**final.notes, "holdout_scores": scores, "order": "held-out forecast score",
                                 "holdout_frac": holdout_frac})
