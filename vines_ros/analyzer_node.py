"""``vines-analyzer``: the recorder plus the live backbone analysis, as a ROS 2 node.

Records every vines topic into an MCAP bag (:mod:`vines_ros.recorder`). When
every publishing node listed in the rig description has sent its ``end`` event and the
messages they counted have arrived (or :data:`END_GRACE` s after the first ``end``), it
closes the bag, runs :func:`~vines_decay_analyzer.extraction.extract_backbone` on the
bag it has just closed, read back by the same code path as ``vines backbone BAG``
(:func:`~vines_ros.bag.read_run`), and publishes the report as JSON on
:data:`vines_msgs_py.topics.BACKBONE`. Contract: docs/interfaces.md,
"Analyzer node contract".
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.serialization import deserialize_message

from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_ros.bag import read_run
from vines_ros.node_base import VinesNode
from vines_ros.node_settings import AnalyzerSettings
from vines_ros.qos import qos
from vines_ros.recorder import Recorder, RecordingReport

END_TOPIC_OF_NODE = {"plant": topics.PLANT_EVENTS.name, "pll": topics.PLL_EVENTS.name}
"""Where each publishing node sends its ``end`` event."""
END_GRACE = 5.0
"""Wall seconds after the first ``end`` to wait for the other nodes' ``end`` and for the
messages still in flight; then the bag is closed anyway (and the report shows the gaps)."""
CHECK_PERIOD = 0.05
TOPICS = {t.name: t for t in topics.ALL_TOPICS}
MESSAGE_CLASSES = {t.name: t.msg_class() for t in topics.ALL_TOPICS}


class AnalyzerNode(VinesNode):
    """Recorder + live analysis; see the module docstring. Parameters: the common ones,
    ``record_dir`` (bag directory to create, required) and ``method`` (frequency estimator
    of ``extract_backbone``)."""

    NODE_NAME = "vines_analyzer"
    SETTINGS = AnalyzerSettings
    WITH_SCENE = False
    SUMMARY = "Records every vines topic into an MCAP bag and extracts the backbone (93)-(95)."

    def __init__(self, parameter_overrides=None, *, context=None) -> None:
        super().__init__(parameter_overrides, context=context)
        record_dir = self.settings.record_dir
        self.method = self.settings.method
        self.recording: RecordingReport | None = None
        self.result: dict[str, Any] | None = None
        self._ended: set[str] = set()
        self._description: dict[str, Any] | None = None
        self._end_deadline: float | None = None
        self._result_pub = self.create_publisher(
            topics.BACKBONE.msg_class(), topics.BACKBONE.name, qos(topics.BACKBONE)
        )
        tapped = (topics.DESCRIPTION.name, topics.PLANT_EVENTS.name, topics.PLL_EVENTS.name)
        self.recorder = Recorder(
            self, record_dir, tap=self._on_message, tapped=tapped, accept=self._accepts
        )
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._check_timer = self.create_timer(CHECK_PERIOD, self._check_end, clock=wall)

    # --- messages ---------------------------------------------------------------------
    def _accepts(self, topic: str, data: bytes) -> bool:
        """Only the run's own messages are recorded and analysed (the guard counts others)."""
        return self.guard.accepts_raw(TOPICS[topic], data)

    def _on_message(self, topic: str, data: bytes) -> None:
        try:
            if topic in (topics.PLANT_EVENTS.name, topics.PLL_EVENTS.name):
                self._on_event(topic, data)
            elif topic == topics.DESCRIPTION.name:
                self._description = topics.decode_description(self._decode(topic, data))
        except (ValueError, KeyError, IndexError) as exc:  # a foreign publisher's message
            self.get_logger().warning(f"ignored a {topic} message that does not decode: {exc}")

    @staticmethod
    def _decode(topic: str, data: bytes) -> Any:
        return deserialize_message(data, MESSAGE_CLASSES[topic])

    def _on_event(self, topic: str, data: bytes) -> None:
        if not topics.is_end_record(data, self.guard.run_id):  # decode only the end
            return
        record = topics.decode_record(self._decode(topic, data))
        self.recorder.expect_published(topics.published_counts(record))
        self._ended.add(topic)
        if self._end_deadline is None:
            self._end_deadline = time.monotonic() + END_GRACE

    def _end_topics(self) -> set[str]:
        nodes = (self._description or {}).get("nodes", ["plant"])
        return {END_TOPIC_OF_NODE[n] for n in nodes if n in END_TOPIC_OF_NODE}

    def _check_end(self) -> None:
        if self.finished or self._end_deadline is None:
            return
        complete = self._ended >= self._end_topics() and not any(
            c.missing for c in self.recorder.counts.values()
        )
        if complete or time.monotonic() > self._end_deadline:
            self._finish()

    # --- end of run -------------------------------------------------------------------
    def _finish(self) -> None:
        self.destroy_timer(self._check_timer)
        self.close()
        self.result = self._analyse()
        payload = {**self.result, "run_id": self.guard.run_id}  # whose result it is
        self._result_pub.publish(topics.BACKBONE.msg_class()(data=_json(payload)))
        self.finish()

    def _analyse(self) -> dict[str, Any]:
        """The backbone of the bag just closed, read back like ``vines backbone BAG`` does
        (nothing is kept in memory while recording; the bag is verified on the way)."""
        from vines_decay_analyzer.extraction import extract_backbone

        try:
            run = read_run(self.recorder.path)
            return extract_backbone(run.decay_data(), self.method).to_json()
        except VinesError as exc:
            self.get_logger().error(f"backbone analysis failed: {exc}")
            return {"error": str(exc)}

    def close(self) -> None:
        """Close the bag (idempotent); logs the received/published counts and any gap."""
        if self.recording is not None:
            return
        self.recording = self.recorder.close()
        log = self.get_logger()
        (log.warning if self.recording.gaps else log.info)(self.recording.summary())

    def summary(self) -> dict[str, Any]:
        """The bag, the message counts, the gaps and the live backbone analysis."""
        recording = self.recording or RecordingReport(self.recorder.path, self.recorder.counts)
        return {
            "bag": str(recording.path),
            "messages": {
                topic: {"received": c.received, "published": c.published}
                for topic, c in sorted(recording.counts.items())
            },
            "gaps": recording.gaps,
            "rejected": dict(self.guard.rejected),
            "backbone": self.result,
        }


def _json(value: Any) -> str:
    import json

    return json.dumps(value, allow_nan=False)


def main(argv: list[str] | None = None) -> int:
    """``vines-analyzer --ros-args --params-file FILE -p record_dir:=DIR``."""
    return AnalyzerNode.main(argv)


if __name__ == "__main__":
    sys.exit(main())
