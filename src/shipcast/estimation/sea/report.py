"""What :class:`~shipcast.estimation.adaptive.AdaptiveKF` reports of the sea: the per-sample ``sea.*`` extras and
the final ``scores.sea_estimate`` (a mixin; the state it reads is the estimator's: ``_fit``, ``_design``, the
guess and the fit counters)."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["SeaReport"]


class SeaReport:
    """``_sea_extras`` and ``sea_estimate`` for :class:`~shipcast.estimation.adaptive.AdaptiveKF`."""

    def _sea_extras(self) -> dict[str, float]:
        f = self._fit
        if not f:
            g = self.guess
            return {"sea.wm": g["wm_rad_s"], "sea.wm.sigma": math.nan, "sea.hs": g["hs_m"], "sea.hs.sigma": math.nan,
                    "sea.heading": abs(g["heading_rad"]), "sea.heading.sigma": math.nan, "sea.fit_segments": 0.0,
                    **self._second_extras(None)}
        heading = f["phi"] if f["phi_sigma"] <= self.max_heading_sigma else math.nan
        return {"sea.wm": f["wm"], "sea.wm.sigma": f["wm_sigma"], "sea.hs": f["hs"], "sea.hs.sigma": f["hs_sigma"],
                "sea.heading": heading, "sea.heading.sigma": f["phi_sigma"], "sea.fit_segments": f["segments"],
                **self._second_extras(f.get("sec"))}

    def sea_estimate(self) -> dict[str, Any]:
        """Final values for ``scores.sea_estimate``: ``wm_rad_s``, ``hs_m``, ``heading_rad`` (|φ|, report
        convention; None where head or following seas cannot be excluded or its bound exceeds
        ``max_heading_sigma_rad``), their σ, the heading's bound ``heading_crb_rad`` (in head seas: half the
        95 % likelihood-ratio interval ``heading_interval_rad`` over 1.96), the model-error intensities and the fit counters."""
        e = self._sea_extras()
        d = self._design
        head = e["sea.heading"]
        return {"wm_rad_s": e["sea.wm"], "wm_sigma_rad_s": e["sea.wm.sigma"], "hs_m": e["sea.hs"],
                "hs_sigma_m": e["sea.hs.sigma"], "heading_rad": None if not math.isfinite(head) else head,
                "heading_crb_rad": e["sea.heading.sigma"],
                "heading_interval_rad": list(self._fit.get("phi_interval", (math.nan, math.nan))),
                "heading_convention": "|phi|, report (0 = head seas)",
                "model_error_q": {dof: float(v) for dof, v in zip(self._E_dofs, d.q)},
                "model_error_loglik_ratio": float(getattr(self, "_me_lr", 0.0)),
                "low_frequency_q": {dof: float(v) for dof, v in zip(self._lf_dofs, d.q_lf)},
                "low_frequency_loglik_ratio": {dof: float(v) for dof, v in zip(self._lf_dofs, self._lf_lr)},
                "second_system": self._second_summary(),
                "n_fits": self.n_fits, "n_redesigns": self.n_redesigns, "n_sea_changes": self.n_resets,
                "force_model": self._models.summary(),
                "default_guess": dict(self.guess)}
