"""The result of a truth run: named arrays of truth, measurements and hull poses."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

__all__ = ["TruthRecord", "TruthData"]


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class TruthRecord:
    """Truth and measurements of one run (SI: m, rad, s).

    t : (n,)
        Physics-step times, s (t[k] = k·dt).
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
    """

    t: np.ndarray
    truth: Mapping[str, np.ndarray]
    t_meas: np.ndarray
    measured: Mapping[str, np.ndarray]
    qpos: np.ndarray
    meta: Mapping[str, object] = field(default_factory=dict)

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


@dataclass
class TruthData:
    """A truth run at the sensor clock (N samples): what the testbench scores against.

    ``t`` (N,) s; ``truth``: {name: (N,)} true motions ("heave" …, optional "<dof>.vel"/".acc", "eta",
    "deck.vertical"/"deck.lateral"), m or rad; ``meas``: {channel: (N,)} measurements as an estimator
    receives them (NaN = missing); ``states``: (N, n) true states in the filter model's coordinates
    (model-consistent linear truths only) with ``state_names``; ``pose_t`` (P,), ``pose_pos`` (P, 3) m,
    ``pose_quat`` (P, 4) w-x-y-z and ``qpos`` (P, 7) for recordings and video; ``model_factory`` () →
    MjModel for the video; ``hull`` = (vertices (V, 3) m, faces (F, 3)); ``info``: provenance.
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
