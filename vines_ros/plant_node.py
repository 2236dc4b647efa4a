"""``vines-plant``: the plant core (:class:`vines_rig_sim.plant.ImpactPlant`) as a ROS 2 node.

Modes (docs/interfaces.md):

* ``lockstep``: deterministic. With a PLL the plant publishes the measurement at t_n and
  advances to t_{n+1} only when the command answering it has arrived; without one it runs
  as fast as it can. It publishes ``/clock`` (every node uses sim time).
* ``realtime``: a steady wall-clock timer advances ``tick_period`` of plant time per tick
  (``tick_period / real_time_factor`` of wall time; ``/clock`` is published and the other
  nodes use sim time when the factor is not 1). Tick lateness is measured for every tick,
  late ticks are counted and reported (a ``late_ticks`` event), never dropped: a late tick
  advances the plant to where it should be. The command watchdog switches the excitation
  off at its next zero crossing when commands stop for ``watchdog_timeout`` s.

The node publishes nothing but the description until the start-up handshake is met, and
builds no message for a topic nobody subscribed to.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from vines_experiment.closed_loop import EndOfScene
from vines_experiment.headless import sample_times
from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_msgs_py.excitation import ExcitationSegment
from vines_rig_sim.plant import ImpactPlant
from vines_ros.handshake import StartupGate, wait_for_parameter
from vines_ros.node_process import declare_common_parameters, run_node_process
from vines_ros.publishing import CountingPublisher, publish_end

NODE_NAME = "vines_plant"
MODES = ("lockstep", "realtime")
FREE_RUN_SLICE_S = 0.02
"""Lock-step without a controller: wall time spent per timer callback before yielding."""


class PlantNodeError(VinesError):
    """A plant node parameter or a command is invalid."""


class TickSchedule:
    """Wall-clock schedule of real-time ticks: tick k is due at ``start + k * period``.

    :meth:`due` returns how many ticks are due at wall time ``now`` and records the
    lateness (now - due time) of each tick it hands out; a tick more than ``tolerance`` s
    late counts as late. Ticks that were skipped by a slow callback are handed out (and
    counted) at the next call, so no tick is ever silently dropped.
    """

    def __init__(
        self, period: float, start: float, tolerance: float, total: int | None = None
    ) -> None:
        self.period, self.start, self.tolerance = period, start, tolerance
        self.total = total  # no tick beyond this one
        self.ticks = 0
        self.late = 0
        self.lateness: list[float] = []

    def due(self, now: float) -> int:
        """Ticks handed out so far, including the ones newly due at ``now``."""
        target = math.floor((now - self.start) / self.period + 1e-9)
        if self.total is not None:
            target = min(target, self.total)
        for k in range(self.ticks + 1, target + 1):
            lateness = now - (self.start + k * self.period)
            self.lateness.append(lateness)
            if lateness > self.tolerance:
                self.late += 1
        self.ticks = max(self.ticks, target)
        return self.ticks

    def summary(self) -> dict[str, float]:
        values = np.asarray(self.lateness) if self.lateness else np.zeros(1)
        return {
            "count": float(self.late),
            "ticks": float(self.ticks),
            "tolerance": self.tolerance,
            "lateness_p50": float(np.percentile(values, 50)),
            "lateness_p99": float(np.percentile(values, 99)),
            "lateness_max": float(values.max()),
        }


class CommandWatchdog:
    """Trips once when no command arrived for ``timeout`` s of plant time (0: disabled)."""

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.last_command: float | None = None
        self.tripped = False

    def feed(self, t: float) -> None:
        self.last_command = t

    def check(self, t: float) -> bool:
        """True exactly once: at the first ``t`` more than ``timeout`` after the last command."""
        if self.tripped or self.timeout <= 0.0 or self.last_command is None:
            return False
        if t - self.last_command > self.timeout:
            self.tripped = True
        return self.tripped


class PlantNode(Node):
    """Thin shell around ImpactPlant: advance, publish, apply commands (docs/interfaces.md)."""

    NODE_NAME = NODE_NAME

    def __init__(self, parameter_overrides=None, *, context=None) -> None:
        super().__init__(NODE_NAME, context=context, parameter_overrides=parameter_overrides or [])
        from vines_experiment.scene import load_scene

        declare_common_parameters(self)
        self.declare_parameter("tick_period", 1e-3)
        self.declare_parameter("late_tolerance", 0.0)
        self.declare_parameter("watchdog_timeout", 0.2)
        self.mode = self.get_parameter("mode").value
        if self.mode not in MODES:
            raise PlantNodeError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        self.real_time_factor = float(self.get_parameter("real_time_factor").value)
        if not (math.isfinite(self.real_time_factor) and self.real_time_factor > 0.0):
            raise PlantNodeError(f"real_time_factor must be > 0, got {self.real_time_factor}")

        self.scene = scene = load_scene(self.get_parameter("scene").value)
        self.rig = scene.rig
        self.t0 = scene.t0
        self.t_limit = scene.t0 + scene.duration
        self.controlled = scene.pll is not None
        self.Tc = 1.0 / scene.pll.control_rate if self.controlled else self._tick_period()
        if self.mode == "realtime":
            self.tick, self.ticks_per_control = self._realtime_ticks()
        self.plant = ImpactPlant(self.rig, scene.initial_state, self.t0)
        for segment in scene.excitation_segments():
            self.plant.add_segment(segment)
        self.sample_times = sample_times(self.t0, scene.duration, scene.sample_rate)
        self.next_sample = 0
        self.n = 0  # control step whose measurement is published next / was published last
        self.release_time = math.inf
        self.drive_state = topics.DRIVE_STATES[0]
        self.end_rule = EndOfScene(self.rig, scene.pll, self.t_limit, last_impact=self.t0)
        self.stop_reason = ""
        self.finished = False
        self.exit_code = 0
        self.watchdog = CommandWatchdog(float(self.get_parameter("watchdog_timeout").value))
        self.schedule: TickSchedule | None = None
        self.round_trips: list[float] = []  # lock-step: measurement out -> command in [s]

        self.state_pub = CountingPublisher(self, topics.STATE)
        self.measurement_pub = CountingPublisher(self, topics.MEASUREMENT)
        self.events_pub = CountingPublisher(self, topics.PLANT_EVENTS)
        self.clock_pub = CountingPublisher(self, topics.CLOCK)
        self.description_pub = CountingPublisher(self, topics.DESCRIPTION)
        self._outputs = [
            self.state_pub,
            self.measurement_pub,
            self.events_pub,
            self.clock_pub,
            self.description_pub,
        ]
        extra = []
        if self.controlled:
            self._command_sub = self.create_subscription(
                topics.COMMAND.msg_class(),
                topics.COMMAND.name,
                self._on_command,
                topics.COMMAND.qos(),
            )
            extra.append(
                ("a command publisher", lambda: self._command_sub.get_publisher_count() > 0)
            )
        self.description_pub.publish(topics.encode_description(self._description()))
        self._gate = StartupGate(
            self._outputs,
            wait_for_parameter(self),
            float(self.get_parameter("startup_timeout").value),
            extra,
        )
        self._wall_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._gate_timer = self.create_timer(0.01, self._try_start, clock=self._wall_clock)

    # --- set-up ----------------------------------------------------------------------------
    def _tick_period(self) -> float:
        period = float(self.get_parameter("tick_period").value)
        if not (math.isfinite(period) and period > 0.0):
            raise PlantNodeError(f"tick_period must be > 0 s, got {period}")
        return period

    def _description(self) -> dict:
        return {
            "rig": self.rig.as_dict(),
            "scene": self.scene.as_mapping(),
            "mode": self.mode,
            "real_time_factor": self.real_time_factor,
            "control_period": self.Tc,
            "t0": self.t0,
            "nodes": ["plant", "pll"] if self.controlled else ["plant"],
        }

    def _try_start(self) -> None:
        try:
            if not self._gate.is_open():
                return
        except VinesError as exc:
            self.get_logger().error(str(exc))
            self.exit_code, self.finished = 2, True
            self._gate_timer.cancel()
            return
        self._gate_timer.cancel()
        self.destroy_timer(self._gate_timer)
        self.wall_start = time.perf_counter()
        self._publish_samples_up_to(self.t0)  # the sample at t0, if any
        if self.mode == "realtime":
            self._start_realtime()
        elif self.controlled:
            self._publish_control_instant()
        else:
            self._free_timer = self.create_timer(0.0, self._run_free_slice, clock=self._wall_clock)

    # --- lock-step --------------------------------------------------------------------------
    def _control_time(self, n: int) -> float:
        """t_n = t0 + n Tc (closed-loop contract), the last one cut at the scene's end."""
        return min(self.t0 + n * self.Tc, self.t_limit)

    def _advance(self, t: float) -> None:
        """Advance the plant to ``t``; publish samples, events and the clock on the way."""
        segment_before = self.plant.segment
        stop = int(np.searchsorted(self.sample_times, t, side="right"))
        wanted = stop > self.next_sample and self.state_pub.wanted
        times = self.sample_times[self.next_sample : stop] if wanted else None
        self.next_sample = stop
        samples = self.plant.advance_to(t, times)  # samples never change the integration
        events = self.plant.pop_events()
        if wanted:
            self._publish_samples(samples, segment_before, events)
        self.end_rule.observe(events)
        self._publish_events(events)
        if self.clock_pub.wanted:
            self.clock_pub.publish(topics.encode_clock(t))

    def _publish_control_instant(self) -> None:
        t_n = self._control_time(self.n)
        self._measurement_sent = time.perf_counter()
        if self.measurement_pub.wanted:
            self.measurement_pub.publish(topics.encode_state(self._current_sample(t_n)))

    def _on_command(self, msg) -> None:
        if self.finished:
            return
        command = topics.decode_command(msg)
        self.watchdog.feed(self.plant.t)
        self.drive_state = command.drive_state
        if self.mode == "lockstep":
            self.round_trips.append(time.perf_counter() - self._measurement_sent)
            self._apply_lockstep(command)
        else:
            self._apply_realtime(command)

    def _apply_lockstep(self, command) -> None:
        t_n = self._control_time(self.n)
        if command.t_control != t_n:
            raise PlantNodeError(f"command answers t = {command.t_control!r}, expected {t_n!r}")
        for row in command.segments:
            self._add_segment(ExcitationSegment(*row))
        self._publish_events(self.plant.pop_events())
        if self._end_reason(t_n):
            self._finish()
            return
        self.n += 1
        self._advance(self._control_time(self.n))
        if not self._on_grid(self.n):  # cut at the scene's end, between control instants
            self.stop_reason = "duration"
            self._finish()
            return
        self._publish_control_instant()

    def _on_grid(self, n: int) -> bool:
        """Whether control instant n lies within the scene (not cut at its end)."""
        return self.t0 + n * self.Tc <= self.t_limit

    def _run_free_slice(self) -> None:
        """Lock-step without a controller: one control interval after the other."""
        deadline = time.perf_counter() + FREE_RUN_SLICE_S
        while not self.finished and time.perf_counter() < deadline:
            if self._end_reason(self._control_time(self.n)):
                self._free_timer.cancel()
                self._finish()
                return
            self.n += 1
            self._advance(self._control_time(self.n))

    def _add_segment(self, segment: ExcitationSegment) -> None:
        if segment.amplitude == 0.0 and self.plant.segment.amplitude != 0.0:
            self.release_time = min(self.release_time, segment.t_start)
        self.plant.add_segment(segment)

    def _end_reason(self, t_n: float) -> str:
        """Why the scene ends at control instant ``t_n`` ("" while it goes on), decided as in
        ``vines_experiment.closed_loop.run_closed_loop``."""
        self.stop_reason = self.end_rule.reason(
            t_n, self.drive_state, self.release_time, self.plant.state
        )
        return self.stop_reason

    # --- real time ----------------------------------------------------------------------------
    def _realtime_ticks(self) -> tuple[float, int]:
        """(tick period [s], ticks per control period), checked when the node is made."""
        tick = self._tick_period()
        if not self.controlled:
            return tick, 1
        ratio = self.Tc / tick
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise PlantNodeError(
                f"realtime mode: the control period 1/pll.control_rate = {self.Tc:.6g} s must "
                f"be a whole multiple of the plant's tick_period {tick:g} s "
                f"(pll.control_rate = {1.0 / tick:g}/N Hz)"
            )
        return tick, round(ratio)

    def _start_realtime(self) -> None:
        tick = self.tick
        tolerance = float(self.get_parameter("late_tolerance").value) or tick
        wall_period = tick / self.real_time_factor
        if self.controlled:
            self._publish_control_instant()
        # the schedule's origin is the timer's (taken just before it: never ahead of it)
        self.k = 0  # last tick the plant has advanced to
        total = math.ceil((self.t_limit - self.t0) / tick - 1e-9)
        self.schedule = TickSchedule(
            wall_period, time.monotonic(), tolerance / self.real_time_factor, total
        )
        self._tick_timer = self.create_timer(wall_period, self._on_tick, clock=self._wall_clock)

    def _tick_time(self, k: int) -> float:
        """Plant time of tick k; control instants use the contract's exact expression."""
        if k % self.ticks_per_control == 0:
            return self._control_time(k // self.ticks_per_control)
        return min(self.t0 + k * self.tick, self.t_limit)

    def _on_tick(self) -> None:
        due = self.schedule.due(time.monotonic())
        done = self.plant.t >= self.t_limit
        while self.k < due and not done:
            self.k += 1
            k = self.k
            t = self._tick_time(k)
            self._advance(t)
            n, at_control = divmod(k, self.ticks_per_control)
            if self.controlled and at_control == 0 and self._on_grid(n):
                self.n = n
                self._publish_control_instant()
            if self.controlled and self.watchdog.check(t):
                self._trip_watchdog(t)
            done = bool(self._end_reason(t)) or t >= self.t_limit
        if done:
            self._tick_timer.cancel()
            self._publish_events_late_ticks()
            self._finish()

    def _apply_realtime(self, command) -> None:
        """Apply a command that arrived late: segments already begun are re-based to the plant
        time (same sinusoid); a late switch-off happens at the next zero crossing."""
        t = self.plant.t
        for row in command.segments:
            segment = ExcitationSegment(*row)
            if segment.t_start < t:
                if segment.amplitude == 0.0:
                    segment = self.plant.segment.followed_by_rest(t)
                else:
                    segment = ExcitationSegment(
                        t, segment.amplitude, segment.phase_at(t), segment.omega
                    )
            self._add_segment(segment)
        self._publish_events(self.plant.pop_events())

    def _trip_watchdog(self, t: float) -> None:
        """No command for watchdog_timeout: excitation off at its next zero crossing."""
        rest = self.plant.segment.followed_by_rest(t)
        self._add_segment(rest)
        silence = t - self.watchdog.last_command
        self.get_logger().warning(
            f"no excitation command for {silence:.3f} s: excitation off at t = {rest.t_start:.6f} s"
        )
        fields = {"t": t, "silence": silence, "switch_off": rest.t_start}
        self.events_pub.publish(topics.encode_record("watchdog", fields))
        self._publish_events(self.plant.pop_events())

    def _publish_events_late_ticks(self) -> None:
        summary = self.schedule.summary()
        if summary["count"]:
            self.get_logger().warning(
                f"{int(summary['count'])} of {int(summary['ticks'])} ticks late "
                f"(p99 {summary['lateness_p99'] * 1e3:.2f} ms)"
            )
        self.events_pub.publish(topics.encode_record("late_ticks", {"t": self.plant.t, **summary}))

    # --- publishing --------------------------------------------------------------------------
    def _base_force(self, segment: ExcitationSegment, t: float, e: float) -> float:
        """k e + c e', the force the base applies to the primary (Eq. 1)."""
        return self.rig.k * e + self.rig.c * segment.rate(t)

    def _current_sample(self, t: float) -> topics.JointSample:
        """The plant's state now (``plant.t``), stamped ``t``."""
        state = self.plant.state
        force = self._base_force(self.plant.segment, t, self.plant.excitation())
        return topics.JointSample(t, state.q1, state.q1_dot, state.q2, state.q2_dot, force)

    def _publish_samples(self, samples, segment_before, events) -> None:
        pending = [ev.segment for ev in events if ev.type == "excitation"]
        segment = segment_before
        msg = topics.STATE.msg_class()()  # one message, refilled: publish() serializes at once
        for i in range(len(samples)):
            t = float(samples.t[i])
            while pending and pending[0].t_start <= t:
                segment = pending.pop(0)
            force = self._base_force(segment, t, float(samples.e[i]))
            sample = topics.JointSample(
                t,
                float(samples.q1[i]),
                float(samples.q1_dot[i]),
                float(samples.q2[i]),
                float(samples.q2_dot[i]),
                force,
            )
            self.state_pub.publish(topics.encode_state(sample, msg))

    def _publish_samples_up_to(self, t: float) -> None:
        stop = int(np.searchsorted(self.sample_times, t, side="right"))
        if stop > self.next_sample:
            self.next_sample = stop
            if self.state_pub.wanted:
                self.state_pub.publish(topics.encode_state(self._current_sample(t)))

    def _publish_events(self, events) -> None:
        for event in events:
            self.events_pub.publish(topics.encode_record(event.type, topics.flatten_fields(event)))

    def _finish(self) -> None:
        self.wall_time_s = time.perf_counter() - self.wall_start
        self.get_logger().info(
            f"scene ended at t = {self.plant.t:.6f} s ({self.stop_reason or 'duration'})"
        )
        extra = {"wall_time_s": self.wall_time_s, "control_steps": float(self.n + 1)}
        if self.mode == "lockstep" and self.round_trips:
            extra["round_trip_p50"] = float(np.percentile(self.round_trips, 50))
            extra["round_trip_p99"] = float(np.percentile(self.round_trips, 99))
        publish_end(self.events_pub, self._outputs, self.plant.t, extra)
        self.finished = True

    def close(self) -> None:
        """Nothing to flush: every message is published as it is computed."""


def main(argv: list[str] | None = None) -> int:
    return run_node_process(PlantNode, argv)


if __name__ == "__main__":
    sys.exit(main())
