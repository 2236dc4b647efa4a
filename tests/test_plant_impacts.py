"""Impact law (2), energy conservation, no penetration, Zeno and sticking."""

import sys

import numpy as np
import pytest

from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1, RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.errors import PlantError
from vines_rig_sim.plant import ImpactPlant

EPS = sys.float_info.epsilon


def fig9_plant(rig=TABLE1) -> ImpactPlant:
    return ImpactPlant.from_normalized(rig, *FIG9_NORMALIZED_STATE)


def forced_plant(rig=TABLE1) -> ImpactPlant:
    plant = ImpactPlant(rig, PlantState(0.0, 0.0, rig.b, 0.0))  # at rest against a wall
    plant.add_segment(ExcitationSegment(0.0, rig.E_from_G(1.1), 0.0, rig.omega_from_Omega(0.9901)))
    return plant


@pytest.mark.parametrize("make", [fig9_plant, forced_plant])
def test_momentum_and_restitution_at_every_impact(make):
    plant = make()
    rig = plant.rig
    plant.advance_to(3.0)
    impacts = [e for e in plant.pop_events() if e.type == "impact"]
    assert len(impacts) > 20
    delta = 1e-10
    for event in impacts[:40]:
        probe = make()
        probe.advance_to(event.t - delta)
        before = probe.state
        seg = probe.segment
        t = probe.t
        force = rig.k * (seg.value(t) - before.q1) + rig.c * (seg.rate(t) - before.q1_dot)
        probe.advance_to(event.t + delta)
        after = probe.state
        # the impulse is internal: only the spring/damper force (~200 N here, changed by
        # c times the jump of q1') changes M q1' + m q2' across the impact
        momentum = rig.M * before.q1_dot + rig.m * before.q2_dot + force * (probe.t - t)
        impulse = rig.m * abs(after.q2_dot - before.q2_dot)
        assert rig.M * after.q1_dot + rig.m * after.q2_dot == pytest.approx(momentum, abs=1e-9)
        assert impulse > 1e-4
        assert event.rel_vel_before == pytest.approx(before.relative_velocity, abs=1e-7)
        after = event.state
        assert after.relative_velocity == pytest.approx(-rig.r * event.rel_vel_before, rel=4 * EPS)
        assert abs(after.relative_displacement) == pytest.approx(rig.b, rel=4 * EPS)
        assert event.wall * after.relative_displacement > 0


def test_elastic_undamped_free_motion_conserves_energy_over_1000_impacts():
    rig = RigParameters(c=0.0, r=1.0)
    plant = ImpactPlant(rig, PlantState(0.02, 0.0, 0.015, 0.3))
    energy = plant.energy()
    impacts = 0
    while impacts < 1000:
        plant.advance_to(plant.t + 1.0)
        impacts += sum(e.type == "impact" for e in plant.pop_events())
    assert plant.energy() == pytest.approx(energy, rel=1e-12)


@pytest.mark.parametrize("make", [fig9_plant, forced_plant])
def test_no_penetration_at_dense_samples(make):
    plant = make()
    times = np.linspace(0.0, 5.0, 200_001)
    samples = plant.advance_to(5.0, times)
    assert np.all(np.isfinite(samples.q1))
    assert np.max(np.abs(samples.q1 - samples.q2)) <= plant.rig.b * (1 + 8 * EPS)


def test_r03_free_decay_ends_in_sticking_then_separates():
    rig = RigParameters(r=0.3)
    plant = ImpactPlant(rig, PlantState(0.05, 0.0, 0.05, 0.0))
    plant.advance_to(1.0)
    events = plant.pop_events()
    kinds = [e.type for e in events]
    first_stick = kinds.index("stick")
    assert kinds.index("separation", first_stick) > first_stick
    impacts_before = kinds[:first_stick].count("impact")
    assert 3 < impacts_before < 200  # the cascade was summed, not followed forever
    stick, separation = events[first_stick], events[kinds.index("separation", first_stick)]
    assert separation.t > stick.t
    # while sticking the particle rides exactly on the wall
    inside = np.linspace(stick.t, separation.t, 50)[1:-1]
    probe = ImpactPlant(rig, PlantState(0.05, 0.0, 0.05, 0.0))
    samples = probe.advance_to(inside[-1], inside)
    np.testing.assert_allclose(samples.q1 - samples.q2, stick.wall * rig.b, rtol=1e-14)
    np.testing.assert_allclose(samples.q1_dot, samples.q2_dot, rtol=0, atol=1e-15)
    # the pair M + m moves under F = k (e - q1) + c (e' - q1') (e = 0 here); the wall pushes
    # the particle with m F / (M + m), which must point into the cavity while sticking ...
    force = -rig.k * samples.q1 - rig.c * samples.q1_dot
    assert np.all(stick.wall * force > 0.0)
    # ... and vanish at the separation, where it would start to pull
    probe.advance_to(separation.t)
    at_separation = probe.state
    force = -rig.k * at_separation.q1 - rig.c * at_separation.q1_dot
    assert abs(force) <= 1e-12 * rig.k * rig.b


def test_zeno_cascade_is_summed_to_its_geometric_accumulation_point():
    rig = RigParameters(r=0.3)
    plant = ImpactPlant(rig, PlantState(0.05, 0.0, 0.05, 0.0))
    plant.advance_to(1.0)
    events = plant.pop_events()
    first_stick = next(i for i, e in enumerate(events) if e.type == "stick")
    stick = events[first_stick]
    cascade = [e for e in events[:first_stick] if e.type == "impact"][-4:]
    assert all(e.wall == stick.wall for e in cascade)
    # nearly constant wall acceleration: speeds and flight times shrink by r per bounce
    speeds = [abs(e.rel_vel_after) for e in cascade]
    np.testing.assert_allclose(np.array(speeds[1:]) / speeds[:-1], rig.r, rtol=1e-3)
    flights = np.diff([e.t for e in cascade])
    np.testing.assert_allclose(flights[1:] / flights[:-1], rig.r, rtol=1e-3)
    # the rest of the cascade, flights * (r + r^2 + ...), ends where sticking starts
    remaining = flights[-1] * rig.r / (1 - rig.r)
    assert stick.t - cascade[-1].t == pytest.approx(remaining, rel=1e-3)
    assert speeds[-1] ** 2 / rig.b < 1e-10  # the last bounce is below rounding of b


def test_plastic_impact_sticks_at_once():
    rig = RigParameters(r=0.0)
    plant = ImpactPlant(rig, PlantState(0.05, 0.0, 0.05, 0.0))
    plant.advance_to(0.3)
    events = plant.pop_events()
    assert [e.type for e in events[:3]] == ["impact", "stick", "separation"]
    impact, stick = events[0], events[1]
    assert stick.t == impact.t and stick.wall == impact.wall
    assert impact.rel_vel_after == 0.0


def test_particle_at_rest_on_a_wall_without_forcing_sticks_forever():
    plant = ImpactPlant(TABLE1, PlantState(0.0, 0.0, TABLE1.b, 0.0))
    plant.advance_to(100.0)
    assert plant.phase == "stick"
    assert plant.state == PlantState(0.0, 0.0, TABLE1.b, 0.0)


def test_event_cap_is_a_clear_error_not_a_hang():
    plant = fig9_plant()
    plant.max_events_per_call = 5
    with pytest.raises(PlantError, match="more than 5 events"):
        plant.advance_to(5.0)
