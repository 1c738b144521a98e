"""The MSS toolbox's WAMIT runs of an FPSO and a semi-submersible, read by ``load_wamit`` as the files come.

The files (``tests/data/wamit/fpso/``, MIT licence, see the README there) are WAMIT 6.3 output of a
200 x 44 x 12 m FPSO whose geometry was a subroutine (IGDEF = -11): the set has no low-order ``.gdf``,
and its ``.frc`` is alternative 1 (VCG and radii of gyration, no mass).  The scales and the volume are
the run's ``.out`` header (not shipped: 1.2 MB): "Gravity: 9.81000  Length scale: 1.00000" and
"Volumes (VOLX,VOLY,VOLZ): 97960.9 97961.0 97960.8".  Its exciting forces (``fpso.3.gz``, four headings
of ``fpso.3``) are tested in ``tests/test_wamit_fpso.py``.

Independent references: the numbers printed in the files themselves (the reader must return them scaled
by ρ L^k, ρ g L^k, with WAMIT's axes turned into shipcast's), the negative sway damping the issue tracker
reported for this file (B_22 < 0 at 3.16, 3.65, 5.37, 5.98 rad/s, i.e. the periods 1.99, 1.72, 1.17,
1.05 s of ``fpso.1``), and the closed-form Bretschneider tail for the wave energy above a cut.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shipcast.cli import main
from shipcast.hydro import VesselDataError, load_wamit
from shipcast.hydro.irregular import repaired_or_refused
from shipcast.hydro.radiation import check_damping
from shipcast.sea.spectra import bretschneider, jonswap

from bem_helpers import vessel_run_scenario

FPSO = Path(__file__).parent / "data" / "wamit" / "fpso"
RHO = 1025.0
VOLUME_M3 = 97960.9  # fpso.out, VOLX
#: characters of each file as stored at cybergalactic/MSS HYDRO/vessels_wamit/fpso_wamitData (.1, .frc, .pot)
#: and HYDRO/vessels_wamit/fpso (.hst): the copies must be byte-exact
SIZES = {"fpso.1": 59976, "fpso.hst": 1044, "fpso.frc": 120, "fpso.pot": 539}


def _load(**kw):
    args = dict(ulen=1.0, g=9.81, rho=RHO, mass_kg=RHO * VOLUME_M3, lpp=200.0, beam=44.0, draught=12.0)
    args.update(kw)
    return load_wamit(FPSO / "fpso.1", **args)


@pytest.fixture(scope="module")
def fpso():
    return _load()


def test_the_copies_are_exact():
    for name, n in SIZES.items():
        assert (FPSO / name).stat().st_size == n, name
    assert (FPSO / "fpso.1").read_bytes().count(b"\r\n") == 1080  # 36 limit rows + 58 periods x 18 entries


def test_without_gdf_or_out_the_reader_names_what_it_needs(tmp_path):
    with pytest.raises(VesselDataError, match=r"fpso: WAMIT set needs the geometry \(ULEN, GRAV\) file fpso.gdf, or its fpso.out, or ulen= "):
        load_wamit(FPSO / "fpso.1", mass_kg=RHO * VOLUME_M3)
    with pytest.raises(VesselDataError, match=r"fpso: no low-order \.gdf .* pass lpp= \(m\), beam= \(m\)"):
        load_wamit(FPSO / "fpso.1", ulen=1.0, g=9.81, mass_kg=RHO * VOLUME_M3, draught=12.0)
    with pytest.raises(VesselDataError, match=r"g must be gravity in m/s\^2, got 981"):
        _load(g=981.0)


def test_cli_info_refuses_the_set_with_one_line(capsys):
    assert main(["vessel", "info", str(FPSO / "fpso.1")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "ulen=" in err and "fpso" in err


def test_values_are_the_files_scaled_and_turned(fpso):
    """ULEN = 1, so A = ρ Ā, B = ρ ω B̄, C = ρ g C̄; WAMIT (x fwd, y port, z up) -> b axes flips 2, 3, 5, 6."""
    w = fpso.freqs
    assert w.size == 58
    np.testing.assert_allclose([w[0], w[-1]], [2 * np.pi / 163.88, 2 * np.pi / 1.05], rtol=1e-12)
    k = int(np.argmin(np.abs(w - 2 * np.pi / 10.44)))  # fpso.1, PER 10.44 s
    A, B = fpso.added_mass[0, k], fpso.damping[0, k]
    np.testing.assert_allclose(A[2, 2], RHO * 1.260115e5, rtol=1e-12)
    np.testing.assert_allclose(B[2, 2], RHO * w[k] * 5.857968e4, rtol=1e-12)
    np.testing.assert_allclose(A[1, 3], -RHO * 1.005603e5, rtol=1e-12)  # sway-roll: y flips, roll does not
    np.testing.assert_allclose(A[2, 4], RHO * -3.600823e4, rtol=1e-12)  # heave-pitch: both flip
    np.testing.assert_allclose(fpso.added_mass_inf[0, 2, 2], RHO * 1.686129e5, rtol=1e-12)  # PER 0
    np.testing.assert_allclose(fpso.added_mass_zero[0, 3, 3], RHO * 9.409480e6, rtol=1e-12)  # PER -1
    C = fpso.restoring[0]
    np.testing.assert_allclose(np.diag(C)[2:5], RHO * 9.81 * np.array([8316.730, 7.791748e5, 2.462964e7]), rtol=1e-12)
    np.testing.assert_allclose(fpso.mrb[0, 0], RHO * VOLUME_M3, rtol=1e-12)
    np.testing.assert_allclose(fpso.mrb[3, 3], RHO * VOLUME_M3 * 16.3**2, rtol=1e-12)  # XPRDCT(1,1) = 16.3 m


def test_the_negative_sway_damping_reported_is_found_and_cut_above_the_waves(fpso):
    raw = check_damping(fpso.freqs, fpso.damping[0])[0]
    assert any("B_22" in e or "sway" in e for e in raw)  # the loader keeps the data; the repair decides
    db, rep = repaired_or_refused(fpso)
    sway = sorted(f.omega_rad_s for f in rep.findings if f.entry == "B_22" and f.kind == "negative damping")
    np.testing.assert_allclose(sway, 2 * np.pi / np.array([1.99, 1.72, 1.17, 1.05]), rtol=1e-12)
    assert rep.method == "cut" and min(rep.removed_rad_s) == pytest.approx(2 * np.pi / 1.99, rel=1e-12)
    np.testing.assert_allclose(db.freqs.max(), 2 * np.pi / 2.14, rtol=1e-12)  # the next period kept
    assert not check_damping(db.freqs, db.damping[0])[0]  # what is left radiates energy in every DOF
    with pytest.raises(VesselDataError, match="strict refuses them"):
        repaired_or_refused(fpso, strict=True, where="fpso.1")


@pytest.mark.parametrize("tp_s", [8.0, 10.0, 14.0])
def test_the_cut_carries_under_one_percent_of_a_moored_fpso_sea(fpso, tp_s):
    """Above the cut ω_c = 2π/2.14 s the Bretschneider sea holds 1 − exp(−1.25 (ω_m/ω_c)⁴) of its energy
    (its cumulative distribution in closed form); JONSWAP (γ 3.3), narrower about the same peak, less."""
    _, rep = repaired_or_refused(fpso)
    wm = 2 * np.pi / tp_s
    wc = rep.intervals[0][0]
    exact = 1.0 - math.exp(-1.25 * (wm / wc) ** 4)
    got = rep.energy_fraction(lambda w: bretschneider(w, hs=3.0, wm=wm))
    assert got == pytest.approx(exact, rel=1e-3)  # trapezoid on 30001 points up to 30 rad/s
    assert rep.energy_fraction(lambda w: jonswap(w, hs=3.0, wp=wm)) < exact < 0.01


# ----------------------------------------------------------------------------- the semi-submersible, with forces
SEMI = Path(__file__).parent / "data" / "wamit" / "semisub"
#: semisub.out: "Gravity: 9.81000  Length scale: 1.00000"; the particulars of the .frc title
SEMI_KW = dict(ulen=1.0, g=9.81, lpp=115.0, beam=80.0, draught=21.0)


@pytest.fixture(scope="module")
def semisub():
    return load_wamit(SEMI / "semisub.1", **SEMI_KW)


def test_semisub_files_and_what_the_reader_makes_of_them(semisub):
    assert (SEMI / "semisub.1").stat().st_size == 17080  # as stored at cybergalactic/MSS
    lines = (SEMI / "semisub.3").read_text().splitlines()
    assert len(lines) == 28 * 4 * 6  # periods 4.5-50 s x headings 90, 130, 140, 180 x modes
    for ln in lines:  # each copied line is self-consistent: |X| and arg X agree with Re X, Im X
        mod, pha, re, im = (float(t) for t in ln.split()[3:])
        assert math.hypot(re, im) == pytest.approx(mod, rel=2e-6, abs=1e-12)
        if mod > 1e-3:
            assert abs((math.degrees(math.atan2(im, re)) - pha + 180) % 360 - 180) < 1e-3
    # the .frc's mass matrix is rho * volume of semisub.out (1025 * 50708.6 m^3 = 5.198e7 kg, 4 digits)
    np.testing.assert_allclose(semisub.mrb[0, 0], 1025.0 * 50708.6, rtol=1e-4)
    np.testing.assert_allclose(np.degrees(semisub.headings), [180, 220, 230, 270])  # beta = 360 - beta_W
    np.testing.assert_allclose(semisub.restoring[0, 2, 2], 1025.0 * 9.81 * 973.1387, rtol=1e-12)
    assert semisub.viscous_damping is not None and semisub.viscous_damping[0, 0, 3, 3] == pytest.approx(2e9)
    _, rep = repaired_or_refused(semisub)
    assert rep.method == "none"  # a clean run: nothing is repaired (and nothing may be found)


def test_semisub_time_domain_matches_frequency_domain(semisub):
    """``vessel validate``'s TD vs FD bound (3 %, 3 deg) in heave, roll and pitch at head, bow-quartering and
    beam seas (the mirrors of 135 and 90 deg are 225 and 270 deg here) over the default band 0.3-1.5 rad/s,
    whose first frequency, 0.314 rad/s, lies just above the heave resonance (0.28 rad/s, zeta 0.0005)."""
    from shipcast.cli.data.vessel import validate

    res = validate(semisub, headings_deg=(180.0, 225.0, 270.0), dofs=("heave", "roll", "pitch"))
    n_checked = 0
    for d in ("heave", "roll", "pitch"):
        for h, e in res["dof"][d]["heading_deg"].items():
            if e["excited"]:
                n_checked += 1
                assert e["td_vs_fd_amp_rel_err"] <= 0.03 and e["td_vs_fd_phase_err_deg"] <= 3.0, (d, h, e)
    assert n_checked == 7  # roll in head seas and pitch in beam seas are not excited


def test_semisub_truth_added_mass_is_the_data_where_the_heave_response_is_sensitive(semisub):
    """Near the heave resonance an added-mass error dA moves the heave response by dA * S(w)/(M + A), with
    S(w) = w^2 (M + A)/|C - w^2 (M + A)| the amplification of a mass error (S = 5.7 at 0.314 rad/s, 0.032 rad/s
    above the 0.28 rad/s resonance).  For the 3 % gate the Cummins truth's radiation model must therefore hold
    dA_33 * S / (M + A_33) within 3 % at every data frequency of the band: 1 % of M + A, i.e. 5.6 %, before the
    frequency-domain refit (the Kramers-Kronig added mass of B interpolated between the coarse data)."""
    from shipcast.truth.database.cummins import CumminsModel

    m = CumminsModel.from_database(semisub)
    w = semisub.freqs[(semisub.freqs >= 0.3) & (semisub.freqs <= 1.5)]
    iw = np.searchsorted(semisub.freqs, w)
    A_data = semisub.added_mass[0][iw, 2, 2]
    A_model = m.A_inf[2, 2] + m.radiation.freq_response(w)[:, 2, 2].imag / w
    MA = semisub.mrb[2, 2] + A_data
    S = w ** 2 * MA / np.abs(semisub.restoring[0, 2, 2] - w ** 2 * MA)
    assert S[0] == pytest.approx(5.7, abs=0.1)  # the sensitivity the docstring names
    err = np.abs(A_model - A_data) / MA * S
    assert np.max(err) <= 0.03, (w[np.argmax(err)], err.max())


@pytest.mark.slow
def test_semisub_beam_sea_heave_pitch_runs_with_its_pitch_held_still(tmp_path, monkeypatch, capsys):
    """Beam seas on the doubly symmetric semi-sub: its pitch force is below the database model's excitation floor,
    so the filter model holds pitch still (posterior variance of round-off size, ≤ 1e-12 of heave's).  The run used
    to stop at the NEES's Cholesky ("Matrix is not positive definite"); now the NEES is over heave, the pitch row says
    why it has no ratio, and heave keeps its error/σ (a loose 2x bound on 300 s: the bench's 1800-s figure is 0.95)."""
    import json
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "cache"))
    semi = Path(__file__).parent / "data" / "wamit" / "semisub" / "semisub.1"
    (tmp_path / "semi.toml").write_text(f'[vessel]\nfile = "{semi.as_posix()}"\n[vessel.wamit]\nulen = "1m"\n'
                                        'g = "9.81m/s^2"\nlpp = "115m"\nbeam = "80m"\ndraught = "21m"\n')
    scn = vessel_run_scenario(tmp_path / "semi_hp_beam.toml", tmp_path / "semi.toml", heading_deg=-90.0,
                                   seed=175, noise='heave = "1e-3m^2", pitch = "3e-7rad^2"')
    assert main(["run", str(scn), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "pitch: not excited in the filter model at this heading" in out and "est err/σ" in out
    s = json.loads((tmp_path / "out" / "summary.json").read_text())["scores"]
    assert s["estimation"]["pitch"]["sigma"] == 0.0 and s["estimation"]["pitch"]["ratio"] is None
    assert 0.5 < s["estimation"]["heave"]["ratio"] < 2.0
    assert s["consistency"]["nees"]["dof"] == 1
