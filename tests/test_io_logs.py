"""Motion logs: reading CSV/Parquet into SI and shipcast's frame, the bad-log errors, the write/read round trip."""

from __future__ import annotations

import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from shipcast.io.logs import LogError, parse_mapping, read_log, write_log
from shipcast.units import DEG, FT


def _write(tmp_path, text, name="log.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_units_frames_and_scaled_integers(tmp_path):
    # roll in centi-degrees (scaled integers), heave in ft positive down (NED), pitch in deg
    p = _write(tmp_path, "time,r,h,pit\n0.0,100,1.0,2\n0.5,-250,,4\n1.25,0,-2.0,-1\n")
    log = read_log(p, columns="t=time,roll=r,heave=h,pitch=pit", units="t=s,roll=0.01deg,heave=ft,pitch=deg",
                   frames="*=ned")
    np.testing.assert_array_equal(log.t, [0.0, 0.5, 1.25])
    # roll keeps its sign NED -> shipcast (both right-handed about x forward)
    np.testing.assert_allclose(log.channels["roll"], np.array([1.0, -2.5, 0.0]) * DEG, rtol=1e-15)
    # heave positive down -> z up: sign flips; the empty field is a dropout (NaN)
    np.testing.assert_allclose(log.channels["heave"][[0, 2]], [-FT, 2 * FT], rtol=1e-15)
    assert math.isnan(log.channels["heave"][1])
    # pitch about y starboard (bow up) -> about y port (bow down): sign flips
    np.testing.assert_allclose(log.channels["pitch"], -np.array([2.0, 4.0, -1.0]) * DEG, rtol=1e-15)
    assert log.units == {"roll": "rad", "heave": "m", "pitch": "rad"}


def test_lever_arm_moves_heave_to_the_reference_point(tmp_path):
    # a sensor 10 m forward, 2 m to port: heave_s = heave + y roll - x pitch (small angles)
    heave, roll, pitch = 0.3, 0.02, -0.01
    x, y = 10.0, 2.0
    hs = heave + y * roll - x * pitch
    p = _write(tmp_path, f"t,h,r,q\n0,{hs!r},{roll!r},{pitch!r}\n1,{hs!r},{roll!r},{pitch!r}\n")
    log = read_log(p, columns="t=t,heave=h,roll=r,pitch=q", lever_arm_m=(x, y, 0.0))
    np.testing.assert_allclose(log.channels["heave"], heave, rtol=1e-12)
    with pytest.raises(LogError, match=r"log.csv: the lever arm .* moves heave .* with pitch, which the log does not map"):
        read_log(_write(tmp_path, "t,h,r\n0,1,0\n1,1,0\n"), columns="t=t,heave=h,roll=r", lever_arm_m=(x, y, 0.0))


def test_utc_time_stamps_become_seconds_after_the_first(tmp_path):
    p = _write(tmp_path, "when,roll\n2026-12-15T06:00:00.000Z,0.1\n2026-12-15T06:00:00.250Z,0.2\n"
                         "2026-12-15T06:00:01.100Z,0.3\n")
    log = read_log(p, columns="t=when,roll=roll", units="t=utc")
    np.testing.assert_allclose(log.t, [0.0, 0.25, 1.1], atol=1e-12)
    assert log.meta["t0_utc"].startswith("2026-12-15T06:00:00")


def test_parquet_with_a_timestamp_column(tmp_path):
    ts = pa.array(np.array(["2026-12-15T06:00:00", "2026-12-15T06:00:00.5", "2026-12-15T06:00:02"],
                           dtype="datetime64[ms]"))
    table = pa.table({"ts": ts, "roll_deg": pa.array([1.0, None, 3.0])})
    p = tmp_path / "log.parquet"
    pq.write_table(table, p)
    log = read_log(p, columns="t=ts,roll=roll_deg", units="roll=deg")
    np.testing.assert_allclose(log.t, [0.0, 0.5, 2.0])
    np.testing.assert_allclose(log.channels["roll"][[0, 2]], [DEG, 3 * DEG])
    assert np.isnan(log.channels["roll"][1])


def test_rows_without_a_time_stamp_are_dropped(tmp_path):
    p = _write(tmp_path, "t,roll\n0,1\n,2\n0.2,3\n")
    log = read_log(p, columns="t=t,roll=roll")
    np.testing.assert_array_equal(log.t, [0.0, 0.2])
    np.testing.assert_array_equal(log.channels["roll"], [1.0, 3.0])
    assert log.meta["dropped_rows"] == 1


def test_write_read_round_trip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.05, 0.15, 200))
    ch = {"roll": rng.standard_normal(200) * 0.1, "sway": rng.standard_normal(200)}
    ch["roll"][17] = np.nan
    truth = {"roll": rng.standard_normal(200)}
    header = {"speed_m_s": 15.5 * FT, "heading_rad": math.pi / 4, "hs_m": 10 * FT, "wm_rad_s": 0.72}
    p = write_log(tmp_path / "run.csv", t, ch, truth=truth, header=header)
    log = read_log(p, columns="t=t,roll=roll,sway=sway", truth_columns="roll=truth.roll")
    # relative time is kept as written; a float64 written with 17 significant digits reads back identically
    np.testing.assert_array_equal(log.t, t)
    assert np.array_equal(log.channels["roll"], ch["roll"], equal_nan=True)
    np.testing.assert_array_equal(log.channels["sway"], ch["sway"])
    np.testing.assert_array_equal(log.truth["roll"], truth["roll"])
    assert log.meta["header"] == header


@pytest.mark.parametrize("text, kwargs, match", [
    ("t,roll\n0,1\n1,2\n", {"columns": "t=t,roll=ROLL"},
     r"log.csv: column 'ROLL' \(for roll\) not found; the file has t, roll"),
    ("t,roll\n0,1\n1,2\n0.5,3\n", {"columns": "t=t,roll=roll"},
     r"log.csv line 4: time stamp 0.5 s goes back from 1 s \(time stamps must increase\)"),
    ("t,roll\n0,1\n1,2\n1,3\n", {"columns": "t=t,roll=roll"},
     r"log.csv line 4: time stamp 1 s repeats the previous one"),
    ("t,roll\n0,1\n1,abc\n2,3\n", {"columns": "t=t,roll=roll"},
     r"log.csv line 3, column 'roll': 'abc' is not a number"),
    ("", {"columns": "t=t,roll=roll"}, r"log.csv: the file is empty"),
    ("t,roll\n", {"columns": "t=t,roll=roll"}, r"log.csv: the file has column names but no data rows"),
    ("t,roll\n0,1\n", {"columns": "t=t,roll=roll", "units": "roll=furlong"},
     r"log.csv: --units roll=furlong: unknown unit 'furlong'"),
    ("t,roll\n0,1\n", {"columns": "t=t,roll=roll", "units": "roll=m"},
     r"log.csv: --units roll=m: not a unit of roll \(SI rad\)"),
    ("t,roll,pitch\n0,,1\n1,nan,2\n", {"columns": "t=t,roll=roll,pitch=pitch"},
     r"log.csv: column 'roll' \(for roll\) has no finite value"),
    ("t,roll\n0,1\n", {"columns": "t=t,roll=roll", "units": "t=fortnight"},
     r"log.csv: --units t=fortnight: unknown time unit"),
    ("t,roll\n0,1\n", {"columns": "roll=roll"}, r"log.csv: --columns must map the time column"),
    ("t,roll\n0,1\n", {"columns": "t=t,roll=roll", "frames": "roll=enu"}, r"--frames roll=enu: unknown frame"),
])
def test_bad_logs_are_one_line_naming_file_line_and_problem(tmp_path, text, kwargs, match):
    p = _write(tmp_path, text)
    with pytest.raises(LogError, match=match) as info:
        read_log(p, **kwargs)
    assert "\n" not in str(info.value)


def test_parse_mapping_rejects_malformed_items():
    assert parse_mapping("t=time, roll = r", name="--columns") == {"t": "time", "roll": "r"}
    with pytest.raises(LogError, match=r"--columns: 'roll' is not NAME=VALUE"):
        parse_mapping("t=time,roll", name="--columns")


def test_a_duplicated_mapped_column_is_one_line(tmp_path):
    # pyarrow keeps both columns and `table.column("roll")` raised KeyError('Field "roll" exists 2 times')
    p = tmp_path / "dup.csv"
    p.write_text("t,roll,roll\n0,1,2\n1,2,3\n")
    with pytest.raises(LogError, match=r"dup.csv: column 'roll' \(for roll\) appears 2 times in the file's header"):
        read_log(p, columns="t=t,roll=roll")


def test_binary_garbage_is_never_echoed(tmp_path):
    # a binary file read as a CSV: its bytes may land in a message (a column name, a value); the message is one
    # printable line, cut to LogError's limit
    from shipcast.io.logs import MESSAGE_LIMIT

    p = tmp_path / "garbage.csv"
    p.write_bytes(b"t,roll\n0,1\n1,\x1b[2J\x07\x00\x01\xfe\xff" + b"\x9b" * 3000 + b"\n")
    with pytest.raises(LogError) as info:
        read_log(p, columns="t=t,roll=roll")
    msg = str(info.value)
    assert msg.isprintable() and "\x1b" not in msg and "\x07" not in msg
    assert len(msg) <= MESSAGE_LIMIT
    p.write_bytes(b"\x1b[31m\x00\x01,\x02\n" * 3)
    with pytest.raises(LogError) as info:
        read_log(p, columns="t=t,roll=roll")
    assert str(info.value).isprintable() and len(str(info.value)) <= MESSAGE_LIMIT
