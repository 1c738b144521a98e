"""Motion sensors: sample truth signals at their own rate, with noise, calibration, dropouts.

measured = c · truth(t_j) + v_j,   v_j ~ N(0, V / Δt_s)   (Rd = V/Δt, report Appendix 3)

with t_j every ``SensorConfig.dt`` (a whole multiple of the physics step), c the channel's
calibration factor, NaN for a dropped sample (probability p, independent) and NaN
throughout for a disconnected channel.  Randomness only from the generator passed in.
"""

from __future__ import annotations

import copy
import math
from typing import Mapping

import numpy as np

from .config import SensorConfig

__all__ = ["measure", "deck_point_signals", "SensorStream"]


def deck_point_signals(*, point, xi: np.ndarray, vel: np.ndarray, acc: np.ndarray, qpos: np.ndarray,
                       linear: bool) -> dict[str, np.ndarray]:
    """Vertical and lateral motion of a hull-frame point r = ``point`` (m), with .vel and .acc.

    ``xi`` (n, 6) DOF positions [x, y, z, roll, pitch, yaw] (m, rad), ``vel`` / ``acc`` (n, 6)
    free-joint velocities / accelerations (world-frame translation, body-frame rotation),
    ``qpos`` (n, 7).  ``linear``: small-angle kinematics δ = ξ + θ × r (the model's
    ``deck_point_outputs``: vertical = heave + y·roll − x·pitch, lateral = sway − z·roll + x·yaw);
    otherwise exact rigid-body kinematics: the displacement of the point from its rest position
    δ = ξ_o + (R − I) r (ξ_o = ``xi[:, :3]``, the body origin's displacement), v = v_o + R(ω × r),
    a = a_o + R(α × r + ω × (ω × r)).  Both branches are displacements from rest, so they agree
    to first order in the angles (tested).
    """
    r = np.asarray(point, dtype=float)
    x, y, z = r
    out: dict[str, np.ndarray] = {}
    if linear:
        for suffix, arr in (("", xi), (".vel", vel), (".acc", acc)):
            out[f"deck.vertical{suffix}"] = arr[:, 2] + y * arr[:, 3] - x * arr[:, 4]
            out[f"deck.lateral{suffix}"] = arr[:, 1] - z * arr[:, 3] + x * arr[:, 5]
        return out
    q = qpos[:, 3:]
    R = _quat_to_mat(q)  # (n, 3, 3)
    w, al = vel[:, 3:], acc[:, 3:]
    wr = np.cross(w, r)
    pos = xi[:, :3] + R @ r - r  # displacement from rest, not the point's position
    v = vel[:, :3] + np.einsum("nij,nj->ni", R, wr)
    a = acc[:, :3] + np.einsum("nij,nj->ni", R, np.cross(al, r) + np.cross(w, wr))
    for suffix, arr in (("", pos), (".vel", v), (".acc", a)):
        out[f"deck.vertical{suffix}"] = arr[:, 2]
        out[f"deck.lateral{suffix}"] = arr[:, 1]
    return out


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def measure(sensors: SensorConfig, *, channels: tuple[str, ...], truth: Mapping[str, np.ndarray], stride: int,
            dt: float, rng: np.random.Generator) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Sample ``truth`` every ``stride`` physics steps of ``dt`` s; returns (t_meas (m,), {channel: (m,)}).

    Noise, dropouts and the disconnected channels are drawn in a fixed channel order from
    ``rng``, so the same generator state gives the same bits.
    """
    n = next(iter(truth.values())).size
    idx = np.arange(0, n, stride)
    t_meas = dt * idx
    dts = stride * dt
    out = {}
    for ch in channels:
        if ch not in truth:
            raise ValueError(f"sensor channel {ch!r} is not produced by this run; available: {', '.join(truth)}")
        y = sensors.calibration.get(ch, 1.0) * truth[ch][idx]
        V = sensors.noise_intensity.get(ch, 0.0)
        noise = rng.standard_normal(idx.size)
        if V > 0:
            y = y + math.sqrt(V / dts) * noise
        drop = rng.uniform(0.0, 1.0, idx.size) < sensors.dropout_probability
        y = np.where(drop, np.nan, y)
        if ch in sensors.disconnected:
            y = np.full(idx.size, np.nan)
        out[ch] = y
    return t_meas, out


#: draws per call while a SensorStream moves a generator past another channel's draws (bounded memory)
_SKIP_BLOCK = 65536


def _skip(rng: np.random.Generator, kind: str, n: int) -> None:
    """Advance ``rng`` past ``n`` draws of ``kind`` ("normal" / "uniform"), in blocks: consecutive draws of a
    numpy Generator are the same bits as one draw of their total."""
    for k in range(0, n, _SKIP_BLOCK):
        m = min(_SKIP_BLOCK, n - k)
        rng.standard_normal(m) if kind == "normal" else rng.uniform(0.0, 1.0, m)


class SensorStream:
    """:func:`measure` of a record delivered in consecutive pieces, the same bits as one call on the whole.

    :func:`measure` draws, channel after channel, the record's noise and then its dropouts from one
    generator.  Here each channel has two generators, copies of ``rng`` moved to where that channel's
    noise and its dropout draws begin (``n_total`` samples each), and :meth:`take` draws the next piece
    from them.  ``sensors``, ``channels`` and ``rng`` as for :func:`measure`; ``n_total``: sensor samples
    of the whole record; ``dt`` (s): the sensor period.
    """

    def __init__(self, sensors: SensorConfig, *, channels: tuple[str, ...], n_total: int, dt: float,
                 rng: np.random.Generator):
        self.sensors, self.channels, self.dt = sensors, tuple(channels), float(dt)
        self.n_total, self.done = int(n_total), 0
        self._gens = []
        for _ in self.channels:
            g_noise = copy.deepcopy(rng)
            _skip(rng, "normal", self.n_total)
            g_drop = copy.deepcopy(rng)
            _skip(rng, "uniform", self.n_total)
            self._gens.append((g_noise, g_drop))

    def take(self, truth: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """{channel: (m,)} measurements of the next ``m`` sensor samples, ``truth`` {name: (m,)} at those instants."""
        m = next(iter(truth.values())).size
        if self.done + m > self.n_total:
            raise ValueError(f"SensorStream: {self.done} + {m} samples is more than the record's {self.n_total}")
        s = self.sensors
        out = {}
        for ch, (g_noise, g_drop) in zip(self.channels, self._gens):
            if ch not in truth:
                raise ValueError(f"sensor channel {ch!r} is not produced by this run; available: {', '.join(truth)}")
            y = s.calibration.get(ch, 1.0) * np.asarray(truth[ch], float)
            V = s.noise_intensity.get(ch, 0.0)
            noise = g_noise.standard_normal(m)
            if V > 0:
                y = y + math.sqrt(V / self.dt) * noise
            drop = g_drop.uniform(0.0, 1.0, m) < s.dropout_probability
            y = np.where(drop, np.nan, y)
            if ch in s.disconnected:
                y = np.full(m, np.nan)
            out[ch] = y
        self.done += m
        return out
