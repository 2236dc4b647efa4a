"""Backbone extraction on decays produced by the plant core (vines_rig_sim.ImpactPlant).

Two decays from the Fig. 9 initial conditions (v0, w0) = (1.3501, -0.6667), (v0', w0') =
(0.0602, 0.0602): a free decay, and a run forced at G = 1.1, Ω = 0.9901 and switched off at
a zero crossing of e. Expectations: the theory of Secs. 3-6 (first-order in ε) and the exact
identities of the impact model (1)-(2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vines_theory as theory
from vines_decay_analyzer.extraction import DecayData, Impacts, extract_backbone
from vines_decay_analyzer.regimes import flight_speed
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1
from vines_rig_sim.plant import ImpactPlant

EPS, R, LAM = TABLE1.epsilon, TABLE1.R, TABLE1.lam
C2_MIN = float(theory.C2_min(R))
FIG9 = FIG9_NORMALIZED_STATE
PERIOD = 2.0 * math.pi / TABLE1.omega0


def simulate(duration: float, forced_periods: int = 0, G: float = 1.1, Omega: float = 0.9901):
    """Samples at 1 kHz and impacts; forcing e = E sin(ω t) switched off after N periods."""
    plant = ImpactPlant.from_normalized(TABLE1, *FIG9)
    t_off = None
    if forced_periods:
        omega = TABLE1.omega_from_Omega(Omega)
        plant.add_segment(ExcitationSegment(0.0, TABLE1.E_from_G(G), 0.0, omega))
        t_off = forced_periods * 2.0 * math.pi / omega
        plant.add_segment(ExcitationSegment(t_off, 0.0, 0.0, 0.0))
    t = np.arange(1, int(duration * 1000.0) + 1) / 1000.0
    samples = plant.advance_to(t[-1], t)
    impacts = [e for e in plant.pop_events() if e.type == "impact"]
    data = DecayData(
        TABLE1,
        samples.t,
        samples.q1,
        samples.q1_dot,
        samples.q2,
        samples.q2_dot,
        samples.e,
        Impacts(
            t=[e.t for e in impacts],
            wall=[e.wall for e in impacts],
            rel_vel_before=[e.rel_vel_before for e in impacts],
            rel_vel_after=[e.rel_vel_after for e in impacts],
        ),
        G=G if forced_periods else None,
    )
    return data, impacts, t_off


@pytest.fixture(scope="module")
def free_decay():
    data, impacts, _ = simulate(8.0)
    return data, impacts, extract_backbone(data)


@pytest.fixture(scope="module")
def released_decay():
    data, _, t_off = simulate(14.0, forced_periods=60)
    return data, t_off, extract_backbone(data)


def test_flight_speed_is_the_particle_velocity_after_each_impact(free_decay):
    """w - v = -(1 + ε) q2/b exactly, so |w'⁺ - v'| = (1 + ε)|q2'⁺|/(b ω0)."""
    data, impacts, _ = free_decay
    t = np.array([e.t for e in impacts])
    _, _, v_prime, _ = TABLE1.to_normalized_state(data.q1, data.q1_dot, data.q2, data.q2_dot)
    speed = flight_speed(TABLE1, t, data.impacts.rel_vel_after, data.t, v_prime)
    expected = (1 + EPS) * np.abs([e.state.q2_dot for e in impacts]) / (TABLE1.b * TABLE1.omega0)
    np.testing.assert_allclose(speed, expected, rtol=0, atol=2e-3)  # v' interpolated at 1 kHz


def test_release_is_the_scheduled_zero_crossing(released_decay):
    _, t_off, report = released_decay
    assert abs(report.release_time - t_off) < 1e-6
    assert report.G == 1.1


def test_regimes_irregular_then_active_then_inactive(free_decay):
    _, _, report = free_decay
    order = {"irregular": 0, "active": 1, "inactive": 2}
    ranks = [order[p.regime] for p in report.points]
    first_active = ranks.index(1)
    first_inactive = ranks.index(2)
    assert ranks[first_active:first_inactive] == [1] * (first_inactive - first_active)
    assert first_inactive - first_active > 30  # the flow stays on the SIM for > 15 periods
    assert all(p.regime == "inactive" for p in report.points if p.C2 < C2_MIN)
    # starts above C̃_max, where the SIM is unstable: not 2 symmetric impacts per period
    assert report.points[0].C2 > float(theory.C2_max(R))
    assert report.points[0].regime == "irregular"


def test_inactive_tail_is_not_reported_as_backbone(free_decay):
    _, _, report = free_decay
    active = report.active_points
    assert report.sigma_residual.count == len(active)
    assert all(p.C2 >= C2_MIN and p.sigma_theory is not None for p in active)
    # the last active point is within one period of the end of the active phase of (97)
    assert abs(report.active_end_time - report.active_end_time_theory) < PERIOD
    assert report.points[-1].t > report.active_end_time + 3.0  # a long inactive tail exists


@pytest.mark.parametrize("which", ["free_decay", "released_decay"])
def test_active_points_lie_on_the_backbone_within_the_first_order_error(which, request):
    """|σ̂ - σ(66)| = O(ε) while the NES is active, away from the fold at C̃_min where
    dσ/dC̃ of (66) diverges and the two-scale expansion degenerates."""
    report = request.getfixturevalue(which)[-1]
    residual = np.array(
        [p.sigma - p.sigma_theory for p in report.active_points if p.C2 >= 5.0 * C2_MIN]
    )
    assert residual.size >= 5
    assert np.max(np.abs(residual)) < 10.0 * EPS
    assert abs(np.median(residual)) < 5.0 * EPS


def test_envelope_follows_the_numerical_envelope_97(free_decay):
    _, _, report = free_decay
    numerical = report.envelope["numerical_97"]
    assert numerical.count >= 30
    assert abs(numerical.median) < 0.02  # (97) is the first-order envelope
    # (101) drops the √ term of (97): it decays more slowly, so the data lie below it
    assert report.envelope["exponential_101"].median < -0.1


def test_nes_damping_from_the_decay_matches_D_NES_113(free_decay):
    _, _, report = free_decay
    assert report.D_NES_theory == pytest.approx(float(theory.D_NES(EPS, R)))
    assert report.D_NES_measured == pytest.approx(report.D_NES_theory, rel=0.1)
