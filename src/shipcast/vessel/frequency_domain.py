"""Frequency-domain motions of a vessel database and their comparison with its own RAOs.

    X(ω) = [−ω_e²(MRB + A(ω_e)) + iω_e(B(ω_e) + Bv) + C]⁻¹ F(ω, β)        (eq 61 at one frequency)

with the conventions of ``database.py`` (e^{+iωt}, b axes, one reference point).  The RAO
axes are the *wave* frequency ω; the hydrodynamic matrices are functions of the frequency
of the motion, which at forward speed U is the encounter frequency
ω_e = ω − ω²U cos β / g (β = π head seas, ω_e > ω).  At U = 0, ω_e = ω.  (Established on
the S-175: with ω_e the FD solve reproduces the VERES heave/pitch RAOs at every speed to
< 0.3 %; with ω it misses by up to a factor 3 at 180°.  See docs/validation_vessel.md.)

``compare`` gives the error measures used everywhere in shipcast's vessel validation:
over the frequencies where |ref| > 10 % of its maximum, the largest relative amplitude
error and the largest absolute phase error (deg).

Pure math.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .database import VesselDatabase, dof_index

__all__ = ["encounter_frequency", "solve_rao", "solve_with", "Agreement", "compare", "fd_vs_db", "band_frequencies"]


def encounter_frequency(omega, *, heading: float, speed: float, g: float = 9.81) -> np.ndarray:
    """ω_e = ω − ω² U cos β / g for wave frequencies ``omega`` (rad/s), β ``heading`` (rad), U ``speed`` (m/s)."""
    omega = np.asarray(omega, dtype=float)
    return omega - omega ** 2 * speed * np.cos(heading) / g


def solve_with(*, omega: np.ndarray, M: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray,
               F: np.ndarray) -> np.ndarray:
    """X (n, 6) for ``omega`` (n,) rad/s, ``M``/``C`` (6, 6), ``A``/``B`` (n, 6, 6) (B includes any Bv), ``F`` (n, 6)."""
    omega = np.asarray(omega, dtype=float)
    H = (-omega[:, None, None] ** 2 * (M[None] + A) + 1j * omega[:, None, None] * B + C[None])
    return np.linalg.solve(H, np.asarray(F, dtype=complex)[..., None])[..., 0]


def solve_rao(db: VesselDatabase, *, omega, heading: float, speed: float = 0.0, viscous: bool = True,
              Bv: np.ndarray | None = None) -> np.ndarray:
    """Motion RAOs (n, 6) from the database's own MRB, A, B, Bv, C and force RAOs.

    ``omega`` (n,) *wave* frequencies, rad/s; ``heading`` rad (β); ``speed`` m/s.  A, B and
    Bv are taken at the encounter frequency (module doc), F at the wave frequency.
    ``viscous=False`` leaves out Bv (the potential-only solve); ``Bv`` (6, 6) replaces the
    database's Bv(ω) by one constant matrix (what the time-domain truth uses).
    Raises ``ExtrapolationError`` where ω_e leaves the database's frequency range.
    """
    omega = np.asarray(omega, dtype=float).reshape(-1)
    we = encounter_frequency(omega, heading=heading, speed=speed, g=db.g)
    mats = db.matrices(omega=we, speed=speed)
    F = db.rao("force", omega=omega, heading=heading, speed=speed)
    if not viscous:
        Bvis = 0.0
    elif Bv is not None:
        Bvis = np.asarray(Bv, dtype=float)[None]
    else:
        Bvis = mats["Bv"]
    return solve_with(omega=we, M=db.mrb, A=mats["A"], B=mats["B"] + Bvis, C=mats["C"], F=F)


def band_frequencies(db: VesselDatabase, *, lo: float = 0.3, hi: float = 1.5) -> np.ndarray:
    """The database's own frequencies within [lo, hi] rad/s (comparisons there need no interpolation)."""
    w = db.freqs[(db.freqs >= lo - 1e-12) & (db.freqs <= hi + 1e-12)]
    if w.size == 0:
        raise ValueError(f"the database has no frequency in [{lo:g}, {hi:g}] rad/s (range {db.freqs[0]:g}..{db.freqs[-1]:g})")
    return w


@dataclass(frozen=True)
class Agreement:
    """Largest relative amplitude error, largest |phase error| (deg) and how many frequencies counted."""

    amp_rel_err: float
    phase_err_deg: float
    n_freqs: int

    def as_dict(self, prefix: str) -> dict:
        return {f"{prefix}_amp_rel_err": self.amp_rel_err, f"{prefix}_phase_err_deg": self.phase_err_deg}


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
             viscous: bool = True, Bv: np.ndarray | None = None) -> dict[str, dict[float, Agreement]]:
    """``{dof: {heading_rad: Agreement}}`` of ``solve_rao`` against the database motion RAOs."""
    out: dict[str, dict[float, Agreement]] = {d: {} for d in dofs}
    for h in headings:
        X = solve_rao(db, omega=omega, heading=h, speed=speed, viscous=viscous, Bv=Bv)
        R = db.rao("motion", omega=omega, heading=h, speed=speed)
        for d in dofs:
            k = dof_index(d)
            out[d][float(h)] = compare(X[:, k], R[:, k])
    return out
