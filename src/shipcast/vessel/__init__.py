"""Vessels: data + reduced-order models + truth joined for the testbench (see :mod:`shipcast.vessel.base`).

``get_vessel("dd963")``, ``get_vessel("s175")``, ``vessel_from_file(PATH)``, ``register(name, factory)``.
"""

from .base import DesignPoint, Vessel, VesselError
from .database import DatabaseVessel
from .dd963 import DD963Vessel
from .registry import VesselLookupError, get_vessel, register, registered, vessel_from_file

__all__ = ["Vessel", "VesselError", "DesignPoint", "DD963Vessel", "DatabaseVessel", "get_vessel", "register",
           "registered", "vessel_from_file", "VesselLookupError"]
