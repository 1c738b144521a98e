"""Shared test fixtures, and the suite's own cache.

The suite never reads or writes the user's ``~/.cache/shipcast``: at start-up ``$SHIPCAST_CACHE`` (the one
variable shipcast's caches read, :func:`shipcast.models.model_cache.cache_root`) is pointed at a fresh
temporary folder for the session, which subprocesses inherit and which is removed at the end
(tests/test_suite_hermetic.py checks it).  Nor does it write into the user's home: ``$HOME`` (and the XDG cache
and config folders, matplotlib's) point into the same session folder, so the libraries' own caches (Capytaine's
meshes, matplotlib's font list, Mesa's shader cache, Ray's session token) are the session's too.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest

# first, before numpy is imported anywhere: shipcast.cli sets one BLAS thread (as every shipcast process,
# the sweep's workers included, runs), so in-process results equal the subprocesses' to the bit
from shipcast.cli import main

#: the environment variable every on-disk cache of shipcast lives below
CACHE_ENV = "SHIPCAST_CACHE"
_SESSION_CACHE: Path | None = None
_SESSION_ROOT: Path | None = None


def pytest_configure(config):
    global _SESSION_CACHE, _SESSION_ROOT
    _SESSION_ROOT = Path(tempfile.mkdtemp(prefix="shipcast-test-"))
    _SESSION_CACHE = _SESSION_ROOT / "cache"
    home = _SESSION_ROOT / "home"
    for d in (_SESSION_CACHE, home / ".cache", home / ".config"):
        d.mkdir(parents=True)
    os.environ[CACHE_ENV] = str(_SESSION_CACHE)
    os.environ.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), XDG_CONFIG_HOME=str(home / ".config"),
                      MPLCONFIGDIR=str(home / ".config" / "matplotlib"))


def pytest_unconfigure(config):
    if _SESSION_ROOT is not None:
        shutil.rmtree(_SESSION_ROOT, ignore_errors=True)


@pytest.fixture(scope="session")
def session_cache() -> Path:
    """The session's cache folder (``$SHIPCAST_CACHE`` for every test and subprocess)."""
    assert _SESSION_CACHE is not None
    return _SESSION_CACHE


@pytest.fixture
def cli_json(capsys):
    """Run ``shipcast ARGV`` in-process, check exit status 0 and return its JSON output."""

    def run(argv: list[str]):
        assert main(argv) == 0
        return json.loads(capsys.readouterr().out)

    return run
