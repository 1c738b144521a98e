"""Free decay against the model's poles, the 3x added-mass stress run, the exact coupling,
same seed -> same bits, clear configuration errors, and the five-DOF body (issue 4)."""

import math

import mujoco
import numpy as np
import pytest

from shipcast.models import SIX_DOF, rigid_body_mass_matrix
from shipcast.truth import (HullSimulator, Physics, SeaConfig, SensorConfig, TruthConfig, TruthConfigError,
                            simulate)
from shipcast.truth.coupling import xfrc_to_generalized

FT = 0.3048


def _linear_system(sim: HullSimulator) -> np.ndarray:
    K, _, _ = sim.linear_gains()
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    A[6:] = K
    return A


def _prony_pole(x: np.ndarray, dt: float) -> complex:
    """Continuous pole of a single damped sinusoid from x_{k+1} = a x_k + b x_{k-1} (least squares)."""
    X = np.column_stack([x[1:-1], x[:-2]])
    (a, b), *_ = np.linalg.lstsq(X, x[2:], rcond=None)
    z = np.roots([1.0, -a, -b])
    z = z[np.argmax(z.imag)]
    return complex(np.log(z) / dt)


@pytest.mark.parametrize("group,dof,speed,heading", [
    ("heave-pitch", "heave", 21 * FT, 0.0), ("heave-pitch", "pitch", 21 * FT, 0.0),
    ("sway-roll-yaw", "roll", 15.5 * FT, math.pi / 4)])
def test_free_decay_matches_model_poles(group, dof, speed, heading):
    """Start on one mode's eigenvector (real part); period and damping ratio from the record.

    Tolerance 1 %: the semi-implicit Euler pole differs from the continuous one by O(|λ| dt)
    relative (≤ 1.1 % at |λ| = 1.1 rad/s, dt = 0.01 s) in the damping part only; measured below.
    """
    sim = HullSimulator(group=group, speed=speed, heading=heading, dt=0.01, physics=Physics.linear())
    lam, V = np.linalg.eig(_linear_system(sim))
    i = SIX_DOF.index(dof)
    cand = [k for k in range(12) if lam[k].imag > 1e-3]
    # the mode whose displacement is dominated by this DOF (scaled to SI-comparable units)
    k = max(cand, key=lambda k: abs(V[i, k]) / np.linalg.norm(V[:6, k]))
    from shipcast import models
    mp = models.build_model(group, speed=speed, heading=heading, hs=10 * FT, wm=0.72).poles()
    pole = complex(mp[np.argmin(np.abs(mp - lam[k]))])  # the model's own pole of this mode
    assert abs(pole - lam[k]) < 1e-6 * abs(pole)  # the truth's linear system has the model's poles
    v = V[:, k] / V[i, k]
    amp = 0.5 if dof == "heave" else 0.02
    xi0, v0 = (amp * v[:6]).real, (amp * v[6:]).real
    n = int(round(6 * 2 * math.pi / pole.imag / 0.01))
    raw = sim.run(np.zeros((n, 6)), xi0=xi0, v0=v0)
    est = _prony_pole(raw.xi[:, i], 0.01)
    T_m, T_s = 2 * math.pi / pole.imag, 2 * math.pi / est.imag
    z_m, z_s = -pole.real / abs(pole), -est.real / abs(est)
    print(f"\n{group} {dof}: period {T_s:.4f} s vs {T_m:.4f} s ({T_s / T_m - 1:+.3%}), "
          f"damping ratio {z_s:.5f} vs {z_m:.5f} ({z_s / z_m - 1:+.3%})")
    assert abs(T_s / T_m - 1) < 0.01
    assert abs(z_s / z_m - 1) < 0.01


@pytest.mark.slow
def test_added_mass_three_times_rigid_mass_is_bounded_for_an_hour():
    """A = 3·M_RB (all six DOFs, so A/M = 3 everywhere), nonlinear rigid body, irregular sea, 1 h.

    An explicit −A·v̇(k−1) feedback has loop gain A/M = 3 > 1 and diverges in a few steps; the
    exact coupling must stay bounded and keep MuJoCo's qacc equal to the solved acceleration.
    """
    cfg = TruthConfig(group="five-dof", fidelity="report-physics", speed=15.5 * FT, heading=math.pi / 4,
                      duration=3600.0, sensors=None)
    from shipcast.truth.dd963.excitation import build_excitation
    exc = build_excitation(cfg, np.random.default_rng(3))
    A3 = 3.0 * rigid_body_mass_matrix()
    sim = HullSimulator(group=cfg.group, speed=cfg.speed, heading=cfg.heading, dt=cfg.dt, physics=cfg.physics,
                        added_mass=A3)
    raw = sim.run(exc.forces)
    assert np.all(np.isfinite(raw.xi)) and np.all(np.isfinite(raw.vel))
    # bounded: heavier hull, same forces -> motions of the order of the normal run, not growing
    half = raw.xi.shape[0] // 2
    for j, d in enumerate(SIX_DOF[1:], start=1):
        a, b = np.std(raw.xi[:half, j]), np.std(raw.xi[half:, j])
        assert b < 3 * a + 1e-12, (d, a, b)
    assert np.max(np.abs(raw.xi[:, 3:5])) < 0.5  # roll, pitch in rad
    assert np.max(np.abs(raw.xi[:, 2])) < 10.0  # heave in m
    print("\nA = 3 M_RB, report physics, 1 h: std second half / first half "
          + ", ".join(f"{d} {np.std(raw.xi[half:, j]) / np.std(raw.xi[:half, j]):.3f}"
                      for j, d in enumerate(SIX_DOF) if j > 0)
          + f"; max |heave| {np.max(np.abs(raw.xi[:, 2])):.3f} m, max |roll| "
          f"{math.degrees(np.max(np.abs(raw.xi[:, 3]))):.2f} deg, max |pitch| {math.degrees(np.max(np.abs(raw.xi[:, 4]))):.2f} deg")
    # exactness at the end state: (M_RB(q) + A_q) qacc = tau - b on the free rows
    m, d, c = sim.model, sim.data, sim.coupling
    mujoco.mj_step1(m, d)
    tau = np.zeros(6)
    tau[1:] = 1e6 * np.array([1.0, -2.0, 3.0, 0.5, -1.0])
    a = c.apply(tau, held_acc=np.zeros(len(c.held)))
    mujoco.mj_step2(m, d)
    print(f"end state: max |qacc - a| / max |a| = {np.max(np.abs(d.qacc - a)) / np.max(np.abs(a)):.2e}")
    assert np.allclose(d.qacc, a, rtol=1e-9, atol=1e-12)


def test_hull_body_has_the_rigid_body_mass_matrix():
    """At zero attitude MuJoCo's mass matrix of the hull body is the model's M_RB (hull.py), and the
    visual mesh displaces L·B·T·Cb (its documented form)."""
    from shipcast.truth.hull import build_hull_model, hull_mesh, _signed_volume
    from shipcast.hydro.dd963 import load_dd963

    m = build_hull_model(dt=0.01)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, M)
    M6 = rigid_body_mass_matrix()
    err = np.max(np.abs(M - M6)) / np.max(np.abs(M6))
    p = load_dd963().particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"], block_coefficient=p["block_coefficient"])
    below = v.copy()
    below[:, 2] = np.minimum(below[:, 2], 0.0)  # clip the topsides to the waterplane (vertical sides: exact)
    vol = _signed_volume(below, f)
    nominal = p["length"] * p["beam"] * p["draft"] * p["block_coefficient"]
    print(f"\nmj_fullM vs M_RB: max rel. difference {err:.1e}; hull mesh: {v.shape[0]} vertices, {f.shape[0]} faces, "
          f"underwater volume {vol:.0f} m^3 vs L B T Cb = {nominal:.0f} m^3 ({vol / nominal - 1:+.1%})")
    assert err < 1e-12
    assert _signed_volume(v, f) > 0


def test_wrench_conversion_matches_mujoco():
    sim = HullSimulator(group="five-dof", speed=4.0, heading=0.7, dt=0.01, physics=Physics())
    m, d = sim.model, sim.data
    sim.reset(np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3]), np.array([0.1, 0.2, -0.3, 0.05, 0.02, -0.04]))
    mujoco.mj_step1(m, d)
    c = sim.coupling
    c.mass_matrix()
    a = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03])
    c.apply_acceleration(a)
    Q = xfrc_to_generalized(m, d, c.body, d.xfrc_applied[c.body].copy())
    assert np.allclose(Q, c._M @ a + d.qfrc_bias, rtol=1e-10, atol=1e-6)
    mujoco.mj_step2(m, d)
    assert np.allclose(d.qacc, a, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("fidelity", ["model-consistent", "report-physics", "realistic-sea"])
def test_same_seed_same_bits(fidelity):
    sea = SeaConfig(spreading_s=4.0) if fidelity == "realistic-sea" else SeaConfig()
    cfg = TruthConfig(group="sway-roll-yaw", fidelity=fidelity, speed=15.5 * FT, heading=math.pi / 4, duration=60.0,
                      sea=sea, sensors=SensorConfig(dt=0.1, noise_intensity={"roll": 1e-6}, dropout_probability=0.05))
    r1 = simulate(cfg, np.random.default_rng(7))
    r2 = simulate(cfg, np.random.default_rng(7))
    r3 = simulate(cfg, np.random.default_rng(8))
    for k in r1.truth:
        assert r1[k].tobytes() == r2[k].tobytes(), k
    for k in r1.measured:
        assert r1.measured[k].tobytes() == r2.measured[k].tobytes(), k
    assert r1.qpos.tobytes() == r2.qpos.tobytes()
    assert not np.array_equal(r1["roll"], r3["roll"])
    print(f"\n{fidelity}: seed 7 twice: {len(r1.truth)} truth channels, {len(r1.measured)} measured channels and qpos "
          f"bit-identical; seed 8: max |roll difference| {np.max(np.abs(r1['roll'] - r3['roll'])):.3g} rad")


@pytest.mark.parametrize("kwargs,words", [
    (dict(dt=0.0), ["dt", "0.0"]),
    (dict(dt=-0.01), ["dt", "-0.01"]),
    (dict(dt=0.01, sensors=SensorConfig(dt=0.015)), ["sensors.dt", "0.015", "0.01"]),
    (dict(speed=float("nan")), ["speed", "nan"]),
    (dict(heading=float("inf")), ["heading", "inf"]),
    (dict(duration=float("nan")), ["duration", "nan"]),
])
def test_bad_config_errors_name_parameter_and_value(kwargs, words):
    with pytest.raises(TruthConfigError) as e:
        TruthConfig(**kwargs)
    print(f"\nTruthConfig({kwargs}) -> {type(e.value).__name__}: {e.value}")
    for w in words:
        assert w in str(e.value), (str(e.value), w)


@pytest.mark.parametrize("kwargs,words", [
    (dict(spectrum="pierson"), ["sea.spectrum", "pierson"]),
    (dict(hs=float("nan")), ["sea.hs", "nan"]),
    (dict(wm=float("inf")), ["sea.wm", "inf"]),
    (dict(hs=-1.0), ["sea.hs", "-1.0"]),
])
def test_bad_sea_errors_name_parameter_and_value(kwargs, words):
    with pytest.raises(ValueError) as e:
        SeaConfig(**kwargs)
    print(f"\nSeaConfig({kwargs}) -> {type(e.value).__name__}: {e.value}")
    for w in words:
        assert w in str(e.value), (str(e.value), w)


def test_bad_sensor_values():
    with pytest.raises(ValueError, match=r"noise_intensity\['roll'\].*nan"):
        SensorConfig(channels=("roll",), noise_intensity={"roll": float("nan")})
    with pytest.raises(ValueError, match=r"calibration\['roll'\].*inf"):
        SensorConfig(channels=("roll",), calibration={"roll": float("inf")})


def test_five_dof_body_irregular_sea():
    """Both groups in one body on one sea: runs, every DOF moves, and the vertical and lateral DOFs
    see the same wave (the heave force is the model's response to the same η)."""
    cfg = TruthConfig(group="five-dof", speed=15.5 * FT, heading=math.pi / 4, duration=600.0)
    rec = simulate(cfg, np.random.default_rng(11))
    assert rec.meta["held_dofs"] == ("surge",)
    for d in ("sway", "heave", "roll", "pitch", "yaw"):
        assert np.all(np.isfinite(rec[d])) and np.std(rec[d]) > 0, d
        assert np.all(np.isfinite(rec.measured[d]))
    from shipcast import models
    rms = models.build_model("five-dof", speed=cfg.speed, heading=cfg.heading, hs=10 * FT, wm=0.72).rms()
    from shipcast.truth.stats import rms_sampling_sigma
    m = models.build_model("five-dof", speed=cfg.speed, heading=cfg.heading, hs=10 * FT, wm=0.72)
    for d in ("sway", "heave", "pitch", "yaw"):  # roll's 600-s sigma is ~17 %: not a check at this length
        s = rms_sampling_sigma(m, d, cfg.duration)
        assert abs(np.sqrt(np.mean(rec[d] ** 2)) / rms[d] - 1) < 3 * s, (d, s)
    rp = simulate(cfg.with_(fidelity="report-physics", physics=None), np.random.default_rng(11))
    for d in ("sway", "heave", "roll", "pitch", "yaw"):
        assert np.all(np.isfinite(rp[d])) and np.std(rp[d]) > 0, d
