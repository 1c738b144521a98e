"""The batch path of ``adaptive-kf`` (:class:`~shipcast.estimation.adaptive.AdaptiveKF`): ``update_many``,
which the testbench calls, equal to ``update`` + ``predict`` per sample to round-off
(``tests/test_estimation_adaptive.py``).  A mixin: it uses the estimator's own state and methods."""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from ..protocol import BatchOutput, EstimatorError

__all__ = ["BatchPath", "inflate_variances"]


def inflate_variances(cov: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``cov`` (k, k) with each DOF's variance multiplied by g² (g ≥ 1), the excess added as an error
    independent of the other DOFs' (the model-error forces are independent per DOF): the σ are g·σ,
    the correlations fall by 1/(g_i g_j)."""
    out = cov.copy()
    idx = np.arange(cov.shape[0])
    out[idx, idx] *= g * g
    return out


class BatchPath:
    """``update_many`` and the bulk filtering of steady runs, for :class:`~shipcast.estimation.adaptive.AdaptiveKF`
    (which sets ``_estimator_name``)."""

    _estimator_name = "adaptive-kf"

    def update_many(self, t_s: np.ndarray, Z: np.ndarray, horizons_s: np.ndarray) -> BatchOutput:
        """``len(t_s)`` calls of :meth:`update` each followed by :meth:`predict` (``horizons_s``), in one call.

        ``t_s`` (N,) s, ``Z`` (N, p) SI (NaN = missing).  Runs of complete samples in steady state with
        no fit or stored window due are filtered in bulk (:meth:`_steady_run`: the same recursion, the
        per-sample bookkeeping vectorised); every other sample goes through :meth:`update` itself.
        Equal to the per-sample path to round-off (``tests/test_estimation_adaptive.py``)."""
        if self._ctx is None:
            raise EstimatorError(f"estimator {self._estimator_name!r}: update_many before start")
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Z = np.asarray(Z, dtype=float)
        N = t.size
        if Z.shape != (N,) + self._zshape:
            raise EstimatorError(f"estimator {self._estimator_name!r}: update_many needs Z of shape ({N}, {self._zshape[0]}), "
                                 f"got {Z.shape}")
        H = np.atleast_1d(np.asarray(horizons_s, dtype=float)).size
        k = self._n_out
        mean, sigma = np.full((N, k), np.nan), np.full((N, k), np.nan)
        pm, ps = np.full((N, H, k), np.nan), np.full((N, H, k), np.nan)
        extras: dict[str, np.ndarray] = {}
        cov = np.full((N, len(self._dofs), len(self._dofs)), np.nan) if self._dofs_only else None
        fin = np.isfinite(Z).all(axis=1)
        with self._blas_limit():
            self._update_block(t, Z, horizons_s, fin, mean, sigma, pm, ps, extras, cov)
        return BatchOutput(mean=mean, sigma=sigma, pred_mean=pm, pred_sigma=ps, extras=extras, cov=cov)

    def _update_block(self, t, Z, horizons_s, fin, mean, sigma, pm, ps, extras, cov) -> None:
        N = t.size
        i = 0
        while i < N:
            due = min(self._next_segment, self._next_fit)
            if self._steady and self._n_seen > 0 and self._sig_cache is not None and fin[i] and t[i] < due:
                bad = ~fin[i:] | (t[i:] >= due)
                j = i + (int(np.argmax(bad)) if bad.any() else N - i)
                j = min(j, i + self._n_win)  # the buffer rows written in one run stay distinct
                self._steady_run(t[i:j], Z[i:j], horizons_s, mean[i:j], sigma[i:j], pm[i:j], ps[i:j], extras, i, N,
                                 None if cov is None else cov[i:j])
                i = j
                continue
            e = self.update(float(t[i]), Z[i])
            f = self.predict(horizons_s)
            mean[i], sigma[i], pm[i], ps[i] = e.mean, e.sigma, f.mean, f.sigma
            if cov is not None:
                cov[i] = e.cov
            for key, v in e.extras.items():
                arr = extras.get(key)
                if arr is None:
                    arr = extras[key] = np.full(N, np.nan)
                arr[i] = v
            i += 1

    def _steady_run(self, t: np.ndarray, Z: np.ndarray, horizons_s, mean: np.ndarray, sigma: np.ndarray,
                    pm: np.ndarray, ps: np.ndarray, extras: dict[str, np.ndarray], i0: int, N: int,
                    cov: np.ndarray | None = None) -> None:
        """L complete samples in steady state with no event due: what L calls of ``update`` + ``predict``
        do, writing into the (L, …) output views.  The state recursion x̂_k = F x̂_{k−1} + K z_k is the
        only sequential numpy step (one 16×16 mat-vec a sample); the innovations, NIS, the per-channel
        innovation ratios (an EWMA: ``scipy.signal.lfilter``), the buffer, σ and the forecasts are
        vectorised; the integrity monitor's window sums and the alarms' hysteresis run on Python floats."""
        d = self._design
        f = d.filt
        L = t.size
        n0 = self._n_seen
        KZ = Z @ f.K.T
        X = np.empty((L, f.K.shape[0]))
        x = self._x
        F = d.F
        for k in range(L):
            x = F @ x + KZ[k]
            X[k] = x
        Xprev = np.vstack([self._x[None], X[:-1]])
        nu = Z - (Xprev @ f.Phi.T) @ f.H.T
        nis = np.einsum("lp,pq,lq->l", nu, d.Sinv, nu)
        a = self._alpha
        u2 = nu * nu * d.Sdiag_inv[None]
        R, _ = lfilter([a], [1.0, a - 1.0], u2, axis=0, zi=((1.0 - a) * self._ratio)[None])
        Rm, _ = lfilter([a], [1.0, a - 1.0], u2, axis=0, zi=((1.0 - a) * self._mratio)[None])
        self._buf[(n0 + np.arange(L)) % self._n_win] = Z
        flags, ratios = self._monitor.push_many_complete(nis.tolist())
        # the slow per-channel alarm (hysteresis) from ``matching_s`` on, and the model-error alarm
        hi = (R > 1.0 + self.channel_threshold).any(axis=1).tolist()
        lo = (R > 1.0 + 0.5 * self.channel_threshold).any(axis=1).tolist()
        me_alarm = self._me_lr > self.integrity_model_error_lr
        alarm = self._channel_alarm
        degraded = np.empty(L)
        for k, tk in enumerate(t.tolist()):
            g = flags[k]
            if tk >= self.matching_s:
                alarm = lo[k] if alarm else hi[k]
                g = g or alarm
            degraded[k] = 1.0 if (g or me_alarm) else 0.0
        self._channel_alarm = alarm
        self._x, self._ratio, self._mratio = x, R[-1].copy(), Rm[-1].copy()
        self._n_seen = n0 + L
        self.n_bulk += L
        self._t = float(t[-1])
        # σ and the innovation ratios in the extras are refreshed on every 10th sample (as ``update``)
        refresh = (n0 + 1 + np.arange(L)) % 10 == 0
        last = np.maximum.accumulate(np.where(refresh, np.arange(L), -1))
        before = last < 0
        base = d.C_out @ f.P_post @ d.C_out.T
        if self.sigma_matching:
            r = np.sqrt(np.maximum(self._gain_of(Rm, n0 + 1 + np.arange(L) - self._mratio_k0), 1.0))
            G = np.where(self._dof_chan[None] >= 0, r[:, np.maximum(self._dof_chan, 0)], 1.0)
            G[t < self.matching_s] = 1.0
        else:
            G = np.ones((L, len(self._dofs)))
        sig = np.sqrt(np.maximum(np.diag(base)[None] * (G * G), 0.0))[np.maximum(last, 0)]
        sig[before] = self._sig_cache
        if cov is not None:
            Gl = G[np.maximum(last, 0)]
            k = base.shape[0]
            cov[:] = base[None]
            cov[:, np.arange(k), np.arange(k)] += np.diag(base)[None] * (Gl * Gl - 1.0)
            cov[before] = self._cov_cache
        Rx = R[np.maximum(last, 0)]
        Rx[before] = [self._ratio_cache[key] for key in self._ratio_keys]
        if refresh.any():
            g_last = G[last[-1]]
            self._cov_cache = inflate_variances(base, g_last)
            self._sig_cache = sig[-1].copy()
            self._ratio_cache = dict(zip(self._ratio_keys, R[last[-1]].tolist()))
        CPhi, psig = self._forecast_rows(horizons_s)
        Hn, k, n = CPhi.shape
        P = (X @ CPhi.reshape(Hn * k, n).T).reshape(L, Hn, k)
        if self._dofs_only:
            mean[:] = X @ d.C_out.T
            sigma[:] = sig
            pm[:] = P
            ps[:] = psig
        else:
            mean[:, self._out_idx] = X @ d.C_out.T
            sigma[:, self._out_idx] = sig
            pm[:, :, self._out_idx] = P
            ps[:, :, self._out_idx] = psig
        cols = {"nis": nis, "integrity": degraded, "integrity.nis_window": np.asarray(ratios),
                "integrity.model_error_lr": self._me_lr}
        cols.update(self._sea_cache)
        cols.update({key: Rx[:, c] for c, key in enumerate(self._ratio_keys)})
        for key, v in cols.items():
            arr = extras.get(key)
            if arr is None:
                arr = extras[key] = np.full(N, np.nan)
            arr[i0:i0 + L] = v
