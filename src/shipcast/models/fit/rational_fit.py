"""Rational fits of a force RAO, H(s) = N(s)/D(s), weighted by a sea spectrum over a band.

The report (chapter 3) drives its force transfer functions by the wave elevation; for a database the
same low-order rational functions of s are fitted to the database's complex force RAO in the frequency
domain (:func:`fit_force_rao`).  The fit is the report's method applied to numbers instead of
formulas; :class:`ForceFit` carries its errors.  Pure math (numpy/scipy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .fit_report import DatabaseModelError

__all__ = ["ForceFit", "fit_force_rao", "MAX_ORDER"]

#: the highest order of a force fit (six second-order sections)
MAX_ORDER = 12


@dataclass(frozen=True)
class ForceFit:
    """A rational fit H(s) = N(s)/D(s) (proper, real coefficients) of a force RAO over a band.

    ``num``, ``den``: polynomial coefficients in s' = s/``omega_scale``, highest power first,
    ``den`` monic (so H(s) = polyval(num, s')/polyval(den, s')), N/m or N·m/m.
    ``poles`` (rad/s, all with negative real part), ``band`` (lo, hi) rad/s, ``weighted_error``
    = √(Σ S|H − F|² / Σ S|F|²) on the fit grid (S the weighting spectrum), ``max_rel_error``
    = max |H − F|/|F| over the grid points with S ≥ 10 % of its peak, ``n_iter`` iterations.
    """

    dof: str
    order: int
    num: np.ndarray
    den: np.ndarray
    omega_scale: float
    poles: np.ndarray
    band: tuple[float, float]
    weighted_error: float
    max_rel_error: float
    n_iter: int
    zero_at_origin: bool = False

    def __call__(self, omega) -> np.ndarray:
        """H(iω) for ``omega`` rad/s (complex, same shape)."""
        s = 1j * np.asarray(omega, dtype=float) / self.omega_scale
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def realisation(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(A (n, n), b (n,), c (n,), d): ż = A z + b η, F = c·z + d η, time in s (controllable form)."""
        n, w = self.order, self.omega_scale
        den = self.den
        num = np.concatenate([np.zeros(n + 1 - self.num.size), self.num])
        d = float(num[0])
        rem = num[1:] - d * den[1:]  # strictly proper remainder, powers s'^{n-1} .. s'^0
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1] = -den[1:][::-1]  # z_n' = -d0 z1 - ... - d_{n-1} z_n + η
        b = np.zeros(n)
        b[-1] = 1.0
        c = rem[::-1].copy()
        return w * A, w * b, c, d

    def integral_realisation(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A (n, n), b (n,), c (n,)): ż = A z + b η, ∫F dt = c·z, the realisation of H(s)/s, time in s.

        Only for a fit with ``zero_at_origin`` (N(0) = 0, so H(s)/s = Ñ(s')/(ω_s D(s')) is proper, and
        strictly so): the force of a DOF without restoring enters its equation of motion integrated once.
        ``c·(A z + b η)`` is the force itself.
        """
        if not self.zero_at_origin:
            raise DatabaseModelError(f"the {self.dof} force fit has no zero at s = 0: H(s)/s has a pole there")
        n, w = self.order, self.omega_scale
        num = np.concatenate([np.zeros(n + 1 - self.num.size), self.num])[:-1]  # Ñ: N(s') = s' Ñ(s'), degree n-1
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1] = -self.den[1:][::-1]
        b = np.zeros(n)
        b[-1] = 1.0
        c = num[::-1] / w
        return w * A, w * b, c


def _sections_to_den(p: np.ndarray) -> np.ndarray:
    """Monic denominator ∏ (s'² + e^{p_2k} s' + e^{p_2k+1}): every section stable by construction."""
    d = np.array([1.0])
    ab = np.exp(np.clip(p, -30.0, 30.0))
    for k in range(p.size // 2):
        # np.convolve, not np.polymul: the same products (polymul convolves after wrapping both in poly1d and
        # trimming leading zeros, of which a monic section has none), without the wrapping that made this the
        # largest cost of a force fit (called once per residual evaluation of least_squares)
        d = np.convolve(d, np.array([1.0, ab[2 * k], ab[2 * k + 1]]))
    return d


def _den_to_sections(den: np.ndarray) -> np.ndarray:
    """Section parameters of a stable monic ``den`` of even degree (real roots paired by size)."""
    r = np.roots(den)
    cpx = sorted([z for z in r if z.imag > 1e-12], key=lambda z: abs(z))
    real = sorted([z.real for z in r if abs(z.imag) <= 1e-12])
    secs = [(-2 * z.real, abs(z) ** 2) for z in cpx]
    secs += [(-(real[i] + real[i + 1]), real[i] * real[i + 1]) for i in range(0, len(real) - 1, 2)]
    return np.log(np.maximum(np.array(secs, dtype=float).ravel(), 1e-12))


def fit_force_rao(omega: np.ndarray, F: np.ndarray, weight: np.ndarray, *, order: int, omega_scale: float,
                  dof: str = "", sk_iter: int = 40, min_pole: float | None = None,
                  max_pole: float | None = None, zero_at_origin: bool = False) -> ForceFit:
    """Weighted least-squares rational fit of the complex ``F`` (n,) at ``omega`` (n,) rad/s.

    Minimises Σ w_k |H(iω_k) − F_k|² over H = N/D with D monic of even degree ``order`` written
    as a product of second-order sections s'² + a s' + b with a ∈ [0.05, 50], b ∈ [0.01, 100]
    (so every fit is stable and no pole is slower than 0.025 ``omega_scale``), N of degree ``order`` (proper), s' = s/``omega_scale``.  Variable projection: for a
    given D the numerator is the linear least-squares solution, and Levenberg–Marquardt runs on
    the section parameters alone (trust-region reflective, bounded), from a Sanathanan–Koerner linearised solution (unstable roots
    reflected) and from a fixed grid of starts (sections at 0.5, 1, 2 × ``omega_scale`` with damping
    0.3 and 0.8); the best local minimum is kept.  Deterministic.

    ``min_pole`` (rad/s): instead, each section is parametrised by its natural frequency ωn ∈
    [``min_pole``/0.382, ``max_pole``] and damping ratio ζ ∈ [0.1, 1.5], so every pole (a real
    root ≥ 0.382 ωn) is at least ``min_pole`` from the origin and no complex pair is lightly damped
    or faster than ``max_pole``: no slow or sharp pole with a large residue outside the band.

    ``zero_at_origin``: N(0) = 0 (the constant coefficient of N is left out), so H(0) = 0 and H(s)/s is
    proper: for the force on a DOF without restoring (sway, yaw, surge), whose equation of motion the
    model integrates once (:meth:`ForceFit.integral_realisation`).  Every wave force of linear theory
    vanishes as ω → 0 on these DOFs (they are the long-wave limits of a pressure gradient).
    """
    if not (isinstance(order, (int, np.integer)) and 2 <= order <= MAX_ORDER and order % 2 == 0):
        raise DatabaseModelError(f"force_order must be an even integer in [2, {MAX_ORDER}], got {order!r}")
    omega = np.asarray(omega, dtype=float)
    F = np.asarray(F, dtype=complex)
    w = np.sqrt(np.maximum(np.asarray(weight, dtype=float), 0.0))
    scale = float(np.max(np.abs(F)))
    if not scale > 0:
        raise DatabaseModelError(f"force RAO of {dof or 'this DOF'} is zero over the band: nothing to fit")
    Fn = F / scale
    s = 1j * omega / omega_scale
    n = order
    V = np.vander(s, n + 1)  # columns s^n .. s^0
    Vn = V[:, :-1] if zero_at_origin else V  # numerator basis (no s^0 column: N(0) = 0)
    br = np.concatenate([(Fn * w).real, (Fn * w).imag])

    def numerator(den):
        Vd = Vn / np.polyval(den, s)[:, None] * w[:, None]
        Ar = np.vstack([Vd.real, Vd.imag])
        num, *_ = np.linalg.lstsq(Ar, br, rcond=None)
        return num, Ar @ num - br

    # Sanathanan–Koerner seed
    den = np.zeros(n + 1)
    den[0] = 1.0
    for _ in range(sk_iter):
        sw = w / np.abs(np.polyval(den, s))
        Amat = np.hstack([Vn, -Fn[:, None] * V[:, 1:]]) * sw[:, None]
        rhs = Fn * s**n * sw
        sol, *_ = np.linalg.lstsq(np.vstack([Amat.real, Amat.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None)
        r = np.roots(np.concatenate([[1.0], sol[Vn.shape[1]:]]))
        r = np.where(r.real > -1e-6, -np.abs(r.real) - 1e-6 + 1j * r.imag, r)
        den = np.real(np.poly(r))
    starts = [_den_to_sections(den)]
    for wn in (0.5, 1.0, 2.0):
        for z in (0.3, 0.8):
            starts.append(np.log(np.tile([2 * z * wn, wn**2], n // 2) * np.repeat(np.linspace(1.0, 1.5, n // 2), 2)))
    # bounds: a = 2ζωn ∈ [0.05, 50], b = ωn² ∈ [0.01, 100] (s' units): no pole slower than 0.025 ωs
    lo = np.log(np.tile([0.05, 0.01], n // 2))
    hi = np.log(np.tile([50.0, 100.0], n // 2))
    to_p = lambda p: p  # noqa: E731
    if min_pole is not None:  # q = (log ζ, log ωn) per section: p = (log 2ζωn, log ωn²)
        def to_p(q):
            p = np.empty_like(q)
            p[0::2] = math.log(2.0) + q[0::2] + q[1::2]
            p[1::2] = 2.0 * q[1::2]
            return p
        wn_lo = min_pole / 0.382 / omega_scale
        wn_hi = max(10.0 if max_pole is None else max_pole / omega_scale, 2 * wn_lo)
        lo = np.log(np.tile([0.1, wn_lo], n // 2))
        hi = np.log(np.tile([1.5, wn_hi], n // 2))
        starts = [np.stack([p[0::2] - math.log(2.0) - 0.5 * p[1::2], 0.5 * p[1::2]], axis=1).ravel() for p in starts]
    best = None
    nfev = 0
    for p0 in starts:
        p0 = np.clip(p0, lo + 1e-9, hi - 1e-9)
        r = least_squares(lambda p: numerator(_sections_to_den(to_p(p)))[1], p0, bounds=(lo, hi), max_nfev=200 * n)
        nfev += r.nfev
        if best is None or r.cost < best.cost:
            best = r
    den = _sections_to_den(to_p(best.x))
    num, _ = numerator(den)
    num = num * scale
    if zero_at_origin:
        num = np.concatenate([num, [0.0]])
    H = np.polyval(num, s) / np.polyval(den, s)
    wt = w**2
    werr = float(np.sqrt(np.sum(wt * np.abs(H - F) ** 2) / np.sum(wt * np.abs(F) ** 2)))
    strong = wt >= 0.1 * wt.max()
    mrel = float(np.max(np.abs(H[strong] - F[strong]) / np.abs(F[strong])))
    poles = np.roots(den) * omega_scale
    return ForceFit(dof=dof, order=n, num=num, den=den, omega_scale=float(omega_scale), poles=poles,
                    band=(float(omega[0]), float(omega[-1])), weighted_error=werr, max_rel_error=mrel, n_iter=nfev,
                    zero_at_origin=bool(zero_at_origin))
