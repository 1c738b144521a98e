"""shipcast: real-time estimation and prediction of ship motions with Kalman filters.

The method is Triantafyllou, Bodson & Athans (1982), MIT LIDS-R-1220, for the DD-963;
frequency-dependent hydrodynamics follow Fossen & Smogeli (2004).
SI units and radians everywhere inside; see :mod:`shipcast.units`.
"""

__version__ = "0.1.0"
