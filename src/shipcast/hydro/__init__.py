"""Hydrodynamic data: the DD-963 of the 1982 report (``dd963``) and frequency-domain databases.

Databases (``VesselDatabase``, conventions in ``shipcast.hydro.database``) come from MSS
``vessel`` .mat files in the ShipX- and WAMIT-derived layouts (``load_mss_mat``), raw
ShipX/VERES ``.re1``/``.re8`` files (``load_veres``), Capytaine NetCDF datasets
(``load_capytaine``, optional ``bem`` extra) and WAMIT output sets (``load_wamit``).
``load_database(path)`` picks the loader from the file suffix (``shipcast.hydro.files``).
"""

from __future__ import annotations

from .database import DOFS, ExtrapolationError, VesselDatabase, VesselDataError, dof_index
from .files import DATABASE_SUFFIXES, UnusableVesselFile, load_capytaine, load_database
from .mss import load_mss_mat, write_mss_mat
from .veres import load_veres, read_veres_tf
from .wamit import load_wamit

__all__ = ["DOFS", "VesselDatabase", "VesselDataError", "UnusableVesselFile", "ExtrapolationError", "dof_index",
           "load_mss_mat", "write_mss_mat", "load_veres", "read_veres_tf", "load_capytaine", "load_wamit",
           "load_database", "DATABASE_SUFFIXES"]
