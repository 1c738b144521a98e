"""Headless MP4 video of the hull moving in its sea: MuJoCo's offscreen ``mujoco.Renderer`` over EGL.

This is the one module outside ``shipcast/truth/`` that imports mujoco, and it does so **for rendering
only**: the MjModel and the per-frame poses come from the truth package; nothing here steps physics
(:func:`mujoco.mj_kinematics` only places the bodies at the given ``qpos``).

EGL: set ``MUJOCO_GL=egl`` before Python starts (the CLI does it for you).  If mujoco was already
imported with another backend, :func:`ensure_egl` switches the renderer to mujoco's EGL context.
On a CPU-only machine Mesa's EGL (llvmpipe) renders; on Debian 12 the packages are
``libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri`` (see notes/validation_bench.md).

Frames are written with imageio-ffmpeg (H.264, yuv420p) to a temporary file that is then renamed.
"""

from __future__ import annotations

import logging
import math
import os
import sys
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..fs import atomic_path
from ..io.series_names import named_series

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


def _sea_tiles(field, t: float, *, half_x: float, half_y: float, nx: int, ny: int):
    """Centres (T, 3), rotations (T, 9) and half-sizes (T, 3) of tilted tiles approximating the surface
    η(x, y, t) on an nx × ny grid over [−half_x, half_x] × [−half_y, half_y] (m), and their elevations (T,)."""
    xs = np.linspace(-half_x, half_x, nx + 1)
    ys = np.linspace(-half_y, half_y, ny + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = field.elevation(t, X, Y)  # nodes (nx+1, ny+1)
    zc = 0.25 * (Z[:-1, :-1] + Z[1:, :-1] + Z[:-1, 1:] + Z[1:, 1:])
    dzx = 0.5 * ((Z[1:, :-1] - Z[:-1, :-1]) + (Z[1:, 1:] - Z[:-1, 1:]))
    dzy = 0.5 * ((Z[:-1, 1:] - Z[:-1, :-1]) + (Z[1:, 1:] - Z[1:, :-1]))
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    ex = np.stack([np.full_like(dzx, dx), np.zeros_like(dzx), dzx], -1)
    ey = np.stack([np.zeros_like(dzy), np.full_like(dzy, dy), dzy], -1)
    ez = np.cross(ex, ey)
    ez /= np.linalg.norm(ez, axis=-1, keepdims=True)
    lx = np.linalg.norm(ex, axis=-1)
    ex /= lx[..., None]
    ey2 = np.cross(ez, ex)
    mat = np.stack([ex, ey2, ez], axis=-1).reshape(-1, 9)  # columns: the tile's axes in the world
    cx = 0.5 * (X[:-1, :-1] + X[1:, 1:])
    cy = 0.5 * (Y[:-1, :-1] + Y[1:, 1:])
    centres = np.stack([cx, cy, zc], -1).reshape(-1, 3)
    half = np.stack([0.5 * lx, 0.5 * np.hypot(dy, dzy), np.full_like(lx, 0.02)], -1).reshape(-1, 3)
    return centres, mat, half, zc.ravel()


def _sea_colours(z: np.ndarray, scale: float) -> np.ndarray:
    """RGBA (T, 4): deep blue in the troughs to pale blue-white at the crests."""
    s = np.clip(0.5 + 0.5 * z / max(scale, 1e-9), 0.0, 1.0)[:, None]
    lo, hi = np.array([0.02, 0.12, 0.32]), np.array([0.70, 0.82, 0.92])
    rgb = lo + s * (hi - lo)
    return np.concatenate([rgb, np.ones((len(z), 1))], axis=1).astype(np.float32)


def _overlay(img: np.ndarray, lines: list[str], traces: list[dict], flag: tuple[str, tuple] | None,
             label: str) -> np.ndarray:
    """Text and strip charts drawn on the frame (PIL, which matplotlib already installs)."""
    from PIL import Image, ImageDraw

    im = Image.fromarray(img)
    dr = ImageDraw.Draw(im, "RGBA")
    W, H = im.size
    dr.rectangle([0, 0, W, 14 * len(lines) + 6], fill=(0, 0, 0, 150))
    for i, ln in enumerate(lines):
        dr.text((6, 3 + 14 * i), ln, fill=(255, 255, 255, 255))
    ch_h = max(24, H // 7)
    for j, tr in enumerate(traces):  # one strip per angle: truth, estimate, prediction over a trailing window
        top = H - (len(traces) - j) * (ch_h + 4) - 16
        dr.rectangle([4, top, W - 4, top + ch_h], fill=(0, 0, 0, 140))
        span = tr["span"]
        for name, col in (("truth", (255, 255, 255, 255)), ("est", (255, 210, 0, 255)), ("pred", (255, 70, 70, 255))):
            y = tr.get(name)
            if y is None or len(y) < 2:
                continue
            xs = np.linspace(6, W - 6, len(y))
            ys = top + ch_h / 2 - (ch_h / 2 - 2) * np.clip(y / span, -1, 1)
            pts = [(float(a), float(b)) for a, b in zip(xs, ys) if np.isfinite(b)]
            if len(pts) > 1:
                dr.line(pts, fill=col, width=1)
        dr.text((8, top + 1), tr["title"], fill=(230, 230, 230, 255))
    if flag is not None:
        text, col = flag
        dr.rectangle([W - 8 - 7 * len(text), 4, W - 4, 20], fill=col)
        dr.text((W - 5 - 7 * len(text), 6), text, fill=(0, 0, 0, 255))
    dr.rectangle([0, H - 14, W, H], fill=(0, 0, 0, 150))
    dr.text((4, H - 13), label, fill=(200, 220, 255, 255))
    return np.asarray(im)


def write_result_video(result, path: str | Path, *, seconds: float, t_start: float | None = None, width: int = 640,
                       height: int = 360, grid: tuple[int, int] = (40, 20), chunk: int = 32,
                       horizon_s: float | None = None) -> Path:
    """The run's video: the hull at its true pose in a moving sea, with an overlay.

    * sea: tilted tiles coloured by elevation, moving at the encounter frequencies: the truth's own wave
      components when the Result has them (``extra["sea.*"]``: report physics, realistic sea), else the
      long-crested field rebuilt from the truth's η at the ship (:mod:`shipcast.viz.seafield`; a
      model-consistent truth has only η, from the shaping filter), labelled as such;
    * hull at the recorded pose; its deck drawn as a light plate and the deck point (if set) as a marker;
    * overlay: time, the angles (roll/pitch, or the group's) truth / estimate / prediction at ``horizon_s``
      (default: the scenario's shortest horizon) now and as strips over the last 30 s, and the landing-window
      flag (predicted safe where |prediction| + margin·σ < threshold at every scored horizon ≤ the window).

    ``seconds`` of sea time from ``t_start`` (default: the scoring start) at the pose rate.  Frames are rendered and encoded
    ``chunk`` at a time (one Renderer for the video), so memory does not grow with its length.
    """
    import imageio.v2 as imageio

    ensure_egl()
    import mujoco

    from .seafield import field_from_components, field_from_elevation

    scn = result.scenario
    a, x = named_series(result)
    pt = np.asarray(x["pose.t"], float)
    t0 = scn.scoring.skip_s if t_start is None else float(t_start)
    sel = np.flatnonzero((pt >= t0 - 1e-9) & (pt <= t0 + seconds + 1e-9))
    if sel.size < 2:
        raise VideoError(f"--video: the run has {sel.size} poses in [{t0:g}, {t0 + seconds:g}] s; nothing to render")
    model = result.model_factory()
    qpos_all = x["pose.qpos"]
    t = np.asarray(a["t"], float)
    if "components.omega" in x:  # the truth's own wave components
        field = field_from_components(**{k: x[f"components.{k}"] for k in ("omega", "omega_e", "amplitude", "phase",
                                                                      "heading")})
        eta_scale = 2.0 * math.sqrt(0.5 * float(np.sum(np.square(x["components.amplitude"])))) or 1.0
        label = f"sea: the truth's own {x['components.omega'].size} wave components"
        if scn.truth.sea.changes:
            label += " (at the initial sea state)"
    elif "truth.eta" in a:  # the field from η over the window and 60 s before (so the strips have a sea too)
        w = (t >= pt[sel[0]] - 60.0) & (t <= pt[sel[-1]] + 1.0)
        field = field_from_elevation(t[w], a["truth.eta"][w], speed_m_s=scn.truth.speed_m_s,
                                     heading_rad=scn.truth.sea.heading_rad)
        eta_scale = 2.0 * float(np.std(a["truth.eta"][w])) or 1.0
        label = ("sea: long-crested field rebuilt from the truth's wave elevation at the ship"
                 + (" (shaping-filter eta)" if scn.truth.fidelity == "model-consistent" else ""))
    else:
        field, eta_scale, label = None, 1.0, "sea: no wave data in this run"
    L = float(model.stat.extent)
    width = min(int(width), int(model.vis.global_.offwidth))
    height = min(int(height), int(model.vis.global_.offheight))
    width, height = width - width % 2, height - height % 2
    try:
        renderer = mujoco.Renderer(model, height=height, width=width, max_geom=10000)
    except Exception as exc:  # no EGL device, missing libEGL/libOpenGL, ...
        raise VideoError(f"cannot create an offscreen OpenGL context ({exc}); on Debian install "
                         "libegl1 libopengl0 libegl-mesa0 libgl1-mesa-dri and set MUJOCO_GL=egl") from exc
    data = mujoco.MjData(model)
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "quarter")
    if cam < 0:
        cam = _camera(mujoco, distance=1.5 * L, azimuth=135.0, elevation=-18.0, lookat=(0.0, 0.0, 0.0))
    hull = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    sea_gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "sea_surface")
    nx, ny = grid
    box = mujoco.mjtGeom.mjGEOM_BOX
    angles = [d for d in ("roll", "pitch") if f"truth.{d}" in a] or [d for d in ("yaw",) if f"truth.{d}" in a]
    h = horizon_s if horizon_s is not None else min(scn.predictor.horizons_s)
    lab = f"{h:g}s"
    dp = scn.predictor.deck_point
    fps = 1.0 / float(np.median(np.diff(pt))) if pt.size > 1 else 10.0
    deg = 180.0 / math.pi

    def at(name, tq):
        v = a.get(name)
        return None if v is None else np.interp(tq, t, v, left=np.nan, right=np.nan)

    def frame(i: int) -> np.ndarray:
        tq = float(pt[i])
        data.qpos[:] = qpos_all[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        renderer.update_scene(data, camera=cam)
        sc = renderer.scene
        for fl in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX):
            sc.flags[fl] = 0  # a shadow pass over ~1000 tiles costs more than the frame itself on a CPU renderer
        if sea_gid >= 0:  # the flat plane sinks out of view under the tiles
            for g in sc.geoms[: sc.ngeom]:
                if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.objid == sea_gid:
                    g.rgba[:] = (0.01, 0.06, 0.18, 1.0)
                    g.pos[2] = -3.0 * eta_scale - 1.0
        if field is not None:
            c, m, hs_, z = _sea_tiles(field, tq, half_x=1.6 * L, half_y=0.9 * L, nx=nx, ny=ny)
            col = _sea_colours(z, eta_scale)
            for j in range(len(c)):
                if sc.ngeom >= sc.maxgeom - 4:
                    break
                mujoco.mjv_initGeom(sc.geoms[sc.ngeom], box, hs_[j], c[j], m[j], col[j])
                sc.ngeom += 1
        if hull >= 0 and sc.ngeom < sc.maxgeom - 2:  # the deck: a light plate on the hull, and the deck point
            R = data.xmat[hull].reshape(3, 3)
            p0 = data.xpos[hull]
            fb = 1.3 * 0.04 * L  # freeboard of the visual hull ≈ 1.3 × draft; draft ≈ L/25 for a destroyer
            deck = p0 + R @ np.array([-0.05 * L, 0.0, fb + 0.05])
            mujoco.mjv_initGeom(sc.geoms[sc.ngeom], box, np.array([0.36 * L, 0.035 * L, 0.08]), deck,
                                R.ravel(), np.array([0.85, 0.78, 0.62, 1.0], np.float32))
            sc.ngeom += 1
            if dp is not None:
                ppt = p0 + R @ np.array([dp.x_m, dp.y_m, max(dp.z_m, fb) + 0.3])
                mujoco.mjv_initGeom(sc.geoms[sc.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([0.02 * L, 0, 0]),
                                    ppt, np.eye(3).ravel(), np.array([1.0, 0.45, 0.0, 1.0], np.float32))
                sc.ngeom += 1
        img = renderer.render()
        lines = [f"t = {tq:7.1f} s   {scn.name}"]
        traces = []
        back = (t >= tq - 30.0) & (t <= tq)
        for d in angles:
            tr_, es_, pr_ = at(f"truth.{d}", tq), at(f"est.{d}", tq), at(f"pred.{d}.{lab}", tq)
            lines.append(f"{d:>5}: truth {deg * tr_:+6.2f} deg   estimate {deg * es_:+6.2f}   "
                         f"predicted {h:g} s ago {deg * pr_:+6.2f}" if pr_ is not None else
                         f"{d:>5}: truth {deg * tr_:+6.2f} deg   estimate {deg * (es_ if es_ is not None else np.nan):+6.2f}")
            span = max(3.0 * float(np.nanstd(a[f"truth.{d}"])), 1e-6)
            traces.append({"title": f"{d} (last 30 s): truth white, estimate yellow, {h:g}-s prediction red",
                           "span": span, "truth": a[f"truth.{d}"][back],
                           "est": a[f"est.{d}"][back] if f"est.{d}" in a else None,
                           "pred": a[f"pred.{d}.{lab}"][back] if f"pred.{d}.{lab}" in a else None})
        flag = None
        if dp is not None and "pred.deck.vertical." + lab in a:
            hz = [hh for hh in scn.predictor.horizons_s if hh <= dp.window_s] or [h]
            safe = True
            for hh in hz:
                pz = at(f"pred.deck.vertical.{hh:g}s", tq + hh)
                sz = at(f"pred_sigma.deck.vertical.{hh:g}s", tq + hh)
                if pz is None or not np.isfinite(pz) or abs(pz) + dp.margin_sigma * (sz or 0.0) >= dp.threshold_m:
                    safe = False
            flag = ("LANDING WINDOW: SAFE", (60, 200, 60, 230)) if safe else ("LANDING WINDOW: WAIT", (230, 60, 40, 230))
        return _overlay(img, lines, traces, flag, label)

    path = Path(path)
    try:
        with atomic_path(path, suffix=path.suffix or ".mp4") as tmp:
            with imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                                    macro_block_size=1, ffmpeg_log_level="error") as wr:
                for c0 in range(0, sel.size, chunk):  # frames rendered and encoded a chunk at a time
                    for i in sel[c0:c0 + chunk]:
                        wr.append_data(frame(int(i)))
    finally:
        renderer.close()
    LOG.info("wrote video %s (%d frames, %dx%d)", path, sel.size, width, height)
    return path


def render_result_frame(result, t_s: float, **kw) -> np.ndarray:
    """One frame of :func:`write_result_video` at sea time ``t_s`` (for docs and tests), (H, W, 3) uint8."""
    import tempfile

    import imageio.v2 as imageio

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "one.mp4"
        pt = np.asarray(named_series(result)[1]["pose.t"], float)
        i = int(np.argmin(np.abs(pt - t_s)))
        write_result_video(result, p, t_start=float(pt[i]), seconds=float(pt[min(i + 1, pt.size - 1)] - pt[i]), **kw)
        with imageio.get_reader(p, format="FFMPEG") as rd:
            return np.asarray(rd.get_data(0))
