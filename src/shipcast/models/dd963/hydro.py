"""Ship-block coefficients of the DD-963 models: (M + A) ẍ + B ẋ + C x = F, in SI.

Heave-pitch: eqs (14), (23)–(26) with the listing A01EL's numbers.  Sway-roll-yaw:
eqs (15), (32)–(34) built exactly as listing SRY does (speed terms evaluated at the
encounter frequency of 0.425 rad/s, roll damping × FBV).  Coordinates: origin on the
waterplane amidships, x forward, y to port, z up; angles in rad (roll about x, pitch
about y, yaw about z).  The report's sign conventions are kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ...hydro.dd963 import DD963, load_dd963
from .params import Group, check_group, check_speed_heading

__all__ = ["ShipMatrices", "ship_matrices", "rigid_body_mass_matrix", "SIX_DOF", "to_six_dof"]

SIX_DOF = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class ShipMatrices:
    """Mass, added mass, damping and restoring of one motion group, SI, order ``dofs``.

    ``M`` is the rigid-body mass matrix of the hull (about the origin), ``A`` = (M+A)_model − M,
    so ``M + A`` is exactly the inertia the report's model uses.  ``B`` includes the speed
    terms and, for roll, the factor FBV; ``extras`` holds ``b44_potential`` (roll damping
    without FBV, N·m·s) and ``roll_damping_factor`` for truth models with nonlinear roll damping.
    """

    dofs: tuple[str, ...]
    M: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    extras: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("M", "A", "B", "C"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "extras", MappingProxyType(dict(self.extras)))

    @property
    def total_inertia(self) -> np.ndarray:
        return self.M + self.A


def rigid_body_mass_matrix(data: DD963 | None = None) -> np.ndarray:
    """6×6 rigid-body mass matrix about the origin, order :data:`SIX_DOF`, SI.

    M = [[m I, −m S(r_g)], [m S(r_g), I_o]] with r_g the centre of gravity and I_o the
    inertia about the origin (the report's I44, I55, I66 are about the origin; Ixz = 0).
    """
    d = load_dd963() if data is None else data
    m = d.rigid_body["mass"]
    rg = d.cog
    S = np.array([[0.0, -rg[2], rg[1]], [rg[2], 0.0, -rg[0]], [-rg[1], rg[0], 0.0]])
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = np.diag([d.rigid_body["ixx"], d.rigid_body["iyy"], d.rigid_body["izz"]])
    return M


def _sub(M6: np.ndarray, dofs: tuple[str, ...]) -> np.ndarray:
    idx = [SIX_DOF.index(k) for k in dofs]
    return M6[np.ix_(idx, idx)]


def _heave_pitch(d: DD963, U: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    hp = d.heave_pitch
    total = np.array([[hp["m33_total"], hp["m35_total"]], [hp["m53_total"], hp["m55_total"]]])
    B = np.array([[hp["b33"], hp["b35"] + hp["b35_u"] * U], [hp["b53"] + hp["b53_u"] * U, hp["b55"]]])
    C = np.array([[hp["c33"], hp["c35"] + hp["c35_u"] * U], [hp["c53"] + hp["c53_u"] * U, hp["c55"] + hp["c55_uu"] * U**2]])
    return total, B, C


def _sway_roll_yaw(d: DD963, U: float, heading: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    s = d.sway_roll_yaw
    w = s["speed_term_wave_frequency"]
    omes = (w + w**2 * U * math.cos(heading) / d.g) ** 2  # SRY00530: ωe² at 0.425 rad/s
    a22, a24, a44 = s["a22"], s["a24"], s["a44"]
    b22, b24 = s["b22"], s["b24"]
    AH = np.array([
        [a22, a24, s["a26"] + U * b22 / omes],
        [a24, a44, s["a46"] + U * b24 / omes],
        [s["a26"] - U * b22 / omes, s["a46"] - U * b24 / omes, s["a66"] + U**2 * a22 / omes],
    ])  # eqs (32)-(33) as SRY00590-00630
    BH = np.array([
        [b22, b24, s["b26"] - U * a22],
        [b24, s["b44"] * s["roll_damping_factor"], s["b46"] - U * a24],
        [s["b26"] + U * a22, s["b46"] + U * a24, s["b66"] + U**2 * b22 / omes],
    ])  # SRY00640-00700
    Mlist = np.array([[s["m22"], s["m24"], s["m26"]], [s["m24"], d.rigid_body["ixx"], 0.0],
                      [s["m26"], 0.0, d.rigid_body["izz"]]])  # SRY00760-00820
    C = np.diag([0.0, s["c44"], 0.0])
    return AH + Mlist, BH, C, omes


def ship_matrices(group: Group | str, *, speed: float, heading: float, data: DD963 | None = None) -> ShipMatrices:
    """(M, A, B, C) of ``group`` at ``speed`` (m/s) and ``heading`` (rad), SI.

    ``group`` is "heave-pitch" (dofs heave, pitch), "sway-roll-yaw" (sway, roll, yaw) or
    "five-dof" (sway, heave, roll, pitch, yaw; the two groups are uncoupled, eq 14–15).
    """
    group = check_group(group)
    speed, heading = check_speed_heading(speed=speed, heading=heading)
    d = load_dd963() if data is None else data
    M6 = rigid_body_mass_matrix(d)
    extras = {"b44_potential": d.sway_roll_yaw["b44"], "roll_damping_factor": d.sway_roll_yaw["roll_damping_factor"]}
    if group == "heave-pitch":
        dofs = ("heave", "pitch")
        total, B, C = _heave_pitch(d, speed)
    elif group == "sway-roll-yaw":
        dofs = ("sway", "roll", "yaw")
        total, B, C, omes = _sway_roll_yaw(d, speed, heading)
        extras["omes"] = omes
    else:
        dofs = ("sway", "heave", "roll", "pitch", "yaw")
        hp = _heave_pitch(d, speed)
        sr = _sway_roll_yaw(d, speed, heading)
        extras["omes"] = sr[3]
        total, B, C = (np.zeros((5, 5)) for _ in range(3))
        ih = [1, 3]
        il = [0, 2, 4]
        for k, (mh, ml) in enumerate(zip(hp, sr[:3])):
            target = (total, B, C)[k]
            target[np.ix_(ih, ih)] = mh
            target[np.ix_(il, il)] = ml
    M = _sub(M6, dofs)
    return ShipMatrices(dofs=dofs, M=M, A=total - M, B=B, C=C, extras=extras)


def to_six_dof(mats: ShipMatrices) -> dict[str, np.ndarray]:
    """Embed a group's matrices into 6×6 (order :data:`SIX_DOF`); surge rows/cols of A, B, C are 0.

    The returned ``M`` is the full 6×6 rigid-body matrix.
    """
    idx = [SIX_DOF.index(k) for k in mats.dofs]
    out = {}
    for name in ("A", "B", "C"):
        big = np.zeros((6, 6))
        big[np.ix_(idx, idx)] = getattr(mats, name)
        out[name] = big
    return out
