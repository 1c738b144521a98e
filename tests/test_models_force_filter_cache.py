"""The (heading, ωm) grid cache of the fitted force filters (shipcast.models.force_filter_cache).

References: the grid's nodes are defined arithmetically (φ = k·step, ωm = ref·ratio^k), so the quantisation is
checked against hand-computed nodes; a cached entry is checked bit for bit against a direct call of
:func:`shipcast.models.fitted_forces.fitted_forces` at the node (the module whose results must not change).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipcast.models.fit.fitted_forces import fitted_forces
from shipcast.models.cache.force_filter_cache import ForceFilterCache, ForceGrid
from shipcast.models.dd963.params import ModelParameterError

U_HP = 21.0 * 0.3048


def test_grid_nodes_hold_the_adaptive_lattice():
    g = ForceGrid()
    # adaptive-kf's default lattice: ωm = 0.3·1.05^j, |φ| = 7.5°·l: nodes (3l, 2j) of the 2.5° × √1.05 grid
    for j in (0, 5, 17, 34):
        for l in (1, 6, 12, 23):
            assert g.node(math.radians(7.5 * l), 0.3 * 1.05**j) == (3 * l, 2 * j)
    # nearest node: 0.72 rad/s lies between 0.3·√1.05^35 = 0.7016 and ^36 = 0.7189 → 36; 46.1° → 45° (46.1/2.5 = 18.4: node 18)
    assert g.node(math.radians(46.1), 0.72) == (18, 36)
    phi, wm = g.quantise(math.radians(46.1), 0.72)
    assert phi == pytest.approx(math.radians(45.0), abs=1e-15) and wm == pytest.approx(0.3 * 1.05**18, rel=1e-12)
    # the quantisation error is at most half a step in φ and half a ratio in ωm
    rng = np.random.default_rng(3)
    for phi0, wm0 in zip(rng.uniform(0, math.pi, 50), rng.uniform(0.3, 1.6, 50)):
        q_phi, q_wm = g.quantise(phi0, wm0)
        assert abs(q_phi - phi0) <= 0.5 * g.phi_step_rad + 1e-12
        assert abs(math.log(q_wm / wm0)) <= 0.5 * math.log(g.wm_ratio) + 1e-12


@pytest.mark.parametrize("kw, match", [({"phi_step_rad": 0.0}, r"force grid: phi_step_rad must be > 0, got 0\.0"),
                                       ({"wm_ratio": 1.0}, r"force grid: wm_ratio must be > 1, got 1\.0"),
                                       ({"wm_ref": float("nan")}, r"force grid: wm_ref must be finite, got nan")])
def test_grid_rejects_bad_parameters(kw, match):
    with pytest.raises(ModelParameterError, match=match):
        ForceGrid(**kw)


def test_node_rejects_bad_request():
    with pytest.raises(ModelParameterError, match=r"wm > 0 \(rad/s\), got heading 0.5, wm -1"):
        ForceGrid().node(0.5, -1.0)


def test_key_depends_on_node_speed_group_and_grid(tmp_path):
    a = ForceFilterCache("heave-pitch", speed=U_HP, root=tmp_path)
    assert a.key(0, 36) == ForceFilterCache("heave-pitch", speed=U_HP, root=tmp_path / "other").key(0, 36)
    others = {a.key(1, 36), a.key(0, 37), ForceFilterCache("heave-pitch", speed=U_HP + 0.1, root=False).key(0, 36),
              ForceFilterCache("sway-roll-yaw", speed=U_HP, root=False).key(0, 36),
              ForceFilterCache("heave-pitch", speed=U_HP, root=False, grid=ForceGrid(phi_step_rad=0.1)).key(0, 36)}
    assert a.key(0, 36) not in others and len(others) == 5


def test_get_fits_at_the_node_and_a_disk_hit_is_bit_identical(tmp_path, caplog):
    c = ForceFilterCache("heave-pitch", speed=U_HP, root=tmp_path)
    ff = c.get(math.radians(1.0), 0.72)  # quantised to (0°, 0.3·1.05^18)
    phi_n, wm_n = c.grid.point(0, 36)
    assert phi_n == 0.0 and wm_n == pytest.approx(0.3 * 1.05**18, rel=1e-12)
    ref = fitted_forces("heave-pitch", speed=U_HP, heading=phi_n, wm=wm_n)
    assert c.fits == 1 and c.hits_disk == 0
    assert np.array_equal(ff.A, ref.A) and np.array_equal(ff.b, ref.b)
    assert c.get(math.radians(-0.9), 0.721) is ff and c.hits_memory == 1  # the same node: memory
    d = ForceFilterCache("heave-pitch", speed=U_HP, root=tmp_path)
    hit = d.get(0.0, 0.72)
    assert d.fits == 0 and d.hits_disk == 1
    for name in ("A", "b"):
        assert np.array_equal(getattr(hit, name), getattr(ref, name))
    for dof in ref.dofs:
        assert np.array_equal(hit.rows[dof], ref.rows[dof]) and hit.slices[dof] == ref.slices[dof]
        assert np.array_equal(hit.fits[dof].poles, ref.fits[dof].poles)
    assert hit.band == ref.band and hit.summary() == ref.summary()
    w = np.linspace(0.3, 2.0, 7)
    assert np.array_equal(hit.transfer(w), ref.transfer(w))
    # a damaged entry is refitted (with a warning), never trusted
    path = tmp_path / f"{d.key(*d.grid.node(0.0, 0.72))}.npz"
    path.write_bytes(b"not an npz")
    e = ForceFilterCache("heave-pitch", speed=U_HP, root=tmp_path)
    assert np.array_equal(e.get(0.0, 0.72).A, ref.A) and e.fits == 1
    assert "unreadable" in caplog.text


def test_following_seas_are_not_covered():
    c = ForceFilterCache("heave-pitch", speed=U_HP, root=False)
    assert c.covers(math.radians(91.0), 0.72)  # its node is 90°: beam seas, a fit exists
    assert not c.covers(math.radians(135.0), 0.72)
    with pytest.raises(ModelParameterError, match="head to beam seas"):
        c.get(math.radians(135.0), 0.72)
