"""How well can an identified model predict?  Exact prediction error of a (wrong) model's steady Kalman
predictor on the true system, and the Cramér–Rao spread of that error for a maximum-likelihood fit.

Exact error (no simulation).  The true system, sampled every Δ s: x_k = Φ x_{k−1} + w, z_k = C x_k + v
(Φ = e^{AΔ}, Qd by Van Loan, R per sample).  A model (A_m, Qc_m, C_m, R_m, mean μ_m) runs its own steady
Kalman filter on those samples, x̂_k = F x̂_{k−1} + K (z_k − μ_m) with F = (I − K C_m) Φ_m, and predicts
ŷ(t_k + τ) = C_m e^{A_m τ} x̂_k + μ_m.  With X the true stationary covariance, the cross covariance
Σ_mx = E[x̂ xᵀ] and Σ_mm = E[x̂ x̂ᵀ] solve the Stein equations

    Σ_mx = F Σ_mx Φᵀ + K C X,
    Σ_mm = F Σ_mm Fᵀ + F Σ_mx Φᵀ Cᵀ Kᵀ + K C Φ Σ_xm Fᵀ + K (C X Cᵀ + R) Kᵀ,

and the error of the noise-free motion y = C x at t + τ has E[e eᵀ] = C X Cᵀ − C e^{Aτ} Σ_xm e^{A_mᵀτ} C_mᵀ
− (…)ᵀ + C_m e^{A_m τ} Σ_mm e^{A_mᵀτ} C_mᵀ, plus b bᵀ for a mean error δ = μ_m − μ (b = δ + C_m e^{A_m τ} β,
β = −(I − F)⁻¹ K δ).  The joint Lyapunov equation of (x, x̂) is never formed: X comes from the true model's
own (balanced) solver and the rest are equations in the model's few states.  With the true model as the
model this is the optimal predictor's C (X − e^{Aτ}(X − P)e^{Aᵀτ}) Cᵀ (report eq 80b), tested.

Cramér–Rao spread.  The Whittle log-likelihood of :mod:`shipcast.estimation.identify` at the parameters θ
has Fisher information J_ab = Σ_f w_f Re tr(S⁻¹ ∂_a S S⁻¹ ∂_b S) for a record of N samples (the sum over its
Fourier bins, ∝ N).  At the pseudo-true θ* (the model class fitted to the true sampled spectrum) a
maximum-likelihood fit is asymptotically θ̂ ~ N(θ*, H⁻¹ K H⁻¹): H the Hessian of the expected negative
log-likelihood, K the score's covariance under the true spectrum (both = J when the class holds the truth).
The model is invariant to one scaling per mode (its input gains κ_i, b̂_i up by α, its output columns down by
α), so J is singular along those m directions: they are projected out, and a draw along them would change
no prediction.  :func:`ratio_draws` draws θ̂ and evaluates each draw's exact error as a ratio to the true
model's optimal predictor's: the distribution of the prediction-error ratio a 30-min (or any) record
allows an asymptotically efficient estimator of this class.  :func:`local_excess_bound` is its mean to second
order, f(θ*) + ½ tr(∇²f V): with V = J⁻¹ the Cramér–Rao bound carried to the prediction error.

Finite record.  Where the record is short for the weakly determined directions the Gaussian limit overstates
the spread: :func:`bootstrap_fits` refits the class to random periodograms with the asymptotic law
(:func:`periodogram_draw`), the finite-record law of the local maximum-likelihood fit.

Why hand-written and not a library: no library gives the exact steady predictor error of a mismatched model
(scipy's Riccati, Lyapunov and expm solve each equation), or the Whittle information of this model.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt

from ...conventions import ShipcastError
from ...linear.statespace import StateSpace, van_loan
from ..kalman.core import joseph_covariance
from . import modes as _id

LOG = logging.getLogger(__name__)

__all__ = ["BoundError", "SampledSystem", "predictor_mse", "optimal_predictor_mse", "WhittleInformation",
           "whittle_information", "pseudo_true", "ratio_draws", "frequency_grid", "expected_spectrum",
           "sample_mean_covariance", "periodogram_draw", "bootstrap_fits", "ratios_of",
           "local_excess_bound"]


class BoundError(ShipcastError):
    """Inputs the bound cannot be computed for (unstable system, mismatched channels): the message says which."""


@dataclass(frozen=True, eq=False)
class SampledSystem:
    """A stationary linear system seen through noisy samples.

    ``A`` (n, n) 1/s (stable), ``G`` (n, r) with the continuous noise intensity Qc = G Gᵀ, ``C`` (p, n) the
    noise-free outputs (SI), ``R`` (p,) the per-sample sensor-noise variance (SI²), ``mean`` (p,) SI,
    ``X`` (n, n) the stationary covariance (computed when not given).
    """

    A: np.ndarray
    G: np.ndarray
    C: np.ndarray
    R: np.ndarray
    mean: np.ndarray | None = None
    X: np.ndarray | None = None

    def __post_init__(self):
        if np.max(np.linalg.eigvals(self.A).real) >= 0:
            raise BoundError(f"bound: the system is not stable (max Re pole {np.max(np.linalg.eigvals(self.A).real):.3g} 1/s)")
        if self.C.shape[1] != self.A.shape[0] or np.shape(self.R) != (self.C.shape[0],):
            raise BoundError(f"bound: C {self.C.shape} and R {np.shape(self.R)} do not fit A {self.A.shape}")
        if self.mean is None:
            object.__setattr__(self, "mean", np.zeros(self.C.shape[0]))
        if self.X is None:
            X = sla.solve_continuous_lyapunov(self.A, -self.G @ self.G.T)
            object.__setattr__(self, "X", 0.5 * (X + X.T))

    @property
    def Qc(self) -> np.ndarray:
        return self.G @ self.G.T

    @classmethod
    def from_statespace(cls, model: StateSpace, *, measured, V, dt_s: float) -> "SampledSystem":
        """A :class:`StateSpace` measured at ``measured`` with continuous noise intensity ``V`` {name: SI²·s}:
        R = V / Δ per sample, X from the model's own balanced Lyapunov solver."""
        idx = [model.output_index(c) for c in measured]
        return cls(A=model.A, G=model.G @ np.linalg.cholesky(model.W), C=model.C[idx],
                   R=np.array([V[c] / dt_s for c in measured], dtype=float), X=model.stationary_covariance())

    @classmethod
    def from_identified(cls, model: "_id.IdentifiedModel") -> "SampledSystem":
        return cls(A=model.A, G=model.G, C=model.C, R=np.asarray(model.R, dtype=float), mean=model.mean)


def _steady_filter(sys: SampledSystem, dt_s: float):
    """(Φ, K (n, p), P_post) of the system's steady discrete Kalman filter (posterior form)."""
    Phi, Qd = van_loan(sys.A, sys.Qc, dt_s)
    Rm = np.diag(sys.R)
    P = sla.solve_discrete_are(Phi.T, sys.C.T, 0.5 * (Qd + Qd.T), Rm)
    S = sys.C @ P @ sys.C.T + Rm
    K = sla.solve(S, sys.C @ P, assume_a="pos").T
    P_post = joseph_covariance(P, K, sys.C, Rm)
    return Phi, K, 0.5 * (P_post + P_post.T)


def _stein(F: np.ndarray, B: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Y solving Y = F Y Bᵀ + Q, (m, n), by its Kronecker form (m n ≤ a few hundred unknowns here)."""
    m, n = Q.shape
    M = np.eye(m * n) - np.kron(F, B)  # row-major vec: vec(F Y Bᵀ) = (F ⊗ B) vec(Y)
    return np.linalg.solve(M, Q.reshape(-1)).reshape(m, n)


def predictor_mse(truth: SampledSystem, model: SampledSystem, *, dt_s: float, horizons_s) -> np.ndarray:
    """E[(y(t + τ) − ŷ(t + τ))²] (H, p) SI² of ``model``'s steady Kalman predictor run on ``truth``'s samples
    every ``dt_s`` s, for the noise-free outputs at ``horizons_s`` (H,) s, the mean error included (module
    docstring).  The channels are the rows of C of both, in the same order."""
    if model.C.shape[0] != truth.C.shape[0]:
        raise BoundError(f"bound: the model has {model.C.shape[0]} channels, the truth {truth.C.shape[0]}")
    tau = np.asarray(horizons_s, dtype=float).reshape(-1)
    Phi_m, K, _ = _steady_filter(model, dt_s)
    Phi = sla.expm(truth.A * dt_s)
    F = (np.eye(Phi_m.shape[0]) - K @ model.C) @ Phi_m
    C, X, Cm = truth.C, truth.X, model.C
    Smx = _stein(F, Phi, K @ C @ X)
    T = F @ Smx @ Phi.T @ C.T @ K.T
    Smm = sla.solve_discrete_lyapunov(F, T + T.T + K @ (C @ X @ C.T + np.diag(truth.R)) @ K.T)
    delta = model.mean - truth.mean
    beta = -np.linalg.solve(np.eye(F.shape[0]) - F, K @ delta)
    out = np.empty((tau.size, C.shape[0]))
    cxc = np.einsum("kn,nm,km->k", C, X, C)
    for h, t in enumerate(tau):
        Et, Em = sla.expm(truth.A * t), sla.expm(model.A * t)
        CE, CmE = C @ Et, Cm @ Em
        cross = np.einsum("kn,nm,km->k", CmE, Smx, CE)
        out[h] = cxc - 2.0 * cross + np.einsum("kn,nm,km->k", CmE, Smm, CmE) + (delta + CmE @ beta) ** 2
    return out


def optimal_predictor_mse(truth: SampledSystem, *, dt_s: float, horizons_s) -> np.ndarray:
    """The true model's own steady predictor: diag C (X − e^{Aτ}(X − P_post)e^{Aᵀτ}) Cᵀ (H, p) SI² (eq 80b)."""
    _, _, P = _steady_filter(truth, dt_s)
    tau = np.asarray(horizons_s, dtype=float).reshape(-1)
    out = np.empty((tau.size, truth.C.shape[0]))
    for h, t in enumerate(tau):
        CE = truth.C @ sla.expm(truth.A * t)
        out[h] = np.einsum("kn,nm,km->k", truth.C, truth.X, truth.C) - np.einsum("kn,nm,km->k", CE, truth.X - P, CE)
    return out


# ----------------------------------------------------------------------------- the Fisher information
def frequency_grid(n_samples: int, n_channels: int, dt_s: float, *, fine_band_rad_s: float = 3.0,
                   max_points: int = 200) -> "_id._Spectrum":
    """The frequency bins (and their weights) :func:`identify_modes` uses for a record of ``n_samples``
    samples every ``dt_s`` s; the periodogram part is zero (fill it with :func:`expected_spectrum`)."""
    return _id._periodogram(np.zeros((int(n_samples), int(n_channels))), float(dt_s), fine_band_rad_s, max_points)


def expected_spectrum(truth: SampledSystem, grid: "_id._Spectrum", dt_s: float) -> "_id._Spectrum":
    """``grid`` with its summed periodogram replaced by its infinite-record expectation: weight × S_true."""
    S = _id._model_spectrum(truth.A, truth.G, truth.C, truth.R, dt_s, grid.theta)
    return _id._Spectrum(grid.theta, grid.weight, S * grid.weight[:, None, None], grid.n)


@dataclass(frozen=True, eq=False)
class WhittleInformation:
    """The Whittle likelihood's curvature at θ (size k) for one record of ``n_samples`` samples.

    ``J`` (k, k) the Fisher information Σ_f w_f Re tr(S⁻¹ S_a S⁻¹ S_b); ``H`` (k, k) the Hessian of the expected
    negative log-likelihood under the true spectrum; ``K`` (k, k) the score's covariance under it; ``null``
    (k, m) the orthonormal invariant directions (one scaling per mode), ``basis`` (k, k − m) their complement;
    ``cov`` (k, k) the asymptotic covariance H⁻¹ K H⁻¹ of θ̂ on that complement (zero along ``null``), ``cov_cr``
    the Cramér–Rao bound J⁻¹ there; both for ``n_samples`` (:meth:`cov_for` rescales).
    """

    J: np.ndarray
    H: np.ndarray
    K: np.ndarray
    null: np.ndarray
    basis: np.ndarray
    cov: np.ndarray
    cov_cr: np.ndarray
    n_samples: int

    def cov_for(self, n_samples: int, *, cramer_rao: bool = False) -> np.ndarray:
        """The covariance for a record of ``n_samples`` samples (asymptotically ∝ 1/N): the MLE's sandwich, or
        with ``cramer_rao`` the inverse Fisher information J⁻¹ on the identifiable directions."""
        return (self.cov_cr if cramer_rao else self.cov) * (self.n_samples / float(n_samples))


def _null_directions(par: "_id._Param", th: np.ndarray) -> np.ndarray:
    """(k, m) the tangents of the per-mode scaling (κ_i, b̂_i, c_i) → (α κ_i, α b̂_i, c_i / α) at α = 1."""
    o = np.cumsum((0,) + par.sizes)
    lw, lz, kap, lws, lzs, c, bh, lr = par.split(th)
    c = c.reshape(par.p, par.n)
    bh = bh.reshape(par.m, par.q)
    D = np.zeros((th.size, par.m))
    for i in range(par.m):
        D[o[2] + i, i] = kap[i]
        dc = np.zeros_like(c)
        dc[:, 2 + 2 * i:4 + 2 * i] = -c[:, 2 + 2 * i:4 + 2 * i]
        D[o[5]:o[6], i] = dc.ravel()
        db = np.zeros_like(bh)
        db[i] = bh[i]
        D[o[6]:o[7], i] = db.ravel()
    return np.linalg.qr(D)[0]


def _expected_hessian(par: "_id._Param", th: np.ndarray, *, dt_s: float, spec_true: "_id._Spectrum",
                      step: float = 1e-5) -> np.ndarray:
    """(k, k) Hessian of the negative Whittle log-likelihood on ``spec_true``, by central differences of its
    exact gradient (error O(step²): the gradient is analytic, θ's entries O(1))."""
    k = th.size
    gH = np.empty((k, k))
    for a in range(k):
        e = np.zeros(k)
        e[a] = step
        gH[a] = (_id._objective(th + e, par, spec_true, dt_s)[1] - _id._objective(th - e, par, spec_true, dt_s)[1]) / (2 * step)
    return 0.5 * (gH + gH.T)


def pseudo_true(par: "_id._Param", th0: np.ndarray, *, dt_s: float, spec_true: "_id._Spectrum", n_samples: int,
                rounds: int = 6, maxiter: int = 5000) -> tuple[np.ndarray, float]:
    """(θ*, its negative expected log-likelihood): a local minimum of the Whittle likelihood on the expected
    periodogram ``spec_true``, from ``th0`` (e.g. a fit of :func:`identify_modes`' own tolerance).

    L-BFGS to f's rounding (ftol 1e-15: a fit's default tolerance stops ~0.3 nats short on the long, flat
    ridges of the weakly determined modes), then the Hessian off the invariant directions: where it has a
    negative eigenvalue (a saddle), a step of 0.2 along that eigenvector to the lower side and L-BFGS again."""
    bounds = par.bounds(n_samples, dt_s)
    th = np.asarray(th0, dtype=float)
    for _ in range(int(rounds)):
        res = sopt.minimize(lambda t: _id._objective(t, par, spec_true, dt_s), th, jac=True, method="L-BFGS-B",
                            bounds=bounds, options={"maxiter": maxiter, "maxfun": 3 * maxiter, "ftol": 1e-15,
                                                    "gtol": 1e-10})
        th = res.x
        basis = sla.null_space(_null_directions(par, th).T)
        ev, U = np.linalg.eigh(basis.T @ _expected_hessian(par, th, dt_s=dt_s, spec_true=spec_true) @ basis)
        LOG.info("pseudo-true: -E[loglik] %.6f, |grad| %.2g, smallest Hessian eigenvalue %.3g", res.fun,
                 np.abs(res.jac).max(), ev[0])
        if ev[0] > 0:
            return th, float(res.fun)
        v = basis @ U[:, 0]
        th = min((th + 0.2 * v, th - 0.2 * v), key=lambda t: _id._objective(t, par, spec_true, dt_s)[0])
    raise BoundError(f"bound: no local minimum of the expected likelihood found in {rounds} rounds (a saddle remains)")


def whittle_information(par: "_id._Param", th: np.ndarray, *, dt_s: float, spec_true: "_id._Spectrum",
                        step: float = 1e-5) -> WhittleInformation:
    """:class:`WhittleInformation` of the model ``par``, θ = ``th`` on the bins of ``spec_true`` (its
    I_sum the expected periodogram, :func:`expected_spectrum`).

    ∂S/∂θ by central differences of the exact sampled spectrum (error O(step²) relative, with θ's entries
    O(1) by construction); H by central differences of the exact analytic gradient of the Whittle
    likelihood (:func:`shipcast.estimation.identify._objective`)."""
    k = th.size
    w = spec_true.weight
    S_true = spec_true.I_sum / w[:, None, None]
    A, G, C, R = par.unpack(th)
    S0 = _id._model_spectrum(A, G, C, R, dt_s, spec_true.theta)
    Si = np.linalg.inv(S0)
    dS = np.empty((k,) + S0.shape, dtype=complex)
    for a in range(k):
        e = np.zeros(k)
        e[a] = step
        Sp = _id._model_spectrum(*par.unpack(th + e), dt_s, spec_true.theta)
        Sm = _id._model_spectrum(*par.unpack(th - e), dt_s, spec_true.theta)
        dS[a] = (Sp - Sm) / (2 * step)
    Hm = _expected_hessian(par, th, dt_s=dt_s, spec_true=spec_true, step=step)
    L = np.einsum("fij,afjk->afik", Si, dS)  # S⁻¹ ∂_a S
    J = np.einsum("f,afij,bfji->ab", w, L, L).real
    LT = np.einsum("afij,fjk->afik", L, np.einsum("fij,fjk->fik", Si, S_true))  # S⁻¹ ∂_a S S⁻¹ S_true
    Ks = np.einsum("f,afij,bfji->ab", w, LT, LT).real
    J, Ks = 0.5 * (J + J.T), 0.5 * (Ks + Ks.T)
    null = _null_directions(par, th)
    basis = sla.null_space(null.T)
    Hb = basis.T @ Hm @ basis
    Hi = np.linalg.inv(Hb)
    cov_b = Hi @ (basis.T @ Ks @ basis) @ Hi
    ev = np.linalg.eigvalsh(Hb)
    if ev.min() <= 0:
        raise BoundError(f"bound: the expected likelihood's Hessian is not positive definite off the invariant "
                         f"directions (smallest eigenvalue {ev.min():.3g}): θ is not a local optimum")
    LOG.info("whittle information: %d parameters, %d invariant; Hessian eigenvalues %.3g … %.3g",
             k, null.shape[1], ev.min(), ev.max())
    cov_cr = basis @ np.linalg.inv(basis.T @ J @ basis) @ basis.T
    return WhittleInformation(J=J, H=Hm, K=Ks, null=null, basis=basis, cov=0.5 * (basis @ (cov_b + cov_b.T) @ basis.T),
                              cov_cr=0.5 * (cov_cr + cov_cr.T), n_samples=int(spec_true.n))


def ratio_draws(truth: SampledSystem, par: "_id._Param", th_star: np.ndarray, cov: np.ndarray, *, dt_s: float,
                horizons_s, n_draws: int, rng: np.random.Generator, mean_cov: np.ndarray | None = None) -> np.ndarray:
    """(n_draws, H, p) RMS prediction-error ratios √(MSE(θ̂) / MSE_opt) for θ̂ ~ N(``th_star``, ``cov``) and,
    with ``mean_cov`` (p, p) SI², the model's mean ~ N(true mean, mean_cov); each draw's MSE exact
    (:func:`predictor_mse`), against :func:`optimal_predictor_mse`."""
    if not isinstance(rng, np.random.Generator):
        raise BoundError(f"bound: rng must be a numpy.random.Generator, got {type(rng).__name__}")
    ev, U = np.linalg.eigh(0.5 * (cov + cov.T))
    thetas = th_star + rng.standard_normal((int(n_draws), th_star.size)) @ (U * np.sqrt(np.maximum(ev, 0.0))).T
    means = None
    if mean_cov is not None:
        means = truth.mean + rng.standard_normal((int(n_draws), mean_cov.shape[0])) @ np.linalg.cholesky(mean_cov).T
    return ratios_of(truth, par, thetas, dt_s=dt_s, horizons_s=horizons_s, means=means)


def sample_mean_covariance(truth: SampledSystem, *, dt_s: float, n_samples: int) -> np.ndarray:
    """(p, p) SI² the asymptotic covariance of the sample mean of ``n_samples`` samples: S(0) / N, S(0) the
    sampled spectrum at zero frequency (the sum of the autocovariances, sensor noise included)."""
    S0 = _id._model_spectrum(truth.A, truth.G, truth.C, truth.R, dt_s, np.zeros(1))[0].real
    return 0.5 * (S0 + S0.T) / float(n_samples)


def periodogram_draw(spec_true: "_id._Spectrum", rng: np.random.Generator) -> "_id._Spectrum":
    """One random periodogram with the asymptotic law of a record's: bin f's summed periodogram is
    Σ_{k ≤ w_f} d_k d_kᴴ with independent d_k ~ CN(0, S_f) (complex Wishart, w_f the bins it sums), S_f =
    ``spec_true``'s expected spectrum.  Leakage between bins is not modelled (it is O(1/N) where S is smooth;
    bench/identified_structure.py --leaky-oracle measures its effect on the fit)."""
    if not isinstance(rng, np.random.Generator):
        raise BoundError(f"bound: rng must be a numpy.random.Generator, got {type(rng).__name__}")
    w = spec_true.weight.astype(int)
    S = spec_true.I_sum / spec_true.weight[:, None, None]
    L = np.linalg.cholesky(S)
    F, p = S.shape[:2]
    kmax = int(w.max())
    e = (rng.standard_normal((F, kmax, p)) + 1j * rng.standard_normal((F, kmax, p))) / np.sqrt(2.0)
    e *= (np.arange(kmax)[None, :] < w[:, None])[:, :, None]
    d = np.einsum("fij,fkj->fki", L, e)
    I_sum = np.einsum("fki,fkj->fij", d, d.conj())
    return _id._Spectrum(spec_true.theta, spec_true.weight, I_sum, spec_true.n)


def bootstrap_fits(par: "_id._Param", th_star: np.ndarray, *, dt_s: float, spec_true: "_id._Spectrum",
                   n_fits: int, rng: np.random.Generator, maxiter: int = 400) -> np.ndarray:
    """(n_fits, k) maximum-likelihood fits (L-BFGS of :func:`identify_modes`, warm-started at ``th_star``)
    to :func:`periodogram_draw` periodograms: the finite-record law of the local Whittle MLE, where the
    Gaussian N(θ*, H⁻¹ K H⁻¹) is only its large-record limit."""
    out = np.empty((int(n_fits), th_star.size))
    bounds = par.bounds(spec_true.n, dt_s)
    for b in range(int(n_fits)):
        out[b] = _id._fit_order(periodogram_draw(spec_true, rng), dt_s, th_star, par, bounds, maxiter)[0]
    return out


def ratios_of(truth: SampledSystem, par: "_id._Param", thetas: np.ndarray, *, dt_s: float, horizons_s,
              means: np.ndarray | None = None) -> np.ndarray:
    """(len(thetas), H, p) the exact RMS prediction-error ratios of the models ``par.unpack(θ)`` (mean
    ``means[i]`` (p,) SI, default the true mean) to the true model's optimal predictor; inf for a model whose
    Riccati equation has no stabilising solution (logged)."""
    opt = optimal_predictor_mse(truth, dt_s=dt_s, horizons_s=horizons_s)
    out = np.empty((len(thetas),) + opt.shape)
    failed = 0
    for d, th in enumerate(thetas):
        A, G, C, R = par.unpack(th)
        mean = truth.mean if means is None else means[d]
        try:
            out[d] = np.sqrt(predictor_mse(truth, SampledSystem(A=A, G=G, C=C, R=R, mean=mean), dt_s=dt_s,
                                           horizons_s=horizons_s) / opt)
        except np.linalg.LinAlgError:  # no steady filter (a pole on the unit circle to working precision)
            out[d] = np.inf
            failed += 1
    if failed:
        LOG.warning("bound: %d of %d models have no steady Kalman filter; their ratio is counted as inf",
                    failed, len(thetas))
    return out


def local_excess_bound(truth: SampledSystem, par: "_id._Param", th_star: np.ndarray, cov: np.ndarray, *,
                       dt_s: float, horizons_s, mean_cov: np.ndarray | None = None, step: float = 1e-3) -> np.ndarray:
    """(H, p) E[MSE(θ̂)] / MSE_opt to second order for θ̂ − θ* of covariance ``cov`` (and the mean's error of
    covariance ``mean_cov``): f(θ*) + ½ tr(∇²f · cov) + E[bias²] / MSE_opt with f = MSE / MSE_opt.

    With ``cov`` the inverse Fisher information (the Cramér–Rao bound), this is the least mean excess any
    locally unbiased estimator of the class can have asymptotically: tr(∇²f V) is monotone in V where ∇²f
    is positive semi-definite, as it is at θ* ≈ the truth (f's minimum; the curvatures are returned
    unclipped, so a negative one would show).  tr(∇²f V) = Σ_i λ_i u_iᵀ ∇²f u_i over V's eigenpairs, each a
    central second difference of the exact MSE along u_i (step in θ's O(1) units: error O(step²)).
    The mean enters linearly, its bias² exactly: Σ_c bias²(δ = L_c) for mean_cov = L Lᵀ."""
    opt = optimal_predictor_mse(truth, dt_s=dt_s, horizons_s=horizons_s)

    def f(th, mean=None):
        A, G, C, R = par.unpack(th)
        m = SampledSystem(A=A, G=G, C=C, R=R, mean=truth.mean if mean is None else mean)
        return predictor_mse(truth, m, dt_s=dt_s, horizons_s=horizons_s) / opt

    f0 = f(th_star)
    ev, U = np.linalg.eigh(0.5 * (cov + cov.T))
    out = f0.copy()
    negative = np.zeros_like(f0)
    for lam, u in zip(ev, U.T):
        if lam <= 1e-14 * ev.max():
            continue
        curv = (f(th_star + step * u) + f(th_star - step * u) - 2.0 * f0) / step ** 2
        out += 0.5 * lam * curv
        negative += 0.5 * lam * np.minimum(curv, 0.0)
    if np.any(negative < -0.01 * np.abs(out - f0)):
        LOG.warning("bound: the exact error has negative curvature along well-spread directions (%.3g of the "
                    "excess): the second-order expansion does not hold over this covariance",
                    float((negative / np.where(out != f0, np.abs(out - f0), 1.0)).min()))
    if mean_cov is not None:
        for col in np.linalg.cholesky(mean_cov).T:
            out += f(th_star, truth.mean + col) - f0
    return out
