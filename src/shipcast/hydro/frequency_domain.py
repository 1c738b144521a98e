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


def coupled_dofs(db: VesselDatabase, dof: int, *, rel: float = 1e-6) -> np.ndarray:
    """Indices of the DOFs coupled to ``dof`` through MRB, A(ω), B(ω) or C (connected component).

    Two DOFs couple when |X_ij| > ``rel``·√(|X_ii X_jj|) at any frequency for some matrix X.
    """
    mats = [db.mrb[None], db.added_mass[0], db.damping[0], db.restoring[0][None]]
    adj = np.eye(6, dtype=bool)
    for X in mats:
        d = np.sqrt(np.abs(np.einsum("wii->wi", X)))
        ref = np.einsum("wi,wj->wij", d, d).max(axis=0)
        adj |= (np.abs(X).max(axis=0) > rel * np.maximum(ref, 1e-300))
    comp = {dof}
    while True:
        new = comp | {j for i in comp for j in np.flatnonzero(adj[i] | adj[:, i])}
        if new == comp:
            return np.array(sorted(comp))
        comp = new


def free_decay_fd(db: VesselDatabase, *, dof: str, x0: float, t: np.ndarray, Bv: np.ndarray | None = None,
                  omega_max: float = 20.0, d_omega: float = 4e-3) -> np.ndarray:
    """Free decay of the *frequency-domain* model: η_dof(t) (n,) after release from η_dof(0) = ``x0``.

    From the Laplace transform of eq (61) with η(0) = η0, ν(0) = 0 and no memory before t = 0,
    η(iω) = [−ω²(M + A(ω)) + iω(B(ω) + Bv) + C]⁻¹ [iω(M + A(ω)) + B(ω) + Bv] η0, which uses only
    the database's A(ω), B(ω) (A∞ drops out).  η(t) = (2/π) ∫₀^∞ Re η(iω) cos ωt dω for t > 0
    (a causal signal), trapezoid on ``d_omega`` up to ``omega_max`` rad/s, over the DOFs coupled
    to ``dof`` (``coupled_dofs``; heave–pitch for a ship at zero speed).  Outside the data, A
    is held at its end values, B(0) = 0 (eq 78) and B = β/ω³ above the last frequency (eq 80).
    ``t`` (n,) s > 0.
    """
    from .radiation import damping_on_grid, tail_coefficients

    k = dof_index(dof)
    db.require("added_mass", "damping", "restoring")
    C = db.restoring[0]
    if not C[k, k] > 0:
        raise ValueError(f"dof {dof!r} has no hydrostatic stiffness (C_ii <= 0): no free decay to compute")
    idx = coupled_dofs(db, k)
    kk = int(np.flatnonzero(idx == k)[0])
    A0, B0 = db.added_mass[0], db.damping[0]
    w = np.arange(d_omega, omega_max + 0.5 * d_omega, d_omega)
    beta = tail_coefficients(db.freqs, B0)
    Bw = damping_on_grid(db.freqs, B0, w, beta=beta)
    Aw = np.empty((w.size, 6, 6))
    for i in range(6):
        for j in range(6):
            Aw[:, i, j] = np.interp(w, db.freqs, A0[:, i, j])
    Bvm = np.zeros((6, 6)) if Bv is None else np.asarray(Bv, dtype=float)
    sub = np.ix_(idx, idx)
    M = (db.mrb[None] + Aw)[:, idx][:, :, idx]
    Bt = (Bw + Bvm[None])[:, idx][:, :, idx]
    H = -w[:, None, None] ** 2 * M + 1j * w[:, None, None] * Bt + C[sub][None]
    eta0 = np.zeros(idx.size)
    eta0[kk] = x0
    rhs = (1j * w[:, None, None] * M + Bt) @ eta0
    Y = np.linalg.solve(H, rhs[..., None])[..., 0][:, kk]
    wts = np.full(w.size, d_omega)
    wts[-1] *= 0.5
    t = np.asarray(t, dtype=float)
    out = (2.0 / np.pi) * (np.cos(np.outer(t, w)) @ (Y.real * wts))
    if abs(np.linalg.det(C[sub])) > 0:  # the ω = 0 end of the trapezoid (finite when C is regular)
        out += (2.0 / np.pi) * 0.5 * d_omega * np.linalg.solve(C[sub], Bvm[sub] @ eta0)[kk]
    return out


__all__ += ["free_decay_fd", "coupled_dofs"]
