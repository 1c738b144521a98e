"""Database loaders for every common layout, and one-line errors for bad files in each.

One coarse Capytaine box (90 panels, 4 finite frequencies plus ω = 0 and ∞, 5 headings) is
solved once per module and written three ways:

* Capytaine's own NetCDF writer (``cpt.export_dataset``) -> ``load_capytaine``;
* that database -> ``write_mss_mat(layout="wamit")`` (an MSS file in the WAMIT-derived layout)
  -> ``load_mss_mat``;
* Capytaine's own WAMIT writer (``capytaine.io.wamit.export_to_wamit``: .1, .3, .hst) plus a
  .gdf and .frc (``export_wamit_set``) -> ``load_wamit``.

The .mat and the WAMIT set travel through independent code (Capytaine's nondimensionalising
writer and shipcast's dimensionalising reader against shipcast's NetCDF reader and .mat writer), so
their agreement checks the axes, headings, time convention, reference point and WAMIT scaling.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io as sio

cpt = pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
xr = pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")

from capytaine.io.wamit import _export_wamit_excitation_force, export_wamit_1  # noqa: E402

from shipcast.cli import main  # noqa: E402
from shipcast.conventions import ShipcastError  # noqa: E402
from shipcast.hydro import (UnusableVesselFile, VesselDataError, load_capytaine, load_database,  # noqa: E402
                            load_mss_mat, load_veres, load_wamit, write_mss_mat)
from shipcast.hydro.formats.capytaine_io import export_wamit_set  # noqa: E402
from shipcast.hydro.dd963 import VesselDataError as DD963Error  # noqa: E402
from shipcast.hydro.formats.mss import mss_struct  # noqa: E402
from shipcast.hydro.formats.wamit import write_wamit_frc, write_wamit_gdf  # noqa: E402
from shipcast.paths import model_file  # noqa: E402

RHO, G = 1025.0, 9.81
L, B_, T = 4.0, 2.0, 1.5
OMEGA = [0.0, 0.5, 0.9, 1.3, 1.7, np.inf]
CAPY_DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
# WAMIT files from Capytaine carry 7 significant digits ("%12.6e"): each entry is within 5e-7 of its own
# value.  B is B̄·ρ·ω·L^k with ω from the rounded period: two such roundings, <= 1e-6.  Hence rtol 1e-6.
RTOL = 1e-6


def _close(a, b, *, rtol=RTOL):
    """Assert |a − b| <= rtol·max(|b|, 1e-6 max|b|) elementwise and return the worst ratio |a − b| / max(|b|,
    1e-6 max|b|).  Entries below 1e-6 of the largest (those that vanish by symmetry, ~1e-16 of it, whose
    7 written digits are noise) are compared absolutely, at rtol·1e-6 of the largest."""
    a, b = np.asarray(a), np.asarray(b)
    rel = np.abs(a - b) / np.maximum(np.abs(b), 1e-6 * np.abs(b).max())
    assert np.all(rel <= rtol), f"{int((rel > rtol).sum())} entries differ; worst {rel.max():.3g}"
    return float(rel.max())


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """The solved dataset, its body, and the three files (see module doc)."""
    d = tmp_path_factory.mktemp("box")
    mesh = cpt.mesh_parallelepiped(size=(L, B_, 2.0), center=(0.0, 0.0, 1.0 - T), resolution=(6, 3, 3))
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=(0.2, 0.0, -0.9)).immersed_part()
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=RHO)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    grid = xr.Dataset(coords={"omega": OMEGA, "wave_direction": np.linspace(0.0, np.pi, 5),
                              "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [RHO], "g": [G]})
    ds = cpt.BEMSolver().fill_dataset(grid, body, progress_bar=False)
    ds.attrs.update(Lpp=L, B=B_, T=T)
    nc = d / "box.nc"
    cpt.export_dataset(nc, ds, format="netcdf")
    mat = write_mss_mat(load_capytaine(nc), d / "box_wamit.mat", layout="wamit")
    stem = export_wamit_set(ds, body, d / "wamit" / "box")  # Capytaine's export_to_wamit + .gdf + .frc
    panels = body.mesh.vertices[body.mesh.faces]  # (npan, 4, 3), WAMIT axes = Capytaine's (x fwd, y port, z up)
    M = body.inertia_matrix.sel(influenced_dof=CAPY_DOFS, radiating_dof=CAPY_DOFS).values
    return {"ds": ds, "body": body, "nc": nc, "mat": mat, "stem": stem, "panels": panels, "M": M, "dir": d}


# ----------------------------------------------------------------------------- the 1e-6 cross-check
def test_wamit_mat_and_wamit_set_of_one_body_agree(box):
    """A WAMIT-derived .mat and a WAMIT output set of the same Capytaine body: same A, B, C, A(0), A(∞),
    excitation to 1e-6 relative.  The .mat is about the CG; the WAMIT set about the WAMIT origin:
    compared there (the .mat moved back by −r_cg, an exact congruence)."""
    dm = load_database(box["mat"])
    dw = load_database(box["stem"].with_suffix(".1"))
    np.testing.assert_allclose(dw.r_cg, [0.2, 0.0, 0.9], rtol=1e-12)  # CG (0.2, 0, −0.9) z up -> z down
    dm0 = dm.at_point(-dw.r_cg, reference="WAMIT origin")
    np.testing.assert_allclose(dw.freqs, dm0.freqs, rtol=RTOL)
    np.testing.assert_allclose(dw.headings, dm0.headings, atol=1e-7)
    np.testing.assert_allclose(dw.mrb, dm0.mrb, rtol=1e-9, atol=1e-9 * dw.mass)  # the .frc has 11 digits
    # Capytaine 3.0's export_wamit_1 writes "PER I J" with I = radiating_dof and J = influenced_dof
    # (capytaine/io/wamit.py, export_wamit_1), the transpose of WAMIT's A_ij = ρ∬ n_i φ_j dS (I the force
    # mode); the coarse mesh's A is not symmetric (A15/A51 differ by ~0.4 %), so the files hold Aᵀ.
    tr = lambda X: np.swapaxes(X, -1, -2)  # noqa: E731
    assert np.abs(dm0.added_mass - tr(dm0.added_mass)).max() > 1e-4 * np.abs(dm0.added_mass).max()
    worst = {
        "A": _close(tr(dw.added_mass), dm0.added_mass), "B": _close(tr(dw.damping), dm0.damping),
        "A0": _close(tr(dw.added_mass_zero), dm0.added_mass_zero),
        "Ainf": _close(tr(dw.added_mass_inf), dm0.added_mass_inf),
        "C": _close(dw.restoring, dm0.restoring), "F": _close(dw.force_rao, dm0.force_rao),
    }
    assert max(worst.values()) <= RTOL, worst
    # and the .mat agrees with the NetCDF it came from (exact up to the CG move's round-off)
    dn = load_capytaine(box["nc"])
    _close(dm0.added_mass, dn.added_mass, rtol=1e-10)
    _close(dm0.force_rao, dn.force_rao, rtol=1e-10)


def test_wamit_length_scale(box, tmp_path):
    """ULEN = 2 m: the same body written by Capytaine with length_scale = 2 loads to the same A, B, F.
    (No .hst here: Capytaine's export_wamit_hst scales C33 by L³ where WAMIT's manual has L².)"""
    stem = tmp_path / "box2"
    export_wamit_1(box["ds"], f"{stem}.1", length_scale=2.0)
    _export_wamit_excitation_force(box["ds"], "excitation_force", f"{stem}.3", length_scale=2.0)
    write_wamit_gdf(f"{stem}.gdf", box["panels"], ulen=2.0, g=G)
    write_wamit_frc(f"{stem}.frc", rho=RHO, r_cg=box["body"].center_of_mass, mass_matrix=box["M"])
    d2, d1 = load_wamit(stem), load_wamit(box["stem"])
    assert d2.restoring is None and any("ULEN = 2 m" in n for n in d2.notes)
    _close(d2.added_mass, d1.added_mass, rtol=2e-6)  # two files each rounded to 7 digits
    _close(d2.damping, d1.damping, rtol=2e-6)
    _close(d2.force_rao, d1.force_rao, rtol=2e-6)


def test_wamit_set_particulars_and_limits(box):
    db = load_wamit(box["stem"].with_suffix(".hst"))  # any file of the set names it
    assert db.main == {"Lpp": pytest.approx(L), "B": pytest.approx(B_), "T": pytest.approx(T)}
    assert db.freqs.size == 4 and db.headings.size == 5 and db.added_mass_inf is not None
    # C33 = ρ g A_wp (waterplane 4 × 2 m), from the .hst (7 digits)
    np.testing.assert_allclose(db.restoring[0, 2, 2], RHO * G * L * B_, rtol=1e-6)
    # heading: WAMIT β_W = 90° (toward port) -> β = 270° (toward −y in b axes)
    np.testing.assert_allclose(np.degrees(db.headings), [0.0, 180.0, 225.0, 270.0, 315.0], atol=1e-6)


# ----------------------------------------------------------------------------- the WAMIT-derived .mat layout
def test_wamit_layout_mat_reads_limits_own_grids_and_optional_fields(box, tmp_path):
    v = mss_struct(load_capytaine(box["nc"]), layout="wamit")
    assert v["freqs"][0] == 0.0 and v["freqs"][-1] == 10.0 and np.ndim(v["velocities"]) == 0
    nw, nh = len(v["freqs"]) - 2, len(v["headings"])
    # a shorter motion-RAO grid (MSS drops the lowest frequencies) and mean drift on its own grid
    v["motionRAO"] = {"amp": v["forceRAO"]["amp"].copy(), "phase": v["forceRAO"]["phase"].copy(),
                      "w": v["forceRAO"]["w"][1:]}
    for k in range(6):
        v["motionRAO"]["amp"][k] = v["motionRAO"]["amp"][k][1:] * 1e-6
        v["motionRAO"]["phase"][k] = v["motionRAO"]["phase"][k][1:]
    amp = np.empty(3, dtype=object)
    for k in range(3):
        amp[k] = np.full((nw, nh, 10), 0.0)
        amp[k][:, :, 0] = k + 1.0
    v["driftfrc"] = {"amp": amp, "w": v["forceRAO"]["w"]}
    p = tmp_path / "w.mat"
    sio.savemat(str(p), {"vessel": v})
    db = load_mss_mat(p)
    assert db.freqs.size == nw - 1 and db.added_mass_zero is not None and db.added_mass_inf is not None
    assert db.viscous_damping is None and not any(k.startswith("roll.") for k in db.extras)
    assert db.extras["driftfrc.amp"].shape == (1, nh, nw, 3)
    np.testing.assert_array_equal(db.extras["driftfrc.amp"][0, 0, 0], [1.0, 2.0, 3.0])
    assert any("dropped" in n for n in db.notes) and any("ω = ∞" in n for n in db.notes)
    # A(∞) is the last slab of A, A(0) the first (about CO; the loader moved both to the CG)
    ref = load_capytaine(box["nc"])
    ref_cg = ref.at_point(ref.r_cg, reference="CG")
    np.testing.assert_allclose(db.added_mass_inf, ref_cg.added_mass_inf, rtol=1e-10, atol=1e-9 * ref.mass)
    np.testing.assert_allclose(db.force_rao, ref_cg.force_rao[:, :, 1:], rtol=1e-10, atol=1e-12)


def test_shipx_layout_round_trip(box, tmp_path):
    """Self-consistency (writer and reader are both shipcast's): write_mss_mat(layout='shipx') then
    load_mss_mat gives the database back, about the CG."""
    ref = load_capytaine(box["nc"])
    ref_cg = ref.at_point(ref.r_cg, reference="CG")
    db = load_mss_mat(write_mss_mat(ref, tmp_path / "s.mat", layout="shipx"))
    assert db.added_mass_inf is None  # the ShipX layout has no limits
    np.testing.assert_allclose(db.damping, ref_cg.damping, rtol=1e-10, atol=1e-9 * np.abs(ref.damping).max())
    np.testing.assert_allclose(db.force_rao, ref_cg.force_rao, rtol=1e-10, atol=1e-12)


def test_s175_is_shipx_layout_and_keeps_its_extras():
    db = load_mss_mat(model_file("s175", "s175.mat"))
    assert db.added_mass_zero is None and db.main["Lpp"] == 175.0
    assert db.extras["driftfrc.amp"].shape == (5, 36, 36, 6) and "roll.Bv44" in db.extras


# ----------------------------------------------------------------------------- bad files: MSS .mat
@pytest.fixture(scope="module")
def good_struct(box):
    return mss_struct(load_capytaine(box["nc"]), layout="wamit")


def _mat(tmp_path, v, name="bad.mat"):
    p = tmp_path / name
    sio.savemat(str(p), {"vessel": v})
    return p


def _copy(v):
    out = {}
    for k, x in v.items():
        if isinstance(x, dict):
            out[k] = {kk: (xx.copy() if hasattr(xx, "copy") else xx) for kk, xx in x.items()}
            for kk in ("amp", "phase"):
                if kk in out[k]:
                    out[k][kk] = np.array([np.array(a, dtype=float) for a in x[kk]] + [None], dtype=object)[:-1]
        else:
            out[k] = np.array(x, copy=True) if isinstance(x, np.ndarray) else x
    return out


@pytest.mark.parametrize("mutate, match", [
    (lambda v: v.pop("main"), r"bad\.mat: the vessel struct has no field 'main'"),
    (lambda v: v["main"].pop("Lpp"), r"bad\.mat: vessel.main has no field 'Lpp'"),
    (lambda v: v["main"].update(B=-3.0), r"bad\.mat: vessel.main.B must be a length > 0 m"),
    (lambda v: v.pop("MRB"), r"bad\.mat: the vessel struct has no field 'MRB'"),
    (lambda v: v.update(A=v["A"][:, :, :3]), r"bad\.mat: A has shape \(6, 6, 3, 1\), expected \(6, 6, 6\)"),
    (lambda v: v["forceRAO"].update(w=v["forceRAO"]["w"][:-1]), r"bad\.mat: forceRAO.amp\{1\} has shape \(4, 5, 1\)"),
    (lambda v: v["forceRAO"].update(w=v["forceRAO"]["w"] * 1.01),
     r"bad\.mat: forceRAO.w\[0\] = 0.505 rad/s is not one of the finite vessel.freqs .*inconsistent grids"),
    (lambda v: v["B"].__setitem__((2, 2, 3), np.nan), r"bad\.mat: B contains NaN/inf at index \(2, 2, 3, 0\)"),
    (lambda v: v["forceRAO"]["phase"][3].__setitem__((1, 1), np.nan), r"bad\.mat: forceRAO.phase\{4\} is NaN/inf at frequency index 1, heading index 1, speed index 0"),
    (lambda v: v.update(freqs=v["freqs"][[0, 2, 1, 3, 4, 5]]),
     r"bad\.mat: freqs must be strictly increasing .*freqs\[1\]"),
    (lambda v: v["forceRAO"].update(w=v["forceRAO"]["w"][::-1]), r"bad\.mat: forceRAO.w must be strictly increasing"),
    (lambda v: v["C"].__setitem__((2, 2, 4), 1.0), r"bad\.mat: C varies with frequency"),
    (lambda v: v.update(headings=np.degrees(v["headings"])), r"bad\.mat: headings must be in rad"),
])
def test_bad_mss_files(good_struct, tmp_path, mutate, match):
    v = _copy(good_struct)
    load_mss_mat(_mat(tmp_path, v, "good.mat"))  # the unmutated copy loads
    mutate(v)
    with pytest.raises(VesselDataError, match=match):
        load_mss_mat(_mat(tmp_path, v))


def test_mss_without_main_fails_at_load_not_in_a_scenario(good_struct, tmp_path):
    """Before: a .mat with no main passed `vessel info` and a scenario failed with KeyError 'Lpp'."""
    v = _copy(good_struct)
    del v["main"]
    with pytest.raises(ShipcastError, match="no field 'main'"):
        load_database(_mat(tmp_path, v))


# ----------------------------------------------------------------------------- bad files: WAMIT set
def _set(box, tmp_path, *, edit=None, drop=()):
    """A copy of the WAMIT set with one file edited (suffix -> text -> text) or dropped."""
    stem = tmp_path / "box"
    for suf in (".1", ".3", ".hst", ".gdf", ".frc"):
        if suf in drop:
            continue
        text = box["stem"].with_suffix(suf).read_text()
        if edit and suf in edit:
            text = edit[suf](text)
        stem.with_suffix(suf).write_text(text)
    return stem


def _line(text, k, new):
    lines = text.splitlines()
    lines[k] = new(lines[k])
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("edit, drop, err, match", [
    (None, (".frc",), VesselDataError, r"box: WAMIT set needs the force-control \(mass properties\) file box.frc"),
    (None, (".gdf",), VesselDataError, r"box: WAMIT set needs the geometry \(ULEN, GRAV\) file box.gdf"),
    (None, (".1",), FileNotFoundError, r"box.1 \(a WAMIT set needs its .1 file, or the box.out of its run\)"),
    ({".1": lambda t: _line(t, 40, lambda s: s.replace(s.split()[3], "nan"))}, (), VesselDataError,
     r"box.1: line 41 has NaN/inf"),
    ({".1": lambda t: _line(t, 40, lambda s: " ".join(s.split()[:3]))}, (), VesselDataError,
     r"box.1: line 41 has 3 columns, expected 4 or 5"),
    ({".1": lambda t: t + t.splitlines()[100] + "\n"}, (), VesselDataError, r"box.1: PER .* appears twice"),
    ({".1": lambda t: _line(t, 90, lambda s: " ".join([s.split()[0], "7"] + s.split()[2:]))}, (), VesselDataError,
     r"box.1: mode index 7"),
    ({".3": lambda t: t.replace(t.split()[0], "3.0")}, (), VesselDataError,
     r"box.3: frequencies\[\d\] = 2.0944 rad/s is not one of the box.1 frequencies .*inconsistent grids"),
    ({".3": lambda t: "\n".join(t.splitlines()[:-1]) + "\n"}, (), VesselDataError, r"box.3: no line for PER"),
    ({".gdf": lambda t: _line(t, 1, lambda s: "1.0 32.174")}, (), VesselDataError, r"box.gdf: GRAV must be gravity"),
    ({".gdf": lambda t: _line(t, 3, lambda s: "5")}, (), VesselDataError, r"box.gdf: NPAN = 5 needs 60"),
    ({".frc": lambda t: _line(t, 4, lambda s: "0")}, (), VesselDataError, r"box.frc: IMASS = 0"),
    ({".frc": lambda t: _line(t, 2, lambda s: "1.025")}, (), VesselDataError, r"box.frc: RHO must be a water density"),
])
def test_bad_wamit_sets(box, tmp_path, edit, drop, err, match):
    with pytest.raises(err, match=match):
        load_wamit(_set(box, tmp_path, edit=edit, drop=drop))


def test_wamit_frc_alternative_1(box, tmp_path):
    """VCG and radii of gyration about the body axes; mass ρ∇ passed in (no .out)."""
    stem = _set(box, tmp_path, drop=(".frc",))
    stem.with_suffix(".frc").write_text("alt 1\n1 0 1 0 0 0 0 0 0\n-0.4\n1.0 0.0 0.0\n0.0 1.4 0.0\n0.0 0.0 1.2\n0\n0\n")
    with pytest.raises(VesselDataError, match=r"box.frc: an alternative-1 .frc gives no mass; pass mass_kg="):
        load_wamit(stem)
    m = RHO * L * B_ * T
    db = load_wamit(stem, mass_kg=m)
    np.testing.assert_allclose(db.r_cg, [0.0, 0.0, 0.4])
    np.testing.assert_allclose(np.diag(db.mrb), m * np.array([1, 1, 1, 1.0, 1.4 ** 2, 1.2 ** 2]))
    np.testing.assert_allclose(db.mrb[0, 4], m * 0.4)  # eq (42): m z_g in b axes


# ----------------------------------------------------------------------------- bad files: Capytaine, VERES
def test_bad_capytaine_files(box, tmp_path):
    ds = xr.open_dataset(box["nc"]).load()
    bad = ds.copy(deep=True)
    bad["added_mass"][2, 2, 2] = np.nan
    p = tmp_path / "nan.nc"
    bad.to_netcdf(p)
    with pytest.raises(VesselDataError, match=r"nan.nc: added_mass contains NaN/inf at index \(1, 2, 2\)"):
        load_capytaine(p)
    p = tmp_path / "noam.nc"
    ds.drop_vars("added_mass").to_netcdf(p)
    with pytest.raises(VesselDataError, match=r"noam.nc: Capytaine dataset has no 'added_mass'"):
        load_capytaine(p)
    p = tmp_path / "junk.nc"
    p.write_text("not netcdf")
    with pytest.raises(VesselDataError, match=r"junk.nc: not a readable NetCDF dataset"):
        load_capytaine(p)
    p = tmp_path / "neg.nc"
    ds.assign_coords(omega=-ds.omega).to_netcdf(p)
    with pytest.raises(VesselDataError, match=r"neg.nc: omega must be >= 0 rad/s"):
        load_capytaine(p)


def _veres(freqs, heads=(0.0, 90.0)):
    """A one-speed VERES transfer-function file (layout: shipcast/hydro/veres.py)."""
    lines = ["TITLE"] + [""] * 5 + ["1025.0 9.81", "50.0 10.0 3.0", "1.0 4.0", f"1 {len(heads)} {len(freqs)} 6",
                                    "0.0 0.0 0.0 1.0 4.0"]
    for h in heads:
        lines.append(f"{h}")
        for w in freqs:
            lines += [f"{w}"] + [f"{d} {0.1 * d} {-0.05 * d}" for d in range(1, 7)]
    return "\n".join(lines) + "\n"


def test_bad_veres_sets(tmp_path):
    (tmp_path / "a.re1").write_text(_veres((0.3, 0.5, 0.7)))
    (tmp_path / "a.re8").write_text(_veres((0.3, 0.5, 0.8)))
    with pytest.raises(VesselDataError, match=r"a.re8: freqs differ from those of a.re1 \(inconsistent grids\)"):
        load_veres(re1=tmp_path / "a.re1", re8=tmp_path / "a.re8", mass_kg=1e6, radii_m=(4.0, 12.0, 12.0))
    re1 = model_file("s175", "s175.re1")
    p = tmp_path / "s175.re1"
    p.write_text(re1.read_text())
    with pytest.raises(VesselDataError, match=r"s175.re1: a raw VERES database needs s175.hyd beside it"):
        load_database(p)
    hyd = tmp_path / "s175.hyd"
    hyd.write_text("\n".join(ln for ln in model_file("s175", "s175.hyd").read_text().splitlines()
                             if not ln.strip().startswith("Roll radius")))
    with pytest.raises(VesselDataError, match=r"s175.hyd: no r44 found"):
        load_veres(re1=p, hyd=hyd)


def test_one_vessel_data_error_class():
    assert DD963Error is VesselDataError and issubclass(VesselDataError, ShipcastError)
    assert issubclass(UnusableVesselFile, VesselDataError)


# ----------------------------------------------------------------------------- unusable files, the CLI
def test_unusable_file_says_what_to_pass():
    hyd = model_file("s175", "s175.hyd")
    with pytest.raises(UnusableVesselFile, match=r"s175.hyd is a VERES data-check file .* pass \S*s175.mat"):
        load_database(hyd)


def test_vessel_info_on_bad_files_is_one_line_exit_2(good_struct, tmp_path, capsys):
    v = _copy(good_struct)
    del v["main"]
    for path, msg in ((_mat(tmp_path, v), "bad.mat: the vessel struct has no field 'main'"),
                      (model_file("s175", "s175.hyd"), "s175.mat")):
        assert main(["vessel", "info", str(path)]) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and len(cap.err.strip().splitlines()) == 1 and msg in cap.err
    assert main(["vessel", "info", str(model_file("s175", "s175.mat"))]) == 0
    capsys.readouterr()
