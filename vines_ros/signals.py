"""SIGTERM handled like Ctrl-C, so that ``finally`` blocks run (a recorder closes its bag)."""

from __future__ import annotations

import signal


def raise_keyboard_interrupt_on_sigterm() -> None:
    """Make SIGTERM behave like Ctrl-C (KeyboardInterrupt in the main thread).

    rclpy installs no signal handlers for a non-default Context; vines spins with finite
    timeouts, so the exception is raised within one spin timeout and ``finally`` blocks run
    (a recorder closes its bag)."""

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, handler)
