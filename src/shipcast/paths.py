"""Where shipcast finds its shipped files: vessel data, scenarios, sweeps and examples.

A wheel carries them inside the package, under ``shipcast/_data/`` (``setup.py`` copies them there at
build time from the repository's ``models/``, ``bench/scenarios/``, ``bench/sweeps/`` and
``examples/``). An editable install (``pip install -e .``) has no copy: the files are read where they
lie in the repository, next to ``src/``. ``$SHIPCAST_MODELS``, when set, names another vessel-data
folder and wins over both.

Shipped scenarios and sweeps are registered by their file name without ``.toml`` (:func:`shipped_scenarios`,
:func:`shipped_sweeps`).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

__all__ = ["models_dir", "model_file", "scenarios_dir", "sweeps_dir", "examples_dir", "shipped_scenarios",
           "shipped_scenario", "shipped_sweeps", "MODELS_ENV"]

#: environment variable naming a vessel-data folder to use instead of the shipped one
MODELS_ENV = "SHIPCAST_MODELS"
#: the folder inside the installed package that a wheel's shipped files go to
PACKAGE_DATA = "_data"
#: shipped folder -> where it lies in the repository (``setup.py`` copies each into ``shipcast/_data/``)
REPO_FOLDERS = {
    "models": ("models",),
    "scenarios": ("bench", "scenarios"),
    "sweeps": ("bench", "sweeps"),
    "examples": ("examples",),
}


def _packaged(kind: str) -> Path | None:
    """``shipcast/_data/<kind>`` in the installed package, if the install carries it (a wheel)."""
    try:
        root = resources.files("shipcast") / PACKAGE_DATA / kind
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - shipcast not importable as a package
        return None
    # a wheel installs as plain files, so the Traversable is a real path; a zip import has no folders to list
    return Path(os.fspath(root)) if isinstance(root, Path) and root.is_dir() else None


def _in_repository(kind: str) -> Path | None:
    """The repository's folder for ``kind`` (an editable install: ``src/shipcast`` beside ``models/``)."""
    for parent in Path(__file__).resolve().parents:
        if (parent / "models" / "dd963").is_dir() and (parent / "bench" / "scenarios").is_dir():
            cand = parent.joinpath(*REPO_FOLDERS[kind])
            return cand if cand.is_dir() else None
    return None


def _shipped(kind: str) -> Path:
    found = _packaged(kind) or _in_repository(kind)
    if found is None:
        where = "/".join(REPO_FOLDERS[kind])
        raise FileNotFoundError(f"cannot find shipcast's shipped {kind} folder: neither the installed package "
                                f"(shipcast/{PACKAGE_DATA}/{kind}) nor a repository checkout ({where}) has it"
                                + (f"; set {MODELS_ENV} to a vessel-data folder" if kind == "models" else ""))
    return found


def models_dir() -> Path:
    """The vessel-data folder: ``$SHIPCAST_MODELS`` if set, else the installed package's, else the repository's."""
    env = os.environ.get(MODELS_ENV)
    if env:
        return Path(env)
    return _shipped("models")


def model_file(*parts: str) -> Path:
    """The vessel-data file ``models_dir()/parts…``; FileNotFoundError naming the path if it is missing."""
    p = models_dir().joinpath(*parts)
    if not p.exists():
        raise FileNotFoundError(f"vessel data file not found: {p}")
    return p


def scenarios_dir() -> Path:
    """The shipped scenario TOML files' folder (the repository's ``bench/scenarios``)."""
    return _shipped("scenarios")


def sweeps_dir() -> Path:
    """The shipped sweep TOML files' folder (the repository's ``bench/sweeps``)."""
    return _shipped("sweeps")


def examples_dir() -> Path:
    """The shipped examples' folder (the repository's ``examples``: plugins a user can copy)."""
    return _shipped("examples")


def shipped_scenarios() -> dict[str, Path]:
    """Every shipped scenario, by name (its file name without ``.toml``), sorted by name."""
    return {p.stem: p for p in sorted(scenarios_dir().glob("*.toml"))}


def shipped_scenario(name: str) -> Path | None:
    """The shipped scenario file registered as ``name``, or None if there is none of that name."""
    return shipped_scenarios().get(name)


def shipped_sweeps() -> dict[str, Path]:
    """Every shipped sweep, by name (its file name without ``.toml``), sorted by name."""
    return {p.stem: p for p in sorted(sweeps_dir().glob("*.toml"))}
