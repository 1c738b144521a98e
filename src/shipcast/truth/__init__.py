"""The MuJoCo truth simulator (the only mujoco code in shipcast).

    from shipcast.truth import TruthConfig, SeaConfig, SensorConfig, simulate
    rec = simulate(TruthConfig(group="sway-roll-yaw", speed=4.724, heading=0.785, duration=600.0), rng)
    rec["roll"], rec.t, rec.measured["roll"], rec.qpos

* :mod:`.config` — TruthConfig, SeaConfig, SeaChange, SensorConfig, Physics, Fidelity
* :mod:`.coupling` — exact added-mass coupling through xfrc_applied (reused by the Cummins truth)
* :mod:`.hull` — the MjSpec hull; build_hull_model(dt=) for stepping and EGL rendering
* :mod:`.sensors`, :mod:`.record`, :mod:`.stats`
* ``dd963/`` — the DD-963 truth: :mod:`.dd963.simulator` (simulate(config, rng) -> TruthRecord; HullSimulator),
  :mod:`.dd963.excitation` (precomputed exciting forces per fidelity level), :mod:`.dd963.multihull` (K hulls in
  one model), :mod:`.dd963.attribution`
* ``database/`` — the Cummins truth of any database: :mod:`.database.cummins`, :mod:`.database.database_sea`
"""

from ..lazy import install_module_aliases
from .config import (Fidelity, Physics, SeaChange, SeaConfig, SensorConfig, TruthConfig, TruthConfigError)
from .coupling import AddedMassCoupling, generalized_to_xfrc
from .dd963.simulator import HullSimulator, simulate, simulate_segments
from .hull import HULL_BODY, build_hull_model
from .record import TruthInterrupted, TruthRecord

__all__ = ["TruthConfig", "SeaConfig", "SeaChange", "SensorConfig", "Physics", "Fidelity", "TruthConfigError",
           "TruthRecord", "TruthInterrupted", "simulate", "simulate_segments", "HullSimulator", "build_hull_model", "HULL_BODY", "AddedMassCoupling",
           "generalized_to_xfrc"]

#: the module paths of the flat layout, which docs, bench/, scenario files and users' scripts may name, and the
#: module that holds their code now (``import`` gives that module itself)
MOVED_MODULES = {f"{__name__}.{old}": f"{__name__}.{new}.{old}" for new, olds in {
    "dd963": ("simulator", "excitation", "multihull", "attribution"),
    "database": ("cummins", "database_sea")}.items() for old in olds}
install_module_aliases(MOVED_MODULES)
