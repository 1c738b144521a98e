"""The DD-963 truth stage with in-loop progress and Ctrl-C, and the partial Result of an interrupted truth.

:func:`simulate_truth_stage` runs the MuJoCo truth of a DD-963 scenario exactly as the runner's adapter
does (same :func:`shipcast.testbench.truth_adapter.truth_config`, same generator, same bits), but

* reports ``progress("truth", done, total)`` from inside the stepping loop (every
  :data:`shipcast.truth.simulator.DEFAULT_CHUNK` physics steps),
* keeps only the sensor instants (``simulate(..., keep="sensor")``), so the truth's memory grows at the
  sensor rate and not at the physics rate,
* on Ctrl-C raises :class:`shipcast.truth.TruthInterrupted` whose ``record`` holds what was simulated.

:func:`partial_result` turns that record into a partial :class:`~shipcast.testbench.result.Result`
(truth and measurements up to the interruption, ``partial=True`` and the reason), which
``shipcast run`` writes like any result.  A runner that runs the truth itself catches it before its
``KeyboardInterrupt`` handler::

    except TruthInterrupted as exc:
        result = partial_result(scn, exc, meta=result.meta)
"""

from __future__ import annotations

import logging
from typing import Any, Callable, Mapping

import numpy as np

from ..hydro.dd963 import load_dd963
from ..truth import TruthInterrupted, TruthRecord, simulate
from ..truth.hull import hull_mesh
from ..truth.record import TruthData
from ..truth.record import truth_data_from_record as record_to_truth_data
from .result import Result
from .scenario import Scenario, ScenarioError
from .truth_adapter import truth_config

LOG = logging.getLogger(__name__)

__all__ = ["simulate_truth_stage", "truth_data_from_record", "partial_result", "sea_component_arrays"]

Progress = Callable[[str, int, int], None]


def truth_data_from_record(scn: Scenario, rec: TruthRecord) -> TruthData:
    """The runner's :class:`TruthData` (sensor clock) of a DD-963 :class:`TruthRecord` of ``scn``, complete or
    partial (:func:`shipcast.truth.record.truth_data_from_record` with the scenario's step, stride, channels
    and the DD-963's visual hull)."""
    p = load_dd963().particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"], block_coefficient=p["block_coefficient"])
    return record_to_truth_data(rec, dt=scn.truth.dt_s, sensor_stride=scn.decimation, channels=scn.sensors.channels,
                                hull=(np.asarray(v, float), np.asarray(f, np.uint32)))


def sea_component_arrays(rec: TruthRecord) -> dict[str, np.ndarray]:
    """``{"sea.omega", "sea.omega_e", "sea.amplitude", "sea.phase", "sea.heading"}`` (K,) of the record's
    component sea (all its parts concatenated; rad/s, m, rad, report heading φ), or {} without one: the
    Result's ``extra`` arrays the video draws the truth's own sea from."""
    parts = rec.sea_components
    if not parts:
        return {}
    return {f"sea.{k}": np.concatenate([np.asarray(getattr(p, k), float) for p in parts])
            for k in ("omega", "omega_e", "amplitude", "phase", "heading")}


def simulate_truth_stage(scn: Scenario, *, progress: Progress | None = None,
                         rng: np.random.Generator | None = None, extra: dict | None = None) -> TruthData:
    """The DD-963 MuJoCo truth of ``scn`` (see the module doc) → TruthData at the sensor clock.

    ``rng`` defaults to ``np.random.default_rng(scn.truth.seed)``, the runner's own, so the result equals
    ``run_scenario(scn)``'s truth bit for bit.  Raises :class:`TruthInterrupted` (``.record`` = the partial
    TruthRecord) on Ctrl-C; :class:`ScenarioError` for a vessel other than the DD-963.  ``extra``, if given,
    receives :func:`sea_component_arrays` of the record (for ``Result.extra``).
    """
    if scn.vessel.name != "dd963":
        raise ScenarioError(f"{scn.source}: [vessel] name: simulate_truth_stage runs the DD-963 truth, "
                            f"not {scn.vessel.name!r}")
    cfg = truth_config(scn)
    rng = np.random.default_rng(scn.truth.seed) if rng is None else rng
    n = cfg.n_steps
    cb = None if progress is None else (lambda done, total: progress("truth", done, total))
    if progress is not None:
        progress("truth", 0, n)
    rec = simulate(cfg, rng, progress=cb, keep="sensor")
    if extra is not None:
        extra.update(sea_component_arrays(rec))
    return truth_data_from_record(scn, rec)


def _fill(result: Result, td: TruthData) -> None:
    """Result arrays of a truth (the names of :mod:`shipcast.testbench.result`)."""
    a, x = result.arrays, result.extra
    a["t"] = np.asarray(td.t, float)
    for name in (*result.dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in td.truth:
            a[f"truth.{name}"] = np.asarray(td.truth[name], float)
    for ch, v in td.meas.items():
        a[f"meas.{ch}"] = np.asarray(v, float)
    if td.pose_t is not None:
        x["pose.t"], x["pose.pos"], x["pose.quat"] = td.pose_t, td.pose_pos, td.pose_quat
        if td.qpos is not None:
            x["pose.qpos"] = td.qpos


def partial_result(scn: Scenario, exc: TruthInterrupted, *, meta: Mapping[str, Any] | None = None) -> Result:
    """The partial Result of a truth interrupted by Ctrl-C: truth and measurements up to the interruption.

    ``exc.record`` is the TruthRecord of the steps simulated (None or empty: the Result holds an empty
    time vector).  ``meta`` (the runner's provenance: seed, config hash, versions) is copied in.  The
    reason says how far the truth got, e.g. "interrupted (Ctrl-C) during the truth stage at 50 % (t ≤
    1800.0 s of 3600 s); truth and measurements kept, no estimates".
    """
    result = Result(scenario=scn, meta=dict(meta or {}), partial=True)
    result.meta.setdefault("seed", scn.truth.seed)
    result.meta.setdefault("config_hash", scn.config_hash())
    rec = exc.record
    if rec is not None and rec.t_meas.size:
        td = truth_data_from_record(scn, rec)
        result.truth_data = td
        result.model_factory = td.model_factory
        result.meta["truth_info"] = td.info
        _fill(result, td)
        result.extra.update(sea_component_arrays(rec))
        t_end = float(td.t[-1])
        result.partial_reason = (f"interrupted (Ctrl-C) during the truth stage at {100 * exc.fraction:.0f} % "
                                 f"(t ≤ {t_end:.1f} s of {scn.truth.duration_s:g} s); truth and measurements "
                                 "kept, no estimates")
    else:
        result.arrays["t"] = np.zeros(0)
        result.partial_reason = "interrupted (Ctrl-C) during the truth stage; nothing simulated yet"
    LOG.info("partial result: %s", result.partial_reason)
    return result
