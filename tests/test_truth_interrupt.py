"""The DD-963 truth loop in chunks (issue 11, items 1, 5, 9): progress from inside the loop, Ctrl-C keeps what
was simulated as a consistent TruthRecord, and keep="sensor" keeps only the sensor instants (same values)."""

import io

import numpy as np
import pytest

from shipcast.truth import SeaConfig, SensorConfig, TruthConfig, TruthInterrupted, simulate
from shipcast.testbench.run.series import SeriesKey

CFG = TruthConfig(group="heave-pitch", fidelity="report-physics", speed=6.4, heading=0.0,
                  sea=SeaConfig(hs=3.0, wm=0.72), duration=60.0,
                  sensors=SensorConfig(channels=("heave", "pitch"), dt=0.1, noise_intensity={"heave": 0.07}))


def test_progress_is_reported_from_inside_the_loop():
    calls = []
    simulate(CFG, np.random.default_rng(1), progress=lambda d, n: calls.append((d, n)), chunk=1000)
    assert calls == [(min(k, 6000), 6000) for k in range(1000, 7000, 1000)]


@pytest.mark.parametrize("keep", ["physics", "sensor"])
def test_ctrl_c_raises_truth_interrupted_with_the_partial_record(keep):
    def stop(done, total):
        if done >= 2500:
            raise KeyboardInterrupt

    with pytest.raises(TruthInterrupted) as info:
        simulate(CFG, np.random.default_rng(1), progress=stop, chunk=500, keep=keep)
    exc = info.value
    assert isinstance(exc, KeyboardInterrupt)  # code that only knows Ctrl-C still treats it as one
    assert exc.steps_done == 2500 and exc.steps_total == 6000 and exc.fraction == pytest.approx(2500 / 6000)
    rec = exc.record
    stride = 10 if keep == "sensor" else 1
    assert rec.t.size == 2500 // stride and rec.qpos.shape == (2500 // stride, 7)
    assert rec.t_meas.size == 250 and all(v.size == 250 for v in rec.measured.values())
    # what was kept is the start of the uninterrupted run with the same chunks, bit for bit (keep="sensor"
    # sums the excitation per chunk, so another chunk length differs by round-off only)
    full = simulate(CFG, np.random.default_rng(1), keep=keep, chunk=500)
    for name in ("heave", "pitch", "eta"):
        np.testing.assert_array_equal(rec.truth[name], full.truth[name][: rec.t.size])
    np.testing.assert_array_equal(rec.measured["heave"], full.measured["heave"][:250])


def test_partial_result_of_an_interrupted_truth():
    from shipcast.testbench.run.runner import Interrupted, run_scenario
    from shipcast.testbench.scenario.overrides import with_overrides
    from shipcast.testbench.scenario.schema import load_scenario

    scn = with_overrides(load_scenario("dd963_hp_ss5_physics"), duration="300s")

    def stop(stage, done, total):
        if stage == "truth" and done >= 15000:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        run_scenario(scn, progress=stop)
    r = info.value.result
    assert isinstance(info.value.__context__, TruthInterrupted)
    # two chunks of 8200 steps (8192 rounded up to whole sensor periods of 10 steps): 16400 of 30000 steps
    assert r.partial and "truth stage at 55 %" in r.partial_reason
    n = r.n_samples
    assert n == 1640 and {len(v) for k, v in r.store.items() if k.on_t} == {n}
    assert {SeriesKey("truth", "heave"), SeriesKey("truth", "pitch"), SeriesKey("meas", "heave"),
            SeriesKey("meas", "pitch"), SeriesKey("truth", "deck.vertical")} <= set(r.store)
    assert r.series("truth_aux", "pose.qpos").shape == (n, 7)
    assert r.meta["seed"] == scn.truth.seed and r.meta["config_hash"] == scn.config_hash()

    def stop_at_once(stage, done, total):
        if stage == "truth":
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        run_scenario(scn, progress=stop_at_once)
    empty = info.value.result
    assert empty.t.size == 0 and "nothing simulated yet" in empty.partial_reason


def test_progress_lines_when_not_on_a_terminal():
    from shipcast.cli.progress import ProgressReporter

    buf = io.StringIO()
    clock = iter(np.arange(0.0, 100.0, 0.5))
    rep = ProgressReporter(stream=buf, tty=False, clock=lambda: float(next(clock)))
    for done in range(0, 100001, 8192):
        rep("truth", done, 100000)
    rep("truth", 100000, 100000)
    lines = buf.getvalue().splitlines()
    pct = [int(ln.split("truth")[1].split("%")[0]) for ln in lines]
    assert pct == sorted(pct) and pct[-1] == 100 and len(lines) == 10  # one line per 10 % crossed
    # the rate counts from the first report: 8192 steps per 0.5 s of the fake clock
    assert "16,384 steps/s" in lines[0]


def test_tty_bar_rate_counts_from_the_first_report():
    pytest.importorskip("tqdm")
    from shipcast.cli.progress import ProgressReporter

    buf = io.StringIO()
    rep = ProgressReporter(stream=buf, tty=True)
    rep("filter", 4096, 36000)  # the first report comes after a chunk of work
    bar = rep._bars["filter"]
    assert bar.n == 4096 and bar.initial == 4096  # so the rate is not 4096 steps / a few microseconds
    rep("filter", 8192, 36000)
    assert bar.n == 8192
    rep.close()


@pytest.mark.parametrize("fidelity", ["model-consistent", "report-physics"])  # the linear and the nonlinear loop
def test_ctrl_c_inside_a_chunk_keeps_the_steps_completed_before_it(monkeypatch, fidelity):
    """Ctrl-C during physics step 1234 (inside the third chunk of 500): the record holds steps 0..1233, the
    start of the uninterrupted run bit for bit."""
    import mujoco

    cfg = TruthConfig(group="heave-pitch", fidelity=fidelity, speed=6.4, heading=0.0, sea=SeaConfig(hs=3.0, wm=0.72),
                      duration=30.0, sensors=None)
    full = simulate(cfg, np.random.default_rng(1), chunk=500)
    real_step2, calls = mujoco.mj_step2, []

    def step2(m, d):
        calls.append(None)
        if len(calls) == 1235:
            raise KeyboardInterrupt
        real_step2(m, d)

    monkeypatch.setattr(mujoco, "mj_step2", step2)
    with pytest.raises(TruthInterrupted) as info:
        simulate(cfg, np.random.default_rng(1), chunk=500)
    rec = info.value.record
    assert info.value.steps_done == 1234 and rec.t.size == 1234 and rec.qpos.shape == (1234, 7)
    np.testing.assert_array_equal(rec.qpos, full.qpos[:1234])
    for name in ("heave", "pitch", "eta"):
        np.testing.assert_array_equal(rec.truth[name], full.truth[name][:1234])
