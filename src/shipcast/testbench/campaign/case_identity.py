"""The identity of an estimator in a sweep's case hash: a version that changes whenever its code does.

A built-in estimator is identified by shipcast's version.  A plugin (``"package.module:Class"`` or
``"path/file.py:Class"``) by the SHA-256 of its source files, read without importing it, and by the
version of the installed distribution its top-level package belongs to, where there is one:

* a package (a folder): every ``*.py`` file under it, with their paths relative to it;
* a top-level module or a plugin file: that file and the other ``*.py`` files beside it (which it may
  import), so editing a helper module makes the case run again rather than keeping a stale result.

A file that is read is hashed each time it is asked for (no cache across calls: a plugin edited between
two sweeps in one process must change the hash).
"""

from __future__ import annotations

import hashlib
import importlib.metadata as md
import importlib.util
from pathlib import Path

__all__ = ["shipcast_version", "plugin_sources", "estimator_version", "MAX_SOURCE_FILES"]

#: at most this many source files are hashed for one plugin (a package larger than this is identified by its
#: distribution's version and the first files in sorted order)
MAX_SOURCE_FILES = 2000


def shipcast_version() -> str:
    try:
        return md.version("shipcast")
    except md.PackageNotFoundError:  # pragma: no cover - running from a source tree without metadata
        return "unknown"


def _py_files(folder: Path, *, recursive: bool) -> list[Path]:
    pattern = "**/*.py" if recursive else "*.py"
    return sorted(p for p in folder.glob(pattern) if p.is_file() and "__pycache__" not in p.parts)


def plugin_sources(module: str) -> tuple[Path | None, list[Path]]:
    """(root, source files) of a plugin's module part: ``"pkg.mod"`` or ``"path/file.py"``.  ``root`` is the
    folder the paths are taken relative to; (None, []) when the module cannot be found (it then fails to
    load in the case itself, which records the error)."""
    p = Path(module)
    if p.suffix == ".py":
        if not p.is_file():
            return None, []
        p = p.resolve()
        return p.parent, _py_files(p.parent, recursive=False)
    top = module.split(".")[0]
    try:
        spec = importlib.util.find_spec(top)  # a top-level name: found, not imported
    except (ImportError, ValueError):
        return None, []
    if spec is None:
        return None, []
    if spec.submodule_search_locations:
        roots = [Path(d) for d in spec.submodule_search_locations]
        files = [f for d in roots for f in _py_files(d, recursive=True)]
        return roots[0].parent, files
    if spec.origin and spec.origin.endswith(".py") and Path(spec.origin).is_file():
        origin = Path(spec.origin).resolve()
        return origin.parent, _py_files(origin.parent, recursive=False)
    return None, []


def _sources_digest(root: Path, files: list[Path]) -> str:
    h = hashlib.sha256()
    for f in files[:MAX_SOURCE_FILES]:
        try:
            rel = f.resolve().relative_to(root.resolve())
        except ValueError:
            rel = f
        h.update(str(rel).encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def estimator_version(kind: str) -> str:
    """The version that identifies ``kind`` in the case hash: shipcast's for a built-in; for a plugin the
    distribution's version (when installed) and ``sha256:`` of its source files (module doc)."""
    if ":" not in kind:
        return shipcast_version()
    module = kind.rpartition(":")[0]
    parts = []
    if not module.endswith(".py"):
        top = module.split(".")[0]
        try:
            parts.append(f"{top} {md.version(top)}")
        except (md.PackageNotFoundError, ValueError):
            pass
    root, files = plugin_sources(module)
    if files:
        parts.append("sha256:" + _sources_digest(root, files))
    return "; ".join(parts) or f"{module} (not found)"
