"""The truth's sea while the ship turns: SeaChange.heading (issue 12's changing-sea scenario)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipcast.sea.realisation import component_series
from shipcast.truth.config import SeaChange, SeaConfig, SensorConfig, TruthConfig, TruthConfigError
from shipcast.truth.dd963.excitation import build_excitation, group_force_rao, _force_dofs

U = 15.5 * 0.3048
PHI0 = math.radians(45.0)


def _cfg(changes, duration=60.0, **kw):
    return TruthConfig(group="sway-roll-yaw", fidelity="report-physics", speed=U, heading=PHI0,
                       sea=SeaConfig(hs=3.0, wm=0.72, changes=tuple(changes), n_components=200), duration=duration,
                       dt=0.01, sensors=SensorConfig(dt=0.1), **kw)


def test_heading_at_ramps_and_holds():
    sea = SeaConfig(hs=3.0, wm=0.72, changes=(SeaChange(10.0, 20.0, 3.0, 0.72, heading=math.radians(90)),
                                              SeaChange(30.0, 30.0, 3.0, 0.6)))
    h = sea.heading_at(np.array([0.0, 10.0, 15.0, 20.0, 40.0]), PHI0)
    np.testing.assert_allclose(np.degrees(h), [45.0, 45.0, 67.5, 90.0, 90.0], rtol=0, atol=1e-12)
    assert sea.turns and not SeaConfig(changes=(SeaChange(0.0, 1.0, 3.0, 0.6),)).turns


def test_no_turn_through_the_turning_path_equals_the_steady_path():
    # a "turn" to the same heading takes the turning path; with no actual turn it must reproduce the
    # block-product series of component_series to round-off (independent code paths)
    steady = build_excitation(_cfg([SeaChange(20.0, 40.0, 3.5, 0.72)]), np.random.default_rng(4))
    turning = build_excitation(_cfg([SeaChange(20.0, 40.0, 3.5, 0.72, heading=PHI0)]), np.random.default_rng(4))
    np.testing.assert_allclose(turning.eta, steady.eta, rtol=0, atol=1e-9 * np.abs(steady.eta).max())
    np.testing.assert_allclose(turning.forces, steady.forces, rtol=0, atol=1e-9 * np.abs(steady.forces).max())


def test_step_turn_continues_each_component_at_its_new_encounter_frequency():
    h1 = PHI0 + math.radians(30.0)  # on the 1° grid of the force transfer functions
    t1 = 30.0
    cfg = _cfg([SeaChange(t1, t1, 3.0, 0.72, heading=h1)])
    exc = build_excitation(cfg, np.random.default_rng(5))
    # the same draw, reconstructed (the wind components are the first draw from the generator):
    # component k continues after t1 at ωe_k(h1) from its phase at t1
    from shipcast.sea.realisation import random_phase_components
    from shipcast.sea import spectra
    from shipcast.truth.dd963.excitation import _band, _dd963_g

    g = _dd963_g()
    lo, hi = _band(cfg)
    comp = random_phase_components(spectrum=lambda w: spectra.bretschneider(w, hs=3.0, wm=0.72), omega_min=lo,
                                   omega_max=hi, n_components=200, speed=U, heading=PHI0,
                                   rng=np.random.default_rng(5), g=g)
    we0 = comp.omega + comp.omega**2 * U * math.cos(PHI0) / g
    we1 = comp.omega + comp.omega**2 * U * math.cos(h1) / g
    psi1 = we0 * t1 + comp.phase
    H1 = group_force_rao(cfg, comp.omega, h1)
    t = cfg.dt * np.arange(cfg.n_steps)
    after = t >= t1
    coef = (comp.amplitude * np.exp(1j * psi1))[:, None] * np.column_stack([np.ones(comp.n), H1])
    out = component_series(t[after] - t1, omega_e=we1, coefficients=coef)
    np.testing.assert_allclose(exc.eta[after], out[:, 0], rtol=0, atol=1e-8 * np.abs(out[:, 0]).max())
    dofs = _force_dofs("sway-roll-yaw")
    from shipcast.models import SIX_DOF
    for j, d in enumerate(dofs):
        ref = out[:, 1 + j]
        np.testing.assert_allclose(exc.forces[after, SIX_DOF.index(d)], ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_turn_config_errors():
    with pytest.raises(TruthConfigError, match="sea.changes.heading must be in radians"):
        SeaChange(0.0, 10.0, 3.0, 0.72, heading=45.0)
    with pytest.raises(TruthConfigError, match="not excited in head or following"):
        _cfg([SeaChange(0.0, 10.0, 3.0, 0.72, heading=0.0)])
    from shipcast.truth.config import Physics
    with pytest.raises(TruthConfigError, match="ship turn"):
        build_excitation(_cfg([SeaChange(0.0, 10.0, 3.0, 0.72, heading=1.0)],
                              physics=Physics(force_at_wave_frequency=False)), np.random.default_rng(0))


def test_turn_integral_of_a_ramp_against_quadrature():
    from shipcast.truth.dd963.excitation import _turn_integral

    cfg = _cfg([SeaChange(10.0, 40.0, 3.0, 0.72, heading=math.radians(90)), SeaChange(50.0, 50.0, 3.0, 0.72,
                                                                                     heading=math.radians(60))])
    beta = np.array([PHI0, PHI0 + 0.3])
    s = np.linspace(0.0, 59.0, 590001)
    ref = np.cos(beta[None, :] + (cfg.sea.heading_at(s, PHI0) - PHI0)[:, None])
    # trapezoid on a 1e-4 s grid: error ~ Δt² |f''| T / 12 < 1e-8, far below the tolerance
    cum = np.concatenate([[np.zeros(2)], np.cumsum(0.5 * (ref[1:] + ref[:-1]) * np.diff(s)[:, None], axis=0)])
    at = np.array([5.0, 20.0, 40.0, 45.0, 55.0, 59.0])
    idx = np.searchsorted(s, at)
    np.testing.assert_allclose(_turn_integral(cfg, beta, at), cum[idx], rtol=0, atol=1e-4)
