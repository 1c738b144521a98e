"""Vessel databases: S-175 loaders (MSS .mat, raw VERES), conventions, frames (eqs 28-40),
interpolation, and clear errors for bad files.

Expected numbers come from the shipped files (models/s175, from the MIT-licensed MSS) and from
the definitions in Fossen & Smogeli (2004) (eqs 13-14, 28-40).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io as sio

from shipcast.paths import model_file
from shipcast.hydro import (ExtrapolationError, VesselDatabase, VesselDataError, load_database, load_mss_mat,
                             load_veres, read_veres_tf)
from shipcast.hydro import frames

MAT = model_file("s175", "s175.mat")
RE1 = model_file("s175", "s175.re1")
RE8 = model_file("s175", "s175.re8")
HYD = model_file("s175", "s175.hyd")


@pytest.fixture(scope="module")
def db():
    return load_mss_mat(MAT)


@pytest.fixture(scope="module")
def veres():
    return load_veres(re1=RE1, re8=RE8, hyd=HYD)


# ----------------------------------------------------------------------------- S-175 content
def test_s175_axes_and_particulars(db):
    assert db.freqs.size == 36 and db.headings.size == 36 and db.velocities.size == 5
    assert db.added_mass.shape == (5, 36, 6, 6) and db.motion_rao.shape == (5, 36, 36, 6)
    np.testing.assert_allclose(db.mass, 24609.62e3, rtol=1e-6)  # .hyd: displacement 24609.62 t
    # about the CG: MRB = diag(m, m, m, m r44², m r55², m r66²) with the .hyd radii
    np.testing.assert_allclose(np.diag(db.mrb)[3:], db.mass * np.array([8.331, 42.0, 42.0]) ** 2, rtol=1e-6)
    assert np.abs(db.mrb - np.diag(np.diag(db.mrb))).max() < 1e-6 * db.mass
    # C44 = rho g nabla GM_T (.hyd: GMt = 0.996 m), to the 3 digits GMt is printed with
    np.testing.assert_allclose(db.restoring[0, 3, 3], db.rho * db.g * db.mass / db.rho * 0.996, rtol=1e-3)


def test_rao_last_dimension_is_speed_slots_then_zero_padding(db, veres):
    """The .mat RAO arrays have 10 slots for 5 velocities: slots 0-4 are the raw VERES speeds
    (equal to rounding), slots 5-9 are all zero (established from s175.re1/.re8)."""
    v = sio.loadmat(str(MAT), squeeze_me=True, struct_as_record=False)["vessel"]
    for cell in (v.motionRAO, v.forceRAO):
        for k in range(6):
            amp = np.asarray(cell.amp[k])
            assert amp.shape == (36, 36, 10)
            assert np.all(amp[:, :, 5:] == 0.0) and np.all(np.asarray(cell.phase[k])[:, :, 5:] == 0.0)
    ih = [int(np.argmin(np.abs(db.headings - h))) for h in veres.headings]
    for mine, raw in ((db.motion_rao, veres.motion_rao), (db.force_rao, veres.force_rao)):
        for iu in range(5):  # slot iu <-> VERES speed iu, never another order
            err = np.abs(mine[iu][ih] - raw[iu]).max() / np.abs(raw[iu]).max()
            assert err < 1e-12
            other = np.abs(mine[(iu + 1) % 5][ih] - raw[iu]).max() / np.abs(raw[iu]).max()
            assert other > 1e-3
    assert any("10 speed slots" in n for n in db.notes)


def test_veres_heading_convention(veres):
    """VERES beta_V -> beta = pi - beta_V: the long-wave surge/sway RAOs of a free ship are the
    water-particle motion -i cos(beta), -i sin(beta) (m/m), which holds only with that reading."""
    w0 = 0  # lowest frequency 0.105 rad/s: wavelength 5.6 km >> Lpp
    X = veres.motion_rao[0, :, w0, :]
    np.testing.assert_allclose(X[:, 0], -1j * np.cos(veres.headings), atol=0.05)
    np.testing.assert_allclose(X[:, 1], -1j * np.sin(veres.headings), atol=0.05)


def test_load_database_by_suffix(db):
    assert load_database(MAT).freqs.size == db.freqs.size
    assert load_database(RE1).motion_rao is not None
    with pytest.raises(ValueError, match="unknown vessel database type"):
        load_database(MAT.with_suffix(".xyz"))


# ----------------------------------------------------------------------------- frames
def test_data_frame_transforms():
    for T, diag in ((frames.T_VERES, [-1, 1, -1, -1, 1, -1]), (frames.T_SEAWAY, [1, -1, -1, 1, -1, -1])):
        np.testing.assert_array_equal(T @ T.T, np.eye(6))  # eq (34)
        np.testing.assert_array_equal(T, np.diag(diag))  # eqs (36), (40)
    with pytest.raises(ValueError, match="SO\\(3\\)"):
        frames.data_to_h_transform(np.diag([1.0, 1.0, -1.0]))
    # eq (37): CG 2 m aft and 1 m above O (VERES: lengths positive aft / up) -> r_g = (-2, 0, -1)
    np.testing.assert_allclose(frames.veres_cg_in_body(lco=0.0, vco=5.0, lcg=2.0, vcg=6.0), [-2.0, 0.0, -1.0])


def test_screw_transform_round_trip_and_mss_origin(db):
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 6))
    r = np.array([1.5, -0.3, 2.0])
    np.testing.assert_allclose(frames.matrix_to_point(frames.matrix_to_point(X, r), -r), X, atol=1e-12)
    np.testing.assert_allclose(frames.screw(r) @ frames.screw(-r), np.eye(6), atol=1e-15)
    # MRB moved back from the CG to MSS's CO reproduces the file's MRB (eq 42 coupling terms)
    v = sio.loadmat(str(MAT), squeeze_me=True, struct_as_record=False)["vessel"]
    r_g = np.array([-2.5474801, 0.0, 0.0])
    np.testing.assert_allclose(frames.matrix_to_point(db.mrb, -r_g), v.MRB, rtol=1e-6, atol=1e-6 * db.mass)
    # power is invariant: tau_P . nu_P = tau_O . nu_O
    tau, nu = rng.normal(size=6), rng.normal(size=6)
    Hn = frames.screw(r) @ nu
    np.testing.assert_allclose(frames.force_to_point(tau, r) @ Hn, tau @ nu, rtol=1e-12)


# ----------------------------------------------------------------------------- interpolation
def test_interpolation_exact_at_grid_and_linear_between(db):
    h = db.headings[9]
    X = db.rao("motion", omega=db.freqs[5:8], heading=h)
    np.testing.assert_allclose(X, db.motion_rao[0, 9, 5:8])
    wm = 0.5 * (db.freqs[5] + db.freqs[6])
    np.testing.assert_allclose(db.rao("motion", omega=[wm], heading=h)[0],
                               0.5 * (db.motion_rao[0, 9, 5] + db.motion_rao[0, 9, 6]))
    ap = db.rao("motion", omega=[wm], heading=h, method="amp-phase")[0]
    np.testing.assert_allclose(np.abs(ap), 0.5 * (np.abs(db.motion_rao[0, 9, 5]) + np.abs(db.motion_rao[0, 9, 6])))
    # heading 355 deg lies between 350 and 0 (periodic axis)
    mid = db.rao("force", omega=db.freqs[10:11], heading=np.radians(355.0))[0]
    np.testing.assert_allclose(mid, 0.5 * (db.force_rao[0, 35, 10] + db.force_rao[0, 0, 10]), rtol=1e-12)
    # speed halfway between two grid speeds
    u = 0.5 * (db.velocities[1] + db.velocities[2])
    np.testing.assert_allclose(db.matrices(omega=db.freqs[3:4], speed=u)["A"][0],
                               0.5 * (db.added_mass[1, 3] + db.added_mass[2, 3]))


def test_interpolation_never_extrapolates(db):
    with pytest.raises(ExtrapolationError, match="outside the database range"):
        db.rao("motion", omega=[0.05], heading=np.pi)
    with pytest.raises(ExtrapolationError, match="outside the database range"):
        db.matrices(omega=[4.0])
    with pytest.raises(ExtrapolationError, match="outside the database velocities"):
        db.matrices(omega=[0.5], speed=12.0)
    with pytest.raises(ValueError, match="method must be"):
        db.rao("motion", omega=[0.5], heading=0.0, method="spline")


# ----------------------------------------------------------------------------- bad files
def _vessel(nw=5, nh=4, nu=2, slots=None):
    """A small, consistent MSS-style vessel struct (dict of arrays and cells)."""
    rng = np.random.default_rng(0)
    slots = nu if slots is None else slots
    m = 1.0e6
    MRB = np.diag([m, m, m, m * 4.0, m * 25.0, m * 25.0])
    def mats():
        X = np.zeros((6, 6, nw, nu))
        for i in range(6):
            X[i, i] = 1e5 * (i + 1)
        return X
    def cell():
        amp = np.empty(6, dtype=object)
        ph = np.empty(6, dtype=object)
        for k in range(6):
            amp[k] = rng.uniform(0.1, 1.0, (nw, nh, slots))
            ph[k] = rng.uniform(-np.pi, np.pi, (nw, nh, slots))
            if slots > nu:
                amp[k][:, :, nu:] = 0.0
                ph[k][:, :, nu:] = 0.0
        return {"amp": amp, "phase": ph, "w": np.linspace(0.2, 2.0, nw)}
    return {"MRB": MRB, "A": mats(), "B": mats(), "C": mats(), "freqs": np.linspace(0.2, 2.0, nw),
            "headings": np.linspace(0, 2 * np.pi, nh, endpoint=False), "velocities": np.linspace(0, 5, nu),
            "forceRAO": cell(), "motionRAO": cell(), "main": {"Lpp": 50.0, "B": 10.0, "T": 3.0, "rho": 1025.0, "g": 9.81}}


def _write(tmp_path, v, name="v.mat"):
    p = tmp_path / name
    sio.savemat(str(p), {"vessel": v})
    return p


def test_synthetic_vessel_loads(tmp_path):
    db = load_mss_mat(_write(tmp_path, _vessel(slots=4)))
    assert db.motion_rao.shape == (2, 4, 5, 6)
    assert any("4 speed slots for 2 velocities" in n for n in db.notes)


def test_missing_field(tmp_path):
    v = _vessel()
    del v["MRB"]
    with pytest.raises(VesselDataError, match="no field 'MRB'"):
        load_mss_mat(_write(tmp_path, v))
    with pytest.raises(VesselDataError, match="no variable 'vessel'"):
        p = tmp_path / "other.mat"
        sio.savemat(str(p), {"ship": _vessel()})
        load_mss_mat(p)


def test_wrong_shapes(tmp_path):
    v = _vessel()
    v["A"] = v["A"][:, :, :3]
    with pytest.raises(VesselDataError, match=r"A has shape \(6, 6, 3, 2\), expected \(6, 6, 5\)"):
        load_mss_mat(_write(tmp_path, v))
    v = _vessel()
    v["motionRAO"]["amp"][2] = v["motionRAO"]["amp"][2][:, :3]
    v["motionRAO"]["phase"][2] = v["motionRAO"]["phase"][2][:, :3]
    with pytest.raises(VesselDataError, match=r"motionRAO.amp\{3\} has shape"):
        load_mss_mat(_write(tmp_path, v))
    v = _vessel(slots=4)
    v["forceRAO"]["amp"][0][:, :, 3] = 1.0  # an extra slot holding data: which speed would it be?
    with pytest.raises(VesselDataError, match="slots 2..3 are not empty"):
        load_mss_mat(_write(tmp_path, v))


def test_non_monotonic_frequencies(tmp_path):
    v = _vessel()
    v["freqs"] = v["freqs"][[0, 2, 1, 3, 4]]
    with pytest.raises(VesselDataError, match=r"freqs must be strictly increasing.*freqs\[1\]"):
        load_mss_mat(_write(tmp_path, v))


def test_nan_in_data(tmp_path):
    v = _vessel()
    v["B"][3, 3, 2, 1] = np.nan
    with pytest.raises(VesselDataError, match="B contains NaN"):
        load_mss_mat(_write(tmp_path, v))
    v = _vessel()
    v["motionRAO"]["phase"][4][1, 1, 0] = np.nan
    with pytest.raises(VesselDataError, match=r"motionRAO.phase\{5\} is NaN/inf at frequency index 1, heading index 1, speed index 0"):
        load_mss_mat(_write(tmp_path, v))


def test_degrees_and_not_a_mat_file(tmp_path):
    v = _vessel()
    v["headings"] = np.array([0.0, 90.0, 180.0, 270.0])
    with pytest.raises(VesselDataError, match="looks like degrees"):
        load_mss_mat(_write(tmp_path, v))
    p = tmp_path / "junk.mat"
    p.write_text("not a mat file")
    with pytest.raises(VesselDataError, match="not a readable MATLAB"):
        load_mss_mat(p)


def test_database_constructor_checks():
    good = dict(name="x", freqs=[0.2, 0.5], headings=[0.0], velocities=[0.0], mrb=np.eye(6) * 1e3, r_cg=np.zeros(3),
                rho=1025.0, g=9.81, reference="O")
    VesselDatabase(**good)
    with pytest.raises(VesselDataError, match="added_mass contains NaN/inf at index"):
        VesselDatabase(**good, added_mass=np.full((1, 2, 6, 6), np.nan))
    with pytest.raises(VesselDataError, match=r"force_rao has shape \(1, 1, 3, 6\), expected \(1, 1, 2, 6\)"):
        VesselDatabase(**good, force_rao=np.zeros((1, 1, 3, 6)))
    with pytest.raises(VesselDataError, match="rho must be a water density"):
        VesselDatabase(**{**good, "rho": 1.025})


def _veres_text(freqs=(0.3, 0.5, 0.7), heads=(0.0, 90.0), nv=1, dof_order=(1, 2, 3, 4, 5, 6)):
    lines = ["TITLE"] + [""] * 5 + ["1025.0 9.81", "50.0 10.0 3.0", "1.0 4.0", f"{nv} {len(heads)} {len(freqs)} 6"]
    for iv in range(nv):
        lines.append(f"{2.0 * iv} 0.0 0.0 1.0 4.0")
        for h in heads:
            lines.append(f"{h}")
            for w in freqs:
                lines.append(f"{w}")
                for d in dof_order:
                    lines.append(f"{d} {0.1 * d} {-0.05 * d}")
    return "\n".join(lines) + "\n"


def test_veres_bad_files(tmp_path):
    p = tmp_path / "a.re1"
    p.write_text(_veres_text())
    tf = read_veres_tf(p)
    assert tf.values.shape == (1, 2, 3, 6)
    p.write_text(_veres_text(freqs=(0.3, 0.7, 0.5)))
    with pytest.raises(VesselDataError, match="frequencies .* not strictly increasing"):
        read_veres_tf(p)
    p.write_text(_veres_text(dof_order=(1, 2, 3, 5, 4, 6)))
    with pytest.raises(VesselDataError, match="DOF indices .* misaligned"):
        read_veres_tf(p)
    p.write_text(_veres_text()[:-40])
    with pytest.raises(VesselDataError, match="file ended early"):
        read_veres_tf(p)
    p.write_text(_veres_text().replace("0.2 -0.1", "nan -0.1", 1))
    with pytest.raises(VesselDataError, match="NaN"):
        read_veres_tf(p)
