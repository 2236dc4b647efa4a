"""The run monitor: a node of the launcher's own that collects the event records, the PLL
status and the analyzer's result, and shows progress."""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field

from vines_msgs_py import topics
from vines_ros.launcher.plan import RunPlan
from vines_ros.qos import qos


# --- what the run saw --------------------------------------------------------------------
@dataclass
class RunResult:
    """Every event record the run monitor received, the last PLL status, the end records."""

    plant_events: list[topics.Record] = field(default_factory=list)
    pll_events: list[topics.Record] = field(default_factory=list)
    ends: dict[str, topics.Record] = field(default_factory=dict)
    status: topics.Status | None = None
    wall_time_s: float = 0.0
    interrupted: bool = False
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

    def summary(self) -> dict:
        lock, release, cannot = self.pll("lock"), self.pll("release"), self.pll("cannot_lock")
        late, watchdog = self.plant("late_ticks"), self.plant("watchdog")
        wall = self.plant_wall_time_s
        rtf = self.sim_time_s / wall if wall > 0.0 else None
        return {
            "impacts": len(self.plant("impact")),
            "lock_time": lock.fields["t"] if lock else None,
            "sigma_c_at_lock": lock.fields["sigma_c"] if lock else None,
            "release_time": release.fields["t"] if release else None,
            "cannot_lock": cannot is not None,
            "cannot_lock_reason": self.status.reason if cannot and self.status else None,
            "late_ticks": late[-1].fields if late else None,
            "watchdog": watchdog[0].fields if watchdog else None,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.plant_wall_time_s,
            "total_wall_time_s": self.wall_time_s,
            "real_time_factor": rtf,
            "interrupted": self.interrupted,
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
):
    """The run monitor node: collects the events, the status (for progress) and, with
    ``watch_backbone``, the analyzer's live result."""
    from rclpy.node import Node

    node = Node("vines_run_monitor", context=context)

    def on_plant_event(msg) -> None:
        record = topics.decode_record(msg)
        if record.kind == topics.END_EVENT:
            result.ends["plant"] = record
        else:
            result.plant_events.append(record)

    def on_pll_event(msg) -> None:
        record = topics.decode_record(msg)
        if record.kind == topics.END_EVENT:
            result.ends["pll"] = record
        else:
            result.pll_events.append(record)

    def on_status(msg) -> None:
        result.status = topics.decode_status(msg)
        if progress is not None:
            progress(result.status.phase, result.status.values["t"])

    def on_clock(msg) -> None:
        progress("decaying", topics.stamp_seconds(msg.clock))

    def on_backbone(msg) -> None:
        result.analyzer_summary = {"backbone": json.loads(msg.data)}

    subscriptions = [
        (topics.PLANT_EVENTS, on_plant_event),
        (topics.PLL_EVENTS, on_pll_event),
        (topics.PLL_STATUS, on_status),
    ]
    if watch_clock and progress is not None and progress.enabled:
        subscriptions.append((topics.CLOCK, on_clock))
    if watch_backbone:  # the analyzer runs in its own process: its result comes by topic
        subscriptions.append((topics.BACKBONE, on_backbone))
    for topic, callback in subscriptions:
        node.create_subscription(topic.msg_class(), topic.name, callback, qos(topic))
    return node


def _expected_ends(plan: RunPlan) -> set[str]:
    return {role for role in plan.nodes if role in ("plant", "pll")}
