"""The run monitor: a node of the launcher's own that collects the event records, the PLL
status and the analyzer's result, and shows progress."""

from __future__ import annotations

import json
import math
import sys
import time
from collections import Counter
from dataclasses import dataclass, field

from vines_msgs_py import topics
from vines_ros.launcher.plan import RunPlan
from vines_ros.qos import qos

EVENTS_KEPT = 100_000
"""Impact and excitation records the run monitor keeps per node; later ones are only counted
(bounded memory). Records of every other kind are few and all kept."""
FREQUENT_KINDS = frozenset({"impact", "excitation"})


# --- what the run saw --------------------------------------------------------------------
@dataclass
class RunResult:
    """The event records the run monitor received (of impacts and excitation segments the
    first :data:`EVENTS_KEPT` per node; every one counted by kind), the last PLL status, the
    end records."""

    plant_events: list[topics.Record] = field(default_factory=list)
    pll_events: list[topics.Record] = field(default_factory=list)
    event_counts: Counter[str] = field(default_factory=Counter)
    """Event records per kind, of every node (all of them, kept or not)."""
    ends: dict[str, topics.Record] = field(default_factory=dict)
    status: topics.Status | None = None
    rejected: dict[str, int] = field(default_factory=dict)
    """Foreign or malformed messages per topic, as counted by the run monitor."""
    wall_time_s: float = 0.0
    stop_signal: int | None = None
    """The signal (SIGINT, SIGTERM) that interrupted the run, if one did."""
    analyzer_summary: dict | None = None

    def plant(self, kind: str) -> list[topics.Record]:
        return [r for r in self.plant_events if r.kind == kind]

    def pll(self, kind: str) -> topics.Record | None:
        return next((r for r in self.pll_events if r.kind == kind), None)

    @property
    def sim_time_s(self) -> float:
        end = self.ends.get("plant")
        return end.fields["t"] if end else math.nan

    @property
    def plant_wall_time_s(self) -> float:
        """Wall time of the plant from the end of the start-up handshake to its end."""
        end = self.ends.get("plant")
        return end.fields["wall_time_s"] if end else math.nan

    @property
    def interrupted(self) -> bool:
        return self.stop_signal is not None

    def rejected_by_node(self) -> dict[str, dict[str, int]]:
        """Foreign or malformed messages each node dropped, per topic (from the ``end``
        records' ``rejected.<topic>`` fields; ``monitor``: the run monitor's own count)."""
        prefix = "rejected."
        counts = {
            node: {k[len(prefix) :]: int(v) for k, v in end.fields.items() if k.startswith(prefix)}
            for node, end in self.ends.items()
        }
        counts["monitor"] = dict(self.rejected)
        return {node: c for node, c in counts.items() if c}

    def summary(self) -> dict:
        lock, release, cannot = self.pll("lock"), self.pll("release"), self.pll("cannot_lock")
        late, watchdog = self.plant("late_ticks"), self.plant("watchdog")  # one each at most
        wall = self.plant_wall_time_s
        rtf = self.sim_time_s / wall if wall > 0.0 else None
        return {
            "impacts": self.event_counts["impact"],
            "lock_time": lock.fields["t"] if lock else None,
            "sigma_c_at_lock": lock.fields["sigma_c"] if lock else None,
            "release_time": release.fields["t"] if release else None,
            "cannot_lock": cannot is not None,
            "cannot_lock_reason": self.status.reason if cannot and self.status else None,
            "regime": (self.status.regime or None) if self.status else None,
            "late_ticks": late[-1].fields if late else None,
            "watchdog": watchdog[0].fields if watchdog else None,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.plant_wall_time_s,
            "total_wall_time_s": self.wall_time_s,
            "real_time_factor": rtf,
            "interrupted": self.interrupted,
            "rejected": self.rejected_by_node(),
            "analyzer": self.analyzer_summary,
        }


class RunStatusLine:
    """One status line on a TTY: phase, sim time, real-time factor (5 updates/s at most)."""

    def __init__(self, stream=None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty()
        self._start: tuple[float, float] | None = None  # (wall, sim) at the first report
        self._last = 0.0

    def __call__(self, phase: str, t: float) -> None:
        now = time.perf_counter()
        if self._start is None:
            self._start = (now, t)
        if not self.enabled or now - self._last < 0.2:
            return
        self._last = now
        phase = "decaying" if phase == "released" else phase
        wall0, t0 = self._start
        rtf = (t - t0) / (now - wall0) if now > wall0 else 0.0
        self.stream.write(f"\rvines run: {phase:<12} t = {t:9.3f} s   {rtf:7.1f}x real time ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._last:
            self.stream.write("\n")


def make_monitor(
    context,
    result: RunResult,
    progress: RunStatusLine | None,
    watch_clock: bool,
    watch_backbone: bool = False,
    run_id: str = "",
):
    """The run monitor node: collects the events, the status (for progress) and, with
    ``watch_backbone``, the analyzer's live result; only run ``run_id``'s messages count
    (empty: the run named by the first rig description received)."""
    from rclpy.node import Node

    from vines_ros.bag.cdr_views import ArrayDecoder
    from vines_ros.run_guard import RunGuard

    node = Node("vines_run_monitor", context=context)
    guard = RunGuard(run_id, warn=node.get_logger().warning)
    result.rejected = guard.rejected  # the same Counter, filled as messages arrive

    def decoded(topic: topics.Topic, msg, decode):
        if not guard.accepts(topic.name, msg):
            return None
        try:
            return decode(msg)
        except (ValueError, KeyError, IndexError) as exc:
            guard.reject(topic.name, f"a malformed message ({exc})")
            return None

    def collector(topic: topics.Topic, role: str, events: list[topics.Record]):
        decode_array = ArrayDecoder()  # fast for the run's fixed layouts

        def on_event(data: bytes) -> None:  # raw: decoded from its bytes
            if not guard.accepts_raw(topic, data):
                return
            try:
                record = topics.decode_record(decode_array(data))
            except (ValueError, KeyError, IndexError) as exc:
                guard.reject(topic.name, f"a malformed message ({exc})")
                return
            if record.kind == topics.END_EVENT:
                result.ends[role] = record
                return
            result.event_counts[record.kind] += 1
            if record.kind not in FREQUENT_KINDS or len(events) < EVENTS_KEPT:
                events.append(record)

        return on_event

    on_plant_event = collector(topics.PLANT_EVENTS, "plant", result.plant_events)
    on_pll_event = collector(topics.PLL_EVENTS, "pll", result.pll_events)

    def on_status(msg) -> None:
        status = decoded(topics.PLL_STATUS, msg, topics.decode_status)
        if status is None or "t" not in status.values:
            return
        result.status = status
        if progress is not None:
            progress(status.phase, status.values["t"])

    def on_clock(msg) -> None:
        progress("decaying", topics.stamp_seconds(msg.clock))

    def on_backbone(msg) -> None:
        try:  # the run id is a key of the JSON object
            backbone = json.loads(msg.data)
        except ValueError as exc:
            guard.reject(topics.BACKBONE.name, f"a malformed message ({exc})")
            return
        if not isinstance(backbone, dict) or backbone.pop("run_id", None) != guard.run_id:
            guard.reject(topics.BACKBONE.name, "another run's result, or not a JSON object")
            return
        result.analyzer_summary = {"backbone": backbone}

    subscriptions = [
        (topics.PLANT_EVENTS, on_plant_event),
        (topics.PLL_EVENTS, on_pll_event),
        (topics.PLL_STATUS, on_status),
    ]
    if guard.adopting:  # an observer of somebody's run: the rig description names it
        subscriptions.append(
            (topics.DESCRIPTION, lambda msg: guard.accepts(topics.DESCRIPTION.name, msg))
        )
    if watch_clock and progress is not None and progress.enabled:
        subscriptions.append((topics.CLOCK, on_clock))
    if watch_backbone:  # the analyzer runs in its own process: its result comes by topic
        subscriptions.append((topics.BACKBONE, on_backbone))
    for topic, callback in subscriptions:
        raw = topic in (topics.PLANT_EVENTS, topics.PLL_EVENTS)
        node.create_subscription(topic.msg_class(), topic.name, callback, qos(topic), raw=raw)
    return node


def _expected_ends(plan: RunPlan) -> set[str]:
    return {role for role in plan.nodes if role in ("plant", "pll")}
