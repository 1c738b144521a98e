"""The EGL video path: render a few frames of a small hull-in-a-sea model and encode them as MP4.

The model here is built in the test (a box "hull" on a free joint above a plane "sea"), so the test
exercises only viz/video.py: offscreen mujoco.Renderer over EGL (Mesa llvmpipe on CPU) and imageio-ffmpeg.
"""

import numpy as np
import pytest

from shipcast.viz import video

mujoco = pytest.importorskip("mujoco")

XML = """
<mujoco>
  <visual><global offwidth="160" offheight="120"/></visual>
  <worldbody>
    <light pos="0 0 40" dir="0 0 -1"/>
    <geom name="sea" type="plane" size="60 60 0.1" rgba="0.15 0.35 0.7 1"/>
    <body name="hull" pos="0 0 0">
      <freejoint/>
      <geom type="box" size="16 2 1" rgba="0.8 0.8 0.85 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def _poses(n):
    """Heave and roll the box: qpos = (x, y, z, qw, qx, qy, qz)."""
    q = np.zeros((n, 7))
    t = np.arange(n) * 0.5
    q[:, 2] = 1.5 * np.sin(t)
    roll = 0.35 * np.sin(0.8 * t)
    q[:, 3] = np.cos(roll / 2)
    q[:, 4] = np.sin(roll / 2)
    return q


@pytest.fixture(scope="module")
def frames():
    model = mujoco.MjModel.from_xml_string(XML)
    try:
        return model, video.render_frames(model, _poses(6), width=160, height=120, distance=60.0,
                                          scene_hook=video.sea_level_hook(model, 0.3 * np.arange(6)))
    except video.VideoError as exc:  # pragma: no cover - only without EGL libraries
        pytest.skip(f"no EGL: {exc}")


def test_frames_are_not_blank_and_change(frames):
    _, f = frames
    assert f.shape == (6, 120, 160, 3) and f.dtype == np.uint8
    # not blank: a blank (cleared) frame has one colour; the hull, the shaded sea and the background give contrast and several colours
    for img in f:
        assert img.std() > 10.0
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 8
    # the hull moves: successive frames differ in a visible fraction of the pixels
    diff = np.abs(f[1:].astype(int) - f[:-1].astype(int)).sum(axis=3)
    assert np.all((diff > 30).mean(axis=(1, 2)) > 0.005)


def test_mp4_round_trip(frames, tmp_path):
    imageio = pytest.importorskip("imageio.v2")
    _, f = frames
    p = video.write_video(tmp_path / "hull.mp4", f, fps=10)
    assert p.exists() and p.stat().st_size > 1000
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was renamed away
    with imageio.get_reader(p, format="FFMPEG") as rd:
        back = [im for im in rd]
    assert len(back) == len(f)
    assert back[0].shape == f[0].shape
    # lossy codec: the decoded frame is close to the rendered one on average
    assert np.abs(back[2].astype(int) - f[2].astype(int)).mean() < 12


def test_bad_qpos_shape_is_a_clear_error(frames):
    model, _ = frames
    with pytest.raises(video.VideoError, match=r"qpos must be \(n_frames, 7\)"):
        video.render_frames(model, np.zeros((3, 5)))


def test_egl_is_chosen_even_when_mujoco_was_imported_first(tmp_path):
    """mujoco reads MUJOCO_GL at import; ensure_egl() must still give a working headless renderer."""
    import os
    import subprocess
    import sys

    code = ("import mujoco, numpy as np\n"
            "from shipcast.viz import video\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><light pos=\"0 0 3\"/>"
            "<geom type=\"box\" size=\".5 .2 .1\"/></worldbody></mujoco>')\n"
            "f = video.render_frames(m, np.zeros((2, 0)), width=64, height=48)\n"
            "print(f.shape, float(f.std()))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    if "cannot create an offscreen OpenGL context" in out.stderr:  # pragma: no cover
        pytest.skip("no EGL libraries")
    assert out.returncode == 0, out.stderr
    shape, std = out.stdout.split(")")
    assert shape == "(2, 48, 64, 3" and float(std) > 5.0
