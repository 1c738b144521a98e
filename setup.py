"""The wheel's build step that pyproject.toml cannot say: the shipped files go into the package.

The repository keeps vessel data in ``models/``, scenarios and sweeps in ``bench/`` and plugins a user can
copy in ``examples/``; a wheel must carry them, so ``build_py`` copies each folder of
``shipcast.paths.REPO_FOLDERS`` into ``shipcast/_data/`` of the build. An editable install copies
nothing: ``shipcast.paths`` reads the files where they lie in the checkout.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


def _paths_module():
    """``src/shipcast/paths.py`` on its own (it needs only the standard library; the package's
    ``__init__`` imports numpy, which the build environment does not have)."""
    spec = importlib.util.spec_from_file_location("_shipcast_paths", HERE / "src" / "shipcast" / "paths.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


PATHS = _paths_module()
JUNK = shutil.ignore_patterns("__pycache__", "*.pyc", ".*")


class BuildPyWithData(build_py):
    """``build_py`` plus a copy of the shipped folders into ``<build_lib>/shipcast/_data/``."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        dest_root = Path(self.build_lib) / "shipcast" / PATHS.PACKAGE_DATA
        for name, parts in PATHS.REPO_FOLDERS.items():
            src_dir = HERE.joinpath(*parts)
            if not src_dir.is_dir():
                raise SystemExit(f"setup.py: the shipped folder {'/'.join(parts)}/ is missing from the source tree")
            dest = dest_root / name
            if dest.exists():
                shutil.rmtree(dest)
            shutil.copytree(src_dir, dest, ignore=JUNK)


setup(cmdclass={"build_py": BuildPyWithData})
