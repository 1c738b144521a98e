"""Vessels for the tests that need a second one (not a test file itself): a coarse Capytaine box, and a short
heave-pitch scenario file on any vessel file."""

from __future__ import annotations

import json
import math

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


def vessel_run_scenario(path: Path, vessel_file: Path, *, heading_deg: float, seed: int, noise: str,
                             group: str = "heave-pitch", duration_s: float = 300.0, skip_s: float = 60.0,
                             tp_s: float = 11.0) -> Path:
    """Write a scenario file at ``path``: ``vessel_file`` in ``group`` (heave-pitch by default; sway-roll-yaw
    measures sway, roll and yaw), ``duration_s`` of a long-crested JONSWAP sea (Hs 3.5 m, peak period ``tp_s``) at zero speed
    from ``heading_deg``, realistic-sea truth, the group's motions measured every 0.1 s with ``noise`` (the
    [sensors] noise table's inside, e.g. 'heave = "1e-2m^2", pitch = "3e-6rad^2"'), scored after ``skip_s``."""
    channels = ["heave", "pitch"] if group == "heave-pitch" else ["sway", "roll", "yaw"]
    path.write_text(f'''name = "{path.stem}"
[vessel]
file = "{Path(vessel_file).as_posix()}"
group = "{group}"
[truth]
fidelity = "realistic-sea"
speed = "0m/s"
duration = "{duration_s:g}s"
seed = {seed}
[truth.sea]
spectrum = "jonswap"
hs = "3.5m"
wm = "{2 * math.pi / tp_s:.4f}rad/s"
heading = "{heading_deg:g}deg"
[sensors]
channels = {json.dumps(channels)}
period = "0.1s"
noise = {{ {noise} }}
[scoring]
skip = "{skip_s:g}s"
''')
    return path
