"""Regular waves, model-consistent, small amplitude: steady-state amplitude and phase of every DOF
against the linear model's frequency response (issue 4, "Done when" 1).

Tolerance (2 %, 2°) and why it holds: MuJoCo's Euler integrator is semi-implicit (v_{k+1} = v_k +
dt a_k, ξ_{k+1} = ξ_k + dt v_{k+1}); its inertia and restoring terms form a central difference
(error O((ωe dt)²)), the damping uses the backward velocity v_k, i.e. lags by dt/2, an O(ωe dt)
error on the damping share of the response.  At dt = 0.01 s and ωe ≤ 3 rad/s (1.5 rad/s head
seas at 21 ft/s) ωe dt/2 ≤ 0.015 rad = 0.86°, and the test *computes* the exact discrete steady
state of that scheme and checks the simulation against it to 0.05 % / 0.05°, so the 2 %/2° against
the continuous model bounds the discretisation error (measured ≤ 0.6 %, ≤ 0.4°), not a fit.

The hull starts on the model's steady state (positions and velocities from the model's own
frequency response), so the fit over the last 150 s sees only the residual discrete transient.
"""

import math

import numpy as np
import pytest

from shipcast import models
from shipcast.models import SIX_DOF
from shipcast.truth import HullSimulator, Physics, SeaConfig, TruthConfig
from shipcast.truth.dd963.excitation import regular_excitation

FT = 0.3048
AMP = 0.1  # m: small amplitude
DURATION = 250.0
FIT = 150.0
CASES = {"heave-pitch": (21.0 * FT, 0.0), "sway-roll-yaw": (15.5 * FT, math.pi / 4)}
OMEGAS = np.linspace(0.3, 1.5, 9)  # wave frequencies, rad/s


def discrete_steady_state(sim: HullSimulator, we: float, F6: np.ndarray) -> np.ndarray:
    """Exact steady state ξ (6,) per unit of F6 of the semi-implicit Euler recursion the truth runs."""
    K, Minv, _ = sim.linear_gains()
    dt, z = sim.dt, np.exp(1j * we * sim.dt)
    M = np.zeros((12, 12), complex)
    M[:6, :6] = (z - 1) * np.eye(6)
    M[:6, 6:] = -dt * z * np.eye(6)
    M[6:, :6] = -dt * K[:, :6]
    M[6:, 6:] = (z - 1) * np.eye(6) - dt * K[:, 6:]
    rhs = np.zeros(12, complex)
    rhs[6:] = dt * Minv @ F6
    return np.linalg.solve(M, rhs)[:6]


def run_regular(group, speed, heading, omega, model):
    cfg = TruthConfig(group=group, speed=speed, heading=heading, duration=DURATION, sensors=None,
                      sea=SeaConfig(spectrum="regular", amplitude=AMP, omega=float(omega)))
    exc = regular_excitation(cfg)
    we = exc.meta["omega_e"]
    H = model.freq_response([we])[0, :, 0]
    H = H / H[model.output_index("eta")]
    sim = HullSimulator(group=group, speed=speed, heading=heading, dt=cfg.dt, physics=Physics.linear())
    xi0, v0 = np.zeros(6), np.zeros(6)
    for d in cfg.dofs:
        i = SIX_DOF.index(d)
        xi0[i] = (AMP * H[model.output_index(d)]).real
        v0[i] = (AMP * H[model.output_index(f"{d}.vel")]).real
    raw = sim.run(exc.forces, xi0=xi0, v0=v0)
    t = cfg.dt * np.arange(cfg.n_steps)
    sel = t >= t[-1] - FIT
    X = np.column_stack([np.cos(we * t), -np.sin(we * t), np.ones_like(t)])[sel]
    coef, *_ = np.linalg.lstsq(X, raw.xi[sel], rcond=None)
    sim_amp = (coef[0] + 1j * coef[1]) / AMP  # (6,) complex, per unit wave amplitude
    F6 = np.zeros(6, complex)
    for j, d in enumerate(cfg.dofs):
        F6[SIX_DOF.index(d)] = exc.meta["force_transfer"][j]
    disc = discrete_steady_state(sim, we, F6)
    return cfg, we, sim_amp, H, disc


@pytest.mark.parametrize("group", list(CASES))
def test_regular_wave_response_matches_model(group):
    speed, heading = CASES[group]
    model = models.build_model(group, speed=speed, heading=heading, hs=10 * FT, wm=0.72)
    worst = worst_disc = (0.0, 0.0)
    rows = []
    for w in OMEGAS:
        cfg, we, sim_amp, H, disc = run_regular(group, speed, heading, w, model)
        cells = []
        for d in cfg.dofs:
            i = SIX_DOF.index(d)
            h = H[model.output_index(d)]
            ratio = sim_amp[i] / h
            amp_err, ph_err = abs(abs(ratio) - 1.0), abs(math.degrees(np.angle(ratio)))
            worst = (max(worst[0], amp_err), max(worst[1], ph_err))
            cells.append(f"{abs(ratio) - 1.0:+.3%} / {math.degrees(np.angle(ratio)):+.3f}")
            assert amp_err < 0.02, f"{group} {d} ω={w:.2f} ωe={we:.3f}: amplitude off by {amp_err:.2%}"
            assert ph_err < 2.0, f"{group} {d} ω={w:.2f} ωe={we:.3f}: phase off by {ph_err:.2f}°"
            # the simulation is the semi-implicit Euler scheme, exactly
            rd = sim_amp[i] / disc[i]
            worst_disc = (max(worst_disc[0], abs(abs(rd) - 1)), max(worst_disc[1], abs(math.degrees(np.angle(rd)))))
            assert abs(abs(rd) - 1) < 5e-4 and abs(math.degrees(np.angle(rd))) < 0.05, (group, d, w, rd)
        rows.append(f"| {w:.2f} | {we:.3f} | " + " | ".join(cells) + " |")
    print(f"\n{group} (U = {speed:.3f} m/s, heading {math.degrees(heading):.0f} deg, amplitude {AMP} m): "
          "simulated / model amplitude - 1, phase difference deg")
    print("| w rad/s | we rad/s | " + " | ".join(cfg.dofs) + " |\n|---:|---:|" + "---:|" * len(cfg.dofs))
    print("\n".join(rows))
    print(f"{group}: worst amplitude error {worst[0]:.3%}, worst phase error {worst[1]:.3f} deg; against the exact "
          f"discrete (semi-implicit Euler) steady state {worst_disc[0]:.2e}, {worst_disc[1]:.2e} deg")


def test_five_dof_regular_wave_both_groups_one_body():
    """Both groups in one body driven by the same wave: every DOF follows the five-DOF model."""
    speed, heading = 15.5 * FT, math.pi / 4
    model = models.build_model("five-dof", speed=speed, heading=heading, hs=10 * FT, wm=0.72)
    worst = (0.0, 0.0)
    for w in (0.4, 0.8, 1.2):
        cfg, we, sim_amp, H, disc = run_regular("five-dof", speed, heading, w, model)
        for d in cfg.dofs:
            ratio = sim_amp[SIX_DOF.index(d)] / H[model.output_index(d)]
            worst = (max(worst[0], abs(abs(ratio) - 1)), max(worst[1], abs(math.degrees(np.angle(ratio)))))
            assert abs(abs(ratio) - 1) < 0.02 and abs(math.degrees(np.angle(ratio))) < 2.0, (d, w, ratio)
    print(f"\nfive-dof (w = 0.4, 0.8, 1.2 rad/s, five DOFs): worst amplitude error {worst[0]:.3%}, "
          f"worst phase error {worst[1]:.3f} deg")
