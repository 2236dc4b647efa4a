"""Certified event location and the contact rules: first gap root, end of sticking, Zeno.

**First root of the gap.** For wall w (= +1 or -1) the gap is g_w(s) = b - w (q1 - q2)(s).
The particle moves linearly, so g_w'' = -w q1'' and |g_w''| <= B2(s), |g_w'''| <= B3(s), the
rigorous bounds of :meth:`LinearFlow.derivative_bound`; under forcing, steps up to one natural
period use the tighter beat bound on |g_w''| of :meth:`LinearFlow.local` instead (near
resonance the free and forced phasors turn together: about half of B2). Conservative
advancement: from a point with g >= 0 the lower bounds g + g' h - B2 h^2/2 and
g + g' h + (g'' - B3 H/3) h^2/2 (h <= H, H at most the Newton distance g/|g'| when closing)
stay positive for h below their first root, so no root (grazing ones included) can be stepped
over; a global linear lower bound (|q1| <= |Z| + |P|, particle linear) lets long contact-free
flights pass in one step. Near a transversal root the steps converge quadratically from the
safe side; the root is declared when g is at rounding level and closing (g' < 0), or when the
Newton point s + g/|g'| provably lies within a quarter ulp of the root (it is then unique).
A flight's first point s = 0 needs no evaluation (:meth:`LinearFlow.start_taylor`).

**End of sticking.** While the particle rides on wall w, f(s) = w q1''(s) is proportional to the
contact force the wall exerts (>= 0: it pushes). The same conservative advancement on f (bound
on |f''| = |q1''''|) finds the first instant where f reaches zero while decreasing.

**Departure from a wall** (after an impact, a separation, or an initial state at contact) is
decided from the gap's Taylor coefficients g1 = g', g2, g3 at the contact:
- g1 < 0: the particle is still approaching: impact first (then g1 = -r times it).
- g1 > 0 and the wall pushes (a = -g2 > 0): a bounce of height g1^2 / (2 a). If that height is
  at most ``ZENO_HEIGHT`` = 64 eps b and the acceleration is nearly constant over the whole
  cascade, the remaining impacts form the geometric cascade of flight times 2 g1 r^n / a whose
  sum is ``T_Z = 2 g1 / (a (1 - r))``: the cascade is summed to its accumulation point, where
  sticking starts (the relative kinetic energy left is all dissipated by the cascade; positions
  are off by at most the bounce height). r = 1 never accumulates.
- g1 = 0 (plastic r = 0, or leaving a stick): the sign of the first significant higher
  coefficient decides between free flight and sticking.
"""

from __future__ import annotations

import math
import sys

from vines_rig_sim.errors import PlantError
from vines_rig_sim.flow import LinearFlow

EPS = sys.float_info.epsilon
NOISE = 8.0 * EPS
"""Relative rounding level of gap/force evaluations used to declare a root."""
DEPARTURE_NOISE = 256.0 * EPS
"""Relative level below which a Taylor coefficient of the gap at a wall counts as zero."""
ZENO_HEIGHT = 64.0 * EPS
"""Bounce height (relative to b) below which an impact cascade is summed to its limit."""
ZENO_NEAR_CONSTANT = 0.5
"""Cascade summed only if the wall acceleration can change by at most this fraction over it."""


class Budget:
    """Hard caps on the work of one ``advance_to`` call, so that nothing can hang."""

    def __init__(self, max_events: int, max_steps: int) -> None:
        self.events_left = max_events
        self.steps_left = max_steps
        self.max_events, self.max_steps = max_events, max_steps

    def event(self, t: float) -> None:
        self.events_left -= 1
        if self.events_left < 0:
            raise PlantError(
                f"more than {self.max_events} events in one advance_to call (at t = {t!r} s); "
                "raise max_events_per_call or advance in shorter steps"
            )

    def step(self, t: float) -> None:
        self.steps_left -= 1
        if self.steps_left < 0:
            raise PlantError(
                f"event search exceeded {self.max_steps} steps in one advance_to call "
                f"(at t = {t!r} s): pathological grazing or sticking; "
                "raise max_search_steps_per_call"
            )


def safe_step(g: float, g_rate: float, bound: float) -> float:
    """Largest h > 0 with g + g_rate h - bound h^2 / 2 > 0 on [0, h) (g clipped to >= 0)."""
    if g < 0.0:
        g = 0.0
    if bound <= 0.0:
        return math.inf if g_rate >= 0.0 else g / -g_rate
    root = math.sqrt(g_rate * g_rate + 2.0 * bound * g)
    if g_rate >= 0.0:
        return (g_rate + root) / bound
    return 2.0 * g / (root - g_rate)  # same root, without cancellation


def certified_step(
    g: float, g1: float, g2: float, bound2: float, bound3: float, h_try: float
) -> float:
    """A step h over which g (>= 0, slope g1, curvature g2) certainly stays positive.

    The larger of two rigorous lower bounds: g + g1 h - bound2 h^2/2 with bound2 >= |g''|,
    and, for h <= h_try, g + g1 h + (g2 - bound3 h_try/3) h^2/2 (Taylor, bound3 >= |g'''|),
    which uses the actual curvature and so takes long steps where the gap opens slowly. The
    second is only worked out when it can win: a smaller curvature and room below h_try.
    """
    quadratic = safe_step(g, g1, bound2)
    cubic_curvature = bound3 * h_try / 3.0 - g2
    if quadratic < h_try and cubic_curvature < bound2:
        return min(h_try, safe_step(g, g1, cubic_curvature))  # >= quadratic here
    return quadratic


def newton_is_final(g: float, g1: float, bound2: float, t: float) -> bool:
    """The root ahead is unique and s + g/|g1| locates it to a quarter ulp of t.

    With |g''| <= bound2 over the next 2 g / |g1| the root lies within bound2 g^2 / (2 |g1|^3)
    of the Newton point, and g stays monotone up to it when 4 bound2 g < g1^2.
    """
    if g1 >= 0.0 or 4.0 * bound2 * g >= g1 * g1:
        return False
    return bound2 * g * g <= 0.125 * abs(g1) ** 3 * math.ulp(t)


def _progress(s: float, h: float) -> float:
    """s + h, at least one ulp further (guarantees termination at rounding-level grazing)."""
    ahead = s + h
    return ahead if ahead > s else math.nextafter(s, math.inf)


def _linear_clearance(offset: float, rate: float) -> float:
    """First s >= 0 where offset + rate s may reach 0 (0 if offset <= 0)."""
    if offset <= 0.0:
        return 0.0
    return math.inf if rate >= 0.0 else offset / -rate


class GapSearch:
    """First root of g_+1 or g_-1 of a free flight, resumable over increasing limits."""

    __slots__ = ("clear", "flow", "gap0", "h_try", "rel_v0", "s", "start", "t0", "u0")

    def __init__(
        self,
        flow: LinearFlow,
        b: float,
        u0: float,
        rel_v0: float,
        q2_0: float,
        v2: float,
        t0: float,
    ) -> None:
        self.flow, self.u0, self.rel_v0, self.t0 = flow, u0, rel_v0, t0
        self.s = 0.0  # cursor: no root in [0, s) for either wall
        self.h_try = 0.0
        self.gap0 = {1: b - u0, -1: b + u0}
        self.start = flow.start_taylor()
        # global linear lower bound g_w(s) >= b - reach + w (q2_0 + v2 s), |q1(s)| <= reach
        reach = flow.displacement_bound() * (1.0 + 1e-12) + 1e-12 * b
        self.clear = {
            1: _linear_clearance(b - reach + q2_0, v2),
            -1: _linear_clearance(b - reach - q2_0, -v2),
        }

    def start_on_wall(self, wall: int, s_clear: float) -> None:
        """The flight leaves ``wall``: its gap starts at exactly 0 (q1 - q2 recomputed from the
        projected floats is off by rounding, which would bias very short flights) and has no
        root in (0, s_clear] (known from :func:`departure`)."""
        self.gap0[wall] = 0.0
        self.clear[wall] = max(self.clear[wall], s_clear)

    def next_root(self, s_limit: float, budget: Budget) -> tuple[float, int] | None:
        """(s, wall) of the first root in [cursor, s_limit], or None (clear up to s_limit).

        The wall the particle is nearer to is checked with the cubic bound too, over a span
        no longer than its Newton distance when closing; the other one (gap >= b) only needs
        the quadratic bound to be certainly positive over the step.
        """
        flow, u0, rel_v0, gap0, clear = self.flow, self.u0, self.rel_v0, self.gap0, self.clear
        t0, steps_left, span = self.t0, budget.steps_left, flow.forcing.span
        s, h_try = self.s, self.h_try
        while s <= s_limit:
            steps_left -= 1
            if steps_left < 0:
                budget.steps_left = 0
                budget.step(t0 + s)  # raises
            if s:
                curvature, velocity_increment, acceleration, scale, bound2, bound3, span_bound2 = (
                    flow.local(s)
                )
            else:  # the flight's initial values, no evaluation needed
                curvature = velocity_increment = scale = 0.0
                acceleration, _, bound2, bound3, _, span_bound2 = self.start
            du = rel_v0 * s + curvature
            near = 1 if u0 + du > 0.0 else -1
            g = gap0[near] - near * du
            g1 = -near * (rel_v0 + velocity_increment)  # the far gap changes at -g1
            g2 = -near * acceleration
            if g1 < 0.0:
                newton = g / -g1 if g > 0.0 else 0.0
                curvature_bound = abs(g2) + 2.0 * bound3 * newton
                reach_bound2 = span_bound2 if 2.0 * newton <= span else bound2
                if curvature_bound > reach_bound2:
                    curvature_bound = reach_bound2
                if g <= NOISE * (abs(gap0[near]) + scale + abs(rel_v0 * s)) or newton_is_final(
                    g, g1, curvature_bound, t0 + s
                ):
                    self.s, budget.steps_left = s, steps_left
                    return s + newton, near
                if not 0.0 < h_try < newton:
                    h_try = newton
            step = certified_step(g, g1, g2, span_bound2, bound3, h_try)
            if step > span:
                step = span
            if step < clear[near] - s:
                step = clear[near] - s
            far_clear = clear[-near] - s
            if far_clear < step:
                g_far = gap0[-near] + near * du
                far_bound2 = span_bound2 if step <= span else bound2
                # concave lower bound g_far - g1 h - far_bound2 h^2 / 2: positive at both ends
                if g_far - step * (g1 + 0.5 * far_bound2 * step) <= 0.0:
                    step = max(safe_step(g_far, -g1, far_bound2), far_clear)
            h_try = 4.0 * step
            s = _progress(s, step)
        self.s, self.h_try, budget.steps_left = s, h_try, steps_left
        return None


class StickSearch:
    """First instant where the wall's push f(s) = wall q1''(s) on a sticking particle ends."""

    def __init__(self, flow: LinearFlow, wall: int, t0: float) -> None:
        self.flow, self.wall, self.t0 = flow, wall, t0
        self.s = 0.0
        self.h_try = 0.0

    def next_separation(self, s_limit: float, budget: Budget) -> float | None:
        """s of the first end of contact in [cursor, s_limit], or None."""
        flow, wall = self.flow, self.wall
        while self.s <= s_limit:
            budget.step(self.t0 + self.s)
            s = self.s
            f, f1, f2 = (wall * flow.derivative(n, s) for n in (2, 3, 4))
            noise = NOISE * flow.derivative_bound(2, s)
            bound4, bound5 = flow.derivative_bound(4, s), flow.derivative_bound(5, s)
            if f < -noise:
                return s  # the wall would already have to pull
            if f1 < 0.0 and (f <= noise or newton_is_final(f, f1, bound4, self.t0 + s)):
                return s + max(f, 0.0) / -f1
            step = certified_step(f, f1, f2, bound4, bound5, self.h_try)
            self.h_try = 4.0 * step
            self.s = _progress(s, step)
        return None


def departure(
    flow: LinearFlow, wall: int, gap_rate: float, r: float, b: float, separating: bool = False
) -> tuple[str, float]:
    """How the particle leaves wall ``wall`` (gap 0, opening at ``gap_rate``) under free ``flow``.

    ``gap_rate`` >= 0 (an approaching particle has had its impact). Returns ("free", s_clear)
    where this wall's gap has no root in
    (0, s_clear] (the other wall is not checked), ("cascade", T_Z) or ("stick", 0.0); see the
    module docstring for the rules. Coefficients within ``DEPARTURE_NOISE`` of zero count as
    zero (they are rebuilt from the state); when ``separating`` (the contact force has just
    reached zero), a residual pressing g2 at that level is ignored and g3 decides.
    """
    x2, x3, b2, b3, b4, _ = flow.start_taylor()
    g2, g3 = -wall * x2, -wall * x3
    if gap_rate > 0.0:
        push = -g2
        if r < 1.0 and push > DEPARTURE_NOISE * b2:
            cascade_time = 2.0 * gap_rate / (push * (1.0 - r))
            small_bounce = gap_rate * gap_rate / (2.0 * push) <= ZENO_HEIGHT * b
            steady_push = b3 * cascade_time <= ZENO_NEAR_CONSTANT * push
            if small_bounce and steady_push:
                return "cascade", cascade_time
        clear = gap_rate / b2 if b2 > 0.0 else math.inf
        if g2 > 0.0 and b3 > 0.0:
            clear = max(clear, 1.5 * g2 / b3)
        return "free", clear
    if g2 > DEPARTURE_NOISE * b2:
        return "free", (1.5 * g2 / b3 if b3 > 0.0 else math.inf)
    if g2 < -DEPARTURE_NOISE * b2 and not separating:
        return "stick", 0.0
    if g3 > DEPARTURE_NOISE * b3:
        return "free", (2.0 * g3 / b4 if b4 > 0.0 else math.inf)
    return "stick", 0.0
