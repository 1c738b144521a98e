"""Result sets: each run in a fresh folder, made current with one atomic step.

Layout for ``shipcast run --out DIR`` (``DIR = <parent>/<name>``)::

    <parent>/<name>.runs/<run id>/      one folder per run: summary.json, timeseries.npz, the PNGs
    <parent>/<name>.runs/.lock          advisory lock (fcntl.flock) held by the run writing there
    <parent>/<name>  -> <name>.runs/<id>      symlink to the newest COMPLETE run
    <parent>/<name>.partial -> <name>.runs/<id>   symlink to an interrupted run newer than it (if any)

``DIR`` itself is the symlink, so ``DIR/summary.json``, ``DIR/timeseries.npz`` and ``DIR/*.png`` read as
before, and all of them always belong to one run: a new run is written into
``<name>.runs/.incoming-<id>``, renamed to ``<name>.runs/<id>`` when complete, and published by
``os.replace`` of a new symlink over ``DIR`` (atomic on POSIX).  A SIGKILL at any moment leaves ``DIR``
pointing at the previous complete set or at the new complete one, never at a mix; what a killed run
left in ``.incoming-*`` is removed by the next run to that folder.  Old PNGs never sit beside new
results, because a run's figures live in its own folder.

An interrupted run (Ctrl-C) is published as partial: its ``summary.json`` says ``"partial": true`` with
the reason.  It becomes ``DIR`` only when no complete run exists; otherwise ``DIR`` keeps the last
complete result and the partial one is reachable as ``DIR.partial`` (removed by the next complete run).
The last ``keep`` run folders are kept (default 3); older ones are deleted.

Before anything is simulated, :meth:`ResultSet.open` checks that the folder can be written (not a
file, not read-only, enough free space for the estimated size) and takes the lock; a second run to
the same folder is refused with a one-line :class:`ResultSetError`.

A folder written by an older shipcast (a real directory holding ``summary.json``) is moved, once, into
``<name>.runs/legacy-<time>`` and replaced by the link (the only step that is not atomic for readers).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import logging
import os
import secrets
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..conventions import ShipcastError
from .results import SUMMARY_NAME, TIMESERIES_NAME, read_summary, read_timeseries

LOG = logging.getLogger(__name__)

__all__ = ["ResultSet", "ResultSetError", "check_writable_file", "read_result_set", "runs_dir"]

INCOMING = ".incoming-"
LOCK_NAME = ".lock"


class ResultSetError(ShipcastError):
    """The output folder cannot take a result set (a file, read-only, full, locked by another run)."""


def runs_dir(out: str | Path) -> Path:
    """``<parent>/<name>.runs``: where the run folders of the result set ``out`` live."""
    out = Path(out)
    return out.parent / f"{out.name}.runs"


def _os_problem(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _probe_dir(folder: Path, *, name: str, need_bytes: int) -> None:
    """Create and remove a file in ``folder``; check its free space against ``need_bytes``."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".probe.", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ResultSetError(f"{name} {folder}: cannot write there ({_os_problem(exc)})") from None
    if need_bytes > 0:
        st = os.statvfs(folder)
        free = st.f_bavail * st.f_frsize
        if free < need_bytes:
            raise ResultSetError(f"{name} {folder}: {free / 1e6:.0f} MB free, the result needs about "
                                 f"{need_bytes / 1e6:.0f} MB")


def check_writable_file(path: str | Path, *, name: str, need_bytes: int = 0) -> Path:
    """Check, before a run, that the file ``path`` (``--rerun``, ``--video``) can be written later.

    Raises :class:`ResultSetError` when ``path`` is empty, is a folder, or its folder is missing and cannot be
    made, read-only or too full for ``need_bytes``.
    """
    if not str(path).strip():
        raise ResultSetError(f"{name}: empty path")
    p = Path(path)
    if p.is_dir():
        raise ResultSetError(f"{name} {p}: is a folder; give a file name")
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ResultSetError(f"{name} {p}: cannot create its folder {parent} ({_os_problem(exc)})") from None
    _probe_dir(parent, name=name, need_bytes=need_bytes)
    return p


def _symlink_replace(target: str, link: Path) -> None:
    """Point ``link`` at ``target`` (relative) in one atomic step: a new link under a unique name, then
    os.replace over ``link``."""
    tmp = link.parent / f".{link.name}.link-{secrets.token_hex(6)}"
    os.symlink(target, tmp)
    try:
        os.replace(tmp, link)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


class ResultSet:
    """One run's folder and its publication (see the module doc).

    Use as a context manager around the whole run::

        with ResultSet(out, config_hash=h, seed=s, need_bytes=n) as rs:   # probe + lock, before simulating
            ... write files into rs.path ...
            rs.publish(partial=False)

    Leaving the block without :meth:`publish` (an error) removes the incoming folder and leaves the
    previous result as it was.

    Parameters
    ----------
    out : the result-set path ``DIR`` (the symlink users read).
    config_hash, seed : the run's provenance, part of the run id.
    need_bytes : estimated size of the files, checked against the free space (0 = no check).
    keep : how many run folders to keep (≥ 1).
    name : the option that named ``out``, for messages (``"--out"``).
    """

    def __init__(self, out: str | Path, *, config_hash: str, seed: int, need_bytes: int = 0, keep: int = 3,
                 name: str = "--out"):
        if not str(out).strip():
            raise ResultSetError(f"{name}: empty path; give a folder name")
        self.out = Path(out)
        if self.out.name in ("", ".", ".."):
            raise ResultSetError(f"{name} {out}: the result set needs a folder name of its own, not {self.out.name!r}")
        if keep < 1:
            raise ValueError(f"keep must be ≥ 1, got {keep}")
        self.name, self.keep, self.need_bytes = name, int(keep), int(need_bytes)
        self.config_hash, self.seed = str(config_hash), int(seed)
        self.store = runs_dir(self.out)
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        self.run_id = f"{stamp}-{self.config_hash[:8]}-seed{self.seed}-{secrets.token_hex(2)}"
        self.path = self.store / f"{INCOMING}{self.run_id}"
        self.published: Path | None = None
        self._lock_fd: int | None = None

    # ------------------------------------------------------------------ open / close
    def open(self) -> "ResultSet":
        """Probe writability, take the lock, clean what killed runs left, create the incoming folder."""
        out, name = self.out, self.name
        if out.exists() and not out.is_dir():
            raise ResultSetError(f"{name} {out}: is a file, not a folder")
        if out.is_dir() and not out.is_symlink() and any(out.iterdir()) and not (out / SUMMARY_NAME).is_file():
            raise ResultSetError(f"{name} {out}: is a folder that does not hold a shipcast result; "
                                 "choose a new or empty folder")
        try:
            self.store.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultSetError(f"{name} {out}: cannot create {self.store} ({_os_problem(exc)})") from None
        _probe_dir(self.store, name=name, need_bytes=self.need_bytes)
        fd = os.open(self.store / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise ResultSetError(f"{name} {out}: another shipcast run is writing this result set "
                                     f"(lock {self.store / LOCK_NAME}); wait for it or choose another {name}") from None
            raise ResultSetError(f"{name} {out}: cannot lock {self.store / LOCK_NAME} ({_os_problem(exc)})") from None
        self._lock_fd = fd
        for stale in self.store.glob(f"{INCOMING}*"):  # left by a killed run (we hold the lock: nobody writes)
            shutil.rmtree(stale, ignore_errors=True)
        for stale in self.out.parent.glob(f".{self.out.name}.link-*"):
            with contextlib.suppress(OSError):
                stale.unlink()
        self.path.mkdir()
        return self

    def close(self) -> None:
        """Remove an unpublished incoming folder and release the lock."""
        if self.published is None and self.path.exists():
            shutil.rmtree(self.path, ignore_errors=True)
        if self._lock_fd is not None:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> "ResultSet":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ publication
    def _migrate_legacy(self) -> None:
        out = self.out
        if out.is_dir() and not out.is_symlink():
            if any(out.iterdir()):
                dest = self.store / f"legacy-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
                os.rename(out, dest)
                LOG.warning("%s: moved the result of an older shipcast to %s", out, dest)
            else:
                out.rmdir()

    def publish(self, *, partial: bool) -> Path:
        """Rename the incoming folder to its run folder and point ``DIR`` (complete) or ``DIR.partial``
        (partial, when a complete run exists) at it.  Returns the path the user should read."""
        if self._lock_fd is None:
            raise RuntimeError("ResultSet.publish: open() it first")
        final = self.store / self.run_id
        os.rename(self.path, final)
        self.published = final
        self.path = final
        rel = os.path.relpath(final, self.out.parent)
        partial_link = self.out.parent / f"{self.out.name}.partial"
        self._migrate_legacy()
        has_complete = self.out.is_symlink() and self.out.exists()
        if partial and has_complete:
            _symlink_replace(rel, partial_link)
            shown = partial_link
        else:
            _symlink_replace(rel, self.out)
            if not partial and partial_link.is_symlink():
                partial_link.unlink()
            shown = self.out
        self._prune()
        LOG.info("result set %s -> %s%s", shown, final, " (partial)" if partial else "")
        return shown

    def _prune(self) -> None:
        live = {p.resolve() for p in (self.out, self.out.parent / f"{self.out.name}.partial") if p.is_symlink()}
        runs = sorted((p for p in self.store.iterdir() if p.is_dir() and not p.name.startswith(".")),
                      key=lambda p: p.stat().st_mtime, reverse=True)
        for p in runs[self.keep:]:
            if p.resolve() not in live:
                shutil.rmtree(p, ignore_errors=True)


def read_result_set(out: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(summary, arrays) of the result set ``out``, both from the same run folder (``out`` is resolved
    once), checked to belong together: the npz's ``config_hash`` and ``seed`` equal the summary's.

    Raises :class:`ResultSetError` when they do not (a set mixed by hand or by an older shipcast).
    """
    folder = Path(os.path.realpath(out))
    summary = read_summary(folder / SUMMARY_NAME)
    arrays = read_timeseries(folder / TIMESERIES_NAME)
    want: Mapping[str, Any] = {"config_hash": summary.get("config_hash"), "seed": summary.get("meta", {}).get("seed")}
    for key, value in want.items():
        got = arrays.get(key)
        if got is None or value is None or got.item() != value:
            raise ResultSetError(f"{out}: {TIMESERIES_NAME} and {SUMMARY_NAME} are not one result set: {key} "
                                 f"{None if got is None else got.item()!r} against {value!r}")
    return summary, arrays

