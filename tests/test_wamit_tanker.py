"""The MSS tanker's WAMIT set (``tests/data/wamit/tanker``): the numbers its ``tanker.out`` prints, the files
written from them, and what the reader makes of its ``.frc``.

Independent references: WAMIT's own printed RAOs (``tanker.4``, from the same ``.out``), which WAMIT solved from
the same added mass, damping, restoring, exciting forces, mass matrix and external damping: the frequency-domain
solve of the transcribed set must give them back, within what the whole-degree phases the ``.out`` prints
allow.  And the printed wavenumbers, kL = ω²L/g, against the printed periods.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.hydro import VesselDataError, frames, load_wamit
from shipcast.hydro.formats.wamit import _read_frc
from shipcast.hydro.frequency_domain import solve_with
from shipcast.hydro.irregular import repaired_or_refused

from bem_helpers import vessel_run_scenario

TANKER = Path(__file__).parent / "data" / "wamit" / "tanker"
#: tanker.out's header: "Gravity: 9.80665  Length scale: 1.00000", "Tanker Lpp = 246 m, B = 46 m, T = 10 m"
KW = dict(ulen=1.0, g=9.80665, lpp=246.0, beam=46.0, draught=10.0)
HEADINGS_W = (90.0, 130.0, 140.0, 180.0)
AB_ORDER = [(1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (2, 6), (3, 1), (3, 3), (3, 5), (4, 2), (4, 4), (4, 6), (5, 1),
            (5, 3), (5, 5), (6, 2), (6, 4), (6, 6)]


def _build_set():
    spec = importlib.util.spec_from_file_location("tanker_build_set", TANKER / "build_set.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tanker():
    return load_wamit(TANKER / "tanker.1", **KW)


def test_the_set_is_what_build_set_makes_of_the_extract():
    mod = _build_set()
    want = mod.files((TANKER / "tanker_out_extract.txt").read_text())
    assert sorted(want) == ["tanker.1", "tanker.3", "tanker.4"]
    for name, text in want.items():
        assert (TANKER / name).read_text() == text, name
    assert mod.main(["--check"]) == 0


def test_the_copied_inputs_are_the_stored_files():
    """Sizes as the stored repository gives them (tanker.hst with CRLF, as fpso.hst)."""
    assert (TANKER / "tanker.frc").stat().st_size == 757
    assert (TANKER / "tanker.hst").stat().st_size == 1044
    assert (TANKER / "tanker.hst").read_bytes().count(b"\r\n") == 36
    assert (TANKER / "tanker.pot").stat().st_size == 529


def test_the_extract_is_whole_and_its_wavenumbers_are_its_periods():
    blocks, diff, rao = _build_set().parse((TANKER / "tanker_out_extract.txt").read_text())
    assert [b[0] for b in blocks[:2]] == ["-1", "0"]  # ω = 0, ω = ∞: added mass only
    for per, rows in blocks:
        assert [(i, j) for i, j, *_ in rows] == AB_ORDER, per
        assert all((b is None) == (float(per) <= 0) for *_, b in rows), per
    pot = (TANKER / "tanker.pot").read_text().splitlines()[8].split()
    finite = [float(p) for p in pot[2:]]
    assert [float(b[0]) for b in blocks[2:]] == finite[:58]  # the .out holds the first 58 of the .pot's 60
    for table in (diff, rao):
        assert sorted(table) == sorted((per, int(h), i) for per, _ in blocks[2:] for h in HEADINGS_W for i in range(1, 7))
        assert all(-180 <= pha <= 180 for _, pha in table.values())
    # the header's kL, printed to 7 digits, against ω²L/g (L = 1 m) from the period printed beside it
    text = (TANKER / "tanker_out_extract.txt").read_text().splitlines()
    for line in (ln.split() for ln in text if ln.startswith("period ") and len(ln.split()) == 3):
        w = 2 * math.pi / float(line[1])
        assert float(line[2]) == pytest.approx(w * w / KW["g"], rel=1e-6), line


def test_the_reader_completes_the_frc_mass_matrix_from_its_cg(tanker, caplog):
    raw = _read_frc(TANKER / "tanker.frc")["mass"]
    m, xg = raw[0, 0], 3.93
    assert raw[1, 5] == raw[5, 1] == 0.0 and raw[2, 4] == pytest.approx(-m * xg)  # the file's omission
    M = frames.rotate_matrix(frames.T_SEAWAY, tanker.mrb)  # back to WAMIT axes
    assert M[1, 5] == pytest.approx(m * xg) and M[5, 1] == pytest.approx(m * xg)
    fixed = np.zeros((6, 6), bool)
    fixed[1, 5] = fixed[5, 1] = True
    np.testing.assert_allclose(M[~fixed], raw[~fixed], rtol=1e-12)  # everything else as given
    assert any("M_26, M_62 at 0" in n for n in tanker.notes)
    with caplog.at_level(logging.WARNING, logger="shipcast.hydro.formats.wamit"):
        load_wamit(TANKER / "tanker.1", **KW)
    assert [r.getMessage().split(":")[0] for r in caplog.records] == ["tanker.frc"]


def test_the_truths_hull_is_the_nearest_body_to_the_frcs_inertia(tanker, caplog):
    """tanker.frc's yaw moment about the CG exceeds the sum of the roll and pitch moments by 1.0 %, which no body
    has and MuJoCo refuses: the MuJoCo hull gets it lowered to the sum (with a warning), roll and pitch kept."""
    from shipcast.truth.hull import rigid_body_parameters

    S = frames.skew(tanker.r_cg)
    lam0 = np.linalg.eigvalsh(tanker.mrb[3:, 3:] + tanker.mass * S @ S)
    assert lam0[2] / (lam0[0] + lam0[1]) == pytest.approx(1.0100, abs=1e-4)
    with caplog.at_level(logging.WARNING, logger="shipcast.truth.hull"):
        m, c, Ig = rigid_body_parameters(np.array(tanker.mrb))
    assert any("exceeds the sum of the other two" in r.getMessage() for r in caplog.records)
    lam = np.linalg.eigvalsh(Ig)
    assert m == pytest.approx(tanker.mass) and np.allclose(c, tanker.r_cg)
    np.testing.assert_allclose(lam[:2], lam0[:2], rtol=1e-9)
    assert lam[2] < lam[0] + lam[1] and lam[2] == pytest.approx(lam0[0] + lam0[1], rel=2e-6)


def test_a_frc_mass_matrix_that_disagrees_with_its_cg_is_one_named_line(tmp_path):
    for name in ("tanker.1", "tanker.3", "tanker.hst"):
        (tmp_path / name).write_bytes((TANKER / name).read_bytes())
    lines = (TANKER / "tanker.frc").read_text().splitlines()
    lines[5] = "94620210.00 0.00 0.00 0.00 200000000.00   0.00"  # M_15 = 2e8 where m z_g is 2.3655e8
    (tmp_path / "tanker.frc").write_text("\n".join(lines))
    with pytest.raises(VesselDataError, match=r"^tanker\.frc: mass matrix entry M_15 = 2e\+08 disagrees") as e:
        load_wamit(tmp_path / "tanker.1", **KW)
    assert "\n" not in str(e.value)


def test_the_transcribed_set_solves_to_wamits_printed_raos(tanker):
    """WAMIT's RAOs, with its own (uncompleted) mass matrix and the .frc's external damping, from the transcribed
    A, B, C and forces.  Each printed phase is rounded to a whole degree (±0.5° is ±0.87 % of the complex value),
    on the forces and on the RAOs: 1.75 % together, plus what the coupled DOFs' force roundings add through the
    solve: 3 % where the RAO is at least 20 % of its largest, on the DOFs a heading excites (its largest RAO there
    at least 10 % of the DOF's largest over the headings; surge in beam seas is 4 % of it)."""
    fr = _read_frc(TANKER / "tanker.frc")
    T = frames.T_SEAWAY
    M = frames.rotate_matrix(T, fr["mass"])  # as WAMIT solved it
    Bv = frames.rotate_matrix(T, fr["damping"])
    rows = np.loadtxt(TANKER / "tanker.4")
    w = tanker.freqs
    sign = np.diag(T)
    per_heading = {}
    for bw in HEADINGS_W:
        r = rows[rows[:, 1] == bw]
        X4 = np.zeros((w.size, 6), complex)
        X4[np.searchsorted(w, 2 * np.pi / r[:, 0]), r[:, 2].astype(int) - 1] = r[:, 5] + 1j * r[:, 6]
        ih = int(np.argmin(np.abs(tanker.headings - np.mod(-np.radians(bw), 2 * np.pi))))
        ours = solve_with(omega=w, M=M, A=tanker.added_mass[0], B=tanker.damping[0] + Bv[None], C=tanker.restoring[0],
                          F=tanker.force_rao[0, ih]) * sign  # back to WAMIT axes
        per_heading[bw] = (X4, ours)
    top = np.max([np.abs(X4).max(axis=0) for X4, _ in per_heading.values()], axis=0)
    checked = 0
    for bw, (X4, ours) in per_heading.items():
        for k in range(6):
            if np.abs(X4[:, k]).max() < 0.1 * top[k]:
                continue
            sel = np.abs(X4[:, k]) >= 0.2 * np.abs(X4[:, k]).max()
            rel = np.abs(ours[sel, k] - X4[sel, k]) / np.abs(X4[sel, k])
            assert rel.max() < 0.03, (bw, k + 1, float(rel.max()))
            assert np.median(rel) < 0.0175, (bw, k + 1)
            checked += int(sel.sum())
    assert checked > 300


def test_the_irregular_frequencies_lie_above_the_waves_and_are_cut(tanker):
    db, rep = repaired_or_refused(tanker)
    assert rep.method == "cut" and min(rep.removed_rad_s) > 3.6
    assert db.freqs.max() == pytest.approx(2 * np.pi / 1.85, rel=1e-12)  # the shortest period kept, 1.85 s
    assert {f.entry for f in rep.findings} >= {"B_33", "B_44", "B_55"}


# ------------------------------------------------------------------ end to end (slow)
@pytest.mark.slow
def test_tanker_time_domain_matches_frequency_domain_within_the_gate(tanker):
    """``vessel validate``'s bound (3 %, 3°) in heave, roll and pitch at head, bow-quartering and beam seas
    (β 180, 225, 270: WAMIT's 180, 135, 90) on the repaired set.  Beam-sea pitch, made mostly by heave through
    A_35, missed it (3.9 % at 0.47 rad/s) with the truth's radiation fit at its first tolerance; the truth fit
    is tightened where its linear motions miss the frequency-domain solve (``fit_truth_radiation``)."""
    from shipcast.cli.data.vessel import validate
    from shipcast.truth.database.cummins import CumminsModel, TRUTH_RESPONSE_TOL, truth_response_miss

    db, _ = repaired_or_refused(tanker)
    model = CumminsModel.from_database(db)
    amp, pha = truth_response_miss(db, model.radiation, Bv=model.Bv)
    assert amp <= TRUTH_RESPONSE_TOL[0] and pha <= TRUTH_RESPONSE_TOL[1]
    res = validate(db, headings_deg=(180.0, 225.0, 270.0), dofs=("heave", "roll", "pitch"), model=model)
    for d in ("heave", "roll", "pitch"):
        for h, e in res["dof"][d]["heading_deg"].items():
            if e["excited"]:
                assert e["td_vs_fd_amp_rel_err"] <= 0.03 and e["td_vs_fd_phase_err_deg"] <= 3.0, (d, h, e)
    assert res["dof"]["pitch"]["heading_deg"]["270"]["excited"] and res["dof"]["roll"]["heading_deg"]["270"]["excited"]


@pytest.mark.slow
@pytest.mark.parametrize("group,heading_deg", [("heave-pitch", -45.0), ("sway-roll-yaw", -90.0)])
def test_tanker_runs_end_to_end_with_a_consistent_filter(tmp_path, monkeypatch, group, heading_deg):
    """``shipcast run`` on ``tanker.toml``, 1800 s of a JONSWAP sea (Hs 3.5 m, Tp 11 s) at zero speed: every
    estimation error/σ within the issue's [0.8, 1.25].  Over the 1600 s scored, with the motions correlated over
    ~10 s, the ratio's sampling error is about 1/√(2·160) ≈ 6 %, so the band is ~4 of them either side of 1."""
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "cache"))
    # the vessel benches' sensors (bench/database_vessels_end_to_end.py): (0.03 m)^2 and (0.03 deg)^2 per 0.1 s
    noise = ('heave = "1e-3m^2", pitch = "3e-7rad^2"' if group == "heave-pitch"
             else 'sway = "1e-3m^2", roll = "3e-7rad^2", yaw = "3e-7rad^2"')
    scn = vessel_run_scenario(tmp_path / f"tanker_{group}.toml", TANKER / "tanker.toml", group=group,
                                   heading_deg=heading_deg, seed=175, noise=noise, duration_s=1800.0, skip_s=200.0)
    assert main(["run", str(scn), "--out", str(tmp_path / "out"), "--no-figures"]) in (0, None)
    est = json.loads((tmp_path / "out" / "summary.json").read_text())["scores"]["estimation"]
    assert set(est) == ({"heave", "pitch"} if group == "heave-pitch" else {"sway", "roll", "yaw"})
    for dof, e in est.items():
        assert 0.8 <= e["ratio"] <= 1.25, (dof, e["ratio"])


def test_vessel_info_plots_a_wamit_sets_own_headings(tanker):
    """A WAMIT set's headings lie on β 180-360° (β = 360° - β_W): the RAO figure draws them, not only head seas."""
    from shipcast.viz.vessel_figs import _rao_headings

    np.testing.assert_allclose(np.degrees(_rao_headings(tanker)), [180.0, 220.0, 230.0, 270.0])


# ------------------------------------------------------------------ a run's .out read in place of its .1 (and .3, .hst)
#: tanker.out's header lines the reader uses, as it prints them
OUT_HEADER = """ Gravity:     9.80665                Length scale:        1.00000
 Water depth:        infinite       Water density:     1025.00000
 XBODY =    0.0000 YBODY =    0.0000 ZBODY =    0.0000 PHIBODY =   0.0
 Volumes (VOLX,VOLY,VOLZ):           92309.5      92313.2      92314.5
 Center of Buoyancy (Xb,Yb,Zb):     3.925910     0.000000    -4.815541
 Hydrostatic and gravitational restoring coefficients:
 C(3,3),C(3,4),C(3,5):   10222.       0.0000       31916.
 C(4,4),C(4,5),C(4,6):               0.92149E+06   0.0000       374.61
        C(5,5),C(5,6):                            0.43472E+08   0.0000
 Center of Gravity  (Xg,Yg,Zg):     3.930000     0.000000     2.500000
"""


def write_out(path: Path) -> Path:
    """The extract's numbers in the layout tanker.out prints them (its section titles, column formats I6 I6 E15.6
    E15.6 for A and B, I6 E15.6 I15 for forces, I6 E15.5 I15 for RAOs), with a drift-force table after each
    block's RAOs as the .out has (rows of the same shape, which the reader must not take for forces)."""
    blocks, diff, rao = _build_set().parse((TANKER / "tanker_out_extract.txt").read_text())
    bar = " " + "*" * 72
    out = [OUT_HEADER]
    for per, rows in blocks:
        p = float(per)
        head = (" Wave period = infinite" + " " * 33 + "Wavenumber = zero" if p < 0 else
                " Wave period = zero" + " " * 33 + "Wavenumber = infinite" if p == 0 else
                f" Wave period (sec) = {p:13.6E}        Wavenumber (kL) = {(2 * math.pi / p) ** 2 / KW['g']:13.6E}")
        out += [bar, "", head, " " + "-" * 72, "", ""]
        if p <= 0:
            out += ["    ADDED-MASS COEFFICIENTS", "     I     J         A(I,J)", ""]
            out += [f"{i:6d}{j:6d}{float(a):15.6E}" for i, j, a, _ in rows]
            continue
        out += ["    ADDED-MASS AND DAMPING COEFFICIENTS", "     I     J         A(I,J)         B(I,J)", ""]
        out += [f"{i:6d}{j:6d}{float(a):15.6E}{float(b):15.6E}" for i, j, a, b in rows]
        for title, table, fmt in (("DIFFRACTION EXCITING FORCES AND MOMENTS", diff, "15.6E"),
                                  ("RESPONSE AMPLITUDE OPERATORS", rao, "15.5E")):
            out += ["", "", "", "", f"    {title}", ""]
            for h in HEADINGS_W:
                out += [f"  Wave Heading (deg) : {h:6.0f}", "", "     I     Mod          Pha", ""]
                for i in range(1, 7):
                    mod, pha = table[(per, int(h), i)]
                    out.append(f"{i:6d}{float(mod):{fmt}}{pha:15d}")
                out += ["", ""]
        out += ["", " SURGE, SWAY, HEAVE, ROLL, PITCH & YAW DRIFT FORCES (Pressure Integration)", "",
                "  Wave Heading (deg) :     90        90", "",
                "     I      Mod[F(I)]    Pha[F(I)]      Mod[F(I)]    Pha[F(I)]", ""]
        out += [f"{i:6d}{1.0e3 * i:15.5E}{180:13d}" for i in range(1, 4)] + [""]
    path.write_text("\n".join(out) + "\n")
    return path


def test_a_run_with_only_its_out_and_frc_loads_as_its_wamit_files(tanker, tmp_path):
    """A run that left no .1, .3 or .hst, only its .out (and the .frc it was given): the reader takes the added
    mass and damping, the diffraction forces and the restoring from the .out.  The same numbers as the .1/.3/.hst
    written from them: A, B exactly; the forces to the .3's 7 printed digits (its RE, IM from the same MOD and
    whole-degree PHA); C to the 5 digits the .out's header prints against the .hst's 7."""
    (tmp_path / "tanker.frc").write_bytes((TANKER / "tanker.frc").read_bytes())
    db = load_wamit(write_out(tmp_path / "tanker.out"), lpp=246.0, beam=46.0, draught=10.0)  # ULEN, g from the .out
    np.testing.assert_allclose(db.freqs, tanker.freqs, rtol=1e-12)
    np.testing.assert_array_equal(db.headings, tanker.headings)
    np.testing.assert_allclose(db.added_mass, tanker.added_mass, rtol=1e-12, atol=1e-12 * np.abs(tanker.added_mass).max())
    np.testing.assert_allclose(db.damping, tanker.damping, rtol=1e-12, atol=1e-12 * np.abs(tanker.damping).max())
    np.testing.assert_allclose(db.added_mass_inf, tanker.added_mass_inf, rtol=1e-12)
    np.testing.assert_allclose(db.added_mass_zero, tanker.added_mass_zero, rtol=1e-12)
    F, F0 = db.force_rao, tanker.force_rao
    assert np.abs(F - F0).max() <= 1e-6 * np.abs(F0).max()
    sig = np.abs(F0) > 1e-3 * np.abs(F0).max()
    assert (np.abs(F - F0)[sig] / np.abs(F0)[sig]).max() < 1e-6
    C, C0 = db.restoring[0], tanker.restoring[0]
    big = np.abs(C0) > 1e-6 * np.abs(C0).max()
    np.testing.assert_allclose(C[big], C0[big], rtol=5e-5)  # 5 digits against 7
    assert not np.any(C[~big])
    assert any("added mass and damping from tanker.out" in n and "phases in whole degrees" in n for n in db.notes)
    assert any("restoring from the tanker.out header" in n for n in db.notes)


def test_an_out_beside_a_3_takes_the_forces_from_the_3(tanker, tmp_path):
    for name in ("tanker.frc", "tanker.3", "tanker.hst"):
        (tmp_path / name).write_bytes((TANKER / name).read_bytes())
    db = load_wamit(write_out(tmp_path / "tanker.out"), lpp=246.0, beam=46.0, draught=10.0)
    np.testing.assert_array_equal(db.force_rao, tanker.force_rao)
    np.testing.assert_array_equal(db.restoring, tanker.restoring)
    assert any(n.startswith("exciting forces from tanker.3") for n in db.notes)


def test_an_out_without_the_radiation_tables_is_one_named_line(tmp_path):
    (tmp_path / "tanker.frc").write_bytes((TANKER / "tanker.frc").read_bytes())
    (tmp_path / "tanker.out").write_text(OUT_HEADER)
    with pytest.raises(VesselDataError, match=r"^tanker\.out: no 'ADDED-MASS AND DAMPING COEFFICIENTS' table") as e:
        load_wamit(tmp_path / "tanker.out", lpp=246.0, beam=46.0, draught=10.0)
    assert "\n" not in str(e.value)
