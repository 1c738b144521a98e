"""Scenario → :mod:`shipcast.truth` configuration → MuJoCo truth run → :class:`~shipcast.bench.runner.TruthData`.

The bench speaks scenarios (:mod:`shipcast.bench.scenario`), the truth package speaks
:class:`shipcast.truth.TruthConfig`.  This module is the one translation between them and uses
only the truth package's public API (``TruthConfig``, ``SeaConfig``, ``SeaChange``,
``SensorConfig``, ``Physics``, ``simulate`` and the ``TruthRecord`` it returns).

Mapping (both sides SI):

=================================  =================================================================
scenario                           truth
=================================  =================================================================
``vessel.group``                   ``TruthConfig.group``
``truth.fidelity``                 ``TruthConfig.fidelity``
``truth.speed / duration / dt``    ``speed`` (m/s), ``duration`` (s), ``dt`` (s)
``truth.sea.heading``              ``TruthConfig.heading`` (rad, 0 = head seas)
``truth.sea.{spectrum,hs,wm}``     ``SeaConfig.{spectrum,hs,wm}``; ``gamma``; ``components`` →
                                   ``n_components`` (the truth needs ≥ 200)
``truth.sea.spreading``            ``SeaConfig.spreading_s`` (0 = long-crested = None)
``truth.sea.swell``                ``SeaConfig.swell_{hs,wm,heading}``
``truth.sea.changes[i]``           ``SeaChange(t_start=at, t_end=at+ramp, hs, wm)`` (an omitted
                                   value keeps the previous one)
``filter.sea_variant``             ``SeaConfig.sea_variant`` (so a model-consistent truth is the
                                   filter's own shaping filter)
``truth.keep_approximations``      ``Physics`` switches set to False (report physics only)
``sensors.*``                      ``SensorConfig`` (channels, dt = period, noise intensity V with
                                   Rd = V/dt, calibration, dropout, disconnected)
``predictor.deck_point``           ``SensorConfig.deck_point`` (x, y, z) m
``truth.seed``                     ``simulate(config, np.random.default_rng(seed))`` — the truth
                                   splits it into the sea and sensor streams itself
=================================  =================================================================

Progress: :func:`shipcast.truth.simulate` has no per-step callback and no way to continue a
run, so the truth stage reports two events — ``progress("truth", 0, n_steps)`` before and
``progress("truth", n_steps, n_steps)`` after.  A Ctrl-C inside the simulation ends the stage
with nothing kept (the runner writes a partial result saying so).
"""

from __future__ import annotations

import logging
from typing import Callable

import numpy as np

from .scenario import Scenario, ScenarioError

LOG = logging.getLogger(__name__)

__all__ = ["truth_config", "simulate_truth", "PHYSICS_SWITCHES"]

Progress = Callable[[str, int, int], None]

#: report approximations a report-physics scenario may keep (``truth.keep_approximations``)
PHYSICS_SWITCHES = ("exact_spectrum", "force_at_wave_frequency", "quadratic_roll_damping", "nonlinear_rigid_body")


def _sea_changes(scn: Scenario):
    from shipcast.truth import SeaChange

    s = scn.truth.sea
    out = []
    hs, wm = s.hs_m, s.wm_rad_s
    for c in s.changes:
        hs = c.hs_m if c.hs_m is not None else hs
        wm = c.wm_rad_s if c.wm_rad_s is not None else wm
        out.append(SeaChange(t_start=c.at_s, t_end=c.at_s + c.ramp_s, hs=hs, wm=wm))
    return tuple(out)


def truth_config(scn: Scenario):
    """The :class:`shipcast.truth.TruthConfig` of scenario ``scn`` (see the module table).

    Raises :class:`ScenarioError` naming the scenario file and key when the scenario asks for
    something the truth cannot run (its own :class:`~shipcast.truth.TruthConfigError` message is kept).
    """
    from shipcast.truth import Physics, SeaConfig, SensorConfig, TruthConfig, TruthConfigError

    tr, s, sens = scn.truth, scn.truth.sea, scn.sensors
    try:
        sea = SeaConfig(
            spectrum=s.spectrum, hs=s.hs_m, wm=s.wm_rad_s, gamma=s.gamma,
            swell_hs=s.swell.hs_m if s.swell else None, swell_wm=s.swell.wm_rad_s if s.swell else None,
            swell_heading=s.swell.heading_rad if s.swell else None,
            spreading_s=s.spreading_s if s.spreading_s > 0 else None,
            n_components=max(int(s.components), 200), sea_variant=scn.filter.sea_variant,
            changes=_sea_changes(scn))
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: [truth.sea] the truth cannot run this sea: {exc}") from None
    if tr.fidelity == "model-consistent":
        if tr.keep_approximations:
            raise ScenarioError(f"{scn.source}: [truth] keep_approximations: a model-consistent truth keeps every "
                                "approximation already; the key needs fidelity report-physics or realistic-sea")
        physics = Physics.linear()
    else:
        for name in tr.keep_approximations:
            if name not in PHYSICS_SWITCHES:
                raise ScenarioError(f"{scn.source}: [truth] keep_approximations: unknown approximation {name!r}; "
                                    f"choose from {', '.join(PHYSICS_SWITCHES)}")
        physics = Physics(**{name: name not in tr.keep_approximations for name in PHYSICS_SWITCHES})
    dp = scn.predictor.deck_point
    try:
        sensors = SensorConfig(channels=tuple(sens.channels), dt=sens.period_s, noise_intensity=dict(sens.noise),
                               calibration=dict(sens.calibration), dropout_probability=sens.dropout,
                               disconnected=tuple(sens.disconnected),
                               deck_point=None if dp is None else (dp.x_m, dp.y_m, dp.z_m))
        return TruthConfig(group=scn.vessel.group, fidelity=tr.fidelity, speed=tr.speed_m_s, heading=s.heading_rad,
                           sea=sea, duration=tr.duration_s, dt=tr.dt_s, physics=physics, sensors=sensors)
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: the truth cannot run this scenario: {exc}") from None


def _hull_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The truth hull's visual form (the mesh its MuJoCo body carries), m, for recordings."""
    from shipcast.truth.hull import hull_mesh
    from shipcast.vessel.dd963 import load_dd963

    p = load_dd963().particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"], block_coefficient=p["block_coefficient"])
    return np.asarray(v, float), np.asarray(f, np.uint32)


def simulate_truth(scn: Scenario, rng: np.random.Generator, *, progress: Progress | None = None):
    """Run the MuJoCo truth of ``scn`` and return the runner's :class:`~shipcast.bench.runner.TruthData`.

    Everything is returned at the sensor clock (``t = rec.t_meas``): truth signals are the physics-step
    values at the sample instants, the hull poses too (``pose_*``, ``qpos`` (N, 7)).  ``states`` is None:
    the MuJoCo state is not the filter model's state vector, so NEES is scored on the motions.
    """
    from shipcast import truth as T

    from .runner import TruthData

    if scn.vessel.name != "dd963":
        raise ScenarioError(f"{scn.source}: [vessel] name: the MuJoCo truth models only the DD-963 hull, "
                            f"not {scn.vessel.name!r}")
    cfg = truth_config(scn)
    n = cfg.n_steps
    if progress is not None:
        progress("truth", 0, n)
    rec = T.simulate(cfg, rng)
    if progress is not None:
        progress("truth", n, n)
    stride = cfg.sensor_stride()
    t_meas = np.asarray(rec.t_meas, float)
    idx = np.rint(t_meas / cfg.dt).astype(int)
    if idx.size and (idx[-1] >= rec.t.size or not np.allclose(rec.t[idx], t_meas, rtol=0, atol=1e-9 * max(1.0, t_meas[-1]))):
        raise RuntimeError("truth record: sensor times are not physics-step times")  # pragma: no cover
    truth = {}
    for name in (*cfg.dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in rec.truth:
            truth[name] = np.asarray(rec[name], float)[idx]
    for dof in cfg.dofs:
        for suffix in (".vel", ".acc"):
            if f"{dof}{suffix}" in rec.truth:
                truth[f"{dof}{suffix}"] = np.asarray(rec[f"{dof}{suffix}"], float)[idx]
    meas = {ch: np.array(rec.measured[ch], float) for ch in scn.sensors.channels}
    qpos = np.asarray(rec.qpos, float)[idx]
    dt = cfg.dt
    info = {"engine": "mujoco", "physics_steps": n, "physics_dt_s": dt, "sensor_stride": stride,
            "truth_meta": {k: v for k, v in rec.meta.items() if k != "config"}}

    def model_factory(dt=dt):
        return T.build_hull_model(dt=dt)

    return TruthData(t=t_meas, truth=truth, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:7].copy(), qpos=qpos,
                     model_factory=model_factory, hull=_hull_mesh(), info=info)
