"""The result of a truth run: named arrays of truth, measurements and hull poses."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

__all__ = ["TruthRecord", "TruthData", "TruthInterrupted", "truth_data_from_record", "sea_component_arrays"]

#: the truth's own names of its pose arrays (time s, position m): the keys of :meth:`TruthData.aux` that the
#: motion check reads
POSE_T, POSE_POS = "pose.t", "pose.pos"


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class TruthRecord:
    """Truth and measurements of one run (SI: m, rad, s).

    t : (n,)
        Sample times, s: every physics step (t[k] = k·dt), or with ``meta["record_stride"]`` = s > 1 every
        s-th step (the sensor instants of ``simulate(..., keep="sensor")``).
    truth : mapping name -> (n,)
        "heave", "pitch", "sway", "roll", "yaw" (m, rad) of the moving group's DOFs,
        "<dof>.vel" (m/s, rad/s), "<dof>.acc" (m/s², rad/s²), "eta" (wave elevation at the
        origin, m), "F.<dof>" (exciting force, N or N·m), and deck-point signals if configured.
    t_meas : (m,)
        Sensor sample times, s.
    measured : mapping channel -> (m,)
        Measurements (calibration × truth + noise); NaN for dropouts and disconnected channels.
    qpos : (n, 7)
        Hull pose per step, MuJoCo free-joint layout [x, y, z, qw, qx, qy, qz] (m, unit quaternion),
        for replay with :func:`shipcast.truth.build_hull_model` (``MjData.qpos = qpos[k]``).
    meta : mapping
        The configuration as run, seeds, derived constants (quadratic roll damping, held DOFs …).
    sea_components : tuple of ``shipcast.sea.realisation.ComponentSea``
        The wave components of a component sea (report physics, realistic sea; wind sea then swell), for
        pictures of the sea; () for a model-consistent truth (its sea is the shaping filter's η).
    """

    t: np.ndarray
    truth: Mapping[str, np.ndarray]
    t_meas: np.ndarray
    measured: Mapping[str, np.ndarray]
    qpos: np.ndarray
    meta: Mapping[str, object] = field(default_factory=dict)
    sea_components: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "t", _frozen(self.t))
        object.__setattr__(self, "t_meas", _frozen(self.t_meas))
        object.__setattr__(self, "qpos", _frozen(self.qpos))
        n, m = self.t.size, self.t_meas.size
        tr = {}
        for k, v in self.truth.items():
            a = _frozen(v)
            if a.shape != (n,):
                raise ValueError(f"truth signal {k!r} has shape {a.shape}, expected ({n},)")
            tr[k] = a
        me = {}
        for k, v in self.measured.items():
            a = _frozen(v)
            if a.shape != (m,):
                raise ValueError(f"measured channel {k!r} has shape {a.shape}, expected ({m},)")
            me[k] = a
        if self.qpos.shape != (n, 7):
            raise ValueError(f"qpos has shape {self.qpos.shape}, expected ({n}, 7)")
        object.__setattr__(self, "truth", MappingProxyType(tr))
        object.__setattr__(self, "measured", MappingProxyType(me))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        object.__setattr__(self, "sea_components", tuple(self.sea_components))

    def __getitem__(self, name: str) -> np.ndarray:
        """A truth signal by name (``rec["roll"]``), or a measurement as ``rec["meas.roll"]``."""
        if name.startswith("meas."):
            return self.measured[name[5:]]
        try:
            return self.truth[name]
        except KeyError:
            raise KeyError(f"no truth signal {name!r}; have {', '.join(self.truth)}") from None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else float("nan")

    def arrays(self) -> dict[str, np.ndarray]:
        """Flat dict for ``np.savez``: "t", "truth.<name>", "t_meas", "meas.<channel>", "qpos"."""
        out = {"t": self.t, "t_meas": self.t_meas, "qpos": self.qpos}
        out.update({f"truth.{k}": v for k, v in self.truth.items()})
        out.update({f"meas.{k}": v for k, v in self.measured.items()})
        return out


class TruthInterrupted(KeyboardInterrupt):
    """Ctrl-C during a truth run, carrying what was simulated.

    A ``KeyboardInterrupt`` subclass, so code that treats Ctrl-C as such keeps working; code that knows
    it builds a partial result from ``record`` (the vessel attaches ``truth_data``, the runner keeps it).

    record : TruthRecord or None
        The samples simulated so far (consistent lengths; None only inside ``HullSimulator.run``).
    steps_done, steps_total : int
        Physics steps completed and planned.
    raw : the simulator's RawRun of the completed steps (``HullSimulator.run`` only).
    segment_start : int
        The physics step ``record`` starts at: 0, or in a segmented run the first step of the unfinished segment.
    """

    def __init__(self, *, steps_done: int, steps_total: int, record: "TruthRecord | None" = None, raw=None,
                 segment_start: int = 0):
        super().__init__(f"truth interrupted after {steps_done} of {steps_total} physics steps")
        self.steps_done, self.steps_total = int(steps_done), int(steps_total)
        self.record, self.raw = record, raw
        #: first physics step of ``record`` / ``raw`` (> 0 when a segmented run was interrupted in a later segment)
        self.segment_start = int(segment_start)

    @property
    def fraction(self) -> float:
        """Share of the planned steps that were simulated (0..1)."""
        return self.steps_done / self.steps_total if self.steps_total else 0.0


@dataclass
class TruthData:
    """A truth run at the sensor clock (N samples): what the testbench scores against.

    ``t`` (N,) s; ``truth``: {name: (N,)} true motions ("heave" …, optional "<dof>.vel"/".acc", "eta",
    "deck.vertical"/"deck.lateral"), m or rad; ``meas``: {channel: (N,)} measurements as an estimator
    receives them (NaN = missing); ``states``: (N, n) true states in the filter model's coordinates
    (model-consistent linear truths only) with ``state_names``; ``pose_t`` (P,), ``pose_pos`` (P, 3) m,
    ``pose_quat`` (P, 4) w-x-y-z and ``qpos`` (P, 7) for recordings and video; ``model_factory`` () →
    MjModel for the video; ``hull`` = (vertices (V, 3) m, faces (F, 3)); ``info``: provenance; ``extra``:
    arrays on other axes for the Result (``components.omega`` … the truth's wave components, for the video).
    """

    t: np.ndarray
    truth: dict[str, np.ndarray]
    meas: dict[str, np.ndarray]
    states: np.ndarray | None = None
    state_names: tuple[str, ...] = ()
    pose_t: np.ndarray | None = None
    pose_pos: np.ndarray | None = None
    pose_quat: np.ndarray | None = None
    qpos: np.ndarray | None = None
    model_factory: Any = None
    hull: tuple[np.ndarray, np.ndarray] | None = None
    info: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def aux_arrays(self, *, per_sample: bool | None = None) -> dict[str, np.ndarray]:
        """The truth's arrays beside the motions, under the truth's own names: the hull poses
        ``pose.t``/``pose.pos``/``pose.quat``/``pose.qpos`` (one row per sample), ``extra`` (the wave
        components ``components.*``) and the visual mesh ``hull.vertices``/``hull.faces``, where present.
        ``per_sample``: True for the poses only, False for the others, None for all."""
        poses: dict[str, np.ndarray] = {}
        if self.pose_t is not None:
            poses = {POSE_T: self.pose_t, POSE_POS: self.pose_pos, "pose.quat": self.pose_quat}
            if self.qpos is not None:
                poses["pose.qpos"] = self.qpos
        other = dict(self.extra)
        if self.hull is not None:
            other["hull.vertices"], other["hull.faces"] = self.hull
        if per_sample is None:
            return {**other, **poses}
        return poses if per_sample else other


def truth_data_from_record(rec: TruthRecord, *, dt: float, sensor_stride: int, channels, hull=None) -> TruthData:
    """The :class:`TruthData` (sensor clock) of a DD-963 TruthRecord, complete or partial (interrupted).

    ``rec`` may hold every physics step or only the sensor instants (``simulate(..., keep="sensor")``,
    ``meta["record_stride"]``); ``dt`` (s) is its physics step, ``sensor_stride`` the physics steps per sensor
    sample, ``channels`` the measured channels, ``hull`` the (vertices, faces) of the visual hull.  The
    count of measurement times ``rec.t_meas`` fixes every length.
    """
    from .hull import build_hull_model  # mujoco: only when a TruthData is made

    t_meas = np.asarray(rec.t_meas, float)
    stride = int(rec.meta.get("record_stride", 1))
    if sensor_stride % stride:
        raise ValueError(f"record kept every {stride} steps, not a divisor of the sensor stride {sensor_stride}")
    idx = np.arange(t_meas.size) * (sensor_stride // stride)  # rows of rec at the sensor instants
    if idx.size and idx[-1] >= rec.t.size:
        raise ValueError("truth record: fewer samples than measurement times")
    truth = {name: np.asarray(v, float)[idx] for name, v in rec.truth.items() if not name.startswith("F.")}
    meas = {ch: np.array(rec.measured[ch], float) for ch in channels}
    qpos = np.asarray(rec.qpos, float)[idx]
    info = {"engine": "mujoco", "physics_steps": int(rec.meta.get("steps_done", rec.t.size * stride)),
            "physics_dt_s": float(dt), "sensor_stride": int(sensor_stride),
            "truth_meta": {k: v for k, v in rec.meta.items() if k != "config"}}

    def model_factory(dt=float(dt)):
        return build_hull_model(dt=dt)

    return TruthData(t=t_meas, truth=truth, meas=meas, states=None, state_names=(), pose_t=t_meas.copy(),
                     pose_pos=qpos[:, :3].copy(), pose_quat=qpos[:, 3:7].copy(), qpos=qpos,
                     model_factory=model_factory, hull=hull, info=info)


def sea_component_arrays(rec: TruthRecord) -> dict[str, np.ndarray]:
    """``{"components.omega", "components.omega_e", "components.amplitude", "components.phase", "components.heading"}`` (K,) of the record's
    component sea (all its parts concatenated; rad/s, m, rad, report heading φ), or {} without one: the
    Result's ``extra`` arrays the video draws the truth's own sea from."""
    parts = getattr(rec, "sea_components", None)
    if not parts:
        return {}
    return {f"components.{k}": np.concatenate([np.asarray(getattr(p, k), float) for p in parts])
            for k in ("omega", "omega_e", "amplitude", "phase", "heading")}
