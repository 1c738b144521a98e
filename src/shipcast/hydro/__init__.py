"""Hydrodynamic data: the DD-963 of the 1982 report (``dd963``) and frequency-domain databases.

Databases (``VesselDatabase``, conventions in ``shipcast.hydro.database``) come from MSS
``vessel`` .mat files in the ShipX- and WAMIT-derived layouts (``load_mss_mat``), raw
ShipX/VERES ``.re1``/``.re8`` files (``load_veres``), Capytaine NetCDF datasets
(``load_capytaine``, optional ``bem`` extra) and WAMIT output sets (``load_wamit``).
``load_database(path)`` picks the loader from the file suffix (``shipcast.hydro.formats.files``).

The package by subject: the database type, the DD-963 data, frames, radiation, frequency-domain response,
seakeeping figures and irregular frequencies here; the file formats in ``formats/``; what a database leaves
out (station keeping, viscous roll damping) in ``external/``.
"""

from __future__ import annotations

from ..lazy import install_module_aliases
from .database import DOFS, ExtrapolationError, VesselDatabase, VesselDataError, dof_index
from .formats.files import DATABASE_SUFFIXES, UnusableVesselFile, load_capytaine, load_database
from .formats.mss import load_mss_mat, write_mss_mat
from .formats.veres import load_veres, read_veres_tf
from .formats.wamit import load_wamit

__all__ = ["DOFS", "VesselDatabase", "VesselDataError", "UnusableVesselFile", "ExtrapolationError", "dof_index",
           "load_mss_mat", "write_mss_mat", "load_veres", "read_veres_tf", "load_capytaine", "load_wamit",
           "load_database", "DATABASE_SUFFIXES"]

#: the module paths of the flat layout, which docs, bench/ and users' scripts may name, and the module that holds
#: their code now (``import`` gives that module itself)
MOVED_MODULES = {f"{__name__}.{old}": f"{__name__}.formats.{old}"
                 for old in ("files", "mss", "veres", "wamit", "capytaine_io", "bem_hulls")}
MOVED_MODULES.update({f"{__name__}.{old}": f"{__name__}.external.{old}" for old in ("station_keeping", "roll_damping")})
install_module_aliases(MOVED_MODULES)
