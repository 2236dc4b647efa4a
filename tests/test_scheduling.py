"""The real-time plant's scheduling class: SCHED_FIFO for every thread where permitted, a
reason where not, the default policy back afterwards (in a child process: never the suite's)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from vines_ros.scheduling import use_realtime_scheduling

CHILD = """
import json, os, threading, time
from vines_ros.scheduling import process_threads, use_default_scheduling, use_realtime_scheduling
threading.Thread(target=time.sleep, args=(2.0,), daemon=True).start()
why = use_realtime_scheduling(20)
during = sorted({os.sched_getscheduler(tid) for tid in process_threads()})
use_default_scheduling()
after = sorted({os.sched_getscheduler(tid) for tid in process_threads()})
print(json.dumps({"why": why, "during": during, "after": after, "threads": len(process_threads())}))
"""


def test_no_priority_asks_for_nothing_and_bad_ones_are_named():
    assert use_realtime_scheduling(0) == ""
    assert "priorities lie in 1-99" in use_realtime_scheduling(100)


def test_every_thread_gets_sched_fifo_or_a_reason():
    done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=30)
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert seen["threads"] >= 2  # the worker thread was there to be switched too
    if seen["why"]:
        assert "permission" in seen["why"]
        pytest.skip(f"SCHED_FIFO not permitted here: {seen['why']}")
    assert seen["during"] == [os.SCHED_FIFO]
    assert seen["after"] == [os.SCHED_OTHER]
