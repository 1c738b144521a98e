"""Where shipcast finds its shipped files (``shipcast.paths``), and ``shipcast scenarios``.

The wheel itself is checked by ``.ci/wheel.sh`` (build, install into a fresh venv, run from an empty folder);
these tests check the lookup order on the source tree: the installed package's ``shipcast/_data/`` first,
else the repository checkout, with ``$SHIPCAST_MODELS`` winning for the vessel data.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import setuptools
from setuptools.dist import Distribution

from shipcast import paths
from shipcast.cli import main
from shipcast.testbench.scenario.schema import load_scenario

REPO = Path(__file__).resolve().parents[1]
SETUP = REPO / "setup.py"


def test_a_checkout_reads_the_repository_folders(monkeypatch):
    monkeypatch.delenv(paths.MODELS_ENV, raising=False)
    for kind, parts in paths.REPO_FOLDERS.items():
        assert paths._shipped(kind) == (paths._packaged(kind) or REPO.joinpath(*parts)), kind
    assert paths.models_dir() == (paths._packaged("models") or REPO / "models")


def test_every_shipped_scenario_is_registered_by_name_and_loads():
    shipped = paths.shipped_scenarios()
    on_disk = sorted(p.stem for p in (REPO / "bench" / "scenarios").glob("*.toml"))
    assert sorted(shipped) == on_disk and "dd963_sry_ss5_model" in shipped
    for name, path in shipped.items():
        scn = load_scenario(name)  # by name, not by path
        assert scn.name == name and Path(scn.source) == path
        assert scn.description, f"{name}: `shipcast scenarios` shows a description; this one has none"
    assert paths.shipped_scenario("no_such_scenario") is None


def test_the_package_data_wins_over_the_repository(tmp_path, monkeypatch):
    """An installed wheel's ``shipcast/_data/<kind>`` is what the lookup returns (here faked in a temporary
    copy of the package's data folder), and ``$SHIPCAST_MODELS`` wins over it for the vessel data."""
    fake = tmp_path / "shipcast"
    for kind in paths.REPO_FOLDERS:
        (fake / paths.PACKAGE_DATA / kind).mkdir(parents=True)
    (fake / paths.PACKAGE_DATA / "scenarios" / "only_here.toml").write_text('name = "only_here"\n')
    monkeypatch.setattr(paths.resources, "files", lambda pkg: fake)
    assert paths.scenarios_dir() == fake / paths.PACKAGE_DATA / "scenarios"
    assert list(paths.shipped_scenarios()) == ["only_here"]
    monkeypatch.delenv(paths.MODELS_ENV, raising=False)
    assert paths.models_dir() == fake / paths.PACKAGE_DATA / "models"
    monkeypatch.setenv(paths.MODELS_ENV, str(tmp_path / "mine"))
    assert paths.models_dir() == tmp_path / "mine"


def test_nothing_shipped_is_one_line_naming_the_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(paths.resources, "files", lambda pkg: tmp_path)  # a package without _data/
    monkeypatch.setattr(paths, "__file__", str(tmp_path / "site-packages" / "shipcast" / "paths.py"))
    monkeypatch.delenv(paths.MODELS_ENV, raising=False)
    with pytest.raises(FileNotFoundError, match=r"shipped models folder.*shipcast/_data/models.*SHIPCAST_MODELS"):
        paths.models_dir()
    with pytest.raises(FileNotFoundError, match=r"shipped scenarios folder.*bench/scenarios"):
        paths.scenarios_dir()


def test_setup_copies_every_shipped_folder_into_the_build(tmp_path, monkeypatch):
    """setup.py's build_py puts the repository's folders of ``REPO_FOLDERS`` into ``shipcast/_data/``."""
    spec = importlib.util.spec_from_file_location("_shipcast_setup_under_test", SETUP)
    mod = importlib.util.module_from_spec(spec)
    setup_calls = []
    monkeypatch.setattr(setuptools, "setup", lambda **kw: setup_calls.append(kw))
    spec.loader.exec_module(mod)
    cmd_cls = setup_calls[0]["cmdclass"]["build_py"]
    dist = Distribution({"name": "shipcast", "packages": [], "package_dir": {"": "src"}})
    cmd = cmd_cls(dist)
    cmd.initialize_options()
    cmd.build_lib = str(tmp_path / "lib")
    cmd.finalize_options()
    cmd.run()
    data = tmp_path / "lib" / "shipcast" / paths.PACKAGE_DATA
    for kind, parts in paths.REPO_FOLDERS.items():
        want = sorted(p.relative_to(REPO.joinpath(*parts)) for p in REPO.joinpath(*parts).rglob("*")
                      if p.is_file() and "__pycache__" not in p.parts and not p.name.startswith("."))
        got = sorted(p.relative_to(data / kind) for p in (data / kind).rglob("*") if p.is_file())
        assert got == want, kind
    assert (data / "models" / "s175" / "s175.mat").read_bytes() == (REPO / "models/s175/s175.mat").read_bytes()


def test_cli_scenarios_lists_names_and_descriptions(capsys, cli_json):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith("dd963_sry_ss5_model "))
    assert "DD-963 sway-roll-yaw, U=15.5 ft/s, 45 deg, sea state 5, model-consistent truth" in line
    obj = cli_json(["scenarios", "--json"])
    assert set(obj["scenarios"]) == set(paths.shipped_scenarios())
    assert Path(obj["folders"]["examples"], "my_estimator.py").is_file()


def test_unknown_scenario_name_lists_the_shipped_ones(capsys):
    assert main(["run", "dd963_no_such"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scenario file not found: dd963_no_such" in err and "dd963_sry_ss5_model" in err
