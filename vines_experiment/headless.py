"""Headless scene runs (`vines simulate`) and the writers of their output files.

Output directory: ``impacts.csv``, ``events.csv``, ``samples.csv`` and ``summary.json``. Every
float is written with 17 significant digits, which round-trips float64 exactly. The writers are
public so that the closed loop (``vines_experiment.closed_loop``) produces the same
files.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from vines_experiment.closed_loop import (
    PLL_COLUMNS,
    ClosedLoopResult,
    ProgressCallback,
    run_scene_loop,
)
from vines_experiment.regime import impact_regime
from vines_experiment.sampling import sample_times
from vines_experiment.scene import Scene
from vines_msgs_py.checks import json_safe
from vines_msgs_py.errors import VinesError
from vines_msgs_py.events import PlantEvent
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import PlantState, Samples
from vines_rig_sim.plant import ImpactPlant

SAMPLE_COLUMNS = ("t", "q1", "q1_dot", "q2", "q2_dot", "v", "w", "v_prime", "w_prime", "e")
IMPACT_COLUMNS = ("t", "wall", "rel_vel_before", "rel_vel_after", "q1", "q1_dot", "q2", "q2_dot")
EVENT_COLUMNS = (
    "t",
    "type",
    "wall",
    "rel_vel_before",
    "rel_vel_after",
    "amplitude",
    "phase",
    "omega",
)
FLOAT_FORMAT = "%.17g"
CHUNKS = 100
"""A run advances in this many chunks, so that progress can be shown."""


class SimulateError(VinesError, RuntimeError):
    """A scene cannot be run headless."""


def _float(value: float) -> str:
    return FLOAT_FORMAT % value


# --- writers ---
def write_samples_csv(path: str | Path, rig: RigParameters, samples: Samples) -> None:
    """samples.csv: SI state, normalized v, w, v', w' (Eqs. 4-6, d/dtau) and base displacement e."""
    v, w, v_prime, w_prime = rig.to_normalized_state(
        samples.q1, samples.q1_dot, samples.q2, samples.q2_dot
    )
    state = (samples.t, samples.q1, samples.q1_dot, samples.q2, samples.q2_dot)
    table = np.column_stack((*state, v, w, v_prime, w_prime, samples.e))
    np.savetxt(
        path, table, fmt=FLOAT_FORMAT, delimiter=",", header=",".join(SAMPLE_COLUMNS), comments=""
    )


def write_impacts_csv(path: str | Path, events: Iterable[PlantEvent]) -> None:
    """impacts.csv: time, wall, relative velocity before/after and the state after each impact."""
    lines = [",".join(IMPACT_COLUMNS)]
    for e in events:
        if e.type == "impact":
            s = e.state
            values = (e.t, e.rel_vel_before, e.rel_vel_after, s.q1, s.q1_dot, s.q2, s.q2_dot)
            numbers = [_float(x) for x in values]
            lines.append(",".join([numbers[0], str(e.wall), *numbers[1:]]))
    Path(path).write_text("\n".join(lines) + "\n")


def write_events_csv(path: str | Path, events: Iterable[PlantEvent]) -> None:
    """events.csv: every plant event in time order; columns that do not apply are empty."""
    lines = [",".join(EVENT_COLUMNS)]
    for e in events:
        row = dict.fromkeys(EVENT_COLUMNS, "")
        row["t"], row["type"] = _float(e.t), e.type
        if hasattr(e, "wall"):
            row["wall"] = str(e.wall)
        if e.type == "impact":
            row["rel_vel_before"] = _float(e.rel_vel_before)
            row["rel_vel_after"] = _float(e.rel_vel_after)
        if e.type == "excitation":
            seg = e.segment
            row["amplitude"], row["phase"] = _float(seg.amplitude), _float(seg.phase)
            row["omega"] = _float(seg.omega)
        lines.append(",".join(row[c] for c in EVENT_COLUMNS))
    Path(path).write_text("\n".join(lines) + "\n")


def write_summary(path: str | Path, summary: dict) -> None:
    """summary.json (floats round-trip: json writes repr)."""
    Path(path).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")


def state_summary(rig: RigParameters, t: float, state: PlantState) -> dict:
    """The state at t in SI and normalized form, for summary.json."""
    v, w, v_prime, w_prime = rig.to_normalized_state(state.q1, state.q1_dot, state.q2, state.q2_dot)
    return {
        "t": t,
        "q1": state.q1,
        "q1_dot": state.q1_dot,
        "q2": state.q2,
        "q2_dot": state.q2_dot,
        "v": v,
        "w": w,
        "v_prime": v_prime,
        "w_prime": w_prime,
    }


def event_counts(events: Iterable[PlantEvent]) -> dict[str, int]:
    """Number of plant events of each type."""
    counts = Counter(e.type for e in events)
    return {kind: counts.get(kind, 0) for kind in ("impact", "stick", "separation", "excitation")}


def run_summary(
    scene: Scene,
    plant: ImpactPlant,
    energy_initial: float,
    counts: dict[str, int],
    simulated: float,
    wall_time_s: float,
) -> dict:
    """The summary.json fields every headless run has (the PLL run adds its own)."""
    rig = scene.rig
    return {
        "scene": scene.source,
        "description": scene.description,
        "mode": scene.excitation.mode,
        "rig": rig.as_dict(),
        "t0": scene.t0,
        "duration": simulated,
        "counts": counts,
        "final_state": {**state_summary(rig, plant.t, plant.state), "phase": plant.phase},
        "energy": {"initial": energy_initial, "final": plant.energy()},
        "wall_time_s": wall_time_s,
        "real_time_factor": simulated / wall_time_s if wall_time_s > 0 else None,
    }


# --- running ---
def output_directory(out_dir: str | Path) -> Path:
    """``out_dir``, created if needed (a SimulateError if that is impossible)."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SimulateError(f"cannot use {str(out_dir)!r} as output directory: {exc}") from None
    return out_dir


def run_scene(scene: Scene, out_dir: str | Path, progress: ProgressCallback | None = None) -> dict:
    """Run ``scene`` headless, write the output files into ``out_dir``, return the summary."""
    out_dir = output_directory(out_dir)
    if scene.excitation.mode == "pll":
        return run_pll_scene(scene, out_dir, progress)
    rig = scene.rig
    plant = ImpactPlant(rig, scene.initial_state, t0=scene.t0)
    energy_initial = plant.energy()
    times = sample_times(scene.t0, scene.duration, scene.sample_rate)
    t_end = scene.t0 + scene.duration
    blocks: list[Samples] = []
    events: list[PlantEvent] = []
    started = time.perf_counter()
    for segment in scene.excitation_segments():
        plant.add_segment(segment)
    done = 0
    for chunk in range(1, CHUNKS + 1):
        t_chunk = t_end if chunk == CHUNKS else scene.t0 + scene.duration * chunk / CHUNKS
        stop = int(np.searchsorted(times, t_chunk, side="right"))
        blocks.append(plant.advance_to(t_chunk, times[done:stop]))
        events.extend(plant.pop_events())
        done = stop
        if progress is not None:
            progress(t_chunk - scene.t0, scene.duration)
    wall_time = time.perf_counter() - started
    samples = Samples.concatenate(blocks)
    write_samples_csv(out_dir / "samples.csv", rig, samples)
    write_impacts_csv(out_dir / "impacts.csv", events)
    write_events_csv(out_dir / "events.csv", events)
    counts = {**event_counts(events), "samples": len(samples)}
    summary = run_summary(scene, plant, energy_initial, counts, scene.duration, wall_time)
    write_summary(out_dir / "summary.json", summary)
    return summary


def terminal_progress(stream=None) -> ProgressCallback | None:
    """A one-line percentage on ``stream`` (stderr) when it is a TTY, else None."""
    stream = stream or sys.stderr
    if not stream.isatty():
        return None

    def show(t_done: float, t_total: float) -> None:
        percent = 100.0 * t_done / t_total if t_total > 0 else 100.0
        end = "\n" if t_done >= t_total else ""
        stream.write(f"\rsimulating: {percent:5.1f}% of {t_total:g} s{end}")
        stream.flush()

    return show


# --- PLL scenes ---
def run_pll_scene(
    scene: Scene, out_dir: str | Path, progress: ProgressCallback | None = None
) -> dict:
    """Run a PLL-mode scene: the plant runner's files plus pll.csv; return the summary.

    events.csv holds the plant's events and the PLL's (lock, lock_lost, settle, release,
    cannot_lock) in time order; summary.json adds a ``pll`` section with the settled state.
    """
    out_dir = output_directory(out_dir)
    rig, G = scene.rig, scene.excitation.G
    result = run_scene_loop(scene, progress)
    events = sorted([*result.plant_events, *result.pll_events], key=lambda e: e.t)
    write_samples_csv(out_dir / "samples.csv", rig, result.samples)
    write_impacts_csv(out_dir / "impacts.csv", result.plant_events)
    write_events_csv(out_dir / "events.csv", events)
    write_pll_csv(out_dir / "pll.csv", result.pll_rows)
    counts = {
        **event_counts(result.plant_events),
        "samples": len(result.samples),
        "control_steps": result.control_steps,
    }
    simulated = result.t_end - scene.t0
    summary = run_summary(
        scene, result.plant, result.energy_initial, counts, simulated, result.wall_time_s
    )
    summary["duration_limit"] = scene.duration
    summary["pll"] = pll_summary(result, G)
    write_summary(out_dir / "summary.json", summary)
    return summary


def write_pll_csv(path: str | Path, rows: list[tuple]) -> None:
    """pll.csv: the loop state per control step (PLL_COLUMNS), floats round-trip."""
    lines = [",".join(PLL_COLUMNS)]
    for *floats, count, status in rows:
        cells = [FLOAT_FORMAT % x for x in floats]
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
        "events": [json_safe(dataclasses.asdict(e)) for e in result.pll_events],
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
