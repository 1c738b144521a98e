"""From a scenario to a vessel, a design point and a started estimator's context.

* :func:`resolve_vessel` — ``[vessel] file`` (relative to the scenario file) or ``[vessel] name`` through the
  registry (:mod:`shipcast.vessel.registry`).
* :func:`design_point` — the report filter's :class:`~shipcast.vessel.DesignPoint` (``[filter.design]``, by
  default the truth's sea), with the sea's spectrum and the number of filter directions.
* :func:`make_estimator` — the estimator (``[estimator] kind``, or what the caller passes) and its
  :class:`~shipcast.estimation.protocol.EstimatorContext`: channels and units, the sensors' noise, the
  ship's speed and course, the vessel's description, the deck point, and the sea **only** where
  ``[estimator] knows = ["sea"]`` grants it.  ``report-kf`` keeps the report's assumption: it is designed
  at the design point (by default the truth's sea), and summary.json says so.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np



from ...conventions import LINEAR_DOFS
from ...conventions import DesignPoint, SeaState
from ...estimation.protocol import DeckPoint, EstimatorContext, EstimatorError, Schedule
from ...estimation.registry import load as load_estimator_spec
from ...estimation.report.report_kf import ReportKF
from ...models.database.s175 import DEFAULT_DIRECTIONS
from ...vessel import VesselError
from ..scoring.gates import scored_outputs
from ..scenario.schema import Scenario, ScenarioError, vessel_object
from ..scenario.truth_adapter import truth_sea_track
from ..scenario.truth_adapter import station_keeping_setting

__all__ = ["resolve_vessel", "design_point", "make_estimator", "filter_directions", "vessel_error", "channel_unit"]


def vessel_error(scn: Scenario, exc: VesselError) -> ScenarioError:
    """A vessel's refusal as the scenario's error: ``FILE: [truth.sea] spectrum: …``."""
    section, _, key = exc.key.rpartition(".")
    where = f"[{section}] {key}" if section else f"[{key}]"
    return ScenarioError(f"{scn.source}: {where}: {exc.problem}")


#: the scenario's vessel object (``[vessel] file`` relative to the scenario file, or ``name``)
resolve_vessel = vessel_object


def filter_directions(scn: Scenario) -> int:
    """N_d of a database vessel's filter model: ``[filter] directions`` if given, else 1 for a long-crested
    truth sea and ``shipcast.models.s175.DEFAULT_DIRECTIONS`` for a short-crested one."""
    if scn.filter.directions is not None:
        return int(scn.filter.directions)
    return DEFAULT_DIRECTIONS if scn.truth.sea.spreading_s > 0 else 1


def design_point(scn: Scenario) -> DesignPoint:
    """The scenario's ``[filter.design]`` point completed from the truth's sea and the ``[filter]`` table."""
    s = scn.truth.sea
    return replace(scn.filter.design, spectrum=s.spectrum, gamma=s.gamma, directions=filter_directions(scn),
                   spreading_s=s.spreading_s or None, station_keeping=station_keeping_setting(scn.truth.station_keeping),
                   sea_model=scn.filter.spectrum or "report", force_model=scn.filter.forces or "report")


def channel_unit(channel: str) -> str:
    """SI unit of a measured channel: m or rad, with /s or /s^2 for ``.vel``/``.acc``."""
    base = channel.split(".")[0]
    u = "m" if base in LINEAR_DOFS or channel.startswith("deck.") else "rad"
    if channel.endswith(".vel"):
        return u + "/s"
    if channel.endswith(".acc"):
        return u + "/s^2"
    return u


def _outputs(scn: Scenario, cfg) -> tuple[str, ...]:
    return scored_outputs(scn.vessel.dofs, deck_dofs=cfg.dofs if scn.predictor.deck_point is not None else None)


def course_schedule(scn: Scenario) -> Schedule | None:
    """The ship's speed and course during the record when ``[[truth.sea.changes]]`` turn it (a heading change),
    else None.  The waves' direction is fixed in the earth frame, so the course changes by minus the change
    of the relative heading: course(t) − course(0) = −(φ(t) − φ(0)), rad; speed constant (m/s)."""
    changes = [c for c in scn.truth.sea.changes if c.heading is not None]
    if not changes:
        return None
    knots = sorted({0.0, scn.truth.duration_s} | {c.t_start for c in changes} | {c.t_end for c in changes})
    t = np.array([k for k in knots if k <= scn.truth.duration_s])
    phi = truth_sea_track(scn, t)["heading_rad"]
    return Schedule(t_s=t, speed_m_s=np.full(t.shape, scn.truth.speed_m_s), course_rad=-(phi - phi[0]))


def make_estimator(scn: Scenario, vessel, cfg, *, spec: Any = None, params: dict | None = None,
                   engine: str = "mujoco"):
    """(estimator, context, record) for ``scn``; ``record`` goes to summary.json (what it was, what it knew)."""
    es = scn.estimator
    kind = es.kind if spec is None else spec
    params = dict(es.params if spec is None else (params or {}))
    knows = tuple(es.knows)
    dp = scn.predictor.deck_point
    design = design_point(scn)
    record: dict[str, Any] = {}
    if isinstance(kind, str):
        record["kind"] = kind
        if kind == "report-kf":
            est = ReportKF(mode=params.pop("mode", scn.filter.mode), noise_intensity=scn.filter_noise(),
                           sea_variant=scn.filter.sea_variant, keep_states=engine == "linear", **params)
            design = est.with_model_options(design)
            knows = tuple(sorted(set(knows) | {"sea"}))
            record["design_point"] = {"speed_m_s": design.speed_m_s, "heading_rad": design.heading_rad,
                                      "hs_m": design.hs_m, "wm_rad_s": design.wm_rad_s}
            if (design.sea_model, design.force_model) != ("report", "report"):
                record["model"] = {"spectrum": design.sea_model, "forces": design.force_model}
        elif kind == "oracle":
            try:
                model = vessel.truth_model(cfg)
            except VesselError as exc:
                raise vessel_error(scn, exc) from None
            if model is None:
                raise ScenarioError(f"{scn.source}: [estimator] kind: 'oracle' is the Kalman filter of the truth's own "
                                    f"linearisation, which a {scn.truth.fidelity!r} truth does not have (use a "
                                    "model-consistent scenario)")
            est = ReportKF(mode=params.pop("mode", scn.filter.mode), model=model, noise_intensity=dict(scn.sensors.noise),
                           keep_states=engine == "linear", name="oracle", **params)
            knows = tuple(sorted(set(knows) | {"sea", "truth model"}))
        else:
            path, sep, attr = kind.rpartition(":")
            from_file = spec is None  # the scenario's [estimator] kind, not the caller's (--estimator)
            if (from_file and sep and path.endswith(".py") and not Path(path).is_absolute()
                    and scn.source not in ("<dict>", "")):
                cand = Path(scn.source).parent / path  # a plugin file named in a scenario: beside the scenario
                if cand.is_file():
                    kind = f"{cand}:{attr}"
            try:
                est = load_estimator_spec(kind, params)
            except EstimatorError as exc:
                if not from_file:  # the caller's spec: its own error, not the scenario file's
                    raise
                raise ScenarioError(f"{scn.source}: [estimator] kind: {exc}") from None
    else:
        est = kind
        record["kind"] = type(est).__module__ + ":" + type(est).__qualname__
    record["knows"] = list(knows)
    schedule = course_schedule(scn)
    if schedule is not None:
        record["schedule"] = "course from [[truth.sea.changes]] headings (the ship turns; the waves' direction is fixed)"
    s = scn.truth.sea
    ctx = EstimatorContext(
        channels=tuple(scn.sensors.channels),
        channel_units={c: channel_unit(c) for c in scn.sensors.channels},
        noise_variance={c: float(scn.sensors.noise[c]) / scn.sensors.period_s for c in scn.sensors.channels},
        dt_s=scn.sensors.period_s, outputs=_outputs(scn, cfg), group=scn.vessel.group,
        speed_m_s=scn.truth.speed_m_s, course_rad=0.0, schedule=schedule, vessel=vessel.describe(),
        sea=SeaState(hs_m=s.hs_m, wm_rad_s=s.wm_rad_s, heading_rad=s.heading_rad, spectrum=s.spectrum,
                     gamma=s.gamma) if "sea" in knows else None,
        deck_points=() if dp is None else (DeckPoint(dp.x_m, dp.y_m, dp.z_m),),
        knows=knows, params=params, vessel_object=vessel, design=design)
    return est, ctx, record


