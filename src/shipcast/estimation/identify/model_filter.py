"""The Kalman filters and predictors of the identified models, at any time stamps.

:class:`ModelFilter` runs the continuous-time modal model (:mod:`.modes`): exact discretisation of every step's
Δt.  :class:`ARXFilter` runs the ARX model (:mod:`.arx`) in its state-space form on the model's clock: a step of
m slots is m steps of the companion matrix, a missing channel or slot is missing data (the Kalman update skips it,
and the state's uncertainty carries it until its lags leave the window).  Both give the estimator the same
interface: ``step``, ``run``, ``steady_run`` / ``steady_key``, ``output_transitions``, ``x``, ``P``, ``X``, ``C``, ``mu``.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla
from numpy.lib.stride_tricks import sliding_window_view

from ...linear.recurrence import linear_recurrence
from ...linear.statespace import van_loan
from ..kalman.core import PRIOR_DECAYS, check_state, kf_update, prior_after_s
from .arx import ARXModel
from .modes import IdentifiedModel

__all__ = ["ModelFilter", "ARXFilter"]

_CACHE_SIZE = 512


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
        :func:`shipcast.linear.recurrence.linear_recurrence`.  Returns the posterior states (N, n) and the NIS (N,);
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

    def output_transitions(self, rows: np.ndarray, horizons_s: np.ndarray) -> np.ndarray:
        """C[rows] e^{Aτ} (H, k, n) for the horizons: the forecast maps of the state."""
        return np.einsum("kn,hnm->hkm", self.C[rows], self.transitions(horizons_s))



class ARXFilter(ModelFilter):
    """Kalman filter and predictor of an :class:`~shipcast.estimation.identify.arx.ARXModel` (state s: the lags
    z − μ, newest first, d = P p).

    ``step(dt_s, z)``: m = round(Δt / Δ) slots (≥ 1; 0 for the first sample) of the companion matrix, then the
    update with ``z`` (p,) SI, NaN = missing.  The channels are exact functions of the state (no sensor noise), so
    once P steps of one slot in a row had every channel, the state is the last P samples exactly and P = 0: the
    steady state, in which a step is the shift s ← [z − μ; s[:−p]] (what the Kalman update gives with P = 0, to
    round-off).  A gap of m slots predicts through T^m, Qd_m = X − T^m X T^mᵀ (cached by m); past 36 decay times
    (|λ|^m < e^{−36}, λ the largest eigenvalue of T) the state is reset to its prior (x = 0, P = X).
    """

    def __init__(self, model: ARXModel):
        self.model = model
        self.dt = float(model.dt_s)
        self.T, self.Qd, self.C = model.companion()
        self.mu = np.asarray(model.mean, dtype=float)
        self.n, self.p = self.T.shape[0], self.C.shape[0]
        self.R = np.zeros(self.p)
        X = model.stationary_covariance  # once per model (its stationarity test)
        if X is None:
            X = sla.solve_discrete_lyapunov(self.T, self.Qd)
        self.X = 0.5 * (X + X.T)
        self.x = np.zeros(self.n)
        self.P = self.X.copy()
        self._gaps: OrderedDict[int, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self._Rdiag = np.zeros((self.p, self.p))
        self._steady = None
        self._run = 0
        self._key = int(round(self.dt * 1e6))
        self.steady_rtol = 0.0
        self._last_key = None
        self.P_version = 0
        self.n_resets = 0
        # gaps this short never reset, with no eigenvalue needed: ρ ≥ |tr T| / d (the mean of the eigenvalues),
        # so ρᵐ ≥ e^{−36} for m ≤ 36 / −log(|tr T| / d)
        low = abs(float(np.trace(self.T))) / self.n
        self._no_reset_slots = PRIOR_DECAYS / -math.log(low) if 0 < low < 1 else (math.inf if low >= 1 else 1.0)
        self._Si = np.linalg.inv(self.Qd[:self.p, :self.p])
        self._Bsi = self.T[:self.p]  # the prior of the newest lags: T[:p] s

    @property
    def _reset_slots(self) -> float:
        """36 decay times in slots (the spectral radius is computed at the first gap that asks, once per model)."""
        rho = self.model.spectral_radius()
        return PRIOR_DECAYS / -math.log(rho) if 0 < rho < 1 else 1.0

    @property
    def reset_after_s(self) -> float:
        return self._reset_slots * self.dt

    def _slots(self, dt_s: float) -> int:
        return 0 if dt_s <= 0 else max(1, int(round(dt_s / self.dt)))

    def discretisation(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(T^m, Qd_m) for a step of m = round(``dt_s`` / Δ) slots, cached by m (LRU, 512 entries)."""
        m = self._slots(dt_s)
        hit = self._gaps.get(m)
        if hit is None:
            Phi = self.T if m == 1 else np.linalg.matrix_power(self.T, m)
            Q = self.Qd if m == 1 else self.X - Phi @ self.X @ Phi.T
            hit = self._gaps[m] = (Phi, 0.5 * (Q + Q.T))
            if len(self._gaps) > _CACHE_SIZE:
                self._gaps.popitem(last=False)
        else:
            self._gaps.move_to_end(m)
        return hit

    def step(self, dt_s: float, z: np.ndarray) -> float:
        m = self._slots(dt_s)
        full = bool(np.isfinite(z).all())
        p = self.p
        if self._steady is not None and full and m == 1:
            nu = z - self.mu - self._Bsi @ self.x
            self.x = np.concatenate([z - self.mu, self.x[:-p]])
            return float(nu @ self._Si @ nu)
        self._steady = None
        if m > self._no_reset_slots and m > self._reset_slots:
            self.x, self.P = np.zeros(self.n), self.X.copy()
            self.n_resets += 1
        elif m == 1:  # T P Tᵀ + Qd by the companion structure: O(p d²), not O(d³)
            self.x = np.concatenate([self._Bsi @ self.x, self.x[:-p]])
            M = np.vstack([self._Bsi @ self.P, self.P[:-p]])  # T P
            Pn = np.empty_like(M)
            Pn[:, :p] = M @ self._Bsi.T
            Pn[:, p:] = M[:, :-p]
            Pn[:p, :p] += self.Qd[:p, :p]
            self.P = 0.5 * (Pn + Pn.T)
        elif m > 1:
            Phi, Qd = self.discretisation(dt_s)
            self.x = Phi @ self.x
            self.P = Phi @ self.P @ Phi.T + Qd
        self._run = (self._run + 1 if m <= 1 else 1) if full else 0
        self.P_version += 1
        used = np.flatnonzero(np.isfinite(z))
        if used.size == 0:
            return float("nan")
        # the update with exact channels (C = [I 0 …], R = 0): K = P[:, u] S⁻¹, S = P[u, u]; the observed lags
        # are then known exactly, so their rows and columns of P are zero
        PHt = self.P[:, used]
        Si = np.linalg.inv(PHt[used])
        nu = z[used] - self.mu[used] - self.x[used]
        K = PHt @ Si
        self.x = self.x + K @ nu
        self.x[used] = z[used] - self.mu[used]
        P = self.P - K @ PHt.T
        P[used, :] = 0.0
        P[:, used] = 0.0
        self.P = 0.5 * (P + P.T)
        if self._run >= self.n // p:  # the state is the last P samples, exactly
            self.P = np.zeros((self.n, self.n))
            self._steady = (self._key,)
        if not math.isfinite(float(self.x.sum())):
            check_state(self.x, None, where=f"a step of {dt_s:g} s")
        return float(nu @ Si @ nu)

    def steady_run(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The steady-state steps over ``Z`` (N, p), every channel finite, one slot each: the states are the lag
        windows of the samples (N, d) and the NIS (N,) that of the one-step innovations."""
        p, P = self.p, self.n // self.p
        N = Z.shape[0]
        old = self.x.reshape(P, p)[::-1]  # oldest first
        seq = np.vstack([old, Z - self.mu])  # (P + N, p)
        W = sliding_window_view(seq, P, axis=0)  # (N + 1, p, P): W[r] = seq[r : r + P]
        S = W[:, :, ::-1].transpose(0, 2, 1).reshape(N + 1, P * p)  # row r: the state after r new samples
        nu = (Z - self.mu) - S[:-1] @ self._Bsi.T
        if not np.isfinite(S).all():
            k = int(np.flatnonzero(~np.isfinite(S).all(axis=1))[0])
            check_state(S[k], None, where=f"step {k} of a steady-state run")
        self.x = S[-1].copy()
        return S[1:], np.einsum("kp,pq,kq->k", nu, self._Si, nu)

    def run(self, t_s: np.ndarray, Z: np.ndarray) -> None:
        """Filter a whole record from x = 0, P = X (stationary), ending at its last sample: :meth:`step` per
        sample, and each stretch the steady state serves (every channel, one slot a step) by :meth:`steady_run`.
        Where the record's first stretch of P complete samples one slot apart ends, the filter's state is those
        samples exactly whatever came before (the steady state, as P steps would leave it): it starts there."""
        self.x = np.zeros(self.n)
        self.P = self.X.copy()
        self._steady, self._run = None, 0
        self.P_version += 1
        t_s = np.asarray(t_s, dtype=float)
        full = np.isfinite(Z).all(axis=1)
        one = np.r_[False, np.rint(np.diff(t_s) / self.dt) == 1] & full
        k = 0
        lags = self.n // self.p
        run = np.zeros(t_s.size, dtype=np.int64)
        for i in range(min(t_s.size, 64 * lags)):  # the first complete stretch (a prefix of the record suffices)
            run[i] = (run[i - 1] + 1 if i and one[i] else 1) if full[i] else 0
            if run[i] >= lags:
                self.x = (Z[i - lags + 1:i + 1][::-1] - self.mu).reshape(-1)
                self.P = np.zeros((self.n, self.n))
                self._steady, self._run, k = (self._key,), lags, i + 1
                break
        while k < t_s.size:
            if self._steady is not None and one[k]:
                bad = np.flatnonzero(~one[k:])
                j = t_s.size if bad.size == 0 else k + int(bad[0])
                self.steady_run(Z[k:j])
                k = j
                continue
            self.step(0.0 if k == 0 else float(t_s[k] - t_s[k - 1]), Z[k])
            k += 1

    def transitions(self, horizons_s: np.ndarray) -> np.ndarray:
        """T^m (H, d, d) for m = round(τ / Δ) slots of each horizon τ (s)."""
        return np.stack([np.linalg.matrix_power(self.T, int(round(h / self.dt))) for h in np.atleast_1d(horizons_s)])

    def output_transitions(self, rows: np.ndarray, horizons_s: np.ndarray) -> np.ndarray:
        """C[rows] T^m (H, k, d) for m = round(τ / Δ) slots of each horizon τ (s), by the companion recursion
        (no d × d power): the row block R_{m+1} = R_m[:, :p] T[:p] + (R_m shifted one block)."""
        h = np.atleast_1d(np.asarray(horizons_s, dtype=float))
        steps = np.rint(h / self.dt).astype(np.int64)
        p, d = self.p, self.n
        out = np.empty((h.size, p, d))
        R = self.C.copy()
        for i in np.flatnonzero(steps <= 0):
            out[i] = R
        for m in range(1, int(max(steps.max(), 0)) + 1):
            nxt = R[:, :p] @ self._Bsi
            nxt[:, :d - p] += R[:, p:]
            R = nxt
            for i in np.flatnonzero(steps == m):
                out[i] = R
        return out[:, rows]
