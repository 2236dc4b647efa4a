"""Design rules (117)-(123): they must invert (113)/(116) and report what cannot be met."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vines_theory as th
from vines_msgs_py.params import EPSILON_SMALL_LIMIT, TABLE1
from vines_theory.design import DesignError, design_nes

LO = (TABLE1.M, TABLE1.c, TABLE1.k)
D_LO_TABLE1 = TABLE1.c / (2 * math.sqrt(TABLE1.k * TABLE1.M))


@settings(max_examples=60, deadline=None)
@given(
    q1_min=st.floats(1e-4, 0.05),
    ratio=st.floats(th.XI_MIN * 1.01, 40.0),
    extra_damping=st.floats(1e-4, 0.01),
)
def test_design_inverts_113_and_116(q1_min, ratio, extra_damping):
    damping = D_LO_TABLE1 + extra_damping
    result = design_nes(ratio * q1_min, q1_min, damping, LO)
    assert th.xi(result.R_opt) == pytest.approx(ratio, rel=1e-9)  # (118)
    assert result.r_opt == pytest.approx((1 - result.R_opt) / (1 + result.R_opt))  # (119)
    # (117) at the chosen b: the activation threshold is q1_min, the upper border q1_max
    assert result.b * math.sqrt(th.C2_min(result.R_opt)) == pytest.approx(q1_min, rel=1e-12)
    assert result.b * math.sqrt(th.C2_max(result.R_opt)) == pytest.approx(ratio * q1_min, rel=1e-9)
    assert result.b_degenerate and result.b_min == result.b_max == result.b  # ERRATA 12
    # the designed rig has the requested damping ratio (113) with its own eps and lambda
    rig = result.rig(*LO)
    assert th.D_LO_NES(rig.epsilon, rig.lam, rig.R) == pytest.approx(damping, rel=1e-9)
    assert result.decay_rate == pytest.approx(damping * rig.omega0, rel=1e-9)  # (112)


def test_smaller_R_gives_a_range_of_b():
    q1_max, q1_min = 0.03, 0.006
    optimum = design_nes(q1_max, q1_min, 0.01, LO)
    result = design_nes(q1_max, q1_min, 0.01, LO, R=0.8 * optimum.R_opt)
    assert not result.b_degenerate and result.b_min < result.b_max
    assert result.b_min == pytest.approx(q1_max / math.sqrt(th.C2_max(result.R_opt)))
    assert result.b_max == pytest.approx(q1_min / math.sqrt(th.C2_min(result.R_opt)))
    assert not result.warnings
    with pytest.raises(DesignError, match="R_opt"):
        design_nes(q1_max, q1_min, 0.01, LO, R=1.2 * optimum.R_opt)


def test_ratio_below_xi_min_falls_back_with_a_warning():
    result = design_nes(0.9 * th.XI_MIN * 0.01, 0.01, 0.01, LO)
    assert result.R_opt == 1.0 and result.r_opt == 0.0
    assert any("plastic" in w for w in result.warnings)


def test_large_epsilon_warns():
    result = design_nes(0.03, 0.006, 0.05, LO)
    assert result.epsilon > EPSILON_SMALL_LIMIT
    assert any("eps" in w for w in result.warnings)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.03, 0.006, D_LO_TABLE1), "LO's own damping"),
        ((0.03, 0.006, 0.5 * D_LO_TABLE1), "LO's own damping"),
        ((0.006, 0.03, 0.01), "smaller than q1_max"),
        ((0.03, 0.03, 0.01), "smaller than q1_max"),
        ((-0.03, 0.006, 0.01), "q1_max must be"),
        ((0.03, 0.0, 0.01), "q1_min must be"),
        ((0.03, 0.006, float("nan")), "damping must be"),
    ],
)
def test_impossible_requests_raise(args, message):
    with pytest.raises(DesignError, match=message):
        design_nes(*args, LO)


def test_bad_lo_parameters_name_the_parameter():
    with pytest.raises(DesignError, match=r"M must lie in \["):
        design_nes(0.03, 0.006, 0.01, (-1.0, 2.53, 11680.0))
