"""The closed loop without ROS: plant core and PLL core stepped together at the control rate.

Each control step n follows the contract of docs/architecture.md: advance the plant to
t_n = t0 + n Tc with the output samples in (t_{n-1}, t_n], hand the state at t_n to the PLL,
queue the segments it returns. After release (or cannot lock) the excitation is off from the
zero crossing of e on; a released run continues in free decay for ``decay_duration`` or until
the NES is inactive and the amplitude small. ``duration`` bounds the whole run.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vines_experiment import headless as simulate
from vines_msgs_py.events import PlantEvent, PLLEvent
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import PlantState, Samples
from vines_pll_node.config import PLLConfig
from vines_pll_node.pll import PhaseLockedLoop
from vines_rig_sim.plant import ImpactPlant

PLL_COLUMNS = (
    "t",
    "Theta",
    "Omega_c",
    "sigma_c",
    "phase_error",
    "amplitude",
    "lock_count",
    "status",
)
"""Columns of pll.csv: one row per control step while the PLL drives the plant."""


@dataclass
class ClosedLoopResult:
    """Everything a closed-loop run produced; ``stop_reason`` is "duration" (the scene's
    bound), "decay_duration", "inactive" (NES inactive after release) or "cannot_lock"."""

    samples: Samples
    plant_events: list[PlantEvent]
    pll: PhaseLockedLoop
    plant: ImpactPlant
    energy_initial: float
    pll_rows: list[tuple] = field(default_factory=list)
    stop_reason: str = ""
    wall_time_s: float = 0.0
    control_steps: int = 0

    @property
    def t_end(self) -> float:
        return self.plant.t

    @property
    def final_state(self) -> PlantState:
        return self.plant.state

    @property
    def pll_events(self) -> list[PLLEvent]:
        return self.pll.events

    def event(self, kind: str) -> PLLEvent | None:
        """The first PLL event of type ``kind``, or None."""
        return next((e for e in self.pll.events if e.type == kind), None)


def pll_for_scene(scene) -> PhaseLockedLoop:
    """The PLL a PLL-mode scene (vines_experiment.scene.Scene) describes, starting at its t0."""
    return PhaseLockedLoop(scene.rig, scene.pll, scene.excitation.G, scene.t0)


def run_closed_loop(
    rig: RigParameters,
    initial_state: PlantState,
    pll_config: PLLConfig,
    G: float,
    duration: float,
    sample_rate: float = 0.0,
    progress: simulate.Progress | None = None,
    t0: float = 0.0,
) -> ClosedLoopResult:
    """Run plant + PLL from ``initial_state`` at t0 for at most ``duration`` seconds.

    ``progress(t_done, t_total)`` is called about every 1 % of ``duration``.
    """
    wall_start = time.perf_counter()
    plant = ImpactPlant(rig, initial_state, t0)
    energy_initial = plant.energy()
    pll = PhaseLockedLoop(rig, pll_config, G, t0)
    t_limit = t0 + duration
    times = simulate.sample_times(t0, duration, sample_rate)
    parts: list[Samples] = []
    events: list[PlantEvent] = []
    rows: list[tuple] = []
    next_sample = 0
    end = EndOfScene(rig, pll_config, t_limit, last_impact=t0)
    report_every = max(1, int(0.01 * duration / pll.Tc))
    n = steps = 0
    while True:
        t_n = pll.control_time(n)
        t_stop = min(t_n, t_limit)
        stop = int(np.searchsorted(times, t_stop, side="right"))
        parts.append(plant.advance_to(t_stop, times[next_sample:stop]))
        next_sample = stop
        new_events = plant.pop_events()
        events.extend(new_events)
        end.observe(new_events)
        if t_n > t_limit:  # t_limit lies between control instants: the plant stopped there
            reason = "duration"
            break
        driving = t_n < pll.release_time
        for segment in pll.step(n, plant.state):
            plant.add_segment(segment)
        steps = n + 1
        if driving:
            rows.append(_row(pll))
        if progress is not None and n % report_every == 0:
            progress(t_n - t0, duration)
        reason = end.reason(t_n, pll.phase, pll.release_time, plant.state)
        if reason:
            break
        n += 1
    if progress is not None:
        progress(duration, duration)
    return ClosedLoopResult(
        samples=Samples.concatenate(parts),
        plant_events=events,
        pll=pll,
        plant=plant,
        energy_initial=energy_initial,
        pll_rows=rows,
        stop_reason=reason,
        wall_time_s=time.perf_counter() - wall_start,
        control_steps=steps,
    )


SYMMETRY_TOLERANCE = 0.01
"""Relative tolerance on impact spacing (half a period) and speed for a symmetric 2-IPP motion."""


def impact_regime(events: list[PlantEvent], t_start: float, t_end: float, period: float) -> str:
    """Impact pattern in (t_start, t_end]: "symmetric 2-IPP" (the paper's regime: walls
    alternating, impacts half a period apart with equal speeds), "asymmetric 2-IPP",
    "<k> impacts per period" or "no impacts"."""
    impacts = [e for e in events if e.type == "impact" and t_start < e.t <= t_end]
    if not impacts:
        return "no impacts"
    per_period = len(impacts) * period / (t_end - t_start)
    if abs(per_period - 2.0) > 0.1:
        return f"{per_period:.2f} impacts per period"
    times = [e.t for e in impacts]
    spacing_ok = all(
        abs((b - a) / period - 0.5) <= 0.5 * SYMMETRY_TOLERANCE
        for a, b in itertools.pairwise(times)
    )
    alternating = all(a.wall == -b.wall for a, b in itertools.pairwise(impacts))
    speeds = [abs(e.rel_vel_before) for e in impacts]
    equal = max(speeds) - min(speeds) <= SYMMETRY_TOLERANCE * max(speeds)
    return "symmetric 2-IPP" if spacing_ok and alternating and equal else "asymmetric 2-IPP"


def _row(pll: PhaseLockedLoop) -> tuple:
    return (
        pll.t,
        pll.theta,
        pll.Omega_c,
        pll.sigma_c,
        pll.phase_error,
        pll.amplitude,
        pll.lock_count,
        pll.phase,
    )


@dataclass
class EndOfScene:
    """When a closed-loop scene ends; shared by :func:`run_closed_loop` and the plant node.

    ``reason(...)`` after control step n: "cannot_lock" (once the drive is off), after release
    "decay_duration" or "inactive" (no impact for ``inactive_periods`` and the amplitude
    sqrt(v² + v'²) of (93) below ``inactive_amplitude``), "duration" at the scene's end, and
    "" while the scene goes on. ``drive_state`` is the PLL's phase or a command's drive state.
    """

    rig: RigParameters
    config: PLLConfig | None  # None: no controller, the scene ends at t_limit
    t_limit: float
    last_impact: float

    def observe(self, events: list[PlantEvent]) -> None:
        """Note the latest impact among the plant events of the last control interval."""
        self.last_impact = next(
            (e.t for e in reversed(events) if e.type == "impact"), self.last_impact
        )

    def reason(self, t_n: float, drive_state: str, release_time: float, state: PlantState) -> str:
        if drive_state == "cannot_lock" and t_n >= release_time:
            return "cannot_lock"
        if drive_state == "released":
            if t_n >= release_time + self.config.decay_duration:
                return "decay_duration"
            if self._inactive(t_n, state):
                return "inactive"
        return "duration" if t_n >= self.t_limit else ""

    def _inactive(self, t_n: float, state: PlantState) -> bool:
        period = 2.0 * math.pi / self.rig.omega0
        if t_n - self.last_impact < self.config.inactive_periods * period:
            return False
        v, _, v_prime, _ = self.rig.to_normalized_state(
            state.q1, state.q1_dot, state.q2, state.q2_dot
        )
        return math.hypot(v, v_prime) < self.config.inactive_amplitude


def run_scene_loop(scene, progress: simulate.Progress | None = None) -> ClosedLoopResult:
    """:func:`run_closed_loop` with a PLL-mode scene's rig, initial state, PLL, G and times."""
    return run_closed_loop(
        scene.rig,
        scene.initial_state,
        scene.pll,
        scene.excitation.G,
        scene.duration,
        scene.sample_rate,
        progress,
        scene.t0,
    )


def run_pll_scene(scene, out_dir: str | Path, progress: simulate.Progress | None = None) -> dict:
    """Run a PLL-mode scene: the plant runner's files plus pll.csv; return the summary.

    events.csv holds the plant's events and the PLL's (lock, lock_lost, settle, release,
    cannot_lock) in time order; summary.json adds a ``pll`` section with the settled state.
    """
    out_dir = simulate.output_directory(out_dir)
    rig, G = scene.rig, scene.excitation.G
    result = run_scene_loop(scene, progress)
    events = sorted([*result.plant_events, *result.pll_events], key=lambda e: e.t)
    simulate.write_samples_csv(out_dir / "samples.csv", rig, result.samples)
    simulate.write_impacts_csv(out_dir / "impacts.csv", result.plant_events)
    simulate.write_events_csv(out_dir / "events.csv", events)
    write_pll_csv(out_dir / "pll.csv", result.pll_rows)
    counts = {
        **simulate.event_counts(result.plant_events),
        "samples": len(result.samples),
        "control_steps": result.control_steps,
    }
    simulated = result.t_end - scene.t0
    summary = simulate.run_summary(
        scene, result.plant, result.energy_initial, counts, simulated, result.wall_time_s
    )
    summary["duration_limit"] = scene.duration
    summary["pll"] = pll_summary(result, G)
    simulate.write_summary(out_dir / "summary.json", summary)
    return summary


def write_pll_csv(path: str | Path, rows: list[tuple]) -> None:
    """pll.csv: the loop state per control step (PLL_COLUMNS), floats round-trip."""
    lines = [",".join(PLL_COLUMNS)]
    for *floats, count, status in rows:
        cells = [simulate.FLOAT_FORMAT % x for x in floats]
        lines.append(",".join([*cells, str(count), status]))
    Path(path).write_text("\n".join(lines) + "\n")


def pll_summary(result: ClosedLoopResult, G: float) -> dict:
    """The summary.json ``pll`` section: outcome, settled point, lock/settle times, events."""
    pll = result.pll
    rig = pll.rig
    period = 2.0 * math.pi / rig.omega0
    section = {
        "G": G,
        "config": dataclasses.asdict(pll.config),
        "status": pll.phase,
        "stop_reason": result.stop_reason,
        "events": [_finite_dict(dataclasses.asdict(e)) for e in result.pll_events],
    }
    for kind in ("lock", "settle", "release"):
        event = result.event(kind)
        if event is not None:
            section[f"{kind}_time_s"] = event.t - pll.t0
            section[f"{kind}_periods"] = (event.t - pll.t0) / period
    if pll.settled is not None:
        point = pll.settled
        T = 2.0 * math.pi / (rig.omega0 * point.Omega_c)
        window = pll.config.settle_periods * T
        section["settled"] = {
            **dataclasses.asdict(point),
            "regime": impact_regime(result.plant_events, point.t - window, point.t, T),
        }
    return section


def _finite_dict(values: dict) -> dict:
    """JSON has no inf/NaN: such floats become None."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in values.items()
    }
