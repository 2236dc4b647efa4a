"""SIGINT and SIGTERM as a clean stop: :class:`StopSignal` raised in the main thread, never
inside a record being written.

Within :func:`stop_signals_raise`, either signal raises :class:`StopSignal` (a
KeyboardInterrupt), so ``finally`` blocks run (a recorder closes its bag). Code that must not
be cut in the middle (a bag record, the bag's footer) runs inside :data:`UNINTERRUPTED`: a
signal that arrives there is held and raised when the outermost such block ends. rclpy
installs no signal handlers for a non-default Context; vines spins with finite timeouts, so
the stop is raised within one spin timeout.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import threading
from collections.abc import Iterator
from types import TracebackType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignal(KeyboardInterrupt):
    """A stop signal arrived; ``signum`` names it (exit code 128 + signum by convention)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"signal {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _Uninterrupted:
    """Context manager: stop signals are held while inside, raised on leaving (reentrant)."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending: int | None = None

    def __enter__(self) -> None:
        self.depth += 1

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.depth -= 1
        if self.depth == 0 and self.pending is not None and exc_type is None:
            signum, self.pending = self.pending, None
            raise StopSignal(signum)

    def handler(self, signum: int, frame: object) -> None:
        if self.depth:
            self.pending = signum  # raised when the record is complete
        else:
            raise StopSignal(signum)


UNINTERRUPTED = _Uninterrupted()
"""``with UNINTERRUPTED:`` around writes that a signal must not cut (main thread only)."""


class _Shielded:
    """Context manager for a teardown: stop signals are held inside and dropped at the end
    (the process is stopping anyway; a second Ctrl-C must not cut the teardown short)."""

    def __enter__(self) -> None:
        UNINTERRUPTED.depth += 1

    def __exit__(self, *exc_info: object) -> None:
        UNINTERRUPTED.depth -= 1
        if UNINTERRUPTED.depth == 0:
            UNINTERRUPTED.pending = None


TEARDOWN = _Shielded()
"""``with TEARDOWN:`` around closing nodes: repeated stop signals do not interrupt it."""


@contextlib.contextmanager
def stop_signals_raise() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise :class:`StopSignal` in the main thread
    (outside :data:`UNINTERRUPTED`); the previous handlers are restored on exit. Outside the
    main thread nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, UNINTERRUPTED.handler) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


PARENT_PID_VARIABLE = "VINES_PARENT_PID"
"""Set by ``vines run --processes`` for its children: the pid they must not outlive."""
PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """If started by a vines run (``$VINES_PARENT_PID``), get SIGTERM when that process dies.

    Linux's ``prctl(PR_SET_PDEATHSIG)``; a parent that died before the call is caught by
    comparing ``getppid()``. Elsewhere (no prctl) nothing happens."""
    parent = os.environ.get(PARENT_PID_VARIABLE, "")
    if not parent.isdigit():
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != int(parent):
        os.kill(os.getpid(), signal.SIGTERM)
