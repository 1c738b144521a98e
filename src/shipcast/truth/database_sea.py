"""The Cummins truth of any frequency-domain database in an irregular sea, at the sensor clock.

* Sea: :func:`shipcast.sea.realisation.random_phase_components` of the config's spectrum (JONSWAP
  ``gamma`` or Bretschneider; ``hs``, ``wm`` = peak frequency), ``n_components`` components with
  frequencies drawn inside equal bins over the band where S ≥ 10⁻³ of its peak (within the database's
  frequencies), cos-2s spreading around the heading (one heading per component; None = long-crested),
  uniform phases.  Excitation τ(t) = Σ a_k Re{F(ω_k, β_k) e^{i(ω_k t + ε_k)}} from the database force
  RAOs (β = π − φ), precomputed at every physics step; the truth starts from rest (score after a skip).
* Truth: :class:`~shipcast.truth.cummins.CumminsTruth` (MuJoCo body, exact A∞ coupling, radiation
  states) at ``dt``.
* Signals in the report's axes (x forward, y port, z up) from the database's body axes (x forward,
  y starboard, z down): heave = −z, sway = −y, roll = φ, pitch = −θ, yaw = −ψ; their ".vel" from the
  exact kinematics (ṗ = R ν, Θ̇ = T(Θ) ω), ".acc" by central differences at the physics step; "eta" is
  the wave elevation at ``eta_point_b`` (body x, y, m, database axes).
* Sensors: :func:`shipcast.truth.sensors.measure`, the same code as the DD-963 truth.  The seed's stream
  is split into a sea stream and a sensor stream (``rng.spawn(2)``).
"""

from __future__ import annotations

import logging
from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import database_heading
from ..hydro.database import VesselDatabase
from ..sea.realisation import component_series, random_phase_components
from ..sea.spectra import bretschneider, jonswap
from .config import TruthConfig
from .cummins import CumminsModel, CumminsTruth
from .hull import hull_mesh
from .record import TruthData
from .sensors import measure

LOG = logging.getLogger(__name__)

__all__ = ["simulate_database_sea", "euler_rates", "DATABASE_SPECTRA"]

DATABASE_SPECTRA = ("jonswap", "bretschneider")
Progress = Callable[[str, int, int], None]


def _spectrum(name: str, *, hs: float, wm: float, gamma: float):
    if name == "jonswap":
        return lambda w: jonswap(w, hs=hs, wp=wm, gamma=gamma)
    return lambda w: bretschneider(w, hs=hs, wm=wm)


def euler_rates(eta: np.ndarray, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ṗ (n, 3) in the n frame, Θ̇ (n, 3)) from η (n, 6) and ν (n, 6), b axes (Fossen eqs 21-24, zyx)."""
    phi, th, psi = eta[:, 3], eta[:, 4], eta[:, 5]
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
    u, v, w, p, q, r = nu.T
    xd = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w
    yd = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w
    zd = -st * u + ct * sf * v + ct * cf * w
    phid = p + sf * st / ct * q + cf * st / ct * r
    thd = cf * q - sf * r
    psid = sf / ct * q + cf / ct * r
    return np.stack([xd, yd, zd], axis=1), np.stack([phid, thd, psid], axis=1)


def simulate_database_sea(db: VesselDatabase, cfg: TruthConfig, rng: np.random.Generator, *,
                          eta_point_b: tuple[float, float] = (0.0, 0.0), cummins: CumminsModel | None = None,
                          progress: Progress | None = None) -> TruthData:
    """The Cummins truth of ``db`` for ``cfg`` (see the module doc) → :class:`TruthData` at the sensor clock.

    ``cfg.speed`` must be 0 (eq 79, zero-speed Cummins); the caller (the vessel) checks the rest.
    ``cummins``: a prebuilt :class:`CumminsModel` of ``db`` (else built here).
    """
    s, sens = cfg.sea, cfg.sensors
    S = _spectrum(s.spectrum, hs=s.hs, wm=s.wm, gamma=s.gamma)
    wg = np.linspace(db.freqs[0], db.freqs[-1], 20001)
    Sg = S(wg)
    band = wg[Sg >= 1e-3 * Sg.max()]
    sea_rng, sensor_rng = rng.spawn(2)
    sea = random_phase_components(spectrum=S, omega_min=float(band[0]), omega_max=float(band[-1]),
                                  n_components=int(s.n_components), speed=0.0, heading=cfg.heading, rng=sea_rng,
                                  spreading_s=s.spreading_s, g=db.g)
    xp, yp = eta_point_b
    coef = np.empty((sea.n, 7), dtype=complex)
    for k in range(sea.n):
        bk = database_heading(float(sea.heading[k]))
        ck = sea.amplitude[k] * np.exp(1j * sea.phase[k])
        coef[k, :6] = ck * db.rao("force", omega=[sea.omega[k]], heading=bk, speed=0.0)[0]
        kk = sea.omega[k] ** 2 / db.g
        coef[k, 6] = ck * np.exp(-1j * kk * (xp * np.cos(bk) + yp * np.sin(bk)))
    dt = cfg.dt
    n = int(round(cfg.duration / dt))
    t = np.arange(n) * dt
    if progress is not None:
        progress("truth", 0, n)
    series = component_series(t, omega_e=sea.omega, coefficients=coef)
    model = cummins if cummins is not None else CumminsModel.from_database(db)
    truth = CumminsTruth(model, dt=dt)
    truth.reset()
    _, eta_b, nu_b = truth.run(series[:, :6])
    if progress is not None:
        progress("truth", n, n)
    eta_b, nu_b = eta_b[:n], nu_b[:n]  # state at t_k = k dt, k < n
    pdot, thdot = euler_rates(eta_b, nu_b)
    sig = {"heave": -eta_b[:, 2], "pitch": -eta_b[:, 4], "sway": -eta_b[:, 1], "roll": eta_b[:, 3],
           "yaw": -eta_b[:, 5],
           "heave.vel": -pdot[:, 2], "pitch.vel": -thdot[:, 1], "sway.vel": -pdot[:, 1], "roll.vel": thdot[:, 0],
           "yaw.vel": -thdot[:, 2], "eta": series[:, 6]}
    for d in ("heave", "pitch", "sway", "roll", "yaw"):
        sig[f"{d}.acc"] = np.gradient(sig[f"{d}.vel"], dt)
    if sens.deck_point is not None:
        x, y, z = sens.deck_point
        sig["deck.vertical"] = sig["heave"] + y * sig["roll"] - x * sig["pitch"]
        sig["deck.lateral"] = sig["sway"] - z * sig["roll"] + x * sig["yaw"]
    stride = cfg.sensor_stride()
    channels = tuple(sens.channels) if sens.channels else cfg.dofs
    t_meas, meas = measure(sens, channels=channels, truth=sig, stride=stride, dt=dt, rng=sensor_rng)
    idx = np.arange(0, n, stride)
    keep = set(cfg.dofs) | {f"{d}.vel" for d in cfg.dofs} | {f"{d}.acc" for d in cfg.dofs} | {
        "eta", "deck.vertical", "deck.lateral"}
    truth_out = {k: v[idx] for k, v in sig.items() if k in keep}
    # MuJoCo hull poses (x fwd, y port, z up): R_mj = P R_nb P, P = diag(1, -1, -1); body origin from the CG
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
    info = {"engine": "mujoco", "vessel": db.name,
            "truth": "Cummins (MuJoCo, exact A-inf coupling, radiation states)",
            "physics_steps": n, "physics_dt_s": dt, "sensor_stride": stride,
            "sea": {"spectrum": s.spectrum, "hs_m": s.hs, "wm_rad_s": s.wm, "gamma": s.gamma,
                    "heading_rad": cfg.heading, "heading_db_rad": database_heading(cfg.heading),
                    "spreading_s": s.spreading_s or 0.0, "n_components": sea.n,
                    "band_rad_s": [float(band[0]), float(band[-1])], "eta_point_b_m": [float(xp), float(yp)],
                    "variance_m2": sea.variance()},
            "radiation_states": int(model.radiation.n_states), "start": "rest"}

    def model_factory():
        return mj_model

    return TruthData(t=t_meas, truth=truth_out, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:].copy(), qpos=qpos, model_factory=model_factory,
                     hull=(np.asarray(v, float), np.asarray(f, np.uint32)), info=info)
