"""Resource estimates of a run, checked before it starts: peak memory and the result set's size on disk."""

from __future__ import annotations

from .scenario import Scenario, vessel_object

__all__ = ["memory_estimate_bytes", "disk_estimate_bytes"]


def memory_estimate_bytes(scn: Scenario, *, engine: str = "mujoco") -> int:
    """Estimated peak memory (bytes) of ``shipcast run`` for ``scn``: a fixed base (imports, models), plus per
    sensor sample (every time series of the Result, the filter's states, the npz), plus per wave component,
    plus per physics step where the vessel's truth still holds physics-rate arrays (its
    ``truth_bytes_per_step``: the database Cummins truth; the DD-963 truth of ``shipcast run`` holds none).

    The DD-963 coefficients are upper envelopes of peak RSS measured by ``bench/bench_memory.py``
    (docs/results.md: 24 MB per simulated hour for dd963_sry_ss5_model, 660 B a sample; a 24-h run of
    dd963_hp_ss5_physics, with its deck point, peaked at 0.96 GB); the database vessels' per-step figure is
    a conservative assumption, not a measurement.
    """
    n_steps = scn.truth.duration_s / scn.truth.dt_s
    n_samples = scn.truth.duration_s / scn.sensors.period_s
    per_sample = _BYTES_PER_SAMPLE
    per_step = float(getattr(vessel_object(scn), "truth_bytes_per_step", 0.0)) if engine == "mujoco" else 0.0
    return int(_BYTES_BASE + per_sample * n_samples + per_step * n_steps
               + _BYTES_PER_COMPONENT * scn.truth.sea.components)


#: peak-memory coefficients, bytes (see memory_estimate_bytes)
_BYTES_BASE = 300e6
_BYTES_PER_SAMPLE = 800.0
_BYTES_PER_COMPONENT = 40e3


def disk_estimate_bytes(scn: Scenario) -> int:
    """An upper bound (bytes) of the result set's size on disk: every time series uncompressed, plus figures."""
    n_samples = scn.truth.duration_s / scn.sensors.period_s
    return int(20e6 + 8 * 80 * n_samples)
