"""Scenario → :mod:`shipcast.truth` configuration → MuJoCo truth run → :class:`~shipcast.testbench.runner.TruthData`.

The bench speaks scenarios (:mod:`shipcast.testbench.scenario`), the truth package speaks
:class:`shipcast.truth.TruthConfig`.  This module is the one translation between them and uses
only the truth package's public API (``TruthConfig``, ``SeaConfig``, ``SeaChange``,
``SensorConfig``, ``Physics``, ``simulate`` and the ``TruthRecord`` it returns).

Mapping (both sides SI):

=================================  =================================================================
scenario                           truth
=================================  =================================================================
``vessel.group``                   ``TruthConfig.group``
``truth.fidelity``                 ``TruthConfig.fidelity``
``truth.speed / duration / dt``    ``speed`` (m/s), ``duration`` (s), ``dt`` (s)
``truth.sea.heading``              ``TruthConfig.heading`` (rad, 0 = head seas)
``truth.sea.{spectrum,hs,wm}``     ``SeaConfig.{spectrum,hs,wm}``; ``gamma``; ``components`` →
                                   ``n_components`` (the truth needs ≥ 200)
``truth.sea.spreading``            ``SeaConfig.spreading_s`` (0 = long-crested = None)
``truth.sea.omega_max``            ``SeaConfig.omega_max`` (None = the truth's default band)
``truth.sea.swell``                ``SeaConfig.swell_{hs,wm,heading}``
``truth.sea.changes[i]``           ``SeaChange(t_start=at, t_end=at+ramp, hs, wm)`` (an omitted
                                   value keeps the previous one)
``filter.sea_variant``             ``SeaConfig.sea_variant`` (so a model-consistent truth is the
                                   filter's own shaping filter)
``truth.keep_approximations``      ``Physics`` switches set to False (report physics only)
``sensors.*``                      ``SensorConfig`` (channels, dt = period, noise intensity V with
                                   Rd = V/dt, calibration, dropout, disconnected)
``predictor.deck_point``           ``SensorConfig.deck_point`` (x, y, z) m
``truth.seed``                     ``simulate(config, np.random.default_rng(seed))`` — the truth
                                   splits it into the sea and sensor streams itself
=================================  =================================================================

``vessel.name = "s175"`` goes to :func:`simulate_s175` instead (the database's Cummins truth,
:mod:`shipcast.truth.cummins`); :func:`check_s175` lists what that path supports.

Progress: :func:`shipcast.truth.simulate` has no per-step callback and no way to continue a
run, so the truth stage reports two events — ``progress("truth", 0, n_steps)`` before and
``progress("truth", n_steps, n_steps)`` after.  A Ctrl-C inside the simulation ends the stage
with nothing kept (the runner writes a partial result saying so).
"""

from __future__ import annotations

import logging
import math
from typing import Callable

import numpy as np

from .scenario import Scenario, ScenarioError

LOG = logging.getLogger(__name__)

__all__ = ["truth_config", "simulate_truth", "simulate_s175", "check_s175", "PHYSICS_SWITCHES"]

Progress = Callable[[str, int, int], None]

#: report approximations a report-physics scenario may keep (``truth.keep_approximations``)
PHYSICS_SWITCHES = ("exact_spectrum", "force_at_wave_frequency", "quadratic_roll_damping", "nonlinear_rigid_body")


def _sea_changes(scn: Scenario):
    from shipcast.truth import SeaChange

    s = scn.truth.sea
    out = []
    hs, wm = s.hs_m, s.wm_rad_s
    for c in s.changes:
        hs = c.hs_m if c.hs_m is not None else hs
        wm = c.wm_rad_s if c.wm_rad_s is not None else wm
        out.append(SeaChange(t_start=c.at_s, t_end=c.at_s + c.ramp_s, hs=hs, wm=wm))
    return tuple(out)


def riding_frequency(scn: Scenario) -> float | None:
    """g/(U|cos φ|) rad/s: the wave frequency that meets the ship at ωe = 0 in following seas (None otherwise).

    A component there pushes sway and yaw (which have no restoring) quasi-statically, and the
    report's lateral force functions, evaluated at the wave frequency, do not attenuate such short
    waves (|F(2.94)|/|F(0.72)| = 0.92 / 0.89 / 0.69 in sway / roll / yaw at U = 15.5 ft/s, 135°),
    so a truth whose band reaches it drifts by metres in sway (docs/validation_bench.md).
    """
    c = math.cos(scn.truth.sea.heading_rad)
    U = scn.truth.speed_m_s
    if c >= 0 or U <= 0:
        return None
    from shipcast.hydro.dd963 import load_dd963

    return load_dd963().g / (U * abs(c))  # the g the truth's encounter frequencies use


def truth_config(scn: Scenario):
    """The :class:`shipcast.truth.TruthConfig` of scenario ``scn`` (see the module table).

    Raises :class:`ScenarioError` naming the scenario file and key when the scenario asks for
    something the truth cannot run (its own :class:`~shipcast.truth.TruthConfigError` message is kept).
    """
    from shipcast.truth import Physics, SeaConfig, SensorConfig, TruthConfig, TruthConfigError

    tr, s, sens = scn.truth, scn.truth.sea, scn.sensors
    w_ride = riding_frequency(scn)
    wms = [s.wm_rad_s] + ([s.swell.wm_rad_s] if s.swell else []) + [c.wm_rad_s for c in s.changes if c.wm_rad_s]
    band_top = s.omega_max_rad_s if s.omega_max_rad_s is not None else 6.0 * max(wms)  # the truth's default band
    if tr.fidelity != "model-consistent" and w_ride is not None and band_top >= w_ride:
        LOG.warning("%s: following seas: wave components near %.3g rad/s meet the ship at encounter frequency ~0 and "
                    "drive sway and yaw (no restoring) quasi-statically; the truth's band reaches %.3g rad/s. Set "
                    "[truth.sea] omega_max below %.3g rad/s unless that drift is what you want to study",
                    scn.source, w_ride, band_top, w_ride)
    try:
        sea = SeaConfig(
            spectrum=s.spectrum, hs=s.hs_m, wm=s.wm_rad_s, gamma=s.gamma,
            swell_hs=s.swell.hs_m if s.swell else None, swell_wm=s.swell.wm_rad_s if s.swell else None,
            swell_heading=s.swell.heading_rad if s.swell else None,
            spreading_s=s.spreading_s if s.spreading_s > 0 else None,
            n_components=max(int(s.components), 200), sea_variant=scn.filter.sea_variant,
            changes=_sea_changes(scn), omega_max=s.omega_max_rad_s)
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: [truth.sea] the truth cannot run this sea: {exc}") from None
    if tr.fidelity == "model-consistent":
        if tr.keep_approximations:
            raise ScenarioError(f"{scn.source}: [truth] keep_approximations: a model-consistent truth keeps every "
                                "approximation already; the key needs fidelity report-physics or realistic-sea")
        physics = Physics.linear()
    else:
        for name in tr.keep_approximations:
            if name not in PHYSICS_SWITCHES:
                raise ScenarioError(f"{scn.source}: [truth] keep_approximations: unknown approximation {name!r}; "
                                    f"choose from {', '.join(PHYSICS_SWITCHES)}")
        physics = Physics(**{name: name not in tr.keep_approximations for name in PHYSICS_SWITCHES})
    dp = scn.predictor.deck_point
    try:
        sensors = SensorConfig(channels=tuple(sens.channels), dt=sens.period_s, noise_intensity=dict(sens.noise),
                               calibration=dict(sens.calibration), dropout_probability=sens.dropout,
                               disconnected=tuple(sens.disconnected),
                               deck_point=None if dp is None else (dp.x_m, dp.y_m, dp.z_m))
        return TruthConfig(group=scn.vessel.group, fidelity=tr.fidelity, speed=tr.speed_m_s, heading=s.heading_rad,
                           sea=sea, duration=tr.duration_s, dt=tr.dt_s, physics=physics, sensors=sensors)
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: the truth cannot run this scenario: {exc}") from None


def _hull_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The truth hull's visual form (the mesh its MuJoCo body carries), m, for recordings."""
    from shipcast.truth.hull import hull_mesh
    from shipcast.hydro.dd963 import load_dd963

    p = load_dd963().particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"], block_coefficient=p["block_coefficient"])
    return np.asarray(v, float), np.asarray(f, np.uint32)


def simulate_truth(scn: Scenario, rng: np.random.Generator, *, progress: Progress | None = None):
    """Run the MuJoCo truth of ``scn`` and return the runner's :class:`~shipcast.testbench.runner.TruthData`.

    Everything is returned at the sensor clock (``t = rec.t_meas``): truth signals are the physics-step
    values at the sample instants, the hull poses too (``pose_*``, ``qpos`` (N, 7)).  ``states`` is None:
    the MuJoCo state is not the filter model's state vector, so NEES is scored on the motions.
    """
    from shipcast import truth as T

    from .runner import TruthData

    if scn.vessel.name == "s175":
        return simulate_s175(scn, rng, progress=progress)
    if scn.vessel.name != "dd963":
        raise ScenarioError(f"{scn.source}: [vessel] name: the MuJoCo truth models the DD-963 and the S-175, "
                            f"not {scn.vessel.name!r}")
    cfg = truth_config(scn)
    n = cfg.n_steps
    if progress is not None:
        progress("truth", 0, n)
    rec = T.simulate(cfg, rng)
    if progress is not None:
        progress("truth", n, n)
    stride = cfg.sensor_stride()
    t_meas = np.asarray(rec.t_meas, float)
    idx = np.rint(t_meas / cfg.dt).astype(int)
    if idx.size and (idx[-1] >= rec.t.size or not np.allclose(rec.t[idx], t_meas, rtol=0, atol=1e-9 * max(1.0, t_meas[-1]))):
        raise RuntimeError("truth record: sensor times are not physics-step times")  # pragma: no cover
    truth = {}
    for name in (*cfg.dofs, "eta", "deck.vertical", "deck.lateral"):
        if name in rec.truth:
            truth[name] = np.asarray(rec[name], float)[idx]
    for dof in cfg.dofs:
        for suffix in (".vel", ".acc"):
            if f"{dof}{suffix}" in rec.truth:
                truth[f"{dof}{suffix}"] = np.asarray(rec[f"{dof}{suffix}"], float)[idx]
    meas = {ch: np.array(rec.measured[ch], float) for ch in scn.sensors.channels}
    qpos = np.asarray(rec.qpos, float)[idx]
    dt = cfg.dt
    info = {"engine": "mujoco", "physics_steps": n, "physics_dt_s": dt, "sensor_stride": stride,
            "truth_meta": {k: v for k, v in rec.meta.items() if k != "config"}}

    def model_factory(dt=dt):
        return T.build_hull_model(dt=dt)

    return TruthData(t=t_meas, truth=truth, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:7].copy(), qpos=qpos,
                     model_factory=model_factory, hull=_hull_mesh(), info=info)


# ---------------------------------------------------------------------------------------------- S-175
#: what the S-175 path supports (everything else is a ScenarioError naming the key)
S175_GROUPS = ("heave-pitch",)
S175_SPECTRA = ("jonswap", "bretschneider")


def check_s175(scn: Scenario, *, truth: bool = True) -> None:
    """Raise :class:`ScenarioError` (file, key, value) for an S-175 scenario this pipeline cannot run.

    The S-175 filter model (``shipcast.models.s175``) is heave-pitch at zero speed; the MuJoCo
    truth is the zero-speed Cummins equation (eq 79) driven by a JONSWAP or Bretschneider sea.
    ``truth=False`` checks only what the filter model needs.
    """
    src = scn.source
    if scn.vessel.group not in S175_GROUPS:
        raise ScenarioError(f"{src}: [vessel] group: {scn.vessel.group!r} is not modelled for the S-175; "
                            f"supported: {', '.join(S175_GROUPS)}")
    if scn.truth.speed_m_s != 0.0:
        raise ScenarioError(f"{src}: [truth] speed: {scn.truth.speed_m_s:g} m/s; the S-175 Cummins truth and filter "
                            "model are zero-speed only (eq 79): use speed = \"0m/s\"")
    if scn.filter.design.speed_m_s != 0.0:
        raise ScenarioError(f"{src}: [filter.design] speed: {scn.filter.design.speed_m_s:g} m/s; the S-175 filter "
                            "model is zero-speed only (0 m/s)")
    s = scn.truth.sea
    if s.spectrum not in S175_SPECTRA:
        raise ScenarioError(f"{src}: [truth.sea] spectrum: {s.spectrum!r} is not supported for the S-175; "
                            f"choose one of: {', '.join(S175_SPECTRA)}")
    if scn.filter.sea_variant not in (None, "peak-match", "listing"):
        raise ScenarioError(f"{src}: [filter] sea_variant: unknown {scn.filter.sea_variant!r}")
    if scn.predictor.deck_point is not None:
        raise ScenarioError(f"{src}: [predictor.deck_point]: the S-175 truth records no deck-point motion; "
                            "remove the table")
    if not truth:
        return
    if scn.truth.fidelity != "realistic-sea":
        raise ScenarioError(f"{src}: [truth] fidelity: {scn.truth.fidelity!r}; the S-175 MuJoCo truth is the Cummins "
                            "equation in a JONSWAP/Bretschneider sea: use 'realistic-sea' (or engine 'linear' "
                            "with 'model-consistent')")
    if s.swell is not None:
        raise ScenarioError(f"{src}: [truth.sea.swell]: no swell for the S-175 truth (one sea only)")
    if s.changes:
        raise ScenarioError(f"{src}: [truth.sea] changes: no sea-state changes for the S-175 truth")
    if s.omega_max_rad_s is not None:
        raise ScenarioError(f"{src}: [truth.sea] omega_max: the S-175 truth's band is the database's frequency "
                            "range; the key applies to the DD-963 truth only")
    if scn.truth.keep_approximations:
        raise ScenarioError(f"{src}: [truth] keep_approximations: the DD-963 report-physics switches do not apply "
                            f"to the S-175 Cummins truth, got {list(scn.truth.keep_approximations)!r}")


def _euler_rates(eta: np.ndarray, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ṗ (n, 3) in the n frame, Θ̇ (n, 3)) from η (n, 6) and ν (n, 6), b axes (Fossen eqs 21-24, zyx)."""
    phi, th, psi = eta[:, 3], eta[:, 4], eta[:, 5]
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
    u, v, w, p, q, r = nu.T
    # R_b^n (zyx) applied row by row
    xd = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w
    yd = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w
    zd = -st * u + ct * sf * v + ct * cf * w
    phid = p + sf * st / ct * q + cf * st / ct * r
    thd = cf * q - sf * r
    psid = sf / ct * q + cf / ct * r
    return np.stack([xd, yd, zd], axis=1), np.stack([phid, thd, psid], axis=1)


def simulate_s175(scn: Scenario, rng: np.random.Generator, *, progress: Progress | None = None):
    """The S-175 MuJoCo Cummins truth of ``scn`` → :class:`~shipcast.testbench.runner.TruthData`.

    * Sea: ``shipcast.sea.realisation.random_phase_components`` of the scenario's spectrum
      (JONSWAP ``gamma`` or Bretschneider; ``hs``, ``wm`` = peak frequency), ``components``
      components with frequencies drawn inside equal bins over the band where S ≥ 10⁻³ of its
      peak (within the database), cos-2s spreading ``spreading`` around the heading (one
      heading per component; 0 = long-crested), uniform phases.  Excitation τ(t) =
      Σ a_k Re{F(ω_k, β_k) e^{i(ω_k t + ε_k)}} from the database force RAOs (β = π − φ),
      precomputed at every physics step; the truth starts from rest (score after a skip).
    * Truth: ``CumminsTruth`` (MuJoCo body, exact A∞ coupling, radiation states) at ``dt``.
    * Signals, hull frame as the DD-963 truth (x fwd, y port, z up): heave = −η_b,3, pitch =
      −θ_b, their ".vel" from the exact kinematics (ṗ = R ν, Θ̇ = T(Θ) ω), ".acc" by central
      differences of the velocity at the physics step; "eta" is the wave elevation at the
      filter model's up-wave point (``shipcast.models.s175.upwave_offset``).
    * Sensors: ``shipcast.truth.sensors.measure`` (Rd = V/Δt, calibration, dropouts,
      disconnected), the same code as the DD-963 truth.  The seed's stream is split into a
      sea stream and a sensor stream (``rng.spawn(2)``).
    """
    from shipcast.models.s175 import database_heading, s175_database, sea_spectrum, upwave_offset
    from shipcast.sea.realisation import component_series, random_phase_components
    from shipcast.truth.config import SensorConfig, TruthConfigError
    from shipcast.truth.cummins import CumminsModel, CumminsTruth
    from shipcast.truth.hull import hull_mesh
    from shipcast.truth.sensors import measure

    from .runner import TruthData

    check_s175(scn)
    tr, s, sens = scn.truth, scn.truth.sea, scn.sensors
    db = s175_database()
    S = sea_spectrum(s.spectrum, hs=s.hs_m, wm=s.wm_rad_s, gamma=s.gamma)
    wg = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Sg = S(wg)
    band = wg[Sg >= 1e-3 * Sg.max()]
    sea_rng, sensor_rng = rng.spawn(2)
    sea = random_phase_components(spectrum=S, omega_min=float(band[0]), omega_max=float(band[-1]),
                                  n_components=int(s.components), speed=0.0, heading=s.heading_rad, rng=sea_rng,
                                  spreading_s=s.spreading_s if s.spreading_s > 0 else None, g=db.g)
    beta0 = database_heading(s.heading_rad)
    d_up = upwave_offset(db, beta0)
    L, B = float(db.main["Lpp"]), float(db.main["B"])
    xp, yp = -0.5 * L * np.sign(np.cos(beta0)), -0.5 * B * np.sign(np.sin(beta0))  # the up-wave point, b axes
    coef = np.empty((sea.n, 7), dtype=complex)
    for k in range(sea.n):
        bk = database_heading(float(sea.heading[k]))
        ck = sea.amplitude[k] * np.exp(1j * sea.phase[k])
        coef[k, :6] = ck * db.rao("force", omega=[sea.omega[k]], heading=bk, speed=0.0)[0]
        kk = sea.omega[k] ** 2 / db.g
        coef[k, 6] = ck * np.exp(-1j * kk * (xp * np.cos(bk) + yp * np.sin(bk)))
    dt = tr.dt_s
    n = int(round(tr.duration_s / dt))
    t = np.arange(n) * dt
    if progress is not None:
        progress("truth", 0, n)
    series = component_series(t, omega_e=sea.omega, coefficients=coef)
    model = CumminsModel.from_database(db)
    truth = CumminsTruth(model, dt=dt)
    truth.reset()
    _, eta_b, nu_b = truth.run(series[:, :6])
    if progress is not None:
        progress("truth", n, n)
    eta_b, nu_b = eta_b[:n], nu_b[:n]  # state at t_k = k dt, k < n
    pdot, thdot = _euler_rates(eta_b, nu_b)
    sig = {"heave": -eta_b[:, 2], "pitch": -eta_b[:, 4], "heave.vel": -pdot[:, 2], "pitch.vel": -thdot[:, 1],
           "eta": series[:, 6]}
    sig["heave.acc"] = np.gradient(sig["heave.vel"], dt)
    sig["pitch.acc"] = np.gradient(sig["pitch.vel"], dt)
    stride = scn.decimation
    try:
        scfg = SensorConfig(channels=tuple(sens.channels), dt=sens.period_s, noise_intensity=dict(sens.noise),
                            calibration=dict(sens.calibration), dropout_probability=sens.dropout,
                            disconnected=tuple(sens.disconnected))
    except TruthConfigError as exc:
        raise ScenarioError(f"{scn.source}: [sensors] the truth cannot measure this: {exc}") from None
    t_meas, meas = measure(scfg, channels=tuple(sens.channels), truth=sig, stride=stride, dt=dt, rng=sensor_rng)
    idx = np.arange(0, n, stride)
    truth_out = {k: v[idx] for k, v in sig.items()}
    # MuJoCo hull poses (x fwd, y port, z up): R_mj = P R_nb P, P = diag(1, -1, -1); body origin from the CG
    from scipy.spatial.transform import Rotation

    P = np.array([1.0, -1.0, -1.0])
    eb = eta_b[idx]
    R_nb = Rotation.from_euler("ZYX", eb[:, [5, 4, 3]]).as_matrix()
    R_mj = P[None, :, None] * R_nb * P[None, None, :]
    ipos = np.array(truth.mj_model.body_ipos[truth.body])
    pos = eb[:, :3] * P[None, :] - R_mj @ ipos
    q = Rotation.from_matrix(R_mj).as_quat()  # x, y, z, w
    quat = np.concatenate([q[:, 3:], q[:, :3]], axis=1)
    quat *= np.where(quat[:, :1] < 0, -1.0, 1.0)
    qpos = np.concatenate([pos, quat], axis=1)
    p = model.particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"],
                     block_coefficient=min(max(p["block_coefficient"], 0.35), 0.95))
    mj_model = truth.mj_model
    info = {"engine": "mujoco", "vessel": "s175", "truth": "Cummins (MuJoCo, exact A-inf coupling, radiation states)",
            "physics_steps": n, "physics_dt_s": dt, "sensor_stride": stride,
            "sea": {"spectrum": s.spectrum, "hs_m": s.hs_m, "wm_rad_s": s.wm_rad_s, "gamma": s.gamma,
                    "heading_rad": s.heading_rad, "heading_db_rad": beta0, "spreading_s": s.spreading_s,
                    "n_components": sea.n, "band_rad_s": [float(band[0]), float(band[-1])],
                    "eta_point_b_m": [float(xp), float(yp)], "eta_point_upwave_m": d_up,
                    "variance_m2": sea.variance()},
            "radiation_states": int(model.radiation.n_states), "start": "rest"}

    def model_factory():
        return mj_model

    return TruthData(t=t_meas, truth=truth_out, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:].copy(), qpos=qpos, model_factory=model_factory,
                     hull=(np.asarray(v, float), np.asarray(f, np.uint32)), info=info)
