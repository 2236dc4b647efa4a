"""``vines-pll``: the PLL core (:class:`vines_pll_node.pll.PhaseLockedLoop`) as a ROS 2 node.

Subscribes to the plant's measurement at every control instant, steps the PLL with it and
answers with exactly one excitation command; publishes the PLL's events, its per-step loop
record (only when subscribed) and a 10 Hz diagnostic status. Topics and encodings:
:mod:`vines_msgs_py.topics` and docs/interfaces.md.
"""

from __future__ import annotations

import sys

from rclpy.clock import Clock, ClockType

from vines_experiment.closed_loop import PLLController
from vines_experiment.excitation_level import resonance_warnings
from vines_experiment.regime import SettleWindow, is_backbone_regime
from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_msgs_py.state import PlantState
from vines_ros.bag.cdr_views import ArrayDecoder, JointStateDecoder
from vines_ros.handshake import StartupGate
from vines_ros.node_base import VinesNode
from vines_ros.node_settings import RunSettings
from vines_ros.publishing import CountingPublisher, publish_end
from vines_ros.qos import qos

STATUS_RATE = 10.0
"""Diagnostic status messages per second of (sim) time."""
STATUS_LEVEL = {"cannot_lock": 2}


class PLLNode(VinesNode):
    """Shell: measurement (t_n, state) -> ``PLLController.command`` -> command message."""

    NODE_NAME = "vines_pll"
    SETTINGS = RunSettings
    SUMMARY = "The phase-resonance PLL (Sec. 5.1): measurement in, excitation command out."

    def __init__(self, parameter_overrides=None, *, context=None) -> None:
        super().__init__(parameter_overrides, context=context)
        assert self.scene is not None
        self.controller = PLLController(self.scene)  # a SceneError if the scene has no PLL
        self.pll = self.controller.pll
        self._status_every = max(1, round(self.pll.config.control_rate / STATUS_RATE))
        self._events_sent = 0
        self._events_sent_this_step = False
        self._steps = 0
        # the regime it settles on, from the plant's impact records (a real rig may send none)
        self.settle_window = SettleWindow(self.scene.rig, self.pll.config.settle_periods)
        for note in resonance_warnings(self.scene.excitation, self.scene.rig):
            self.get_logger().warning(note)
        self.command = CountingPublisher(self, topics.COMMAND, self.guard)
        self.events = CountingPublisher(self, topics.PLL_EVENTS, self.guard)
        self.loop_record = CountingPublisher(self, topics.PLL_LOOP, self.guard)
        self.status = CountingPublisher(self, topics.PLL_STATUS, self.guard)
        self._outputs = [self.command, self.events, self.loop_record, self.status]
        self._gate = StartupGate(
            self._outputs, self.settings.wait_counts(), self.settings.startup_timeout
        )
        # raw: of the plant's events only impacts (for the regime) and the end are decoded
        self.create_subscription(
            topics.PLANT_EVENTS.msg_class(),
            topics.PLANT_EVENTS.name,
            self._on_plant_event,
            qos(topics.PLANT_EVENTS),
            raw=True,
        )
        self._measurement_sub = None
        self._decode_measurement = JointStateDecoder()  # fast for the run's fixed layouts
        self._decode_event = ArrayDecoder()
        if self.guard.adopting:  # started by hand: the rig description names the run
            self.create_subscription(
                topics.DESCRIPTION.msg_class(),
                topics.DESCRIPTION.name,
                lambda msg: self.guard.accepts(topics.DESCRIPTION.name, msg),
                qos(topics.DESCRIPTION),
            )
        # a wall-clock timer: in sim time /clock only starts once the plant has started
        self._gate_timer = self.create_timer(
            0.01, self._try_open_gate, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    # --- start-up: subscribe to the measurement only once our own outputs are matched ---
    def _try_open_gate(self) -> None:
        try:
            is_open = self._gate.is_open()
        except VinesError as exc:  # the handshake timed out: one line, exit 2 (as the plant)
            self._gate_timer.cancel()
            self.fail(str(exc))
            return
        if is_open:
            self._gate_timer.cancel()
            self.destroy_timer(self._gate_timer)
            self._measurement_sub = self.create_subscription(  # raw: decoded from its bytes
                topics.MEASUREMENT.msg_class(),
                topics.MEASUREMENT.name,
                self._on_measurement,
                qos(topics.MEASUREMENT),
                raw=True,
            )

    # --- one control step per measurement ---
    def _on_measurement(self, data: bytes) -> None:
        """One control step for each of the run's own measurements; others are counted."""
        if self.finished or not self.guard.accepts_raw(topics.MEASUREMENT, data):
            return
        try:
            msg = self._decode_measurement(data)
            sample = topics.decode_state(msg)
            n, _ = topics.snap_to_grid(msg.header.stamp, self.pll.t0, self.pll.Tc)
            state = PlantState(sample.q1, sample.q1_dot, sample.q2, sample.q2_dot)
        except (ValueError, IndexError) as exc:
            self.guard.reject(topics.MEASUREMENT.name, f"a malformed measurement ({exc})")
            return
        command = self.controller.command(n, state)
        self.command.publish_command(command.t_control, command.segments, command.drive_state)
        self._publish_new_events()
        status = self.pll.status()
        if self.loop_record.wanted:
            self.loop_record.publish_record("pll_step", topics.flatten_fields(status))
        if self._steps % self._status_every == 0 or self._events_sent_this_step:
            self._publish_status(status)
        self._steps += 1

    def _publish_new_events(self) -> None:
        new = self.pll.events[self._events_sent :]
        self._events_sent_this_step = bool(new)
        self.settle_window.add_pll_events(new)
        for event in new:
            fields = topics.flatten_fields(event)
            self.events.publish_record(event.type, fields)
        self._events_sent = len(self.pll.events)

    def _publish_status(self, status) -> None:
        values = topics.flatten_fields(status)
        values.pop("t")
        reason = next((e.reason for e in reversed(self.pll.events) if e.reason), "")
        level = STATUS_LEVEL.get(status.phase, 0)
        regime = self.settle_window.regime() or ""
        if regime and not is_backbone_regime(regime):
            level = max(level, 1)  # WARN: not the motion the paper's backbone describes
        if any(e.type == "noise" for e in self.pll.events):
            level = max(level, 1)  # WARN: a tolerance was widened to the noise floor
        message = topics.encode_status(status.t, status.phase, values, level, reason, regime)
        self.status.publish(message)

    # --- end of run: answer the plant's end with ours ---
    def _on_plant_event(self, data: bytes) -> None:
        """Impacts feed the settle window (the regime); the plant's ``end`` ends the node."""
        if self.finished or not self.guard.accepts_raw(topics.PLANT_EVENTS, data):
            return
        try:
            view = self._decode_event(data)
            dims = view.layout.dim  # dims[1].label is the kind: decode only what is used
            if len(dims) > 1 and dims[1].label not in ("impact", topics.END_EVENT):
                return
            record = topics.decode_record(view)
            if record.kind == "impact":
                f = record.fields
                self.settle_window.add_impact(f["t"], f["wall"], f["rel_vel_before"])
        except (ValueError, KeyError, IndexError) as exc:
            self.guard.reject(topics.PLANT_EVENTS.name, f"a malformed plant record ({exc})")
            return
        if record.kind == topics.END_EVENT:
            self._publish_status(self.pll.status())
            publish_end(self.events, self._outputs, self.pll.t)
            self.finish()


def main(argv: list[str] | None = None) -> int:
    return PLLNode.main(argv)


if __name__ == "__main__":
    sys.exit(main())
