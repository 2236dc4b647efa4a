"""Headless scene runs (``vines simulate``) and the writers of their output files.

Output directory: ``impacts.csv``, ``events.csv``, ``samples.csv``, ``summary.json`` (and
``pll.csv`` in PLL mode). With a measurement chain (``sensors:`` not exact, docs/sensors.md)
samples.csv holds the measured values and ``ground_truth.csv`` (same columns) the plant's
exact state at the same times; events and impacts are the plant's own (exact). Every float
is written with 17 significant digits, which round-trips float64 exactly.

A run streams its samples and events to the files as it advances (:class:`RunWriter`) and
keeps only running counters for the summary, so its memory does not grow with the scene's
duration; the caps of ``vines_experiment.limits`` bound the rest. The files are written under
temporary names (``<name>.partial``) and renamed to their names only when the run succeeded,
``summary.json`` last: a directory with a ``summary.json`` holds one complete run. A
directory that holds earlier outputs is refused unless ``force`` (then they are removed
before the run starts, so that a failed run leaves none of them behind).
"""

from __future__ import annotations

import bisect
import dataclasses
import json
import math
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable
from pathlib import Path
from types import TracebackType
from typing import TextIO

from vines_experiment import limits, measurement_chain
from vines_experiment.actuator_model import ActuatorModel, apply_segment
from vines_experiment.closed_loop import (
    PLL_COLUMNS,
    ClosedLoopResult,
    ProgressCallback,
    Step,
    run_scene_loop,
)
from vines_experiment.excitation_level import resonance_warnings
from vines_experiment.plant_driver import events_capped, new_plant
from vines_experiment.regime import SettleWindow, describe, impact_regime, is_backbone_regime
from vines_experiment.sample_csv import (
    FLOAT_FORMAT,
    SAMPLE_BLOCK,
    SAMPLE_COLUMNS,
    SampleFile,
    sample_csv,
    sample_lines,
)
from vines_experiment.sampling import SampleGrid, sample_times
from vines_experiment.scene import Scene
from vines_msgs_py.checks import json_safe
from vines_msgs_py.errors import VinesError
from vines_msgs_py.events import (
    ExcitationEvent,
    ImpactEvent,
    PlantEvent,
    PLLEvent,
    SeparationEvent,
    StickEvent,
)
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import PlantState, Samples
from vines_rig_sim.plant import ImpactPlant

__all__ = [
    "OUTPUT_FILES",
    "RunWriter",
    "SimulateError",
    "output_directory",
    "run_pll_scene",
    "run_scene",
    "sample_times",
    "terminal_progress",
    "write_events_csv",
    "write_impacts_csv",
    "write_pll_csv",
    "write_samples_csv",
    "write_summary",
]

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
EVENT_KINDS = ("impact", "stick", "separation", "excitation", "saturation")
"""The plant's event types, in the order summary.json counts them."""
OUTPUT_FILES = (
    "samples.csv", "impacts.csv", "events.csv", "pll.csv", "ground_truth.csv", "summary.json",
)  # fmt: skip
"""Every file a headless run writes (pll.csv in PLL mode only, ground_truth.csv only with a
measurement chain)."""
GROUND_TRUTH_FILE = "ground_truth.csv"
PARTIAL_SUFFIX = ".partial"
CHUNKS = 100
"""An open-loop run advances in at least this many chunks, so that progress can be shown
(more when a chunk would be longer than ``limits.CHUNK_SPAN_S`` or hold more than half of
``limits.MAX_SAMPLES_PER_CHUNK`` samples)."""


class SimulateError(VinesError, RuntimeError):
    """A scene cannot be run headless."""


def _float(value: float) -> str:
    return FLOAT_FORMAT % value


# --- the lines of the files ---
def impact_line(e: ImpactEvent) -> str:
    """impacts.csv row: time, wall, relative velocity before/after, the state after."""
    s = e.state
    values = (e.t, e.rel_vel_before, e.rel_vel_after, s.q1, s.q1_dot, s.q2, s.q2_dot)
    numbers = [_float(x) for x in values]
    return ",".join([numbers[0], str(e.wall), *numbers[1:]]) + "\n"


def event_line(e: PlantEvent | PLLEvent) -> str:
    """events.csv row of a plant or PLL event; columns that do not apply are empty."""
    row = dict.fromkeys(EVENT_COLUMNS, "")
    row["t"], row["type"] = _float(e.t), e.type
    if isinstance(e, ImpactEvent | StickEvent | SeparationEvent):
        row["wall"] = str(e.wall)
    if isinstance(e, ImpactEvent):
        row["rel_vel_before"] = _float(e.rel_vel_before)
        row["rel_vel_after"] = _float(e.rel_vel_after)
    if isinstance(e, ExcitationEvent):
        seg = e.segment
        row["amplitude"], row["phase"] = _float(seg.amplitude), _float(seg.phase)
        row["omega"] = _float(seg.omega)
    return ",".join(row[c] for c in EVENT_COLUMNS) + "\n"


def pll_line(row: tuple) -> str:
    """pll.csv row (PLL_COLUMNS): the loop state at one control step."""
    *floats, count, status = row
    return ",".join([*(FLOAT_FORMAT % x for x in floats), str(count), status]) + "\n"


def _header(columns: tuple[str, ...]) -> str:
    return ",".join(columns) + "\n"


# --- whole-file writers (the same bytes as a run's streamed files) ---
def write_samples_csv(path: str | Path, rig: RigParameters, samples: Samples) -> None:
    """samples.csv: SI state, normalized v, w, v', w' (Eqs. 4-6, d/dtau) and base displacement e."""
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(_header(SAMPLE_COLUMNS))
        stream.writelines(sample_lines(rig, samples))


def write_impacts_csv(path: str | Path, events: Iterable[PlantEvent]) -> None:
    """impacts.csv: time, wall, relative velocity before/after and the state after each impact."""
    lines = [impact_line(e) for e in events if isinstance(e, ImpactEvent)]
    Path(path).write_text(_header(IMPACT_COLUMNS) + "".join(lines))


def write_events_csv(path: str | Path, events: Iterable[PlantEvent | PLLEvent]) -> None:
    """events.csv: every plant event in time order; columns that do not apply are empty."""
    Path(path).write_text(_header(EVENT_COLUMNS) + "".join(event_line(e) for e in events))


def write_pll_csv(path: str | Path, rows: list[tuple]) -> None:
    """pll.csv: the loop state per control step (PLL_COLUMNS), floats round-trip."""
    Path(path).write_text(_header(PLL_COLUMNS) + "".join(pll_line(row) for row in rows))


def write_summary(path: str | Path, summary: dict) -> None:
    """summary.json (floats round-trip: json writes repr)."""
    Path(path).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")


# --- the output directory ---
def output_directory(out_dir: str | Path, force: bool = False) -> Path:
    """``out_dir``, created if needed. A SimulateError if that is impossible, or if it holds
    earlier outputs (OUTPUT_FILES) and not ``force``; with ``force`` they are removed."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        earlier = [name for name in OUTPUT_FILES if (out_dir / name).exists()]
        if earlier and not force:
            raise SimulateError(
                f"{str(out_dir)!r} holds earlier outputs ({', '.join(earlier)}): choose another "
                "output directory or replace them with --force (force=True)"
            )
        for name in earlier:
            (out_dir / name).unlink()
    except OSError as exc:
        raise SimulateError(f"cannot use {str(out_dir)!r} as output directory: {exc}") from None
    return out_dir


class RunFiles:
    """The output files of one run, open under temporary names until :meth:`commit`.

    As a context manager: leaving it with an exception (or without a commit) closes and
    removes the temporary files, so that nothing of a failed run is left.
    """

    def __init__(self, out_dir: Path, names: tuple[str, ...]) -> None:
        self.out_dir = out_dir
        self.names = names
        self.streams: dict[str, TextIO] = {}
        self.on_discard: list[Callable[[], None]] = []  # e.g. stop a forked sample writer
        try:
            for name in OUTPUT_FILES:  # partial files of an earlier run that was killed
                self._partial(name).unlink(missing_ok=True)
            for name in names:
                path = self._partial(name)  # closed by commit or discard:
                self.streams[name] = open(path, "w", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            self.discard()
            raise SimulateError(f"cannot write into {str(out_dir)!r}: {exc}") from None

    def _close(self) -> None:
        for stream in self.streams.values():
            stream.close()

    def _partial(self, name: str) -> Path:
        return self.out_dir / (name + PARTIAL_SUFFIX)

    def __enter__(self) -> RunFiles:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.discard()

    def commit(self, summary: dict) -> None:
        """Close the files, write summary.json, give every file its name (summary.json last)."""
        try:
            self._close()
            write_summary(self._partial("summary.json"), summary)
            for name in (*self.names, "summary.json"):
                os.replace(self._partial(name), self.out_dir / name)
        except OSError as exc:
            raise SimulateError(f"cannot write into {str(self.out_dir)!r}: {exc}") from None
        self.streams = {}
        self.on_discard = []  # committed: nothing left to stop

    def discard(self) -> None:
        """Close and remove the temporary files (nothing once committed)."""
        for cleanup in self.on_discard:
            cleanup()
        self.on_discard = []
        self._close()
        for name in (*self.streams, "summary.json"):
            self._partial(name).unlink(missing_ok=True)
        self.streams = {}


# --- streaming a run into its files ---
class RunWriter:
    """Writes a run's samples and events to its files as they come, and counts them.

    PLL events (given with :meth:`add_pll_events`, possibly ahead of the plant's time, e.g.
    the release at the next zero crossing) join events.csv in time order, after the plant
    events at the same time.
    """

    def __init__(self, rig: RigParameters, files: RunFiles, expected_samples: int = 0) -> None:
        """``expected_samples``: about how many samples the run writes (a forked formatter
        pays only for many, :func:`vines_experiment.sample_csv.sample_csv`)."""
        self.rig = rig
        self.impacts_csv = files.streams["impacts.csv"]
        self.events_csv = files.streams["events.csv"]
        self.samples_out = self._sample_file(files, "samples.csv", expected_samples)
        self.truth_out = self._sample_file(files, GROUND_TRUTH_FILE, expected_samples)
        self._truth: list[Samples] = []
        self.impacts_csv.write(_header(IMPACT_COLUMNS))
        self.events_csv.write(_header(EVENT_COLUMNS))
        self.counts = dict.fromkeys(EVENT_KINDS, 0)
        self.sample_count = 0
        self._buffered: list[Samples] = []
        self._buffered_count = 0
        self._pending: list[PLLEvent] = []  # PLL events not yet written, in time order

    def _sample_file(self, files: RunFiles, name: str, expected: int) -> SampleFile | None:
        """The writer of samples file ``name`` (None if the run has no such file)."""
        if name not in files.streams:
            return None
        files.streams[name].write(_header(SAMPLE_COLUMNS))
        writer = sample_csv(files.streams[name], self.rig, expected)
        files.on_discard.append(writer.abort)
        return writer

    def add_samples(self, samples: Samples, ground_truth: Samples | None = None) -> None:
        """Samples in time order (buffered up to SAMPLE_BLOCK of them); with a measurement
        chain the measured ones and the exact ``ground_truth`` at the same times."""
        count = len(samples)
        if count == 0:
            return
        self.sample_count += count
        if self.truth_out is not None and ground_truth is not None:
            self._truth.append(ground_truth)
        self._buffered.append(samples)
        self._buffered_count += count
        if self._buffered_count >= SAMPLE_BLOCK:
            self._flush_samples()

    def _flush_samples(self) -> None:
        for writer, parts in ((self.samples_out, self._buffered), (self.truth_out, self._truth)):
            if writer is not None and parts:
                writer.write(parts[0] if len(parts) == 1 else Samples.concatenate(parts))
        self._buffered, self._buffered_count, self._truth = [], 0, []

    def add_plant_events(self, events: list[PlantEvent]) -> None:
        """Plant events in time order."""
        pending, counts = self._pending, self.counts
        for e in events:
            while pending and pending[0].t < e.t:
                self.events_csv.write(event_line(pending.pop(0)))
            counts[e.type] += 1
            if isinstance(e, ImpactEvent):
                self.impacts_csv.write(impact_line(e))
            self.events_csv.write(event_line(e))

    def add_pll_events(self, events: list[PLLEvent]) -> None:
        """PLL events, written once no plant event can come before them."""
        for e in events:
            bisect.insort_right(self._pending, e, key=lambda p: p.t)

    def close(self) -> None:
        """Write what is buffered and the remaining PLL events; wait for the samples files."""
        self._flush_samples()
        for e in self._pending:
            self.events_csv.write(event_line(e))
        self._pending = []
        for writer in (self.samples_out, self.truth_out):
            if writer is not None:
                writer.close()


class PLLRunWriter(RunWriter):
    """A closed-loop run (a :class:`~vines_experiment.closed_loop.StepSink`): the plant's
    files plus pll.csv, and the impacts of the settle window."""

    def __init__(self, scene: Scene, files: RunFiles) -> None:
        super().__init__(
            scene.rig, files, SampleGrid(scene.t0, scene.duration, scene.sample_rate).count
        )
        assert scene.pll is not None  # run_pll_scene checks it
        self.pll_csv = files.streams["pll.csv"]
        self.pll_csv.write(_header(PLL_COLUMNS))
        self.settle_window = SettleWindow(scene.rig, scene.pll.settle_periods)

    def record(self, step: Step, pll_events: list[PLLEvent], row: tuple | None) -> None:
        interval = step.interval
        if interval.samples is not None:
            self.add_samples(interval.samples, interval.ground_truth)
        self.add_plant_events(interval.events)
        self.settle_window.add_plant_events(interval.events)
        if pll_events:
            self.add_pll_events(pll_events)
            self.settle_window.add_pll_events(pll_events)
        if row is not None:
            self.pll_csv.write(pll_line(row))


# --- summaries ---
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
    return {kind: counts.get(kind, 0) for kind in EVENT_KINDS}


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
        "excitation": excitation_summary(scene),
        "warnings": [],
    }


def excitation_summary(scene: Scene) -> dict:
    """The level as given and resolved: G (3) and E [m] beside the scene's own keys."""
    excitation = scene.excitation
    section = excitation.as_mapping()
    if excitation.mode != "free" and excitation.G is not None:
        section |= {"G": excitation.G, "E": float(scene.rig.E_from_G(excitation.G))}
    return section


# --- running ---
def run_scene(
    scene: Scene,
    out_dir: str | Path,
    progress: ProgressCallback | None = None,
    force: bool = False,
) -> dict:
    """Run ``scene`` headless, write the output files into ``out_dir``, return the summary.

    ``force``: replace earlier outputs in ``out_dir`` (else they are an error).
    """
    limits.check_scene(scene)
    if scene.excitation.mode == "pll":
        return run_pll_scene(scene, out_dir, progress, force)
    out_dir = output_directory(out_dir, force)
    names = ("samples.csv", "impacts.csv", "events.csv", *_truth_file(scene))
    with RunFiles(out_dir, names) as files:
        writer = RunWriter(
            scene.rig, files, SampleGrid(scene.t0, scene.duration, scene.sample_rate).count
        )
        started = time.perf_counter()
        plant = new_plant(scene)
        energy_initial = plant.energy()
        actuator = ActuatorModel.for_scene(scene)  # the shaker; None when ideal
        with events_capped():
            for segment in scene.excitation_segments():
                apply_segment(plant, actuator, segment)
            _advance_open_loop(scene, plant, writer, progress)
        writer.close()
        wall_time = time.perf_counter() - started
        counts = {**writer.counts, "samples": writer.sample_count}
        summary = run_summary(scene, plant, energy_initial, counts, scene.duration, wall_time)
        summary["warnings"] += saturation_warnings(counts)
        _add_sensors(summary, scene)
        files.commit(summary)
    return summary


def scene_sample_count(scene: Scene) -> int:
    """The samples of ``scene`` at most (a closed loop may end sooner, on inactivity)."""
    return SampleGrid(scene.t0, scene.duration, scene.sample_rate).count


def open_loop_chunks(scene: Scene, sample_count: int) -> int:
    """How many equal chunks an open-loop run of ``scene`` advances in (CHUNKS or more)."""
    by_span = math.ceil(scene.duration / limits.CHUNK_SPAN_S)
    by_samples = math.ceil(2 * sample_count / limits.MAX_SAMPLES_PER_CHUNK)
    return max(CHUNKS, by_span, by_samples)


def _advance_open_loop(
    scene: Scene, plant: ImpactPlant, writer: RunWriter, progress: ProgressCallback | None
) -> None:
    """Advance ``plant`` to the scene's end chunk by chunk, streaming into ``writer``."""
    grid = SampleGrid(scene.t0, scene.duration, scene.sample_rate)
    t_end = scene.t0 + scene.duration
    chain = measurement_chain.for_scene(scene.sensors, scene.t0, grid)  # None: exact
    chunks = open_loop_chunks(scene, grid.count)
    report_every = max(1, chunks // CHUNKS)
    done = 0
    for chunk in range(1, chunks + 1):
        t_chunk = t_end if chunk == chunks else scene.t0 + scene.duration * chunk / chunks
        stop = grid.index_after(t_chunk)
        if chain is None:
            writer.add_samples(plant.advance_to(t_chunk, grid.times(done, stop)))
        else:
            writer.add_samples(*chain.advance(plant, t_chunk, grid.times(done, stop)))
        writer.add_plant_events(plant.pop_events())
        done = stop
        if progress is not None and (chunk % report_every == 0 or chunk == chunks):
            progress(t_chunk - scene.t0, scene.duration)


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
    scene: Scene,
    out_dir: str | Path,
    progress: ProgressCallback | None = None,
    force: bool = False,
) -> dict:
    """Run a PLL-mode scene: the plant runner's files plus pll.csv; return the summary.

    events.csv holds the plant's events and the PLL's (lock, lock_lost, settle, release,
    cannot_lock) in time order; summary.json adds a ``pll`` section with the settled state.
    """
    if scene.pll is None:
        raise SimulateError(f"scene {scene.source} has no PLL (excitation.mode is not pll)")
    out_dir = output_directory(out_dir, force)
    names = ("samples.csv", "impacts.csv", "events.csv", "pll.csv", *_truth_file(scene))
    with RunFiles(out_dir, names) as files:
        writer = PLLRunWriter(scene, files)
        result = run_scene_loop(scene, progress, sink=writer)
        writer.close()
        counts = {
            **writer.counts,
            "samples": writer.sample_count,
            "control_steps": result.control_steps,
        }
        simulated = result.t_end - scene.t0
        summary = run_summary(
            scene, result.plant, result.energy_initial, counts, simulated, result.wall_time_s
        )
        summary["duration_limit"] = scene.duration
        summary["pll"] = pll_summary(result, scene.excitation.G, writer.settle_window.regime())
        summary["warnings"] = run_warnings(scene, summary["pll"]) + saturation_warnings(counts)
        _add_sensors(summary, scene)
        files.commit(summary)
    return summary


def _truth_file(scene: Scene) -> tuple[str, ...]:
    """ground_truth.csv when the scene measures through a chain (else samples are exact)."""
    return () if scene.sensors.exact else (GROUND_TRUTH_FILE,)


def _add_sensors(summary: dict, scene: Scene) -> None:
    """summary.json ``sensors``: the chain's settings and the ground-truth file (only with
    a chain: an exact scene's summary stays as it was)."""
    if not scene.sensors.exact:
        summary["sensors"] = {
            **dataclasses.asdict(scene.sensors),
            "ground_truth": GROUND_TRUTH_FILE,
        }


def pll_summary(result: ClosedLoopResult, G: float, settled_regime: str | None = None) -> dict:
    """The summary.json ``pll`` section: outcome, settled point, lock/settle times, events.

    ``settled_regime``: the impact pattern of the settle window when the run's impacts were
    not kept (a streamed run); else it is worked out from ``result.plant_events``.
    """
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
    if pll.noise is not None:  # the detectors' thresholds at the last driving step
        section["noise"] = {
            "reference_noise": pll.noise.sigma_v,
            "detector_noise": pll.noise_relative,
            "lock_tolerance": pll.lock.tolerance,
            "settle_tolerance": pll.settle.tolerance,
            "modulation_tolerance": pll.modulation.tolerance,
        }
    if pll.settled is not None:
        point = pll.settled
        T = 2.0 * math.pi / (rig.omega0 * point.Omega_c)
        window = pll.config.settle_periods * T
        regime = settled_regime
        if regime is None:
            regime = impact_regime(result.plant_events, point.t - window, point.t, T)
        section["settled"] = {**dataclasses.asdict(point), "regime": regime}
        section["regime"] = regime
        section["regime_description"] = describe(regime)
    return section


def saturation_warnings(counts: dict[str, int]) -> list[str]:
    """A note when the actuator limited commands (each one a ``saturation`` event)."""
    count = counts.get("saturation", 0)
    if not count:
        return []
    return [
        f"the actuator limited {count} command(s) to its amplitude/velocity limits "
        "(saturation events in events.csv): the base did not follow the command"
    ]


def run_warnings(scene: Scene, pll_section: dict | None = None) -> list[str]:
    """The summary's ``warnings``: a level whose resonance is outside the stable range
    (before the run), and a settle on anything but the symmetric 2-IPP motion (after it)."""
    notes = resonance_warnings(scene.excitation, scene.rig)
    regime = (pll_section or {}).get("regime")
    if regime is not None and not is_backbone_regime(regime):
        notes.append(
            f"the PLL settled on {describe(regime)} ({regime}): "
            + ("its decay is not the backbone (66) of the considered mode")
        )
    return notes
