"""SIGTERM handled like Ctrl-C, so that ``finally`` blocks run (a recorder closes its bag)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


@contextlib.contextmanager
def sigterm_as_keyboard_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt in the main thread (as Ctrl-C);
    the previous handler is restored on exit. Outside the main thread: nothing changes.

    rclpy installs no signal handlers for a non-default Context; vines spins with finite
    timeouts, so the exception is raised within one spin timeout and ``finally`` blocks run
    (a recorder closes its bag)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
