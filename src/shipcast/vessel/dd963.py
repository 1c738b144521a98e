"""The DD-963 of the 1982 report: the parametric heave-pitch / sway-roll-yaw / five-dof models and the
MuJoCo truth of :mod:`shipcast.truth` (all three fidelity levels)."""

from __future__ import annotations

import hashlib
import logging
import math

import numpy as np

from .. import models
from .. import truth as T
from ..hydro.dd963 import load_dd963
from ..models.fit.fitted_forces import FORCE_MODELS
from ..models.cache.force_filter_cache import ForceFilterCache
from ..sea.rational_spectrum import SPECTRUM_MODELS
from ..paths import model_file
from ..truth.config import TruthConfig
from ..truth.record import TruthData, TruthInterrupted, sea_component_arrays, truth_data_from_record
from .base import DesignPoint, Progress, VesselError, check_group, json_particulars

LOG = logging.getLogger(__name__)

__all__ = ["DD963Vessel", "riding_frequency"]


def riding_frequency(speed_m_s: float, heading_rad: float) -> float | None:
    """g/(U|cos φ|) rad/s: the wave frequency that meets the ship at ωe = 0 in following seas (None otherwise).

    A component there pushes sway and yaw (which have no restoring) quasi-statically, and the report's
    lateral force functions, evaluated at the wave frequency, do not attenuate such short waves
    (|F(2.94)|/|F(0.72)| = 0.92 / 0.89 / 0.69 in sway / roll / yaw at U = 15.5 ft/s, 135°), so a truth
    whose band reaches it drifts by metres in sway (notes/validation_bench.md).
    """
    c = math.cos(heading_rad)
    if c >= 0 or speed_m_s <= 0:
        return None
    return load_dd963().g / (speed_m_s * abs(c))  # the g the truth's encounter frequencies use


class DD963Vessel:
    """The report's DD-963 (``models/dd963/dd963.toml``)."""

    name = "dd963"
    groups = ("heave-pitch", "sway-roll-yaw", "five-dof")
    #: capabilities the testbench asks about (it never asks for the name)
    directional_filter = False     # a short-crested, several-direction filter model ([filter] directions)
    truth_bytes_per_step = 0.0     # memory the truth holds per physics step (the DD-963 loop keeps none)
    hull_batch = True              # its truth runs as one hull of a K-hull MuJoCo model (truth.multihull)
    display_length_unit = "ft"     # what the CLI prints and the figures plot its lengths in

    def describe(self) -> dict:
        path = model_file("dd963", "dd963.toml")
        p = load_dd963().particulars
        return {"name": self.name, "kind": "parametric (Triantafyllou, Bodson & Athans 1982)",
                "groups": list(self.groups), "particulars": json_particulars(p), "source": str(path.name),
                "sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "display_length_unit": self.display_length_unit}

    # ------------------------------------------------------------------------------------------ checks
    def check(self, config: TruthConfig, design: DesignPoint | None, *, engine: str = "mujoco") -> None:
        check_group(self, config.group)
        if design is not None:
            if design.sea_model not in SPECTRUM_MODELS:
                raise VesselError("filter.spectrum", f"unknown {design.sea_model!r}; choose one of: "
                                                     f"{', '.join(SPECTRUM_MODELS)}")
            if design.force_model not in FORCE_MODELS:
                raise VesselError("filter.forces", f"unknown {design.force_model!r}; choose one of: "
                                                   f"{', '.join(FORCE_MODELS)}")
            fitted = [(k, v) for k, v in (("spectrum", design.sea_model), ("forces", design.force_model)) if v != "report"]
            if fitted and design.speed_m_s * math.cos(design.heading_rad) < -1e-12:
                key, value = fitted[0]
                raise VesselError(f"filter.{key}", f"{value!r} is fitted for head to beam seas (U cos(heading) >= 0) "
                                                   f"only; the design point is in following seas (heading "
                                                   f"{math.degrees(design.heading_rad):.4g} deg at {design.speed_m_s:g} "
                                                   "m/s): use 'report'")
        if config.station_keeping not in ("auto", "off"):
            raise VesselError("truth.station_keeping", "the DD-963 runs at forward speed on the report's models, "
                                                       "which have their own sway/yaw hydrodynamics: no station keeping "
                                                       "(remove the key or set it to false)")
        w_ride = riding_frequency(config.speed, config.heading)
        if engine == "mujoco" and config.fidelity.value != "model-consistent" and w_ride is not None:
            s = config.sea
            wms = [s.wm] + ([s.swell_wm] if s.swell_wm else []) + [c.wm for c in s.changes]
            band_top = s.omega_max if s.omega_max is not None else 6.0 * max(wms)  # the truth's default band
            if band_top >= w_ride:
                LOG.warning("following seas: wave components near %.3g rad/s meet the ship at encounter frequency "
                            "~0 and drive sway and yaw (no restoring) quasi-statically; the truth's band reaches "
                            "%.3g rad/s. Set [truth.sea] omega_max below %.3g rad/s unless that drift is what you "
                            "want to study", w_ride, band_top, w_ride)

    # ------------------------------------------------------------------------------------------ models
    def filter_model(self, group: str, *, speed_m_s: float, heading_rad: float, hs_m: float, wm_rad_s: float,
                     sea_variant: str | None = None, deck_point=None, design: DesignPoint | None = None,
                     force_filters=None):
        """The report's parametric model (:func:`shipcast.models.build_model`) with deck outputs if asked; the
        design's ``sea_model`` / ``force_model`` choose the fitted sea and force filters instead of the report's.
        ``force_filters``: fitted force filters computed beforehand (from :meth:`force_filter_cache`), used as
        given: the force model is then "fitted" whatever the design says."""
        kw = dict(speed=speed_m_s, heading=heading_rad, hs=hs_m, wm=wm_rad_s)
        if sea_variant:
            kw["sea_variant"] = sea_variant
        if design is not None and (design.sea_model, design.force_model) != ("report", "report"):
            kw.update(spectrum=design.sea_model, forces=design.force_model)
            if design.sea_model != "report" and design.spreading_s:
                kw["spreading_s"] = design.spreading_s  # fitted to the short-crested sea's own encounter density
        if force_filters is not None:
            kw.update(forces="fitted", force_filters=force_filters)
        try:
            model = models.build_model(group, **kw)
        except models.ModelParameterError as exc:  # an option's refusal names the option's key
            key = next((k for k in ("spectrum", "forces") if "spectrum" in kw and str(exc).startswith(k)), None)
            if key is None:
                raise
            raise VesselError(f"filter.{key}", str(exc)) from None
        if deck_point is not None:
            model = models.deck_point_outputs(model, x=deck_point[0], y=deck_point[1], z=deck_point[2])
        return model

    def force_filter_cache(self, group: str, *, speed_m_s: float, grid=None, root=None):
        """A :class:`~shipcast.models.force_filter_cache.ForceFilterCache` of the fitted force filters (force
        model "fitted") of ``group`` at ``speed_m_s`` m/s on ``grid`` (a ``ForceGrid``; None: the default
        2.5° × √1.05 grid), on disk under ``root`` (None: the user cache folder; False: memory only): for
        estimators that redesign their model at many design points."""
        check_group(self, group)
        return ForceFilterCache(group, speed=speed_m_s, grid=grid, root=root)

    def truth_model(self, config: TruthConfig):
        """The model-consistent truth's linearisation: the report's model at the truth's own sea."""
        if config.fidelity.value != "model-consistent":
            return None
        dp = config.sensors.deck_point if config.sensors is not None else None
        return self.filter_model(config.group, speed_m_s=config.speed, heading_rad=config.heading,
                                 hs_m=config.sea.hs, wm_rad_s=config.sea.wm, sea_variant=config.sea.sea_variant,
                                 deck_point=dp)

    # ------------------------------------------------------------------------------------------ truth
    @staticmethod
    def hull_mesh() -> tuple[np.ndarray, np.ndarray]:
        """The truth hull's visual form (the mesh its MuJoCo body carries), m, for recordings."""
        from ..truth.hull import hull_mesh

        p = load_dd963().particulars
        v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"],
                         block_coefficient=p["block_coefficient"])
        return np.asarray(v, float), np.asarray(f, np.uint32)

    def simulate(self, config: TruthConfig, rng: np.random.Generator, *, progress: Progress | None = None) -> TruthData:
        """The MuJoCo truth of ``config`` at the sensor clock: the loop keeps only the sensor instants
        (memory grows at the sensor rate), reports ``progress("truth", done, total)`` from inside the
        stepping loop, and on Ctrl-C raises :class:`~shipcast.truth.TruthInterrupted` with ``truth_data``,
        the TruthData of what was simulated (None if nothing was).  ``states`` is None: the MuJoCo state
        is not the filter model's state vector, so NEES is scored on the motions."""
        n = config.n_steps
        cb = None
        if progress is not None:
            progress("truth", 0, n)
            cb = lambda done, total: progress("truth", done, total)  # noqa: E731
        try:
            rec = T.simulate(config, rng, progress=cb, keep="sensor")
        except TruthInterrupted as exc:
            r = exc.record
            exc.truth_data = self._truth_data(config, r) if r is not None and r.t_meas.size else None
            raise
        return self._truth_data(config, rec)

    def simulate_segments(self, config: TruthConfig, rng: np.random.Generator, *, segment_s: float,
                          progress: Progress | None = None):
        """:meth:`simulate` handed on in segments of ``segment_s`` seconds (rounded up to whole chunks of the
        stepping loop): yields a TruthData per segment, the same bits as :meth:`simulate` put together
        (:func:`shipcast.truth.simulator.simulate_segments`), so a long record is never held whole.  On
        Ctrl-C, :class:`~shipcast.truth.TruthInterrupted` carries the unfinished segment's ``truth_data``."""
        n = config.n_steps
        cb = None
        if progress is not None:
            progress("truth", 0, n)
            cb = lambda done, total: progress("truth", done, total)  # noqa: E731
        hull = self.hull_mesh()
        try:
            steps = config.n_steps if not math.isfinite(segment_s) else max(1, int(round(segment_s / config.dt)))
            for rec in T.simulate_segments(config, rng, segment_steps=min(steps, max(config.n_steps, 1)),
                                         progress=cb):
                yield self._truth_data(config, rec, hull=hull)
        except TruthInterrupted as exc:
            r = exc.record
            exc.truth_data = self._truth_data(config, r, hull=hull) if r is not None and r.t_meas.size else None
            raise

    def _truth_data(self, config: TruthConfig, rec, *, hull=None) -> TruthData:
        td = truth_data_from_record(rec, dt=config.dt, sensor_stride=config.sensor_stride(),
                                    channels=config.sensors.channels, hull=self.hull_mesh() if hull is None else hull)
        td.extra.update(sea_component_arrays(rec))
        return td
