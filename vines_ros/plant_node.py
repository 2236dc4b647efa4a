"""``vines-plant``: the plant driver (:class:`vines_experiment.plant_driver.PlantDriver`) as a
ROS 2 node: parameters, publishers, the command subscription and timers around it.

Modes (docs/interfaces.md):

* ``lockstep``: deterministic. With a PLL the plant publishes the measurement at t_n and
  advances to t_{n+1} only when the command answering it has arrived (the two halves of
  :func:`vines_experiment.closed_loop.closed_loop_step`); without one it runs as fast as it
  can. It publishes ``/clock`` (every node uses sim time).
* ``realtime``: a steady wall-clock timer advances ``tick_period`` of plant time per tick
  (``tick_period / real_time_factor`` of wall time; ``/clock`` is published and the other
  nodes use sim time when the factor is not 1). Tick lateness is measured for every tick,
  late ticks are counted and reported (a ``late_ticks`` event), never dropped. The command
  watchdog switches the excitation off at its next zero crossing when commands stop for
  ``watchdog_timeout`` s.

The node publishes nothing but the description until the start-up handshake is met, and
builds no message for a topic nobody subscribed to.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque

import numpy as np
from rclpy.clock import Clock, ClockType

from vines_experiment.plant_driver import Interval, PlantDriver
from vines_experiment.realtime import CommandWatchdog, TickSchedule, ticks_per_control
from vines_msgs_py import topics, wire
from vines_msgs_py.errors import VinesError
from vines_msgs_py.excitation import ExcitationCommand
from vines_ros.bag.cdr_views import ArrayDecoder
from vines_ros.handshake import StartupGate
from vines_ros.node_base import VinesNode
from vines_ros.node_settings import PlantSettings
from vines_ros.publishing import CountingPublisher, publish_end
from vines_ros.qos import qos
from vines_ros.run_guard import new_run_id
from vines_ros.scheduling import use_default_scheduling, use_realtime_scheduling

FREE_RUN_SLICE_S = 0.02
"""Lock-step without a controller: wall time spent per timer callback before yielding."""
ROUND_TRIPS_KEPT = 10_000
"""Lock-step: the round-trip percentiles of the end record cover the last this many steps."""
STALL_CHECK_PERIOD = 0.5


class PlantNodeError(VinesError):
    """A command does not answer the measurement it should."""


class PlantNode(VinesNode):
    """Shell around PlantDriver: advance, publish, apply commands (docs/interfaces.md)."""

    NODE_NAME = "vines_plant"
    SETTINGS = PlantSettings
    SUMMARY = "The LO-VI NES plant (Eqs. 1-2): exact event-driven simulation, over ROS 2."

    def __init__(self, parameter_overrides=None, *, context=None) -> None:
        super().__init__(parameter_overrides, context=context)
        scene, settings = self.scene, self.settings
        assert scene is not None
        self.mode = settings.mode
        self.real_time_factor = settings.real_time_factor
        self.controlled = scene.pll is not None
        self.Tc = 1.0 / scene.pll.control_rate if scene.pll is not None else settings.tick_period
        self.driver = PlantDriver(scene, self.Tc)
        if self.mode == "realtime":
            self.tick = settings.tick_period
            self.ticks_per_control = ticks_per_control(self.Tc, self.tick) if self.controlled else 1
        self.n = 0  # control step whose measurement is published next / was published last
        self.watchdog = CommandWatchdog(settings.watchdog_timeout)
        self.schedule: TickSchedule | None = None
        # lock-step: measurement out -> command in [s], the last ROUND_TRIPS_KEPT of them
        self.round_trips: deque[float] = deque(maxlen=ROUND_TRIPS_KEPT)
        self._decode_command = ArrayDecoder()  # fast for the run's fixed layouts
        if self.guard.adopting:  # started by hand: this run's id is drawn here
            self.guard.run_id = new_run_id()
            self.get_logger().info(f"run id {self.guard.run_id}")

        self.samples_pub = CountingPublisher(self, topics.SAMPLES, self.guard)
        # exact states beside the measured ones (docs/sensors.md); only with a chain
        self.truth_pub = CountingPublisher(self, topics.TRUE_SAMPLES, self.guard)
        self.measurement_pub = CountingPublisher(self, topics.MEASUREMENT, self.guard)
        self.events_pub = CountingPublisher(self, topics.PLANT_EVENTS, self.guard)
        self.clock_pub = CountingPublisher(self, topics.CLOCK, self.guard)
        self.description_pub = CountingPublisher(self, topics.DESCRIPTION, self.guard)
        self._outputs = [
            self.samples_pub,
            self.truth_pub,
            self.measurement_pub,
            self.events_pub,
            self.clock_pub,
            self.description_pub,
        ]
        extra = []
        if self.driver.chain is not None:  # whoever records the state records its truth
            need = settings.wait_counts().get(topics.SAMPLES.name, 0)
            extra.append(
                (
                    f"{topics.TRUE_SAMPLES.name}: {need} subscribers",
                    lambda: self.truth_pub.publisher.get_subscription_count() >= need,
                )
            )
        if self.controlled:
            self._command_sub = self.create_subscription(  # raw: decoded from its bytes
                topics.COMMAND.msg_class(),
                topics.COMMAND.name,
                self._on_command,
                qos(topics.COMMAND),
                raw=True,
            )
            extra.append(
                ("a command publisher", lambda: self._command_sub.get_publisher_count() > 0)
            )
        self.description_pub.publish(topics.encode_description(self._description()))
        self._gate = StartupGate(
            self._outputs, settings.wait_counts(), settings.startup_timeout, extra
        )
        self._wall_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._gate_timer = self.create_timer(0.01, self._try_start, clock=self._wall_clock)

    @property
    def plant(self):
        return self.driver.plant

    @property
    def stop_reason(self) -> str:
        return self.driver.stop_reason

    def _description(self) -> dict:
        assert self.scene is not None
        return {
            "rig": self.scene.rig.as_dict(),
            "scene": self.scene.as_mapping(),
            "mode": self.mode,
            "real_time_factor": self.real_time_factor,
            "control_period": self.Tc,
            "t0": self.driver.t0,
            "nodes": ["plant", "pll"] if self.controlled else ["plant"],
            "run_id": self.guard.run_id,
        }

    def _try_start(self) -> None:
        try:
            if not self._gate.is_open():
                return
        except VinesError as exc:
            self._gate_timer.cancel()
            self.fail(str(exc))
            return
        self._gate_timer.cancel()
        self.destroy_timer(self._gate_timer)
        self.wall_start = time.perf_counter()
        self._publish_samples_up_to(self.driver.t0)  # the sample at t0, if any
        if self.mode == "realtime":
            self._start_realtime()
        elif self.controlled:
            self._publish_control_instant()
            self._last_command_wall = time.monotonic()
            self._stall_timer = self.create_timer(
                STALL_CHECK_PERIOD, self._check_stall, clock=self._wall_clock
            )
        else:
            self._free_timer = self.create_timer(0.0, self._run_free_slice, clock=self._wall_clock)

    # --- lock-step: the two halves of closed_loop_step -------------------------------------
    def _advance(self, t: float) -> None:
        """Advance the plant to ``t``; publish samples, events and the clock on the way."""
        interval = self.driver.advance(t, with_samples=self.samples_pub.wanted)
        if interval.samples is not None and len(interval.samples):
            self._publish_samples(interval)
        self._publish_events(interval.events)
        if self.clock_pub.wanted:
            self.clock_pub.publish_clock(t)

    def _publish_control_instant(self) -> None:
        t_n = self.driver.cut_time(self.n)
        self._measurement_sent = time.perf_counter()
        if self.measurement_pub.wanted:
            state = self.driver.measurement()
            self.measurement_pub.publish_state(self._current_sample(t_n, state))

    def _check_stall(self) -> None:
        """Lock-step: the controller must answer within ``stall_timeout`` s of wall time."""
        silence = time.monotonic() - self._last_command_wall
        if not self.finished and silence > self.settings.stall_timeout:
            self.destroy_timer(self._stall_timer)
            self.fail(
                f"no command answered the measurement at t = {self.driver.cut_time(self.n):.6f} s "
                f"for {silence:.1f} s of wall time (stall_timeout): the controller is gone"
            )

    def _on_command(self, data: bytes) -> None:
        """Apply the run's own well-formed commands; count and drop every other one."""
        if self.finished or not self.guard.accepts_raw(topics.COMMAND, data):
            return
        try:
            decoded = topics.decode_command(self._decode_command(data))
            command = ExcitationCommand.checked(
                decoded.t_control, decoded.drive_state, decoded.segments
            )
        except (ValueError, VinesError) as exc:
            self.guard.reject(topics.COMMAND.name, f"a malformed command ({exc})")
            return
        self._last_command_wall = time.monotonic()
        self.watchdog.feed(self.plant.t)
        if self.mode == "lockstep":
            self.round_trips.append(time.perf_counter() - self._measurement_sent)
            self._apply_lockstep(command)
        else:
            self._publish_events(self.driver.apply_late(command))

    def _apply_lockstep(self, command: ExcitationCommand) -> None:
        t_n = self.driver.control_time(self.n)
        if command.t_control != t_n:
            raise PlantNodeError(f"command answers t = {command.t_control!r}, expected {t_n!r}")
        self._publish_events(self.driver.apply(command))
        if self.driver.end_reason(t_n):
            self._finish()
            return
        self.n += 1
        self._advance(self.driver.cut_time(self.n))
        if not self.driver.on_grid(self.n):  # cut at the scene's end, between control instants
            self.driver.stop_reason = "duration"
            self._finish()
            return
        self._publish_control_instant()

    def _run_free_slice(self) -> None:
        """Lock-step without a controller: one control interval after the other."""
        deadline = time.perf_counter() + FREE_RUN_SLICE_S
        while not self.finished and time.perf_counter() < deadline:
            if self.driver.end_reason(self.driver.cut_time(self.n)):
                self._free_timer.cancel()
                self._finish()
                return
            self.n += 1
            self._advance(self.driver.cut_time(self.n))
            self._publish_control_instant()  # the control-rate JointState (live plots)

    # --- real time ----------------------------------------------------------------------------
    def _start_realtime(self) -> None:
        why_not = use_realtime_scheduling(self.settings.realtime_priority)
        if why_not:
            self.get_logger().warning(f"real-time scheduling: {why_not}")
        tick = self.tick
        tolerance = self.settings.late_tolerance or tick
        wall_period = tick / self.real_time_factor
        if self.controlled:
            self._publish_control_instant()
        # the schedule's origin is the timer's (taken just before it: never ahead of it)
        self.k = 0  # last tick the plant has advanced to
        total = math.ceil((self.driver.t_limit - self.driver.t0) / tick - 1e-9)
        self.schedule = TickSchedule(
            wall_period, time.monotonic(), tolerance / self.real_time_factor, total
        )
        self._tick_timer = self.create_timer(wall_period, self._on_tick, clock=self._wall_clock)

    def _tick_time(self, k: int) -> float:
        """Plant time of tick k; control instants use the contract's exact expression."""
        if k % self.ticks_per_control == 0:
            return self.driver.cut_time(k // self.ticks_per_control)
        return min(self.driver.t0 + k * self.tick, self.driver.t_limit)

    def _on_tick(self) -> None:
        assert self.schedule is not None
        due = self.schedule.due(time.monotonic())
        done = self.plant.t >= self.driver.t_limit
        while self.k < due and not done:
            self.k += 1
            t = self._tick_time(self.k)
            self._advance(t)
            n, at_control = divmod(self.k, self.ticks_per_control)
            if at_control == 0 and self.driver.on_grid(n):  # without a PLL: every tick
                self.n = n
                self._publish_control_instant()
            if self.controlled and self.watchdog.check(t):
                self._trip_watchdog(t)
            done = bool(self.driver.end_reason(t)) or t >= self.driver.t_limit
        if done:
            self._tick_timer.cancel()
            self._publish_late_ticks()
            self._finish()

    def _trip_watchdog(self, t: float) -> None:
        """No command for watchdog_timeout: excitation off at its next zero crossing."""
        rest = self.driver.switch_off(t)
        assert self.watchdog.last_command is not None
        silence = t - self.watchdog.last_command
        self.get_logger().warning(
            f"no excitation command for {silence:.3f} s: excitation off at t = {rest.t_start:.6f} s"
        )
        fields = {"t": t, "silence": silence, "switch_off": rest.t_start}
        self.events_pub.publish_record("watchdog", fields)
        self._publish_events(self.plant.pop_events())

    def close(self) -> None:
        """Teardown before the scene's end in real time (a signal, a failure): the drive is
        switched off at its next zero crossing and the plant advanced to it first, so no
        drive is left running (a real rig's shaker stops at zero displacement)."""
        started = self.schedule is not None
        if self.mode != "realtime" or self.finished or not started:
            return
        self._tick_timer.cancel()  # the plant stays where the teardown leaves it
        use_default_scheduling()
        if self.plant.segment.amplitude != 0.0:
            rest = self.driver.switch_off(self.plant.t)
            self.get_logger().warning(
                f"teardown at t = {self.plant.t:.6f} s: excitation off at t = {rest.t_start:.6f} s"
            )
            self._advance(min(rest.t_start, self.driver.t_limit))
            fields = {"t": self.plant.t, "switch_off": rest.t_start}
            self.events_pub.publish_record("teardown", fields)
        self.finished = True

    def _publish_late_ticks(self) -> None:
        assert self.schedule is not None
        summary = self.schedule.summary()
        if summary["count"]:
            self.get_logger().warning(
                f"{int(summary['count'])} of {int(summary['ticks'])} ticks late "
                f"(p99 {summary['lateness_p99'] * 1e3:.2f} ms)"
            )
        self.events_pub.publish_record("late_ticks", {"t": self.plant.t, **summary})

    # --- publishing --------------------------------------------------------------------------
    def _current_sample(self, t: float, state=None) -> topics.JointSample:
        """The plant's state now (``plant.t``, or ``state`` as measured then), stamped ``t``."""
        state = self.plant.state if state is None else state
        force = self.driver.base_force(self.plant.segment, t, self.plant.excitation())
        return topics.JointSample(t, state.q1, state.q1_dot, state.q2, state.q2_dot, force)

    def _publish_samples(self, interval: Interval) -> None:
        """The interval's samples: one message per topic (``wire.samples_bytes``)."""
        samples = interval.samples
        assert samples is not None
        pending = [ev.segment for ev in interval.events if ev.type == "excitation"]
        segment = interval.segment_before
        force = np.empty(len(samples))
        for i, (t, e) in enumerate(zip(samples.t.tolist(), samples.e.tolist(), strict=True)):
            while pending and pending[0].t_start <= t:
                segment = pending.pop(0)
            force[i] = self.driver.base_force(segment, t, e)
        outputs = [(self.samples_pub, samples)]
        if interval.ground_truth is not None and self.truth_pub.wanted:
            outputs.append((self.truth_pub, interval.ground_truth))
        for publisher, v in outputs:
            columns = (v.t, v.q1, v.q1_dot, v.q2, v.q2_dot, force)
            publisher.publish_serialized(wire.samples_bytes(self.guard.run_id, columns))

    def _publish_samples_up_to(self, t: float) -> None:
        if self.driver.chain is not None:  # measured: the chain takes the sample at t0 too
            interval = self.driver.advance(t, with_samples=self.samples_pub.wanted)
            if interval.samples is not None and len(interval.samples):
                self._publish_samples(interval)
            self._publish_events(interval.events)
            return
        if self.driver.skip_samples_to(t) and self.samples_pub.wanted:
            sample = self._current_sample(t)
            self.samples_pub.publish_serialized(
                wire.samples_bytes(self.guard.run_id, [[x] for x in sample])
            )

    def _publish_events(self, events) -> None:
        for event in events:
            self.events_pub.publish_record(event.type, topics.flatten_fields(event))

    def _finish(self) -> None:
        self.wall_time_s = time.perf_counter() - self.wall_start
        self.get_logger().info(
            f"scene ended at t = {self.plant.t:.6f} s ({self.stop_reason or 'duration'})"
        )
        if hasattr(self, "_stall_timer"):
            self.destroy_timer(self._stall_timer)
        extra = {"wall_time_s": self.wall_time_s, "control_steps": float(self.n + 1)}
        if self.mode == "lockstep" and self.round_trips:
            extra["round_trip_p50"] = float(np.percentile(self.round_trips, 50))
            extra["round_trip_p99"] = float(np.percentile(self.round_trips, 99))
        publish_end(self.events_pub, self._outputs, self.plant.t, extra)
        if self.mode == "realtime":
            use_default_scheduling()
        self.finish()


def main(argv: list[str] | None = None) -> int:
    return PlantNode.main(argv)


if __name__ == "__main__":
    sys.exit(main())
