"""Windowed maximum-likelihood fit of the sea state (ωm, |φ|, Hs) to measured motions (Whittle).

The report's models are parametric in the sea: for a design point θ = (ωm, φ) the measured outputs
are y = C x with x driven by one white noise whose intensity is ∝ Hs².  The spectral density matrix
(two-sided, per rad/s) of the measurements z = y + v is then

    S(ω; θ, s) = s · u(ω; θ) u(ω; θ)ᴴ + Σ_d q_d t_d(ω) t_d(ω)ᴴ + N,      s = Hs²,

with u = C (iω − A)⁻¹ G √(W₁/2π) the unit-Hs response, t_d the response to an optional model-error
force noise in DOF d (intensity q_d, see :func:`model_error_inputs`) and N = Rd·Δt/2π the
measurement noise.  Whittle's approximation of the Gaussian log-likelihood of a record of length T is

    ℓ = −Σ_j [log det S(ω_j) + tr(S(ω_j)⁻¹ I_j)],   ω_j = 2πj/T,

with I_j = d_j d_jᴴ the (tapered) periodogram.  Without the model-error term S − N is rank one, so by
the matrix-determinant lemma and Sherman–Morrison ℓ depends on θ and s only through two scalars per
frequency, a_j = uᴴN⁻¹u and b_j = |uᴴN⁻¹d_j|²:

    ℓ(θ, s) = −Σ_j [log(1 + s a_j) − s b_j / (1 + s a_j)] + const,

so Hs is profiled out by a vectorised Newton iteration and a whole lattice of (ωm, φ) models costs a
few dot products per frequency (:func:`profile_hs`).

**The taper's spectral window.**  The expected tapered periodogram is not S(ω_j) but S smoothed by the
taper's spectral window K (E[d dᴴ] = ∫ K(ω_j − ω) S(ω) dω, :meth:`FrequencyBins.kernel`).  The roll
resonance (half-power width ~0.02 rad/s) is as narrow as the Hann main lobe of a 600-s window, so
comparing the periodogram with the unsmoothed S biases the fit and makes a spurious model-error term
look significant (log-likelihood ratios of 160 on model-consistent records, 17 with a 1200-s window).
So the fit compares with M_j = Σ_l κ_jl u(ω_l) u(ω_l)ᴴ on a 4× finer grid: S − N is then of rank ≤ p,
and the same two-scalar form holds per eigen-direction of N^{-1/2} M N^{-1/2} (λ_ji, and b_ji the
projections of the data), so the cost stays a few dot products per frequency and model.  Why Whittle and not a bank of Kalman filters
(MMAE): the bank needs one filter step per model per sample (100+ models × 16 states), the Whittle
likelihood one FFT per refit and O(models × frequencies) per evaluation, for the same asymptotic
efficiency (Whittle's estimator is asymptotically the exact ML estimator for a stationary Gaussian
record).  Mirror symmetry: the lateral forces are ∝ sin φ, so −φ gives u → −u and the same S; the fit
estimates |φ| ∈ [0, π].

Pure numpy; SI and radians throughout.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import scipy.linalg as sla

from ....linear.statespace import StateSpace
from ...kalman import EstimationError

LOG = logging.getLogger(__name__)

__all__ = ["FrequencyBins", "periodogram", "unit_response", "profile_hs", "SeaLattice", "LatticeFit", "smear",
           "fit_scale_and_model_error", "profile_scale", "whittle_loglik", "model_error_inputs", "HANN_INFLATION",
           "low_frequency_density", "fit_low_frequency"]

#: variance inflation of a Hann-tapered periodogram (N Σw⁴ / (Σw²)², → 35/18 for large N): the
#: curvature of the tapered Whittle likelihood overstates the information by this factor
HANN_INFLATION = 35.0 / 18.0


@dataclass(frozen=True, eq=False)
class FrequencyBins:
    """The Fourier frequencies ω_j = 2πj/T (rad/s) of a window of ``n`` samples of ``dt`` s inside
    [``lo``, ``hi``] rad/s: ``index`` (J,) the FFT bins, ``omega`` (J,) rad/s; and ``fine`` (F,) rad/s, a
    grid ``oversample`` times finer reaching ``span`` bins of the shortest fitted record beyond the band
    (where the taper's spectral window is evaluated)."""

    n: int
    dt: float
    lo: float
    hi: float
    index: np.ndarray
    omega: np.ndarray
    fine: np.ndarray
    oversample: int
    min_samples: int
    span: float = 3.0

    @classmethod
    def make(cls, *, n: int, dt: float, lo: float, hi: float, min_samples: int | None = None,
             oversample: int = 3) -> "FrequencyBins":
        if n < 16:
            raise EstimationError(f"the fit window must hold at least 16 samples, got {n}")
        if not (0.0 < lo < hi):
            raise EstimationError(f"the fit band needs 0 < lo < hi rad/s, got lo={lo!r}, hi={hi!r}")
        w = 2.0 * math.pi * np.fft.rfftfreq(n, dt)
        idx = np.flatnonzero((w >= lo) & (w <= hi))
        if idx.size < 8:
            raise EstimationError(f"the fit band [{lo}, {hi}] rad/s holds only {idx.size} Fourier frequencies of a "
                                  f"{n * dt:g} s window; lengthen the window or widen the band")
        m_min = n if min_samples is None else max(16, min(int(min_samples), n))
        dw = 2.0 * math.pi / (n * dt)
        reach = 3.0 * dw * n / m_min
        step = dw / oversample
        k0 = int(math.floor((w[idx[0]] - reach) / step))
        k1 = int(math.ceil((w[idx[-1]] + reach) / step))
        fine = step * np.arange(max(k0, 1), k1 + 1)
        return cls(n=n, dt=dt, lo=lo, hi=hi, index=idx, omega=w[idx], fine=fine, oversample=oversample,
                   min_samples=m_min)

    def kernel(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        """The Hann spectral window of a record of ``m`` samples (zero-padded to ``n``) on the fine grid:
        (idx (J, L) fine-grid indices, κ (J, L) weights summing to 1 per bin), within ±3 bins of the
        record's own resolution 2π/(m Δt) of each ω_j.  K(δ) = Δt/(2πΣw²) |Σ_k w_k e^{−iδkΔt}|²."""
        m = int(min(max(m, self.min_samples), self.n))
        step = self.fine[1] - self.fine[0]
        L = int(math.ceil(self.span * 2.0 * math.pi / (m * self.dt) / step))
        off = np.arange(-L, L + 1)
        w = np.hanning(m + 2)[1:-1]
        delta = off * step
        K = np.abs(np.exp(-1j * np.outer(delta, np.arange(m) * self.dt)) @ w) ** 2  # (2L + 1,)
        j0 = np.rint((self.omega - self.fine[0]) / step).astype(int)
        idx = np.clip(j0[:, None] + off[None, :], 0, self.fine.size - 1)
        # ω_j on the fine grid exactly (ω_j is a multiple of the fine step); weights normalised per bin
        kap = np.broadcast_to(K / K.sum(), idx.shape).copy()
        return idx, kap


def periodogram(z: np.ndarray, bins: FrequencyBins) -> tuple[np.ndarray, float]:
    """Hann-tapered Fourier coefficients d_j (J, p) of ``z`` (m, p) at ``bins``, and the data fraction.

    ``z`` may be shorter than the window (``m <= bins.n``): it is tapered over its own length and
    zero-padded, so the bins stay those of the full window; the returned fraction m/n scales the
    likelihood (adjacent bins of a short record are correlated).  E[d dᴴ] ≈ S(ω_j), the two-sided
    spectral density per rad/s.
    """
    z = np.asarray(z, dtype=float)
    m = z.shape[0]
    if m > bins.n:
        z = z[-bins.n:]
        m = bins.n
    w = np.hanning(m + 2)[1:-1]
    zc = (z - z.mean(axis=0)) * w[:, None]
    F = np.fft.rfft(zc, n=bins.n, axis=0)[bins.index]
    F *= math.sqrt(bins.dt / (2.0 * math.pi * float(np.sum(w * w))))
    return F, m / bins.n


def unit_response(model: StateSpace, rows: np.ndarray, omega: np.ndarray, inputs: np.ndarray | None = None,
                  intensity: np.ndarray | None = None) -> np.ndarray:
    """Responses C (iω − A)⁻¹ B √(intensity/2π) of the measured rows: (J, p, q) complex.

    ``rows`` (p, n) output rows (calibration included); default B = G and intensity = diag(W).
    Through the complex Schur form A = Z T Zᴴ: (iω − T) y = Zᴴ B (T upper triangular) is solved by back-substitution for
    every frequency at once, n vector steps instead of a batched LU per frequency (5-10x faster at
    n = 16 and a thousand frequencies, measured), and as stable: the cascaded sea sections share a pole,
    so A is defective and a modal (eigenvector) form would be ill-conditioned, but a Schur basis is
    unitary.
    """
    A = model.A
    B = model.G if inputs is None else inputs
    wgt = np.diag(model.W) if intensity is None else np.asarray(intensity, dtype=float)
    T, Z = sla.schur(A, output="complex")
    Bt = Z.conj().T @ B  # (n, q)
    Ct = rows @ Z  # (p, n)
    n = A.shape[0]
    s = 1j * np.asarray(omega, dtype=float)
    Y = np.empty((s.size, n, B.shape[1]), dtype=complex)
    for i in range(n - 1, -1, -1):
        acc = Bt[i][None, :] + T[i, i + 1:] @ Y[:, i + 1:, :] if i < n - 1 else \
            np.broadcast_to(Bt[i][None, :], (s.size, B.shape[1]))
        Y[:, i, :] = acc / (s - T[i, i])[:, None]
    return (Ct @ Y) * np.sqrt(wgt / (2.0 * math.pi))[None, None, :]


def profile_hs(a: np.ndarray, b: np.ndarray, *, weight: float = 1.0, iters: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """ML s = Hs² (m²) and the profile log-likelihood for each model of a bank.

    ``a``, ``b`` (G, J): a_j = uᴴN⁻¹u, b_j = |uᴴN⁻¹d_j|² per model and frequency; ``weight`` scales ℓ
    (the data fraction over the taper inflation).  Newton on log s, vectorised over the bank, at most
    ``iters`` steps (fewer once every model's step is below 1e-13).
    Returns (s (G,), ℓ (G,)) with ℓ = −weight Σ_j [log(1 + s a_j) − s b_j/(1 + s a_j)].
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s = np.clip(np.sum(b - a, axis=1) / np.maximum(np.sum(a * a, axis=1), 1e-300), 1e-6, None)
    x = np.log(s)
    for _ in range(iters):
        s = np.exp(x)
        r = 1.0 + s[:, None] * a
        g = np.sum((b - a * r) / (r * r), axis=1)  # dℓ/ds
        h = np.sum((-a * a * r - 2.0 * a * (b - a * r)) / r**3, axis=1)  # d²ℓ/ds²
        gx, hx = s * g, s * g + s * s * h  # in log s
        step = np.clip(np.where(hx < 0, -gx / np.where(hx < 0, hx, -1.0), np.sign(gx)), -1.0, 1.0)
        x = x + step
        if np.max(np.abs(step)) < 1e-13:  # converged (Newton: the next steps are below round-off)
            break
    s = np.exp(x)
    r = 1.0 + s[:, None] * a
    ll = -weight * np.sum(np.log(r) - s[:, None] * b / r, axis=1)
    return s, ll


def model_error_inputs(model: StateSpace, dofs: Sequence[str]) -> np.ndarray:
    """Input matrix E (n, d) of a model-error force noise, one column per DOF.

    The noise enters where a force would: the DOF's velocity state ("<dof>.vel") when the model has
    one, else its integrated-force state ("force.int_<dof>", the report's sway-roll-yaw form, whose
    sway and yaw velocities are not states), else the position itself.
    """
    names = model.state_names
    E = np.zeros((model.n_states, len(dofs)))
    for j, d in enumerate(dofs):
        for cand in (f"{d}.vel", f"force.int_{d}", d):
            if cand in names:
                E[names.index(cand), j] = 1.0
                break
        else:
            raise EstimationError(f"model {model.group!r} has no state for a model-error force on {d!r}")
    return E


def smear(kernel: tuple[np.ndarray, np.ndarray], v: np.ndarray) -> np.ndarray:
    """M_j = Σ_l κ_jl v(ω_l) v(ω_l)ᴴ: (J, p, p) from fine-grid responses ``v`` (F, p); for ``v`` (F, p, r), the
    responses to r independent inputs, the sum over them (one product: the inputs join the kernel's axis)."""
    idx, kap = kernel
    if v.ndim == 3:
        V = np.swapaxes(v[idx] * np.sqrt(kap)[:, :, None, None], 2, 3)  # (J, L, r, p)
        V = V.reshape(V.shape[0], -1, V.shape[3])
    else:
        V = v[idx] * np.sqrt(kap)[:, :, None]  # (J, L, p); κ ≥ 0
    return np.swapaxes(V, 1, 2) @ V.conj()  # batched BLAS (a three-operand einsum is far slower)


def profile_scale(M: np.ndarray, Nd: np.ndarray, d: np.ndarray, *, weight: float) -> float:
    """Whittle ML of s = Hs² (m²) alone for S = N + s M: ``M`` (J, p, p) the smoothed unit-Hs spectrum,
    ``Nd`` (p,), ``d`` (K, J, p).  The same eigen-form as the lattice (:meth:`SeaLattice._eigen`): per
    bin the eigenvalues λ of N^{-1/2} M N^{-1/2} and the data's projections on their directions, then
    :func:`profile_hs`'s Newton iteration (to a step of 1e-13).  Equals
    ``fit_scale_and_model_error([M], …)[0][0]`` to that function's convergence tolerance (1e-7) at a
    fraction of its cost (one batched eigh against ~8 scoring steps on (J, p, p) matrices)."""
    isq = 1.0 / np.sqrt(np.asarray(Nd, dtype=float))
    lam, Q = np.linalg.eigh(M * np.outer(isq, isq)[None])
    W = Q * isq[None, :, None]
    proj = np.swapaxes(W.conj(), 1, 2) @ np.transpose(d, (1, 2, 0))  # (J, p_i, K)
    lam = np.maximum(lam, 0.0).reshape(1, -1)
    b = lam * np.mean(proj.real ** 2 + proj.imag ** 2, axis=2).reshape(1, -1)
    s, _ = profile_hs(lam, b, weight=weight, iters=40)
    return float(s[0])


def fit_scale_and_model_error(M: list[np.ndarray], Nd: np.ndarray, d: np.ndarray, *, weight: float, s0: float,
                              iters: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Whittle ML of θ = (s = Hs², q_1 … q_r) ≥ 0 for S = N + Σ_a θ_a M_a.

    ``M`` [(J, p, p)]: the smoothed unit-Hs spectrum first, then one per model-error input at unit
    intensity; ``Nd`` (p,) noise density; ``d`` (K, J, p) Fourier coefficients of K segments.  Fisher
    scoring on components normalised to equal signal-to-noise (q spans many decades otherwise), with
    θ ≥ 0 enforced by projection.  Returns (θ, the Fisher information of θ).
    """
    Ms = np.stack(M)  # (A, J, p, p)
    A = Ms.shape[0]
    c = np.real(np.einsum("ajpp->a", Ms / Nd[None, None, :, None])) / Ms.shape[1]
    c = np.where(c > 0, c, 1.0)
    Mn = Ms / c[:, None, None, None]
    theta = np.concatenate([[max(s0, 1e-8) * c[0]], np.zeros(A - 1)])
    lower = np.concatenate([[1e-12 * theta[0]], np.zeros(A - 1)])
    N = np.diag(Nd)
    I_avg = _averaged_periodogram(d)
    Fi = np.zeros((A, A))
    # tr(X Y) = Σ X ⊙ Yᵀ: contractions over (j, p, q) as dot products of flattened arrays
    MnT = np.ascontiguousarray(np.swapaxes(Mn, 2, 3)).reshape(A, -1)
    Mflat = Mn.reshape(A, -1)
    J, p = Mn.shape[1], Mn.shape[2]
    Mcat = np.ascontiguousarray(Mn.transpose(1, 2, 0, 3)).reshape(J, p, A * p)  # [M_1 … M_A] per bin
    for _ in range(iters):
        S = N[None] + (theta @ Mflat).reshape(Mn.shape[1:])
        Si = _inv_small(S)
        SiM = (Si @ Mcat).reshape(J, p, A, p)  # S⁻¹ M_a, one batched product for every a
        R = _sandwich(Si, I_avg)  # ∂ℓ/∂S (per bin, up to the weight)
        grad = weight * np.real(MnT @ R.reshape(-1))
        X = SiM.transpose(2, 0, 1, 3).reshape(A, -1)
        Y = SiM.transpose(2, 0, 3, 1).reshape(A, -1)
        Fi = weight * np.real(X @ Y.T)  # tr(S⁻¹M_a S⁻¹M_b)
        try:
            step = np.linalg.solve(Fi + 1e-12 * np.trace(Fi) * np.eye(A), grad)
        except np.linalg.LinAlgError:
            break
        new = np.maximum(theta + step, lower)
        new[0] = np.clip(new[0], theta[0] / 3.0, theta[0] * 3.0)  # s moves by at most 3x per iteration
        done = np.all(np.abs(new - theta) <= 1e-7 * (np.abs(theta) + 1e-9 * theta[0]))
        theta = new
        if done:
            break
    return theta / c, Fi * np.outer(c, c)


def _inv_small(S: np.ndarray) -> np.ndarray:
    """Inverses of a stack (J, p, p) of small matrices.  p ≤ 3 by the adjugate: numpy's batched
    inverse costs ~100 µs for 267 complex 3×3 (LAPACK set-up per matrix), the adjugate ~35 µs
    (measured); the matrices here are spectral densities with the noise floor N > 0 on the diagonal,
    well conditioned.  Larger p: np.linalg.inv."""
    p = S.shape[-1]
    if p == 1:
        return 1.0 / S
    if p == 2:
        a, b, c, d = S[..., 0, 0], S[..., 0, 1], S[..., 1, 0], S[..., 1, 1]
        out = np.empty_like(S)
        out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = d, -b, -c, a
        return out / (a * d - b * c)[..., None, None]
    if p != 3:
        return np.linalg.inv(S)
    a, b, c = S[..., 0, 0], S[..., 0, 1], S[..., 0, 2]
    d, e, f = S[..., 1, 0], S[..., 1, 1], S[..., 1, 2]
    g, h, i = S[..., 2, 0], S[..., 2, 1], S[..., 2, 2]
    out = np.empty_like(S)
    out[..., 0, 0], out[..., 1, 0], out[..., 2, 0] = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * out[..., 0, 0] + b * out[..., 1, 0] + c * out[..., 2, 0]
    out[..., 0, 1], out[..., 1, 1], out[..., 2, 1] = c * h - b * i, a * i - c * g, b * g - a * h
    out[..., 0, 2], out[..., 1, 2], out[..., 2, 2] = b * f - c * e, c * d - a * f, a * e - b * d
    return out / det[..., None, None]


def _sandwich(Si: np.ndarray, I: np.ndarray) -> np.ndarray:
    """S⁻¹ I S⁻¹ − S⁻¹ (J, p, p), the Whittle gradient's kernel, as p broadcast products per factor
    (numpy's batched matmul of tiny matrices: 120 µs at J = 267, p = 3; this: ~65 µs, measured)."""
    def mm(x, y):
        out = x[..., :, 0, None] * y[..., None, 0, :]
        for q in range(1, x.shape[-1]):
            out += x[..., :, q, None] * y[..., None, q, :]
        return out
    return mm(mm(Si, I), Si) - Si


def _averaged_periodogram(d: np.ndarray) -> np.ndarray:
    """Ī_j = mean over segments of d_j d_jᴴ: (J, p, p) from ``d`` (K, J, p)."""
    dj = np.swapaxes(d, 0, 1)  # (J, K, p)
    return (np.swapaxes(dj, 1, 2) @ dj.conj()) / d.shape[0]


def whittle_loglik(M: list[np.ndarray], theta: np.ndarray, Nd: np.ndarray, d: np.ndarray, *, weight: float) -> float:
    """ℓ = −weight Σ_j [log det S_j + tr(S_j⁻¹ Ī_j)] for S = N + Σ_a θ_a M_a (``d`` (K, J, p))."""
    Ms = np.stack(M)
    S = np.diag(Nd)[None] + (np.asarray(theta, dtype=float) @ Ms.reshape(Ms.shape[0], -1)).reshape(Ms.shape[1:])
    I_avg = _averaged_periodogram(d)
    _, logdet = np.linalg.slogdet(S)
    tr = np.real((np.linalg.inv(S) * np.swapaxes(I_avg, 1, 2)).sum(axis=(1, 2)))
    return float(-weight * np.sum(logdet + tr))


@dataclass(frozen=True)
class LatticeFit:
    """One lattice search: the best node (i_wm, i_phi), its s = Hs², the sub-node refined (ωm, |φ|)
    (rad/s, rad), the profile log-likelihood there, and how many models the search evaluated."""

    i_wm: int
    i_phi: int
    s: float
    wm: float
    phi: float
    loglik: float
    n_evaluated: int


def hill_climb(ev, cache: dict, best: tuple[int, int], max_steps: int) -> tuple[int, int]:
    """Climb a lattice's log-likelihood from node ``best``: evaluate its 8 neighbours (``ev(nodes)`` fills
    ``cache[node] = (s, loglik)`` for the nodes it accepts) and move to the best, at most ``max_steps`` times,
    until no neighbour is better.  Returns the node reached."""
    for _ in range(max_steps):
        i, k = best
        nb = [(i + a, k + b) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)]
        ev(nb)
        nxt = max((n for n in nb + [best] if n in cache), key=lambda n: cache[n][1])
        if nxt == best:
            break
        best = nxt
    return best


class SeaLattice:
    """A lattice of unit-Hs design models over (ωm, |φ|), built lazily and cached.

    ``build(wm, phi) -> StateSpace`` builds the filter model at Hs = 1 m; ``rows(model)`` gives the
    measured rows (p, n).  ``wm_nodes`` (rad/s, geometric) and ``phi_nodes`` (rad) are the lattice;
    ``coarse_step`` = (every k-th ωm node, every l-th φ node) is the global search's sub-lattice.
    """

    def __init__(self, *, build: Callable[[float, float], StateSpace], rows: Callable[[StateSpace], np.ndarray],
                 bins: FrequencyBins, noise_density: np.ndarray, wm_nodes: np.ndarray, phi_nodes: np.ndarray,
                 coarse_step: tuple[int, int] = (4, 3)):
        self._build = build
        self._rows = rows
        self.bins = bins
        self.Nd = np.asarray(noise_density, dtype=float)
        self._isq = 1.0 / np.sqrt(self.Nd)
        self.wm_nodes = np.asarray(wm_nodes, dtype=float)
        self.phi_nodes = np.asarray(phi_nodes, dtype=float)
        self.coarse_step = coarse_step
        self._u: dict[tuple[int, int], np.ndarray] = {}
        self._eig: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._M: dict[tuple[int, int, int], np.ndarray] = {}
        self._kernels: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.m = bins.n  # the record length (samples) the likelihood is for: set before each search
        self.keep_lengths = 1  # record lengths whose smoothed spectra stay cached (set_record_length)
        self._lengths = [self.m]
        self.n_built = 0

    def set_record_length(self, m: int) -> None:
        """The record length (samples, ≤ the window) the next likelihoods are for: it sets the taper's
        spectral window.  The smoothed spectra of the ``keep_lengths`` most recently used lengths are
        kept (the window and the short change test's record alternate at every refit); older lengths'
        are dropped (the first fits, before a whole window of data exists, use shorter records)."""
        m = int(min(max(m, self.bins.min_samples), self.bins.n))
        if m != self.m:
            self._lengths = [x for x in self._lengths if x != m] + [m]
            keep = set(self._lengths[-self.keep_lengths:])
            self._lengths = [x for x in self._lengths if x in keep]
            self._M = {k: v for k, v in self._M.items() if k[2] in keep}
            self._eig = {k: v for k, v in self._eig.items() if k[2] in keep}
            self._kernels = {k: v for k, v in self._kernels.items() if k in keep}
            self.m = m

    def kernel(self, m: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        m = self.m if m is None else m
        k = self._kernels.get(m)
        if k is None:
            k = self._kernels[m] = self.bins.kernel(m)
        return k

    def response(self, i: int, k: int) -> np.ndarray:
        """u (F, p, r) of node (i, k) on the fine grid, one column per wave input (r = 1 for a long-crested
        model, the directions of a short-crested one), built on first use."""
        key = (i, k)
        u = self._u.get(key)
        if u is None:
            model = self._build(float(self.wm_nodes[i]), float(self.phi_nodes[k]))
            u = unit_response(model, self._rows(model), self.bins.fine)
            self._u[key] = u
            self.n_built += 1
        return u

    def spectrum(self, i: int, k: int) -> np.ndarray:
        """The smoothed unit-Hs spectrum M (J, p, p) of node (i, k) for the current record length (the wave
        inputs' sum: they are independent)."""
        key = (i, k, self.m)
        M = self._M.get(key)
        if M is None:
            M = self._M[key] = smear(self.kernel(), self.response(i, k))
        return M

    def _eigen(self, i: int, k: int) -> tuple[np.ndarray, np.ndarray]:
        key = (i, k, self.m)
        e = self._eig.get(key)
        if e is None:
            A = self.spectrum(i, k) * np.outer(self._isq, self._isq)[None]
            lam, Q = np.linalg.eigh(A)
            # data projections |w_jiᴴ d_j|² on the unit eigen-directions, w_ji = N^{-1/2} q_ji
            e = self._eig[key] = (np.maximum(lam, 0.0).reshape(-1), Q * self._isq[None, :, None])
        return e

    def _evaluate(self, nodes: list[tuple[int, int]], d: np.ndarray, weight: float) -> tuple[np.ndarray, np.ndarray]:
        ev = [self._eigen(i, k) for i, k in nodes]
        a = np.stack([e[0] for e in ev])  # (G, J·p)
        W = np.stack([e[1] for e in ev])  # (G, J, p, p): columns w_ji
        # projections w_jiᴴ d_kj: (G, J, p_i, K) by batched matmul, then the mean of |·|² over segments
        proj = np.swapaxes(W.conj(), 2, 3) @ np.transpose(d, (1, 2, 0))[None]
        b = np.mean(proj.real ** 2 + proj.imag ** 2, axis=3)  # (G, J, p)
        # the rank-one form's b = |uᴴN⁻¹d|² is λ times the projection on the unit eigen-direction
        return profile_hs(a, a * b.reshape(len(nodes), -1), weight=weight)

    def loglik_at(self, i: int, k: int, s: float, d: np.ndarray, weight: float) -> float:
        """ℓ at node (i, k) with s = Hs² fixed (the change test compares two fits on one window)."""
        lam, W = self._eigen(i, k)
        proj = np.swapaxes(W.conj(), 1, 2) @ np.transpose(d, (1, 2, 0))  # (J, p_i, K)
        b = lam * np.mean(proj.real ** 2 + proj.imag ** 2, axis=2).reshape(-1)
        r = 1.0 + s * lam
        return float(-weight * np.sum(np.log(r) - s * b / r))

    def search(self, d: np.ndarray, *, weight: float, start: tuple[int, int] | None = None,
               global_search: bool = True, max_steps: int = 60) -> LatticeFit:
        """Maximise the profile likelihood: the coarse sub-lattice (if ``global_search``), then hill-climb
        on the full lattice from the better of its best node and ``start``, then a parabola per axis.

        ``d`` (K, J, p): the Fourier coefficients of K segments (their periodograms are averaged);
        ``weight`` the number of independent segments over the taper inflation."""
        nI, nK = self.wm_nodes.size, self.phi_nodes.size
        cache: dict[tuple[int, int], tuple[float, float]] = {}

        def ev(nodes):
            new = [n for n in nodes if n not in cache and 0 <= n[0] < nI and 0 <= n[1] < nK]
            if new:
                s, ll = self._evaluate(new, d, weight)
                for n, si, li in zip(new, s, ll):
                    cache[n] = (float(si), float(li))

        cand = []
        if global_search:
            ci, ck = self.coarse_step
            cand += [(i, k) for i in range(ci // 2, nI, ci) for k in range(ck // 2, nK, ck)]
        if start is not None:
            cand.append(start)
        ev(cand)
        best = hill_climb(ev, cache, max(cache, key=lambda n: cache[n][1]), max_steps)
        i, k = best
        ev([(i - 1, k), (i + 1, k), (i, k - 1), (i, k + 1)])

        def vertex(lm, l0, lp):
            den = lm - 2.0 * l0 + lp
            return 0.0 if den >= 0 else float(np.clip(0.5 * (lm - lp) / den, -0.5, 0.5))

        lw = np.log(self.wm_nodes)
        off_i = vertex(cache[(i - 1, k)][1], cache[best][1], cache[(i + 1, k)][1]) \
            if (i - 1, k) in cache and (i + 1, k) in cache else 0.0
        off_k = vertex(cache[(i, k - 1)][1], cache[best][1], cache[(i, k + 1)][1]) \
            if (i, k - 1) in cache and (i, k + 1) in cache else 0.0
        wm = float(np.exp(np.interp(i + off_i, np.arange(nI), lw)))
        phi = float(np.interp(k + off_k, np.arange(nK), self.phi_nodes))
        return LatticeFit(i_wm=i, i_phi=k, s=cache[best][0], wm=wm, phi=phi, loglik=cache[best][1],
                          n_evaluated=len(cache))

    def heading_interval(self, d: np.ndarray, *, weight: float, i: int, k: int, drop: float = 1.92) -> tuple[float, float]:
        """The profile likelihood-ratio interval of |φ| (rad) around the best node (i, k).

        Walks the φ nodes outwards from ``k``; at each it maximises ℓ over ωm by following the ridge
        (ωm and φ trade off through the encounter frequency) from the previous step's ωm node, and stops
        where ℓ falls ``drop`` (1.92 = χ²₁ 95 %/2) below the best.  Returns the (lower, upper) node
        headings inside; a lower end at a φ = 0 node (or an upper at π) means that head (following)
        seas cannot be excluded."""
        nI, nK = self.wm_nodes.size, self.phi_nodes.size
        memo: dict[tuple[int, int], float] = {}

        def ll(ii, kk):
            if (ii, kk) not in memo:
                memo[(ii, kk)] = float(self._evaluate([(ii, kk)], d, weight)[1][0])
            return memo[(ii, kk)]

        def ridge(ii, kk):
            best_i = ii
            for step in (-1, 1):
                j = ii + step
                while 0 <= j < nI and ll(j, kk) > ll(best_i, kk):
                    best_i = j
                    j += step
            return best_i, ll(best_i, kk)

        best = ll(i, k)
        lo, ii = k, i
        while lo > 0:
            ii, v = ridge(ii, lo - 1)
            if v < best - drop:
                break
            lo -= 1
        hi, ii = k, i
        while hi < nK - 1:
            ii, v = ridge(ii, hi + 1)
            if v < best - drop:
                break
            hi += 1
        return float(self.phi_nodes[lo]), float(self.phi_nodes[hi])

    def refine(self, i: int, k: int, d: np.ndarray, *, weight: float, s0: float,
               iters: int = 6) -> tuple[float, float, float, np.ndarray]:
        """Off-lattice ML of (ωm, φ, s) near node (i, k) by Fisher scoring on the lattice's local
        quadratic model of the smoothed spectrum, M(Δ) = M₀ + Σ_a Δ_a D1_a + ½ Δ_a² D2_a (central first
        and second differences per axis), Δ kept within one node.  Why: the likelihood is far narrower
        than the lattice (σ_φ ≈ 1° against 7.5° steps at an hour of data), so a parabola through three
        nodes' ℓ biases the estimate by degrees; the scoring step uses the spectra themselves.
        Returns (ωm rad/s, φ rad, s m², Fisher information (3, 3) of (ωm, φ, s) there)."""
        nI, nK = self.wm_nodes.size, self.phi_nodes.size
        M0 = self.spectrum(i, k)
        terms, lims = [], []
        for axis, (lo, hi, x_lo, x0, x_hi) in enumerate((
                (self.spectrum(max(i - 1, 0), k), self.spectrum(min(i + 1, nI - 1), k),
                 self.wm_nodes[max(i - 1, 0)], self.wm_nodes[i], self.wm_nodes[min(i + 1, nI - 1)]),
                (self.spectrum(i, max(k - 1, 0)), self.spectrum(i, min(k + 1, nK - 1)),
                 self.phi_nodes[max(k - 1, 0)], self.phi_nodes[k], self.phi_nodes[min(k + 1, nK - 1)]))):
            if x_hi > x0 > x_lo:
                h1, h2 = x0 - x_lo, x_hi - x0
                D1 = (hi - lo) / (h1 + h2)
                D2 = 2.0 * ((hi - M0) / h2 - (M0 - lo) / h1) / (h1 + h2)
                lims.append((-h1, h2))
            else:  # a lattice edge: one-sided, linear, and no step outwards
                D1 = (hi - lo) / (x_hi - x_lo)
                D2 = np.zeros_like(M0)
                lims.append((-(x0 - x_lo), x_hi - x0))
            terms.append((D1, D2))
        N = np.diag(self.Nd)
        I_avg = _averaged_periodogram(d)
        x = np.array([0.0, 0.0, max(s0, 1e-8)])
        Fi = np.eye(3)
        for _ in range(iters):
            Dw, Dp = x[0], x[1]
            M = M0 + Dw * terms[0][0] + 0.5 * Dw * Dw * terms[0][1] + Dp * terms[1][0] + 0.5 * Dp * Dp * terms[1][1]
            dS = [x[2] * (terms[0][0] + Dw * terms[0][1]), x[2] * (terms[1][0] + Dp * terms[1][1]), M]
            S = N[None] + x[2] * M
            Si = _inv_small(S)
            R = _sandwich(Si, I_avg)
            RT = np.swapaxes(R, 1, 2).reshape(-1)
            g = weight * np.array([np.real(D.reshape(-1) @ RT) for D in dS])
            X = Si[None] @ np.stack(dS)
            Fi = weight * np.real(X.reshape(3, -1) @ np.swapaxes(X, 2, 3).reshape(3, -1).T)
            try:
                step = np.linalg.solve(Fi, g)
            except np.linalg.LinAlgError:
                break
            new = x + step
            new[0] = np.clip(new[0], *lims[0])
            new[1] = np.clip(new[1], *lims[1])
            new[2] = np.clip(new[2], x[2] / 3.0, 3.0 * x[2])
            done = np.all(np.abs(new - x) <= np.array([1e-6 * self.wm_nodes[i], 1e-6, 1e-7 * x[2]]))
            x = new
            if done:
                break
        return float(self.wm_nodes[i] + x[0]), float(self.phi_nodes[k] + x[1]), float(x[2]), Fi


def low_frequency_density(bins: FrequencyBins, m: int, corner_rad_s: float,
                          kernel: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """g_j (J,): the two-sided density per rad/s, at ``bins.omega`` and smoothed by the Hann spectral
    window of an ``m``-sample record (``kernel``: ``bins.kernel(m)`` when already computed), of a
    first-order low-frequency state ẋ = −a x + w (a = ``corner_rad_s``) driven by white noise of unit
    intensity: |1/(iω + a)|² / 2π."""
    idx, kap = bins.kernel(m) if kernel is None else kernel
    g = 1.0 / (2.0 * math.pi * (bins.fine ** 2 + corner_rad_s ** 2))
    return np.sum(kap * g[idx], axis=1)


def fit_low_frequency(d: np.ndarray, Nd: np.ndarray, g: np.ndarray, channels: Sequence[int], *, weight: float,
                      base: np.ndarray | None = None, iters: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Whittle ML of the intensities q_c ≥ 0 of low-frequency error terms, one per channel c of
    ``channels``, each incoherent with everything else, below the wave band:

        S_j = N + B_j + Σ_c q_c g_j e_c e_cᵀ,

    B the fitted model's own (coherent, rank ≤ its inputs) density there: the waves reach low encounter
    frequencies in quartering and following seas, and the report's rational sea spectrum has a low-
    frequency tail that the sway response (no restoring) magnifies.  The test is on the whole spectral
    matrix: low-frequency motion that the model explains has the model's coherence between channels, an
    error term does not.

    ``d`` (K, J, p) Fourier coefficients of K segments at the low-frequency bins, ``Nd`` (p,) the noise
    density, ``g`` (J,) :func:`low_frequency_density`, ``base`` (J, p, p) B (None: 0).  Fisher scoring,
    projected on q ≥ 0.  Returns (q (r,), the log-likelihood ratio of q against q = 0, ≥ 0)."""
    ch = np.asarray(channels, dtype=int)
    r = ch.size
    J, p = d.shape[1], d.shape[2]
    I_avg = _averaged_periodogram(d)
    S0 = np.zeros((J, p, p), dtype=complex) if base is None else np.asarray(base, dtype=complex).copy()
    S0[:, np.arange(p), np.arange(p)] += np.asarray(Nd, dtype=float)[None, :]
    g = np.asarray(g, dtype=float)

    def S_of(q):
        S = S0.copy()
        S[:, ch, ch] += g[:, None] * q[None, :]
        return S

    def ll(q):
        S = S_of(q)
        _, logdet = np.linalg.slogdet(S)
        tr = np.real((_inv_small(S) * np.swapaxes(I_avg, 1, 2)).sum(axis=(1, 2)))
        return -weight * float(np.sum(logdet + tr))

    # start: the per-channel moment estimate of the excess over the model's density
    ex = np.real(I_avg[:, ch, ch] - S0[:, ch, ch])
    q = np.maximum(np.sum(g[:, None] * ex, axis=0) / np.sum(g * g), 0.0)
    l0 = ll(np.zeros(r))
    best, lbest = np.zeros(r), l0
    for _ in range(iters):
        S = S_of(q)
        Si = _inv_small(S)
        R = _sandwich(Si, I_avg)
        grad = weight * np.sum(g[:, None] * np.real(R[:, ch, ch]), axis=0)
        Sc = Si[:, ch][:, :, ch]  # (J, r, r)
        Fi = weight * np.einsum("j,jab->ab", g * g, np.abs(Sc) ** 2)
        try:
            step = np.linalg.solve(Fi + 1e-12 * np.trace(Fi) * np.eye(r), grad)
        except np.linalg.LinAlgError:
            break
        new = np.maximum(q + step, 0.0)
        lq = ll(new)
        if lq > lbest:
            best, lbest = new, lq
        done = np.all(np.abs(new - q) <= 1e-7 * (q + 1e-30))
        q = new
        if done:
            break
    return best, np.full(r, lbest - l0)
