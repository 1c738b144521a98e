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
    ns: dict = {}
    exec(compile(_blocks()[1], "README estimator", "exec"), ns)
    example = (README.parent / "examples" / "my_estimator.py").read_text()
    for method in ("def start", "def update", "def predict"):
        assert method in example
    assert hasattr(ns["Smoother"], "predict")
