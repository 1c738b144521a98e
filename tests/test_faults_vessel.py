"""A vessel file that cannot give a stable motion model is refused at load, in one line with exit status 2,
before any simulation: a negative hydrostatic stiffness (``vessel validate`` printed NaN/Inf and exited 0; a
run refused it only after its simulation), and RAOs with NaN say where and what to do, not "speed slots"."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io as sio

from shipcast.cli import main
from shipcast.hydro.database import VesselDataError
from shipcast.hydro.formats.files import load_database

SUPPLY = Path(__file__).parent / "data" / "supply.mat"  # the MSS supply vessel (tests/data/README.md)


def _edited(tmp_path: Path, name: str, edit) -> Path:
    m = sio.loadmat(str(SUPPLY))
    edit(m["vessel"])
    p = tmp_path / name
    sio.savemat(str(p), {"vessel": m["vessel"]})
    return p


def _negative_roll_stiffness(v):
    C = v["C"][0, 0]
    C[3, 3, ...] = -np.abs(C[3, 3, ...])


def test_a_negative_stiffness_is_refused_at_load(tmp_path):
    p = _edited(tmp_path, "neg.mat", _negative_roll_stiffness)
    with pytest.raises(VesselDataError, match=r"restoring C\[roll,roll\] = -1\.3\d+e\+08 N·m/rad at 0 m/s is "
                                              r"negative: the hull is statically unstable in roll"):
        load_database(p)


def test_vessel_validate_exits_2_in_one_line_before_any_simulation(tmp_path, capsys):
    p = _edited(tmp_path, "neg.mat", _negative_roll_stiffness)
    assert main(["vessel", "validate", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "statically unstable in roll" in err


def test_a_nan_rao_names_where_and_what_to_do(tmp_path):
    def nan_in_used_column(v):
        v["motionRAO"][0, 0]["amp"][0, 0][0, 3][5, 2, 0] = np.nan

    with pytest.raises(VesselDataError, match=r"motionRAO\.amp\{4\} is NaN/inf at frequency index 5, heading index 2, "
                                              r"speed index 0 \(of vessel\.velocities\): recompute the RAOs there"):
        load_database(_edited(tmp_path, "nan.mat", nan_in_used_column))

    def nan_beyond_the_speeds(v):
        v["motionRAO"][0, 0]["amp"][0, 0][0, 3][5, 2, -1] = np.nan

    with pytest.raises(VesselDataError, match=r"NaN/inf in its speed columns 1\.\.9, beyond the 1 speeds of "
                                              r"vessel\.velocities: list every speed") as e:
        load_database(_edited(tmp_path, "nan2.mat", nan_beyond_the_speeds))
    assert "slots" not in str(e.value)
