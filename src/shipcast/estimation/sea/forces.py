"""Where ``adaptive-kf`` gets its models: the vessel's report model, or the one with fitted force filters.

``forces = "report"`` (the default): ``vessel.filter_model`` at each design point, the report's force filters
(eqs 53, 67–68) at the encounter frequency.  Right where the truth *is* the report's model (model-consistent).

``forces = "fitted"``: the force filters fitted to the report-physics truth's exact transfer functions
(:mod:`shipcast.models.fitted_forces`), which the vessel offers through ``force_filter_cache`` (the DD-963
does).  A fit costs 0.2–0.6 s and adaptive-kf builds a model at every lattice node it visits and at every
redesign, so the filters come from the vessel's (heading, ωm) grid cache
(:class:`~shipcast.models.force_filter_cache.ForceFilterCache`): fitted at the grid node nearest the design
point (2.5°, ωm ratio √1.05 by default), once per machine.  The sea filter and the ship block stay at the
exact design point.  Where the node is in following seas (U cos φ < 0, where no fit
exists: the encounter frequency folds) the report's force filters are used (the model says which in
``meta["forces"]``).  Under a model-consistent truth "fitted" is a mismatch (the truth's forces are the
report's), measured in notes/validation_adaptive.md.
"""

from __future__ import annotations

from typing import Any

from ...linear.statespace import StateSpace
from ..protocol import EstimatorError

__all__ = ["ADAPTIVE_FORCE_MODELS", "AdaptiveModels"]

#: the values of adaptive-kf's ``forces`` param
ADAPTIVE_FORCE_MODELS = ("report", "fitted")


class AdaptiveModels:
    """Builds adaptive-kf's unit-Hs (or any-Hs) models at (ωm rad/s, |φ| rad) for ``group`` at ``speed`` m/s.

    ``forces`` "report" | "fitted" (module docstring); ``grid`` the fitted filters' quantisation (a
    :class:`~shipcast.models.force_filter_cache.ForceGrid`, None: the vessel's default); ``cache_root`` the
    disk cache (None: the user cache folder, False: memory only).  ``n_fitted`` / ``n_report`` count the
    builds of each kind."""

    def __init__(self, vessel: Any, group: str, *, speed: float, forces: str = "report", grid=None,
                 cache_root=None, name: str = "adaptive-kf"):
        if forces not in ADAPTIVE_FORCE_MODELS:
            raise EstimatorError(f"estimator {name!r}: param forces must be one of "
                                 f"{', '.join(repr(f) for f in ADAPTIVE_FORCE_MODELS)}, got {forces!r}")
        self.vessel, self.group, self.speed, self.forces = vessel, group, float(speed), forces
        self.cache = None
        if forces == "fitted":
            make = getattr(vessel, "force_filter_cache", None)
            if not callable(make):
                raise EstimatorError(f"estimator {name!r}: param forces 'fitted' needs a vessel that offers fitted force "
                                     f"filters (a force_filter_cache method); {type(vessel).__name__} does not: "
                                     "use forces 'report'")
            self.cache = make(group, speed_m_s=self.speed, grid=grid, root=cache_root)
        self.n_fitted = self.n_report = 0

    def build(self, wm: float, phi: float, hs: float) -> StateSpace:
        """The model at ωm ``wm`` rad/s, heading ``phi`` rad (report φ), Hs ``hs`` m."""
        kw = dict(speed_m_s=self.speed, heading_rad=float(phi), hs_m=float(hs), wm_rad_s=float(wm))
        if self.cache is not None and self.cache.covers(phi, wm):
            self.n_fitted += 1
            return self.vessel.filter_model(self.group, force_filters=self.cache.get(phi, wm), **kw)
        self.n_report += 1
        return self.vessel.filter_model(self.group, **kw)

    def summary(self) -> dict:
        """JSON-able: the force model, the builds of each kind, the cache's counters and grid."""
        out: dict[str, Any] = {"forces": self.forces, "builds_fitted": self.n_fitted, "builds_report": self.n_report}
        c = self.cache
        if c is not None:
            out.update(fits=c.fits, fit_seconds=c.fit_seconds, hits_memory=c.hits_memory, hits_disk=c.hits_disk,
                       grid={"phi_step_rad": c.grid.phi_step_rad, "wm_ref_rad_s": c.grid.wm_ref,
                             "wm_ratio": c.grid.wm_ratio})
        return out
