"""Result sets (issue 11, items 2, 3, 6): one run per folder, published by one atomic link swap; a lock;
writability found before a run; unique temporary names; PNGs 0644; the npz says which run it belongs to."""

import json
import os
import stat

import numpy as np
import pytest

from shipcast import fs as atomic
from shipcast.io.results import read_summary, write_summary, write_timeseries
from shipcast.io.resultset import ResultSet, ResultSetError, check_writable_file, read_result_set


def _write(rs, *, seed, n=4, partial=False, png=None):
    write_timeseries(rs.path, {"t": np.arange(n) * 0.1}, provenance={"config_hash": "abcd" * 4, "seed": seed},
                     partial=partial)
    if png:
        (rs.path / png).write_bytes(b"png")
    write_summary(rs.path, {"config_hash": "abcd" * 4, "meta": {"seed": seed}}, partial=partial,
                  reason="test" if partial else "")


def test_publish_swaps_one_link_and_the_npz_carries_hash_and_seed(tmp_path):
    out = tmp_path / "res"
    with ResultSet(out, config_hash="abcd" * 4, seed=1) as rs:
        _write(rs, seed=1, png="old.png")
        assert not out.exists()  # nothing visible before publication
        rs.publish(partial=False)
    s, a = read_result_set(out)
    assert out.is_symlink() and s["meta"]["seed"] == 1 and a["seed"].item() == 1
    assert a["config_hash"].item() == s["config_hash"]
    with ResultSet(out, config_hash="abcd" * 4, seed=2) as rs:
        _write(rs, seed=2, png="new.png")
        rs.publish(partial=False)
    s, a = read_result_set(out)
    assert s["meta"]["seed"] == 2 and a["seed"].item() == 2
    assert sorted(p.name for p in out.iterdir()) == ["new.png", "summary.json", "timeseries.npz"]  # no old PNG
    assert not list(out.parent.glob(".res.link-*"))


def test_an_unpublished_run_leaves_the_previous_result(tmp_path):
    out = tmp_path / "res"
    with ResultSet(out, config_hash="abcd" * 4, seed=1) as rs:
        _write(rs, seed=1)
        rs.publish(partial=False)
    with pytest.raises(RuntimeError, match="boom"):
        with ResultSet(out, config_hash="abcd" * 4, seed=2) as rs:
            write_timeseries(rs.path, {"t": np.zeros(2)}, provenance={"seed": 2})
            raise RuntimeError("boom")
    assert read_result_set(out)[0]["meta"]["seed"] == 1
    assert not list(out.with_name("res.runs").glob(".incoming-*"))


def test_partial_goes_beside_a_complete_result_and_is_current_without_one(tmp_path):
    out = tmp_path / "res"
    with ResultSet(out, config_hash="abcd" * 4, seed=1) as rs:
        _write(rs, seed=1, partial=True)
        assert rs.publish(partial=True) == out  # no complete result yet: the partial one is the result
    assert read_summary(out)["partial"] is True
    with ResultSet(out, config_hash="abcd" * 4, seed=2) as rs:
        _write(rs, seed=2)
        rs.publish(partial=False)
    assert not out.with_name("res.partial").exists()
    with ResultSet(out, config_hash="abcd" * 4, seed=3) as rs:
        _write(rs, seed=3, partial=True)
        assert rs.publish(partial=True) == out.with_name("res.partial")
    assert read_summary(out)["meta"]["seed"] == 2 and read_summary(out)["partial"] is False  # kept
    assert read_summary(out.with_name("res.partial"))["partial"] is True


def test_old_runs_are_pruned_to_keep(tmp_path):
    out = tmp_path / "res"
    for seed in range(5):
        with ResultSet(out, config_hash="abcd" * 4, seed=seed, keep=2) as rs:
            _write(rs, seed=seed)
            rs.publish(partial=False)
            os.utime(rs.path, (1e9 + seed, 1e9 + seed))  # distinct mtimes on a fast machine
    runs = [p for p in out.with_name("res.runs").iterdir() if p.is_dir()]
    assert len(runs) == 2 and read_result_set(out)[0]["meta"]["seed"] == 4


def test_a_second_writer_is_refused_with_one_line(tmp_path):
    out = tmp_path / "res"
    with ResultSet(out, config_hash="abcd" * 4, seed=1):
        with pytest.raises(ResultSetError, match=r"another shipcast run is writing this result set"):
            ResultSet(out, config_hash="abcd" * 4, seed=2).open()


def test_bad_output_paths_are_found_before_the_run(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ResultSetError, match=r"--out .*file: is a file, not a folder"):
        ResultSet(f, config_hash="0" * 16, seed=0).open()
    with pytest.raises(ResultSetError, match=r"--out: empty path"):
        ResultSet("", config_hash="0" * 16, seed=0)
    with pytest.raises(ResultSetError, match=r"needs a folder name of its own"):
        ResultSet(tmp_path / "x" / "..", config_hash="0" * 16, seed=0)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ResultSetError, match=r"does not hold a shipcast result"):
        ResultSet(tmp_path / "other", config_hash="0" * 16, seed=0).open()
    # full disk: more needed than the file system has free
    with pytest.raises(ResultSetError, match=r"MB free, the result needs about"):
        ResultSet(tmp_path / "big", config_hash="0" * 16, seed=0, need_bytes=10**18).open()
    with pytest.raises(ResultSetError, match=r"--video .*: is a folder"):
        check_writable_file(tmp_path, name="--video")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_found_before_the_run(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(ResultSetError, match=r"cannot"):
            ResultSet(ro / "res", config_hash="0" * 16, seed=0).open()
        with pytest.raises(ResultSetError, match=r"--rerun .*cannot write there"):
            check_writable_file(ro / "x.rrd", name="--rerun")
    finally:
        ro.chmod(0o755)


def test_a_legacy_folder_is_moved_not_lost(tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"old": True}))
    (out / "fig_old.png").write_bytes(b"png")
    with ResultSet(out, config_hash="abcd" * 4, seed=1) as rs:
        _write(rs, seed=1)
        rs.publish(partial=False)
    assert out.is_symlink() and not (out / "fig_old.png").exists()
    legacy = list(out.with_name("res.runs").glob("legacy-*"))
    assert len(legacy) == 1 and json.loads((legacy[0] / "summary.json").read_text()) == {"old": True}


def test_mixed_set_is_detected(tmp_path):
    d = tmp_path / "mixed"
    write_timeseries(d, {"t": np.zeros(2)}, provenance={"config_hash": "abcd" * 4, "seed": 2})
    write_summary(d, {"config_hash": "abcd" * 4, "meta": {"seed": 1}})
    with pytest.raises(ResultSetError, match=r"not one result set: seed 2 against 1"):
        read_result_set(d)


def test_atomic_temp_names_are_unique_and_a_planted_link_is_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    # the name the old figure writer used for its temporary file
    (tmp_path / ".fig.png.tmp.png").symlink_to(victim)
    atomic.atomic_write_bytes(tmp_path / "fig.png", b"new")
    assert victim.read_text() == "keep me" and (tmp_path / "fig.png").read_bytes() == b"new"
    assert stat.S_IMODE((tmp_path / "fig.png").stat().st_mode) == atomic.default_file_mode()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [".fig.png.tmp.png", "fig.png", "victim.txt"]  # no temporary left


def test_atomic_write_cleans_up_on_interrupt(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic.atomic_path(tmp_path / "x.png") as tmp:
            tmp.write_bytes(b"half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_figure_writers_make_0644_pngs(tmp_path):
    pytest.importorskip("matplotlib")
    from shipcast.viz import prediction_figs, vessel_figs

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for mod in (prediction_figs, vessel_figs):
        fig = plt.figure()
        p = mod._save(fig, tmp_path / f"{mod.__name__.rsplit('.', 1)[-1]}.png")
        plt.close(fig)
        assert stat.S_IMODE(p.stat().st_mode) == atomic.default_file_mode()


def test_read_only_file_system_is_one_line(tmp_path, monkeypatch):
    # root ignores permission bits, so simulate the error a read-only mount gives (EROFS)
    import errno

    from shipcast.io import resultset

    def ro(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(resultset.tempfile, "mkstemp", ro)
    with pytest.raises(ResultSetError, match=r"--out .*cannot write there \(Read-only file system\)"):
        ResultSet(tmp_path / "res", config_hash="0" * 16, seed=0).open()
