"""The MuJoCo truth simulator (the only mujoco code in shipcast).

    from shipcast.truth import TruthConfig, SeaConfig, SensorConfig, simulate
    rec = simulate(TruthConfig(group="sway-roll-yaw", speed=4.724, heading=0.785, duration=600.0), rng)
    rec["roll"], rec.t, rec.measured["roll"], rec.qpos

* :mod:`.config` — TruthConfig, SeaConfig, SeaChange, SensorConfig, Physics, Fidelity
* :mod:`.simulator` — simulate(config, rng) -> TruthRecord; HullSimulator (stepping)
* :mod:`.coupling` — exact added-mass coupling through xfrc_applied (reused by the Cummins truth)
* :mod:`.hull` — the MjSpec hull; build_hull_model(dt=) for stepping and EGL rendering
* :mod:`.excitation` — precomputed exciting forces per fidelity level
* :mod:`.sensors`, :mod:`.record`
"""

from .config import (Fidelity, Physics, SeaChange, SeaConfig, SensorConfig, TruthConfig, TruthConfigError)
from .coupling import AddedMassCoupling, generalized_to_xfrc
from .hull import HULL_BODY, build_hull_model
from .record import TruthInterrupted, TruthRecord
from .simulator import HullSimulator, simulate, simulate_segments

__all__ = ["TruthConfig", "SeaConfig", "SeaChange", "SensorConfig", "Physics", "Fidelity", "TruthConfigError",
           "TruthRecord", "TruthInterrupted", "simulate", "simulate_segments", "HullSimulator", "build_hull_model", "HULL_BODY", "AddedMassCoupling",
           "generalized_to_xfrc"]
