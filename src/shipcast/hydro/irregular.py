"""Irregular frequencies of a BEM database: found, repaired, and said so.

A panel code without a lid on the interior free surface (WAMIT's default, ShipX's older runs) has, at the
eigenfrequencies of the interior sloshing problem, solutions that are wrong: the added mass and damping jump
over one or two frequencies of the grid, and the damping can turn negative.  They lie above the waves a ship
meets (for a hull of beam B and draft T, the first is near ω² ≈ g k coth(kT) with k ≈ π/B, ~2-4 rad/s for
ships), but one negative damping is enough to make the radiation memory non-passive.

Found (:func:`find_irregular_frequencies`), on the diagonal of A(ω) and B(ω) of every speed:

* *negative damping*: B_ii(ω) < −``negative_tol``·max_ω |B_ii| (the energy radiated is ≥ 0);
* *spikes*, at ω ≥ ``omega_min``: |X(ω_k) − m_k| > ``spike_tol``·max_ω |m| where m is the running median
  of X over ``window`` frequencies (7: a feature of ≤ 3 frequencies is gone from it, a smooth curve is left
  as is, since the median of a monotone window is its centre), and the point must stick out from *both*
  neighbours, each by more than ``spike_tol`` of max (one neighbour at the ends).  The running median
  clips a smooth peak by its curvature over the window: on the supply vessel's and the S-175's grids
  (0.05-0.6 rad/s apart above 1 rad/s) up to 0.089 and 0.085 of max (their B_66 peaks), on a 12-frequency
  box barge 0.51 (its pitch damping peak over 3 points); ``spike_tol`` = 0.2 stays twice above the ship
  grids, and the two-sided test keeps a peak resolved by a few points, whose neighbour on one side is
  near it, from being taken for a spike (a narrow feature of two frequencies is then found only when
  one of them has negative damping).
  ``omega_min`` (:func:`lowest_irregular_frequency`) keeps the test off the low-frequency end, where a
  coarse grid puts real features (the heave and pitch added mass of the S-175 and the supply vessel turn
  over between 0.1 and 0.25 rad/s: 16-22 % of max against the running median) and where no irregular
  frequency can be.

The lowest irregular frequency of a hull of overall beam B: the interior Dirichlet problem on the
waterplane has its first wavenumber k ≥ π/B (the waterplane lies inside a B-wide strip, and Dirichlet
eigenvalues fall as the domain grows), and ω² = g k coth(kT) ≥ g k, so ω_irr ≥ √(gπ/B) (1.3 rad/s for the
19-m supply vessel, 0.8 rad/s for a 46-m FPSO).  :func:`lowest_irregular_frequency` takes 0.8 of it.

Repaired (:func:`repair_irregular_frequencies`) by one of two methods:

* ``"remove"``: the affected frequencies are dropped from every array of the database (A, B, Bv, the
  RAOs), so that the database's linear interpolation bridges them from the neighbours;
* ``"cut"``: everything from the first affected frequency up is dropped; the radiation memory then takes
  its high-frequency tail β/ω³ from the last frequencies kept (Fossen & Smogeli eq 80) and A∞ from
  Ogilvie's relation over the band (``shipcast.hydro.radiation``), which is consistent with the tail.

``"auto"`` cuts when the affected frequencies include the last one or make up more than half of those above
the first, and removes them otherwise.  Detection is repeated on the repaired data until it finds nothing
(a wide feature shows its edges only once its centre is gone).

:meth:`FrequencyRepair.energy_fraction` is the share of a sea spectrum's energy over the frequency intervals
whose data were replaced (between the kept neighbours of a removed frequency; above the last kept frequency
for a cut): a repair where the sea has energy changes the motions the run scores, and callers refuse it at
≥ ``WAVE_BAND_ENERGY`` (1 %).  Pure math: no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Literal

import numpy as np
from scipy.ndimage import median_filter

from ..units import check_number
from .database import DOFS, VesselDatabase, VesselDataError

__all__ = ["IrregularFrequency", "FrequencyRepair", "find_irregular_frequencies", "repair_irregular_frequencies",
           "IrregularFrequencyError", "WAVE_BAND_ENERGY", "lowest_irregular_frequency", "repaired_or_refused",
           "with_injected_spikes"]

#: the share of the sea's energy (m0) over the repaired intervals above which a repair is refused
WAVE_BAND_ENERGY = 0.01
Method = Literal["auto", "remove", "cut"]


class IrregularFrequencyError(VesselDataError):
    """A database whose irregular frequencies may not be repaired (strict mode, or a repair in the wave band)."""


@dataclass(frozen=True)
class IrregularFrequency:
    """One finding: ``entry`` (e.g. ``"B_22"``), ``dof`` name, ``kind`` ("negative damping" or "spike"),
    ``omega_rad_s``, grid ``index`` (of the data as loaded), ``size``: the deviation (or the negative value)
    relative to max_ω |X| of the entry (-)."""

    entry: str
    dof: str
    kind: str
    omega_rad_s: float
    index: int
    size: float

    def to_dict(self) -> dict:
        return {"entry": self.entry, "dof": self.dof, "kind": self.kind, "omega_rad_s": self.omega_rad_s,
                "index": self.index, "size": self.size}


@dataclass(frozen=True)
class FrequencyRepair:
    """What :func:`repair_irregular_frequencies` did: ``method`` ("none", "remove" or "cut"), the
    ``findings``, the ``removed_rad_s`` frequencies and the ``intervals`` (lo, hi) rad/s whose data are now
    interpolated (hi = inf above a cut)."""

    method: str
    findings: tuple[IrregularFrequency, ...] = ()
    removed_rad_s: tuple[float, ...] = ()
    intervals: tuple[tuple[float, float], ...] = ()

    @property
    def repaired(self) -> bool:
        return bool(self.removed_rad_s)

    def energy_fraction(self, spectrum: Callable[[np.ndarray], np.ndarray], *, omega_max: float = 30.0,
                        n: int = 30001) -> float:
        """∫ S over ``intervals`` / ∫₀^∞ S (-) for a wave spectrum ``spectrum(ω)`` (m²s, ω rad/s), by the
        trapezoid rule on ``n`` points up to ``omega_max`` rad/s (JONSWAP's ω⁻⁵ tail leaves < 1e-6 beyond)."""
        if not self.intervals:
            return 0.0
        w = np.linspace(0.0, omega_max, n)
        S = np.nan_to_num(np.asarray(spectrum(np.maximum(w, 1e-9)), dtype=float))
        total = np.trapezoid(S, w)
        if not total > 0:
            return 0.0
        part = sum(np.trapezoid(np.where((w >= lo) & (w <= hi), S, 0.0), w) for lo, hi in self.intervals)
        return float(part / total)

    def summary_line(self) -> str:
        """One line: what was repaired, where (for the run's warning)."""
        if not self.repaired:
            return "no irregular frequencies found"
        kinds = sorted({f"{f.kind} in {f.entry}" for f in self.findings})
        how = ("removed and interpolated" if self.method == "remove"
               else f"data cut above {self.intervals[0][0]:.3g} rad/s (β/ω³ tail)")
        return (f"irregular frequencies repaired ({how}): {len(self.removed_rad_s)} frequencies "
                f"{_fmt(self.removed_rad_s)} rad/s; {'; '.join(kinds[:6])}{' ...' if len(kinds) > 6 else ''}")

    def table(self) -> list[str]:
        """The repair as lines of a table: one row per finding."""
        if not self.findings:
            return ["irregular frequencies: none found"]
        lines = [f"irregular frequencies: {self.method} ({len(self.removed_rad_s)} frequencies replaced; "
                 + ", ".join(f"{lo:.3g}..{'inf' if not np.isfinite(hi) else f'{hi:.3g}'}" for lo, hi in self.intervals)
                 + " rad/s now interpolated)",
                 f"  {'entry':<6s} {'dof':<6s} {'kind':<17s} {'omega rad/s':>11s} {'size':>8s}"]
        for f in self.findings:
            lines.append(f"  {f.entry:<6s} {f.dof:<6s} {f.kind:<17s} {f.omega_rad_s:11.4g} {f.size:8.3g}")
        return lines

    def to_dict(self) -> dict:
        return {"method": self.method, "removed_rad_s": list(self.removed_rad_s),
                "intervals_rad_s": [[lo, hi if np.isfinite(hi) else None] for lo, hi in self.intervals],
                "findings": [f.to_dict() for f in self.findings]}


def _fmt(w) -> str:
    return ", ".join(f"{x:.3g}" for x in w)


def lowest_irregular_frequency(db: VesselDatabase, *, factor: float = 0.8) -> float:
    """``factor``·√(gπ/B) rad/s (module doc) for the database's beam ``main["B"]`` (m); without a beam, the
    median data frequency (no spike test below it)."""
    beam = db.main.get("B")
    if beam is None or not np.isfinite(beam) or beam <= 0:
        return float(np.median(db.freqs))
    return float(factor * np.sqrt(db.g * np.pi / float(beam)))


def find_irregular_frequencies(freqs: np.ndarray, A: np.ndarray | None, B: np.ndarray | None, *,
                               omega_min: float = 0.0, negative_tol: float = 0.01, spike_tol: float = 0.2,
                               window: int = 7, index_map: np.ndarray | None = None) -> list[IrregularFrequency]:
    """The findings of the module doc on ``A``, ``B`` (nw, 6, 6) or (nu, nw, 6, 6) at ``freqs`` (nw,) rad/s;
    spikes only at ω ≥ ``omega_min`` rad/s, negative damping anywhere.

    ``index_map`` (nw,): the index each frequency had in the data as loaded (reported as ``index``).
    """
    freqs = np.asarray(freqs, dtype=float)
    for name, v in (("negative_tol", negative_tol), ("spike_tol", spike_tol)):
        check_number(v, name=f"{name} (a fraction)", kind="positive")
    if not (isinstance(window, (int, np.integer)) and window >= 3 and window % 2 == 1):
        raise ValueError(f"window must be an odd number of frequencies >= 3, got {window!r}")
    idx = np.arange(freqs.size) if index_map is None else np.asarray(index_map)
    out: list[IrregularFrequency] = []
    for label, X in (("A", A), ("B", B)):
        if X is None:
            continue
        X = np.asarray(X, dtype=float)
        X = X[None] if X.ndim == 3 else X
        for i in range(6):
            d = X[:, :, i, i]  # (nu, nw)
            scale = np.abs(d).max()
            if not scale > 0:
                continue
            hits: dict[int, tuple[str, float]] = {}
            if label == "B":
                neg = d.min(axis=0) < -negative_tol * np.abs(d).max(axis=1).max()
                for k in np.flatnonzero(neg):
                    hits[int(k)] = ("negative damping", float(d[:, k].min() / scale))
            if freqs.size >= window:
                m = median_filter(d, size=(1, window), mode="nearest")
                ref = np.maximum(np.abs(m).max(axis=1, keepdims=True), 1e-300)
                r = (d - m) / ref
                jl = np.diff(d, axis=1, prepend=np.nan) / ref  # X_k − X_{k−1}
                jr = -np.diff(d, axis=1, append=np.nan) / ref  # X_k − X_{k+1}
                with np.errstate(invalid="ignore"):
                    sticks = np.where(np.isnan(jl), np.abs(jr), np.where(np.isnan(jr), np.abs(jl),
                                      np.where(jl * jr > 0, np.minimum(np.abs(jl), np.abs(jr)), 0.0)))
                spike = (np.abs(r) > spike_tol) & (sticks > spike_tol)
                for k in np.flatnonzero(spike.any(axis=0) & (freqs >= omega_min)):
                    if int(k) not in hits:
                        j = int(np.argmax(np.abs(r[:, k])))
                        hits[int(k)] = ("spike", float(r[j, k]))
            for k, (kind, size) in sorted(hits.items()):
                out.append(IrregularFrequency(entry=f"{label}_{i + 1}{i + 1}", dof=DOFS[i], kind=kind,
                                              omega_rad_s=float(freqs[k]), index=int(idx[k]), size=size))
    return out


def _subset(db: VesselDatabase, keep: np.ndarray, note: str) -> VesselDatabase:
    take = lambda X, ax: None if X is None else np.take(X, np.flatnonzero(keep), axis=ax)  # noqa: E731
    return replace(db, freqs=db.freqs[keep], added_mass=take(db.added_mass, 1), damping=take(db.damping, 1),
                   viscous_damping=take(db.viscous_damping, 1), force_rao=take(db.force_rao, 2),
                   motion_rao=take(db.motion_rao, 2), notes=db.notes + (note,))


def repair_irregular_frequencies(db: VesselDatabase, *, method: Method = "auto", max_passes: int = 4,
                                 min_frequencies: int = 8, **find_kw) -> tuple[VesselDatabase, FrequencyRepair]:
    """``db`` with its irregular frequencies repaired (module doc) and what was done; ``db`` itself and
    ``method="none"`` when nothing is found.  A VesselDataError naming the file when fewer than
    ``min_frequencies`` would be left."""
    if method not in ("auto", "remove", "cut"):
        raise ValueError(f"method must be 'auto', 'remove' or 'cut', got {method!r}")
    if db.added_mass is None and db.damping is None:
        return db, FrequencyRepair(method="none")
    w0 = np.asarray(db.freqs)
    find_kw.setdefault("omega_min", lowest_irregular_frequency(db))
    keep = np.ones(w0.size, dtype=bool)
    findings: list[IrregularFrequency] = []
    chosen = None
    for _ in range(max_passes):
        sel = np.flatnonzero(keep)
        A = None if db.added_mass is None else db.added_mass[:, sel]
        B = None if db.damping is None else db.damping[:, sel]
        new = find_irregular_frequencies(w0[sel], A, B, index_map=sel, **find_kw)
        if not new:
            break
        findings += new
        bad = np.zeros(w0.size, dtype=bool)
        bad[[f.index for f in new]] = True
        first = int(np.flatnonzero(bad)[0])
        above = keep[first:]
        how = method
        if how == "auto":
            how = "cut" if (bad[sel[-1]] or bad[first:].sum() > 0.5 * above.sum() or chosen == "cut") else "remove"
        chosen = how if chosen is None or how == "cut" else chosen
        if how == "cut":
            keep[first:] = False
        else:
            keep &= ~bad
    if not findings:
        return db, FrequencyRepair(method="none")
    if keep.sum() < min_frequencies:
        raise VesselDataError(f"{db.source or db.name}: irregular frequencies at {_fmt(sorted({f.omega_rad_s for f in findings}))} "
                              f"rad/s leave {int(keep.sum())} of {w0.size} frequencies (< {min_frequencies}): "
                              "the database cannot be repaired")
    removed = w0[~keep]
    kept = w0[keep]
    intervals = []
    for wr in removed:
        lo = kept[kept < wr].max() if np.any(kept < wr) else 0.0
        hi = kept[kept > wr].min() if np.any(kept > wr) else np.inf
        if not intervals or intervals[-1] != (float(lo), float(hi)):
            intervals.append((float(lo), float(hi)))
    rep = FrequencyRepair(method=chosen or method, findings=tuple(findings), removed_rad_s=tuple(float(x) for x in removed),
                          intervals=tuple(intervals))
    return _subset(db, keep, rep.summary_line()), rep


def repaired_or_refused(db: VesselDatabase, *, strict: bool = False, where: str | None = None
                        ) -> tuple[VesselDatabase, FrequencyRepair]:
    """:func:`repair_irregular_frequencies` of ``db``, or with ``strict`` an IrregularFrequencyError naming
    ``where`` (the file), the frequencies and the entries when there is anything to repair."""
    if not strict:
        return repair_irregular_frequencies(db)
    found = find_irregular_frequencies(db.freqs, db.added_mass, db.damping, omega_min=lowest_irregular_frequency(db))
    if found:
        raise IrregularFrequencyError(
            f"{where or db.source or db.name}: irregular frequencies (negative damping or spikes in A, B) at "
            f"{_fmt(sorted({f.omega_rad_s for f in found}))} rad/s in {', '.join(sorted({f.entry for f in found}))}; "
            "strict refuses them (without it they are repaired)")
    return db, FrequencyRepair(method="none")


def with_injected_spikes(db: VesselDatabase, spikes) -> VesselDatabase:
    """``db`` with synthetic irregular frequencies, for checks of the repair (a lid-less panel code's kind):
    ``spikes`` [(ω rad/s, "A" or "B", dof index 0..5, factor)] adds factor·max_ω|X_ii| to X_ii at the data
    frequency nearest ω, at every speed (a negative factor on B makes a negative damping)."""
    A, B = np.array(db.added_mass, dtype=float), np.array(db.damping, dtype=float)
    for w, which, i, f in spikes:
        if which not in ("A", "B") or not (0 <= int(i) < 6):
            raise ValueError(f"a spike is (omega, 'A' or 'B', dof 0..5, factor), got {(w, which, i, f)!r}")
        k = int(np.argmin(np.abs(db.freqs - w)))
        X = A if which == "A" else B
        X[:, k, i, i] += f * np.abs(X[:, :, i, i]).max()
    return replace(db, added_mass=A, damping=B, notes=db.notes + (f"synthetic irregular frequencies: {list(spikes)}",))
