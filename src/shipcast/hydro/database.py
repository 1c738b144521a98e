"""One frequency-domain vessel database type: ``VesselDatabase``.

Conventions (every loader converts to these, and says what it converted):

* **Axes**: Fossen's body frame b — x forward, y starboard, z down.  DOF order
  ``DOFS = (surge, sway, heave, roll, pitch, yaw)``; translations in m, rotations in rad.
* **Reference point**: one point for *every* quantity in a database (MRB, A, B, C, Bv,
  force and motion RAOs).  ``r_cg`` is the centre of gravity relative to it (m, b axes);
  ``reference`` says in words where it is.  ``at_point`` moves everything to another point.
* **Time and phase**: a regular wave of amplitude ζa has elevation ζ(t) = ζa cos ωt at the
  reference point's horizontal position; a response is x(t) = Re{X ζa e^{iωt}} (so the
  equation of motion reads [−ω²(M+A) + iω(B+Bv) + C] X = F).
* **Heading** β (rad): direction the waves *travel*, measured from the body x axis toward
  starboard: β = 0 following seas, π/2 waves travelling toward starboard (from port),
  π head seas.  (This is the MSS convention; VERES's own angle is π − β.)
* **Axes of the arrays**: ``freqs`` (nw,) rad/s strictly increasing, ``headings`` (nh,) rad
  strictly increasing, ``velocities`` (nu,) m/s strictly increasing.  Matrices
  ``added_mass``, ``damping``, ``viscous_damping``: (nu, nw, 6, 6); ``restoring``: (nu, 6, 6);
  RAOs ``force_rao`` (N/m, N·m/m) and ``motion_rao`` (m/m, rad/m): complex (nu, nh, nw, 6).
  The limits ``added_mass_zero`` A(0) and ``added_mass_inf`` A(∞) (nu, 6, 6), when the file gives
  them (WAMIT periods 0 and −1), are kept apart from the finite-frequency grid ``freqs``.
* **Particulars** ``main``: SI values; every loader that can supplies ``Lpp``, ``B``, ``T`` (m),
  and ``require_main`` names what a consumer needs and the file lacks.

Pure data and math: loaders live in ``mss.py``, ``veres.py`` and ``capytaine_io.py``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Literal, Mapping

import numpy as np

from ..conventions import ShipcastError
from . import frames

LOG = logging.getLogger(__name__)

__all__ = ["DOFS", "VesselDatabase", "VesselDataError", "ExtrapolationError", "dof_index"]

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


class VesselDataError(ShipcastError):
    """A vessel data file or array that is missing a field, mis-shaped, or not physical; the message
    names the file and the field.  The one such error of ``shipcast.hydro`` (the DD-963 loader's too)."""


#: the restored DOFs (heave, roll, pitch) and the unit of their stiffness C[k, k]
_RESTORED = ((2, "heave", "N/m"), (3, "roll", "N·m/rad"), (4, "pitch", "N·m/rad"))


def _check_stable(C: np.ndarray | None, velocities: np.ndarray, *, where: str) -> None:
    """Refuse a negative hydrostatic stiffness C[k, k] of heave, roll or pitch (``C`` (nu, 6, 6)): the hull is
    statically unstable there (a negative metacentric height, or a sign error in the file), so every motion
    model and simulation of it grows without bound."""
    if C is None:
        return
    for k, dof, unit in _RESTORED:
        bad = np.flatnonzero(C[:, k, k] < 0)
        if bad.size:
            i = int(bad[0])
            raise VesselDataError(f"{where}: restoring C[{dof},{dof}] = {C[i, k, k]:g} {unit} at {velocities[i]:g} m/s "
                                  f"is negative: the hull is statically unstable in {dof} (a negative metacentric "
                                  "height, or a sign error in the file); fix the hydrostatics before using it")


class ExtrapolationError(ValueError):
    """An interpolation request outside the database's axes."""


def dof_index(name: str) -> int:
    """Index of a DOF name in ``DOFS``; ValueError naming the bad value."""
    try:
        return DOFS.index(name)
    except ValueError:
        raise ValueError(f"dof must be one of {DOFS}, got {name!r}") from None


def _axis(name: str, value, *, unit: str) -> np.ndarray:
    arr = np.array(value, dtype=float, copy=True).reshape(-1)
    if arr.size == 0:
        raise VesselDataError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        raise VesselDataError(f"{name} ({unit}) contains NaN/inf at index {int(np.flatnonzero(~np.isfinite(arr))[0])}")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        k = int(np.flatnonzero(np.diff(arr) <= 0)[0])
        raise VesselDataError(
            f"{name} must be strictly increasing ({unit}); {name}[{k}] = {arr[k]:g} >= {name}[{k + 1}] = {arr[k + 1]:g}")
    arr.setflags(write=False)
    return arr


def _array(name: str, value, shape: tuple[int, ...], *, complex_: bool = False) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.array(value, dtype=complex if complex_ else float, copy=True)
    if arr.shape != shape:
        raise VesselDataError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise VesselDataError(f"{name} contains NaN/inf at index {bad}")
    arr.setflags(write=False)
    return arr


def _grid_index(w: np.ndarray, grid: np.ndarray, *, name: str, where: str, grid_name: str) -> np.ndarray:
    """Indices into ``grid`` (rad/s, increasing) of each frequency of ``w`` matched to rtol 1e-6; a
    VesselDataError naming ``where``, ``name`` and the first stray value otherwise (inconsistent grids)."""
    idx = np.clip(np.searchsorted(grid, w), 0, grid.size - 1)
    lo = np.clip(idx - 1, 0, grid.size - 1)
    near = np.where(np.abs(grid[lo] - w) < np.abs(grid[idx] - w), lo, idx)
    bad = np.abs(grid[near] - w) > 1e-6 * np.maximum(np.abs(w), 1e-12)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise VesselDataError(f"{where}: {name}[{k}] = {w[k]:g} rad/s is not one of {grid_name} "
                              f"[{grid[0]:g} .. {grid[-1]:g}] rad/s (inconsistent grids)")
    return near


@dataclass(frozen=True, eq=False)
class VesselDatabase:
    """Frequency-domain hydrodynamics of one vessel (see the module docstring for conventions).

    Parameters (keyword-only, SI)
    ----------
    name: vessel name.  freqs: (nw,) wave frequencies, rad/s.  headings: (nh,) rad.
    velocities: (nu,) forward speeds, m/s.  mrb: (6, 6) rigid-body inertia, kg / kg·m / kg·m².
    added_mass, damping, viscous_damping: (nu, nw, 6, 6) or None.  restoring: (nu, 6, 6) or None.
    added_mass_zero, added_mass_inf: A(ω = 0) and A(ω → ∞), (nu, 6, 6) or None (kg, kg·m, kg·m²).
    force_rao, motion_rao: complex (nu, nh, nw, 6) or None.  r_cg: (3,) CG relative to the
    reference point, m.  rho: water density kg/m³.  g: gravity m/s².  reference: where the
    reference point is, in words.  main: other particulars (SI).  extras: other arrays the
    file holds (e.g. the MSS ``roll`` field), unconverted except as documented.  source: where it came from.
    notes: conversions the loader applied, in words.
    """

    name: str
    freqs: np.ndarray
    headings: np.ndarray
    velocities: np.ndarray
    mrb: np.ndarray
    r_cg: np.ndarray
    rho: float
    g: float
    reference: str
    added_mass: np.ndarray | None = None
    damping: np.ndarray | None = None
    restoring: np.ndarray | None = None
    viscous_damping: np.ndarray | None = None
    force_rao: np.ndarray | None = None
    motion_rao: np.ndarray | None = None
    added_mass_zero: np.ndarray | None = None
    added_mass_inf: np.ndarray | None = None
    main: Mapping[str, float] = field(default_factory=dict)
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    notes: tuple[str, ...] = ()

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        set_("freqs", _axis("freqs", self.freqs, unit="rad/s"))
        set_("headings", _axis("headings", self.headings, unit="rad"))
        set_("velocities", _axis("velocities", self.velocities, unit="m/s"))
        if self.freqs[0] <= 0:
            raise VesselDataError(f"freqs must be positive rad/s, got freqs[0] = {self.freqs[0]:g}")
        if self.freqs[-1] > 50:
            raise VesselDataError(f"freqs[-1] = {self.freqs[-1]:g} rad/s: looks like Hz·2π·something or s; expected rad/s < 50")
        if np.any(np.abs(self.headings) > 2 * np.pi + 1e-9):
            raise VesselDataError(f"headings must be in rad within ±2π; got max |β| = {np.abs(self.headings).max():g} (degrees?)")
        if self.velocities[0] < 0:
            raise VesselDataError(f"velocities must be >= 0 m/s, got {self.velocities[0]:g}")
        nu, nh, nw = self.velocities.size, self.headings.size, self.freqs.size
        set_("mrb", _array("mrb", self.mrb, (6, 6)))
        set_("r_cg", _array("r_cg", self.r_cg, (3,)))
        for k in ("added_mass", "damping", "viscous_damping"):
            set_(k, _array(k, getattr(self, k), (nu, nw, 6, 6)))
        for k in ("restoring", "added_mass_zero", "added_mass_inf"):
            set_(k, _array(k, getattr(self, k), (nu, 6, 6)))
        for k in ("force_rao", "motion_rao"):
            set_(k, _array(k, getattr(self, k), (nu, nh, nw, 6), complex_=True))
        _check_stable(self.restoring, self.velocities, where=f"vessel database {self.name!r} ({self.source})")
        if not (np.isfinite(self.rho) and 500 < self.rho < 2000):
            raise VesselDataError(f"rho must be a water density in kg/m^3, got {self.rho!r}")
        if not (np.isfinite(self.g) and 9.0 < self.g < 10.5):
            raise VesselDataError(f"g must be gravity in m/s^2, got {self.g!r}")
        m = self.mrb[0, 0]
        if not (m > 0 and np.allclose(np.diag(self.mrb)[:3], m, rtol=1e-9)):
            raise VesselDataError(f"mrb[0:3, 0:3] must be m·I with m > 0 kg; diagonal is {np.diag(self.mrb)[:3]}")
        if not np.allclose(self.mrb, self.mrb.T, rtol=1e-9, atol=1e-9 * np.abs(self.mrb).max()):
            raise VesselDataError("mrb must be symmetric, eq (42)")
        if np.any(np.linalg.eigvalsh(self.mrb) <= 0):
            raise VesselDataError("mrb must be positive definite, eq (41)")
        set_("main", MappingProxyType(dict(self.main)))
        set_("extras", MappingProxyType(dict(self.extras)))
        set_("notes", tuple(self.notes))

    # ----------------------------------------------------------------- basic facts
    @property
    def mass(self) -> float:
        """Displacement mass, kg."""
        return float(self.mrb[0, 0])

    def speed_index(self, speed: float, *, atol: float = 1e-6) -> int:
        """Index of ``speed`` (m/s) in ``velocities``; ValueError if it is not a grid value."""
        k = np.flatnonzero(np.abs(self.velocities - speed) <= atol)
        if k.size == 0:
            raise ValueError(f"speed {speed!r} m/s is not one of the database velocities {self.velocities.tolist()} m/s")
        return int(k[0])

    def require(self, *fields: str) -> None:
        """Raise VesselDataError if any named array field is None."""
        missing = [f for f in fields if getattr(self, f) is None]
        if missing:
            raise VesselDataError(f"vessel database {self.name!r} ({self.source}) has no {', '.join(missing)}")

    def require_main(self, *keys: str) -> None:
        """Raise VesselDataError naming the file and each particular (``main`` key, SI) it lacks."""
        missing = [k for k in keys if k not in self.main]
        if missing:
            raise VesselDataError(
                f"{self.source or self.name}: the particulars (main) lack {', '.join(missing)}; "
                f"the file gives {sorted(self.main) or 'none'}")

    def at_point(self, r, *, reference: str) -> "VesselDatabase":
        """The same database about the point P = O + ``r`` (m, b axes) via H(r) (eqs 13–14)."""
        r = np.asarray(r, dtype=float).reshape(3)
        mv = lambda X: None if X is None else frames.matrix_to_point(X, r)  # noqa: E731
        fv = lambda X: None if X is None else frames.force_to_point(X, r)  # noqa: E731
        xv = lambda X: None if X is None else frames.motion_to_point(X, r)  # noqa: E731
        return replace(
            self, mrb=frames.matrix_to_point(self.mrb, r), r_cg=self.r_cg - r, reference=reference,
            added_mass=mv(self.added_mass), damping=mv(self.damping), restoring=mv(self.restoring),
            viscous_damping=mv(self.viscous_damping), added_mass_zero=mv(self.added_mass_zero),
            added_mass_inf=mv(self.added_mass_inf), force_rao=fv(self.force_rao), motion_rao=xv(self.motion_rao),
            notes=self.notes + (f"moved to reference point {reference} (r = {r.round(4).tolist()} m)",))

    # ----------------------------------------------------------------- interpolation
    def _heading_weights(self, heading: float) -> tuple[np.ndarray, np.ndarray]:
        h = self.headings
        if h.size == 1:
            if not np.isclose(heading, h[0]):
                raise ExtrapolationError(f"heading {heading!r} rad: the database has only {h[0]:g} rad")
            return np.array([0]), np.array([1.0])
        step = np.diff(h)
        periodic = np.isclose(h[0] + 2 * np.pi - h[-1], step.mean(), rtol=1e-6) and np.allclose(step, step[0], rtol=1e-6)
        b = float(heading)
        if periodic:
            b = h[0] + np.mod(b - h[0], 2 * np.pi)
            if b > h[-1]:
                t = (b - h[-1]) / (h[0] + 2 * np.pi - h[-1])
                return np.array([h.size - 1, 0]), np.array([1 - t, t])
        elif b < h[0] - 1e-12 or b > h[-1] + 1e-12:
            raise ExtrapolationError(
                f"heading {heading!r} rad is outside the database headings [{h[0]:g}, {h[-1]:g}] rad; no extrapolation")
        k = int(np.clip(np.searchsorted(h, b) - 1, 0, h.size - 2))
        t = (b - h[k]) / (h[k + 1] - h[k])
        return np.array([k, k + 1]), np.array([1 - t, t])

    def _freq_weights(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = self.freqs
        omega = np.asarray(omega, dtype=float).reshape(-1)
        bad = (omega < w[0] * (1 - 1e-12)) | (omega > w[-1] * (1 + 1e-12))
        if np.any(bad):
            raise ExtrapolationError(
                f"frequency {omega[bad][0]!r} rad/s is outside the database range [{w[0]:g}, {w[-1]:g}] rad/s; no extrapolation")
        k = np.clip(np.searchsorted(w, omega) - 1, 0, w.size - 2)
        t = np.clip((omega - w[k]) / (w[k + 1] - w[k]), 0.0, 1.0)
        return k, t

    def _speed_slice(self, arr: np.ndarray, speed: float) -> np.ndarray:
        v = self.velocities
        if v.size == 1 or np.any(np.isclose(v, speed, atol=1e-9)):
            if not np.any(np.isclose(v, speed, atol=1e-9)):
                raise ExtrapolationError(f"speed {speed!r} m/s: the database has only {v.tolist()} m/s")
            return arr[int(np.flatnonzero(np.isclose(v, speed, atol=1e-9))[0])]
        if speed < v[0] or speed > v[-1]:
            raise ExtrapolationError(f"speed {speed!r} m/s is outside the database velocities [{v[0]:g}, {v[-1]:g}] m/s")
        k = int(np.searchsorted(v, speed) - 1)
        t = (speed - v[k]) / (v[k + 1] - v[k])
        return (1 - t) * arr[k] + t * arr[k + 1]

    def rao(self, kind: Literal["force", "motion"], *, omega, heading: float, speed: float = 0.0,
            method: Literal["complex", "amp-phase"] = "complex") -> np.ndarray:
        """RAO at frequencies ``omega`` (rad/s, (n,)), one ``heading`` (rad) and ``speed`` (m/s).

        Linear interpolation of the complex values (``method="complex"``) or of amplitude and
        unwrapped phase (``"amp-phase"``) in frequency, heading and speed.  Never extrapolates:
        a request outside an axis raises ``ExtrapolationError``.  Returns complex (n, 6).
        """
        arr = {"force": self.force_rao, "motion": self.motion_rao}.get(kind)
        if kind not in ("force", "motion"):
            raise ValueError(f"kind must be 'force' or 'motion', got {kind!r}")
        if method not in ("complex", "amp-phase"):
            raise ValueError(f"method must be 'complex' or 'amp-phase', got {method!r}")
        self.require(f"{kind}_rao")
        X = self._speed_slice(arr, speed)  # (nh, nw, 6)
        hk, hw = self._heading_weights(heading)
        fk, ft = self._freq_weights(omega)
        if method == "complex":
            Xh = np.tensordot(hw, X[hk], axes=(0, 0))  # (nw, 6)
            return (1 - ft)[:, None] * Xh[fk] + ft[:, None] * Xh[fk + 1]
        amp = np.abs(X)
        ph = np.unwrap(np.unwrap(np.angle(X), axis=1), axis=0)
        amp_h = np.tensordot(hw, amp[hk], axes=(0, 0))
        ph_h = np.tensordot(hw, ph[hk], axes=(0, 0))
        a = (1 - ft)[:, None] * amp_h[fk] + ft[:, None] * amp_h[fk + 1]
        p = (1 - ft)[:, None] * ph_h[fk] + ft[:, None] * ph_h[fk + 1]
        return a * np.exp(1j * p)

    def matrices(self, *, omega, speed: float = 0.0) -> dict[str, np.ndarray]:
        """A(ω), B(ω), Bv(ω) (n, 6, 6) linearly interpolated in ω (no extrapolation) and C (6, 6)."""
        self.require("added_mass", "damping", "restoring")
        fk, ft = self._freq_weights(omega)
        out = {}
        for key, arr in (("A", self.added_mass), ("B", self.damping), ("Bv", self.viscous_damping)):
            if arr is None:
                out[key] = np.zeros((fk.size, 6, 6))
                continue
            X = self._speed_slice(arr, speed)
            out[key] = (1 - ft)[:, None, None] * X[fk] + ft[:, None, None] * X[fk + 1]
        out["C"] = self._speed_slice(self.restoring, speed)
        return out

    def summary(self) -> dict:
        """Particulars and axes as plain JSON-able values (SI; headings also in degrees)."""
        return {
            "name": self.name, "source": self.source, "reference": self.reference,
            "mass_kg": self.mass, "r_cg_m": self.r_cg.tolist(), "rho": self.rho, "g": self.g,
            "main": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.main.items()},
            "freqs_rad_s": {"n": int(self.freqs.size), "min": float(self.freqs[0]), "max": float(self.freqs[-1])},
            "headings_deg": np.degrees(self.headings).round(6).tolist(),
            "velocities_m_s": self.velocities.tolist(),
            "fields": [k for k in ("added_mass", "damping", "restoring", "viscous_damping", "force_rao", "motion_rao",
                                   "added_mass_zero", "added_mass_inf") if getattr(self, k) is not None],
            "extras": sorted(self.extras),
            "notes": list(self.notes),
        }
