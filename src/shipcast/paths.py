"""Where shipcast finds its vessel data (the repository's ``models/`` folder)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["models_dir", "model_file"]


def models_dir() -> Path:
    """The ``models/`` folder: ``$SHIPCAST_MODELS`` if set, else the repository's.

    shipcast is installed editable (``pip install -e .``), so the data files stay in the
    repository's top-level ``models/`` folder, next to ``src/``.
    """
    env = os.environ.get("SHIPCAST_MODELS")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "models"
        if (cand / "dd963").is_dir():
            return cand
    raise FileNotFoundError("cannot find shipcast's models/ folder; set SHIPCAST_MODELS to its path")


def model_file(*parts: str) -> Path:
    p = models_dir().joinpath(*parts)
    if not p.exists():
        raise FileNotFoundError(f"vessel data file not found: {p}")
    return p
