"""adaptive-kf's optional second wave system (``second_system = true``): the fit at each refit and the
combined model (:mod:`shipcast.estimation.sea_systems`).  A mixin of
:class:`~shipcast.estimation.adaptive.AdaptiveKF`: it uses the estimator's own state and methods.

At every refit, after the one-system fit (ωm, |φ|, Hs and the model-error q), a second long-crested system
(ωm₂, |φ₂|, Hs₂) is searched on the same lattice (globally when the primary's search is global, else
locally from the last secondary node; while none is kept, only every ``second_every_s``, 600 s, and at
the global searches, and it climbs from its first nodes only where their best ratio reaches a quarter of
the threshold: a swell persists for hours, and on the bench's 1-h cost record the search at every 300 s with
every climb cost 7–10 µs per measurement), the two alternately re-fitted, and θ = (Hs₁², Hs₂², q) fitted
jointly.  It is kept only where the log-likelihood ratio against the one-system fit reaches the threshold
(:func:`~shipcast.estimation.sea_systems.secondary_lr_threshold`: a Bonferroni bound over the lattice's
nodes of the boundary test s₂ ≥ 0, ≈ 10.4 for the 35 × 23 sway-roll-yaw lattice, at 2e-3 per fit under a
one-system truth).  Without a kept system the estimator is the one-system one exactly.
"""

from __future__ import annotations

import math

import numpy as np

from ...statespace import StateSpace
from ..protocol import EstimatorError
from .likelihood.systems import combine_systems, fit_two_systems, secondary_lr_threshold

__all__ = ["SecondSystem"]


class SecondSystem:
    """The second-system fit and model for :class:`~shipcast.estimation.adaptive.AdaptiveKF`."""

    def _init_second(self, p: dict, positive) -> None:
        """Pop the params ``second_system``, ``second_system_threshold``, ``second_every_s`` from ``p``."""
        v = p.pop("second_system", False)
        if isinstance(v, str) and v.strip().lower() in ("true", "false"):  # the command line's --param gives text
            v = v.strip().lower() == "true"
        if not isinstance(v, (bool, np.bool_)):
            raise EstimatorError(f"estimator 'adaptive-kf': param second_system must be true or false, got {v!r}")
        self.second_system = bool(v)
        st = p.pop("second_system_threshold", None)
        self.second_system_threshold = None if st is None else positive("second_system_threshold", st, "")
        self.second_every_s = positive("second_every_s", p.pop("second_every_s", 600.0), "s")

    def _start_second(self, n_nodes: int) -> None:
        """The per-run state, for a lattice of ``n_nodes`` (ωm, |φ|) nodes."""
        self._sec_node = None  # the secondary's last lattice node (kept or not): the next local search's start
        self._sec_lr = 0.0
        self._sec_last = -math.inf
        self._sec_unit = None  # ((primary point, secondary point), the two-system unit model)
        self._sec_dominant: dict = {}  # the lattice nodes' dominant components (sea_systems._dominant)
        self._sec_threshold = (self.second_system_threshold if self.second_system_threshold is not None
                               else secondary_lr_threshold(n_nodes))

    def _second_extras(self, sec) -> dict[str, float]:
        """``sea2.wm``, ``sea2.hs``, ``sea2.heading`` (rad/s, m, rad; NaN where none is kept) and
        ``sea2.loglik_ratio`` (the last search's), with ``second_system`` on; else nothing."""
        if not self.second_system:
            return {}
        sec = sec or (math.nan,) * 3
        return {"sea2.wm": sec[0], "sea2.hs": sec[2], "sea2.heading": sec[1], "sea2.loglik_ratio": self._sec_lr}

    def _second_summary(self) -> dict | None:
        """``sea_estimate()["second_system"]``: kept, its ωm₂ (rad/s), |φ₂| (rad, report convention), Hs₂ (m), the
        last log-likelihood ratio and the threshold; None with ``second_system`` off.  The primary's σ in
        ``sea_estimate`` stay the one-system fit's Cramér–Rao bounds."""
        if not self.second_system:
            return None
        d = self._design.sec
        return {"kept": d is not None, "wm_rad_s": None if d is None else d[0], "heading_rad": None if d is None else d[1],
                "hs_m": None if d is None else d[2], "loglik_ratio": float(self._sec_lr),
                "threshold": float(self._sec_threshold)}

    def _combined_unit(self, wm: float, phi: float, unit: StateSpace, sec_point: tuple) -> StateSpace:
        """The unit-Hs model of two systems: ``unit`` (the primary at (ωm, |φ|)) and the secondary at
        ``sec_point`` = (ωm₂, |φ₂|), cached for the last pair."""
        key = (wm, phi, float(sec_point[0]), float(sec_point[1]))
        if self._sec_unit is None or self._sec_unit[0] != key:
            self._sec_unit = (key, combine_systems(unit, self._model(float(sec_point[0]), float(sec_point[1]), 1.0)))
        return self._sec_unit[1]

    def _fit_second(self, D: np.ndarray, weight: float, s: float, q: np.ndarray, wm: float, phi: float,
                    ref: StateSpace, fit, glob: bool):
        """The second system at this refit.  ``D`` (K, J, p) the segments, ``s`` = Hs₁² and ``q`` the
        one-system fit at (``wm``, ``phi``) (its unit model ``ref``, lattice fit ``fit``).

        Returns (sec, s, q, wm, phi, ref, fit): sec = (ωm₂, |φ₂|, Hs₂, i₂, k₂) or None (not kept: the
        other values unchanged); where kept, the primary's point is its lattice node when the joint fit
        moved it, and s, q the joint fit's.  A kept secondary whose node and Hs₂ (within ``redesign_rel``)
        did not move is returned as the current design's, so that it does not force a redesign."""
        if self._design.sec is None and self._t - self._sec_last < self.second_every_s and not glob:
            return None, s, q, wm, phi, ref, fit  # no second system now: searched every ``second_every_s``
        self._sec_last = self._t
        spectra = self._me_spectra[1]
        E = list(spectra[1:]) if self.model_error else []
        theta1 = np.concatenate([[s], q if self.model_error else np.zeros(0)])
        tf = fit_two_systems(self._lattice, spectra[0], E, self._Nd, D, weight=weight, theta1=theta1,
                             node1=(fit.i_wm, fit.i_phi), start2=self._sec_node, global_search=glob,
                             rounds=8 if glob else 2, cache=self._sec_dominant,
                             gate=0.5 * self._sec_threshold)
        self._sec_lr = tf.lr
        # the search starts from the last secondary node, kept or not (globally every ``global_every_s``)
        self._sec_node = tf.secondary if tf.secondary[0] >= 0 else None
        if tf.secondary[0] < 0 or tf.lr < self._sec_threshold or tf.theta[1] <= 0.0:
            return None, s, q, wm, phi, ref, fit
        prim, secn, s, s2 = tf.primary, tf.secondary, float(tf.theta[0]), float(tf.theta[1])
        if s2 > s:  # the primary is the larger system (its ship block is the model's, its sea is ``sea.*``)
            prim, secn, s, s2 = secn, prim, s2, s
        self._sec_node = secn
        i2, k2 = secn
        lat = self._lattice
        hs2 = math.sqrt(s2)
        if prim != (fit.i_wm, fit.i_phi):  # the primary moved to another lattice node
            wm, phi = float(lat.wm_nodes[prim[0]]), float(lat.phi_nodes[prim[1]])
            ref = self._model(wm, phi, 1.0)
        q = np.asarray(tf.theta[2:], dtype=float).copy() if self.model_error else q
        old = self._design.sec
        if old is not None and old[3:] == (i2, k2) and abs(math.log(hs2 / old[2])) <= self.redesign_rel:
            return old, s, q, wm, phi, ref, fit
        return (float(lat.wm_nodes[i2]), float(lat.phi_nodes[k2]), hs2, i2, k2), s, q, wm, phi, ref, fit
