"""The file-system foundations: the one atomic-write helper and the root of the on-disk caches.

Every file shipcast writes goes through :func:`atomic_path` or :func:`atomic_write_bytes`.

A file is written to a *unique* temporary name in the destination folder (``tempfile.mkstemp``: a
planted file or symlink under a guessable name is never followed), flushed and fsync'ed, given the
usual permissions (0666 & ~umask, e.g. 0644; mkstemp creates 0600) and moved over the final name with
:func:`os.replace`, which is atomic on POSIX and Windows.  A reader, a Ctrl-C or a SIGKILL therefore
sees the previous complete file or the new complete one, never half a file; on any failure
(KeyboardInterrupt included) the temporary file is removed.
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
from pathlib import Path
from typing import Iterator

from .conventions import ShipcastError

LOG = logging.getLogger(__name__)

__all__ = ["atomic_path", "atomic_write_bytes", "default_file_mode", "ensure_folder", "cache_root"]


def cache_root() -> Path:
    """``$SHIPCAST_CACHE`` if the variable is set, else ``$XDG_CACHE_HOME/shipcast`` (an absolute path, as the XDG
    base-directory specification asks; a relative one is ignored), else ``~/.cache/shipcast``: every on-disk
    cache lives below it (read from the environment at each call)."""
    root = os.environ.get("SHIPCAST_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    return Path(xdg) / "shipcast" if xdg and os.path.isabs(xdg) else Path.home() / ".cache" / "shipcast"


def default_file_mode() -> int:
    """0666 with the process umask applied (0644 under the usual umask 022)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | Path, *, suffix: str | None = None) -> Iterator[Path]:
    """Context manager yielding a unique temporary path beside ``path``; on a clean exit the file
    written there replaces ``path`` atomically, on an exception it is removed.

    ``suffix`` (default: ``path``'s own suffix) is kept on the temporary name for writers that choose
    the format from the extension (matplotlib's ``savefig``, imageio).  The writer may replace the
    file at the yielded path (ffmpeg does); what is there at exit is what is published.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sfx = path.suffix if suffix is None else suffix
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{sfx}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, default_file_mode())
        with open(tmp, "rb") as fh:  # the writer may have closed without syncing
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        # also on KeyboardInterrupt: never leave the temporary file behind
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see the module doc); returns ``path``."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
    return path


def ensure_folder(path: str | Path, *, name: str = "--plots") -> Path:
    """``path`` as an existing, writable folder (created if missing), or a one-line :class:`ShipcastError`
    naming the option ``name``: empty, a file, or a folder that cannot be created or written."""
    if not str(path).strip():
        raise ShipcastError(f"{name}: empty path; give a folder")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ShipcastError(f"{name} {p}: is a file, not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe.", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ShipcastError(f"{name} {p}: cannot write there ({exc.strerror or exc})") from None
    return p
