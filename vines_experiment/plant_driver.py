"""The plant side of the closed loop, as a pure driver: the plant core plus the decisions the
plant node and the headless runner share (control grid, samples due, release bookkeeping,
end of scene). A real rig's driver offers the same calls over its hardware.

The driver holds nothing that grows with the run: the sample grid is computed piece by piece
and the plant's events are handed out per interval. Caps (``vines_experiment.limits``): the
plant's events per run, and the samples of one control interval."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from typing import NamedTuple

from vines_experiment import limits, measurement_chain
from vines_experiment.actuator_model import ActuatorModel, apply_segment, command_in_force
from vines_experiment.end_rule import EndOfScene
from vines_experiment.sampling import SampleGrid
from vines_experiment.scene import Scene
from vines_msgs_py.events import PlantEvent
from vines_msgs_py.excitation import DRIVE_STATES, ExcitationCommand, ExcitationSegment
from vines_msgs_py.state import PlantState, Samples
from vines_rig_sim import EventCapError, ImpactPlant


class Interval(NamedTuple):
    """What one advance produced: the samples due in it (None when not wanted), the plant's
    events, and the excitation segment in force at its start. With a measurement chain
    (``scene.sensors`` not exact) ``samples`` are the measured values and ``ground_truth``
    the plant's exact state at the same times (else None: the samples are exact)."""

    samples: Samples | None
    events: list[PlantEvent]
    segment_before: ExcitationSegment
    ground_truth: Samples | None = None


class PlantDriver:
    """Advance the plant over control intervals, apply commands, decide the end of scene.

    Control instant n is ``t0 + n * control_period``, computed as exactly this expression
    (:meth:`control_time`) wherever a control instant is needed (docs/architecture.md).
    """

    def __init__(self, scene: Scene, control_period: float) -> None:
        self.scene = scene
        self.rig = scene.rig
        self.t0, self.t_limit = scene.t0, scene.t_limit
        self.control_period = control_period
        limits.check_samples_per_interval(scene.sample_rate, control_period, "control interval")
        self.plant = new_plant(scene)
        self.actuator = ActuatorModel.for_scene(scene)  # the shaker; None when ideal
        with events_capped():
            for segment in scene.excitation_segments():
                apply_segment(self.plant, self.actuator, segment)
        self.energy_initial = self.plant.energy()
        self.samples = SampleGrid(scene.t0, scene.duration, scene.sample_rate)
        self.next_sample = 0
        # noise, quantization, delay (docs/sensors.md); None when exact: no work added
        self.chain = measurement_chain.for_scene(
            scene.sensors, scene.t0, self.samples, control_period, self.t_limit
        )
        self.release_time = math.inf
        self.drive_state = DRIVE_STATES[0]
        self.end_rule = EndOfScene(scene.rig, scene.end, self.t_limit, last_impact=scene.t0)
        self.stop_reason = ""

    # --- the control grid -------------------------------------------------------------------
    def control_time(self, n: int) -> float:
        """t_n = t0 + n Tc: the one control-instant expression (closed-loop contract)."""
        return self.t0 + n * self.control_period

    def on_grid(self, n: int) -> bool:
        """Whether control instant n lies within the scene (not cut at its end)."""
        return self.control_time(n) <= self.t_limit

    def cut_time(self, n: int) -> float:
        """t_n, or the scene's end when t_n lies beyond it."""
        return min(self.control_time(n), self.t_limit)

    # --- advancing -------------------------------------------------------------------------
    def skip_samples_to(self, t: float) -> bool:
        """Mark the output samples up to ``t`` as handled; whether any were due."""
        stop = self.samples.index_after(t)
        due = stop > self.next_sample
        self.next_sample = max(self.next_sample, stop)
        return due

    def advance(self, t: float, with_samples: bool = True) -> Interval:
        """Advance the plant to ``t`` with the output samples due on the way (samples never
        change the integration: without them the trajectory is bit-identical)."""
        if self.chain is not None:
            return self._advance_measured(t, with_samples)
        segment_before = self.plant.segment
        stop = self.samples.index_after(t)
        times = self.samples.times(self.next_sample, stop) if with_samples else None
        self.next_sample = stop
        with events_capped():
            samples = self.plant.advance_to(t, times)
        events = self.plant.pop_events()
        self.end_rule.observe(events)
        return Interval(samples if with_samples else None, events, segment_before)

    def _advance_measured(self, t: float, with_samples: bool) -> Interval:
        """:meth:`advance` through the measurement chain: measured samples and their ground
        truth. The chain takes every sample due, wanted or not (its noise streams stay
        aligned, docs/sensors.md)."""
        assert self.chain is not None
        segment_before = self.plant.segment
        stop = self.samples.index_after(t)
        times = self.samples.times(self.next_sample, stop)
        self.next_sample = stop
        with events_capped():
            samples, truth = self.chain.advance(self.plant, t, times)
        events = self.plant.pop_events()
        self.end_rule.observe(events)
        if not with_samples:
            return Interval(None, events, segment_before)
        return Interval(samples, events, segment_before, truth)

    def advance_to_control_instant(self, n: int, with_samples: bool = True) -> Interval:
        return self.advance(self.cut_time(n), with_samples)

    def measurement(self) -> PlantState:
        """The state at ``plant.t`` (the controller's input at a control instant), as the
        measurement chain reports it (the exact state when ``scene.sensors`` is exact)."""
        if self.chain is None:
            return self.plant.state
        return self.chain.measurement(self.plant)

    # --- commands ----------------------------------------------------------------------------
    def add_segment(self, segment: ExcitationSegment) -> None:
        """Queue a segment; a switch-off (amplitude 0 after a drive: the command's, not the
        base's behind a shaker) marks the release time."""
        switch_off = segment.amplitude == 0.0
        if switch_off and command_in_force(self.plant, self.actuator).amplitude != 0.0:
            self.release_time = min(self.release_time, segment.t_start)
        with events_capped():
            if self.actuator is None:
                self.plant.add_segment(segment)
            else:
                self.actuator.apply(self.plant, segment)  # through the shaker

    def apply(self, command: ExcitationCommand) -> list[PlantEvent]:
        """Apply a command answering the current control instant; the events it caused."""
        self.drive_state = command.drive_state
        for segment in command.segments:
            self.add_segment(segment)
        return self.plant.pop_events()

    def apply_late(self, command: ExcitationCommand) -> list[PlantEvent]:
        """Apply a command that arrived after its segments began (real time): segments already
        begun are re-based to the plant time (same sinusoid); a late switch-off happens at the
        next zero crossing."""
        t = self.plant.t
        self.drive_state = command.drive_state
        for segment in command.segments:
            if segment.t_start < t:
                if segment.amplitude == 0.0:
                    segment = command_in_force(self.plant, self.actuator).followed_by_rest(t)
                else:
                    segment = ExcitationSegment(
                        t, segment.amplitude, segment.phase_at(t), segment.omega
                    )
            self.add_segment(segment)
        return self.plant.pop_events()

    def switch_off(self, t: float) -> ExcitationSegment:
        """Excitation off at its next zero crossing after ``t`` (watchdog, teardown)."""
        rest = command_in_force(self.plant, self.actuator).followed_by_rest(t)
        self.add_segment(rest)
        return rest

    # --- the end of the scene ------------------------------------------------------------------
    def end_reason(self, t_n: float) -> str:
        """Why the scene ends at ``t_n`` ("" while it goes on); kept in ``stop_reason``."""
        self.stop_reason = self.end_rule.reason(
            t_n, self.drive_state, self.release_time, lambda: self.plant.state
        )
        return self.stop_reason

    def base_force(self, segment: ExcitationSegment, t: float, e: float) -> float:
        """k e + c e', the force the base applies to the primary (Eq. 1)."""
        return self.rig.k * e + self.rig.c * segment.rate(t)


def new_plant(scene: Scene) -> ImpactPlant:
    """The plant of ``scene`` at t0, capped at ``limits.MAX_EVENTS_PER_RUN`` events."""
    return ImpactPlant(
        scene.rig, scene.initial_state, scene.t0, max_events=limits.MAX_EVENTS_PER_RUN
    )


@contextmanager
def events_capped() -> Iterator[None]:
    """The plant's cap on events per run reported as the run's cap (limits.events_exceeded)."""
    try:
        yield
    except EventCapError as exc:
        raise limits.events_exceeded(exc.t) from None
