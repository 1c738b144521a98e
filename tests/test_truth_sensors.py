"""Deck-point kinematics of the truth (``truth.sensors.deck_point_signals``).

Both branches must give the point's *displacement from rest*, which is what the filter model's
deck outputs are (``models.deck_point_outputs``): the exact branch δ = ξ_o + (R − I) r, the
small-angle branch δ = ξ + θ × r.  They agree to first order in the angles: the difference is
O(|r| θ²).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from shipcast.truth.sensors import deck_point_signals

POINT = (-70.0, 5.0, 6.1)  # m: a flight deck aft, 20 ft above the waterplane


def _state(xi: np.ndarray):
    """qpos (n, 7) w-x-y-z of displacements ``xi`` (n, 6) with ZYX Euler angles (roll, pitch, yaw)."""
    q = Rotation.from_euler("ZYX", xi[:, [5, 4, 3]]).as_quat()  # x, y, z, w
    return np.column_stack([xi[:, :3], q[:, 3], q[:, :3]])


def test_rest_is_zero_displacement():
    xi = np.zeros((3, 6))
    out = deck_point_signals(point=POINT, xi=xi, vel=np.zeros((3, 6)), acc=np.zeros((3, 6)), qpos=_state(xi),
                             linear=False)
    np.testing.assert_array_equal(out["deck.vertical"], 0.0)
    np.testing.assert_array_equal(out["deck.lateral"], 0.0)


def test_exact_and_small_angle_branches_agree_to_first_order():
    rng = np.random.default_rng(4)
    for scale in (1e-2, 1e-3):
        xi = rng.normal(size=(200, 6)) * np.array([0.5, 0.5, 0.5, scale, scale, scale])
        vel = rng.normal(size=(200, 6)) * scale
        acc = rng.normal(size=(200, 6)) * scale
        kw = dict(point=POINT, xi=xi, vel=vel, acc=acc, qpos=_state(xi))
        ex, lin = deck_point_signals(linear=False, **kw), deck_point_signals(linear=True, **kw)
        bound = 3 * np.linalg.norm(POINT) * (3 * scale) ** 2  # |(R - I - [θ]x) r| <= |r| |θ|^2 (|θ| <= 3 scale)
        for name in ("deck.vertical", "deck.lateral"):
            d = np.abs(ex[name] - lin[name]).max()
            assert d < bound, (scale, name, d, bound)
            assert np.abs(lin[name]).max() > 20 * d  # and the motion itself is first order, far above it
