"""``shipcast model`` and ``shipcast tables``: the JSON schemas of issue 2, SI throughout, one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from shipcast import models
from shipcast.cli import main
from shipcast.units import FT


def test_model_json_schema_and_si_values(cli_json):
    out = cli_json(["model", "--group", "heave-pitch", "--speed", "21ft/s", "--heading", "0",
                         "--hs", "10ft", "--wm", "0.72rad/s", "--json"])
    assert {"group", "states", "outputs", "poles", "rms"} <= set(out)
    assert out["group"] == "heave-pitch" and len(out["states"]) == 15
    ref = models.heave_pitch(speed=21 * FT, heading=0.0, hs=10 * FT, wm=0.72)
    # the same model built through the API: poles and RMS agree to round-off (JSON carries full floats)
    poles = np.array([complex(re, im) for re, im in out["poles"]])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref.poles()), rtol=1e-12)
    rms = ref.rms()
    for dof in ("heave", "pitch"):
        assert out["rms"][dof] == pytest.approx(rms[dof], rel=1e-12)
    assert out["rms"]["heave"] < 1.0  # metres, not feet: 0.529 m = 1.74 ft


def test_model_units_are_parsed(cli_json):
    a = cli_json(["model", "--group", "sway-roll-yaw", "--speed", "9.1833kn", "--heading", "45deg",
                       "--hs", "3.048m", "--wm", "0.72", "--json"])
    b = cli_json(["model", "--group", "sway-roll-yaw", "--speed", "15.5ft/s", "--heading", "0.7853981634rad",
                       "--hs", "10ft", "--wm", "0.72rad/s", "--json"])
    assert a["rms"]["roll"] == pytest.approx(b["rms"]["roll"], rel=1e-4)  # 9.1833 kn = 15.5 ft/s to 5 digits


def test_tables_json_lists_the_reproduced_tables(cli_json):
    out = cli_json(["tables", "--json"])
    names = {t["name"] for t in out["tables"]}
    assert {"Table 2.1", "Table 4.1", "Table 4.3", "Table 4.4", "Table 4.5"} <= names
    for t in out["tables"]:
        assert t["rows"], t["name"]


@pytest.mark.parametrize("argv, message", [
    (["model", "--group", "heave-pitch", "--hs=-1ft"], "--hs: '-1ft' is -0.3048 m (-1 ft); it must be at least 0.01 m"),
    (["model", "--wm", "0"], "wm"),
    (["model", "--speed=-1kn"], "speed"),
    (["model", "--speed", "10ft"], "speed: '10ft' is not a speed"),
    (["model", "--hs", "nan"], "hs"),
    (["model", "--group", "sway-roll-yaw", "--heading", "0"], "heading 0 deg"),
])
def test_model_errors_are_one_line_with_status_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err



@pytest.mark.slow
def test_closed_pipe_is_not_a_traceback():
    """``shipcast predict --json | head -c 10``: the reader leaves after 10 bytes of an 80 kB
    answer (far more than a pipe buffer), so the write fails; no traceback, status 141."""
    import subprocess
    import sys

    cmd = (f"{sys.executable} -m shipcast predict --group sway-roll-yaw --speed 15.5ft/s --heading 45deg --hs 10ft "
           "--wm 0.72 --json | head -c 10 >/dev/null; exit ${PIPESTATUS[0]}")
    p = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True)
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == 141, (p.returncode, p.stderr)
