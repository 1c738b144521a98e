"""adaptive-kf's low-frequency error states: the fit of their intensities below the wave band (a mixin of
:class:`~shipcast.estimation.adaptive.AdaptiveKF`; the states themselves are built in its ``_make_design``).

Below the wave band (``lf_band_rad_s``) the truth's sway and yaw can drift (second-order and nonlinear forces
the report's model lacks); one first-order state per DOF of ``lf_dofs`` takes it, its intensity fitted channel
by channel by the Whittle likelihood of the low-frequency bins over the fitted model's own density there
(:func:`~shipcast.estimation.sea_fit.fit_low_frequency`).
"""

from __future__ import annotations

import numpy as np

from ...statespace import StateSpace
from .likelihood.whittle import fit_low_frequency, low_frequency_density, model_error_inputs, periodogram, unit_response

__all__ = ["LowFrequency"]


class LowFrequency:
    """:meth:`_fit_low_frequency`."""

    def _fit_low_frequency(self, win: np.ndarray, lf_mem: tuple[float, list], weight: float, unit: StateSpace,
                           s: float, q_force: np.ndarray) -> np.ndarray:
        """The low-frequency error intensities q_lf (n_lf,) from the window ``win`` (m, p) and the stored
        windows ``lf_mem`` (the current record's scale, the stored windows scaled as the sea fit's
        :class:`~shipcast.estimation.sea_memory.Selection`), over the fitted model's own density there (``unit`` the unit-Hs model, ``s``
        = Hs² m², ``q_force`` the force model error), each kept where its log-likelihood ratio against
        zero reaches ``model_error_threshold`` (the same test as the force model error).  With a second wave system
        ``unit`` is the two-system unit model and ``s`` = (Hs₁², Hs₂²)."""
        if self._lf_bins is None:
            return np.zeros(0)
        m = win.shape[0]
        if m not in self._lf_kernels:  # the taper's spectral window and g of a record length: a few lengths only
            kern = self._lf_bins.kernel(m)
            self._lf_kernels[m] = (kern, low_frequency_density(self._lf_bins, m, self.lf_corner, kernel=kern))
        kern, g = self._lf_kernels[m]
        key = (id(unit), m)
        if self._lf_spectra is None or self._lf_spectra[0] != key:
            E = model_error_inputs(unit, self._E_dofs)
            R = unit_response(unit, unit.output_rows(self._channels), self._lf_bins.fine,
                              inputs=np.hstack([unit.G, E]),
                              intensity=np.concatenate([np.diag(unit.W), np.ones(E.shape[1])]))
            self._lf_spectra = (key, np.stack(self._input_spectra(kern, R, unit.G.shape[1], E.shape[1])), unit)
        th = np.concatenate([np.atleast_1d(s), q_force])
        B = np.tensordot(th, self._lf_spectra[1], axes=1)  # (J, p, p)
        d_lf, _ = periodogram(win, self._lf_bins)
        D = np.stack([lf_mem[0] * d_lf] + lf_mem[1])
        q, lr = fit_low_frequency(D, self._Nd, g, self._lf_chan, weight=weight, base=B)
        self._lf_lr = lr
        return np.where(lr >= self.model_error_threshold, q, 0.0)
