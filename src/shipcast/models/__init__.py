"""Parametric DD-963 state-space models (report chapter 3).  See :mod:`.builders`."""

from .builders import (DOF_UNITS, build_model, deck_point_outputs, excitation_model, five_dof, heave_pitch,
                       sway_roll_yaw, two_peak)
from .forces import heave_pitch_force, lateral_force
from .hydro import SIX_DOF, ShipMatrices, rigid_body_mass_matrix, ship_matrices, to_six_dof
from .params import GROUPS, ModelParameterError

__all__ = ["heave_pitch", "sway_roll_yaw", "five_dof", "two_peak", "build_model", "excitation_model",
           "deck_point_outputs", "ship_matrices", "ShipMatrices", "rigid_body_mass_matrix", "to_six_dof",
           "SIX_DOF", "GROUPS", "ModelParameterError", "heave_pitch_force", "lateral_force", "force_rao", "DOF_UNITS"]


def force_rao(group: str, omega, *, speed: float, heading: float, wm: float, nmp_zeros: bool = True, data=None):
    """The report's force transfer functions per unit wave amplitude at s = iω: (len(omega), ndof) complex.

    Columns: heave-pitch -> (F.heave N/m, F.pitch N·m/m); sway-roll-yaw -> (F.sway, F.roll, F.yaw);
    five-dof -> (F.sway, F.heave, F.roll, F.pitch, F.yaw) with the lateral all-pass.  ``omega`` rad/s
    is whatever frequency the caller evaluates at (encounter for the model, wave for eq 13 physics).
    """
    import numpy as np

    from ..hydro.dd963 import load_dd963
    from .forces import encounter_modal_frequency
    from .params import check_group, check_lateral_heading, check_speed_heading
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
