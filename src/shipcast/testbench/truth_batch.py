"""The MuJoCo truths of several scenarios at once: K hulls in one model (:mod:`shipcast.truth.multihull`).

:func:`batch_truth` is :func:`shipcast.testbench.truth_adapter.simulate_truth` for a list of DD-963
scenarios that share a physics step, a duration and a rigid-body treatment (the seeds of one case, or the
cases of a sweep at one fidelity): each scenario's :class:`~shipcast.testbench.runner.TruthData` equals its
own ``simulate_truth`` to round-off (tests/test_testbench_truth_batch.py), and
``run_scenario(scn, truth=td)`` scores it.  The conversion of the truth record to the runner's clock below
mirrors ``simulate_truth`` (which runs one hull and cannot take a record); the test compares the two.
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from shipcast import truth as T
from shipcast.truth.multihull import simulate_many

from .runner import TruthData
from .scenario import Scenario, ScenarioError
from .truth_adapter import _hull_mesh, truth_config

LOG = logging.getLogger(__name__)

__all__ = ["batch_truth", "batchable", "batch_key"]


def batchable(scn: Scenario) -> bool:
    """Whether ``scn``'s truth can run as one hull of a K-hull model (the DD-963 MuJoCo truth)."""
    return scn.vessel.name == "dd963"


def batch_key(scn: Scenario) -> tuple:
    """Scenarios with the same key can share one K-hull model (same step, duration and fidelity)."""
    return (scn.vessel.name, scn.truth.fidelity, scn.truth.dt_s, scn.truth.duration_s,
            tuple(scn.truth.keep_approximations))


def _truth_data(cfg, rec) -> TruthData:
    """The runner's TruthData of one truth record, at the sensor clock (as ``truth_adapter.simulate_truth``)."""
    t_meas = np.asarray(rec.t_meas, float)
    idx = np.rint(t_meas / cfg.dt).astype(int)
    truth = {}
    for name in (*cfg.dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in rec.truth:
            truth[name] = np.asarray(rec[name], float)[idx]
    for dof in cfg.dofs:
        for suffix in (".vel", ".acc"):
            if f"{dof}{suffix}" in rec.truth:
                truth[f"{dof}{suffix}"] = np.asarray(rec[f"{dof}{suffix}"], float)[idx]
    qpos = np.asarray(rec.qpos, float)[idx]
    dt = cfg.dt
    info = {"engine": "mujoco", "physics_steps": cfg.n_steps, "physics_dt_s": dt, "sensor_stride": cfg.sensor_stride(),
            "truth_meta": {k: v for k, v in rec.meta.items() if k != "config"}, "hulls_per_model": "batched"}

    def model_factory(dt=dt):
        return T.build_hull_model(dt=dt)

    return TruthData(t=t_meas, truth=truth, meas={ch: np.array(v, float) for ch, v in rec.measured.items()},
                     states=None, state_names=(), pose_t=t_meas.copy(), pose_pos=qpos[:, :3].copy(),
                     pose_quat=qpos[:, 3:7].copy(), qpos=qpos, model_factory=model_factory, hull=_hull_mesh(),
                     info=info)


def batch_truth(scenarios: Sequence[Scenario]) -> list[TruthData]:
    """The truth of every scenario, all stepped as hulls of one MuJoCo model.

    Each scenario's seed makes its own generator (``numpy.random.default_rng(truth.seed)``, as
    ``run_scenario`` makes it), so hull i's truth is that scenario's own truth to round-off.
    """
    scenarios = list(scenarios)
    for s in scenarios:
        if not batchable(s):
            raise ScenarioError(f"{s.source}: [vessel] name: only the DD-963 truth runs as K hulls per model, "
                                f"not {s.vessel.name!r}")
    keys = {batch_key(s) for s in scenarios}
    if len(keys) > 1:
        raise ScenarioError(f"scenarios of one K-hull model need the same fidelity, dt and duration; got {sorted(keys)}")
    cfgs = [truth_config(s) for s in scenarios]
    recs = simulate_many(cfgs, [np.random.default_rng(s.truth.seed) for s in scenarios])
    meas_channels = [tuple(s.sensors.channels) for s in scenarios]
    out = []
    for cfg, rec, ch in zip(cfgs, recs, meas_channels):
        td = _truth_data(cfg, rec)
        td.meas = {c: td.meas[c] for c in ch}
        out.append(td)
    LOG.info("batched truth: %d hulls in one model", len(out))
    return out
