"""The MuJoCo truths of several scenarios at once: K hulls in one model (:mod:`shipcast.truth.multihull`).

:func:`batch_truth` is :func:`shipcast.testbench.scenario.truth_adapter.simulate_truth` for a list of DD-963
scenarios that share a physics step, a duration and a rigid-body treatment (the seeds of one case, or the
cases of a sweep at one fidelity): each scenario's :class:`~shipcast.testbench.run.runner.TruthData` equals its
own ``simulate_truth`` to round-off (tests/test_testbench_truth_batch.py), and
``run_scenario(scn, truth=td)`` scores it.  The record becomes a TruthData by the same
``truth_data_from_record`` the DD-963 vessel uses.
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from shipcast.truth.dd963.multihull import simulate_many
from shipcast.truth.record import TruthData, sea_component_arrays, truth_data_from_record

from ..run.setup import resolve_vessel
from ..scenario.schema import Scenario, ScenarioError
from ..scenario.truth_adapter import truth_config

LOG = logging.getLogger(__name__)

__all__ = ["batch_truth", "batchable", "batch_key"]


def batchable(scn: Scenario) -> bool:
    """Whether ``scn``'s truth can run as one hull of a K-hull model (the DD-963 MuJoCo truth)."""
    return bool(getattr(resolve_vessel(scn), "hull_batch", False))


def batch_key(scn: Scenario) -> tuple:
    """Scenarios with the same key can share one K-hull model (same step, duration and fidelity)."""
    return (scn.vessel.name, scn.truth.fidelity, scn.truth.dt_s, scn.truth.duration_s,
            tuple(scn.truth.keep_approximations))


def batch_truth(scenarios: Sequence[Scenario]) -> list[TruthData]:
    """The truth of every scenario, all stepped as hulls of one MuJoCo model.

    Each scenario's seed makes its own generator (``numpy.random.default_rng(truth.seed)``, as
    ``run_scenario`` makes it), so hull i's truth is that scenario's own truth to round-off.
    """
    scenarios = list(scenarios)
    for s in scenarios:
        if not batchable(s):
            raise ScenarioError(f"{s.source}: [vessel]: only a vessel whose truth is the DD-963 hull loop runs as "
                                f"K hulls per model, not {resolve_vessel(s).name!r}")
    keys = {batch_key(s) for s in scenarios}
    if len(keys) > 1:
        raise ScenarioError(f"scenarios of one K-hull model need the same fidelity, dt and duration; got {sorted(keys)}")
    cfgs = [truth_config(s) for s in scenarios]
    vessel = resolve_vessel(scenarios[0])
    for s, cfg in zip(scenarios, cfgs):
        vessel.check(cfg, None, engine="mujoco")
    recs = simulate_many(cfgs, [np.random.default_rng(s.truth.seed) for s in scenarios], keep="sensor")
    hull = vessel.hull_mesh()
    out = []
    for cfg, rec in zip(cfgs, recs):
        # the DD-963 vessel's own conversion (shipcast.vessel.dd963.DD963Vessel.simulate does the same)
        td = truth_data_from_record(rec, dt=cfg.dt, sensor_stride=cfg.sensor_stride(), channels=cfg.sensors.channels,
                                    hull=hull)
        td.extra.update(sea_component_arrays(rec))
        td.info["hulls_per_model"] = len(scenarios)
        out.append(td)
    LOG.info("batched truth: %d hulls in one model", len(out))
    return out
