"""The S-175 of MSS (``models/s175/s175.mat``) through the generic database filter model.

The filter model itself, the report's method applied to any frequency-domain database (rational force
fits per heading, constant or fitted A/B, the sea's shaping filter), lives in
:mod:`shipcast.models.database_model`; the fits in :mod:`shipcast.models.rational_fit`, the directions
of a short-crested sea in :mod:`shipcast.models.directions`.  This module keeps the S-175 names the
testbench and the benchmarks use: :func:`heave_pitch_model` (any database, heave-pitch group; its
long-crested S-175 build is the committed snapshot ``tests/data/s175_hp_longcrested_snapshot.npz``),
:func:`s175_heave_pitch`, the heave-pitch checks against the frequency-domain solution and the
directional spectra.  Headings are the report's φ (0 = head seas); the database's β = π − φ
(:func:`shipcast.conventions.database_heading`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ...conventions import database_heading
from ...hydro.database import VesselDatabase
from ...sea.shaping import NoiseScaling, SeaVariant
from ...linear.statespace import StateSpace
from .database_model import build_database_model, fd_rao, force_fits, model_rao, sea_spectrum, upwave_offset
from .directions import DEFAULT_DIRECTIONS, DIRECTION_RULES, MAX_DIRECTIONS, spreading_density, spreading_quadrature
from ..fit.fit_report import DatabaseModelError
from ..fit.rational_fit import ForceFit, fit_force_rao

__all__ = ["ForceFit", "fit_force_rao", "heave_pitch_model", "s175_database", "s175_heave_pitch", "model_response",
           "fd_response", "database_heading", "S175ModelError", "HP_DOFS", "force_fits", "sea_spectrum",
           "upwave_offset", "DIRECTION_RULES", "MAX_DIRECTIONS"]

HP_DOFS = {"heave": 2, "pitch": 4}  #: database DOF index of each motion of the group
#: the error of a database filter model (kept under its first name for the testbench and bench/ scripts)
S175ModelError = DatabaseModelError


def s175_database() -> VesselDatabase:
    """The S-175 database of MSS (``models/s175/s175.mat``), about its CG."""
    from ...paths import model_file
    from ...hydro import load_mss_mat

    return load_mss_mat(model_file("s175", "s175.mat"))


def heave_pitch_model(db: VesselDatabase, *, heading: float, hs: float, wm: float, speed: float = 0.0,
                      spectrum: str = "jonswap", gamma: float = 3.3, omega_star: float | None = None,
                      force_order: int = 6, band_level: float = 0.01, n_fit: int = 300,
                      sea_variant: SeaVariant | str = SeaVariant.PEAK_MATCH,
                      noise_scaling: NoiseScaling | str = NoiseScaling.VARIANCE, directions: int = 1,
                      spreading_s: float | None = None, direction_rule: str = "gauss") -> StateSpace:
    """The heave-pitch filter model of ``db``: :func:`shipcast.models.database_model.build_database_model`
    with ``group="heave-pitch"`` and constant A, B (same keywords; ``heading`` the report's φ rad, ``hs`` m,
    ``wm`` rad/s, ``speed`` m/s).  The fit report is in ``meta`` (``force_fit_weighted_error`` …) and
    :func:`force_fits`."""
    model, _ = build_database_model(
        db, group="heave-pitch", heading=heading, hs=hs, wm=wm, speed=speed, spectrum=spectrum, gamma=gamma,
        omega_star=omega_star, force_order=force_order, band_level=band_level, n_fit=n_fit, sea_variant=sea_variant,
        noise_scaling=noise_scaling, directions=directions, spreading_s=spreading_s, direction_rule=direction_rule,
        max_fit_error=1.0)
    return model


def s175_heave_pitch(*, speed: float = 0.0, heading: float, hs: float, wm: float, **kw) -> StateSpace:
    """:func:`heave_pitch_model` of the S-175 (``s175_database``); same keywords."""
    return heave_pitch_model(_cached_s175(), speed=speed, heading=heading, hs=hs, wm=wm, **kw)


_DB: list[VesselDatabase] = []


def _cached_s175() -> VesselDatabase:
    if not _DB:
        _DB.append(s175_database())
    return _DB[0]


# ---------------------------------------------------------------------------------------------- checks
def model_response(model: StateSpace, omega, outputs=("heave", "pitch"), *, direction: int = 0) -> np.ndarray:
    """The model's motion per unit wave amplitude at the reference point, (n, k) complex, at wave frequencies
    ``omega`` rad/s: :func:`shipcast.models.database_model.model_rao`."""
    return model_rao(model, omega, outputs, direction=direction)


def fd_response(db: VesselDatabase, omega, *, heading: float) -> np.ndarray:
    """The database's frequency-domain heave and pitch (n, 2), hull-frame signs, per unit wave amplitude, zero
    speed: :func:`shipcast.models.database_model.fd_rao` (the Bv the Cummins truth uses)."""
    return fd_rao(db, omega, tuple(HP_DOFS), heading=heading)


# ---------------------------------------------------------------------------------------------- spectra
def model_spectra(model: StateSpace, omega, outputs=("heave", "pitch")) -> np.ndarray:
    """The model's one-sided cross-spectral density matrix of ``outputs``, (n, k, k) complex.

    S(ω) = H(iω) W H(iω)ᴴ / π, H = C (iωI − A)⁻¹ G: ∫₀^∞ Re S dω is the stationary (Lyapunov)
    covariance.  Works for any number of noise inputs (the directional model has one per direction).
    """
    omega = np.asarray(omega, dtype=float)
    rows = np.array([model.C[model.output_index(o)] for o in outputs])
    n = model.n_states
    out = np.empty((omega.size, len(outputs), len(outputs)), dtype=complex)
    for k, w in enumerate(omega):
        H = rows @ sla.solve(1j * w * np.eye(n) - model.A, model.G)
        out[k] = H @ model.W @ H.conj().T / math.pi
    return out


def fd_directional_spectra(db: VesselDatabase, omega, *, heading: float, spectrum, spreading_s: float | None,
                           thetas=None, weights=None, n_fine: int = 721) -> np.ndarray:
    """The frequency-domain heave-pitch cross-spectral density (n, 2, 2) of a short-crested sea.

    S_xy(ω) = S(ω) Σ_j w_j X(ω, φ + θ_j) X(ω, φ + θ_j)ᴴ with X = :func:`fd_response` (exact A(ω), B(ω),
    database forces), ``spectrum`` S(ω) one-sided.  Directions: ``thetas``/``weights`` if given (a
    quadrature of D, e.g. :func:`spreading_quadrature`), else the fine rule — the trapezoid rule on
    ``n_fine`` equally spaced θ over [−π, π] with weights D(θ) Δθ renormalised to Σ = 1 (``spreading_s``
    None: long-crested, θ = 0 only).
    """
    omega = np.asarray(omega, dtype=float)
    if thetas is None:
        if spreading_s is None or spreading_s <= 0:
            thetas, weights = np.zeros(1), np.ones(1)
        else:
            thetas = np.linspace(-math.pi, math.pi, n_fine)
            weights = np.cos(thetas / 2.0) ** (2.0 * spreading_s)
            weights[[0, -1]] *= 0.5
            weights = weights / weights.sum()
    Sw = np.asarray(spectrum(omega), dtype=float)
    out = np.zeros((omega.size, 2, 2), dtype=complex)
    for th, wt in zip(np.asarray(thetas, float), np.asarray(weights, float)):
        if wt == 0.0:
            continue
        X = fd_response(db, omega, heading=heading + float(th))
        out += wt * Sw[:, None, None] * X[:, :, None] * X[:, None, :].conj()
    return out


def spectral_summary(S: np.ndarray, omega) -> dict:
    """σ_heave, σ_pitch, ρ (zero-lag correlation) and the coherent fraction of heave,
    κ = ∫ |S_hp|²/S_pp dω / ∫ S_hh dω (the share of heave variance that a linear, non-causal filter of
    the whole pitch record can explain; 1 for a one-direction model), from (n, 2, 2) one-sided spectra."""
    w = np.asarray(omega, dtype=float)
    hh, pp, hp = S[:, 0, 0].real, S[:, 1, 1].real, S[:, 0, 1]
    vh, vp, c = np.trapezoid(hh, w), np.trapezoid(pp, w), np.trapezoid(hp.real, w)
    kappa = np.trapezoid(np.abs(hp) ** 2 / np.maximum(pp, 1e-300), w) / vh
    return {"sigma_heave": math.sqrt(vh), "sigma_pitch": math.sqrt(vp), "rho": c / math.sqrt(vh * vp),
            "coherent_fraction_heave": float(kappa)}


__all__ += ["spreading_quadrature", "spreading_density", "model_spectra", "fd_directional_spectra",
            "spectral_summary", "DEFAULT_DIRECTIONS"]
