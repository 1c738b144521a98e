"""The Cummins truth of any frequency-domain database in an irregular sea, at the sensor clock.

* Sea: :func:`shipcast.sea.realisation.random_phase_components` of the config's spectrum (JONSWAP
  ``gamma`` or Bretschneider; ``hs``, ``wm`` = peak frequency), ``n_components`` components with
  frequencies drawn inside equal bins over the band where S ≥ 10⁻³ of its peak (within the database's
  frequencies), cos-2s spreading around the heading (one heading per component; None = long-crested),
  uniform phases.  Excitation τ(t) = Σ a_k Re{F(ω_k, β_k) e^{i(ω_k t + ε_k)}} from the database force
  RAOs (β = π − φ), computed chunk by chunk as the stepping consumes it (the components are drawn once,
  up front); the truth starts from rest (score after a skip).
* Truth: :class:`~shipcast.truth.cummins.CumminsTruth` (MuJoCo body, exact A∞ coupling, radiation
  states) at ``dt``, run chunk by chunk (``run(..., resume=True)``: the same bits as one run).
* Signals in the report's axes (x forward, y port, z up) from the database's body axes (x forward,
  y starboard, z down): heave = −z, sway = −y, roll = φ, pitch = −θ, yaw = −ψ; their ".vel" from the
  exact kinematics (ṗ = R ν, Θ̇ = T(Θ) ω), ".acc" by central differences at the physics step; "eta" is
  the wave elevation at ``eta_point_b`` (body x, y, m, database axes).
* Sensors: :class:`shipcast.truth.sensors.SensorStream` (the bits of :func:`~shipcast.truth.sensors.measure`
  on the whole record), as for the DD-963 truth.  The seed's stream is split into a sea stream and a
  sensor stream (``rng.spawn(2)``).
* Segments (:func:`simulate_database_sea_segments`): the record is handed on as consecutive TruthData of
  whole chunks, and only one segment's physics-rate arrays are held; the ".acc" central differences at a
  segment's ends use the neighbouring physics step of the segment before (kept) and after (the last
  chunk's final state), so the segments put together are the one-segment record, bit for bit.
  :func:`simulate_database_sea` is the one-segment case.
"""

from __future__ import annotations

import logging
import math
from typing import Callable, Iterator

import numpy as np
from scipy.spatial.transform import Rotation

from ...conventions import database_heading
from ...hydro.database import VesselDatabase
from ...sea.realisation import BLOCK, component_series, random_phase_components
from ...sea.spectra import bretschneider, jonswap
from ...units import check_number
from ..config import TruthConfig
from .cummins import CumminsModel, CumminsTruth
from ..hull import hull_mesh
from ..record import TruthData, TruthInterrupted
from ..sensors import SensorStream

LOG = logging.getLogger(__name__)

__all__ = ["simulate_database_sea", "simulate_database_sea_segments", "euler_rates", "DATABASE_SPECTRA", "sea_spectrum"]

DATABASE_SPECTRA = ("jonswap", "bretschneider")
Progress = Callable[[str, int, int], None]
#: physics steps per call of the stepping loop (progress and Ctrl-C granularity, ~9 µs a step), before
#: rounding up to whole blocks of the excitation's product and whole sensor strides
CHUNK_STEPS = 8192


def sea_spectrum(name: str, *, hs: float, wm: float, gamma: float):
    """S(ω) (m²s, ω rad/s) of the truth's sea: JONSWAP (peak ``wm``, ``gamma``) or Bretschneider (modal ``wm``)."""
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
    """The Cummins truth of ``db`` for ``cfg`` (see the module doc) → :class:`TruthData` at the sensor clock:
    :func:`simulate_database_sea_segments` as one segment.

    ``cfg.speed`` must be 0 (eq 79, zero-speed Cummins); the caller (the vessel) checks the rest.
    ``cummins``: a prebuilt :class:`CumminsModel` of ``db`` (else built here).  On Ctrl-C,
    :class:`~shipcast.truth.TruthInterrupted` carries the TruthData of the whole chunks simulated.
    """
    n = int(round(cfg.duration / cfg.dt))
    segments = simulate_database_sea_segments(db, cfg, rng, segment_steps=max(n, 1), eta_point_b=eta_point_b,
                                              cummins=cummins, progress=progress)
    (td,) = tuple(segments)
    return td


def chunk_steps(cfg: TruthConfig, chunk: int = CHUNK_STEPS) -> int:
    """Physics steps per chunk of the stepping loop: ``chunk`` rounded up to a whole multiple of the
    excitation's block (:data:`shipcast.sea.realisation.BLOCK`) and of the sensor stride, so that every
    chunk starts where a block of the whole-record excitation starts and on a sensor instant."""
    unit = math.lcm(BLOCK, int(cfg.sensor_stride()))
    return unit * -(-int(chunk) // unit)


def simulate_database_sea_segments(db: VesselDatabase, cfg: TruthConfig, rng: np.random.Generator, *,
                                   segment_steps: int, eta_point_b: tuple[float, float] = (0.0, 0.0),
                                   cummins: CumminsModel | None = None,
                                   progress: Progress | None = None, chunk: int = CHUNK_STEPS) -> Iterator[TruthData]:
    """The Cummins truth of ``db`` for ``cfg`` handed on in consecutive segments of ``segment_steps`` physics
    steps (rounded up to whole chunks, :func:`chunk_steps`): yields one :class:`TruthData` per segment, its
    ``t`` continuing the last.  The wave components, the MuJoCo state, the radiation states and the sensor
    generators continue across segments, so the segments put together are the same bits as one segment
    (tests/test_cummins_segments.py), and only one segment's physics-rate arrays are held.

    ``chunk``: physics steps per call of the stepping loop, rounded up by :func:`chunk_steps` (progress and
    Ctrl-C granularity; the bits do not depend on it).  ``progress("truth", done, total)`` is called before the
    first chunk and after every chunk.  Ctrl-C during the stepping raises
    :class:`~shipcast.truth.TruthInterrupted` (``segment_start``: the unfinished segment's first step) whose
    ``truth_data`` is the TruthData of that segment's whole chunks (None when none was finished).
    """
    check_number(segment_steps, name="segment_steps", kind="int", lo=1)
    check_number(chunk, name="chunk", kind="int", lo=1)
    s, sens = cfg.sea, cfg.sensors
    if sens is None:
        raise ValueError("the database truth needs a configuration with sensors")
    S = sea_spectrum(s.spectrum, hs=s.hs, wm=s.wm, gamma=s.gamma)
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
    if n < 2:
        raise ValueError(f"truth.duration: {cfg.duration:g} s is under two physics steps of {dt:g} s")
    stride = cfg.sensor_stride()
    chunk = chunk_steps(cfg, chunk)
    seg = chunk * -(-int(segment_steps) // chunk)
    model = cummins if cummins is not None else CumminsModel.from_database(db)
    truth = CumminsTruth(model, dt=dt)
    truth.reset()
    channels = tuple(sens.channels) if sens.channels else cfg.dofs
    stream = SensorStream(sens, channels=channels, n_total=len(range(0, n, stride)), dt=dt * stride,
                          rng=sensor_rng)
    p = model.particulars
    v, f = hull_mesh(length=p["length"], beam=p["beam"], draft=p["draft"],
                     block_coefficient=min(max(p["block_coefficient"], 0.35), 0.95))
    hull = (np.asarray(v, float), np.asarray(f, np.uint32))
    mj_model = truth.mj_model
    ipos = np.array(mj_model.body_ipos[truth.body])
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

    rows = min(seg, n)
    # one segment's physics-rate state: row 0 the step before the segment (for ".acc"), rows 1.. the segment,
    # one more for the step after it (the last chunk's final state)
    state = np.empty((rows + 2, 12))
    series = np.empty((rows, 7))  # the excitation and η at the segment's steps
    if progress is not None:
        progress("truth", 0, n)
    a = 0
    while a < n:
        b = min(a + seg, n)
        c = a
        try:
            while c < b:
                e = min(c + chunk, b)
                # the excitation of the chunk: the whole record's bits (chunks start on its blocks)
                series[c - a:e - a] = component_series(np.arange(c, e) * dt, omega_e=sea.omega, coefficients=coef,
                                                       dt=dt)
                _, eta_b, nu_b = truth.run(series[c - a:e - a, :6], resume=True)
                state[1 + c - a:2 + e - a, :6] = eta_b
                state[1 + c - a:2 + e - a, 6:] = nu_b
                c = e
                if progress is not None:
                    progress("truth", c, n)
        except KeyboardInterrupt:
            td = _segment(cfg, state, series, a, c, n, stride=stride, stream=stream, ipos=ipos, hull=hull,
                          info=info, model_factory=model_factory) if c > a else None
            LOG.info("database truth interrupted after %d of %d steps", c, n)
            stop = TruthInterrupted(steps_done=c, steps_total=n, segment_start=a)
            stop.truth_data = td
            raise stop from None
        yield _segment(cfg, state, series, a, b, n, stride=stride, stream=stream, ipos=ipos, hull=hull, info=info,
                       model_factory=model_factory)
        state[0] = state[b - a]  # the segment's last step: the next segment's step before
        a = b


def _segment(cfg: TruthConfig, state: np.ndarray, series: np.ndarray, a: int, b: int, n: int, *, stride: int,
             stream: SensorStream, ipos: np.ndarray, hull, info: dict, model_factory) -> TruthData:
    """The TruthData of physics steps ``a`` … ``b`` − 1 (of ``n``): ``state`` (rows+2, 12) [η, ν] b axes, row 0
    step a − 1 (when a > 0), row 1 + j step a + j, row 1 + b − a step b (when b < n); ``series`` (rows, 7) the
    excitation and η of steps a …; sensors drawn from ``stream``."""
    dt = cfg.dt
    lo, hi = (0 if a > 0 else 1), (b - a + 2 if b < n else b - a + 1)
    eta_x, nu_x = state[lo:hi, :6], state[lo:hi, 6:]  # the segment with its neighbouring steps
    core = slice(1 - lo, 1 - lo + b - a)
    pdot, thdot = euler_rates(eta_x, nu_x)
    vel = {"heave.vel": -pdot[:, 2], "pitch.vel": -thdot[:, 1], "sway.vel": -pdot[:, 1], "roll.vel": thdot[:, 0],
           "yaw.vel": -thdot[:, 2]}
    eta_b = eta_x[core]
    sig = {"heave": -eta_b[:, 2], "pitch": -eta_b[:, 4], "sway": -eta_b[:, 1], "roll": eta_b[:, 3],
           "yaw": -eta_b[:, 5], "eta": series[:b - a, 6]}
    for d in ("heave", "pitch", "sway", "roll", "yaw"):
        # np.gradient: central differences inside, one-sided at the record's two ends only
        sig[f"{d}.acc"] = np.gradient(vel[f"{d}.vel"], dt)[core]
        sig[f"{d}.vel"] = vel[f"{d}.vel"][core]
    sens = cfg.sensors
    if sens.deck_point is not None:
        x, y, z = sens.deck_point
        sig["deck.vertical"] = sig["heave"] + y * sig["roll"] - x * sig["pitch"]
        sig["deck.lateral"] = sig["sway"] - z * sig["roll"] + x * sig["yaw"]
    idx = np.arange(0, b - a, stride)  # the sensor instants (a is a whole number of strides)
    at = {k: v[idx] for k, v in sig.items()}
    meas = stream.take(at)
    t_meas = dt * np.arange(a, b, stride)
    keep = set(cfg.dofs) | {f"{d}.vel" for d in cfg.dofs} | {f"{d}.acc" for d in cfg.dofs} | {
        "eta", "deck.vertical", "deck.lateral"}
    truth_out = {k: v for k, v in at.items() if k in keep}
    # MuJoCo hull poses (x fwd, y port, z up): R_mj = P R_nb P, P = diag(1, -1, -1); body origin from the CG
    P = np.array([1.0, -1.0, -1.0])
    eb = eta_b[idx]
    R_nb = Rotation.from_euler("ZYX", eb[:, [5, 4, 3]]).as_matrix()
    R_mj = P[None, :, None] * R_nb * P[None, None, :]
    pos = eb[:, :3] * P[None, :] - R_mj @ ipos
    q = Rotation.from_matrix(R_mj).as_quat()  # x, y, z, w
    quat = np.concatenate([q[:, 3:], q[:, :3]], axis=1)
    quat *= np.where(quat[:, :1] < 0, -1.0, 1.0)
    qpos = np.concatenate([pos, quat], axis=1)
    # physics_steps: the record's; segment_steps: this segment's first and end step
    seg_info = dict(info, sea=dict(info["sea"]), segment_steps=[int(a), int(b)])
    return TruthData(t=t_meas, truth=truth_out, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:].copy(), qpos=qpos,
                     model_factory=model_factory, hull=hull, info=seg_info)
