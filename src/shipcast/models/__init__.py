"""Parametric DD-963 state-space models (report chapter 3).  See :mod:`.builders`."""

from .builders import (DOF_UNITS, build_model, deck_point_outputs, excitation_model, five_dof, heave_pitch,
                       sway_roll_yaw, two_peak)
from .forces import force_rao, heave_pitch_force, lateral_force
from .hydro import SIX_DOF, ShipMatrices, rigid_body_mass_matrix, ship_matrices, to_six_dof
from .params import GROUPS, ModelParameterError

__all__ = ["heave_pitch", "sway_roll_yaw", "five_dof", "two_peak", "build_model", "excitation_model",
           "deck_point_outputs", "ship_matrices", "ShipMatrices", "rigid_body_mass_matrix", "to_six_dof",
           "SIX_DOF", "GROUPS", "ModelParameterError", "heave_pitch_force", "lateral_force", "force_rao", "DOF_UNITS"]

