"""Property-based checks of the builders over the issue's parameter box, and their degenerate cases."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shipcast.models import ModelParameterError, build_model, five_dof, heave_pitch, sway_roll_yaw
from shipcast.units import DEG, FT

params = st.fixed_dictionaries({
    "speed": st.floats(0.0, 35.0).map(lambda v: v * FT),
    "heading": st.floats(10.0, 170.0).map(lambda v: v * DEG),
    "hs": st.floats(1.0, 50.0).map(lambda v: v * FT),
    "wm": st.floats(0.3, 1.5),
})


def _check(model):
    assert model.is_stable(), model.poles().real.max()
    X = model.stationary_covariance()
    assert np.array_equal(X, X.T)
    d = np.sqrt(np.diag(X))
    assert np.all(d > 0)
    corr = X / d[:, None] / d[None, :]
    # positive definite: Cholesky of the correlation matrix (scale-free) succeeds
    np.linalg.cholesky(corr)
    assert all(np.isfinite(v) and v > 0 for k, v in model.rms().items())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params)
def test_heave_pitch_stable_with_pd_covariance(p):
    _check(heave_pitch(**p))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params)
def test_sway_roll_yaw_stable_with_pd_covariance(p):
    _check(sway_roll_yaw(**p))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params)
def test_five_dof_stable_with_pd_covariance(p):
    _check(five_dof(**p))


@pytest.mark.parametrize("heading_deg", [0.0, 180.0, 0.5, 360.0])
def test_lateral_group_in_head_or_following_seas_is_a_clear_error(heading_deg):
    with pytest.raises(ModelParameterError, match="not excited"):
        sway_roll_yaw(speed=5.0, heading=math.radians(heading_deg), hs=3.0, wm=0.7)
    heave_pitch(speed=5.0, heading=math.radians(heading_deg), hs=3.0, wm=0.7)  # vertical group is fine


def test_following_seas_models_are_defined_and_documented():
    m = heave_pitch(speed=10.0, heading=math.pi, hs=3.0, wm=0.9)  # α = −0.92: far past the report's range
    assert m.meta["alpha"] < -0.9 and m.is_stable()
    assert m.meta["omega_o"] > 0 and m.meta["omega_a"] > 0


@pytest.mark.parametrize("kw, msg", [
    (dict(speed=float("nan")), "speed must be finite"),
    (dict(speed=-1.0), r"speed must be ≥ 0 m/s \(the models have no astern case\), got -1\.0"),
    (dict(hs=0.0), "hs .* must be > 0"),
    (dict(hs=-2.0), "hs .* must be > 0"),
    (dict(wm=0.0), "wm .* must be > 0"),
    (dict(wm=float("inf")), r"wm \(modal frequency\) must be finite, got inf"),
    (dict(heading=45.0), "heading must be in radians"),
])
def test_bad_parameters_raise_value_error_naming_them(kw, msg):
    base = dict(speed=5.0, heading=0.8, hs=3.0, wm=0.7)
    base.update(kw)
    with pytest.raises(ValueError, match=msg):
        sway_roll_yaw(**base)


def test_unknown_group():
    with pytest.raises(ValueError, match="group must be one of"):
        build_model("surge", speed=5.0, heading=0.8, hs=3.0, wm=0.7)
