"""A sweep's output folder: it belongs to one sweep (another sweep's axes are refused unless --force-new, and
the operability is computed from this sweep's cases only), a damaged case file is quarantined and its case
run again, and the writer's left-over temporary files are removed.

Tiny sweeps of 200-s linear-engine records with the built-in ``zero`` estimator: fast, and what is tested is
the bookkeeping."""

from __future__ import annotations

import csv
import json
import logging
from pathlib import Path

import pytest

from shipcast.cli import main as cli_main
from shipcast.fs import atomic_path
from shipcast.io.results_table import MANIFEST, case_status, clean_stale, read_results, write_case_file
from shipcast.testbench.campaign.sweep import load_sweep


def _sweep(tmp_path: Path, name: str, speeds: str, seeds: str = "1") -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\nbase = "dd963_sry_ss5_model"\n[axes]\nspeed = [{speeds}]\nseed = [{seeds}]\n'
                 'estimator = ["zero"]\n[overrides]\n"truth.duration" = "200s"\n[limits]\nroll = "2.5deg"\n')
    return p


def _run(sweep: Path, out: Path, capsys, *extra) -> tuple[int, dict | None, str]:
    rc = cli_main(["sweep", str(sweep), "--out", str(out), "--engine", "linear", "--workers", "1", "--json",
                   "--no-figures", *extra])
    o, e = capsys.readouterr()
    return rc, (json.loads(o) if o.strip() else None), e


@pytest.fixture
def big(tmp_path, capsys):
    """A 4-case sweep already run into ``out``."""
    sw = _sweep(tmp_path, "big", '"5kn", "10kn"', "1, 2")
    out = tmp_path / "out"
    rc, doc, err = _run(sw, out, capsys)
    assert rc == 0 and doc["completed"] == 4, err
    return sw, out


def test_a_folder_of_another_sweep_is_refused_in_one_line(big, tmp_path, capsys):
    _, out = big
    small = _sweep(tmp_path, "small", '"15kn"')
    rc, doc, err = _run(small, out, capsys)
    assert rc == 2 and doc is None
    assert err.strip().count("\n") == 0
    assert "holds the cases of another sweep ('big'" in err and "--force-new" in err
    assert len(list((out / "results").glob("case-*.parquet"))) == 4  # nothing ran, nothing was removed


def test_an_edited_sweep_file_is_refused_too(big, capsys):
    sw, out = big
    sw.write_text(sw.read_text().replace('"5kn", "10kn"', '"5kn", "12kn"'))
    rc, _, err = _run(sw, out, capsys)
    assert rc == 2 and "holds the cases of another sweep" in err


def test_force_new_computes_the_operability_from_this_sweeps_cases_only(big, tmp_path, capsys):
    _, out = big
    small = _sweep(tmp_path, "small", '"15kn"', "1, 2")
    rc, doc, err = _run(small, out, capsys, "--force-new")
    assert rc == 0 and (doc["cases"], doc["completed"]) == (2, 2), err
    with open(out / "operability_cells.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    speeds = {float(r["speed_m_s"]) for r in rows}
    assert rows and all(v == pytest.approx(15 * 1852 / 3600, abs=1e-4) for v in speeds), speeds  # the CSV's 6
    # significant digits; the other sweep's 5 and 10 kn are not in it
    with open(out / "operability.csv", newline="") as fh:
        text = fh.read()
    assert "nan" not in text.lower()
    assert json.loads((out / MANIFEST).read_text())["name"] == "small"
    # the same command again is this folder's sweep now: nothing to run
    rc, doc, _ = _run(small, out, capsys)
    assert rc == 0 and doc["skipped"] == 2


def test_a_folder_without_manifest_holding_foreign_cases_is_refused(big, tmp_path, capsys):
    _, out = big
    (out / MANIFEST).unlink()  # a folder written before sweep.json existed
    small = _sweep(tmp_path, "small", '"15kn"')
    rc, _, err = _run(small, out, capsys)
    assert rc == 2 and "4 case files that are not cases of this sweep" in err


def test_a_damaged_case_file_is_quarantined_and_run_again(big, capsys, caplog):
    sw, out = big
    victim = sorted((out / "results").glob("case-*.parquet"))[0]
    victim.write_bytes(b"PAR1 not really parquet")
    with caplog.at_level(logging.WARNING):
        rc, doc, _ = _run(sw, out, capsys)
    assert rc == 0 and (doc["completed"], doc["skipped"]) == (1, 3)
    warnings = [r.getMessage() for r in caplog.records if "damaged case file" in r.getMessage()]
    assert len(warnings) == 1 and "\n" not in warnings[0] and victim.name in warnings[0]
    assert (victim.parent / (victim.name + ".damaged")).is_file()
    assert victim.is_file()  # written again
    hashes = [c.config_hash for c in load_sweep(sw, engine="linear").cases]
    assert set(case_status(out, hashes).values()) == {"ok"}
    assert read_results(out, hashes=hashes).num_rows == read_results(out).num_rows


def test_clean_stale_removes_the_writers_own_temporaries(tmp_path):
    out = tmp_path / "out"
    (out / "results").mkdir(parents=True)
    keep = write_case_file(out, "0123456789abcdef", [])
    target = out / "results" / "case-fedcba9876543210.parquet"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:  # the writer's real temporary name, left behind as by a SIGKILL
            name = tmp.name
            raise RuntimeError("killed")
    left = out / "results" / name
    left.write_bytes(b"partial")
    assert name.startswith(".case-fedcba9876543210.") and name.endswith(".tmp.parquet")
    assert clean_stale(out) == 1
    assert not left.exists() and keep.is_file()
