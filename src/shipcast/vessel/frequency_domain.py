"""Frequency-domain motions of a vessel database and their comparison with its own RAOs.

    X(ω) = [−ω²(MRB + A(ω)) + iω(B(ω) + Bv(ω)) + C]⁻¹ F(ω)        (eq 61 at one frequency)

with the conventions of ``database.py`` (e^{+iωt}, b axes, one reference point).
``compare`` gives the error measures used everywhere in shipcast's vessel validation:
over the frequencies where |ref| > 10 % of its maximum, the largest relative amplitude
error and the largest absolute phase error (deg).

Pure math.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .database import DOFS, VesselDatabase, dof_index

__all__ = ["solve_rao", "solve_with", "Agreement", "compare", "fd_vs_db"]


def solve_with(*, omega: np.ndarray, M: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray,
               F: np.ndarray) -> np.ndarray:
    """X (n, 6) for ``omega`` (n,) rad/s, ``M``/``C`` (6, 6), ``A``/``B`` (n, 6, 6) (B includes any Bv), ``F`` (n, 6)."""
    omega = np.asarray(omega, dtype=float)
    H = (-omega[:, None, None] ** 2 * (M[None] + A) + 1j * omega[:, None, None] * B + C[None])
    return np.linalg.solve(H, np.asarray(F, dtype=complex)[..., None])[..., 0]


def solve_rao(db: VesselDatabase, *, omega, heading: float, speed: float = 0.0, viscous: bool = True) -> np.ndarray:
    """Motion RAOs (n, 6) from the database's own MRB, A(ω), B(ω), Bv(ω), C and force RAOs.

    ``omega`` (n,) rad/s within the database range, ``heading`` rad (β), ``speed`` m/s.
    ``viscous=False`` leaves out Bv (the "naive" potential-only solve).
    """
    omega = np.asarray(omega, dtype=float).reshape(-1)
    mats = db.matrices(omega=omega, speed=speed)
    F = db.rao("force", omega=omega, heading=heading, speed=speed)
    B = mats["B"] + (mats["Bv"] if viscous else 0.0)
    return solve_with(omega=omega, M=db.mrb, A=mats["A"], B=B, C=mats["C"], F=F)


@dataclass(frozen=True)
class Agreement:
    """Largest relative amplitude error, largest |phase error| (deg) and how many frequencies counted."""

    amp_rel_err: float
    phase_err_deg: float
    n_freqs: int


def compare(x: np.ndarray, ref: np.ndarray, *, threshold: float = 0.1) -> Agreement:
    """Errors of ``x`` against ``ref`` (complex, (n,)) where |ref| > ``threshold``·max|ref|."""
    x = np.asarray(x)
    ref = np.asarray(ref)
    if x.shape != ref.shape:
        raise ValueError(f"x and ref must have the same shape, got {x.shape} and {ref.shape}")
    a = np.abs(ref)
    sel = a > threshold * a.max() if a.max() > 0 else np.zeros(a.shape, bool)
    if not np.any(sel):
        return Agreement(float("nan"), float("nan"), 0)
    amp = float(np.max(np.abs(np.abs(x[sel]) / a[sel] - 1.0)))
    ph = float(np.degrees(np.max(np.abs(np.angle(x[sel] / ref[sel])))))
    return Agreement(amp, ph, int(sel.sum()))


def fd_vs_db(db: VesselDatabase, *, omega, headings, speed: float = 0.0, dofs=("heave", "roll", "pitch"),
             viscous: bool = True) -> dict[str, dict[float, Agreement]]:
    """``{dof: {heading_rad: Agreement}}`` of ``solve_rao`` against the database motion RAOs."""
    out: dict[str, dict[float, Agreement]] = {d: {} for d in dofs}
    for h in headings:
        X = solve_rao(db, omega=omega, heading=h, speed=speed, viscous=viscous)
        R = db.rao("motion", omega=omega, heading=h, speed=speed)
        for d in dofs:
            k = dof_index(d)
            out[d][float(h)] = compare(X[:, k], R[:, k])
    return out
