"""``shipcast stream`` and :class:`OnlinePredictor`: one line out per line in, bad lines skipped, units and age."""

from __future__ import annotations

import io
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from shipcast.cli import build_parser
from shipcast.cli.data.stream import stream
from shipcast.estimation.online import OnlinePredictor
from shipcast.estimation.protocol import Estimate, EstimatorContext, EstimatorError, EstimatorInfo, Forecast
from shipcast.units import DEG


class Persist:
    """A test estimator: holds the last finite value of each channel, σ = ``sigma`` + horizon, integrity 1."""

    def __init__(self, sigma=0.5):
        self.sigma = float(sigma)

    def start(self, ctx, *, rng):
        self.last = np.full(len(ctx.channels), np.nan)
        return EstimatorInfo(name="persist", estimates=tuple(ctx.outputs), has_sigma=True)

    def update(self, t_s, z):
        ok = ~np.isnan(z)
        self.last[ok] = z[ok]
        return Estimate(mean=self.last.copy(), sigma=np.full(self.last.size, self.sigma), extras={"integrity": 1.0})

    def predict(self, horizons_s):
        h = np.asarray(horizons_s, dtype=float)
        return Forecast(mean=np.tile(self.last, (h.size, 1)), sigma=self.sigma + h[:, None] + 0 * self.last[None])


def _run(argv, text):
    args = build_parser().parse_args(["stream"] + argv)
    out, err = io.StringIO(), io.StringIO()
    rc = stream(args, io.StringIO(text), out, err)
    return rc, [json.loads(line) for line in out.getvalue().splitlines()], err.getvalue()


PLUGIN = ["--estimator", "test_cli_stream:Persist", "--param", "sigma=0.25"]


@pytest.mark.slow
def test_one_output_line_per_good_input_line_in_si_with_age_and_integrity():
    text = "time,ROLL,PITCH\n0.0,1.0,2.0\n0.1,,3.0\n0.2,,\n0.3,4.0,5.0\n"
    rc, lines, err = _run(PLUGIN + ["--columns", "t=time,roll=ROLL,pitch=PITCH", "--units", "roll=deg,pitch=deg",
                                    "--frames", "pitch=ned", "--horizons", "2s,5s"], text)
    assert rc == 0 and err == ""
    assert [ln["t"] for ln in lines] == [0.0, 0.1, 0.2, 0.3]
    # degrees -> rad; NED pitch (bow up) -> shipcast pitch (bow down)
    assert lines[0]["roll"] == pytest.approx(DEG, rel=1e-15)
    assert lines[1]["pitch"] == pytest.approx(-3 * DEG, rel=1e-15)
    # the age of the newest sample used: 0 with data, 0.1 s after the all-empty line's predecessor
    assert lines[1]["age_s"] == 0.0 and lines[2]["age_s"] == pytest.approx(0.1, abs=1e-12)
    assert lines[3]["pred.roll.5s"] == pytest.approx(4 * DEG) and lines[3]["pred.roll.5s.sigma"] == 5.25
    assert lines[0]["integrity"] == 1.0


def test_malformed_lines_are_reported_with_their_number_and_skipped():
    text = ("t,roll\n0,1\n0.1,abc\n0.2\n0,2\n,3\n0.3,4,5\n0.4,5\n")
    rc, lines, err = _run(PLUGIN + ["--columns", "t=t,roll=roll"], text)
    assert rc == 0
    assert [ln["t"] for ln in lines] == [0.0, 0.4]
    msgs = err.splitlines()
    assert msgs[0] == "shipcast stream: line 3: column 'roll': 'abc' is not a number; skipped"
    assert msgs[1] == "shipcast stream: line 4: 1 fields, the header has 2; skipped"
    assert msgs[2] == "shipcast stream: line 5: time stamp 0 s is not after the previous one (0 s); skipped"
    assert msgs[3] == "shipcast stream: line 6: no time stamp in column 't'; skipped"
    assert msgs[4] == "shipcast stream: line 7: 3 fields, the header has 2; skipped"
    assert msgs[5] == "shipcast stream: 5 malformed line(s) skipped"


def test_json_lines_and_utc_stamps():
    text = ('{"ts": "2026-12-15T06:00:00Z", "r": 0.1}\n{"ts": "2026-12-15T06:00:00.5Z", "r": null}\n'
            'not json\n{"ts": "2026-12-15T06:00:01Z", "r": 0.3}\n')
    rc, lines, err = _run(PLUGIN + ["--format", "json", "--columns", "t=ts,roll=r", "--units", "t=utc"], text)
    assert [ln["t"] for ln in lines] == [0.0, 0.5, 1.0]
    assert lines[1]["roll"] == 0.1 and lines[1]["age_s"] == 0.5
    assert "line 3: not JSON" in err


def test_stream_runs_as_a_process_in_a_pipe():
    # the real command line: one flushed line out per line in, exit status 0 at the end of the input
    text = "t,roll\n" + "".join(f"{0.1 * k:.1f},{math.sin(0.1 * k):.6f}\n" for k in range(20))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(__file__), *sys.path])
    proc = subprocess.run([sys.executable, "-m", "shipcast", "stream", "--estimator", "test_cli_stream:Persist",
                           "--columns", "t=t,roll=roll"], input=text, capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert len(proc.stdout.splitlines()) == 20


def test_stream_loads_only_what_it_runs():
    # a stream process's start-up is part of its throughput (issue 13: ≥ 5000 samples per CPU-s over an
    # hour, notes/measured_motions.md): `shipcast stream --estimator identified` builds only its own
    # sub-command and the one estimator it runs, so the other commands' stacks (MuJoCo, the testbench,
    # statsmodels, filterpy, pandas) are never imported.  Checked by module, not by a timing.
    code = ("import sys, io; sys.stdin = io.StringIO('t,roll\\n'); from shipcast.cli import main; "
            "rc = main(['stream', '--estimator', 'identified', '--columns', 't=t,roll=roll']); "
            "heavy = sorted(m for m in ('mujoco', 'statsmodels', 'filterpy', 'pandas', 'shipcast.testbench.run.runner', "
            "'shipcast.estimation.baselines.estimators', 'shipcast.estimation.sea.estimator', 'matplotlib') if m in sys.modules); "
            "print(rc, heavy)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[-2] == "0 []", proc.stdout


def test_bad_options_are_one_line_errors():
    with pytest.raises(ValueError, match=r"--units roll=furlong: unknown unit 'furlong'"):
        _run(PLUGIN + ["--columns", "t=t,roll=roll", "--units", "roll=furlong"], "t,roll\n0,1\n")
    with pytest.raises(ValueError, match=r"<stdin> line 1: the header has no column 'ROLL'"):
        _run(PLUGIN + ["--columns", "t=t,roll=ROLL"], "t,roll\n0,1\n")
    with pytest.raises(EstimatorError, match=r"estimator 'nosuch': not a built-in \(.*identified.*\)"):
        _run(["--estimator", "nosuch", "--columns", "t=t,roll=roll"], "t,roll\n0,1\n")


def test_online_predictor_refuses_time_going_back():
    ctx = EstimatorContext(channels=("roll",), channel_units={"roll": "rad"}, noise_variance={}, dt_s=0.1,
                           outputs=("roll",), group="sway-roll-yaw", speed_m_s=0.0)
    op = OnlinePredictor(Persist(), ctx, horizons_s=[1.0], rng=np.random.default_rng(0))
    op.push(0.0, [0.1])
    with pytest.raises(EstimatorError, match=r"t = 0.0 s is not after the previous one \(0.0 s\)"):
        op.push(0.0, [0.2])


def test_stream_with_a_background_fit_serves_on_and_swaps_at_the_stamped_sample():
    # identified fitted on the first 40 s in a worker thread, in effect 5 s of stream time later: null before
    # 45 s, numbers from the 45 s line on, one output line per input line throughout, and the same lines as
    # the inline fit (fit_worker=inline)
    rng = np.random.default_rng(5)
    t = np.arange(80.0)
    roll = np.sin(0.5 * t) + 0.1 * rng.standard_normal(t.size)
    text = "time,ROLL\n" + "".join(f"{a:.1f},{b:.6f}\n" for a, b in zip(t, roll))
    base = ["--estimator", "identified", "--param", "fit_until=40s", "--param", "swap_after=5s",
            "--param", "structure=modes", "--param", "max_modes=1", "--param", "maxiter=30",
            "--columns", "t=time,roll=ROLL", "--dt", "1s", "--horizons", "2s"]
    rc, lines, err = _run(base, text)
    assert rc == 0 and err == "" and len(lines) == t.size
    assert all(ln["pred.roll.2s"] is None for ln in lines[:45])
    assert all(math.isfinite(ln["pred.roll.2s"]) for ln in lines[45:])
    _, inline, _ = _run(base + ["--param", "fit_worker=inline"], text)
    assert inline == lines


@pytest.mark.parametrize("sigma_none, integrity", [(False, None), (True, 0.5), (False, float("nan"))])
def test_line_format_is_the_json_encoder_text(sigma_none, integrity):
    # reference: the record as a dict through json.dumps (floats by repr, non-finite and missing σ as null)
    from shipcast.cli.data.stream import LineFormat

    ch, labels = ("sway", "roll"), ("2s", "10s")
    rng = np.random.default_rng(1)
    mean, sigma = rng.standard_normal(2), None if sigma_none else np.array([np.inf, 0.1])
    fm, fs = rng.standard_normal((2, 2)), np.array([[np.nan, 1e-300], [-0.0, 3.0]])
    fm[1, 0] = np.nan
    rec = {"t": 12.3, "age_s": 0.0}
    for j, c in enumerate(ch):
        rec[c] = float(mean[j])
        rec[f"{c}.sigma"] = None if sigma is None or not math.isfinite(sigma[j]) else float(sigma[j])
    for h, lab in enumerate(labels):
        for j, c in enumerate(ch):
            rec[f"pred.{c}.{lab}"] = float(fm[h, j]) if math.isfinite(fm[h, j]) else None
            rec[f"pred.{c}.{lab}.sigma"] = float(fs[h, j]) if math.isfinite(fs[h, j]) else None
    rec["nis"] = None
    if integrity is not None:
        rec["integrity"] = integrity if math.isfinite(integrity) else None
    text = LineFormat(ch, labels).line(12.3, 0.0, mean, sigma, fm, fs, None, integrity)
    assert text == json.dumps(rec, separators=(",", ":")) + "\n"


def test_stream_checks_each_line_as_a_run_does():
    """The stream goes through the run's driver: an estimate that is NaN after the estimator declared itself ready
    (Persist is ready at once, and has nothing to hold before the first value) is the driver's one-line error for
    that line, which is skipped; the next line is served."""
    rc, lines, err = _run(PLUGIN + ["--columns", "t=t,roll=roll"], "t,roll\n0,\n1,0.1\n")
    assert rc == 0 and [ln["t"] for ln in lines] == [1.0] and lines[0]["roll"] == 0.1
    assert ("line 2: estimator 'persist': non-finite estimate or forecast after it declared itself ready "
            "(ready_after_s = 0 s) at t = 0 s; skipped") in err


def test_json_stream_refuses_a_mapped_key_the_first_object_lacks():
    # the first object is the stream's header, as the header line of CSV: a mapped key it lacks is a typo in
    # --columns (else `persistence` would print "roll": 0.0 forever), refused before any output line
    text = '{"t": 0, "pitch": 0.1}\n{"t": 0.1, "pitch": 0.2}\n'
    with pytest.raises(ValueError, match=r"<stdin> line 1: the first JSON object has no key 'roll' .*it has t, pitch"):
        _run(PLUGIN + ["--format", "json", "--columns", "t=t,roll=roll"], text)


def test_json_true_and_false_are_not_numbers():
    # float(True) is 1.0 in Python; JSON true is no measurement: the line is malformed and skipped
    text = '{"t": 0, "r": 0.5}\n{"t": 0.1, "r": true}\n{"t": 0.2, "r": false}\n{"t": 0.3, "r": 0.25}\n'
    rc, lines, err = _run(PLUGIN + ["--format", "json", "--columns", "t=t,roll=r"], text)
    assert rc == 0
    assert [ln["t"] for ln in lines] == [0.0, 0.3]
    msgs = err.splitlines()
    assert msgs[0] == "shipcast stream: line 2: column 'r': true is not a number; skipped"
    assert msgs[1] == "shipcast stream: line 3: column 'r': false is not a number; skipped"


@pytest.mark.parametrize("opt, match", [
    (["--dt", "0"], r"--dt 0: the sample period must be a finite time > 0 s"),
    (["--dt=-1s"], r"--dt -1s: the sample period must be a finite time > 0 s"),
    (["--speed=-5kn"], r"--speed -5kn: the ship's speed must be finite and >= 0 m/s"),
])
def test_stream_refuses_a_period_or_speed_out_of_range(opt, match):
    # with `ar`, --dt 0 was a ZeroDivisionError traceback; now refused before the estimator starts
    with pytest.raises(ValueError, match=match):
        _run(["--estimator", "ar", "--columns", "t=t,roll=roll"] + opt, "t,roll\n0,1\n")


def test_stream_cli_exits_2_with_one_line_for_dt_zero_with_ar():
    from shipcast.cli import main

    err = io.StringIO()
    old_in, old_err = sys.stdin, sys.stderr
    sys.stdin, sys.stderr = io.StringIO("t,roll\n0,1\n0.1,2\n"), err
    try:
        rc = main(["stream", "--estimator", "ar", "--dt", "0", "--columns", "t=t,roll=roll"])
    finally:
        sys.stdin, sys.stderr = old_in, old_err
    assert rc == 2
    lines = err.getvalue().splitlines()
    assert lines == ["shipcast stream: error: --dt 0: the sample period must be a finite time > 0 s"]


def test_binary_bytes_in_a_line_are_escaped_and_cut():
    # garbage on stdin (a binary file piped by mistake): the report is one printable line of bounded length
    junk = "".join(chr(c) for c in range(1, 32) if c not in (10, 13)) + "\x7f\x1b[2J" + "x" * 2000
    text = f"t,roll\n0,1\n0.1,{junk}\n"
    rc, lines, err = _run(PLUGIN + ["--columns", "t=t,roll=roll"], text)
    assert rc == 0 and len(lines) == 1
    msg = err.splitlines()[0]
    assert msg.isprintable() and "\x1b" not in msg
    assert len(msg) < 400


class _Discard:
    def write(self, text):
        return len(text)

    def flush(self):
        pass


@pytest.mark.slow
def test_stream_memory_does_not_grow_with_the_stream():
    # lines come from a generator and go to a sink that keeps nothing, through an estimator that keeps nothing
    # either: whatever the peak grows by from 2k to 20k lines is held by the stream loop and the driver.  The
    # allocator's noise stays well under 128 kB; one float per line kept would be 144 kB, a line's text or
    # its output record several MB.  (An estimator's own memory is its business: the AR's is its fit window.)
    import tracemalloc

    estimator = ["--estimator", "test_cli_stream:Persist"]

    def peak(n):
        lines = ("t,roll\n" if i == 0 else f"{0.1 * i:.1f},{math.sin(0.3 * i):.6f}\n" for i in range(n + 1))
        args = build_parser().parse_args(["stream", *estimator, "--columns", "t=t,roll=roll"])
        tracemalloc.start()
        try:
            assert stream(args, lines, _Discard(), io.StringIO()) == 0
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    peak(300)  # imports and first-call caches before measuring
    assert peak(20_000) - peak(2_000) < 128_000


def test_the_stream_ends_with_its_count_of_bad_samples():
    """Two implausible rolls (1088 rad: raw counts; inf) and one pitch: taken as dropouts they are counted per
    channel in one line at the end; refused, each of their lines is named and skipped, and the end counts the
    refusals.  A stream without a bad sample ends silently (test above: err == "")."""
    text = ("time,ROLL,PITCH\n0.0,0.01,0.02\n0.1,1088,0.02\n0.2,0.02,inf\n0.3,inf,0.03\n0.4,0.03,0.04\n")
    argv = PLUGIN + ["--columns", "t=time,roll=ROLL,pitch=PITCH", "--horizons", "2s"]
    rc, lines, err = _run(argv, text)
    assert rc == 0 and len(lines) == 5
    assert [ln["roll"] for ln in lines] == [0.01, 0.01, 0.02, 0.02, 0.03]  # the held value across the dropouts
    last = err.strip().splitlines()[-1]
    assert last == ("shipcast stream: bad samples: 3 taken as dropouts (roll 2, pitch 1), 0 refused "
                    "(--bad-samples dropout)")
    rc, lines, err = _run(argv + ["--bad-samples", "refuse"], text)
    assert rc == 0 and [ln["t"] for ln in lines] == [0.0, 0.4]
    msgs = err.strip().splitlines()
    assert len(msgs) == 4 and all(m.endswith("; skipped") for m in msgs[:3])
    assert "line 3: bad sample: channel 'roll' at t = 0.1 s is 1088" in msgs[0]
    assert msgs[-1] == "shipcast stream: bad samples: 0 taken as dropouts, 3 refused (--bad-samples refuse)"
