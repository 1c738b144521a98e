"""Scenario → :mod:`shipcast.truth` configuration: the one translation between the testbench's scenarios
and the truth's own :class:`shipcast.truth.TruthConfig`, which is what a vessel is given (a vessel never sees
the scenario; :mod:`shipcast.vessel`).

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
``truth.sea.omega_max``            ``SeaConfig.omega_max`` (None = the truth's default band)
``truth.sea.swell``                ``SeaConfig.swell_{hs,wm,heading}``
``truth.sea.changes[i]``           the same :class:`~shipcast.truth.SeaChange` (``t_start`` = at, ``t_end`` =
                                   at + ramp; an omitted value keeps the previous one)
``filter.sea_variant``             ``SeaConfig.sea_variant`` (so a model-consistent truth is the
                                   filter's own shaping filter)
``truth.keep_approximations``      ``Physics`` switches set to False (report physics only)
``sensors.*``                      ``SensorConfig`` (channels, dt = period, noise intensity V with
                                   Rd = V/dt, calibration, dropout, disconnected)
``predictor.deck_point``           ``SensorConfig.deck_point`` (x, y, z) m
``truth.seed``                     ``vessel.simulate(config, np.random.default_rng(seed))`` — the
                                   truth splits it into the sea and sensor streams itself
``truth.station_keeping``          ``TruthConfig.station_keeping``: the StationKeeping, ``"off"``
                                   (false) or ``"auto"`` (unset: the vessel's default)
=================================  =================================================================
"""

from __future__ import annotations

import logging

import numpy as np

from ...truth import Physics, SeaConfig, SensorConfig, TruthConfig, TruthConfigError
from .schema import Scenario, ScenarioError

LOG = logging.getLogger(__name__)

__all__ = ["truth_config", "truth_sea", "truth_sea_track", "PHYSICS_SWITCHES", "station_keeping_setting"]

#: report approximations a report-physics scenario may keep (``truth.keep_approximations``)
PHYSICS_SWITCHES = ("exact_spectrum", "force_at_wave_frequency", "quadratic_roll_damping", "nonlinear_rigid_body")


def station_keeping_setting(value):
    """The truth's station-keeping setting of a scenario's ``truth.station_keeping`` (None: "auto", False: "off")."""
    if value is None:
        return "auto"
    return "off" if value is False else value


def truth_sea(scn: Scenario) -> SeaConfig:
    """The truth's :class:`~shipcast.truth.SeaConfig` of ``scn`` (a :class:`ScenarioError` naming the file
    where the truth cannot run the sea)."""
    s = scn.truth.sea
    try:
        return SeaConfig(
            spectrum=s.spectrum, hs=s.hs_m, wm=s.wm_rad_s, gamma=s.gamma,
            swell_hs=s.swell.hs_m if s.swell else None, swell_wm=s.swell.wm_rad_s if s.swell else None,
            swell_heading=s.swell.heading_rad if s.swell else None,
            spreading_s=s.spreading_s if s.spreading_s > 0 else None,
            n_components=max(int(s.components), 200), sea_variant=scn.filter.sea_variant,
            changes=s.changes, omega_max=s.omega_max_rad_s)
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: [truth.sea] the truth cannot run this sea: {exc}") from None


def truth_config(scn: Scenario):
    """The :class:`shipcast.truth.TruthConfig` of scenario ``scn`` (see the module table).

    Raises :class:`ScenarioError` naming the scenario file and key when the scenario asks for
    something the truth cannot run (its own :class:`~shipcast.truth.TruthConfigError` message is kept).
    """
    tr, s, sens = scn.truth, scn.truth.sea, scn.sensors
    if s.spreading_s > 0 and tr.fidelity != "realistic-sea":
        raise ScenarioError(f"{scn.source}: [truth] fidelity: {tr.fidelity!r} cannot run a short-crested sea "
                            f"([truth.sea] spreading = {s.spreading_s:g}): use 'realistic-sea' or spreading = 0")
    sea = truth_sea(scn)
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
                           sea=sea, duration=tr.duration_s, dt=tr.dt_s, physics=physics, sensors=sensors,
                           station_keeping=station_keeping_setting(tr.station_keeping))
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: the truth cannot run this scenario: {exc}") from None


def truth_sea_track(scn: Scenario, t: np.ndarray) -> dict[str, np.ndarray]:
    """The truth's sea at times ``t`` (s): ``hs_m``, ``wm_rad_s``, ``heading_rad`` (the report's φ), following
    ``[[truth.sea.changes]]`` (linear ramps; an omitted value keeps the previous one): the truth's own
    :meth:`~shipcast.truth.SeaConfig.state_at` and :meth:`~shipcast.truth.SeaConfig.heading_at`."""
    t = np.asarray(t, float)
    sea = truth_sea(scn)
    hs, wm = sea.state_at(t)
    return {"hs_m": np.asarray(hs, float), "wm_rad_s": np.asarray(wm, float),
            "heading_rad": np.asarray(sea.heading_at(t, scn.truth.sea.heading_rad), float)}
