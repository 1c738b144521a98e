"""The ``default`` forecaster's per-sample step compiled (numba): what ``shipcast stream`` runs after every sample.

:meth:`.combination.DefaultForecaster.update` on a regular sample (the next one on the grid) hands the
components' outputs to :func:`step` once: it advances the running mean, matures the pairs issued M samples
back, updates the moments, re-solves and shrinks the weights on a solve step, issues this sample's pairs,
updates σ, and gives the estimate and the forecast at the horizons the stream asks.  These are the recursions
of :meth:`.combination.DefaultForecaster._segment` (with ``mean_var``, ``_solve``/``_shrink``), ``_estimate``
and ``_combine`` (module docstring of :mod:`.combination`) at one sample, written in place on the ring: equal to
them to round-off, the order of a few short sums and the 4×4 solves (Cholesky here and in ``spd_solve``, LU in
``np.linalg.solve``) aside (tests/test_estimation_compiled_steps.py, and the per-sample path against the batch
path in tests/test_estimation_default_paths.py).

Why compiled and not numpy: the numpy per-sample path it replaced was ~110 calls on arrays of 3-200 numbers, each mostly
call overhead (0.3-4 µs): 87 µs/sample of combination on the buoy record, with the components' outputs replayed,
against 17 µs for this step and its caller (of which the step itself ~9, its 48 4×4 solves ~5), where the whole
forecaster has 100 µs.  bench/bench_default_cost.py --path per-sample --horizons stream times it beside its
components.  A gap and the batch path stay in numpy; a change of the components' pattern returns
:data:`RESTART` to the caller, which restarts the moments in numpy and calls again.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["step", "RESTART", "OK"]

OK, RESTART = 0, 1


@njit(cache=True, error_model="numpy", nogil=True)
def _stein(r: float, ok: bool) -> float:
    """The positive-part factor 1 − r clipped to [0, 1], NaN to 0, where ``ok``, else 1 (``stein_factor``)."""
    f = 1.0 - r if ok else 1.0
    if f > 1.0:
        f = 1.0
    if not f >= 0.0:  # NaN or negative
        f = 0.0
    return f


@njit(cache=True, error_model="numpy", nogil=True)
def _solve_weights(A, a, v, R, a0, g1, ridge, has_a0):
    """The weights used, into ``a`` (Gn, m, C), from the augmented moments ``A`` (Gn, m, C + 2, C + 2) and the
    channels' variance ``v`` (m,): ``DefaultForecaster._solve`` and ``_shrink``."""
    Gn, m, C = a.shape
    Gs, L, inv = np.empty((C, C)), np.zeros((C, C)), np.empty(C)
    rhs, sol = np.empty(C), np.empty(C)
    P = Gn if has_a0 else 0  # what the pooled shrink toward the model needs, only where there is a model
    a_ls = np.empty((P, m, C))  # the least-squares weights
    q_cw, s2, e_cw, fm = np.empty((P, m)), np.empty((P, m)), np.empty((P, m)), np.empty((P, m))
    for g in range(Gn):
        for j in range(m):
            eps = ridge * v[j] + 1e-200
            for i in range(C):
                rhs[i] = A[g, j, i, C] + eps * a0[i] if has_a0 else A[g, j, i, C]
                for k in range(C):
                    Gs[i, k] = A[g, j, i, k]
                Gs[i, i] += eps
            # (G + εI) a = rhs by Cholesky (G + εI: a Gram matrix plus a ridge, symmetric positive definite); one
            # division per pivot (its reciprocal): the divisions are most of this loop's time
            for c in range(C):
                s = Gs[c, c]
                for k in range(c):
                    s -= L[c, k] * L[c, k]
                d = math.sqrt(s)
                L[c, c] = d
                inv[c] = r = 1.0 / d
                for i in range(c + 1, C):
                    s = Gs[i, c]
                    for k in range(c):
                        s -= L[i, k] * L[c, k]
                    L[i, c] = s * r
            for i in range(C):
                s = rhs[i]
                for k in range(i):
                    s -= L[i, k] * sol[k]
                sol[i] = s * inv[i]
            for i in range(C - 1, -1, -1):
                s = sol[i]
                for k in range(i + 1, C):
                    s -= L[k, i] * sol[k]
                sol[i] = s * inv[i]
            # toward the mean: q/e = C((g + 1) r_m + R)/aᵀGa, with aᵀGa = aᵀ rhs (the solve's own equations)
            ag = 0.0
            for i in range(C):
                ag += sol[i] * rhs[i]
            Y, cw = A[g, j, C, C], A[g, j, C + 1, C + 1]
            q = (Y - ag) / cw - R[j]
            if q < 0.0:  # as np.maximum(q, 0): NaN stays NaN
                q = 0.0
            q = C * (q * g1[g] + R[j])
            ok = Y > 0.0 and cw > 0.0
            f = _stein(q / ag, ok)
            for i in range(C):
                a[g, j, i] = f * sol[i]
            if has_a0:  # toward the model: e = (a − a₀)ᵀ(G + εI)(a − a₀)/n
                e = 0.0
                for i in range(C):
                    di = sol[i] - a0[i]
                    for k in range(C):
                        e += di * Gs[i, k] * (sol[k] - a0[k])
                e /= cw
                q_cw[g, j], s2[g, j], e_cw[g, j] = q / cw, Y / cw, e
                fm[g, j] = _stein(q / cw / e, ok)
                for i in range(C):
                    a_ls[g, j, i] = sol[i]
    if not has_a0:
        return
    # the channels' pooled evidence against the model decides, per grid horizon, how far toward the mean
    for g in range(Gn):
        sx, sy = 0.0, 0.0
        for j in range(m):
            x, y = q_cw[g, j] / s2[g, j], e_cw[g, j] / s2[g, j]
            if not math.isnan(x):
                sx += x
            if not math.isnan(y):
                sy += y
        fp = 1.0 - sx / sy
        off = 0.0 if math.isnan(fp) else min(max(fp, 0.0), 1.0)
        for j in range(m):
            for i in range(C):
                toward_model = a0[i] + fm[g, j] * (a_ls[g, j, i] - a0[i])
                a[g, j, i] = (1.0 - off) * toward_model + off * a[g, j, i]


@njit(cache=True, error_model="numpy", nogil=True)
def step(z, F, CM, CS, out_idx, ch_idx, cols, pattern,
         ring_d, ring_c, ring_mu, ring_ok, slots, gsteps, A, SC, W, a,
         R, sqrt_R, a0, g1, par, n, K, has_a0,
         q_off, col_lo, col_hi, w, Wg, hWl, zero,
         mu, v, sig2, est, est_sig, pm, ps):
    """One regular sample, in place.

    Inputs: ``z`` (p,) the measurement; ``F`` (C, Qt, k) the components' forecasts at the grid's query times
    then the asked ones (from column ``q_off``); ``CM``, ``CS`` (C, k) their estimates and σ; ``out_idx``,
    ``ch_idx`` (m,) the modelled channels' output and measurement columns; ``cols`` (C, m) which component gives
    which channel; ``pattern`` (m, C) the pattern in force.  State (updated): the rings, ``A``, ``SC``, ``W``,
    ``a``.  Constants: ``R``, ``sqrt_R`` (m,), ``a0`` (C,), ``g1`` (Gn,), ``par`` = (λ, λ_σ, λ_μ, 30/Δt, ridge,
    σ floor, min pairs), ``n`` this sample's step, ``K`` the solve period.  The asked horizons' plan
    (``col_lo``, ``col_hi``, ``w`` (H,), ``Wg``, ``hWl`` (H, Gn), ``zero`` (H,)).  Outputs: ``mu``, ``v``,
    ``est``, ``est_sig`` (m,), ``sig2`` (Gn, m), ``pm``, ``ps`` (H, m).

    Returns :data:`RESTART` (nothing changed) where this sample changes the components' pattern: the caller
    restarts the moments (``DefaultForecaster._restart``) and calls again; else :data:`OK`."""
    C, m, Gn, M = a0.size, ch_idx.size, gsteps.size, ring_d.shape[0]
    lam, lam_s, lam_mu, kmu, ridge, floor, min_pairs = par[0], par[1], par[2], par[3], par[4], par[5], par[6]
    nan = np.nan
    # the components' grid forecasts' pattern (which give every grid horizon of a channel)
    any_fin = False
    changed = False
    for j in range(m):
        for c in range(C):
            allf = cols[c, j]
            if allf:
                for g in range(Gn):
                    if math.isfinite(F[c, g, out_idx[j]]):
                        any_fin = True
                    else:
                        allf = False
            if allf != pattern[j, c]:
                changed = True
    # the EW sums (Σ1, Σz, Σz²) and the shrunk mean (mean_var), not stored before the pattern check
    nfin = 0
    Wn, z0 = np.empty(3 * m), np.empty(m)
    for j in range(m):
        x = z[ch_idx[j]]
        w0, w1, w2 = W[j, 0], W[j, 1], W[j, 2]
        if not math.isfinite(x):
            x = 0.0
            w0, w1, w2 = lam_mu * w0 + 0.0, lam_mu * w1 + x, lam_mu * w2 + x * x
        else:
            nfin += 1
            w0, w1, w2 = lam_mu * w0 + 1.0, lam_mu * w1 + x, lam_mu * w2 + x * x
        Wn[3 * j], Wn[3 * j + 1], Wn[3 * j + 2] = w0, w1, w2
        z0[j] = x
        if w0 > 0:
            raw = w1 / w0
            vv = max(w2 / w0 - raw * raw, 0.0)
            q = (R[j] + kmu * max(vv - R[j], 0.0)) / w0
            f = 1.0 - q / (raw * raw) if raw != 0.0 else 0.0
            f = min(f, 1.0) if f > 0.0 else 0.0
        else:
            raw, vv, f = 0.0, 0.0, 0.0
        mu[j] = raw * f
        v[j] = vv
    issued = any_fin and nfin > 0
    if issued and changed:
        return RESTART
    for j in range(m):
        W[j, 0], W[j, 1], W[j, 2] = Wn[3 * j], Wn[3 * j + 1], Wn[3 * j + 2]
    k = n % M
    u = np.empty(C + 2)
    for g in range(Gn):
        sl = slots[k, g]
        for j in range(m):
            valid = ring_ok[sl, j]
            if nfin < m and not math.isfinite(z[ch_idx[j]]):
                valid = False
            if n < M and n - gsteps[g] < 0:
                valid = False
            vf = 1.0 if valid else 0.0
            y = z0[j] - ring_mu[sl, j] if valid else 0.0
            e2 = y - ring_c[sl, g, j] if valid else 0.0
            for c in range(C):
                u[c] = ring_d[sl, g, j, c]
            u[C], u[C + 1] = y, 1.0
            # G ← λG + vf d dᵀ, b ← λb + vf d y, Y ← λY + vf y², cw ← λcw + vf: A ← λA + vf u uᵀ
            for i in range(C + 2):
                wi = vf * u[i]
                for l in range(C + 2):
                    A[g, j, i, l] = lam * A[g, j, i, l] + wi * u[l]
            # σ's sums
            SC[g, j, 0] = lam_s * SC[g, j, 0] + e2 * e2
            SC[g, j, 1] = lam_s * SC[g, j, 1] + vf
    if n % K == 0:
        _solve_weights(A, a, v, R, a0, g1, ridge, has_a0)
    # this sample's deviations and the combination's deviation forecast, into their ring slot
    for g in range(Gn):
        for j in range(m):
            s = 0.0
            for c in range(C):
                x = F[c, g, out_idx[j]] - mu[j] if cols[c, j] else nan
                if not math.isfinite(x):
                    x = 0.0
                ring_d[k, g, j, c] = x
                s += a[g, j, c] * x
            ring_c[k, g, j] = s
    # σ² per grid horizon and channel: the combination's own EW mean square (the channel's variance, the mean's
    # error, until min_pairs pairs have matured), less the sensor noise, floored
    for g in range(Gn):
        for j in range(m):
            cnt = SC[g, j, 1]
            mse = SC[g, j, 0] / cnt if cnt >= min_pairs else v[j]
            sig2[g, j] = max(mse - R[j], floor * mse)
    for j in range(m):
        ring_mu[k, j] = mu[j]
        ring_ok[k, j] = issued
    # the estimate: the first component's that has a σ, else the measurement, else the mean (_estimate)
    for j in range(m):
        x = z[ch_idx[j]]
        if math.isfinite(x):
            e, s = x, sqrt_R[j]
        else:
            e, s = mu[j], math.sqrt(v[j])
        for c in range(C):
            ce = CM[c, out_idx[j]] if cols[c, j] else nan
            cs = CS[c, out_idx[j]] if cols[c, j] else nan
            if math.isfinite(ce) and math.isfinite(cs):
                e, s = ce, cs
                break
        est[j], est_sig[j] = e, s
    # the forecast at the asked horizons (_combine): weights interpolated on the grid, σ in ln h
    H = col_lo.size
    for h in range(H):
        if zero[h]:
            for j in range(m):
                pm[h, j], ps[h, j] = est[j], est_sig[j]
            continue
        wh = w[h]
        for j in range(m):
            s = 0.0
            for c in range(C):
                if cols[c, j]:
                    f = F[c, q_off + col_lo[h], out_idx[j]]
                    if wh != 0.0:
                        f = (1.0 - wh) * f + wh * F[c, q_off + col_hi[h], out_idx[j]]
                    d = f - mu[j]
                    if math.isnan(d):  # a component not ready counts as the mean
                        d = 0.0
                else:
                    d = 0.0
                ah = 0.0
                for g in range(Gn):  # two grid points carry weight: the others' zeros add nothing
                    if Wg[h, g] != 0.0:
                        ah += Wg[h, g] * a[g, j, c]
                s += ah * d
            pm[h, j] = s + mu[j]
            lg = 0.0
            for g in range(Gn):
                if hWl[h, g] != 0.0:
                    lg += hWl[h, g] * math.log(max(sig2[g, j], 1e-300))
            ps[h, j] = math.exp(lg)
    return OK
