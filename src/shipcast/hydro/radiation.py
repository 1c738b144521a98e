"""Radiation memory of Cummins's equation (Fossen & Smogeli 2004, sections 3.1 and 5).

* ``retardation``: K(t) = (2/π) ∫₀^∞ B(ω) cos ωt dω, eqs (64)/(79), B(0) = 0 (eq 78) and the
  high-frequency tail B_ij(ω) = β_ij/ω³ beyond the last data frequency Ω_h (eq 80).
* ``added_mass_infinity``: A∞ by Ogilvie's relation A(ω) = A∞ − (1/ω) ∫₀^∞ K(t) sin ωt dt
  (the frequency-domain form of eqs 63/65), from K of eq (79), per data frequency.
* ``fit_retardation``: a stable, passive state-space model ẋ = A_r x + B_r v, μ = C_r x
  (eqs 68–71) of one K_ij(t), identified by Hankel-SVD realisation (Kung/ERA) of the
  sampled impulse response, order chosen as the smallest that meets the fit tolerance.
* ``RadiationModel``: every significant K_ij assembled into one MIMO (A_r, B_r, C_r);
  ``added_mass_infinity_ss`` is the second A∞ route, A∞ = A(ω) − Im{D_p(iω)}/ω (eq 71).
* ``viscous_ramp`` / ``viscous_exponential``: eqs (81)–(84).

Pure math: numpy/scipy only.  All SI: ω rad/s, t s, K in N/(m/s)/s (or N·m/(rad/s)/s …).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..units import check_number

LOG = logging.getLogger(__name__)

__all__ = [
    "tail_coefficients", "damping_on_grid", "retardation", "added_mass_infinity",
    "SisoFit", "fit_retardation", "refit_residues", "RadiationModel", "build_radiation_model",
    "viscous_ramp", "viscous_exponential", "check_damping", "memory_response_peak", "DampingDataError", "DampingDataWarning",
]


def tail_coefficients(freqs: np.ndarray, B: np.ndarray, *, n_points: int = 3) -> np.ndarray:
    """β_ij of eq (80) by least squares of B_ij(ω) ≈ β_ij/ω³ over the last ``n_points`` data.

    ``freqs`` (nw,) rad/s, ``B`` (nw, 6, 6) → β (6, 6) in (N s/m)·(rad/s)³ etc.
    """
    w = np.asarray(freqs, dtype=float)[-n_points:]
    x = w ** -3.0
    return np.einsum("f,fij->ij", x, np.asarray(B)[-n_points:]) / np.dot(x, x)


def damping_on_grid(freqs: np.ndarray, B: np.ndarray, omega: np.ndarray, *, beta: np.ndarray) -> np.ndarray:
    """B(ω) on ``omega`` (n,): B(0) = 0 (eq 78), linear between data, β/ω³ above Ω_h (eq 80)."""
    freqs = np.asarray(freqs, dtype=float)
    B = np.asarray(B, dtype=float)
    w_all = np.concatenate([[0.0], freqs])
    B_all = np.concatenate([np.zeros((1, 6, 6)), B])
    out = np.empty((omega.size, 6, 6))
    lo = omega <= freqs[-1]
    for i in range(6):
        for j in range(6):
            out[lo, i, j] = np.interp(omega[lo], w_all, B_all[:, i, j])
    out[~lo] = beta[None] / omega[~lo, None, None] ** 3
    return out


def retardation(freqs: np.ndarray, B: np.ndarray, *, t: np.ndarray, omega_max: float = 40.0,
                d_omega: float = 2e-3, tail_points: int = 3) -> np.ndarray:
    """K(t) of eq (79) with the tail of eq (80): (nt, 6, 6) for ``t`` (nt,) s.

    ``freqs`` (nw,) rad/s, ``B`` (nw, 6, 6) potential damping at zero speed.  The integral is
    a trapezoid rule on a uniform grid of ``d_omega`` rad/s up to ``omega_max``; beyond it the
    tail ∫ β/ω³ cos ωt dω ≤ β/(2 ω_max²) is below 1e-3 of K(0) for ship-like data (logged).
    """
    freqs = np.asarray(freqs, dtype=float)
    B = np.asarray(B, dtype=float)
    if B.shape != (freqs.size, 6, 6):
        raise ValueError(f"B must have shape ({freqs.size}, 6, 6), got {B.shape}")
    if omega_max <= freqs[-1]:
        raise ValueError(f"omega_max must exceed the last data frequency {freqs[-1]:g} rad/s, got {omega_max!r}")
    t = np.asarray(t, dtype=float)
    beta = tail_coefficients(freqs, B, n_points=tail_points)
    omega = np.arange(0.0, omega_max + 0.5 * d_omega, d_omega)
    Bg = damping_on_grid(freqs, B, omega, beta=beta)
    wts = np.full(omega.size, d_omega)
    wts[[0, -1]] *= 0.5
    # (nt, nω) @ (nω, 36): one matrix product, no Python loop over t
    Kt = (2.0 / np.pi) * (np.cos(np.outer(t, omega)) * wts) @ Bg.reshape(omega.size, 36)
    rest = np.abs(beta) / (2 * omega_max ** 2)
    K0 = np.abs(Kt[0]).reshape(6, 6) if t.size else np.ones((6, 6))
    if np.any(rest > 1e-3 * np.maximum(np.diag(K0).max(), 1e-300)):
        LOG.info("retardation: tail beyond %.1f rad/s up to %.2e of K(0)", omega_max, float((rest / np.diag(K0).max()).max()))
    return Kt.reshape(t.size, 6, 6)


def added_mass_infinity(freqs: np.ndarray, A: np.ndarray, K: np.ndarray, t: np.ndarray) -> np.ndarray:
    """A∞ per data frequency by Ogilvie: A∞(ω) = A(ω) + (1/ω) ∫₀^T K(t) sin ωt dt (eq 63).

    ``K`` (nt, 6, 6) on uniform ``t`` (nt,) s from ``retardation``.  Returns (nw, 6, 6): a
    consistent database gives the same matrix at every ω (the spread is the inconsistency).
    """
    freqs = np.asarray(freqs, dtype=float)
    dt = t[1] - t[0]
    wts = np.full(t.size, dt)
    wts[[0, -1]] *= 0.5
    S = (np.sin(np.outer(freqs, t)) * wts) @ K.reshape(t.size, 36)
    return np.asarray(A) + (S / freqs[:, None]).reshape(freqs.size, 6, 6)


@dataclass(frozen=True)
class SisoFit:
    """State-space model of one K_ij(t): K̂(t) = C e^{A t} B + D δ(t) (eqs 68–69).

    ``A`` (n, n), ``B`` (n, 1), ``C`` (1, n); ``fit_error`` = ‖K̂ − K‖₂/‖K‖₂ on the fit grid;
    ``stable``: all Re λ(A) < 0; ``passive``: Re K̂(iω) + D ≥ 0 on the check grid (diagonal
    terms).  ``D`` ≥ 0 (N s/m or N m s/rad) is the smallest feed-through that removes a
    realisation's slight negative Re K̂(iω) near ω = 0 (where B(0) = 0, eq 78); it is kept
    below 1 % of max B, otherwise the order is rejected.  ``resonance_error``: the largest
    |Re K̂(iω_n) + D − B(ω_n)| / (B(ω_n) + Bv) over the lightly damped resonances it was checked at
    (``fit_retardation``'s ``resonance_checks``; NaN when none).
    """

    i: int
    j: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    order: int
    fit_error: float
    stable: bool
    passive: bool
    errors_by_order: dict = field(default_factory=dict)
    D: float = 0.0
    resonance_error: float = float("nan")

    def impulse(self, t: np.ndarray) -> np.ndarray:
        """K̂(t) for ``t`` (nt,) s, via the eigen-decomposition of A."""
        lam, V = np.linalg.eig(self.A)
        cv = (self.C @ V).ravel()
        vb = np.linalg.solve(V, self.B).ravel()
        return np.real(np.exp(np.outer(t, lam)) @ (cv * vb))

    def freq_response(self, omega: np.ndarray) -> np.ndarray:
        """K̂(iω) = C (iωI − A)⁻¹ B for ``omega`` (n,) rad/s; complex (n,)."""
        lam, V = np.linalg.eig(self.A)
        cv = (self.C @ V).ravel()
        vb = np.linalg.solve(V, self.B).ravel()
        return (cv * vb) @ (1.0 / (1j * np.asarray(omega)[None, :] - lam[:, None])) + self.D


def _era(h: np.ndarray, n: int, U, s, Vt, H1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sq = np.sqrt(s[:n])
    Un, Vn = U[:, :n], Vt[:n].T
    Ad = (Un / sq).T @ H1 @ (Vn / sq)
    Bd = (sq[:, None] * Vt[:n])[:, :1]
    Cd = (Un * sq)[:1, :]
    return Ad, Bd, Cd


def _logm_diag(Ad: np.ndarray) -> np.ndarray | None:
    """Real matrix logarithm of a diagonalisable Ad (eigenvalues off the negative real axis,
    checked by the caller) as V log(Λ) V⁻¹; None if that is not real or V is ill-conditioned.

    Why not scipy.linalg.logm: it is the same matrix here (ERA realisations are diagonalisable)
    and ~50x slower on these ≤ 24-state matrices (its Schur–Padé iterations dominated
    build_radiation_model); tests/test_vessel_radiation.py checks the two agree.
    """
    lam, V = np.linalg.eig(Ad)
    if np.linalg.cond(V) > 1e10:
        return None
    L = (V * np.log(lam)) @ np.linalg.inv(V)
    if np.abs(L.imag).max() > 1e-8 * max(np.abs(L).max(), 1.0):
        return None
    return np.real(L)


def fit_retardation(t: np.ndarray, k: np.ndarray, *, i: int = 0, j: int = 0, tol: float = 0.02,
                    max_order: int = 20, dt_fit: float = 0.25, check_passive: bool = True,
                    resonance_checks: tuple[tuple[float, float, float], ...] = (),
                    resonance_tol: float = 0.005) -> SisoFit:
    """Hankel-SVD realisation of one retardation function ``k`` (nt,) sampled on ``t`` (nt,) s.

    The samples are resampled every ``dt_fit`` s; the discrete Markov parameters
    h_m = K(m·dt_fit) = C A_dᵐ B give A = log(A_d)/dt_fit exactly (no ZOH), B, C unchanged.
    The order is the smallest ≤ ``max_order`` whose model is stable, passive (Re K̂(iω) ≥ 0,
    checked when ``check_passive``) and has normalised error ≤ ``tol``; if none meets ``tol``
    the best stable (and passive) one is returned and a warning logged.

    ``resonance_checks``: (ω_n rad/s, B(ω_n), scale) per lightly damped resonance of this DOF,
    scale = B(ω_n) + Bv the total damping there.  An order must then also have
    |Re K̂(iω_n) + D − B(ω_n)| ≤ ``resonance_tol``·scale at each.  Why: at a resonance of damping
    ratio ζ the response is F/(iω_n(B + Bv)), so a damping error there is the same relative
    response error, however small it is in the L2 norm of K(t) (B(ω_n) of a lightly damped roll
    is a few % of max B; the passivity feed-through D alone was 1.9 % of it on a Wigley hull).
    If no order meets both, the one with the smallest resonance error among those within
    ``tol`` is returned (warning logged).
    """
    t = np.asarray(t, dtype=float)
    k = np.asarray(k, dtype=float)
    if t.shape != k.shape or t.ndim != 1:
        raise ValueError(f"t and k must be 1-D of equal length, got {t.shape} and {k.shape}")
    if resonance_checks:
        check_number(resonance_tol, name="resonance_tol (a fraction of the damping)", kind="positive")
    scale = np.abs(k).max()
    if not scale > 0:
        raise ValueError(f"K_{i + 1}{j + 1}(t) is identically zero: nothing to fit")
    ts = np.arange(0.0, t[-1] + 1e-9, dt_fit)
    h = np.interp(ts, t, k) / scale
    r = (h.size - 1) // 2
    H0 = sla.hankel(h[:r], h[r - 1:2 * r - 1])
    H1 = sla.hankel(h[1:r + 1], h[r:2 * r])
    U, s, Vt = np.linalg.svd(H0)
    norm = np.linalg.norm(k)
    w_chk = np.linspace(0.01, 4 * np.pi / dt_fit, 4000)
    best, best_res, errors = None, None, {}
    w_res = np.array([c[0] for c in resonance_checks], dtype=float)
    b_res = np.array([c[1] for c in resonance_checks], dtype=float)
    s_res = np.array([c[2] for c in resonance_checks], dtype=float)
    for n in range(1, min(max_order, r) + 1):
        Ad, Bd, Cd = _era(h, n, U, s, Vt, H1)
        lam_d = np.linalg.eigvals(Ad)
        if np.any(np.abs(lam_d) >= 1.0) or np.any((np.abs(lam_d.imag) < 1e-12) & (lam_d.real <= 0)):
            continue
        Ac = _logm_diag(Ad) / dt_fit
        if Ac is None:
            continue
        fit = SisoFit(i=i, j=j, A=Ac, B=Bd * scale, C=Cd, order=n, fit_error=np.nan, stable=True, passive=True)
        err = float(np.linalg.norm(fit.impulse(t) - k) / norm)
        errors[n] = err
        D, passive = 0.0, True
        if check_passive:
            re = fit.freq_response(w_chk).real
            D = max(0.0, -float(re.min()))
            passive = D <= 0.01 * float(np.abs(re).max())
        res_err = float("nan")
        if w_res.size:
            probe = SisoFit(i=i, j=j, A=Ac, B=Bd * scale, C=Cd, order=n, fit_error=err, stable=True, passive=True, D=D)
            res_err = float(np.max(np.abs(probe.freq_response(w_res).real - b_res) / s_res))
        fit = SisoFit(i=i, j=j, A=Ac, B=Bd * scale, C=Cd, order=n, fit_error=err, D=D,
                      stable=bool(np.all(np.linalg.eigvals(Ac).real < 0)), passive=passive, errors_by_order=errors,
                      resonance_error=res_err)
        if not (fit.stable and fit.passive):
            continue
        if best is None or err < best.fit_error:
            best = fit
        if err <= tol:
            if not w_res.size or res_err <= resonance_tol:
                return fit
            if best_res is None or res_err < best_res.resonance_error:
                best_res = fit
    if best_res is not None:
        LOG.warning("K_%d%d: no order up to %d meets the resonance tolerance %.3g; order %d has damping error %.3g "
                    "of the total damping at the resonance", i + 1, j + 1, max_order, resonance_tol, best_res.order,
                    best_res.resonance_error)
        return best_res
    if best is None:
        raise ValueError(f"no stable{' passive' if check_passive else ''} realisation of K_{i + 1}{j + 1} up to order {max_order}")
    LOG.warning("K_%d%d: best stable model (order %d) has fit error %.3g > tol %.3g", i + 1, j + 1, best.order, best.fit_error, tol)
    return best


def refit_residues(fit: SisoFit, *, t: np.ndarray, k: np.ndarray, freqs: np.ndarray, A: np.ndarray,
                   B: np.ndarray, mass_scale: float, time_weight: float = 0.01, check_passive: bool = True,
                   resonance_checks: tuple[tuple[float, float, float], ...] = (), resonance_weight: float = 10.0,
                   dt_fit: float = 0.25, robust_threshold: float = 5.0,
                   robust_iterations: int = 20) -> tuple[SisoFit, float]:
    """``fit`` with its output vector C and its A∞_ij refitted to the data in the frequency domain; (fit, A∞_ij).

    The poles (``fit.A``) and input vector B stay: K̂(iω) = C (iωI − A)⁻¹ B is linear in C, so one linear
    least-squares problem gives the C and the constant a∞ for which B̂(ω) + iω Â(ω) = K̂(iω) + iω a∞ is
    closest to the data B(ω) + iω A(ω) at the data frequencies ``freqs`` (nw,) rad/s (``A``, ``B`` (nw,) of
    this entry).  Each frequency's residual is divided by ω·``mass_scale`` (kg or kg m², e.g.
    √(max A_ii max A_jj)): an added-mass error and a damping error over ω, the terms an impedance
    −ω²(M + A) + iω(B + Bv) + C carries, count alike at every frequency.  The time-domain residual
    ‖C e^{At}B − k(t)‖²/‖k‖² on ``t`` (nt,) s is added at ``time_weight`` to the frequency residuals' mean
    square, so K̂(t) stays near K(t) where the data say nothing.
    ``resonance_checks`` ((ω_n, B(ω_n), modal damping) as for ``fit_retardation``) add the damping at each
    resonance as one more row, relative to its modal damping, at ``resonance_weight``.

    The fit is robust (iteratively reweighted, Huber's weights): a frequency whose residual |B̂ + iωÂ − data|
    exceeds ``robust_threshold`` (5) times the median over the frequencies is weighted by threshold/residual, up to
    ``robust_iterations`` times (0: plain least squares).  Why: data that no causal model with these poles
    reproduces at a few frequencies (a BEM mesh's non-reciprocal coupling, sym(B) not positive there) would
    otherwise pull the one constant a∞ off at all the others.  The MSS FPSO's A_35, A_53 at 1.06-1.5 rad/s
    (A_53 −1.6e7 against A_35 −1.7e8 kg m at 1.06 rad/s, B_35 < 0 at 1.27 rad/s) shifted both by ~1e7 kg m over
    0.3-1.0 rad/s, where the heave resonance carries the beam-sea pitch, and that pitch missed FD by 5.6 %.

    Why: the realisation is fitted to K(t) of eq (79), the transform of B linearly interpolated between
    data frequencies and truncated at t_max.  On a coarse grid with narrow features (the semi-submersible's
    B_33 falls from 1.1e5 to 2e3 and rises to 1.4e6 N s/m over 0.21-0.42 rad/s) its Kramers–Kronig added
    mass then misses the data's A(ω) by ~1 % of M + A: Ogilvie's A∞(ω) spreads over frequency and no one
    constant A∞ absorbs it.  Near a lightly damped resonance the response is sensitive to added mass as
    ω²(M + A)/|C − ω²(M + A)| (5.7× at the semi-submersible's first sweep point, 0.03 rad/s above its heave
    resonance), so that 1 % was a 5.4 % heave error.  The poles keep stability; the passivity
    feed-through D is recomputed as in ``fit_retardation`` (``check_passive``, on its check grid up to
    4π/``dt_fit``).  ``fit_error`` becomes the refitted model's time-domain error, ``resonance_error`` its
    damping error at the resonances.
    """
    check_number(mass_scale, name="mass_scale", kind="positive", unit="kg")
    freqs = np.asarray(freqs, dtype=float)
    t = np.asarray(t, dtype=float)
    lam, V = np.linalg.eig(fit.A)
    Vb = V * np.linalg.solve(V, fit.B).ravel()[None, :]
    G = Vb @ (1.0 / (1j * freqs[None, :] - lam[:, None]))  # (n, nw): K̂(iω) = C G
    E = np.real(Vb @ np.exp(np.outer(lam, t)))  # (n, nt): K̂(t) = C E
    target = np.asarray(B, dtype=float) + 1j * freqs * np.asarray(A, dtype=float)
    n, nw = fit.order, freqs.size
    sf = 1.0 / (freqs * mass_scale * np.sqrt(nw))  # (nw,)
    st = np.sqrt(time_weight) / max(np.linalg.norm(k), 1e-300)  # time_weight · ‖K̂ − k‖²/‖k‖²
    blocks = [np.column_stack([(G.real * sf).T, np.zeros(nw)]),  # Re: B̂ = Re K̂
              np.column_stack([(G.imag * sf).T, freqs * sf]),  # Im: ωÂ = Im K̂ + ω a∞
              np.column_stack([E.T * st, np.zeros(t.size)])]
    rhs = [target.real * sf, target.imag * sf, np.asarray(k, dtype=float) * st]
    if resonance_checks:
        w_r, b_r, s_r = (np.array(c, dtype=float) for c in zip(*resonance_checks))
        g_r = (Vb @ (1.0 / (1j * w_r[None, :] - lam[:, None]))).real
        wr = resonance_weight / (s_r * np.sqrt(nw))
        blocks.append(np.column_stack([(g_r * wr).T, np.zeros(w_r.size)]))
        rhs.append(b_r * wr)
    M = np.concatenate(blocks)
    b = np.concatenate(rhs)
    col = np.maximum(np.linalg.norm(M, axis=0), 1e-300)
    wt = np.ones(b.size)  # per row: the frequency rows' robust weights (Re and Im of one frequency alike)
    for _ in range(robust_iterations + 1):
        sol, *_ = np.linalg.lstsq(M / col * wt[:, None], b * wt, rcond=None)
        sol = sol / col
        r = M @ sol - b
        r_w = np.hypot(r[:nw], r[nw:2 * nw])  # (nw,) each frequency's residual
        scale = robust_threshold * float(np.median(r_w))
        w_f = np.where(r_w > scale, scale / np.maximum(r_w, 1e-300), 1.0) if scale > 0 else np.ones(nw)
        if np.allclose(w_f, wt[:nw]):
            break
        wt[:nw] = wt[nw:2 * nw] = w_f
    new = SisoFit(i=fit.i, j=fit.j, A=fit.A, B=fit.B, C=sol[:n][None, :], order=n, fit_error=np.nan,
                  stable=fit.stable, passive=True, errors_by_order=fit.errors_by_order)
    D, passive = 0.0, True
    if check_passive:
        re = new.freq_response(np.linspace(0.01, 4 * np.pi / dt_fit, 4000)).real  # fit_retardation's check grid
        D = max(0.0, -float(re.min()))
        passive = D <= 0.01 * float(np.abs(re).max())
    new = dataclasses.replace(new, D=D, passive=passive,
                              fit_error=float(np.linalg.norm(new.impulse(t) - k) / max(np.linalg.norm(k), 1e-300)))
    res_err = float("nan")
    if resonance_checks:
        res_err = float(np.max(np.abs(new.freq_response(w_r).real - b_r) / s_r))
    return dataclasses.replace(new, resonance_error=res_err), float(sol[n])


@dataclass(frozen=True)
class RadiationModel:
    """μ = C_r χ + D_r ν, χ̇ = A_r χ + B_r ν (eqs 68–69) for all significant K_ij.

    ``fits`` the SISO models; ``A_r`` (n, n), ``B_r`` (n, 6), ``C_r`` (6, n), ``D_r`` (6, 6)
    diagonal passivity feed-through (see ``SisoFit``); ``A_inf`` (6, 6)
    the infinite-frequency added mass used with it; ``t``/``K`` the retardation functions fitted;
    ``notes`` what ``build_radiation_model`` did at lightly damped resonances, in words.
    """

    fits: tuple[SisoFit, ...]
    A_r: np.ndarray
    B_r: np.ndarray
    C_r: np.ndarray
    D_r: np.ndarray
    A_inf: np.ndarray
    t: np.ndarray
    K: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def n_states(self) -> int:
        return self.A_r.shape[0]

    def freq_response(self, omega: np.ndarray) -> np.ndarray:
        """D_p(iω) = C_r (iωI − A_r)⁻¹ B_r (eq 71), complex (n, 6, 6) for ``omega`` (n,) rad/s."""
        out = np.zeros((np.size(omega), 6, 6), dtype=complex)
        for f in self.fits:
            out[:, f.i, f.j] += f.freq_response(omega)
        return out

    def impulse(self, t: np.ndarray) -> np.ndarray:
        """K̂(t) (nt, 6, 6) of the fitted models (without the D_r δ(t) part)."""
        out = np.zeros((np.size(t), 6, 6))
        for f in self.fits:
            out[:, f.i, f.j] += f.impulse(t)
        return out

    def discretize(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH discretisation: χ_{k+1} = Φ χ_k + Γ ν_k for ν constant over ``dt`` s."""
        n = self.n_states
        Mx = np.zeros((n + 6, n + 6))
        Mx[:n, :n] = self.A_r * dt
        Mx[:n, n:] = self.B_r * dt
        E = sla.expm(Mx)
        return E[:n, :n], E[:n, n:]

    def passivity_margin(self, omega: np.ndarray) -> float:
        """min over ω of the smallest eigenvalue of the Hermitian part of D_p(iω), relative to max B."""
        D = self.freq_response(omega)
        herm = 0.5 * (D + np.conj(np.transpose(D, (0, 2, 1))))
        ev = np.linalg.eigvalsh(herm)
        return float(ev.min() / np.abs(ev).max())


DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")


class DampingDataError(ValueError):
    """Potential damping that no passive radiation model can represent (negative B_ii(ω))."""


class DampingDataWarning(UserWarning):
    """Potential damping whose symmetric part is not positive semi-definite at some ω."""


def check_damping(freqs: np.ndarray, B: np.ndarray, *, tol: float = 0.01) -> tuple[list[str], list[str]]:
    """Physical checks of zero-speed potential damping B(ω) (nw, 6, 6): (errors, warnings) as text.

    Energy radiated by an oscillating hull is ≥ 0, so B_ii(ω) ≥ 0 and the symmetric part of
    B(ω) is positive semi-definite.  Errors: B_ii(ω) < −``tol``·max_ω|B_ii| (one line per DOF
    with the frequencies); warnings: the smallest eigenvalue of sym(B) scaled by
    √(max|B_ii| max|B_jj|) below −``tol`` (the frequencies).  Typical causes: irregular
    frequencies of a BEM solve without a lid, or panels too coarse for the shortest waves.
    """
    freqs = np.asarray(freqs, dtype=float)
    B = np.asarray(B, dtype=float)
    d = np.einsum("wii->wi", B)
    scale = np.abs(d).max(axis=0)
    errors, warns = [], []
    fmt = lambda w: ", ".join(f"{x:.3g}" for x in w)  # noqa: E731
    for i in range(6):
        if scale[i] > 0:
            bad = d[:, i] < -tol * scale[i]
            if np.any(bad):
                errors.append(f"B_{i + 1}{i + 1} ({DOF_NAMES[i]}) < 0 at ω = {fmt(freqs[bad])} rad/s "
                              f"(min {d[bad, i].min() / scale[i]:.3g} of max|B_{i + 1}{i + 1}|)")
    s = np.sqrt(np.where(scale > 0, scale, 1.0))
    Bs = 0.5 * (B + np.transpose(B, (0, 2, 1))) / s[None, :, None] / s[None, None, :]
    ev = np.linalg.eigvalsh(Bs)[:, 0]
    bad = ev < -tol
    if np.any(bad):
        warns.append(f"sym(B(ω)) is not positive semi-definite at ω = {fmt(freqs[bad])} rad/s "
                     f"(smallest scaled eigenvalue {ev[bad].min():.3g})")
    return errors, warns


def _checks(resonances, freqs: np.ndarray, B: np.ndarray, i: int, j: int) -> tuple[tuple[float, float, float], ...]:
    """``fit_retardation``'s resonance checks of K_ij: (ω_n, B_ij(ω_n), modal damping / |φ_i φ_j|) for each
    resonance whose mode φ involves both DOFs (a damping error δ in B_ij moves the modal damping by φ_i φ_j δ)."""
    out = []
    for r in resonances:
        phi = np.asarray(r.mode, dtype=float) if np.any(r.mode) else np.eye(6)[r.dof]
        w = abs(phi[i] * phi[j])
        if w > 1e-9:
            out.append((float(r.omega_n), float(np.interp(r.omega_n, freqs, B[:, i, j])), float(r.damping) / w))
    return tuple(out)


def memory_response_peak(freqs: np.ndarray, A: np.ndarray, B: np.ndarray, A_inf: np.ndarray) -> np.ndarray:
    """max over the data frequencies of |K_ij(iω)| = |B_ij(ω) + iω(A_ij(ω) − A∞_ij)| (6, 6): the size of the
    radiation memory's frequency response (eq 71), which is what a coupled DOF feels.

    Why beside max|K_ij(t)|: K(t) is an integral of B over frequency, so a coupling whose damping is
    small or changes sign but whose added mass varies (the supply vessel's sway-roll: max|K_24| 4.5 % of
    √(max|K_22| max|K_44|), but |K_24(iω)| 11 % of its diagonals') looks insignificant in the time domain
    while it moves the beam-sea roll response by several per cent.
    """
    w = np.asarray(freqs, dtype=float)[:, None, None]
    return np.abs(np.asarray(B) + 1j * w * (np.asarray(A) - np.asarray(A_inf)[None])).max(axis=0)


def _refit(fit: SisoFit, t, k, freqs, A, B, *, mass_scale: float, check_passive: bool, checks=(),
           resonance_tol: float = 0.005) -> tuple[SisoFit, float | None]:
    """``refit_residues`` of ``fit``, or ``fit`` unchanged (and None) where the refit is not passive or
    loses the damping at a resonance (``checks`` as ``fit_retardation``'s ``resonance_checks``) that the
    ERA fit held (``build_radiation_model``'s ``refit``)."""
    new, a_inf = refit_residues(fit, t=t, k=k, freqs=freqs, A=A, B=B, mass_scale=mass_scale,
                                check_passive=check_passive, resonance_checks=checks)
    if not new.passive:
        LOG.info("K_%d%d: frequency-domain refit not passive; the time-domain fit kept", fit.i + 1, fit.j + 1)
        return fit, None
    if checks and new.resonance_error > resonance_tol and not fit.resonance_error > resonance_tol:
        LOG.info("K_%d%d: frequency-domain refit misses the resonance damping (%.3g); the time-domain fit kept",
                 fit.i + 1, fit.j + 1, new.resonance_error)
        return fit, None
    return new, a_inf


def build_radiation_model(freqs: np.ndarray, A: np.ndarray, B: np.ndarray, *, t_max: float = 60.0,
                          dt: float = 0.05, significance: float = 0.05, tol: float = 0.02,
                          max_order: int = 20, a_inf_band: tuple[float, float] | None = None,
                          symmetry_tol: float = 1e-3, damping_check: str = "raise", resonances=(),
                          resonance_tol: float = 0.005, refit: bool = False) -> RadiationModel:
    """K(t) (eq 79/80), A∞ (Ogilvie, eq 63) and SISO fits of every significant K_ij.

    ``freqs`` (nw,) rad/s, ``A``/``B`` (nw, 6, 6) at zero speed.  K_ij is *significant* when
    max|K_ij| > ``significance``·√(max|K_ii|·max|K_jj|), or when the same holds for the peak of its
    frequency response over the data (``memory_response_peak``).  K is symmetric at zero speed, so
    K_ij and K_ji share one fit (and A∞_ij = A∞_ji) when the data are symmetric to
    ``symmetry_tol`` (max|K_ij − K_ji| relative to max|K_ij|); otherwise (a coarse BEM mesh
    breaks reciprocity by ~1–10 %) each is fitted on its own, so the model reproduces the
    database as given, which is what the frequency-domain solve uses.  A∞ is the mean of
    Ogilvie's A∞(ω) over ``a_inf_band`` (rad/s; default the data frequencies above the median).
    ``damping_check``: "raise" (``DampingDataError`` for negative B_ii, ``DampingDataWarning``
    for a non-PSD sym(B); ``check_damping``), "warn" (both as warnings) or "off".

    ``resonances``: the lightly damped resonances the model must reproduce (objects with ``dof``
    0..5, ``omega_n`` rad/s, ``zeta``, ``damping`` the modal B + Bv and ``mode`` φ (6,) with
    φ_dof = 1, e.g. ``shipcast.hydro.frequency_domain.resonances``).  At each, (a) every K_ij fit
    with φ_i φ_j ≠ 0 must have |Re K̂_ij(iω_n) + D − B_ij(ω_n)|·|φ_i φ_j| within ``resonance_tol``
    of the modal damping (``fit_retardation``), and (b) A∞_dof,dof is shifted so that the model's
    modal added mass φᵀ(A∞ + Im K̂(iω_n)/ω_n)φ equals the data's φᵀA(ω_n)φ (the resonance with the
    smallest ζ where a DOF has several).  Why (b): near a resonance of damping
    ratio ζ an added-mass error δA shifts the response by δA/(2ζ(M + A)), so data that are not
    exactly Kramers–Kronig consistent (Ogilvie's A∞(ω) spreads over frequency) and fits whose added
    mass is slightly off at ω_n need the one constant A∞ chosen where the response is sensitive to
    it.  The shift is of the order of the spread of the coupled terms (the modal gap includes
    φ_j² times the sway or surge mismatch; 0.7 % of A∞_44 on the cylinder); ``notes`` records it.

    ``refit``: each fit's output vector and its A∞_ij are then refitted to the data's B(ω) + iωA(ω) at
    the data frequencies in ``a_inf_band`` with the poles kept (``refit_residues``), so the model's added
    mass is the data's where the data are, not the Kramers–Kronig transform of B interpolated between
    them.  Only in the band: below it strip-theory data (the S-175's, the supply vessel's at 0.10-0.25
    rad/s) are not causal to any model with these poles, and the 1/ω weight of the residual there pulled
    the in-band fit off (S-175 beam-sea pitch 2.2 → 8.4 % against the frequency domain when fitted on all
    frequencies, 0.9 % on the band's).  A refit that is
    not passive, or whose damping at a resonance misses ``resonance_tol`` where the ERA fit met it, is
    dropped (logged).  Step (b) then applies only to resonances inside ``a_inf_band``: below it (the
    semi-submersible's heave at 0.28 rad/s under a 0.3-1.5 rad/s band) it would move A∞ to the *linear
    interpolation* of A between two coarse data frequencies and so off the data at both (0.45 % of M + A,
    a 2 % heave error at the first data frequency in the band).
    """
    if damping_check not in ("raise", "warn", "off"):
        raise ValueError(f"damping_check must be 'raise', 'warn' or 'off', got {damping_check!r}")
    if damping_check != "off":
        import warnings

        errs, warns = check_damping(freqs, B)
        if errs and damping_check == "raise":
            raise DampingDataError("unphysical potential damping: " + "; ".join(errs)
                                   + " (irregular frequencies or an under-resolved BEM mesh?)")
        for msg in errs + warns:
            warnings.warn(msg, DampingDataWarning, stacklevel=2)
    t = np.arange(0.0, t_max + 0.5 * dt, dt)
    K = retardation(freqs, B, t=t)
    a_w = added_mass_infinity(freqs, A, K, t)
    lo, hi = a_inf_band if a_inf_band is not None else (float(np.median(freqs)), float(freqs[-1]))
    sel = (freqs >= lo) & (freqs <= hi)
    if not np.any(sel):
        raise ValueError(f"a_inf_band {a_inf_band!r} rad/s selects no data frequency")
    A_inf = a_w[sel].mean(axis=0)
    kmax = np.abs(K).max(axis=0)
    hmax = memory_response_peak(freqs, A, B, A_inf)
    amax = np.maximum(np.abs(np.einsum("wii->wi", A)).max(axis=0), 1e-300)
    mass = np.sqrt(np.outer(amax, amax))  # the refit's added-mass scale per entry, kg, kg m, kg m^2
    fits = []
    for i in range(6):
        for j in range(i, 6):
            sig = [kmax[a, b] > 0 and (kmax[a, b] > significance * np.sqrt(kmax[i, i] * kmax[j, j])
                                       or hmax[a, b] > significance * np.sqrt(hmax[i, i] * hmax[j, j]))
                   for a, b in ((i, j), (j, i))]
            if not any(sig):
                continue
            ref = max(kmax[i, j], kmax[j, i])
            shared = i == j or np.abs(K[:, i, j] - K[:, j, i]).max() <= symmetry_tol * ref
            if shared:
                f = fit_retardation(t, K[:, i, j], i=i, j=j, tol=tol, max_order=max_order, check_passive=(i == j),
                                    resonance_checks=_checks(resonances, freqs, B, i, j), resonance_tol=resonance_tol)
                if i != j:
                    A_inf[i, j] = A_inf[j, i] = 0.5 * (A_inf[i, j] + A_inf[j, i])
                if refit:
                    f, a = _refit(f, t, K[:, i, j], freqs[sel], 0.5 * (A[sel, i, j] + A[sel, j, i]),
                                  0.5 * (B[sel, i, j] + B[sel, j, i]), mass_scale=mass[i, j], check_passive=(i == j),
                                  checks=_checks(resonances, freqs, B, i, j), resonance_tol=resonance_tol)
                    if a is not None:
                        A_inf[i, j] = A_inf[j, i] = a
                fits.append(f)
                if i != j:
                    fits.append(SisoFit(i=j, j=i, A=f.A, B=f.B, C=f.C, order=f.order, fit_error=f.fit_error,
                                        stable=f.stable, passive=f.passive, errors_by_order=f.errors_by_order, D=f.D))
                continue
            LOG.info("K_%d%d and K_%d%d differ by %.2g of max (non-reciprocal data): fitted separately",
                     i + 1, j + 1, j + 1, i + 1, np.abs(K[:, i, j] - K[:, j, i]).max() / ref)
            for a, b in ((i, j), (j, i)):
                if kmax[a, b] > 0:
                    checks = _checks(resonances, freqs, B, a, b)
                    f = fit_retardation(t, K[:, a, b], i=a, j=b, tol=tol, max_order=max_order, check_passive=False,
                                        resonance_checks=checks, resonance_tol=resonance_tol)
                    if refit:
                        f, a_inf = _refit(f, t, K[:, a, b], freqs[sel], A[sel, a, b], B[sel, a, b],
                                          mass_scale=mass[a, b], check_passive=False, checks=checks,
                                          resonance_tol=resonance_tol)
                        if a_inf is not None:
                            A_inf[a, b] = a_inf
                    fits.append(f)
    for i in range(6):  # pairs with no significant memory: symmetric A∞ where the data are
        for j in range(i + 1, 6):
            if abs(A_inf[i, j] - A_inf[j, i]) <= symmetry_tol * max(abs(A_inf[i, j]), abs(A_inf[j, i]), 1e-300):
                A_inf[i, j] = A_inf[j, i] = 0.5 * (A_inf[i, j] + A_inf[j, i])
    notes = []
    for i in range(6):  # (b) of the docstring: A∞_ii where the lightly damped response is sensitive to it
        here = sorted((r for r in resonances if r.dof == i and not (refit and not lo <= r.omega_n <= hi)),
                      key=lambda r: r.zeta)
        if not here:
            continue
        r = here[0]
        wn = float(r.omega_n)
        phi = np.asarray(r.mode, dtype=float) if np.any(r.mode) else np.eye(6)[i]
        Dp = np.zeros((6, 6), dtype=complex)
        for f in fits:
            Dp[f.i, f.j] += f.freq_response(np.array([wn]))[0]
        A_data = np.array([np.interp(wn, freqs, A[:, a, b]) for a in range(6) for b in range(6)]).reshape(6, 6)
        gap = float(phi @ (A_data - A_inf - Dp.imag / wn) @ phi) / phi[i] ** 2  # modal added mass: data − model
        spread = (float(a_w[sel, i, i].min()), float(a_w[sel, i, i].max()))
        notes.append(f"A_inf[{i},{i}] = {A_inf[i, i] + gap:.6g} (band mean {A_inf[i, i]:.6g}, Ogilvie spread "
                     f"{spread[0]:.6g}..{spread[1]:.6g}) so that the model's modal added mass equals the data's at "
                     f"ω_n = {wn:.4g} rad/s, ζ = {r.zeta:.3g}")
        LOG.info("radiation: %s", notes[-1])
        A_inf[i, i] += gap
    n = sum(f.order for f in fits)
    A_r, B_r, C_r, D_r = np.zeros((n, n)), np.zeros((n, 6)), np.zeros((6, n)), np.zeros((6, 6))
    o = 0
    for f in fits:
        D_r[f.i, f.j] += f.D
        A_r[o:o + f.order, o:o + f.order] = f.A
        B_r[o:o + f.order, f.j] = f.B.ravel()
        C_r[f.i, o:o + f.order] = f.C.ravel()
        o += f.order
    return RadiationModel(fits=tuple(fits), A_r=A_r, B_r=B_r, C_r=C_r, D_r=D_r, A_inf=A_inf, t=t, K=K,
                          notes=tuple(notes))


def added_mass_infinity_ss(model: RadiationModel, freqs: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Second A∞ route: A∞(ω) = A(ω) − Im{D_p(iω)}/ω from the fitted state space (eq 71); (nw, 6, 6)."""
    D = model.freq_response(freqs)
    return np.asarray(A) - D.imag / np.asarray(freqs)[:, None, None]


__all__.append("added_mass_infinity_ss")


def viscous_ramp(omega: np.ndarray, *, b: np.ndarray, omega_v: float) -> np.ndarray:
    """B_ii^visc(ω) = b_i (1 − ω/Ω_v) for ω ≤ Ω_v, else 0 (eqs 81–83); (n, 6) for b (6,)."""
    if not omega_v > 0:
        raise ValueError(f"omega_v must be a positive frequency in rad/s, got {omega_v!r}")
    b = np.asarray(b, dtype=float)
    if np.any(b < 0):
        raise ValueError(f"b must be >= 0 (a damping), got {b.tolist()}")
    w = np.asarray(omega, dtype=float)[:, None]
    return np.where(w <= omega_v, b[None] * (1 - w / omega_v), 0.0)


def viscous_exponential(omega: np.ndarray, *, b: np.ndarray, lam: float) -> np.ndarray:
    """B_ii^visc(ω) = b_i exp(−λω) (eq 84), λ > 0 in s; (n, 6) for b (6,)."""
    if not lam > 0:
        raise ValueError(f"lam must be > 0 s, got {lam!r}")
    return np.asarray(b, dtype=float)[None] * np.exp(-lam * np.asarray(omega, dtype=float)[:, None])
