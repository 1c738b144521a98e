"""The report's finite-dimensional wave-force filters (eqs 20–22, 27–31, 53, 67–68).

All filters run in the encounter-frequency domain (they are time-domain filters driven
by the encountered wave elevation η or its rate η̇).  SI: forces in N, moments in N·m,
per metre of wave elevation.

Degenerate encounter frequencies (following seas, high speed): a corner frequency ω' that
the encounter shift drives to or below zero is folded to |ω'| as the sea spectrum is; a
fold that would put it below :data:`MIN_CORNER_FRACTION` of its zero-speed value is held
there, because the report's linear encounter correction is meaningless at the fold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...hydro.dd963 import DD963, load_dd963
from .params import check_group, check_lateral_heading, check_speed_heading

__all__ = ["HeavePitchForce", "LateralForce", "heave_pitch_force", "lateral_force", "MIN_CORNER_FRACTION",
           "encounter_modal_frequency", "force_rao"]

MIN_CORNER_FRACTION = 0.1


def _fold(value: float, reference: float) -> float:
    return max(abs(value), MIN_CORNER_FRACTION * reference)


def encounter_modal_frequency(*, speed: float, heading: float, wm: float, g: float) -> float:
    """ωo of the pitch all-pass: the encounter frequency of the modal frequency, ωm + ωm²U cosφ/g.

    (Notes: −1.058 at ωm = 0.72, −0.696 at 0.52 for U = 21 ft/s head seas.)  Folded like the
    sea filter for following seas (see :func:`shipcast.sea.shaping.effective_encounter_modal_frequency`).
    """
    from ...sea.shaping import effective_encounter_modal_frequency
    return _fold(effective_encounter_modal_frequency(speed=speed, heading=heading, wm=wm, g=g), wm)


@dataclass(frozen=True)
class HeavePitchForce:
    """5-state heave force / pitch moment filter, eq (53): ẋf = Af xf + bf η, [F3, F5] = Cf xf."""

    A: np.ndarray  # (5, 5)
    b: np.ndarray  # (5,) input vector of η
    C: np.ndarray  # (2, 5) -> (F_heave N, F_pitch N·m)
    omega_a: float
    omega_o: float
    alpha1: float
    alpha2: float
    cos_heading: float
    nmp_zeros: bool

    def transfer(self, s) -> np.ndarray:
        """Direct evaluation of eqs (20) and (22) at complex ``s``: (len(s), 2).

        The all-pass is (s − ωo)/(s + ωo), the sign the listing's θ1…θ4 realise (the remark
        after eq 31); eq (22) prints its negative, (1 − s/ωo)/(1 + s/ωo).  With
        ``nmp_zeros=False`` the zero is reflected to −ωo and the all-pass becomes 1.
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        wa, z = self.omega_a, 0.707
        den = (1 + 2 * z * s / wa + (s / wa) ** 2) ** 2
        ap = (s - self.omega_o) / (s + self.omega_o) if self.nmp_zeros else np.ones_like(s)
        return np.stack([self.alpha1 / den, self.alpha2 * self.cos_heading * ap * s**2 / den], axis=1)


def heave_pitch_force(d: DD963, *, speed: float, heading: float, wm: float, nmp_zeros: bool = True) -> HeavePitchForce:
    """Build eq (53)'s force filter.  ``speed`` m/s, ``heading`` rad, ``wm`` rad/s."""
    hp = d.heave_pitch
    L, B, g = d.particulars["length"], d.particulars["beam"], d.g
    c = math.cos(heading)
    Le = L * abs(c) + B  # equivalent wavelength projection λ/|cos φ| (Fig 1.10), symmetric in ±cos φ
    w0 = math.sqrt(2 * math.pi * g / Le)
    wa = _fold(w0 + 2 * math.pi / Le * speed * c, w0)  # eq (21)
    wo = encounter_modal_frequency(speed=speed, heading=heading, wm=wm, g=g)
    z = hp["force_zeta"]
    K = wa**4
    zero = wo if nmp_zeros else -wo  # numerator ∝ s²(s − zero)
    th4 = K
    th3 = -K * (zero + 2 * z * wa)
    th2 = K * (2 * z * zero / wa + 4 * z**2 - 1)
    th1 = -th3
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1, 0] = -wa**2
    A[1, 1] = -2 * z * wa
    A[1, 2] = wa**2
    A[2, 3] = 1.0
    A[3, 2] = -wa**2
    A[3, 3] = -2 * z * wa
    A[4, :4] = [th1, th2, th3, th4]
    A[4, 4] = -wo  # A01EL: A(15,15) = -OMNE
    b = np.zeros(5)
    b[3] = 1.0
    a1, a2 = hp["heave_force_gain"], hp["pitch_moment_gain"]
    C = np.zeros((2, 5))
    C[0, 0] = a1 * wa**2
    C[1, 4] = a2 * c
    return HeavePitchForce(A=A, b=b, C=C, omega_a=wa, omega_o=wo, alpha1=a1, alpha2=a2, cos_heading=c,
                           nmp_zeros=nmp_zeros)


@dataclass(frozen=True)
class LateralForce:
    """6-state sway/roll/yaw force filters, eqs (67)–(68), input η̇.

    The states are [∫F2, F2, ∫F4, F4, ∫F6, F6] divided by their gains A_j (``scale``), i.e. in
    metres of equivalent wave slope rather than newtons: a diagonal similarity that leaves
    every transfer function unchanged but keeps the models well conditioned for Lyapunov,
    Riccati and expm (the gains are ~1e7 in SI).  ``C`` restores the forces.
    """

    A: np.ndarray  # (6, 6)
    b: np.ndarray  # (6,) input vector of η̇
    C: np.ndarray  # (3, 6) -> (F_sway N, F_roll N·m, F_yaw N·m)
    omegas: tuple[float, float, float]
    zetas: tuple[float, float, float]
    gains: tuple[float, float, float]
    scale: np.ndarray  # (6,) state i holds (force quantity)/scale[i]

    def transfer(self, s) -> np.ndarray:
        """Direct evaluation of eqs (27)–(29) with (31) at complex ``s``: (len(s), 3), per unit η."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        cols = [Aj * s**2 / ((s / wj) ** 2 + 2 * zj * s / wj + 1) for Aj, wj, zj in zip(self.gains, self.omegas, self.zetas)]
        return np.stack(cols, axis=1)


def lateral_force(d: DD963, *, speed: float, heading: float) -> LateralForce:
    """Build the lateral force filters.  ``speed`` m/s, ``heading`` rad (|sin φ| ≥ sin 1°)."""
    s = d.sway_roll_yaw
    sn, c, g = math.sin(heading), math.cos(heading), d.g
    ssn = abs(sn)
    omegas, zetas = [], []
    for wj, zj in zip(s["force_omega"], s["force_zeta"]):
        omegas.append(_fold(wj + wj**2 * speed * c / g, wj) * ssn)  # eq (31), listing SRY00440-00460
        zetas.append(zj * ssn)  # SRY00410-00430
    gains = tuple(G * sn for G in (s["sway_force_gain"], s["roll_moment_gain"], s["yaw_moment_gain"]))
    A = np.zeros((6, 6))
    b = np.zeros(6)
    C = np.zeros((3, 6))
    for k, (Aj, wj, zj) in enumerate(zip(gains, omegas, zetas)):
        i = 2 * k
        A[i, i + 1] = 1.0
        A[i + 1, i] = -wj**2
        A[i + 1, i + 1] = -2 * zj * wj
        b[i + 1] = wj**2  # SRY: A(8,2) = A2*OM2**2, driven by η̇ (A2 moved into the state scale)
        C[k, i + 1] = Aj
    scale = np.repeat(np.asarray(gains, dtype=float), 2)
    return LateralForce(A=A, b=b, C=C, omegas=tuple(omegas), zetas=tuple(zetas), gains=gains, scale=scale)


def force_rao(group: str, omega, *, speed: float, heading: float, wm: float, nmp_zeros: bool = True, data=None):
    """The report's force transfer functions per unit wave amplitude at s = iω: (len(omega), ndof) complex.

    Columns: heave-pitch -> (F.heave N/m, F.pitch N·m/m); sway-roll-yaw -> (F.sway, F.roll, F.yaw);
    five-dof -> (F.sway, F.heave, F.roll, F.pitch, F.yaw) with the lateral all-pass.  ``omega`` rad/s
    is whatever frequency the caller evaluates at (encounter for the model, wave for eq 13 physics).
    """
    group = check_group(group)
    U, phi = check_speed_heading(speed=speed, heading=heading)
    d = load_dd963() if data is None else data
    s = 1j * np.atleast_1d(np.asarray(omega, dtype=float))
    cols = {}
    if group in ("heave-pitch", "five-dof"):
        hp = heave_pitch_force(d, speed=U, heading=phi, wm=wm, nmp_zeros=nmp_zeros).transfer(s)
        cols["F.heave"], cols["F.pitch"] = hp[:, 0], hp[:, 1]
    if group in ("sway-roll-yaw", "five-dof"):
        check_lateral_heading(phi)
        lat = lateral_force(d, speed=U, heading=phi).transfer(s)
        if group == "five-dof" and nmp_zeros:
            wo = encounter_modal_frequency(speed=U, heading=phi, wm=wm, g=d.g)
            lat = lat * ((s - wo) / (s + wo))[:, None]
        cols["F.sway"], cols["F.roll"], cols["F.yaw"] = lat[:, 0], lat[:, 1], lat[:, 2]
    order = {"heave-pitch": ("F.heave", "F.pitch"), "sway-roll-yaw": ("F.sway", "F.roll", "F.yaw"),
             "five-dof": ("F.sway", "F.heave", "F.roll", "F.pitch", "F.yaw")}[group]
    return np.stack([cols[k] for k in order], axis=1)
