"""The estimation package's public names, and an estimator spec of the flat layout (``module:Class`` in scenario
files) loading the class that lives in a subpackage now.  The package's layout and its old module paths are
checked with every other package's in tests/test_package_layout.py."""

from __future__ import annotations

import shipcast.estimation as E
from shipcast.estimation.protocol import load_estimator


def test_the_public_names_resolve():
    for name in E.__all__:
        assert getattr(E, name) is not None, name


def test_an_old_estimator_spec_still_loads():
    est = load_estimator("shipcast.estimation.adaptive:AdaptiveKF", {"window_s": 300.0})
    assert type(est).__module__ == "shipcast.estimation.sea.estimator" and est.config.window_s == 300.0
