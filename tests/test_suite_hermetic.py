"""The suite keeps to its own cache (tests/conftest.py): ``$SHIPCAST_CACHE`` is a session folder outside the
home directory, a model built with the default cache lands there, and nothing lands under ``~/.cache/shipcast``
(here a temporary HOME, so that another program's use of the real one cannot disturb the check)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

from shipcast.models.database.database_model import database_filter_model
from shipcast.models.cache.model_cache import cache_root
from shipcast.models.database.s175 import s175_database


def test_the_cache_is_the_sessions_not_the_users(session_cache):
    assert os.environ["SHIPCAST_CACHE"] == str(session_cache)
    assert cache_root() == session_cache
    assert Path.home() not in session_cache.parents


def test_a_cached_build_writes_only_the_session_cache(session_cache, tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    assert Path.home() == home
    before = set((session_cache / "models").glob("*.npz"))
    database_filter_model(s175_database(), group="heave-pitch", speed=0.0, heading=math.radians(30.0), hs=4.0,
                          wm=0.6, spectrum="jonswap", force_order=4, n_fit=60)  # default cache=True
    assert len(set((session_cache / "models").glob("*.npz")) - before) == 1
    assert not (home / ".cache").exists()


def test_subprocesses_inherit_the_session_cache(session_cache):
    out = subprocess.run([sys.executable, "-c", "from shipcast.models.model_cache import cache_root; print(cache_root())"],
                         capture_output=True, text=True, check=True, timeout=120).stdout.strip()
    assert out == str(session_cache)


def test_the_home_and_the_libraries_caches_are_the_sessions(session_cache):
    """$HOME and the XDG folders point into the session folder, so matplotlib's font list, Capytaine's cache, Mesa's
    shader cache and Ray's token land there, not in the user's home (here and in every subprocess)."""
    import matplotlib
    root = session_cache.parent
    assert root in Path.home().parents
    assert root in Path(matplotlib.get_configdir()).parents and root in Path(matplotlib.get_cachedir()).parents
    out = subprocess.run([sys.executable, "-c", "import pathlib, os; print(pathlib.Path.home()); "
                          "print(os.environ['XDG_CACHE_HOME'])"], capture_output=True, text=True, check=True,
                         timeout=120).stdout.split()
    assert all(root in Path(p).parents for p in out)


def test_the_cache_root_follows_shipcast_cache_then_xdg_cache_home_then_home(monkeypatch, tmp_path):
    """``$SHIPCAST_CACHE`` first; without it ``$XDG_CACHE_HOME/shipcast`` (an absolute path only, as the XDG
    base-directory specification says); else ``~/.cache/shipcast``."""
    monkeypatch.setenv("SHIPCAST_CACHE", str(tmp_path / "own"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "own"
    monkeypatch.delenv("SHIPCAST_CACHE")
    assert cache_root() == tmp_path / "xdg" / "shipcast"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "shipcast"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_root() == tmp_path / "home" / ".cache" / "shipcast"
