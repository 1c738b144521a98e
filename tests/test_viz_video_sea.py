"""The run video (issue 11, item 10): a moving sea from the truth's η, the hull at its pose, an overlay; and the
long-crested field reproduces the truth's η at the ship."""

import math

import numpy as np
import pytest

from shipcast.viz.seafield import field_from_elevation

mujoco = pytest.importorskip("mujoco")
imageio = pytest.importorskip("imageio.v2")


def test_the_field_reproduces_eta_at_the_ship_and_disperses():
    t = np.arange(0, 200, 0.1)
    w1, w2 = 2 * math.pi * 19 / 200, 2 * math.pi * 35 / 200  # 0.597, 1.10 rad/s: periodic over the window
    eta = 0.8 * np.cos(w1 * t + 0.3) + 0.3 * np.cos(w2 * t)
    f = field_from_elevation(t, eta, speed_m_s=0.0, heading_rad=0.0, g=9.81)
    at_ship = np.array([f.elevation(float(tk), np.zeros(1), np.zeros(1))[0] for tk in t])
    np.testing.assert_allclose(at_ship, eta, atol=1e-9)  # exact at the origin: a Fourier sum of the window
    # one term: a deep-water wave k = ω²/g travelling along d = (−cos φ, sin φ) at the phase speed ω/k
    one = field_from_elevation(t, np.cos(w1 * t), speed_m_s=0.0, heading_rad=math.radians(30), g=9.81)
    j = int(np.argmax(one.amp))
    assert one.omega_e[j] == pytest.approx(w1) and one.k[j] == pytest.approx(w1**2 / 9.81)
    c = w1 / one.k[j]
    d = np.array([-math.cos(math.radians(30)), math.sin(math.radians(30))])
    x, y = np.array([5.0, -40.0]), np.array([12.0, 3.0])
    later = one.elevation(7.0, x + c * 7.0 * d[0], y + c * 7.0 * d[1])
    np.testing.assert_allclose(later, one.elevation(0.0, x, y), atol=1e-9)
    # ahead at speed: the encounter frequency is ω + ω²U cos φ / g (head seas raise it)
    fast = field_from_elevation(t, np.cos(w1 * t), speed_m_s=8.0, heading_rad=0.0, g=9.81)
    w = fast.k[int(np.argmax(fast.amp))] ** 0.5 * 9.81 ** 0.5
    assert w + w**2 * 8.0 / 9.81 == pytest.approx(w1)


@pytest.fixture(scope="module")
def short_run():
    from shipcast.testbench.run.runner import run_scenario
    from shipcast.testbench.scenario.overrides import with_overrides
    from shipcast.testbench.scenario.schema import load_scenario

    scn = with_overrides(load_scenario("dd963_hp_ss5_model"), duration="160s")  # has a deck point
    return run_scenario(scn)


def test_video_frames_move_and_the_sea_is_not_uniform(short_run, tmp_path):
    from shipcast.viz import video

    p = tmp_path / "v.mp4"
    try:
        video.write_result_video(short_run, p, seconds=0.3, width=320, height=180)
    except video.VideoError as exc:  # pragma: no cover - only without EGL libraries
        pytest.skip(f"no EGL: {exc}")
    with imageio.get_reader(p, format="FFMPEG") as rd:
        frames = np.stack([f for f in rd]).astype(float)
    assert len(frames) == 4  # 0.3 s at the 10 Hz pose rate, both ends included
    # the sea band between the overlay's text and its strip chart, left of the hull
    sea = frames[:, int(0.42 * 180):int(0.6 * 180), : int(0.25 * 320)]
    # the old video changed by 0.07/255 per frame on average: a moving sea changes by far more
    change = np.abs(np.diff(sea, axis=0)).mean(axis=(1, 2, 3))
    assert np.all(change > 1.0), change
    assert sea[0].std() > 8.0  # crests and troughs, not a flat plane
    # the overlay: the text band at the top is bright text on a dark band (not the sky's flat colour)
    assert frames[0, :14, :200].std() > 20


def test_video_frame_for_the_docs_shows_the_landing_flag(short_run):
    from shipcast.viz import video

    try:
        f = video.render_result_frame(short_run, 130.0, width=320, height=180)
    except video.VideoError as exc:  # pragma: no cover
        pytest.skip(f"no EGL: {exc}")
    corner = f[4:20, -150:-6].astype(float)  # the flag box, green (safe) or red (wait)
    r, g = corner[..., 0].mean(), corner[..., 1].mean()
    assert abs(r - g) > 40, (r, g)


def test_a_component_truth_gives_its_own_components_to_the_video():
    from shipcast.testbench.run.runner import simulate_truth
    from shipcast.testbench.scenario.overrides import with_overrides
    from shipcast.testbench.scenario.schema import load_scenario
    from shipcast.viz.seafield import field_from_components

    scn = with_overrides(load_scenario("dd963_hp_ss5_physics"), duration="200s")
    td = simulate_truth(scn)
    sea = td.extra
    assert set(sea) == {"components.omega", "components.omega_e", "components.amplitude", "components.phase", "components.heading"}
    assert sea["components.omega"].size == 200  # the scenario's components
    f = field_from_components(**{k.split(".", 1)[1]: v for k, v in sea.items()}, max_terms=10**6)
    # at the ship the field is the truth's own η (sampled at the physics steps the record keeps)
    at_ship = np.array([f.elevation(float(tk), np.zeros(1), np.zeros(1))[0] for tk in td.t[:200]])
    np.testing.assert_allclose(at_ship, td.truth["eta"][:200], atol=1e-9 * np.abs(td.truth["eta"]).max() + 1e-12)
