"""Resource estimates of a run, checked before it starts: peak memory and the result set's size on disk."""

from __future__ import annotations

from .schema import Scenario, vessel_object

__all__ = ["memory_estimate_bytes", "disk_estimate_bytes"]


def memory_estimate_bytes(scn: Scenario, *, engine: str = "mujoco") -> int:
    """Estimated peak memory (bytes) of ``shipcast run`` for ``scn``: a fixed base (imports, models, one
    segment's and one filter block's buffers), plus per sensor sample, plus per wave component, plus per
    physics step where the vessel's truth still holds physics-rate arrays for the whole record (its
    ``truth_bytes_per_step``: 0 for the built-in vessels, whose MuJoCo truths are handed on in segments; a
    user's vessel may declare its own).

    Per sample: a truth handed on in segments (the DD-963 and database MuJoCo truths, ``simulate_segments``) with the
    series spooled to disk keeps only what reads a whole series back at the end (the NEES / landing scores,
    ≤ 3 series of 8 B) and the gates' false-"safe" indicator: 40 B is an upper envelope.  A truth simulated
    whole (the linear engine) is held in memory: 800 B, the envelope measured before
    the segments.  Measured by ``bench/bench_memory.py`` (notes/results.md: dd963_hp_ss5_physics peaks at
    about 0.30 GB for 1 h, 4 h and 24 h alike; s175_hp_jonswap, see there).
    """
    n_steps = scn.truth.duration_s / scn.truth.dt_s
    n_samples = scn.truth.duration_s / scn.sensors.period_s
    vessel = vessel_object(scn)
    segmented = engine == "mujoco" and callable(getattr(vessel, "simulate_segments", None))
    per_sample = _BYTES_PER_SAMPLE_SEGMENTED if segmented else _BYTES_PER_SAMPLE
    per_step = float(getattr(vessel, "truth_bytes_per_step", 0.0)) if engine == "mujoco" else 0.0
    return int(_BYTES_BASE + per_sample * n_samples + per_step * n_steps
               + _BYTES_PER_COMPONENT * scn.truth.sea.components)


#: peak-memory coefficients, bytes (see memory_estimate_bytes)
_BYTES_BASE = 320e6
_BYTES_PER_SAMPLE = 800.0
_BYTES_PER_SAMPLE_SEGMENTED = 40.0
_BYTES_PER_COMPONENT = 40e3


def disk_estimate_bytes(scn: Scenario) -> int:
    """An upper bound (bytes) of the result set's size on disk while it is written: every time series
    uncompressed twice (the spool of the running series and timeseries.npz), plus figures."""
    n_samples = scn.truth.duration_s / scn.sensors.period_s
    return int(20e6 + 2 * 8 * 80 * n_samples)
