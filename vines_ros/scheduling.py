"""A real-time scheduling class for the real-time plant, where the OS allows it.

At 1 kHz a tick is late when another runnable process holds the CPU the plant's timer wakes
up on: under the default policy (SCHED_OTHER) the kernel shares the core between them, so a
CPU-bound neighbour delays the plant by up to a scheduler slice (several ms). Under SCHED_FIFO
the plant preempts it as soon as its timer fires (docs/benchmarks.md, "Real-time steps under
load"). The policy is set for every thread of the process (the executor's and the DDS
receive threads: a command must not wait for a busy neighbour either). It needs
CAP_SYS_NICE (root, or an RLIMIT_RTPRIO above 0); without it the plant says so and runs on.
"""

from __future__ import annotations

import os
from pathlib import Path


def process_threads() -> list[int]:
    """The thread ids of this process (Linux: /proc/self/task)."""
    try:
        return [int(entry.name) for entry in Path("/proc/self/task").iterdir()]
    except OSError:
        return [0]  # 0: the calling thread


def _set_policy(policy: int, priority: int) -> None:
    for tid in process_threads():
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
        except ProcessLookupError:  # a thread that ended meanwhile
            continue


def use_realtime_scheduling(priority: int) -> str:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (1-99); returns ""
    on success, else why it could not (the caller warns). ``priority`` 0 asks for nothing."""
    if priority == 0:
        return ""
    if not hasattr(os, "sched_setscheduler"):
        return "this OS has no sched_setscheduler: the default scheduling policy stays"
    low, high = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
    if not low <= priority <= high:
        return f"SCHED_FIFO priorities lie in {low}-{high}, got {priority}"
    try:
        _set_policy(os.SCHED_FIFO, priority)
    except PermissionError:
        return (
            "no permission for SCHED_FIFO (needs CAP_SYS_NICE or `ulimit -r` >= "
            f"{priority}): ticks may be late while the machine is busy"
        )
    return ""


def use_default_scheduling() -> None:
    """Every thread of this process back under SCHED_OTHER (after a real-time run)."""
    if hasattr(os, "sched_setscheduler"):
        _set_policy(os.SCHED_OTHER, 0)
