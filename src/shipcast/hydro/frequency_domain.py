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

from ..units import check_number
from .database import VesselDatabase, dof_index

__all__ = ["encounter_frequency", "solve_rao", "solve_with", "Agreement", "compare", "fd_vs_db", "band_frequencies",
           "Resonance", "resonances", "gate_frequencies", "LIGHT_DAMPING", "DataResidual", "data_residual"]

#: damping ratio below which a resonance is "lightly damped" (peak amplification 1/(2ζ) > 5): the
#: validation gate samples it densely and the radiation fit must reproduce its damping
LIGHT_DAMPING = 0.1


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
class Resonance:
    """One resonance of DOF ``dof`` (0..5): the undamped mode of the DOFs coupled to it that ``dof`` dominates.

    ``omega_n`` rad/s: λ(ω_n) = ω_n² for the eigenvalue λ of (M + A(ω))⁻¹C on the coupled DOFs;
    ``mode`` (6,) its real mode shape with mode[dof] = 1 (zeros outside the coupled DOFs);
    ``inertia`` = φᵀ(M + A(ω_n))φ and ``damping`` = φᵀ(B(ω_n) + Bv)φ in ``dof``'s units (kg or kg m²;
    N s/m or N m s/rad); ``zeta`` = damping/(2 ω_n inertia).  For a DOF that nothing couples to,
    these are the diagonal C_ii = ω_n²(M_ii + A_ii(ω_n)) and ζ = (B_ii + Bv_ii)/(2ω_n(M_ii + A_ii)).
    """

    dof: int
    omega_n: float
    zeta: float
    damping: float
    inertia: float
    mode: tuple[float, ...] = (0.0,) * 6

    @property
    def half_width(self) -> float:
        """ζ ω_n, rad/s: the half-power half-width of the peak."""
        return self.zeta * self.omega_n


def _component(adj: np.ndarray, dof: int) -> np.ndarray:
    """The DOFs connected to ``dof`` through the (6, 6) boolean coupling ``adj`` (either direction), sorted."""
    comp = {dof}
    while True:
        new = comp | {j for i in comp for j in np.flatnonzero(adj[i] | adj[:, i])}
        if new == comp:
            return np.array(sorted(comp))
        comp = new


def _dominant_mode(M: np.ndarray, C: np.ndarray, kk: int) -> tuple[float, np.ndarray]:
    """(λ, φ with φ[kk] = 1) of the eigenpair of M⁻¹C whose mode has the largest share of kinetic energy in ``kk``."""
    lam, V = np.linalg.eig(np.linalg.solve(M, C))
    lam, V = lam.real, V.real
    share = V[kk] ** 2 * M[kk, kk] / np.maximum(np.einsum("ij,ik,kj->j", V, M, V), 1e-300)
    share = np.where(lam > 0, share, -1.0)
    j = int(np.argmax(share))
    return float(lam[j]), V[:, j] / V[kk, j]


def _inertia_coupled(db: VesselDatabase, dof: int, iu: int, *, rel: float = 1e-3) -> np.ndarray:
    """DOFs coupled to ``dof`` through M + A(ω) or C (connected component), |X_ij| > ``rel``·√(X_ii X_jj).

    Not ``coupled_dofs``: that one also links through B and relative to each matrix's own diagonal,
    so the round-off of a vanishing A_66 or B_66 (a cylinder's yaw) joins every DOF into one group and
    mixes a cylinder's degenerate roll and pitch modes.  The undamped modes need inertia and stiffness."""
    MA = db.mrb[None] + db.added_mass[iu]
    d = np.einsum("wii->wi", MA)
    adj = np.eye(6, dtype=bool) | np.any(np.abs(MA) > rel * np.sqrt(np.einsum("wi,wj->wij", d, d)), axis=0)
    C = db.restoring[iu]
    c = np.sqrt(np.abs(np.outer(np.diag(C), np.diag(C))))
    adj |= (c > 0) & (np.abs(C) > rel * c)
    return _component(adj, dof)


def resonances(db: VesselDatabase, *, Bv: np.ndarray | None = None, speed: float = 0.0, dofs=(2, 3, 4),
               zeta_max: float = LIGHT_DAMPING) -> tuple[Resonance, ...]:
    """The lightly damped (ζ < ``zeta_max``) resonances of ``dofs`` (``Resonance``), sorted by ω_n.

    On the DOFs coupled to each (``coupled_dofs``: sway–roll–yaw or surge–heave–pitch for a ship),
    ω_n is each downward zero crossing of λ(ω) − ω² on the data grid (λ of the mode that DOF
    dominates), refined by linear interpolation; M, A, B at ω_n linear in ω between data.  Why the
    coupled mode and not the diagonal alone: about a reference point away from the roll centre
    (a box barge's waterplane, CG 1 m below) sway–roll coupling moves the roll peak from the
    diagonal's 1.034 rad/s to 1.108 rad/s, a shift of 10 half-widths.  ``Bv`` (6, 6): the viscous
    damping the model uses (the time-domain truth's constant matrix); None takes the database's
    Bv(ω) at ω_n.  DOFs without stiffness (C_ii ≤ 0) have none.
    """
    check_number(zeta_max, name="zeta_max (a damping ratio)", kind="positive")
    db.require("added_mass", "damping", "restoring")
    iu = db.speed_index(speed)
    w = db.freqs
    C = db.restoring[iu]
    out = []
    for k in dofs:
        if not C[k, k] > 0:
            continue
        idx = _inertia_coupled(db, k, iu)
        kk = int(np.flatnonzero(idx == k)[0])
        sub = np.ix_(idx, idx)
        Csub = C[sub]
        f = np.array([_dominant_mode((db.mrb + db.added_mass[iu][j])[sub], Csub, kk)[0] for j in range(w.size)]) - w ** 2
        for j in np.flatnonzero((f[:-1] > 0) & (f[1:] <= 0)):
            wn = float(w[j] - f[j] * (w[j + 1] - w[j]) / (f[j + 1] - f[j]))
            mats = db.matrices(omega=[wn], speed=db.velocities[iu])
            Msub = (db.mrb + mats["A"][0])[sub]
            _, phi = _dominant_mode(Msub, Csub, kk)
            bv = mats["Bv"][0] if Bv is None else np.asarray(Bv, dtype=float)
            inertia = float(phi @ Msub @ phi)
            damping = float(phi @ (mats["B"][0] + bv)[sub] @ phi)
            zeta = damping / (2.0 * wn * inertia)
            mode = np.zeros(6)
            mode[idx] = phi
            if 0 < zeta < zeta_max:
                out.append(Resonance(dof=int(k), omega_n=wn, zeta=zeta, damping=damping, inertia=inertia,
                                     mode=tuple(float(x) for x in mode)))
    return tuple(sorted(out, key=lambda r: r.omega_n))


def gate_frequencies(db: VesselDatabase, *, lo: float, hi: float, peaks: tuple[Resonance, ...] = (),
                     min_count: int = 12, min_spacing: float = 0.06,
                     offsets: tuple[float, ...] = (-1.2, 0.0, 1.2)) -> np.ndarray:
    """The validation gate's frequencies (rad/s, sorted) in [lo, hi].

    The base set: the database's own frequencies thinned to ``min_spacing`` rad/s when at least
    ``min_count`` remain, else ``max(min_count, 13)`` equally spaced ones.  Then, for each
    resonance of ``peaks`` inside the band and the data, ω_n + o·ζω_n for o in ``offsets``
    (three within ±2ζω_n by default, so the gate cannot step over a peak whose half-width is
    far below the base spacing), with base frequencies closer than min|Δo|·ζω_n to one of them
    dropped (so no two frequencies are closer than the resonance points are to each other).
    """
    o = np.asarray(offsets, dtype=float)
    if o.ndim != 1 or np.unique(o[np.abs(o) <= 2.0]).size < 3:
        raise ValueError(f"offsets must hold at least three distinct values within ±2 (units of ζω_n), got {offsets!r}")
    try:
        w = band_frequencies(db, lo=lo, hi=hi)
    except ValueError:
        w = np.array([])
    sub: list[float] = []
    for x in w:
        if not sub or x - sub[-1] >= min_spacing:
            sub.append(float(x))
    if len(sub) >= min_count:
        base = np.array(sub)
    else:
        base = np.linspace(max(lo, float(db.freqs[0])), min(hi, float(db.freqs[-1])), max(min_count, 13))
    lo_ = max(lo, float(db.freqs[0]))
    hi_ = min(hi, float(db.freqs[-1]))
    extra: list[float] = []
    gaps = np.diff(np.sort(np.asarray(offsets, dtype=float)))
    for r in sorted(peaks, key=lambda r: r.zeta):  # the sharpest first: its points win a clash
        keep = min((gaps.min() if gaps.size else 1.0) * r.half_width, 0.5 * min_spacing)
        pts = [p for p in (r.omega_n + o * r.half_width for o in offsets) if lo_ <= p <= hi_]
        pts = [p for p in pts if not extra or np.min(np.abs(np.array(extra) - p)) >= keep]  # e.g. roll = pitch of a cylinder
        if not pts:
            continue
        base = base[np.min(np.abs(base[:, None] - np.array(pts)[None]), axis=1) >= keep]
        extra.extend(pts)
    return np.unique(np.concatenate([base, np.array(extra, dtype=float)]))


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


@dataclass(frozen=True)
class DataResidual:
    """What the database's own motion RAO X_db leaves unbalanced in one row k of the file's equations.

    Z(ω) = (F − H(ω) X_db)_k / X_db,k with H = −ω²(M + A) + iω(B + Bv) + C: the impedance
    (N/m, N·m/rad) the file would need in that row for its RAOs to solve it.  At the frequency
    ``omega_peak`` (rad/s) of max |X_db,k| among those compared: ``missing_damping`` = Im Z/ω
    (N s/m, N m s/rad; > 0 a dissipation the RAOs carry and the file lacks), ``file_damping`` =
    B_kk + Bv_kk there, ``missing_stiffness`` = Re Z (an inertia/stiffness difference), and
    ``kind``: "damping" when the residual is dissipative and at least as large as its real part
    at the peak, else "balance".
    """

    dof: int
    omega_peak: float
    missing_damping: float
    file_damping: float
    missing_stiffness: float
    kind: str


def data_residual(db: VesselDatabase, *, omega, heading: float, dof: int, speed: float = 0.0,
                  Bv: np.ndarray | None = None, threshold: float = 0.1) -> DataResidual:
    """``DataResidual`` of DOF ``dof`` (0..5) at ``heading`` (rad, β) over ``omega`` (n,) wave frequencies rad/s,
    where |X_db,k| > ``threshold``·max; ``Bv`` (6, 6) as in ``solve_rao``."""
    db.require("motion_rao", "force_rao")
    omega = np.asarray(omega, dtype=float).reshape(-1)
    we = encounter_frequency(omega, heading=heading, speed=speed, g=db.g)
    mats = db.matrices(omega=we, speed=speed)
    Bvis = mats["Bv"] if Bv is None else np.asarray(Bv, dtype=float)[None]
    H = (-we[:, None, None] ** 2 * (db.mrb[None] + mats["A"]) + 1j * we[:, None, None] * (mats["B"] + Bvis)
         + mats["C"][None])
    F = db.rao("force", omega=omega, heading=heading, speed=speed)
    X = db.rao("motion", omega=omega, heading=heading, speed=speed)
    xk = X[:, dof]
    a = np.abs(xk)
    sel = np.flatnonzero(a > threshold * a.max())
    p = int(sel[np.argmax(a[sel])])
    Z = (F[p, dof] - (H[p] @ X[p])[dof]) / xk[p]
    b_file = float(mats["B"][p, dof, dof] + Bvis[min(p, Bvis.shape[0] - 1), dof, dof])
    miss_b = float(Z.imag / we[p])
    kind = "damping" if (miss_b > 0 and abs(Z.imag) >= abs(Z.real)) else "balance"
    return DataResidual(dof=int(dof), omega_peak=float(omega[p]), missing_damping=miss_b, file_damping=b_file,
                        missing_stiffness=float(Z.real), kind=kind)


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
    return _component(adj, dof)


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
