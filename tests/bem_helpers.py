"""A coarse Capytaine box for the tests that need a second, BEM-solved vessel (not a test file itself)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


def box40_netcdf(folder: Path, *, omega=None) -> Path:
    """The package's box barge (``shipcast.hydro.bem_hulls.box_barge``: 40 x 8 x 3 m, CG 1 m below the
    waterline, so surge couples to pitch; no viscous damping, so a lightly damped roll; mesh (16, 4, 4) with a
    lid), solved by Capytaine at ``omega`` rad/s (default 12 frequencies 0.15-2.0) for β 90/135/180°, written
    as ``folder/box40.nc``."""
    pytest.importorskip("capytaine", reason="capytaine not installed (optional 'bem' extra)")
    pytest.importorskip("xarray", reason="xarray not installed (optional 'bem' extra)")
    from shipcast.hydro.formats.bem_hulls import box_barge, export_netcdf, solve

    omega = np.linspace(0.15, 2.0, 12) if omega is None else omega
    path = Path(folder) / "box40.nc"
    export_netcdf(solve(box_barge(), omega=omega), path)
    return path
