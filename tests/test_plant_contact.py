"""Certified contact detection: grazing contacts, and property tests against a dense check."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.plant import ImpactPlant

UNDAMPED = RigParameters(c=0.0)


@pytest.mark.parametrize("excess", [1e-6, 1e-10, 1e-12])
def test_grazing_contact_is_found_at_the_analytic_time(excess):
    """q1 = A sin(w0 t), particle at rest at 0: contact iff A >= b, at w0 t = asin(b / A)."""
    rig = UNDAMPED
    amplitude = rig.b * (1.0 + excess)
    plant = ImpactPlant(rig, PlantState(0.0, amplitude * rig.omega0, 0.0, 0.0))
    plant.advance_to(0.5)
    impacts = [e for e in plant.pop_events() if e.type == "impact"]
    assert impacts, "grazing contact missed"
    first = impacts[0]
    w0 = rig.omega0
    phase = math.asin(rig.b / amplitude)
    speed = w0 * math.sqrt(amplitude**2 - rig.b**2)  # |u'| at contact, tiny compared with w0 b
    assert speed < 1e-2 * w0 * rig.b
    # the root is ill-conditioned (gap ~ (t - t_c)^2 near a graze): dt ~ eps b / speed
    assert first.t == pytest.approx(phase / w0, abs=1e-12 + 1e-15 * rig.b / speed)
    assert first.rel_vel_before == pytest.approx(speed, rel=1e-3)
    assert first.wall == 1


@pytest.mark.parametrize("shortfall", [1e-9, 1e-12])
def test_near_miss_is_not_a_contact(shortfall):
    rig = UNDAMPED
    amplitude = rig.b * (1.0 - shortfall)
    plant = ImpactPlant(rig, PlantState(0.0, amplitude * rig.omega0, 0.0, 0.0))
    plant.advance_to(2.0)
    assert not [e for e in plant.pop_events() if e.type == "impact"]


def free_flight_reference(rig, segment, t0, state, t1):
    """Independent DOP853 solution of Eq. (1) with a linearly moving particle."""

    def rhs(t, y):
        force = rig.k * (segment.value(t) - y[0]) + rig.c * (segment.rate(t) - y[1])
        return [y[1], force / rig.M, y[3], 0.0]

    y0 = [state.q1, state.q1_dot, state.q2, state.q2_dot]
    sol = solve_ivp(
        rhs, (t0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-14 * rig.b, dense_output=True
    )
    return sol.sol(np.linspace(t0, t1, 2001))


rigs = st.builds(
    lambda M, ratio, k, zeta, b, r: RigParameters(
        M=M, m=ratio * M, k=k, c=2 * zeta * math.sqrt(k * M), b=b, r=r
    ),
    M=st.floats(0.5, 5.0),
    ratio=st.floats(0.002, 0.3),
    k=st.floats(1e3, 5e4),
    zeta=st.floats(1e-3, 0.1),  # c = 0 at resonance is refused (tested elsewhere)
    b=st.floats(1e-3, 0.03),
    r=st.floats(0.3, 1.0),
)


@settings(max_examples=25, deadline=None)
@given(
    rig=rigs,
    u0=st.floats(-0.99, 0.99),
    q1=st.floats(-3.0, 3.0),
    v1=st.floats(-3.0, 3.0),
    v2=st.floats(-3.0, 3.0),
    G=st.floats(0.0, 3.0),
    Omega=st.floats(0.5, 1.5),
    phase=st.floats(0.0, 2 * math.pi),
)
def test_no_missed_contact_against_dense_independent_check(rig, u0, q1, v1, v2, G, Omega, phase):
    b, w0 = rig.b, rig.omega0
    state = PlantState(q1 * b, v1 * w0 * b, (q1 - u0) * b, v2 * w0 * b)
    segment = ExcitationSegment(0.0, rig.E_from_G(G), phase, rig.omega_from_Omega(Omega))
    plant = ImpactPlant(rig, state)
    plant.add_segment(segment)
    t_end = 30 * 2 * math.pi / w0
    samples = plant.advance_to(t_end, np.linspace(0.0, t_end, 2001))
    events = plant.pop_events()
    assert np.all(np.isfinite(samples.q1)) and np.all(np.isfinite(samples.q2_dot))
    assert np.max(np.abs(samples.q1 - samples.q2)) <= b * (1 + 1e-14)
    starts = [(0.0, state)] + [(e.t, e.state) for e in events if e.type == "impact"]
    times = [e.t for e in events] + [t_end]
    checked = 0
    for t_start, start in starts[:12]:
        later = [e for e in events if e.t > t_start]
        if later and later[0].type != "impact" and later[0].type != "excitation":
            continue  # a stick or summed cascade follows: not a free flight
        t_next = min(t for t in times if t > t_start) if later else t_end
        if t_next - t_start < 1e-9:
            continue
        ref = free_flight_reference(rig, segment, t_start, start, t_next)
        gap = b - np.abs(ref[0] - ref[2])
        assert gap.min() >= -1e-8 * b, "the plant flew through a wall the dense check sees"
        if later and later[0].type == "impact":
            assert gap[-1] <= 1e-8 * b, "the plant reported an impact away from the wall"
        checked += 1
    assert checked >= 1


@settings(max_examples=15, deadline=None)
@given(
    rig=rigs.map(lambda rig: RigParameters(**{**rig.as_dict(), "r": rig.r - 0.3})),
    q1=st.floats(-4.0, 4.0),
    G=st.floats(0.0, 3.0),
    Omega=st.floats(0.5, 1.5),
)
def test_sticking_and_zeno_runs_stay_inside_finite_and_ordered(rig, q1, G, Omega):
    """r in [0, 0.7]: plastic impacts, summed cascades, sticking and separations."""
    plant = ImpactPlant(rig, PlantState(q1 * rig.b, 0.0, q1 * rig.b, 0.0))
    plant.add_segment(ExcitationSegment(0.0, rig.E_from_G(G), 0.0, rig.omega_from_Omega(Omega)))
    t_end = 20 * 2 * math.pi / rig.omega0
    samples = plant.advance_to(t_end, np.linspace(0.0, t_end, 4001))
    events = plant.pop_events()
    assert np.all(np.isfinite(samples.q1)) and np.all(np.isfinite(samples.q2_dot))
    assert np.max(np.abs(samples.q1 - samples.q2)) <= rig.b * (1 + 1e-14)
    times = [e.t for e in events]
    assert times == sorted(times)
    stuck = None
    for e in events:
        if e.type == "stick":
            assert stuck is None
            stuck = e.wall
        elif e.type == "separation":
            assert stuck == e.wall
            stuck = None
        elif e.type == "impact":
            assert stuck is None
