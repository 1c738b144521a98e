"""A joint multichannel ARX model of measured motions, identified by least squares in one factorisation.

Model (on the log's clock, step Δ s): with u_t = D⁻¹ (z_t − μ) the channels standardised (μ the window's
mean, D its standard deviations),

    u_t = Σ_{i=1..P} B_i u_{t−i} + e_t,     E[e eᵀ] = Σ                                           (1)

Every output channel's equation takes the lags of every channel (the outputs and the exogenous inputs:
a wave probe, a rudder); an input's own equation takes the inputs' lags only (an input is not driven by
the ship), so the input's future enters an output's forecast through the input's own AR.  Inputs are
regressors and never forecast targets of the estimator.

Fit (ridge least squares, all orders at once).  The regressor row of target t is [u_{t−1}, u_{t−2}, …,
u_{t−P}] (lag-major), so the model with k lags uses the first k p columns.  Equation j's penalty is diagonal,
λ N ℓ^``lag_decay`` on a lag ℓ of its own channel and ``cross`` times that on another channel's (N rows; the
defaults 0 and 1 make it a plain ridge λ N I): the penalty of the first k lags is the leading part of the
largest order's, so one Cholesky factor of XᵀX + diag(penalty) per equation holds the factor of every
order's normal equations in its leading blocks, and each order costs two triangular solves.  Rows whose
target or lags hold a missing sample (NaN, or a slot of the clock with no sample: a gap) are left out;
nothing is interpolated.  The ridge keeps a window with long lags well posed.

Order and ridge (causal held-out score, rolling origin).  The candidates are a geometric grid of lag counts
up to ``max_lag_s`` times the λ of ``ridge``; each is fitted on the first 1 − ``holdout_frac`` of the window
and forecasts, from every origin in the rest, the steps of ``horizons_s``; a forecast is a matrix product of
the origin's lag window with the candidate's horizon rows (:func:`forecast_rows`), so the whole score is one
product per candidate.  Each origin's loss is Σ over horizons and output channels of e² / the held-out
variance; z_c is candidate c's mean loss above the best's in standard errors of the paired difference (batch
means over ten contiguous blocks of origins, which carry the losses' autocorrelation).  By default
(``average``) the candidates refitted on the whole window are averaged with weights ∝ exp(−z_c²/2) (z ≥ 7
left out): one ARX model of the longest kept lag count, with no discrete jump of the order as the window
changes.  Otherwise the simplest candidate (fewest lags, then the largest λ) within ``se_rule`` SE is kept.

State-space form (for the Kalman filter of :class:`ARXFilter`): s_t = [u_t; …; u_{t−P+1}] (d = P p),
s_t = T s_{t−1} + E₁ e_t with T's first block row [B_1 … B_P] and the shift below; the channels are
z_t = μ + D s_t[:p] exactly (no sensor noise term: the lags absorb it).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla
from numpy.lib.stride_tricks import sliding_window_view

from .modes import IdentificationError

LOG = logging.getLogger(__name__)

__all__ = ["ARXModel", "identify_arx", "forecast_rows", "lag_grid", "candidate_lags", "candidate_weights", "fit_from_gram"]

#: the ridge candidates λ searched with the lags (relative to the rows, on the standardised scale)
RIDGES = (1e-5, 1e-4, 1e-3, 1e-2)
#: the most regressor columns (lags × channels) of the lag matrix
MAX_REGRESSORS = 240
#: batch-means blocks of the held-out paired differences (the standard error of the order rule)
N_BLOCKS = 10


@dataclass(frozen=True, eq=False)
class ARXModel:
    """An identified ARX model (see the module docstring).

    ``channels`` (p,) in the state's order; ``inputs`` the exogenous ones among them; ``dt_s`` the clock's step
    (s); ``order`` P lags; ``B`` (p, P p) [B_1 … B_P] on the standardised scale; ``Sigma`` (p, p) its innovation
    covariance; ``mean`` (p,) SI; ``scale`` (p,) SI, the standard deviations D; ``ridge`` the weighted λ of the kept
    candidates; ``n_rows`` the regression rows of the fit; ``notes`` the order search (scores, standard errors, the rule).
    """

    channels: tuple[str, ...]
    inputs: tuple[str, ...]
    dt_s: float
    order: int
    B: np.ndarray
    Sigma: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    ridge: float
    n_rows: int
    notes: Mapping[str, object] = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        """The lags P (the estimator's fit log calls the order ``n_modes`` for either structure)."""
        return int(self.order)

    @property
    def R(self) -> np.ndarray:
        """(p,) the per-sample sensor-noise variance: zero (the lags absorb the sensor's noise)."""
        return np.zeros(len(self.channels))

    def companion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(T (d, d), Qd (d, d), C (p, d)) of the state-space form on the SI scale: s_t = D-scaled lags, so
        z_t − μ = C s_t with C = [I 0 …]."""
        p, P = len(self.channels), self.order
        d = p * P
        Dm = np.diag(self.scale)
        Di = np.diag(1.0 / self.scale)
        T = np.zeros((d, d))
        for i in range(P):
            T[:p, i * p:(i + 1) * p] = Dm @ self.B[:, i * p:(i + 1) * p] @ Di
        T[p:, :d - p] = np.eye(d - p)
        Qd = np.zeros((d, d))
        Qd[:p, :p] = Dm @ self.Sigma @ Dm
        C = np.zeros((p, d))
        C[:, :p] = np.eye(p)
        return T, Qd, C

    def spectral_radius(self) -> float:
        """The largest |eigenvalue| of T (< 1: stationary), computed once per model."""
        return self._rho

    @cached_property
    def stationary_covariance(self) -> np.ndarray | None:
        """(d, d) X = T X Tᵀ + Qd, the state's stationary covariance (SI²), once per model; None where the solution
        is not positive definite: then the model is not stationary (for a left eigenvector v of T with eigenvalue λ,
        vᴴXv (1 − |λ|²) = vᴴ Qd v > 0 (the companion form is controllable from the innovations), so X ≻ 0 ⇒ |λ| < 1,
        and X = Σ Tʲ Qd Tʲᵀ ≻ 0 when |λ| < 1)."""
        T, Qd, _ = self.companion()
        X = sla.solve_discrete_lyapunov(T, Qd)
        X = 0.5 * (X + X.T)
        try:
            sla.cholesky(X, lower=True)
        except np.linalg.LinAlgError:
            return None
        return X if np.isfinite(X).all() else None

    @cached_property
    def _rho(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.companion()[0])))) if self.order else 0.0


def lag_grid(t_s: np.ndarray, z: np.ndarray, dt_s: float | None = None) -> tuple[np.ndarray, float]:
    """The samples on their clock: (U (n, p) with NaN in the slots no sample fills, dt s).  The clock is the
    median step from the first sample; each sample goes to its nearest slot (the last one wins a slot)."""
    t_s = np.asarray(t_s, dtype=float)
    z = np.asarray(z, dtype=float)
    if t_s.size < 16:
        raise IdentificationError(f"identified: the fitting window holds {t_s.size} samples; at least 16 are needed")
    dt = float(np.median(np.diff(t_s))) if dt_s is None else float(dt_s)
    if not dt > 0:
        raise IdentificationError(f"identified: the fitting window's median time step is {dt!r} s")
    k = np.rint((t_s - t_s[0]) / dt).astype(np.int64)
    out = np.full((int(k[-1]) + 1, z.shape[1]), np.nan)
    out[k] = z
    return out, dt


def candidate_lags(max_lags: int, n_grid: int = 12) -> np.ndarray:
    """A geometric grid of lag counts 1 … ``max_lags`` (about ``n_grid`` distinct), ascending."""
    return np.unique(np.rint(np.geomspace(1, max(1, max_lags), n_grid)).astype(np.int64))


def _regression(U: np.ndarray, P: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X (n − P, P p) lag-major regressor rows, Y (n − P, p) targets, valid (n − P,) rows with no NaN)."""
    n, p = U.shape
    W = sliding_window_view(U, P + 1, axis=0)  # (n − P, p, P + 1): W[r, :, j] = U[r + j]
    X = W[:, :, :P][:, :, ::-1].transpose(0, 2, 1).reshape(n - P, P * p)  # lag 1 first: U[t − 1], …, U[t − P]
    Y = U[P:]
    valid = np.isfinite(X).all(axis=1) & np.isfinite(Y).all(axis=1)
    return X, Y, valid


def _penalty(P: int, p: int, j: int, *, ridge_n: float, lag_decay: float, cross: float) -> np.ndarray:
    """(P p,) the ridge weights of equation ``j``'s columns (lag-major): ridge_n · ℓ^lag_decay, times ``cross``
    for another channel's lags (a Minnesota-type prior: far lags and other channels shrunk more)."""
    lag = np.repeat(np.arange(1, P + 1, dtype=float), p)
    own = np.tile(np.arange(p) == j, P)
    return ridge_n * lag ** lag_decay * np.where(own, 1.0, cross)


def _solve_orders(G: np.ndarray, b: np.ndarray, lags: Sequence[int], p: int, is_input: np.ndarray,
                  ridge_n: float, lag_decay: float = 0.0, cross: float = 1.0) -> dict[int, np.ndarray]:
    """{k: B_k (p, k p)} for every lag count k from the Gram matrix G (P p, P p) and b = Xᵀ Y (P p, p) of the
    largest order: each equation's from the leading blocks of one Cholesky factor of G + diag(its penalty)
    (:func:`_penalty`; the penalty of the first k lags is the leading part of the largest order's, so one factor
    serves every order), an output's on every column, an input's on the inputs' own columns."""
    d = G.shape[0]
    P = d // p
    cols_in = np.flatnonzero(np.tile(is_input, P))
    res = {int(k): np.zeros((p, int(k) * p)) for k in lags}
    for j in range(p):
        cols = cols_in if is_input[j] else np.arange(d)
        w_j = _penalty(P, p, j, ridge_n=ridge_n, lag_decay=lag_decay, cross=cross)[cols]
        L = sla.cholesky(G[np.ix_(cols, cols)] + np.diag(w_j), lower=True)
        # L⁻¹'s leading blocks are the leading blocks' inverses, and L w = b's leading entries solve the leading
        # system: order k is (L_k⁻¹)ᵀ w[:kc], a product
        Li = sla.solve_triangular(L, np.eye(cols.size), lower=True)
        w = Li @ b[cols, j]
        per_lag = cols.size // P
        for k in lags:
            kc = int(k) * per_lag
            res[int(k)][j, cols[:kc]] = Li[:kc, :kc].T @ w[:kc]
    return res


def forecast_rows(B: np.ndarray, steps: Sequence[int]) -> np.ndarray:
    """(len(steps), p, k p) the rows R_m = E₁ᵀ Tᵐ of the companion matrix of B (p, k p) for the steps m ≥ 1:
    the m-step forecast from the lag window s (k p,) (newest first) is R_m s.  One pass R_{m+1} = R_m[:, :p] B
    + (R_m shifted one block left)."""
    p, d = B.shape
    steps = np.asarray(steps, dtype=np.int64)
    out = np.empty((steps.size, p, d))
    R = np.zeros((p, d))
    R[:, :p] = np.eye(p)
    want = {int(m): i for i, m in enumerate(steps)}
    for m in range(1, int(steps.max()) + 1):
        nxt = R[:, :p] @ B
        nxt[:, :d - p] += R[:, p:]
        R = nxt
        if m in want:
            out[want[m]] = R
    return out


def _holdout(U: np.ndarray, X: np.ndarray, valid: np.ndarray, fits: dict[int, np.ndarray], *, p: int,
             n_fit: int, steps: np.ndarray, outputs: np.ndarray, stride: int = 1) -> dict[int, np.ndarray]:
    """{k: loss per held-out origin (n_o,)}: origins o = n_fit − 1 … (every ``stride``-th; row r = o + 1 − P of X
    holds o's lag window); NaN where the window or a target is missing."""
    n = U.shape[0]
    P = X.shape[1] // p
    o = np.arange(n_fit - 1, n - int(steps.min()), int(stride))
    rows = o + 1 - P
    S = X[rows]  # lag windows at the origins, newest first
    valid_state = np.isfinite(S).all(axis=1)
    var = np.nanvar(U[n_fit:, outputs], axis=0)
    tgt = np.full((o.size, steps.size, outputs.size), np.nan)
    for h, m in enumerate(steps):
        j = o + m
        inside = j < n
        tgt[inside, h] = U[j[inside]][:, outputs]
    scored = valid_state & np.isfinite(tgt).all(axis=(1, 2))
    S = np.where(scored[:, None], S, 0.0)
    out = {}
    for k, B in fits.items():
        kp = k * p
        Rm = forecast_rows(B, steps)[:, outputs, :]  # (H, q, k p)
        pred = (S[:, :kp] @ Rm.reshape(-1, kp).T).reshape(tgt.shape)
        loss = (((tgt - pred) ** 2) / var).sum(axis=(1, 2))
        loss[~scored] = np.nan
        out[k] = loss
    return out


def _batch_se(d: np.ndarray) -> float:
    """Standard error of the mean of ``d`` (finite entries, in time order) by batch means over N_BLOCKS blocks."""
    d = d[np.isfinite(d)]
    if d.size < 2 * N_BLOCKS:
        return float(np.std(d) / math.sqrt(max(d.size, 1)))
    blocks = np.array_split(d, N_BLOCKS)
    return float(np.std([b.mean() for b in blocks], ddof=1) / math.sqrt(N_BLOCKS))


def identify_arx(t_s: np.ndarray, z: np.ndarray, *, channels: Sequence[str], inputs: Sequence[str] = (),
                 max_lag_s: float = 40.0, max_regressors: int = MAX_REGRESSORS, horizons_s: Sequence[float] = (2.0, 5.0, 10.0),
                 holdout_frac: float = 0.3, ridge: float | Sequence[float] = RIDGES, se_rule: float = 1.0,
                 order: int | str | None = None, dt_s: float | None = None, lag_decay: float = 0.0,
                 cross: float = 1.0, average: bool = True) -> ARXModel:
    """Identify the ARX model (module docstring) from samples ``z`` (N, p) SI at ``t_s`` (N,) s.

    ``inputs``: the exogenous channels (names in ``channels``); ``max_lag_s`` (s) the longest lag searched, capped
    so that the lag matrix has at most ``max_regressors`` columns; ``horizons_s`` (s) the held-out score's
    horizons (rounded to whole steps, ≥ 1); ``holdout_frac`` the held-out share of the window; ``ridge`` the λ
    candidates (relative to the rows: λ N on the standardised Gram matrix; searched with the lags); ``lag_decay``
    and ``cross`` shape the penalty (:func:`_penalty`); ``average`` (default): the candidates (λ, lags) averaged
    with weights exp(−z²/2), z the paired held-out difference to the best in standard errors, else the simplest
    within ``se_rule`` standard errors; ``order`` a given lag count or ``"all"`` (every lag to ``max_lag_s``): no
    search; ``dt_s`` the clock's step (default the median).
    """
    channels = tuple(channels)
    inputs = tuple(inputs)
    z = np.asarray(z, dtype=float)
    p = z.shape[1]
    if len(channels) != p:
        raise IdentificationError(f"identified: {len(channels)} channel names for {p} columns")
    unknown = [c for c in inputs if c not in channels]
    if unknown:
        raise IdentificationError(f"identified: inputs {unknown} are not channels of the log ({list(channels)})")
    is_input = np.array([c in inputs for c in channels])
    outputs = np.flatnonzero(~is_input)
    if outputs.size == 0:
        raise IdentificationError(f"identified: every channel {list(channels)} is an input; none is left to forecast")
    Z, dt = lag_grid(t_s, z, dt_s)
    mean = np.nanmean(Z, axis=0)
    scale = np.nanstd(Z, axis=0)
    flat = ~(scale > 1e-12 * np.abs(mean))  # round-off of a constant's mean is ~1e-16 of it
    if np.any(flat):
        bad = [channels[j] for j in np.flatnonzero(flat)]
        raise IdentificationError(f"identified: channel(s) {bad} are constant in the fitting window")
    U = (Z - mean) / scale
    n = U.shape[0]
    steps = np.unique(np.maximum(1, np.rint(np.asarray(horizons_s, dtype=float) / dt))).astype(np.int64)
    P = max(1, min(int(round(max_lag_s / dt)), max_regressors // p, (n // 4) // p))
    if order == "all":  # every lag up to max_lag_s, no search
        order = P
    if order is not None:
        P = int(order)
    X, Y, valid = _regression(U, P)
    n_fit = int(round((1.0 - holdout_frac) * n))
    search = (order is None and n - n_fit > int(steps.max()) + 2 * N_BLOCKS
              and valid[:max(n_fit - P, 0)].sum() > 2 * P * p)
    ridges = tuple(float(r) for r in np.atleast_1d(ridge))
    notes: dict = {"structure": "arx", "inputs": list(inputs), "dt_s": dt, "ridges": list(ridges),
                   "missing_slots": int((~np.isfinite(Z).all(axis=1)).sum())}
    if search:
        tr = valid.copy()
        tr[max(n_fit - P, 0):] = False  # targets t < n_fit
        Xt, Yt = X[tr], Y[tr]
        Gt, bt = Xt.T @ Xt, Xt.T @ Yt
        lags = candidate_lags(P)
        losses = {}
        for lam in ridges:
            fits = _solve_orders(Gt, bt, lags, p, is_input, lam * tr.sum(), lag_decay, cross)
            for k, v in _holdout(U, X, valid, fits, p=p, n_fit=n_fit, steps=steps, outputs=outputs).items():
                losses[(lam, k)] = v
        weights, means, se, best = candidate_weights(losses, average=average, se_rule=se_rule)
        P = max(k for _, k in weights)
        notes.update({"order": "held-out forecast score, " + (
                          "candidates averaged with weights exp(-z^2/2), z their paired difference to the best in SE"
                          if average else "the simplest within se_rule SE of the best"),
                      "holdout_scores": {f"{lam:g}/{k}": v for (lam, k), v in means.items()},
                      "holdout_se": {f"{lam:g}/{k}": v for (lam, k), v in se.items()},
                      "weights": {f"{lam:g}/{k}": w for (lam, k), w in weights.items()},
                      "best": f"{best[0]:g}/{best[1]}", "se_rule": se_rule, "holdout_frac": holdout_frac,
                      "score_steps": steps.tolist()})
        LOG.info("identified (arx): held-out score best at ridge %g, %d lags; %d candidate(s) kept, up to %d lags",
                 best[0], best[1], len(weights), P)
        X, valid = X[:, :P * p], valid & np.isfinite(X[:, :P * p]).all(axis=1)
    else:
        weights = {(ridges[0], P): 1.0}
    Xv, Yv = X[valid][:, :P * p], Y[valid]
    return fit_from_gram(Xv.T @ Xv, Xv.T @ Yv, Yv.T @ Yv, Xv.shape[0], weights, channels=channels, inputs=inputs,
                         dt_s=dt, mean=mean, scale=scale, lag_decay=lag_decay, cross=cross, notes=notes)


def candidate_weights(losses: Mapping[tuple[float, int], np.ndarray], *, average: bool = True,
                      se_rule: float = 1.0) -> tuple[dict, dict, dict, tuple[float, int]]:
    """(weights, mean losses, standard errors, best) of the candidates (λ, lags) from their held-out losses per
    origin (n_o,) (NaN: not scored; the origins every candidate scored are used): with ``average`` the weights
    ∝ exp(−z²/2), z the mean loss above the best's in standard errors of the paired difference (z ≥ 7 left out),
    else weight 1 on the simplest candidate (fewest lags, then the largest λ) within ``se_rule`` SE of the best."""
    ok = np.all([np.isfinite(v) for v in losses.values()], axis=0)
    means = {c: float(np.mean(v[ok])) for c, v in losses.items()}
    best = min(means, key=means.get)
    se = {c: _batch_se(losses[c][ok] - losses[best][ok]) for c in losses}
    if average:
        z2 = {c: (max(means[c] - means[best], 0.0) / se[c]) ** 2 if se[c] > 0 else (0.0 if c == best else np.inf)
              for c in losses}
        weights = {c: math.exp(-0.5 * v) for c, v in z2.items() if v < 7.0 ** 2}  # w < e^-24.5 left out
    else:
        simplest = min((c for c in losses if means[c] - means[best] <= se_rule * se[c]), key=lambda c: (c[1], -c[0]))
        weights = {simplest: 1.0}
    tot = sum(weights.values())
    return {c: w / tot for c, w in weights.items()}, means, se, best


def fit_from_gram(G: np.ndarray, b: np.ndarray, yy: np.ndarray, n_rows: int, weights: Mapping[tuple[float, int], float],
                  *, channels: Sequence[str], inputs: Sequence[str], dt_s: float, mean: np.ndarray, scale: np.ndarray,
                  lag_decay: float = 0.0, cross: float = 1.0, notes: Mapping[str, object] | None = None) -> ARXModel:
    """The ARX model of the weighted candidates {(λ, lags): w} from the standardised normal equations of the
    regression rows: G = XᵀX (≥ P p, ≥ P p) of at least the longest kept lags, b = XᵀY, yy = YᵀY (p, p) and the
    ``n_rows`` rows; Σ = (YᵀY − B b − bᵀBᵀ + B G Bᵀ) / N, the residuals' covariance without the rows themselves.
    A fit that is not stationary (rare, a short window) gets 10× more ridge until it is."""
    channels, inputs = tuple(channels), tuple(inputs)
    p = len(channels)
    is_input = np.array([c in inputs for c in channels])
    P = max(k for _, k in weights)
    G, b = G[:P * p, :P * p], b[:P * p]
    if n_rows < 2 * P * p + 2:
        raise IdentificationError(f"identified: the fitting window holds {n_rows} complete rows of {P} lags of "
                                  f"{p} channels; at least {2 * P * p + 2} are needed")
    for attempt in range(8):  # a non-stationary fit (rare, a short window): 10x more ridge until it is stationary
        boost = 10.0 ** attempt
        B = np.zeros((p, P * p))
        for lam in sorted({c[0] for c in weights}):
            ks = sorted(k for l_, k in weights if l_ == lam)
            lam_n = (lam if attempt == 0 else max(lam, 1e-6) * boost) * n_rows
            fits = _solve_orders(G, b, ks, p, is_input, lam_n, lag_decay, cross)
            for k in ks:
                B[:, :k * p] += weights[(lam, k)] * fits[k]
        Bb = B @ b
        Sigma = (yy - Bb - Bb.T + B @ G @ B.T) / n_rows
        eff = float(sum(w * lam for (lam, _), w in weights.items()) * boost)
        model = ARXModel(channels=channels, inputs=inputs, dt_s=dt_s, order=P, B=B, Sigma=0.5 * (Sigma + Sigma.T),
                         mean=np.asarray(mean, dtype=float), scale=np.asarray(scale, dtype=float), ridge=eff,
                         n_rows=int(n_rows), notes=dict(notes or {}))
        if model.stationary_covariance is not None:  # stationary (the Lyapunov test; the filter needs X anyway)
            return model
        LOG.warning("identified (arx): %d lags are not stationary (spectral radius %.6f); more ridge", P,
                    model.spectral_radius())
    raise IdentificationError(f"identified: no stationary ARX fit of {P} lags (spectral radius "
                              f"{model.spectral_radius():.6f})")
