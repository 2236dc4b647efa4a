"""Closed-form flow against an independent solver, excitation segments, API errors."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vines_msgs_py.excitation import ExcitationError, ExcitationSegment
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1, RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.errors import PlantError
from vines_rig_sim.flow import LinearFlow
from vines_rig_sim.plant import ImpactPlant

WIDE = RigParameters(b=1.0)  # the particle never reaches a wall over these runs


def reference_no_contact(rig, state, segments, times):
    """DOP853 at rtol 1e-12 of Eq. (1) and m q2'' = 0, restarted at every segment start."""

    def rhs_for(seg):
        def rhs(t, y):
            e = seg.value(t)
            e_dot = seg.rate(t)
            q1_ddot = (rig.k * (e - y[0]) + rig.c * (e_dot - y[1])) / rig.M
            return [y[1], q1_ddot, y[3], 0.0]

        return rhs

    y = np.array([state.q1, state.q1_dot, state.q2, state.q2_dot])
    out = []
    bounds = [s.t_start for s in segments[1:]] + [times[-1]]
    t = segments[0].t_start
    for seg, t_next in zip(segments, bounds, strict=True):
        last = t_next == times[-1]
        inside = times[times >= t] if last else times[(times >= t) & (times < t_next)]
        sol = solve_ivp(
            rhs_for(seg),
            (t, t_next),
            y,
            method="DOP853",
            rtol=1e-12,
            atol=1e-15,
            dense_output=True,
        )
        if inside.size:
            out.append(sol.sol(inside))
        y, t = sol.y[:, -1], t_next
    return np.concatenate(out, axis=1)


@pytest.mark.parametrize("forced", [False, True])
def test_matches_solve_ivp_without_contact(forced):
    rig = WIDE
    state = PlantState(0.004, -0.05, 0.0, 0.01)
    omega = rig.omega_from_Omega(0.97)
    segment = ExcitationSegment(0.0, 2e-4 if forced else 0.0, 0.4, omega)
    plant = ImpactPlant(rig, state)
    plant.add_segment(segment)
    times = np.linspace(0.01, 3.0, 300)
    samples = plant.advance_to(3.0, times)
    assert plant.pop_events()[-1].type == "excitation"
    ref = reference_no_contact(rig, state, [segment], times)
    scale = np.max(np.abs(ref[0]))
    np.testing.assert_allclose(samples.q1, ref[0], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(samples.q1_dot, ref[1], rtol=0, atol=1e-10 * scale * rig.omega0)
    np.testing.assert_allclose(samples.q2, ref[2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(samples.e, [segment.value(t) for t in times], atol=1e-18)


def test_future_segments_are_applied_exactly_and_match_solve_ivp():
    rig = WIDE
    omega = rig.omega0
    segs = [
        ExcitationSegment(0.0, 1e-4, 0.0, omega),
        ExcitationSegment(0.4123, 2e-4, 1.0, 0.9 * omega),
        ExcitationSegment(0.9001, 0.0, 0.0, 0.0),
    ]
    plant = ImpactPlant(rig, PlantState(0.0, 0.0, 0.2, 0.0))
    for seg in segs:
        plant.add_segment(seg)  # all queued ahead of time
    times = np.linspace(0.001, 1.5, 400)
    samples = plant.advance_to(1.5, times)
    switches = [e.t for e in plant.pop_events() if e.type == "excitation"]
    assert switches == [s.t_start for s in segs]
    ref = reference_no_contact(rig, PlantState(0.0, 0.0, 0.2, 0.0), segs, times)
    np.testing.assert_allclose(samples.q1, ref[0], atol=1e-10 * np.max(np.abs(ref[0])))


def test_switch_to_rest_at_zero_crossing_keeps_e_and_state_continuous():
    rig = TABLE1
    drive = ExcitationSegment(0.0, rig.E_from_G(1.1), 0.3, rig.omega_from_Omega(0.9901))
    plant = ImpactPlant(rig, PlantState(0.0, 0.0, 0.0, 0.0))
    plant.add_segment(drive)
    plant.advance_to(0.2)
    rest = drive.followed_by_rest(plant.t)
    assert abs(drive.value(rest.t_start)) <= 1e-15 * drive.amplitude
    plant.add_segment(rest)
    delta = 1e-9
    samples = plant.advance_to(0.3, [rest.t_start - delta, rest.t_start, rest.t_start + delta])
    assert np.max(np.abs(np.diff(samples.e))) < 2 * drive.amplitude * drive.omega * delta
    assert np.max(np.abs(np.diff(samples.q1))) < 1e-8 * rig.b
    assert np.max(np.abs(np.diff(samples.q1_dot))) < 1e-6
    # after the switch the LO decays freely from the state it had at the switch
    at_switch = PlantState(samples.q1[1], samples.q1_dot[1], samples.q2[1], samples.q2_dot[1])
    assert samples.e[2] == 0.0
    free = ImpactPlant(rig, at_switch, t0=rest.t_start)
    later = free.advance_to(rest.t_start + delta, [rest.t_start + delta])
    assert later.q1[0] == pytest.approx(samples.q1[2], abs=1e-15)


def test_stepping_in_control_periods_reproduces_one_long_call():
    rig = TABLE1
    seg = ExcitationSegment(0.0, rig.E_from_G(1.1), 0.0, rig.omega_from_Omega(0.9901))
    start = PlantState(*rig.from_normalized_state(*FIG9_NORMALIZED_STATE))
    whole = ImpactPlant(rig, start)
    whole.add_segment(seg)
    whole.advance_to(1.0)
    stepped = ImpactPlant(rig, start)
    stepped.add_segment(seg)
    for n in range(1, 1001):
        stepped.advance_to(n * 1e-3)
    t_whole = [e.t for e in whole.pop_events() if e.type == "impact"]
    t_stepped = [e.t for e in stepped.pop_events() if e.type == "impact"]
    assert len(t_whole) == len(t_stepped) > 10
    np.testing.assert_allclose(t_stepped, t_whole, rtol=0, atol=1e-14)


def test_next_zero_crossing_is_a_zero_of_e():
    seg = ExcitationSegment(1.0, 0.3, 2.0, 7.0)
    for after in (1.0, 1.3, 5.0):
        t = seg.next_zero_crossing(after)
        assert t >= after
        assert abs(seg.value(t)) < 1e-14
        assert t - after <= math.pi / seg.omega + 1e-12


def test_bad_inputs_are_clear_errors():
    with pytest.raises(ExcitationError, match="omega"):
        ExcitationSegment(0.0, 1.0, 0.0, -1.0)
    with pytest.raises(ExcitationError, match="amplitude"):
        ExcitationSegment(0.0, math.nan, 0.0, 1.0)
    with pytest.raises(PlantError, match="critical damping"):
        ImpactPlant(RigParameters(c=1e4))
    with pytest.raises(PlantError, match="exceeds b"):
        ImpactPlant(TABLE1, PlantState(0.0, 0.0, 0.02, 0.0))
    plant = ImpactPlant(TABLE1)
    plant.advance_to(1.0)
    with pytest.raises(PlantError, match="before the plant time"):
        plant.advance_to(0.5)
    with pytest.raises(PlantError, match="before the plant time"):
        plant.add_segment(ExcitationSegment(0.5, 0.0, 0.0, 0.0))
    with pytest.raises(PlantError, match="sample_times"):
        plant.advance_to(2.0, [1.5, 2.5])
    with pytest.raises(PlantError, match="non-decreasing"):
        plant.advance_to(2.0, [1.6, 1.5])
    with pytest.raises(PlantError, match="natural frequency"):
        undamped = ImpactPlant(RigParameters(c=0.0, b=1.0))
        undamped.add_segment(ExcitationSegment(1.0, 1e-3, 0.0, undamped.rig.omega0))


def test_from_normalized_round_trips_the_state():
    rig = TABLE1
    plant = ImpactPlant.from_normalized(rig, *FIG9_NORMALIZED_STATE)
    s = plant.state
    v, w, vp, wp = rig.to_normalized_state(s.q1, s.q1_dot, s.q2, s.q2_dot)
    np.testing.assert_allclose([v, w, vp, wp], list(FIG9_NORMALIZED_STATE), rtol=1e-14)


@pytest.mark.parametrize("s", [1e-13, 1e-9, 1e-6, 1e-3, 0.05, 2.0])
def test_flow_increments_keep_full_relative_accuracy_for_short_flights(s):
    """x(s) - x0 - v0 s and x'(s) - v0 against the same closed form at 40 digits."""
    mpmath = pytest.importorskip("mpmath")
    rig = TABLE1
    flow = LinearFlow(rig.M, rig.c, rig.k, 0.012, -0.4, 1.4e-4, 0.7, 0.99 * rig.omega0)
    curvature, velocity_increment, acceleration, *_ = flow.local(s)
    with mpmath.workdps(40):
        Z, P, lam, mu = (mpmath.mpc(v) for v in (flow.Z, flow.P, flow.lam, flow.mu))
        x0 = (Z + P).real
        v0 = (Z * lam + P * mu).real
        exact_curvature = (Z * mpmath.exp(lam * s) + P * mpmath.exp(mu * s)).real - x0 - v0 * s
        exact_velocity = (Z * lam * mpmath.exp(lam * s) + P * mu * mpmath.exp(mu * s)).real - v0
        exact_acceleration = (
            Z * lam**2 * mpmath.exp(lam * s) + P * mu**2 * mpmath.exp(mu * s)
        ).real
    # relative to the increments' own natural scales (|x''| s^2 / 2 and |x''| s for short s)
    scale = flow.derivative_bound(2, 0.0)
    assert abs(curvature - float(exact_curvature)) <= 1e-14 * scale * min(s * s, 1.0 + s)
    assert abs(velocity_increment - float(exact_velocity)) <= 1e-14 * scale * min(s, 1.0)
    assert acceleration == pytest.approx(float(exact_acceleration), abs=1e-14 * scale)
