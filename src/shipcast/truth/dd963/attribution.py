"""Sampling-free linear predictions for the report-physics attribution (bench/truth_attribution.py).

No mujoco here: spectra, the report's force transfer functions and the model's ship block.
"""

from __future__ import annotations

import math

import numpy as np

from ... import models
from ...sea import spectra
from ...sea.encounter import wave_frequencies
from ..config import Physics, TruthConfig
from .excitation import _dd963_g, linear_motion_rao

__all__ = ["spectral_std", "equivalent_fbv"]


def spectral_std(cfg: TruthConfig, ph: Physics, fbv: float | None = None) -> dict[str, float]:
    """Linear prediction of each DOF's std for switch set ``ph`` (rigid body linear), roll damping factor ``fbv``."""
    sea = cfg.sea
    if ph.exact_spectrum:
        w = np.linspace(0.4 * sea.wm, 6.0 * sea.wm, 40001)
        we, X = linear_motion_rao(cfg, w, force_at_wave_frequency=ph.force_at_wave_frequency,
                                  roll_damping_factor=fbv)
        S, dx = spectra.bretschneider(w, hs=sea.hs, wm=sea.wm), w
    else:
        exc = models.excitation_model(cfg.group, speed=cfg.speed, heading=cfg.heading, hs=sea.hs, wm=sea.wm)
        ie = exc.output_index("eta")
        grid = np.linspace(0.02, 6.0, 3000)

        def S_e(x):
            H = exc.freq_response(x)[:, ie, :]
            return np.real(np.einsum("wq,qr,wr->w", H, exc.W, H.conj())) / math.pi

        wp = float(grid[np.argmax(S_e(grid))])
        we_grid = np.linspace(0.15 * wp, 5.0 * wp, 40001)
        br = wave_frequencies(we_grid, speed=cfg.speed, heading=cfg.heading, g=_dd963_g())
        w = br[0][0]
        we, X = linear_motion_rao(cfg, w, force_at_wave_frequency=ph.force_at_wave_frequency,
                                  roll_damping_factor=fbv)
        S, dx = S_e(we_grid), we_grid
    dofs = models.ship_matrices(cfg.group, speed=cfg.speed, heading=cfg.heading).dofs
    return {d: math.sqrt(float(np.trapezoid(S * np.abs(X[:, j]) ** 2, dx))) for j, d in enumerate(dofs)} | {
        "roll.vel": math.sqrt(float(np.trapezoid(S * np.abs(1j * we * X[:, dofs.index("roll")]) ** 2, dx)))
        if "roll" in dofs else float("nan")}


def equivalent_fbv(cfg: TruthConfig, ph: Physics) -> float:
    """Fixed point of FBV_eq = 1 + √(8/π) σ_p(FBV_eq) B_q / B44⁰ (stochastic linearisation)."""
    from .simulator import quadratic_roll_damping

    b44, bq, _ = quadratic_roll_damping()
    f = 3.0
    for _ in range(60):
        sp = spectral_std(cfg, ph, fbv=f)["roll.vel"]
        f = 0.5 * f + 0.5 * (1.0 + math.sqrt(8.0 / math.pi) * sp * bq / b44)
    return f
