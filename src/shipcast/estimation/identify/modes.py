"""Identify a reduced-order stochastic state-space model of measured motions (no vessel model needed).

Model (continuous time, SI): a sum of ``m`` damped oscillator modes driven by ``q`` correlated white
noises, seen through free output rows, plus white measurement noise per sample::

    q̈_i + 2 ζ_i ω_i q̇_i + ω_i² q_i = b_i · w,      E[w wᵀ] = I δ(t − s)      (i = 1 … m)
    z_j(t_k) = μ_j + Σ_i (c_pos[j, i] q_i + c_vel[j, i] q̇_i) + v_j,  var v_j = R_j (per sample)

Every strictly proper stationary rational spectrum with distinct pole pairs and rank-one residues
is of this form; sway-roll-yaw of a ship in waves (one wave field through force and ship filters) is.

Fitting: maximum likelihood in the frequency domain (Whittle's approximation, asymptotically the
exact Gaussian likelihood) on the regularly sampled fitting window.  The model's spectrum is the
**exact** spectrum of the *sampled* process, S(θ) = C (e^{jθ} I − Φ)⁻¹ Qd (…)ᴴ Cᵀ + R with
Φ = e^{AΔ}, Qd = X − Φ X Φᵀ, evaluated in A's eigenbasis in closed form (no expm, no Lyapunov
solver: X̃_ij = −Q̃c_ij / (λ_i + λ̄_j)), so aliasing at 1 Hz sampling is modelled, and one likelihood
costs one small eigendecomposition plus O(F p n²) for F frequencies, whatever the record length.
Why not the time-domain Kalman likelihood: it costs O(N n²) per evaluation; for 30 min at 10 Hz the
Whittle sum is ~50× cheaper and L-BFGS needs hundreds of evaluations per order.
Lightly damped peaks need the raw periodogram's resolution, so bins below ``fine_band_rad_s`` are
used one by one and the noise-only band above is averaged in blocks (where S varies slowly).

Order selection: modes are added one at a time (each new mode starts at the frequency where the
data's smoothed periodogram most exceeds the current model's spectrum) and the order with the
smallest AIC (−2 ℓ + 2 k; ``criterion="bic"`` for −2 ℓ + k log N) is kept, k the identifiable parameters
(θ's size less the one scaling per mode that changes no spectrum: 9 a mode with three channels, not 10).  AIC is the default because
BIC under-fitted: on one of three 30-min logs of bench/bench_identified.py it kept one mode and sway
was predicted 10 % worse than by the true model at 2 s, against 2 % with AIC's four modes.  The fitting window must be regular: irregular or gappy time
stamps are resampled to the median step by linear interpolation (said in the model's ``notes``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt

from ...conventions import ShipcastError
from ...linear.statespace import StateSpace, van_loan

LOG = logging.getLogger(__name__)

__all__ = ["IdentificationError", "IdentifiedModel", "identify_modes", "whittle_nll", "regular_window"]


class IdentificationError(ShipcastError):
    """Data that cannot be identified from (too short, constant, all NaN): the message says which."""


@dataclass(frozen=True, eq=False)
class IdentifiedModel:
    """An identified model (see the module docstring).

    ``channels`` (p,); ``A`` (n, n) 1/s, ``G`` (n, 1 + q), ``C`` (p, n) with n = 2 + 2 m, states
    (s, ṡ, q_1, q̇_1, …); ``omega_rad_s`` (m,) rad/s and ``zeta`` (m,) of the modes and
    ``shaping_omega_rad_s``, ``shaping_zeta`` of the noise's shaping oscillator (for display);
    ``R`` (p,) per-sample measurement noise variance (SI²); ``mean`` (p,) SI; ``dt_fit_s`` the
    fitting grid's step (s); ``loglik`` the Whittle log-likelihood; ``n_params`` the identifiable parameters
    (``_Param.n_free``); ``n_samples``;
    ``bic`` (or AIC, by ``notes["criterion"]``); ``theta`` the fitted parameter vector; ``notes``.
    """

    channels: tuple[str, ...]
    A: np.ndarray
    G: np.ndarray
    C: np.ndarray
    omega_rad_s: np.ndarray
    zeta: np.ndarray
    shaping_omega_rad_s: float
    shaping_zeta: float
    R: np.ndarray
    mean: np.ndarray
    dt_fit_s: float
    loglik: float
    n_params: int
    n_samples: int
    bic: float
    theta: np.ndarray
    n_noises: int
    notes: Mapping[str, object] = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        return int(self.omega_rad_s.size)

    def statespace(self) -> StateSpace:
        """The model as a :class:`StateSpace` (W = I; outputs the channels without noise or mean)."""
        names = ["shaping", "shaping.vel"]
        for i in range(self.n_modes):
            names += [f"mode{i}", f"mode{i}.vel"]
        return StateSpace(A=self.A, G=self.G, W=np.eye(self.G.shape[1]), C=self.C, state_names=tuple(names),
                          output_names=self.channels, group="identified",
                          meta={"omega_rad_s": self.omega_rad_s.tolist(), "zeta": self.zeta.tolist(),
                                "shaping_omega_rad_s": self.shaping_omega_rad_s, "shaping_zeta": self.shaping_zeta})


# ----------------------------------------------------------------------------- the data side
def regular_window(t_s: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The fitting window on a regular grid: (Z (N, p) at the median step, dt (s), filled fraction).

    Samples off the grid (jitter, gaps) and NaN are linearly interpolated per channel; the filled
    fraction is the share of grid points farther than dt/100 from a finite sample.
    """
    t_s = np.asarray(t_s, dtype=float)
    z = np.asarray(z, dtype=float)
    if t_s.size < 16:
        raise IdentificationError(f"identified: the fitting window holds {t_s.size} samples; at least 16 are needed")
    dt = float(np.median(np.diff(t_s)))
    if not dt > 0:
        raise IdentificationError(f"identified: the fitting window's median time step is {dt!r} s")
    n = int(math.floor((t_s[-1] - t_s[0]) / dt + 1e-9)) + 1
    grid = t_s[0] + dt * np.arange(n)
    regular = n == t_s.size and np.allclose(grid, t_s, rtol=0, atol=dt * 1e-6) and np.all(np.isfinite(z))
    if regular:
        return z.copy(), dt, 0.0
    Z = np.empty((n, z.shape[1]))
    filled = np.zeros(n, dtype=bool)
    for j in range(z.shape[1]):
        ok = np.isfinite(z[:, j])
        if ok.sum() < 2:
            raise IdentificationError(f"identified: channel {j} has {int(ok.sum())} finite samples in the fitting window")
        Z[:, j] = np.interp(grid, t_s[ok], z[ok, j])
        idx = np.clip(np.searchsorted(t_s[ok], grid), 1, ok.sum() - 1)
        near = np.minimum(np.abs(t_s[ok][idx] - grid), np.abs(t_s[ok][idx - 1] - grid))
        filled |= near > dt / 100
    return Z, dt, float(filled.mean())


@dataclass(frozen=True, eq=False)
class _Spectrum:
    theta: np.ndarray  # (F,) rad/sample
    weight: np.ndarray  # (F,) bins represented
    I_sum: np.ndarray  # (F, p, p) summed periodogram
    n: int


def _periodogram(Z: np.ndarray, dt: float, fine_band_rad_s: float, max_points: int) -> _Spectrum:
    N, p = Z.shape
    D = np.fft.rfft(Z, axis=0)[1:(N - 1) // 2 + 1]  # positive frequencies, no DC, no Nyquist
    I = np.einsum("fi,fj->fij", D, D.conj()) / N
    theta = 2 * np.pi * np.arange(1, D.shape[0] + 1) / N
    n_fine = int(np.searchsorted(theta, fine_band_rad_s * dt))
    rest = theta.size - n_fine
    if rest <= 0:
        return _Spectrum(theta, np.ones(theta.size), I, N)
    blk = max(1, int(math.ceil(rest / max_points)))
    nb = rest // blk
    cut = n_fine + nb * blk
    th_b = theta[n_fine:cut].reshape(nb, blk).mean(axis=1)
    I_b = I[n_fine:cut].reshape(nb, blk, p, p).sum(axis=1)
    parts_t = [theta[:n_fine], th_b, theta[cut:]]
    parts_w = [np.ones(n_fine), np.full(nb, float(blk)), np.ones(theta.size - cut)]
    parts_I = [I[:n_fine], I_b, I[cut:]]
    return _Spectrum(np.concatenate(parts_t), np.concatenate(parts_w), np.concatenate(parts_I), N)


# ----------------------------------------------------------------------------- the model side
def _right(M: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """(F, a, b) @ (b, c) as one 2-D product (numpy's stacked matmul of small matrices is ~5x slower)."""
    F, a, b = M.shape
    return (M.reshape(F * a, b) @ Q).reshape(F, a, Q.shape[1])


def _hinv_logdet(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(S⁻¹ (F, p, p), log det S (F,)) of Hermitian positive-definite S; closed form (adjugate) for
    p ≤ 3, where LAPACK's per-matrix overhead dominates (3x faster for 1000 3x3 matrices); log det is
    NaN where S is not positive definite."""
    p = S.shape[1]
    if p == 1:
        d = S[:, 0, 0].real
        return (1.0 / d)[:, None, None] + 0j, np.log(np.where(d > 0, d, np.nan))
    if p == 2:
        a, b, c, e = S[:, 0, 0], S[:, 0, 1], S[:, 1, 0], S[:, 1, 1]
        det = (a * e - b * c).real
        adj = np.stack([np.stack([e, -b], -1), np.stack([-c, a], -1)], -2)
        ok = (det > 0) & (a.real > 0)
        return adj / det[:, None, None], np.log(np.where(ok, det, np.nan))
    if p == 3:
        s = S
        c00 = s[:, 1, 1] * s[:, 2, 2] - s[:, 1, 2] * s[:, 2, 1]
        c01 = s[:, 1, 2] * s[:, 2, 0] - s[:, 1, 0] * s[:, 2, 2]
        c02 = s[:, 1, 0] * s[:, 2, 1] - s[:, 1, 1] * s[:, 2, 0]
        c10 = s[:, 0, 2] * s[:, 2, 1] - s[:, 0, 1] * s[:, 2, 2]
        c11 = s[:, 0, 0] * s[:, 2, 2] - s[:, 0, 2] * s[:, 2, 0]
        c12 = s[:, 0, 1] * s[:, 2, 0] - s[:, 0, 0] * s[:, 2, 1]
        c20 = s[:, 0, 1] * s[:, 1, 2] - s[:, 0, 2] * s[:, 1, 1]
        c21 = s[:, 0, 2] * s[:, 1, 0] - s[:, 0, 0] * s[:, 1, 2]
        c22 = s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0]
        det = (s[:, 0, 0] * c00 + s[:, 0, 1] * c01 + s[:, 0, 2] * c02).real
        adj = np.stack([np.stack([c00, c10, c20], -1), np.stack([c01, c11, c21], -1),
                        np.stack([c02, c12, c22], -1)], -2)
        ok = (det > 0) & (s[:, 0, 0].real > 0) & (c22.real > 0)
        return adj / det[:, None, None], np.log(np.where(ok, det, np.nan))
    sign, logdet = np.linalg.slogdet(S)
    return np.linalg.inv(S), np.where(sign.real > 0, logdet.real, np.nan)


@dataclass
class _Eval:
    """One model's spectrum and the pieces its analytic gradient needs."""

    S: np.ndarray  # (F, p, p)
    M: np.ndarray  # (F, p, n) C (zI − Φ)⁻¹
    Qd: np.ndarray  # (n, n)
    V: np.ndarray | None  # eigenvectors of Φ (the fast path), else None
    Vi: np.ndarray | None
    r: np.ndarray | None  # (F, n) 1 / (z − μ)
    T: np.ndarray | None  # (F, n, n) (zI − Φ)⁻¹ (the general path)


def _model_eval(A, G, C, R, dt, theta) -> _Eval:
    """S(θ) (F, p, p) of the sampled process: S = C (zI − Φ)⁻¹ Qd (zI − Φ)⁻ᴴ Cᵀ + diag(R), z = e^{jθ}.

    Φ, Qd exact by Van Loan.  (zI − Φ)⁻¹ = V diag(1/(z − μ)) V⁻¹ in Φ's eigenbasis, O(F p n²) in all,
    where the eigenvectors are well conditioned; a batched inverse, O(F n³), where they are not
    (a mode and the shaping oscillator at nearly the same pole)."""
    Phi, Qd = van_loan(A, G @ G.T, dt)
    p, n = C.shape
    z = np.exp(1j * theta)
    mu, V = np.linalg.eig(Phi)
    if np.linalg.cond(V) < 1e6:
        Vi = np.linalg.inv(V)
        r = 1.0 / (z[:, None] - mu[None, :])
        M = _right((C @ V)[None, :, :] * r[:, None, :], Vi)
        T = None
    else:
        V = Vi = r = None
        T = np.linalg.inv(z[:, None, None] * np.eye(n)[None] - Phi[None])
        M = C[None] @ T
    S = np.einsum("fin,fjn->fij", _right(M, Qd), M.conj())
    S = 0.5 * (S + np.conj(np.transpose(S, (0, 2, 1))))
    S[:, np.arange(p), np.arange(p)] += R
    return _Eval(S, M, Qd, V, Vi, r, T)


def _model_spectrum(A, G, C, R, dt, theta) -> np.ndarray:
    return _model_eval(A, G, C, R, dt, theta).S


def whittle_nll(S: np.ndarray, spec: _Spectrum) -> float:
    """Σ_f w_f log det S_f + tr(S_f⁻¹ I_f): the negative Whittle log-likelihood, less its constant."""
    Si, logdet = _hinv_logdet(S)
    if np.isnan(logdet).any():
        return np.inf
    tr = np.einsum("fij,fji->", Si, spec.I_sum).real
    return float(np.sum(spec.weight * logdet) + tr)


def _nll_and_grad(ev: _Eval, spec: _Spectrum, A: np.ndarray, G: np.ndarray, dt: float):
    """(nll, ∂nll/∂C (p, n), ∂nll/∂G (n, q), ∂nll/∂R (p,), ∂nll/∂Φ (n, n), ∂nll/∂Qd (n, n)).

    dnll = Σ_f Re tr(Γ_f dS_f), Γ_f = w_f S_f⁻¹ − S_f⁻¹ I_f S_f⁻¹; S_f = M_f Qd M_fᴴ + R with
    M_f = C T_f; Qd = ∫₀^Δ e^{As} G Gᵀ e^{Aᵀs} ds is linear in G Gᵀ, its adjoint ∫₀^Δ e^{Aᵀs} Ψ e^{As} ds.
    Through Φ: dM_f = M_f dΦ T_f, so dnll = 2 Re tr(dΦ Ξ) + tr(Ψ dQd) with Ξ = Σ_f T_f Qd M_fᴴ Γ_f M_f
    (the A-dependent parameters' gradient then needs only dΦ, dQd: :func:`_a_gradient`).
    """
    Si, logdet = _hinv_logdet(ev.S)
    if np.isnan(logdet).any():
        return np.inf, None, None, None, None, None
    SiI = np.einsum("fij,fjk->fik", Si, spec.I_sum)
    nll = float(np.sum(spec.weight * logdet) + np.einsum("fii->", SiI).real)
    Gam = spec.weight[:, None, None] * Si - np.einsum("fij,fjk->fik", SiI, Si)
    dR = np.einsum("fjj->j", Gam).real
    F, p, n = ev.M.shape
    MHG = np.einsum("fin,fij->fnj", ev.M.conj(), Gam)  # M_fᴴ Γ_f (F, n, p)
    # dC: tr(Γ dC K), K_f = T_f Qd M_fᴴ  ->  ∂/∂C = 2 Re Σ_f (K_f Γ_f)ᵀ
    QMG = (ev.Qd @ MHG.transpose(1, 0, 2).reshape(n, F * p)).reshape(n, F, p)  # (n, F, p)
    if ev.T is None:
        VQ = (ev.Vi @ QMG.reshape(n, F * p)).reshape(n, F, p)
        RVQ = ev.r.T[:, :, None] * VQ  # (n, F, p): diag(r_f) V⁻¹ Qd M_fᴴ Γ_f
        dC = 2.0 * (ev.V @ RVQ.sum(axis=1)).real.T
        Xi = ev.V @ (RVQ.reshape(n, F * p) @ ev.M.reshape(F * p, n))
    else:
        dC = 2.0 * np.einsum("fnk,kfp->np", ev.T, QMG).real.T
        TQ = np.einsum("fnk,kfp->fnp", ev.T, QMG)
        Xi = TQ.transpose(1, 0, 2).reshape(n, F * p) @ ev.M.reshape(F * p, n)
    # Ψ = Σ_f M_fᴴ Γ_f M_f as one 2-D product over (f, i)
    GM = np.einsum("fij,fjm->fim", Gam, ev.M)
    Psi = (ev.M.conj().reshape(F * p, n).T @ GM.reshape(F * p, n)).real
    Psi = 0.5 * (Psi + Psi.T)
    Om = van_loan(A.T, Psi, dt)[1]
    dG = 2.0 * Om @ G
    return nll, dC, dG, dR, 2.0 * Xi.real.T, Psi


def _a_gradient(directions, A: np.ndarray, G: np.ndarray, dt: float, gPhi: np.ndarray, Psi: np.ndarray, *,
                cond_max: float = 1e6) -> np.ndarray:
    """∂nll/∂θ_a for the parameters that enter A (and G): Σ gΦ ⊙ dΦ + Σ Ψ ⊙ dQd per direction (dA, dG).

    (Φ, Qd) come from Van Loan's block exponential of M = [[−A, G Gᵀ], [0, Aᵀ]] Δ, so their derivatives are
    blocks of its Fréchet derivative L(M, dM) along dM = [[−dA, dG Gᵀ + G dGᵀ], [0, dAᵀ]] Δ.  Where M's
    eigenvectors U are well conditioned, L = U ((U⁻¹ dM U) ∘ D) U⁻¹ with the divided differences
    D_ij = (e^{μ_i} − e^{μ_j}) / (μ_i − μ_j) (Daleckii–Krein), for all directions at once: two small batched
    products instead of one scipy ``expm_frechet`` per direction (~25x less, and that call was 40 % of a fit).
    Elsewhere (cond U ≥ ``cond_max``: a mode on the shaping pole) scipy's ``expm_frechet``.  Exact either way, where the forward
    differences this replaces (step 1e-6) had an error of ~ε|nll|/h and cost one likelihood per parameter.
    """
    n = A.shape[0]
    Mb = np.zeros((2 * n, 2 * n))
    Mb[:n, :n] = -A * dt
    Mb[:n, n:] = (G @ G.T) * dt
    Mb[n:, n:] = A.T * dt
    K = len(directions)
    dM = np.zeros((K, 2 * n, 2 * n))
    for k, (dA, dG) in enumerate(directions):
        dM[k, :n, :n] = -dA * dt
        dM[k, :n, n:] = (dG @ G.T + G @ dG.T) * dt
        dM[k, n:, n:] = dA.T * dt
    E = sla.expm(Mb)
    Phi, E12 = E[n:, n:].T, E[:n, n:]
    mu, U = np.linalg.eig(Mb)
    if np.linalg.cond(U) < cond_max:
        Ui = np.linalg.inv(U)
        diff = mu[:, None] - mu[None, :]
        small = np.abs(diff) < 1e-8
        safe = np.where(small, 1.0, diff)
        # e^{μ_j} expm1(μ_i − μ_j) / (μ_i − μ_j), its limit e^{μ_j}(1 + δ/2) where the two coincide
        D = np.exp(mu)[None, :] * np.where(small, 1.0 + 0.5 * diff, np.expm1(diff) / safe)
        L = U[None] @ ((Ui[None] @ dM @ U[None]) * D[None]) @ Ui[None]
        if np.isrealobj(Mb):
            L = L.real
    else:
        L = np.stack([sla.expm_frechet(Mb, dM[k], compute_expm=False, check_finite=False) for k in range(K)])
    dPhi = np.transpose(L[:, n:, n:], (0, 2, 1))
    dQd = dPhi @ E12 + Phi[None] @ L[:, :n, n:]  # Qd = Φ E12 (symmetric; Ψ is, so no symmetrising needed)
    return np.einsum("ij,kij->k", gPhi, dPhi) + np.einsum("ij,kij->k", Psi, dQd)


class _Param:
    """θ ↔ (A, G, C, R), scaled so every entry is O(1).

    θ = [log ω (m), log ζ (m), κ (m), log ω_s, log ζ_s | C/scale (p × n) | b̂ (m × q) | log R/scale² (p)];
    the first 3 m + 2 enter A (and G's scales; :meth:`directions`), the rest enter C, G and R linearly.
    Shaping: s̈ + 2 ζ_s ω_s ṡ + ω_s² s = g_s w₀ with g_s = 2 √(ζ_s ω_s³) (unit variance s).
    Mode i: q̈_i + 2 ζ_i ω_i q̇_i + ω_i² q_i = κ_i ω_i² s + g_i b̂_i · w, g_i = 2 √(ζ_i ω_i³).
    """

    def __init__(self, m: int, p: int, q: int, scale: np.ndarray):
        self.m, self.p, self.q, self.scale = m, p, q, scale
        self.n = 2 + 2 * m
        self.n_a = 3 * m + 2
        self.sizes = (m, m, m, 1, 1, p * self.n, m * q, p)

    @property
    def size(self) -> int:
        return sum(self.sizes)

    @property
    def n_free(self) -> int:
        """The identifiable parameters: θ's size less its invariant directions, which change no spectrum
        (one scaling per mode: κ_i, b̂_i up by α and mode i's output columns down by α; and the q(q − 1)/2
        rotations of the q white noises).  The information criteria count these, not θ's size."""
        return self.size - self.m - self.q * (self.q - 1) // 2

    def split(self, th):
        o = np.cumsum((0,) + self.sizes)
        return [th[o[k]:o[k + 1]] for k in range(len(self.sizes))]

    def unpack(self, th):
        m, p, q, n = self.m, self.p, self.q, self.n
        lw, lz, kap, lws, lzs, c, bh, lr = self.split(th)
        omega, zeta, ws, zs = np.exp(lw), np.exp(lz), float(np.exp(lws[0])), float(np.exp(lzs[0]))
        A = np.zeros((n, n))
        G = np.zeros((n, 1 + q))
        A[0, 1] = 1.0
        A[1, 0] = -ws ** 2
        A[1, 1] = -2.0 * zs * ws
        G[1, 0] = 2.0 * math.sqrt(zs * ws ** 3)
        i0 = 2 + 2 * np.arange(m)
        A[i0, i0 + 1] = 1.0
        A[i0 + 1, i0] = -omega ** 2
        A[i0 + 1, i0 + 1] = -2.0 * zeta * omega
        A[i0 + 1, 0] = kap * omega ** 2
        gi = 2.0 * np.sqrt(zeta * omega ** 3)
        G[i0 + 1, 1:] = gi[:, None] * bh.reshape(m, q)
        C = self.scale[:, None] * c.reshape(p, n)
        R = self.scale ** 2 * np.exp(lr)
        return A, G, C, R

    def directions(self, th) -> list[tuple[np.ndarray, np.ndarray]]:
        """(∂A/∂θ_k (n, n), ∂G/∂θ_k (n, 1 + q)) for the 3 m + 2 parameters that enter A, in θ's order."""
        m, q, n = self.m, self.q, self.n
        lw, lz, kap, lws, lzs, c, bh, lr = self.split(th)
        omega, zeta, ws, zs = np.exp(lw), np.exp(lz), float(np.exp(lws[0])), float(np.exp(lzs[0]))
        bh = bh.reshape(m, q)
        gi = 2.0 * np.sqrt(zeta * omega ** 3)
        gs = 2.0 * math.sqrt(zs * ws ** 3)
        out = []

        def blank():
            return np.zeros((n, n)), np.zeros((n, 1 + q))

        for i in range(m):  # log ω_i
            r, c0 = 3 + 2 * i, 2 + 2 * i
            dA, dG = blank()
            dA[r, c0], dA[r, r], dA[r, 0] = -2.0 * omega[i] ** 2, -2.0 * zeta[i] * omega[i], 2.0 * kap[i] * omega[i] ** 2
            dG[r, 1:] = 1.5 * gi[i] * bh[i]
            out.append((dA, dG))
        for i in range(m):  # log ζ_i
            r = 3 + 2 * i
            dA, dG = blank()
            dA[r, r] = -2.0 * zeta[i] * omega[i]
            dG[r, 1:] = 0.5 * gi[i] * bh[i]
            out.append((dA, dG))
        for i in range(m):  # κ_i
            dA, dG = blank()
            dA[3 + 2 * i, 0] = omega[i] ** 2
            out.append((dA, dG))
        dA, dG = blank()  # log ω_s
        dA[1, 0], dA[1, 1], dG[1, 0] = -2.0 * ws ** 2, -2.0 * zs * ws, 1.5 * gs
        out.append((dA, dG))
        dA, dG = blank()  # log ζ_s
        dA[1, 1], dG[1, 0] = -2.0 * zs * ws, 0.5 * gs
        out.append((dA, dG))
        return out

    def modes(self, th):
        lw, lz, kap, lws, lzs = self.split(th)[:5]
        return np.exp(lw), np.exp(lz), float(np.exp(lws[0])), float(np.exp(lzs[0]))

    def grad(self, th, dC, dG, dR, R):
        m = self.m
        o = np.cumsum((0,) + self.sizes)
        g = np.zeros_like(th)
        g[o[5]:o[6]] = (dC * self.scale[:, None]).ravel()
        omega, zeta = np.exp(self.split(th)[0]), np.exp(self.split(th)[1])
        gi = 2.0 * np.sqrt(zeta * omega ** 3)
        i0 = 2 + 2 * np.arange(m)
        g[o[6]:o[7]] = (dG[i0 + 1, 1:] * gi[:, None]).ravel()
        g[o[7]:o[8]] = dR * R
        return g

    def bounds(self, N: int, dt: float):
        m = self.m
        lo_w, hi_w = math.log(2 * np.pi / (N * dt)), math.log(0.95 * np.pi / dt)
        bz = (math.log(1e-3), math.log(3.0))
        b = [(lo_w, hi_w)] * m + [bz] * m + [(-50.0, 50.0)] * m + [(lo_w, hi_w), bz]
        b += [(None, None)] * (self.p * self.n + m * self.q) + [(math.log(1e-8), math.log(4.0))] * self.p
        return b


def _objective(th: np.ndarray, par: "_Param", spec: _Spectrum, dt: float) -> tuple[float, np.ndarray]:
    """(negative Whittle log-likelihood, its exact gradient in θ); (1e300, 0) where θ is not admissible."""
    A, G, C, R = par.unpack(th)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return 1e300, np.zeros_like(th)
    with np.errstate(all="ignore"):
        ev = _model_eval(A, G, C, R, dt, spec.theta)
        nll, dC, dG, dR, gPhi, Psi = _nll_and_grad(ev, spec, A, G, dt)
    if not np.isfinite(nll):
        return 1e300, np.zeros_like(th)
    g = par.grad(th, dC, dG, dR, R)
    g[:par.n_a] = _a_gradient(par.directions(th), A, G, dt, gPhi, Psi)
    return nll, g


def _fit_order(spec: _Spectrum, dt: float, start, par: _Param, bounds, maxiter: int):
    """L-BFGS on θ with the exact gradient (analytic in C, the noise inputs and R; through the Fréchet
    derivative of Van Loan's exponential in the 3 m + 2 parameters of A)."""

    def fg(th):
        return _objective(th, par, spec, dt)

    lo = np.array([b[0] if b[0] is not None else -np.inf for b in bounds])
    hi = np.array([b[1] if b[1] is not None else np.inf for b in bounds])
    res = sopt.minimize(fg, np.clip(start, lo, hi), jac=True, method="L-BFGS-B", bounds=bounds,
                        options={"maxiter": maxiter, "maxfun": 3 * maxiter})
    LOG.debug("identified: %d modes: %d iterations, %d evaluations, %s", par.m, res.nit, res.nfev, res.message)
    return res.x, float(res.fun)


def _new_mode_starts(w_rad: np.ndarray, ratio: np.ndarray, n_starts: int) -> list[tuple[float, float]]:
    """(ω rad/s, ζ) starts for a new mode: the frequency where the data most exceed the model, lightly damped
    (ζ 0.05: a missed resonance), then broad (ζ 0.25: a missed band, as a wave-force band seen by a
    low-SNR channel) at that frequency and at the next local maxima of ``ratio`` at least 15 % away."""
    order = np.argsort(ratio)[::-1]
    first = float(w_rad[order[0]])
    out = [(first, 0.05)]
    peaks = [first]
    is_max = np.r_[False, (ratio[1:-1] >= ratio[:-2]) & (ratio[1:-1] >= ratio[2:]), False]
    for i in order:
        if len(out) >= n_starts:
            break
        w = float(w_rad[i])
        if w == first and (first, 0.25) not in out:
            out.append((first, 0.25))
        elif is_max[i] and np.isfinite(ratio[i]) and all(abs(w / pk - 1.0) > 0.15 for pk in peaks):
            peaks.append(w)
            out.append((w, 0.25))
    return out[:max(1, n_starts)]


def first_mode_start(w0: float, p: int, q: int) -> np.ndarray:
    """The one-mode fit's starting θ: the mode and the shaping oscillator at ``w0`` rad/s (ζ 0.1 and 0.3),
    each of the ``p`` channels seeing the mode's velocity with weight 0.5, ``q`` white inputs of 0.1 and
    log R = log 0.1 (in the scaled units of :class:`_Param`)."""
    return np.concatenate([[math.log(w0)], [math.log(0.1)], [1.0], [math.log(w0)], [math.log(0.3)],
                           np.hstack([np.zeros((p, 2)), np.full((p, 1), 0.5), np.zeros((p, 1))]).ravel(),
                           np.full(q, 0.1), np.full(p, math.log(0.1))])


def identify_modes(t_s: np.ndarray, z: np.ndarray, *, channels: Sequence[str], max_modes: int = 6,
                   n_noises: int | None = None, fine_band_rad_s: float = 3.0, max_points: int = 200,
                   maxiter: int = 400, criterion: str = "aic", min_modes: int = 1, n_starts: int = 1,
                   start: IdentifiedModel | None = None, grow: bool = False,
                   all_orders: dict | None = None) -> IdentifiedModel:
    """Identify the modal model from samples ``z`` (N, p) SI at times ``t_s`` (N,) s.

    ``max_modes``: the largest order tried (``criterion`` picks among 1 … max_modes; with ``start`` only the
    start's order is refitted, warm-started: the sliding-window refit); ``n_noises`` q, the independent noises driving the modes besides the shaped one (default 1);
    ``fine_band_rad_s`` (rad/s) below which periodogram bins are used one by one; ``max_points``
    the number of averaged frequency points above the fine band; ``maxiter`` L-BFGS iterations per order;
    ``n_starts`` the starts tried for each new mode, the best likelihood kept (:func:`_new_mode_starts`);
    ``grow`` (with ``start``): also try one mode more than the start's, kept where ``criterion`` prefers it;
    ``all_orders``: a dict that receives {order: model} of every order fitted (for a held-out choice).
    """
    channels = tuple(channels)
    Z, dt, filled = regular_window(t_s, z)
    N, p = Z.shape
    if len(channels) != p:
        raise IdentificationError(f"identified: {len(channels)} channel names for {p} columns")
    mean = Z.mean(axis=0)
    Z = Z - mean
    scale = Z.std(axis=0)
    if np.any(scale <= 0):
        bad = [channels[j] for j in np.flatnonzero(scale <= 0)]
        raise IdentificationError(f"identified: channel(s) {bad} are constant in the fitting window")
    q = 1 if n_noises is None else int(n_noises)
    spec = _periodogram(Z, dt, fine_band_rad_s, max_points)
    nyq = math.pi / dt
    # smoothed, channel-normalised periodogram trace for placing new modes (rad/s grid)
    w_rad = spec.theta / dt
    diag_data = np.einsum("fjj->fj", spec.I_sum).real / spec.weight[:, None]
    diag_data = np.stack([np.convolve(diag_data[:, j], np.ones(9) / 9, mode="same") for j in range(p)], axis=1)

    if criterion not in ("bic", "aic"):
        raise IdentificationError(f"identified: criterion must be 'bic' or 'aic', got {criterion!r}")

    def finish(par, th, nll, notes):
        A, G, C, R = par.unpack(th)
        omega, zeta, ws, zs = par.modes(th)
        k = par.n_free
        return IdentifiedModel(channels=channels, A=A, G=G, C=C, omega_rad_s=omega, zeta=zeta, shaping_omega_rad_s=ws,
                               shaping_zeta=zs, R=R, mean=mean, dt_fit_s=dt, loglik=-nll, n_params=k, n_samples=N,
                               bic=2 * nll + k * math.log(N * p), theta=th, n_noises=q,
                               notes={"filled_fraction": filled, "criterion": criterion, "scale": scale.tolist(),
                                      **notes})

    def grow_starts(prev: np.ndarray, m_prev: int) -> list[np.ndarray]:
        """θ starts for m_prev + 1 modes from the m_prev-mode fit ``prev``: its parameters and one new mode."""
        pp = _Param(m_prev, p, q, scale)
        A, G, C, R = pp.unpack(prev)
        S = _model_spectrum(A, G, C, R, dt, spec.theta)
        # the frequency where some channel's data most exceed the model (the log of the ratio,
        # weighted by the data's share of that channel's variance, so noise-only bins do not win)
        diag_model = np.einsum("fjj->fj", S).real
        share = diag_data / diag_data.sum(axis=0)
        ratio = (np.log(diag_data / diag_model) * share).max(axis=1)
        ratio[w_rad > 0.9 * nyq] = -np.inf
        lw, lz, kap, lws, lzs, c, bh, lr = pp.split(prev)
        c_new = np.hstack([c.reshape(p, pp.n), np.full((p, 1), 0.05), np.zeros((p, 1))])
        return [np.concatenate([lw, [math.log(w_new)], lz, [math.log(z_new)], kap, [0.1], lws, lzs, c_new.ravel(),
                                np.vstack([bh.reshape(m_prev, q), np.full((1, q), 0.1)]).ravel(), lr])
                for w_new, z_new in _new_mode_starts(w_rad, ratio, int(n_starts))]

    def value_of(par: _Param, nll: float) -> float:
        return 2 * nll + par.n_free * (math.log(N * p) if criterion == "bic" else 2.0)

    if start is not None:
        if start.channels != channels or start.n_noises != q:
            raise IdentificationError(f"identified: refit channels {channels} differ from the model's {start.channels}")
        par = _Param(start.n_modes, p, q, scale)
        th0 = start.theta.copy()
        # the start was scaled by its own window's std: rescale C and R to this window's
        o = np.cumsum((0,) + par.sizes)
        old_scale = np.asarray(start.notes["scale"])
        th0[o[5]:o[6]] = (th0[o[5]:o[6]].reshape(p, par.n) * (old_scale / scale)[:, None]).ravel()
        th0[o[7]:o[8]] += 2 * np.log(old_scale / scale)
        th, nll = _fit_order(spec, dt, th0, par, par.bounds(N, dt), maxiter)
        crit = {par.m: value_of(par, nll)}
        if grow and par.m < int(max_modes):
            # one mode more, started from this fit; kept where the criterion prefers it (a longer window holds
            # the information for a mode that the first one did not)
            up = _Param(par.m + 1, p, q, scale)
            for th1 in grow_starts(th, par.m):
                th_u, nll_u = _fit_order(spec, dt, th1, up, up.bounds(N, dt), maxiter)
                crit[up.m] = min(crit.get(up.m, np.inf), value_of(up, nll_u))
                if value_of(up, nll_u) < value_of(par, nll):
                    par, th, nll = up, th_u, nll_u
            LOG.info("identified: refit at %d mode(s) (%s by order: %s)", par.m, criterion, crit)
        return finish(par, th, nll, {"orders_tried": sorted(crit), "criterion_by_order": crit})

    best = None
    crit: dict[int, float] = {}
    prev = None
    worse = 0
    for m in range(1, int(max_modes) + 1):
        par = _Param(m, p, q, scale)
        if prev is None:
            w0 = float(w_rad[int(np.argmax((diag_data / scale ** 2).sum(axis=1)))])
            th0 = first_mode_start(w0, p, q)
        th, nll = None, np.inf
        for th0 in ([th0] if prev is None else grow_starts(prev, m - 1)):
            th_k, nll_k = _fit_order(spec, dt, th0, par, par.bounds(N, dt), maxiter)
            if nll_k < nll:
                th, nll = th_k, nll_k
        value = value_of(par, nll)
        crit[m] = value
        LOG.info("identified: %d mode(s): -loglik %.6g, %s %.6g", m, nll, criterion, value)
        prev = th
        if all_orders is not None:
            all_orders[m] = finish(par, th, nll, {"orders_tried": [m], "criterion_by_order": {m: value}})
        if m < min_modes:
            continue
        if best is None or value < best[2]:
            best, worse = (m, th, value, nll), 0
        else:
            worse += 1
            if worse >= 2:
                break
    m, th, _, nll = best
    return finish(_Param(m, p, q, scale), th, nll, {"orders_tried": sorted(crit), "criterion_by_order": crit})
