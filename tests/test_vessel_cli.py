"""``shipcast vessel info`` / ``validate``: output, JSON schema, and one-line errors (exit 2)."""

from __future__ import annotations

import json

import pytest

from shipcast.cli import main
from shipcast.paths import model_file

MAT = str(model_file("s175", "s175.mat"))
KEYS = {"td_vs_fd_amp_rel_err", "td_vs_fd_phase_err_deg", "fd_vs_db_amp_rel_err", "fd_vs_db_phase_err_deg", "n_freqs",
        "n_compared", "excited", "fd_vs_db_data"}


def test_info_text_and_json(capsys):
    assert main(["vessel", "info", MAT]) == 0
    out = capsys.readouterr().out
    assert "s175" in out and "36 from 0.1047 to 3.142 rad/s" in out and "10 speed slots" in out
    assert main(["vessel", "info", MAT, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["velocities_m_s"][0] == 0.0 and len(s["headings_deg"]) == 36


@pytest.mark.parametrize("argv, msg", [
    (["vessel", "info", "/nonexistent/ship.mat"], "not found"),
    (["vessel", "validate", MAT, "--headings", "ninety"], "--headings must be comma-separated"),
    (["vessel", "validate", MAT, "--speed", "3"], "speed 3.0 m/s is not one of the database velocities"),
    (["vessel", "validate", MAT, "--dofs", "heave,wobble", "--headings", "90"], "dof must be one of"),
])
def test_errors_are_one_line_exit_2(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and msg in err


def test_validate_json_schema_and_bounds(capsys):
    assert main(["vessel", "validate", MAT, "--headings", "90", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"headings", "omega_rad_s", "resonances", "dof", "irregular_frequencies"}
    assert set(res["dof"]) == {"heave", "roll", "pitch"} and res["irregular_frequencies"]["method"] == "none"
    assert "180 = head seas" in res["headings"]
    # the S-175's roll with the .mat's Bv (ζ ≈ 0.05 at 0.346 rad/s) is sampled at three points within ±2ζω_n
    assert [r["dof"] for r in res["resonances"]] == ["roll"] and res["resonances"][0]["n_within_2_zeta_omega_n"] >= 3
    for dof, v in res["dof"].items():
        assert set(v) == {"heading_deg"} and set(v["heading_deg"]) == {"90"}
        e = v["heading_deg"]["90"]
        assert set(e) == KEYS and e["n_freqs"] >= 12 and e["excited"] and 3 <= e["n_compared"] <= e["n_freqs"]
        # the issue's bound for the Cummins truth (justified in tests/test_cummins_truth.py)
        assert e["td_vs_fd_amp_rel_err"] < 0.03 and e["td_vs_fd_phase_err_deg"] < 3.0
    # heave/pitch reproduce the database; roll does not (VERES's own linearised roll damping)
    assert res["dof"]["heave"]["heading_deg"]["90"]["fd_vs_db_amp_rel_err"] < 1e-4
    assert res["dof"]["roll"]["heading_deg"]["90"]["fd_vs_db_amp_rel_err"] > 0.5
    # ... and the table says that this is the data's (docs/validation_vessel.md, "Lightly damped roll")
    assert res["dof"]["roll"]["heading_deg"]["90"]["fd_vs_db_data"]["explained_in"].startswith("docs/validation_vessel.md")
    assert res["dof"]["heave"]["heading_deg"]["90"]["fd_vs_db_data"] is None


def test_validate_forward_speed_reports_fd_only(capsys):
    assert main(["vessel", "validate", MAT, "--speed", "5.144444", "--headings", "180", "--json"]) == 0
    cap = capsys.readouterr()
    e = json.loads(cap.out)["dof"]["heave"]["heading_deg"]["180"]
    assert e["td_vs_fd_amp_rel_err"] is None and "zero-speed" in cap.err
    assert e["fd_vs_db_amp_rel_err"] < 0.01  # encounter frequency (tests/test_vessel_fd.py)


def test_validate_marks_roll_in_head_seas_not_excited(capsys):
    """Symmetric head seas put no wave force on roll (the S-175's is < 1e-3 of its beam-sea
    maximum): its RAO is round-off, so the entry says so and carries no error ratios."""
    assert main(["vessel", "validate", MAT, "--headings", "180", "--dofs", "roll,pitch", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["dof"]
    roll, pitch = res["roll"]["heading_deg"]["180"], res["pitch"]["heading_deg"]["180"]
    assert roll["excited"] is False and roll["td_vs_fd_amp_rel_err"] is None and roll["n_compared"] == 0
    assert pitch["excited"] is True and pitch["td_vs_fd_amp_rel_err"] < 0.03
