"""Executors and spinning with finite timeouts (EventsExecutor in rclpy 7.1.6 hangs without)."""

from __future__ import annotations

import time

# --- helpers shared by every vines node and by `vines run` ---------------------------
SPIN_TIMEOUT_S = 0.05
"""Every spin uses a finite timeout: EventsExecutor in rclpy 7.1.6 hangs without one."""


BATCH_S = 0.01
"""Native spin time between checks of a node's or a run's end (see :func:`spin_until`)."""


def make_executor(context, kind: str = "events"):
    """A SingleThreadedExecutor (``"single"``) or an EventsExecutor (``"events"``).

    Never MultiThreadedExecutor (50-100x slower here). Callers must spin with finite
    timeouts only (:func:`spin_until`).
    """
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    raise ValueError(f"executor must be 'single' or 'events', got {kind!r}")


def spin_until(executor, done, timeout: float, batch: float | None = None) -> bool:
    """Spin ``executor`` with finite timeouts until ``done()`` or ``timeout`` s of wall time.

    Without ``batch``: ``spin_once`` calls, ``done()`` checked after every callback. With
    ``batch`` (s): the executor runs natively for up to ``batch`` s between checks (an
    EventsExecutor then pays one Python round trip per batch, not per callback: several
    times faster for a busy loop). Never blocks longer than ``SPIN_TIMEOUT_S`` or ``batch``
    in one native call. Returns ``done()``. A stop signal is raised between spins, never
    inside a callback (:data:`vines_ros.signals.UNINTERRUPTED`).
    """

    from rclpy.task import Future

    from vines_ros.signals import UNINTERRUPTED

    never = Future()
    deadline = time.monotonic() + timeout
    while not done():
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return bool(done())
        with UNINTERRUPTED:
            if batch is None:
                executor.spin_once(timeout_sec=min(SPIN_TIMEOUT_S, remaining))
            else:
                executor.spin_until_future_complete(never, timeout_sec=min(batch, remaining))
    return True
