"""The two benchmark cases of docs/benchmarks/plant.md and the alternative integrators.

(a) Fig. 9 initial conditions, free decay, 5 s; (b) G = 1.1 at Omega = 0.9901, particle at rest
against a wall, 20 s. Both on the Table 1 rig, output samples at 1 kHz.

Alternatives a user would pick: ``scipy.integrate.solve_ivp`` with terminal wall events and a
restart after Newton's law, and fixed-step Moreau-Jean time stepping (theta = 1/2) with the
impact law imposed at velocity level on the contacts predicted active.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1, RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.plant import ImpactPlant


@dataclass(frozen=True)
class Case:
    name: str
    rig: RigParameters
    state: tuple[float, float, float, float]
    amplitude: float
    omega: float
    duration: float
    sample_rate: float = 1000.0

    @property
    def segment(self) -> ExcitationSegment:
        return ExcitationSegment(0.0, self.amplitude, 0.0, self.omega)

    def sample_times(self) -> np.ndarray:
        count = round(self.duration * self.sample_rate)
        return np.arange(count + 1) / self.sample_rate


def cases(scale: float = 1.0) -> list[Case]:
    """The two cases; ``scale`` < 1 shortens them (quick runs)."""
    rig = TABLE1
    fig9 = rig.from_normalized_state(*FIG9_NORMALIZED_STATE)
    forced = (0.0, 0.0, rig.b, 0.0)  # q1 - q2 = -b: at rest against a wall
    E, omega = rig.E_from_G(1.1), rig.omega_from_Omega(0.9901)
    return [
        Case("(a) Fig. 9 free decay", rig, fig9, 0.0, 0.0, 5.0 * scale),
        Case("(b) G = 1.1 forced, from a wall", rig, forced, E, omega, 20.0 * scale),
    ]


@dataclass
class Result:
    impact_times: np.ndarray
    q1: np.ndarray  # at case.sample_times()


def run_vines(case: Case) -> Result:
    plant = ImpactPlant(case.rig, PlantState(*case.state))
    if case.amplitude:
        plant.add_segment(case.segment)
    samples = plant.advance_to(case.duration, case.sample_times())
    impacts = [e.t for e in plant.pop_events() if e.type == "impact"]
    return Result(np.array(impacts), samples.q1)


def _impact(rig, y, wall):
    """Newton's law (2) with momentum conservation; particle projected onto the wall."""
    before = y[1] - y[3]
    v1 = y[1] - rig.m * (1.0 + rig.r) * before / (rig.M + rig.m)
    return np.array([y[0], v1, y[0] - wall * rig.b, v1 + rig.r * before])


def run_solve_ivp(case: Case, method: str, rtol: float, max_restarts: int = 2000) -> Result:
    """solve_ivp with terminal events on both gaps and a restart at every impact."""
    rig, seg = case.rig, case.segment
    scale = np.array([rig.b, rig.b * rig.omega0, rig.b, rig.b * rig.omega0])

    def rhs(t, y):
        force = rig.k * (seg.value(t) - y[0]) + rig.c * (seg.rate(t) - y[1])
        return [y[1], force / rig.M, y[3], 0.0]

    def gap_plus(t, y):
        return rig.b - (y[0] - y[2])

    def gap_minus(t, y):
        return rig.b + (y[0] - y[2])

    for event in (gap_plus, gap_minus):
        event.terminal, event.direction = True, -1
    times = case.sample_times()
    q1 = np.full(len(times), np.nan)
    y, t, impacts = np.array(case.state, dtype=float), 0.0, []
    for _ in range(max_restarts):
        sol = solve_ivp(
            rhs,
            (t, case.duration),
            y,
            method=method,
            rtol=rtol,
            atol=rtol * scale,
            events=(gap_plus, gap_minus),
            dense_output=True,
        )
        inside = (times >= t) & (times <= sol.t[-1])
        if inside.any():
            q1[inside] = sol.sol(times[inside])[0]
        if sol.status != 1:
            break
        t = float(sol.t[-1])
        wall = 1 if len(sol.t_events[0]) else -1
        y = _impact(rig, sol.y[:, -1], wall)
        impacts.append(t)
    return Result(np.array(impacts), q1)


def run_moreau_jean(case: Case, h: float, theta: float = 0.5) -> Result:
    """Fixed-step Moreau-Jean: theta-method for the LO, Newton's law on predicted contacts."""
    rig, seg = case.rig, case.segment
    M, m, c, k, b, r = rig.M, rig.m, rig.c, rig.k, rig.b, rig.r
    steps = round(case.duration / h)
    per_sample = round(1.0 / (case.sample_rate * h))
    W = M + h * theta * c + (h * theta) ** 2 * k  # effective mass of the implicit LO step
    q1, v1, q2, v2 = case.state
    samples = [q1]
    impacts = []
    was_active = 0

    def base(t):
        return k * seg.value(t) + c * seg.rate(t)

    f_now = base(0.0)
    for n in range(steps):
        t_next = (n + 1) * h
        f_next = base(t_next)
        force_now = -k * q1 - c * v1 + f_now
        rhs = M * v1 + h * (theta * (-k * (q1 + h * (1 - theta) * v1) + f_next))
        v1_free = (rhs + h * (1 - theta) * force_now) / W
        # predicted gap at mid-step decides the active contact
        u_mid = (q1 + 0.5 * h * v1) - (q2 + 0.5 * h * v2)
        active = 1 if b - u_mid <= 0 else -1 if b + u_mid <= 0 else 0
        if active:
            rate_now = -active * (v1 - v2)
            rate_free = -active * (v1_free - v2)
            impulse = max(0.0, -(rate_free + r * rate_now) / (1 / W + 1 / m))
            v1_next = v1_free - active * impulse / W
            v2_next = v2 + active * impulse / m
            if impulse > 0 and was_active != active:
                impacts.append(t_next)
        else:
            v1_next, v2_next = v1_free, v2
        was_active = active
        q1 += h * (theta * v1_next + (1 - theta) * v1)
        q2 += h * (theta * v2_next + (1 - theta) * v2)
        v1, v2, f_now = v1_next, v2_next, f_next
        if (n + 1) % per_sample == 0:
            samples.append(q1)
    return Result(np.array(impacts), np.array(samples))


def impact_time_error(reference: np.ndarray, times: np.ndarray) -> float:
    """Max over reference impacts of the distance to the nearest computed impact."""
    if len(times) == 0:
        return math.inf
    index = np.clip(np.searchsorted(times, reference), 1, len(times) - 1)
    nearest = np.minimum(np.abs(times[index] - reference), np.abs(times[index - 1] - reference))
    return float(np.max(nearest))
