"""Headless MP4 video of the hull moving in its sea: MuJoCo's offscreen ``mujoco.Renderer`` over EGL.

This is the one module outside ``shipcast/truth/`` that imports mujoco, and it does so **for rendering
only**: the MjModel and the per-frame poses come from the truth package; nothing here steps physics
(:func:`mujoco.mj_kinematics` only places the bodies at the given ``qpos``).

EGL: set ``MUJOCO_GL=egl`` before Python starts (the CLI does it for you).  If mujoco was already
imported with another backend, :func:`ensure_egl` switches the renderer to mujoco's EGL context.
On a CPU-only machine Mesa's EGL (llvmpipe) renders; on Debian 12 the packages are
``libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri`` (see docs/validation_bench.md).

Frames are written with imageio-ffmpeg (H.264, yuv420p) to a temporary file that is then renamed.
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..io.atomic import atomic_path

LOG = logging.getLogger(__name__)

__all__ = ["ensure_egl", "render_frames", "sea_level_hook", "write_video", "VideoError"]


class VideoError(RuntimeError):
    """Rendering is not available (no EGL/OpenGL) or the inputs do not fit the model."""


def ensure_egl() -> None:
    """Make ``mujoco.Renderer`` use EGL unless the user chose another backend.

    Sets ``MUJOCO_GL=egl`` (and ``PYOPENGL_PLATFORM=egl``) when unset.  mujoco reads MUJOCO_GL at its
    import; if it is already imported with the default backend, the renderer's context class is
    switched to ``mujoco.egl.GLContext`` (the Renderer looks it up when it is constructed).
    """
    chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    if chosen and chosen != "egl":
        return  # the user asked for glfw/osmesa/...: respect it
    os.environ.setdefault("MUJOCO_GL", "egl")
    if os.environ.get("PYOPENGL_PLATFORM", "egl").lower() != "egl":
        return
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    if "mujoco" in sys.modules:
        try:
            from mujoco.rendering.classic import gl_context
        except ImportError:  # other mujoco layouts read MUJOCO_GL themselves
            return
        if getattr(gl_context, "_MUJOCO_GL", "egl") != "egl":
            from mujoco.egl import GLContext

            gl_context.GLContext = GLContext
            LOG.debug("switched mujoco's renderer to the EGL context")


def _camera(mujoco, *, distance: float, azimuth: float, elevation: float, lookat: Sequence[float]):
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = distance
    cam.azimuth = azimuth
    cam.elevation = elevation
    cam.lookat[:] = lookat
    return cam


def render_frames(model, qpos: np.ndarray, *, width: int = 640, height: int = 360, distance: float | None = None,
                  azimuth: float = 135.0, elevation: float = -18.0, lookat: Sequence[float] = (0.0, 0.0, 0.0),
                  camera: str | None = None, scene_hook: Callable[[object, int], None] | None = None) -> np.ndarray:
    """Render one RGB frame per row of ``qpos``.

    Parameters
    ----------
    model : mujoco.MjModel
        The truth's model (hull body, sea-surface geom).
    qpos : (F, model.nq) array
        Generalised positions per frame (free joint: x, y, z, qw, qx, qy, qz), SI.
    width, height : int
        Frame size in pixels (capped by the model's offscreen buffer).
    distance : float, optional
        Camera distance, m (default 1.5 × the model's extent).
    azimuth, elevation : float
        Camera angles, degrees (MuJoCo's convention).
    camera : str, optional
        Name of a camera in the model (e.g. the truth hull's ``"quarter"``); default a free camera.
    scene_hook : callable(scene, frame_index), optional
        Called after ``update_scene`` to edit the scene (e.g. lift the sea geom to the wave elevation).

    Returns (F, height, width, 3) uint8.
    """
    ensure_egl()
    import mujoco

    qpos = np.asarray(qpos, float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise VideoError(f"qpos must be (n_frames, {model.nq}), got {qpos.shape}")
    width = min(int(width), int(model.vis.global_.offwidth))
    height = min(int(height), int(model.vis.global_.offheight))
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # no EGL device, missing libEGL/libOpenGL, ...
        raise VideoError(f"cannot create an offscreen OpenGL context ({exc}); on Debian install "
                         "libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri and set MUJOCO_GL=egl") from exc
    data = mujoco.MjData(model)
    if camera is not None:
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            raise VideoError(f"camera {camera!r} is not in the model")
    else:
        cam = _camera(mujoco, distance=distance or 1.5 * float(model.stat.extent), azimuth=azimuth,
                      elevation=elevation, lookat=lookat)
    frames = np.empty((len(qpos), height, width, 3), dtype=np.uint8)
    try:
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)  # place bodies; no dynamics
            if camera is not None:
                mujoco.mj_camlight(model, data)  # cameras that track the hull
            renderer.update_scene(data, camera=cam)
            if scene_hook is not None:
                scene_hook(renderer.scene, i)
            frames[i] = renderer.render()
    finally:
        renderer.close()
    return frames


def sea_level_hook(model, eta: np.ndarray, *, geom_name: str = "sea") -> Callable[[object, int], None] | None:
    """A ``scene_hook`` that moves the sea-surface geom named ``geom_name`` to height ``eta[i]`` (m)."""
    import mujoco

    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom_name)
    if gid < 0:
        return None
    eta = np.asarray(eta, float)

    def hook(scene, i):
        for g in scene.geoms[: scene.ngeom]:
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.objid == gid:
                g.pos[2] = model.geom_pos[gid][2] + eta[i]

    return hook


def write_video(path: str | Path, frames: np.ndarray, *, fps: float = 25.0) -> Path:
    """Encode ``frames`` (F, H, W, 3) uint8 as H.264 MP4 at ``fps`` with imageio-ffmpeg; atomic rename."""
    import imageio.v2 as imageio

    path = Path(path)
    # H.264 with yuv420p needs even sizes
    h, w = frames.shape[1] - frames.shape[1] % 2, frames.shape[2] - frames.shape[2] % 2
    with atomic_path(path, suffix=path.suffix or ".mp4") as tmp:
        with imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                pixelformat="yuv420p", macro_block_size=1, ffmpeg_log_level="error") as wr:
            for f in frames:
                wr.append_data(np.ascontiguousarray(f[:h, :w]))
    LOG.info("wrote video %s (%d frames, %dx%d)", path, len(frames), w, h)
    return path


def write_result_video(result, path: str | Path, *, seconds: float, width: int = 640, height: int = 360) -> Path:
    """Render ``seconds`` of sea time of ``result`` from the scoring start at the pose rate and write ``path``."""
    pt = result.extra["pose.t"]
    t0 = result.scenario.scoring.skip_s
    sel = (pt >= t0) & (pt <= t0 + seconds)
    model = result.model_factory()
    qpos = result.extra["pose.qpos"][sel]
    hook = None
    if "truth.eta" in result.arrays:
        eta = np.interp(pt[sel], result.arrays["t"], result.arrays["truth.eta"])
        hook = sea_level_hook(model, eta, geom_name="sea_surface")
    cams = [model.camera(i).name for i in range(model.ncam)]
    frames = render_frames(model, qpos, width=width, height=height,
                           camera="quarter" if "quarter" in cams else None, scene_hook=hook)
    fps = 1.0 / float(np.median(np.diff(pt))) if len(pt) > 1 else 10.0
    return write_video(path, frames, fps=fps)
