"""The README's Python quick start runs as written, and its estimator class is the shipped example."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks():
    text = README.read_text()
    start = text.index("## Python quick start")
    return re.findall(r"```python\n(.*?)```", text[start:], flags=re.S)[:2]


def test_quick_start_runs_and_filters_better_than_the_raw_measurement():
    ns: dict = {}
    exec(compile(_blocks()[0], "README quick start", "exec"), ns)
    rec, roll_hat = ns["rec"], ns["roll_hat"]
    err = np.sqrt(np.mean((roll_hat - rec["roll"]) ** 2))
    raw = np.sqrt(np.mean((rec.measurement("roll") - rec["roll"]) ** 2))
    assert err < 0.5 * raw  # the filter removes most of the sensor noise (report: roll error 12 % of the motion)
    assert ns["roll_5s"].shape == (6000,) and 0 < ns["sigma_5s"] < np.std(rec["roll"])


def test_readme_estimator_is_the_example_plugin():
    """The class printed in the README behaves exactly as examples/my_estimator.py (same estimates and forecasts)."""
    from shipcast.estimation.registry import import_file_module
    from shipcast.estimation.protocol import EstimatorContext

    ns: dict = {}
    exec(compile(_blocks()[1], "README estimator", "exec"), ns)
    example = import_file_module(README.parent / "examples" / "my_estimator.py")
    ctx = EstimatorContext(channels=("roll", "pitch"), channel_units={"roll": "rad", "pitch": "rad"},
                           noise_variance={"roll": 1e-6, "pitch": 1e-6}, dt_s=0.1, outputs=("heave", "pitch", "roll"),
                           group="five-dof", speed_m_s=5.0)
    a, b = ns["Smoother"](), example.Smoother()
    ia, ib = a.start(ctx, rng=np.random.default_rng(0)), b.start(ctx, rng=np.random.default_rng(0))
    assert ia == ib and ia.estimates == ("pitch", "roll")
    z = np.random.default_rng(1).normal(size=(50, 2))
    z[7, 0] = np.nan
    for k in range(50):
        np.testing.assert_array_equal(a.update(0.1 * k, z[k]).mean, b.update(0.1 * k, z[k]).mean)
        np.testing.assert_array_equal(a.predict([0.0, 2.0]).mean, b.predict([0.0, 2.0]).mean)
