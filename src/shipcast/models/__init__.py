"""The report's reduced-order models, by subject:

``dd963/``     the parametric DD-963 models (report chapter 3): builders, force filters, ship block, tables;
``database/``  the report's method applied to any frequency-domain database, and the S-175 through it;
``fit/``       rational fits of force transfer functions and their reports;
``cache/``     the on-disk caches of database models, radiation fits and fitted force filters.

The names below are the DD-963 builders' (:mod:`.dd963.builders`).
"""

from ..lazy import install_module_aliases

from .dd963.builders import (DOF_UNITS, build_model, deck_point_outputs, excitation_model, five_dof, heave_pitch,
                             sway_roll_yaw, two_peak)
from .dd963.forces import force_rao, heave_pitch_force, lateral_force
from .dd963.hydro import SIX_DOF, ShipMatrices, rigid_body_mass_matrix, ship_matrices, to_six_dof
from .dd963.params import GROUPS, ModelParameterError

__all__ = ["heave_pitch", "sway_roll_yaw", "five_dof", "two_peak", "build_model", "excitation_model",
           "deck_point_outputs", "ship_matrices", "ShipMatrices", "rigid_body_mass_matrix", "to_six_dof",
           "SIX_DOF", "GROUPS", "ModelParameterError", "heave_pitch_force", "lateral_force", "force_rao", "DOF_UNITS"]


#: the module paths of the flat layout, which docs, bench/, scenario files and users' scripts may name, and the
#: module that holds their code now (``import`` gives that module itself)
MOVED_MODULES = {f"{__name__}.{old}": f"{__name__}.{new}.{old}" for new, olds in {
    "dd963": ("builders", "forces", "hydro", "params", "tables"),
    "fit": ("rational_fit", "fitted_forces", "fit_report"),
    "cache": ("model_cache", "radiation_cache", "force_filter_cache"),
    "database": ("database_model", "s175", "directions", "low_frequency")}.items() for old in olds}
install_module_aliases(MOVED_MODULES)
