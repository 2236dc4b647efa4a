"""An optional numba kernel of the plant's event loop against the Python plant and DOP853.

The issue's question (docs/benchmarks/plant_numba.md): the pure-Python plant is 34-42x faster
than solve_ivp DOP853 at rtol 1e-10 on the two cases of benchmarks.plant_cases, the target is
100x. This module compiles the same exact event-driven algorithm with numba: the closed-form
flight of Eq. (1) between impacts (vines_rig_sim.flow), the same certified search for the
first root of either gap b -+ (q1 - q2) (vines_rig_sim.contact.GapSearch), the departure rules
at a wall and Newton's restitution law (2) with momentum conserved (ImpactPlant._impact). It
covers what the two cases need: one harmonic excitation segment, free flight and impacts; a
sticking phase or a summed Zeno cascade stops the kernel with an error (the cases have none
after t = 0). Every floating-point operation follows the Python code in the same order, so
impact times should agree to rounding.

Measured, side by side in one run (medians of interleaved repeats, one core):
- agreement of every impact time and of the 1 kHz samples with ``ImpactPlant`` and with the
  mpmath reference of benchmarks.plant_reference (40 digits; ``--no-reference`` skips it);
- run time of the kernel (after a warm-up call), of ``ImpactPlant.advance_to`` over the case
  and of solve_ivp DOP853 at rtol 1e-10 (benchmarks.plant_cases.run_solve_ivp), with 1 kHz
  samples, and in 1 ms control steps with a new excitation segment per step (the closed
  loop's pattern: one kernel call per step);
- the headless closed loop of the paper's experiment (vines simulate's run_scene_loop): the
  share of its wall time spent in the plant, and what it would take with the kernel;
- the costs: numba's import time, the JIT compile time, a cached second process's load time,
  the installed size of numba and llvmlite.

Run it in a separate venv that has numba (the project's venv has none):

    /root/.pyenv/versions/3.11.7/bin/python -m venv /tmp/numba-venv
    /tmp/numba-venv/bin/pip install numba numpy==2.4.6 scipy==1.17.1 mpmath==1.3.0 PyYAML==6.0.4
    cd /work/main && PYTHONPATH=. /tmp/numba-venv/bin/python -m benchmarks.plant_numba [--repeat 7]
"""

from __future__ import annotations

import argparse
import cmath
import cProfile
import dataclasses
import importlib.metadata
import math
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from benchmarks.plant_cases import (
    Case,
    Result,
    cases,
    impact_time_error,
    run_solve_ivp,
)
from benchmarks.plant_speed import plant_run
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.state import PlantState, Samples
from vines_rig_sim.contact import DEPARTURE_NOISE, NOISE, ZENO_HEIGHT, ZENO_NEAR_CONSTANT
from vines_rig_sim.flow import _PHI2_SERIES, _PHI2_SERIES_RADIUS
from vines_rig_sim.plant import (
    CONTACT_TOLERANCE,
    DEFAULT_MAX_EVENTS,
    DEFAULT_MAX_SEARCH_STEPS,
    ImpactPlant,
)

try:
    import numba
except ImportError:  # the project's venv: the module imports, main() says how to run it
    numba = None

CACHE = os.environ.get("VINES_NUMBA_CACHE") == "1"
"""Compile with ``cache=True`` (set by the cache-load measurement's subprocesses)."""


def _jit(function: Callable) -> Callable:
    """numba.njit when numba is installed (cache per ``CACHE``), else the plain function."""
    return numba.njit(cache=CACHE)(function) if numba is not None else function


OK, UNSUPPORTED, STEP_CAP, EVENT_CAP = 0, 1, 2, 3
"""Kernel status codes: done; sticking or a Zeno cascade (not in the kernel); caps exceeded."""
STATUS = {UNSUPPORTED: "sticking or Zeno cascade", STEP_CAP: "search steps", EVENT_CAP: "events"}
IMPACT_COLUMNS = ("t", "wall", "u_dot_before", "u_dot_after", "q1", "q1_dot", "q2", "q2_dot")


# --- the kernel: Eq. (1) in closed form (vines_rig_sim.flow) ------------------------------------
class Forcing(NamedTuple):
    """Constants of Eq. (1) for mass M under e = E sin(phi + omega s) (flow.HarmonicForcing):
    lam = -alpha + i omega_d, mu = i omega, P = gain e_hat."""

    alpha: float
    omega_n: float
    omega_d: float
    lam: complex
    lam2: complex
    mu: complex
    mu2: complex
    omega: float
    amplitude: float
    gain: complex
    span: float
    beat_growth: float


class Flow(NamedTuple):
    """x(s) = Re[Z e^(lam s) + P e^(mu s)] fitted to (x0, v0), with the search's products and
    the rigorous bounds |Z| omega_n^n, |P| omega^n (flow.LinearFlow.fit)."""

    Z: complex
    Z_lam: complex
    Z_lam2: complex
    P: complex
    P_mu: complex
    P_mu2: complex
    e_hat: complex
    abs_Z: float
    abs_P: float
    bound_Z2: float
    bound_Z3: float
    bound_P2: float
    bound_P3: float


@_jit
def make_forcing(mass: float, c: float, k: float, amplitude: float, omega: float) -> Forcing:
    """flow.HarmonicForcing: eigenvalue, harmonic gain (k + i c omega) / (k - mass omega^2 +
    i c omega) and the beat bound's span 2 pi / omega_n (Eq. 1 with the base terms k e + c e')."""
    alpha = c / (2.0 * mass)
    omega_n = math.sqrt(k / mass)
    omega_d = math.sqrt(k / mass - alpha * alpha)
    lam = complex(-alpha, omega_d)
    mu = complex(0.0, omega)
    gain, span, beat_growth = 0j, math.inf, 0.0
    if amplitude != 0.0:
        gain = complex(k, c * omega) / complex(k - mass * omega * omega, c * omega)
        span = 2.0 * math.pi / omega_n
        beat_growth = abs(lam - mu) * span
    return Forcing(
        alpha, omega_n, omega_d, lam, lam * lam, mu, mu * mu, omega, amplitude, gain, span,
        beat_growth,
    )  # fmt: skip


@_jit
def fit(forcing: Forcing, x0: float, v0: float, phase: float) -> Flow:
    """Z and P for x(0) = x0, x'(0) = v0, e_hat = -i E e^(i phase) (flow.LinearFlow.fit)."""
    amplitude = forcing.amplitude
    e_hat = complex(amplitude * math.sin(phase), -amplitude * math.cos(phase))
    P = forcing.gain * e_hat
    P_mu = P * forcing.mu
    re_z = x0 - P.real
    Z = complex(re_z, -(v0 - P_mu.real + forcing.alpha * re_z) / forcing.omega_d)
    abs_Z, abs_P = abs(Z), abs(P)
    omega_n, omega = forcing.omega_n, forcing.omega
    bound_Z2 = abs_Z * omega_n * omega_n
    bound_P2 = abs_P * omega * omega
    return Flow(
        Z, Z * forcing.lam, Z * forcing.lam2, P, P_mu, P * forcing.mu2, e_hat, abs_Z, abs_P,
        bound_Z2, bound_Z2 * omega_n, bound_P2, bound_P2 * omega,
    )  # fmt: skip


@_jit
def expm1_complex(z: complex) -> complex:
    """e^z - 1 without cancellation for small |z| (flow.expm1_complex)."""
    em1 = math.expm1(z.real)
    half_sin = math.sin(0.5 * z.imag)
    real = em1 * math.cos(z.imag) - 2.0 * half_sin * half_sin
    return complex(real, (em1 + 1.0) * math.sin(z.imag))


@_jit
def exp_increments(z: complex, size: float) -> tuple[complex, complex, float]:
    """(e^z - 1, e^z - 1 - z, rounding scale of the latter), size = |z| (flow.exp_increments):
    plain exp from |z| = 1, expm1 below, the Taylor series below the series radius."""
    if size >= 1.0:
        em1 = cmath.exp(z) - 1.0
        return em1, em1 - z, abs(em1) + 1.0 + size
    em1 = expm1_complex(z)
    if size > _PHI2_SERIES_RADIUS:
        return em1, em1 - z, abs(em1) + size
    phi2 = 0j
    for coefficient in _PHI2_SERIES:  # 1/9!, ..., 1/2!: Horner
        phi2 = phi2 * z + coefficient
    phi2 *= z * z
    return em1, phi2, abs(phi2)


@_jit
def beat_bound(acceleration: complex, free_part: float, growth: float, bound2: float, size: float):
    """min(bound2, |A + B| + |A| |lam - mu| span + margin) (flow.beat_bound)."""
    beat = abs(acceleration) + free_part * growth + 1e-12 * size
    return beat if beat < bound2 else bound2


@_jit
def local(forcing: Forcing, flow: Flow, s: float):
    """(x - x0 - v0 s, x' - v0, x'', scale, bound |x''|, bound |x'''|, beat bound) at s
    (flow.LinearFlow.local): two complex exponentials."""
    em1_lam, phi2_lam, scale_lam = exp_increments(forcing.lam * s, forcing.omega_n * s)
    decay = math.exp(-forcing.alpha * s)
    curvature = flow.Z * phi2_lam
    velocity = flow.Z_lam * em1_lam
    acceleration = flow.Z_lam2 * (em1_lam + 1.0)
    scale = flow.abs_Z * scale_lam
    if flow.abs_P:
        em1_mu, phi2_mu, scale_mu = exp_increments(forcing.mu * s, forcing.omega * s)
        curvature += flow.P * phi2_mu
        velocity += flow.P_mu * em1_mu
        acceleration += flow.P_mu2 * (em1_mu + 1.0)
        scale += flow.abs_P * scale_mu
    free_part = flow.bound_Z2 * decay
    bound2 = free_part + flow.bound_P2
    bound3 = flow.bound_Z3 * decay + flow.bound_P3
    size = flow.bound_Z2 + flow.bound_P2
    span_bound2 = beat_bound(acceleration, free_part, forcing.beat_growth, bound2, size)
    return curvature.real, velocity.real, acceleration.real, scale, bound2, bound3, span_bound2


@_jit
def start_taylor(forcing: Forcing, flow: Flow):
    """x''(0), x'''(0), bounds on |x''|, |x'''|, |x''''|, beat bound (LinearFlow.start_taylor)."""
    acceleration = flow.Z_lam2 + flow.P_mu2
    bound2 = flow.bound_Z2 + flow.bound_P2
    return (
        acceleration.real,
        (flow.Z_lam2 * forcing.lam + flow.P_mu2 * forcing.mu).real,
        bound2,
        flow.bound_Z3 + flow.bound_P3,
        flow.bound_Z3 * forcing.omega_n + flow.bound_P3 * forcing.omega,
        beat_bound(acceleration, flow.bound_Z2, forcing.beat_growth, bound2, bound2),
    )


# --- the kernel: certified first root of the gaps (vines_rig_sim.contact) -----------------------
@_jit
def safe_step(g: float, g_rate: float, bound: float) -> float:
    """Largest h with g + g_rate h - bound h^2 / 2 > 0 on [0, h) (contact.safe_step)."""
    if g < 0.0:
        g = 0.0
    if bound <= 0.0:
        return math.inf if g_rate >= 0.0 else g / -g_rate
    root = math.sqrt(g_rate * g_rate + 2.0 * bound * g)
    if g_rate >= 0.0:
        return (g_rate + root) / bound
    return 2.0 * g / (root - g_rate)


@_jit
def certified_step(g, g1, g2, bound2, bound3, h_try) -> float:
    """The larger of the quadratic and the cubic lower bound's safe step (contact)."""
    quadratic = safe_step(g, g1, bound2)
    cubic_curvature = bound3 * h_try / 3.0 - g2
    if quadratic < h_try and cubic_curvature < bound2:
        return min(h_try, safe_step(g, g1, cubic_curvature))
    return quadratic


@_jit
def ulp(x: float) -> float:
    """math.ulp for finite x."""
    x = abs(x)
    return np.nextafter(x, math.inf) - x


@_jit
def newton_is_final(g: float, g1: float, bound2: float, t: float) -> bool:
    """The Newton point locates the unique root ahead to a quarter ulp of t (contact)."""
    if g1 >= 0.0 or 4.0 * bound2 * g >= g1 * g1:
        return False
    return bound2 * g * g <= 0.125 * math.pow(abs(g1), 3.0) * ulp(t)


@_jit
def linear_clearance(offset: float, rate: float) -> float:
    """First s >= 0 where offset + rate s may reach 0 (contact._linear_clearance)."""
    if offset <= 0.0:
        return 0.0
    return math.inf if rate >= 0.0 else offset / -rate


class Search(NamedTuple):
    """A flight's search set-up (contact.GapSearch): gaps at s = 0 and the s up to which the
    global linear bound clears each wall (index 0: wall +1, index 1: wall -1)."""

    u0: float
    rel_v0: float
    gap_plus: float
    gap_minus: float
    clear_plus: float
    clear_minus: float


@_jit
def make_search(flow: Flow, b: float, u0: float, rel_v0: float, q2_0: float, v2: float) -> Search:
    """GapSearch.__init__: g_w(0) = b - w u0 and the clearance of |q1| <= |Z| + |P|."""
    reach = (flow.abs_Z + flow.abs_P) * (1.0 + 1e-12) + 1e-12 * b
    return Search(
        u0, rel_v0, b - u0, b + u0,
        linear_clearance(b - reach + q2_0, v2), linear_clearance(b - reach - q2_0, -v2),
    )  # fmt: skip


@_jit
def next_root(forcing: Forcing, flow: Flow, search: Search, t0: float, s_limit: float, steps: int):
    """(s, wall, steps left) of the first gap root in [0, s_limit], wall 0 if none, -steps if
    the step budget ran out (contact.GapSearch.next_root, the same bounds and order)."""
    u0, rel_v0, span = search.u0, search.rel_v0, forcing.span
    start = start_taylor(forcing, flow)
    s = h_try = 0.0
    while s <= s_limit:
        steps -= 1
        if steps < 0:
            return s, 0.0, -1
        if s:
            curvature, velocity_increment, acceleration, scale, bound2, bound3, span_bound2 = local(
                forcing, flow, s
            )
        else:
            curvature = velocity_increment = scale = 0.0
            acceleration, bound2, bound3, span_bound2 = start[0], start[2], start[3], start[5]
        du = rel_v0 * s + curvature
        near = 1.0 if u0 + du > 0.0 else -1.0
        gap_near, gap_far = (
            (search.gap_plus, search.gap_minus) if near > 0 else (search.gap_minus, search.gap_plus)
        )
        clear_near, clear_far = (
            (search.clear_plus, search.clear_minus)
            if near > 0
            else (search.clear_minus, search.clear_plus)
        )
        g = gap_near - near * du
        g1 = -near * (rel_v0 + velocity_increment)
        g2 = -near * acceleration
        if g1 < 0.0:
            newton = g / -g1 if g > 0.0 else 0.0
            curvature_bound = abs(g2) + 2.0 * bound3 * newton
            reach_bound2 = span_bound2 if 2.0 * newton <= span else bound2
            if curvature_bound > reach_bound2:
                curvature_bound = reach_bound2
            if g <= NOISE * (abs(gap_near) + scale + abs(rel_v0 * s)) or newton_is_final(
                g, g1, curvature_bound, t0 + s
            ):
                return s + newton, near, steps
            if not 0.0 < h_try < newton:
                h_try = newton
        step = certified_step(g, g1, g2, span_bound2, bound3, h_try)
        if step > span:
            step = span
        if step < clear_near - s:
            step = clear_near - s
        far_clear = clear_far - s
        if far_clear < step:
            g_far = gap_far + near * du
            far_bound2 = span_bound2 if step <= span else bound2
            if g_far - step * (g1 + 0.5 * far_bound2 * step) <= 0.0:
                step = max(safe_step(g_far, -g1, far_bound2), far_clear)
        h_try = 4.0 * step
        ahead = s + step
        s = ahead if ahead > s else np.nextafter(s, math.inf)
    return s, 0.0, steps


@_jit
def departure_clear(forcing: Forcing, flow: Flow, wall: float, gap_rate: float, r: float, b: float):
    """contact.departure for a free flight leaving ``wall``: the s up to which that wall's gap
    has no root, or -1.0 where the rules give sticking or a Zeno cascade (not in the kernel)."""
    x2, x3, b2, b3, b4, _ = start_taylor(forcing, flow)
    g2, g3 = -wall * x2, -wall * x3
    if gap_rate > 0.0:
        push = -g2
        if r < 1.0 and push > DEPARTURE_NOISE * b2:
            cascade_time = 2.0 * gap_rate / (push * (1.0 - r))
            small_bounce = gap_rate * gap_rate / (2.0 * push) <= ZENO_HEIGHT * b
            if small_bounce and b3 * cascade_time <= ZENO_NEAR_CONSTANT * push:
                return -1.0
        clear = gap_rate / b2 if b2 > 0.0 else math.inf
        if g2 > 0.0 and b3 > 0.0:
            clear = max(clear, 1.5 * g2 / b3)
        return clear
    if g2 > DEPARTURE_NOISE * b2:
        return 1.5 * g2 / b3 if b3 > 0.0 else math.inf
    if g2 < -DEPARTURE_NOISE * b2:
        return -1.0
    if g3 > DEPARTURE_NOISE * b3:
        return 2.0 * g3 / b4 if b4 > 0.0 else math.inf
    return -1.0


# --- the kernel: the event loop (vines_rig_sim.plant.ImpactPlant.advance_to) ----------------------
@_jit
def state_at(forcing: Forcing, flow: Flow, origin, s: float):
    """(q1, q1', q2, q2') at s of the flight from ``origin`` (phases.FreeFlight.state_at)."""
    q1, v1, q2, v2 = origin
    curvature, velocity_increment, _, _, _, _, _ = local(forcing, flow, s)
    return q1 + v1 * s + curvature, v1 + velocity_increment, q2 + v2 * s, v2


@_jit
def write_samples(out, times, first: int, stop: int, t0: float, forcing, flow, q2_0, v2) -> None:
    """Rows (t, q1, q1', q2, q2', e) of times[first:stop] on one flight (evaluate_samples)."""
    lam, mu = forcing.lam, forcing.mu
    for i in range(first, stop):
        t = times[i]
        s = t - t0
        exp_lam, exp_mu = cmath.exp(lam * s), cmath.exp(mu * s)
        q1 = (flow.Z * exp_lam + flow.P * exp_mu).real
        q1_dot = (flow.Z * lam * exp_lam + flow.P * mu * exp_mu).real
        out[i, 0], out[i, 1], out[i, 2] = t, q1, q1_dot
        out[i, 3], out[i, 4] = 0.0 * q1 + q2_0 + v2 * s, 0.0 * q1_dot + v2
        out[i, 5] = (flow.e_hat * exp_mu).real


@_jit
def search_sorted(times, value: float, right: bool) -> int:
    """numpy.searchsorted(times, value, side="right" if right else "left")."""
    low, high = 0, len(times)
    while low < high:
        middle = (low + high) // 2
        if times[middle] < value or (right and times[middle] == value):
            low = middle + 1
        else:
            high = middle
    return low


@_jit
def record(impacts, count: int, row):
    """Append ``row`` to the impact table (doubling its capacity when full)."""
    if count == impacts.shape[0]:
        grown = np.empty((2 * count, impacts.shape[1]))
        grown[:count] = impacts
        impacts = grown
    for j in range(len(row)):
        impacts[count, j] = row[j]
    return impacts


@_jit
def leave_wall(forcing, params, t: float, state, wall: float, impacts, count: int):
    """Eq. (2) if still approaching (u'+ = -r u'-, M q1' + m q2' conserved), then the flight
    leaving the wall (ImpactPlant._leave_wall, _impact); clear < 0: not a free departure."""
    M, m, b, r = params[0], params[3], params[4], params[5]
    q1, v1, q2, v2 = state
    if wall * (v1 - v2) > 0.0:
        before = v1 - v2
        v1 -= m * (1.0 + r) * before / (M + m)
        v2 = v1 + r * before
        impacts = record(impacts, count, (t, wall, before, v1 - v2, q1, v1, q2, v2))
        count += 1
    flow = fit(forcing, q1, v1, params[7] + params[8] * (t - params[9]))
    search = make_search(flow, b, q1 - q2, v1 - v2, q2, v2)
    clear = departure_clear(forcing, flow, wall, max(-wall * (v1 - v2), 0.0), r, b)
    if wall > 0:  # GapSearch.start_on_wall: this gap starts at exactly 0, no root up to clear
        search = Search(
            search.u0, search.rel_v0, 0.0, search.gap_minus,
            max(search.clear_plus, clear), search.clear_minus,
        )  # fmt: skip
    else:
        search = Search(
            search.u0, search.rel_v0, search.gap_plus, 0.0,
            search.clear_plus, max(search.clear_minus, clear),
        )  # fmt: skip
    return flow, search, (q1, v1, q2, v2), impacts, count, clear


@_jit
def begin_motion(forcing, params, t: float, state, impacts, count: int):
    """The flight from a free state, touching a wall or not (ImpactPlant._begin_motion)."""
    b = params[4]
    q1, v1, q2, v2 = state
    u = q1 - q2
    if b - abs(u) > CONTACT_TOLERANCE * b:
        flow = fit(forcing, q1, v1, params[7] + params[8] * (t - params[9]))
        return flow, make_search(flow, b, u, v1 - v2, q2, v2), state, impacts, count, 0.0
    wall = 1.0 if u > 0.0 else -1.0
    return leave_wall(forcing, params, t, (q1, v1, q1 - wall * b, v2), wall, impacts, count)


@_jit
def kernel(params, state, t_start: float, t_end: float, times):
    """Integrate from ``state`` at t_start to t_end under one segment, free flight and impacts.

    params = (M, c, k, m, b, r, E, phase, omega, segment t_start); ``times`` sorted within
    [t_start, t_end]. Returns (status, impacts (rows of IMPACT_COLUMNS), samples (t, q1, q1',
    q2, q2', e), state at t_end) as ImpactPlant.advance_to would produce them.
    """
    forcing = make_forcing(params[0], params[1], params[2], params[6], params[8])
    impacts, count = np.empty((16, 8)), 0
    samples = np.empty((len(times), 6))
    origin = (state[0], state[1], state[2], state[3])
    t0, next_sample, steps = t_start, 0, DEFAULT_MAX_SEARCH_STEPS
    flow, search, origin, impacts, count, clear = begin_motion(
        forcing, params, t0, origin, impacts, count
    )
    while clear >= 0.0:
        s_limit = t_end - t0
        s, wall, steps = next_root(forcing, flow, search, t0, s_limit, steps)
        if steps < 0 or count > DEFAULT_MAX_EVENTS:
            return (STEP_CAP if steps < 0 else EVENT_CAP), impacts[:count], samples, state
        final = wall == 0.0 or s > s_limit
        t_stop = t_end if final else t0 + s
        stop = search_sorted(times, t_stop, final)
        if stop > next_sample:
            write_samples(
                samples, times, next_sample, stop, t0, forcing, flow, origin[2], origin[3]
            )
            next_sample = stop
        if final:
            end = state_at(forcing, flow, origin, t_end - t0)
            return OK, impacts[:count], samples, np.array(end)
        q1, v1, _, v2 = state_at(forcing, flow, origin, t_stop - t0)
        t0 = t_stop
        flow, search, origin, impacts, count, clear = leave_wall(
            forcing, params, t0, (q1, v1, q1 - wall * params[4], v2), wall, impacts, count
        )
    return UNSUPPORTED, impacts[:count], samples, state


# --- the kernel driven from Python ---------------------------------------------------------------
def kernel_params(case: Case, t_start: float = 0.0) -> np.ndarray:
    """The kernel's parameter vector for ``case`` with its segment restarted at ``t_start``."""
    rig, segment = case.rig, case.segment
    phase = segment.phase_at(t_start)
    return np.array(
        [rig.M, rig.c, rig.k, rig.m, rig.b, rig.r, segment.amplitude, phase, segment.omega, t_start]
    )


def checked(status: int) -> None:
    if status != OK:
        raise RuntimeError(f"numba kernel stopped: {STATUS[status]}")


def run_numba(case: Case, sample_rate: float = 1000.0) -> Result:
    """The whole case in one kernel call (as ImpactPlant.advance_to in plant_speed)."""
    times = case.sample_times() if sample_rate else np.empty(0)
    status, impacts, samples, _ = kernel(
        kernel_params(case), np.array(case.state), 0.0, case.duration, times
    )
    checked(status)
    return Result(impacts[:, 0].copy(), samples[:, 1].copy())


def numba_steps(case: Case, control_step: float = 1e-3) -> Result:
    """One kernel call per control step, a new segment each step, one sample at its end; per
    step also the objects an adopted plant's API would take and hand back (the segment, a
    Samples, the PlantState), so that the cost compares with :func:`python_steps`."""
    params, state, times = kernel_params(case), np.array(case.state), np.empty(1)
    segment = case.segment
    impact_times, q1 = [], []
    for n in range(round(case.duration / control_step)):
        t_n, t_next = n * control_step, (n + 1) * control_step
        step = ExcitationSegment(t_n, segment.amplitude, segment.phase_at(t_n), segment.omega)
        params[6], params[7], params[8], params[9] = step.amplitude, step.phase, step.omega, t_n
        times[0] = t_next
        status, impacts, rows, state = kernel(params, state, t_n, t_next, times)
        checked(status)
        samples = Samples(*rows.T)
        _ = PlantState(*state.tolist())  # the controller's measurement
        impact_times.extend(impacts[:, 0].tolist())
        q1.append(samples.q1[0])
    return Result(np.array(impact_times), np.array(q1))


def python_steps(case: Case, control_step: float = 1e-3) -> Result:
    """ImpactPlant in the closed loop's pattern: add_segment, advance_to one step, read state."""
    plant = ImpactPlant(case.rig, PlantState(*case.state))
    segment = case.segment
    impact_times, q1 = [], []
    for n in range(round(case.duration / control_step)):
        t_n, t_next = n * control_step, (n + 1) * control_step
        plant.add_segment(
            ExcitationSegment(t_n, segment.amplitude, segment.phase_at(t_n), segment.omega)
        )
        samples = plant.advance_to(t_next, [t_next])
        _ = plant.state  # the controller's measurement
        q1.append(samples.q1[0])
        impact_times.extend(e.t for e in plant.pop_events() if e.type == "impact")
    return Result(np.array(impact_times), np.array(q1))


# --- measurements ---------------------------------------------------------------------------------
def interleaved(runs: dict[str, Callable[[], object]], repeat: int) -> dict[str, list[float]]:
    """Wall times of each run, the runs interleaved ``repeat`` times."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeat):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return times


def spread(values: list[float]) -> str:
    """'median (min-max)' in ms."""
    return (
        f"{1e3 * statistics.median(values):.3g} ({1e3 * min(values):.3g}-{1e3 * max(values):.3g})"
    )


def load() -> str:
    """The 1, 5 and 15 min load averages (uptime)."""
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def reference(case: Case) -> Result:
    """The mpmath reference at 40 digits (benchmarks.plant_reference)."""
    from benchmarks.plant_reference import simulate

    args = (case.rig, case.state, case.amplitude, 0.0, case.omega, case.duration)
    ref = simulate(*args, list(case.sample_times()), dps=40)
    return Result(
        np.array([float(t) for t in ref.impact_times]), np.array([float(q) for q in ref.q1])
    )


def max_difference(a: Result, b: Result) -> tuple[float, float]:
    """Max |dt| of paired impact times (inf if the counts differ) and max |dq1| of samples."""
    dt = math.inf
    if len(a.impact_times) == len(b.impact_times):
        dt = float(np.max(np.abs(a.impact_times - b.impact_times), initial=0.0))
    return dt, float(np.nanmax(np.abs(a.q1 - b.q1)))


def plant_tables(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """ImpactPlant's impact table (IMPACT_COLUMNS) and 1 kHz samples (t, q1, q1', q2, q2', e)."""
    plant = ImpactPlant(case.rig, PlantState(*case.state))
    if case.amplitude:
        plant.add_segment(case.segment)
    s = plant.advance_to(case.duration, case.sample_times())
    rows = [
        (e.t, e.wall, e.rel_vel_before, e.rel_vel_after, *dataclasses.astuple(e.state))
        for e in plant.pop_events()
        if e.type == "impact"
    ]
    return np.array(rows), np.column_stack((s.t, s.q1, s.q1_dot, s.q2, s.q2_dot, s.e))


def table_difference(a: np.ndarray, b: np.ndarray) -> str:
    """Max |a - b| per column, or the shapes if they differ."""
    if a.shape != b.shape:
        return f"shapes differ: {a.shape} vs {b.shape}"
    return ", ".join(f"{d:.1e}" for d in np.max(np.abs(a - b), axis=0))


def agreement(case: Case, with_reference: bool) -> dict[str, Result]:
    """Print the agreement of the kernel with ImpactPlant (every impact's time, wall, relative
    velocities and state after it; every sample; the whole case in one call and in 1 ms
    steps); return both runs and the reference (if computed) for the error table."""
    status, impacts, samples, _ = kernel(
        kernel_params(case), np.array(case.state), 0.0, case.duration, case.sample_times()
    )
    checked(status)
    python_impacts, python_samples = plant_tables(case)
    numba_step, python_step = numba_steps(case), python_steps(case)
    dt_s, dq_s = max_difference(numba_step, python_step)
    print(f"{case.name}: {len(impacts)} impacts (ImpactPlant {len(python_impacts)})")
    print(f"  impact table {IMPACT_COLUMNS}: max |kernel - ImpactPlant| = ")
    print(f"    {table_difference(impacts, python_impacts)}")
    print(f"  1 kHz samples (t, q1, q1', q2, q2', e): {table_difference(samples, python_samples)}")
    print(
        f"  1 ms steps ({len(numba_step.impact_times)} / {len(python_step.impact_times)} "
        f"impacts): impact times {dt_s:.1e} s, q1 at the steps {dq_s:.1e} m"
    )
    out = {
        "numba": Result(impacts[:, 0].copy(), samples[:, 1].copy()),
        "python": Result(python_impacts[:, 0].copy(), python_samples[:, 1].copy()),
    }
    if with_reference:
        out["reference"] = reference(case)
    return out


def speed_table(case_list: list[Case], results: dict, repeat: int) -> dict[str, float]:
    """Interleaved timing of kernel, ImpactPlant and DOP853 (1 kHz) and of 1 ms steps."""
    print(f"\nload before timing: {load()}")
    print(
        "\n| case | impacts | kernel [ms] | ImpactPlant [ms] | DOP853 rtol 1e-10 [ms] | "
        "DOP853/kernel | DOP853/Python | Python/kernel | no samples: kernel, Python [ms] | "
        "1 ms steps kernel [ms] | 1 ms steps Python [ms] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    per_step = {}
    for case in case_list:
        runs = {
            "kernel": lambda c=case: run_numba(c),
            "python": lambda c=case: plant_run(c, 1000.0),
            "dop853": lambda c=case: run_solve_ivp(c, "DOP853", 1e-10),
            "kernel_none": lambda c=case: run_numba(c, 0.0),
            "python_none": lambda c=case: plant_run(c),
            "kernel_steps": lambda c=case: numba_steps(c),
            "python_steps": lambda c=case: python_steps(c),
        }
        t = interleaved(runs, repeat)
        med = {name: statistics.median(v) for name, v in t.items()}
        impacts = len(results[case.name]["numba"].impact_times)
        print(
            f"| {case.name} | {impacts} | {spread(t['kernel'])} | {spread(t['python'])} | "
            f"{spread(t['dop853'])} | {med['dop853'] / med['kernel']:.0f}x | "
            f"{med['dop853'] / med['python']:.0f}x | {med['python'] / med['kernel']:.0f}x | "
            f"{spread(t['kernel_none'])}, {spread(t['python_none'])} | "
            f"{spread(t['kernel_steps'])} | "
            f"{spread(t['python_steps'])} |",
            flush=True,
        )
        steps = round(case.duration / 1e-3)
        per_step[case.name] = med["kernel_steps"] / steps
        per_step[case.name + " python"] = med["python_steps"] / steps
    print(f"load after timing: {load()}")
    return per_step


def error_table(case_list: list[Case], results: dict) -> None:
    """Errors against the reference: kernel, ImpactPlant, DOP853 at rtol 1e-10."""
    print(
        "\n| case | method | impacts / reference | max impact-time error [s] | max q1 error [m] |"
    )
    print("|---|---|---|---|---|")
    for case in case_list:
        ref = results[case.name]["reference"]
        rows = {
            "numba kernel": results[case.name]["numba"],
            "ImpactPlant": results[case.name]["python"],
            "DOP853 rtol 1e-10": run_solve_ivp(case, "DOP853", 1e-10),
        }
        for method, result in rows.items():
            dt = impact_time_error(ref.impact_times, result.impact_times)
            dq = float(np.nanmax(np.abs(result.q1 - ref.q1)))
            n = f"{len(result.impact_times)} / {len(ref.impact_times)}"
            print(f"| {case.name} | {method} | {n} | {dt:.2e} | {dq:.2e} |")


PLANT_API = ("advance_to", "add_segment", "state")
"""The ImpactPlant calls of the closed loop whose time the kernel would replace."""


class PlantTimer:
    """Wall time spent inside ImpactPlant.advance_to, add_segment and the state property."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0
        self.saved = (ImpactPlant.advance_to, ImpactPlant.add_segment, ImpactPlant.state)

    def wrap(self, method: Callable) -> Callable:
        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start
                self.calls += 1

        return timed

    def __enter__(self) -> PlantTimer:
        advance, add, state = self.saved
        ImpactPlant.advance_to = self.wrap(advance)
        ImpactPlant.add_segment = self.wrap(add)
        ImpactPlant.state = property(self.wrap(state.fget))
        return self

    def __exit__(self, *exc) -> None:
        ImpactPlant.advance_to, ImpactPlant.add_segment, ImpactPlant.state = self.saved


def closed_loop(repeat: int, per_step: float) -> tuple[float, float]:
    """The paper's experiment headless: plant share (timers and cProfile), estimate with the
    kernel at ``per_step`` seconds per control step (case (b)'s 1 ms step cost)."""
    from vines_experiment.closed_loop import run_scene_loop
    from vines_experiment.scene import load_scene

    scene = load_scene("paper_experiment")
    result = run_scene_loop(scene)
    plain, shares = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        run_scene_loop(scene)
        plain.append(time.perf_counter() - start)
        with PlantTimer() as timer:
            start = time.perf_counter()
            run_scene_loop(scene)
            total = time.perf_counter() - start
        shares.append(timer.seconds / total)
    profile = cProfile.Profile()
    profile.enable()
    run_scene_loop(scene)
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    total_profiled = max(entry[3] for entry in stats.values())
    plant_profiled = sum(
        entry[3]
        for (path, _, name), entry in stats.items()
        if path.endswith("vines_rig_sim/plant.py")
        and name in ("advance_to", "add_segment", "state")
    )
    wall, share = statistics.median(plain), statistics.median(shares)
    steps = result.control_steps
    with_kernel = wall * (1.0 - share) + steps * per_step
    print(
        f"\nheadless paper experiment: {result.t_end:.2f} s simulated, {steps} control steps, "
        f"{sum(e.type == 'impact' for e in result.plant_events)} impacts; wall {spread(plain)} ms; "
        f"plant share {100 * share:.0f} % (timers, {100 * min(shares):.0f}-"
        f"{100 * max(shares):.0f} %), {100 * plant_profiled / total_profiled:.0f} % under cProfile"
    )
    print(
        f"plant {1e6 * wall * share / steps:.1f} us per step; the kernel in 1 ms steps "
        f"{1e6 * per_step:.1f} us per step -> {1e3 * with_kernel:.0f} ms "
        f"({wall / with_kernel:.2f}x); plant free: {1e3 * wall * (1 - share):.0f} ms "
        f"({1 / (1 - share):.2f}x at most)"
    )
    return wall * share, steps * per_step


VINES_RUN = Path(__file__).resolve().parents[1] / ".venv" / "bin" / "vines"
"""The README's `make run` experiment is `vines run` in the project's venv (ROS 2, lock-step)."""


def vines_run(repeat: int, plant_seconds: float, kernel_seconds: float) -> None:
    """`vines run` (the paper's experiment over ROS 2) ``repeat`` times: its own timing line,
    the process's wall time, and the estimate with the plant's share replaced by the kernel."""
    if not VINES_RUN.exists():
        print(f"\n`vines run` not measured: {VINES_RUN} does not exist (run `make run` once)")
        return
    lines, walls = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run([str(VINES_RUN), "run"], capture_output=True, text=True)
        walls.append(time.perf_counter() - start)
        if done.returncode != 0:
            print(f"\n`vines run` failed ({done.returncode}): {done.stderr.strip()[-300:]}")
            return
        lines.append(done.stdout.strip().splitlines()[-1])
    wall = statistics.median(walls)
    print(f"\n`vines run` x {repeat}: process wall {spread(walls)} ms; its last lines:")
    for line in lines:
        print(f"  {line}")
    saved = plant_seconds - kernel_seconds
    print(
        f"with the kernel (same plant calls as headless: {1e3 * plant_seconds:.0f} ms -> "
        f"{1e3 * kernel_seconds:.0f} ms): {1e3 * (wall - saved):.0f} ms "
        f"({wall / (wall - saved):.2f}x) before numba's import and the kernel's load or compile"
    )


def subprocess_seconds(code: str, env: dict | None = None, repeat: int = 3) -> tuple[float, str]:
    """Median wall time of ``python -c code`` and the last run's stdout."""
    times, out = [], ""
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
        )
        times.append(time.perf_counter() - start)
        out = done.stdout.strip()
    return statistics.median(times), out


def installed_mb(name: str) -> float:
    files = importlib.metadata.distribution(name).files or []
    return sum(f.locate().stat().st_size for f in files if Path(f.locate()).exists()) / 1e6


WARM_UP = (
    "import time, numpy as np; t = time.perf_counter(); import benchmarks.plant_numba as k; "
    "i = time.perf_counter(); from benchmarks.plant_cases import cases; k.run_numba(cases()[1]); "
    "print(f'{i - t:.3f} {time.perf_counter() - i:.3f}')"
)


def costs(compile_seconds: float) -> None:
    """Import time, JIT compile time, cache load in a second process, installed size."""
    bare, _ = subprocess_seconds("pass")
    with_numpy, _ = subprocess_seconds("import numpy")
    with_numba, _ = subprocess_seconds("import numba")
    print(
        f"\nstart-up: python {1e3 * bare:.0f} ms, + import numpy {1e3 * (with_numpy - bare):.0f} "
        f"ms, + import numba {1e3 * (with_numba - with_numpy):.0f} ms more "
        f"(numba {numba.__version__}, llvmlite {importlib.metadata.version('llvmlite')})"
    )
    print(f"JIT compile of the kernel (first call, this process): {compile_seconds:.2f} s")
    with tempfile.TemporaryDirectory() as cache_dir:
        env = {**os.environ, "VINES_NUMBA_CACHE": "1", "NUMBA_CACHE_DIR": cache_dir}
        env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1])
        cold, cold_out = subprocess_seconds(WARM_UP, env, repeat=1)
        warm, warm_out = subprocess_seconds(WARM_UP, env, repeat=3)
    print(
        "cache=True, first call in a fresh process (import of this module, first call) [s]: "
        f"empty cache {cold_out} (process {cold:.2f}); cache filled {warm_out} (process {warm:.2f})"
    )
    sizes = {name: installed_mb(name) for name in ("numba", "llvmlite")}
    print(
        f"installed size: numba {sizes['numba']:.0f} MB, llvmlite {sizes['llvmlite']:.0f} MB "
        f"(total {sum(sizes.values()):.0f} MB)"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--no-reference", action="store_true", help="skip the mpmath reference")
    args = parser.parse_args(argv)
    if numba is None:
        print(
            "numba is not installed in this interpreter; run this benchmark in a venv that has it "
            "(see the module docstring: PYTHONPATH=. /tmp/numba-venv/bin/python -m "
            "benchmarks.plant_numba)",
            file=sys.stderr,
        )
        return 2
    case_list = cases()
    start = time.perf_counter()
    run_numba(case_list[1])
    first = time.perf_counter() - start
    start = time.perf_counter()
    run_numba(case_list[1])
    compile_seconds = first - (time.perf_counter() - start)
    print(f"python {sys.version.split()[0]}, numba {numba.__version__}, numpy {np.__version__}")
    results = {case.name: agreement(case, not args.no_reference) for case in case_list}
    if not args.no_reference:
        error_table(case_list, results)
    per_step = speed_table(case_list, results, args.repeat)
    print(
        "us per 1 ms step: "
        + ", ".join(f"{name} {1e6 * seconds:.2f}" for name, seconds in per_step.items())
    )
    plant_seconds, kernel_seconds = closed_loop(args.repeat, per_step[case_list[1].name])
    vines_run(3, plant_seconds, kernel_seconds)
    costs(compile_seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
