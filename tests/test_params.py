"""Rig parameter model: Table 1, normalization (3)-(6), (40), round trips, validation."""

import math
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vines_msgs_py.params import (
    TABLE1,
    ParameterError,
    ParameterWarning,
    RigParameters,
)


def test_table1_normalized_values_match_the_paper_table():
    # Table 1 prints eps = 0.0084, lambda = 1.4274, R = 0.2121 (rounded to 4 digits).
    assert round(TABLE1.epsilon, 4) == 0.0084
    assert round(TABLE1.lam, 4) == 1.4274
    assert round(TABLE1.R, 4) == 0.2121


def test_normalized_definitions():
    rig = RigParameters(M=2.0, c=3.0, k=50.0, m=0.1, b=0.02, r=0.5)
    assert rig.epsilon == pytest.approx(0.1 / 2.0)
    assert rig.omega0 == pytest.approx(5.0)
    assert rig.lam == pytest.approx(3.0 / (0.1 * 5.0))
    assert rig.R == pytest.approx(0.5 / 1.5)
    assert rig.G_from_E(0.001) == pytest.approx(0.001 / (0.05 * 0.02))
    assert rig.Omega_from_sigma(rig.sigma_from_Omega(0.97)) == pytest.approx(0.97)
    assert rig.tau_from_t(2.0) == pytest.approx(10.0)


positive = st.floats(1e-2, 1e3, allow_nan=False)  # inside every RANGES entry, with margin


@settings(max_examples=60, deadline=None)
@given(M=positive, c=st.floats(0, 1e2), k=positive, m=positive, b=positive, r=st.floats(0, 1))
def test_physical_normalized_round_trip(M, c, k, m, b, r):
    rig = RigParameters(M=M, c=c, k=k, m=m, b=b, r=r)
    back = RigParameters.from_normalized(
        epsilon=rig.epsilon, lam=rig.lam, omega0=rig.omega0, R=rig.R, M=M, b=b
    )
    for name in ("M", "c", "k", "m", "b", "r"):
        assert getattr(back, name) == pytest.approx(getattr(rig, name), rel=1e-12, abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=4, max_size=4))
def test_state_round_trip_and_barycentric_definition(values):
    q1, q1d, q2, q2d = (x * TABLE1.b for x in values)
    v, w, vp, wp = TABLE1.to_normalized_state(q1, q1d, q2, q2d)
    eps, b, w0 = TABLE1.epsilon, TABLE1.b, TABLE1.omega0
    assert v == pytest.approx(q1 / b + eps * q2 / b, abs=1e-12)
    assert w == pytest.approx(q1 / b - q2 / b, abs=1e-12)
    assert vp == pytest.approx((q1d + eps * q2d) / (b * w0), abs=1e-12)
    back = TABLE1.from_normalized_state(v, w, vp, wp)
    assert np.allclose(back, (q1, q1d, q2, q2d), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("M", 0.0, "M must lie in [1e-06, 1e+07] kg"),
        ("m", -1.0, "m must lie in [1e-06, 1e+07] kg"),
        ("k", -5.0, "k must lie in [0.001, 1e+12] N/m"),
        ("b", 0.0, "b must lie in [1e-09, 1000] m"),
        ("c", -0.1, "c must lie in [0, 1e+10] N s/m"),
        ("k", 1e100, "k must lie in [0.001, 1e+12] N/m, got 1e+100"),
        ("M", 1e-300, "M must lie in [1e-06, 1e+07] kg"),
        ("m", 1e300, "m must lie in [1e-06, 1e+07] kg"),
        ("b", 1e-171, "b must lie in [1e-09, 1000] m"),
        ("c", 1e300, "c must lie in [0, 1e+10] N s/m"),
        ("r", 1.5, "r must lie in [0, 1]"),
        ("r", -0.1, "r must lie in [0, 1]"),
        ("M", math.nan, "M must be finite"),
        ("k", math.inf, "k must be finite"),
        ("b", "wide", "b must be a number"),
    ],
)
def test_bad_parameters_raise_naming_the_parameter(field, value, fragment):
    with pytest.raises(ParameterError, match=re.escape(fragment)):
        RigParameters(**{field: value})


def test_unknown_parameter_is_an_error():
    with pytest.raises(ParameterError, match="unknown rig parameter"):
        RigParameters.from_mapping({"M": 1.0, "mass": 2.0})


def test_analysis_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TABLE1.warn_if_outside_analysis()  # Table 1 is inside the analysis
    with pytest.warns(ParameterWarning, match="plastic"):
        RigParameters(r=0.0).warn_if_outside_analysis()
    with pytest.warns(ParameterWarning, match="not small"):
        RigParameters(m=1.0).warn_if_outside_analysis()


def test_params_file_in_ros_layout(tmp_path):
    from vines_experiment.scene import load_scene

    path = tmp_path / "rig.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    rig:\n      b: 0.02\n"
        "vines_plant:\n  ros__parameters:\n    rig.r: 0.5\n    output.sample_rate: 500.0\n"
    )
    scene = load_scene(path, ["rig.M=4.0"])  # a params file is a scene: the same --set channel
    rig = scene.rig
    assert (rig.b, rig.r, rig.M, rig.k) == (0.02, 0.5, 4.0, TABLE1.k)
    assert scene.sample_rate == 500.0


def test_params_file_errors(tmp_path):
    from vines_experiment.scene import SceneError, load_scene

    with pytest.raises(SceneError, match="no scene file"):
        load_scene(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("vines_plant:\n  rig: {b: 1}\n")
    with pytest.raises(SceneError, match="vines_plant"):
        load_scene(bad)
    bad.write_text("vines_plant:\n  ros__parameters:\n    rig: {cavity: 1}\n")
    with pytest.raises(SceneError, match="cavity"):
        load_scene(bad)


@pytest.mark.parametrize("value", [True, "0.02", None, [0.02]])
def test_only_real_numbers_count_as_numbers(value):
    with pytest.raises(ParameterError, match="b must be a number"):
        RigParameters(b=value)


def test_numpy_scalars_are_numbers():
    rig = RigParameters(M=np.float32(2.0), k=np.int64(50))
    assert (type(rig.M), type(rig.k), rig.M, rig.k) == (float, float, 2.0, 50.0)
