"""Filtering a whole record with a :class:`~shipcast.estimation.kalman.design.DiscreteFilter`:
:func:`run_filter`, time-varying or with the steady gain (vectorised when no sample is missing), keeping
innovations, S, NIS and the log-likelihood.  Each step is :func:`~shipcast.estimation.kalman.core.kf_predict`
and :func:`~shipcast.estimation.kalman.core.kf_update` (inlined for a complete sample, tested equal)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla
from scipy.linalg.lapack import dpotrf as _dpotrf, dpotrs as _dpotrs

from ...linear.recurrence import linear_recurrence
from .core import EstimationError, FilterMode, check_state, joseph_covariance, kf_update
from .design import DiscreteFilter

__all__ = ["FilterRun", "run_filter"]

_LOG2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True, eq=False)
class FilterRun:
    """A filtered record.

    Attributes
    ----------
    x : (N, n) posterior state estimates x̂_k.
    P_diag : (N, n) diagonal of the posterior covariance.
    P : (N, n, n) or None, the full posterior covariance when ``store_P=True``.
    output_var : (N, n_outputs) diag(C P_k Cᵀ) for every output of the model.
    innovations : (N, p) z_k − H x̂_k⁻ (NaN where a channel was missing).
    S : (N, p, p) innovation covariance (NaN rows/columns where missing).
    nis : (N,) normalised innovation squared (NaN where nothing was measured).
    n_used : (N,) channels used per step (the NIS's degrees of freedom).
    loglik : (N,) Gaussian log-likelihood of each step's innovation.
    """

    design: DiscreteFilter
    mode: FilterMode
    x: np.ndarray
    P_diag: np.ndarray
    P: np.ndarray | None
    output_var: np.ndarray
    innovations: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    n_used: np.ndarray
    loglik: np.ndarray

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.design.model.state_names

    @property
    def total_loglik(self) -> float:
        return float(np.sum(self.loglik))

    def outputs(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Estimated outputs C x̂ (N, k) for the named outputs (default all)."""
        C = self.design.model.C if names is None else self.design.model.output_rows(names)
        return self.x @ C.T

    def output_sigma(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Filter σ of the named outputs per step (N, k), SI."""
        names = self.design.model.output_names if names is None else tuple(names)
        idx = [self.design.model.output_index(nm) for nm in names]
        return np.sqrt(np.maximum(self.output_var[:, idx], 0.0))


def _check_record(z, p: int) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    if z.ndim == 1 and p == 1:
        z = z[:, None]
    if z.ndim != 2 or z.shape[1] != p:
        raise EstimationError(f"measurements must have shape (n_samples, {p}), got {z.shape}")
    if np.any(np.isinf(z)):
        k, j = np.argwhere(np.isinf(z))[0]
        raise EstimationError(f"measurements have an infinite value at sample {k}, channel {j}: {z[k, j]} "
                              f"(use NaN to mark a missing sample)")
    return z


def run_filter(design: DiscreteFilter, z, *, mode: FilterMode | str = FilterMode.TIME_VARYING,
               x0=None, P0=None, store_P: bool = False, block: int = 64, vectorised: bool = True) -> FilterRun:
    """Filter a whole record sampled every ``design.dt`` s.

    Parameters
    ----------
    design : DiscreteFilter
    z : (N, p) array
        Measurements (SI) of ``design.measured`` at t_k = k·dt; NaN = missing sample.
    mode : FilterMode or "time-varying" | "steady"
        Time-varying: P propagated from P0. Steady: constant DARE gain; a step with a missing
        channel uses the gain of the observed subset computed from the steady prior. With no
        missing samples the steady path is vectorised (:func:`linear_recurrence`).
    x0 : (n,) prior mean at t_0 (default 0, the stationary mean).
    P0 : (n, n) prior covariance at t_0 (default the stationary covariance X; steady mode ignores it).
    store_P : keep the full (N, n, n) covariance.
    block : block length of the vectorised steady path.
    vectorised : False forces the per-step loop in steady mode (the reference the fast path is tested against).
    """
    if not isinstance(design, DiscreteFilter):
        raise EstimationError(f"run_filter needs a DiscreteFilter (design_discrete), got {type(design).__name__}")
    try:
        mode = FilterMode(mode)
    except ValueError:
        raise EstimationError(f"mode must be one of {[m.value for m in FilterMode]}, got {mode!r}") from None
    model = design.model
    n, p = model.n_states, design.H.shape[0]
    z = _check_record(z, p)
    N = z.shape[0]
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise EstimationError(f"x0 must be a finite vector of shape ({n},), got shape {x0.shape}")
    if P0 is None:
        P0 = design.X
    P0 = np.asarray(P0, dtype=float)
    if P0.shape != (n, n) or not np.all(np.isfinite(P0)):
        raise EstimationError(f"P0 must be a finite ({n}, {n}) matrix, got shape {P0.shape}")
    missing = np.isnan(z)
    if mode is FilterMode.STEADY and vectorised and not missing.any():
        return _run_steady_fast(design, z, x0, store_P, block)

    C = model.C
    xs = np.empty((N, n))
    Pd = np.empty((N, n))
    Pfull = np.empty((N, n, n)) if store_P else None
    ovar = np.empty((N, model.n_outputs))
    innov = np.empty((N, p))
    S_all = np.empty((N, p, p))
    nis = np.empty(N)
    nused = np.empty(N, dtype=int)
    ll = np.empty(N)
    x, P = x0.copy(), P0.copy()
    # C-contiguous copies: a small mat-vec with a transposed-layout operand costs twice as much
    Phi, Qd, H, Rd = (np.ascontiguousarray(a) for a in (design.Phi, design.Qd, design.H, design.Rd))
    PhiT, HT = Phi.T.copy(), H.T.copy()
    complete = ~missing.any(axis=1)
    # P_k goes to a chunk buffer; its diagonal and diag(C P Cᵀ) are taken per chunk, not per step
    chunk = 256
    Pbuf = None if store_P else np.empty((min(chunk, max(N, 1)), n, n))
    if mode is FilterMode.STEADY:
        K_ss, P_ss, S_ss = design.steady_gain(np.ones(p, dtype=bool))
        K_ss = np.ascontiguousarray(K_ss)
    for k in range(N):
        if mode is FilterMode.TIME_VARYING:
            if k > 0:
                x, P = Phi @ x, Phi @ P @ PhiT + Qd  # kf_predict, inlined
            if complete[k]:
                # kf_update for a complete sample, inlined (speed, see bench/bench_filter.py): the same
                # Joseph-form arithmetic, with LAPACK's Cholesky called directly instead of cholesky + inv
                # (numpy's wrappers cost ~5 µs each at p <= 3, more than the arithmetic)
                PHt = P @ HT
                S = H @ PHt + Rd
                L, info = _dpotrf(S, lower=1, clean=0)
                if info != 0:
                    raise EstimationError(f"innovation covariance is not positive definite at sample {k}")
                Kt, _ = _dpotrs(L, PHt.T, lower=1)
                K = Kt.T
                nu = z[k] - H @ x
                x = x + K @ nu
                P = joseph_covariance(P, K, H, Rd)
                innov[k], S_all[k], nused[k] = nu, S, p  # NIS and log-likelihood: batched after the loop
            else:
                r = kf_update(x, P, z[k], H, Rd)
                x, P = r.x, r.P
                innov[k], S_all[k], nis[k], ll[k] = r.innovation, r.S, r.nis, r.loglik
                nused[k] = np.count_nonzero(r.used)
        elif complete[k]:  # steady gain, complete sample: the DARE gain; NIS batched after the loop
            if k > 0:
                x = Phi @ x
            nu = z[k] - H @ x
            x = x + K_ss @ nu
            innov[k], S_all[k], nused[k] = nu, S_ss, p
            P = P_ss
        else:  # steady gain for the observed subset
            if k > 0:
                x = Phi @ x
            used = ~missing[k]
            innov[k] = np.nan
            S_all[k] = np.nan
            nused[k] = used.sum()
            if used.any():
                K, P, S = design.steady_gain(used)
                nu = z[k, used] - H[used] @ x
                x = x + K @ nu
                w = np.linalg.solve(S, nu)
                nis[k] = nu @ w
                ll[k] = -0.5 * (nis[k] + np.linalg.slogdet(S)[1] + used.sum() * _LOG2PI)
                innov[k, used] = nu
                S_all[k][np.ix_(used, used)] = S
            else:
                P = design.P_prior
                nis[k], ll[k] = np.nan, 0.0
        xs[k] = x
        if store_P:
            Pfull[k] = P
        else:
            Pbuf[k % chunk] = P
            if k % chunk == chunk - 1 or k == N - 1:
                lo = k - k % chunk
                _check_block(xs[lo:k + 1], Pbuf[:k - lo + 1], lo)
                _covariance_summaries(Pbuf[:k - lo + 1], C, Pd[lo:k + 1], ovar[lo:k + 1])
    if store_P:
        _check_block(xs, Pfull, 0)
        for lo in range(0, N, chunk):
            _covariance_summaries(Pfull[lo:lo + chunk], C, Pd[lo:lo + chunk], ovar[lo:lo + chunk])
    if complete.any():
        nu, S = innov[complete], S_all[complete]
        Lc = np.linalg.cholesky(S)  # batched; each S was factorised in the loop already
        q = np.einsum("ij,ij->i", nu, np.linalg.solve(S, nu[:, :, None])[:, :, 0])
        nis[complete] = q
        ll[complete] = -0.5 * (q + 2.0 * np.log(np.diagonal(Lc, axis1=1, axis2=2)).sum(axis=1) + p * _LOG2PI)
    return FilterRun(design=design, mode=mode, x=xs, P_diag=Pd, P=Pfull, output_var=ovar, innovations=innov,
                     S=S_all, nis=nis, n_used=nused, loglik=ll)


def _check_block(xs: np.ndarray, Ps: np.ndarray | None, k0: int) -> None:
    """check_state over a block of states xs (b, n) and covariances Ps (b, n, n) from sample k0, naming the
    first non-finite sample."""
    bad = ~np.isfinite(xs).all(axis=1)
    if Ps is not None:
        bad |= ~np.isfinite(Ps).all(axis=(1, 2))
    if bad.any():
        k = int(np.argmax(bad))
        check_state(xs[k], None if Ps is None else Ps[k], where=f"sample {k0 + k}")


def _covariance_summaries(Ps: np.ndarray, C: np.ndarray, diag_out: np.ndarray, ovar_out: np.ndarray) -> None:
    """diag(P_k) and diag(C P_k Cᵀ) for a block of covariances Ps (b, n, n), written into the outputs."""
    diag_out[:] = np.diagonal(Ps, axis1=1, axis2=2)
    ovar_out[:] = np.einsum("bkn,kn->bk", C @ Ps, C)  # (a 3-operand einsum is ~50x slower here)


def _run_steady_fast(design: DiscreteFilter, z: np.ndarray, x0: np.ndarray, store_P: bool, block: int) -> FilterRun:
    """Vectorised steady-gain filter over a complete record (no NaN)."""
    model = design.model
    n, p = model.n_states, design.H.shape[0]
    N = z.shape[0]
    H, K, Phi = design.H, design.K, design.Phi
    xs = np.empty((N, n))
    if N:
        xs[0] = x0 + K @ (z[0] - H @ x0)
        if N > 1:
            xs[1:] = linear_recurrence(F=design.F, B=K, u=z[1:], x_init=xs[0], block=block)
    _check_block(xs, None, 0)
    prior = np.empty((N, n))
    if N:
        prior[0] = x0
        prior[1:] = xs[:-1] @ Phi.T
    innov = z - prior @ H.T
    S = H @ design.P_prior @ H.T + design.Rd
    cf = sla.cho_factor(S)
    Sinv = sla.cho_solve(cf, np.eye(p))  # one constant S: invert once, then a (N, p) product
    nis = np.einsum("ij,ij->i", innov @ Sinv, innov)
    logdet = 2.0 * float(np.sum(np.log(np.diag(cf[0]))))
    ll = -0.5 * (nis + logdet + p * _LOG2PI)
    P = design.P_post
    ovar = np.broadcast_to(np.einsum("ij,jk,ik->i", model.C, P, model.C), (N, model.n_outputs))
    return FilterRun(design=design, mode=FilterMode.STEADY, x=xs,
                     P_diag=np.broadcast_to(np.diag(P), (N, n)),
                     P=np.broadcast_to(P, (N, n, n)) if store_P else None, output_var=ovar,
                     innovations=innov, S=np.broadcast_to(S, (N, p, p)), nis=nis,
                     n_used=np.full(N, p), loglik=ll)
