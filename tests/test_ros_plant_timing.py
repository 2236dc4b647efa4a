"""Real-time tick accounting and the command watchdog of the plant node (no ROS traffic)."""

from __future__ import annotations

import pytest

from vines_experiment.realtime import CommandWatchdog, TickSchedule


def test_tick_schedule_hands_out_every_tick_and_counts_late_ones():
    schedule = TickSchedule(period=1e-3, start=10.0, tolerance=1e-3)
    assert schedule.due(10.0005) == 0
    assert schedule.due(10.0011) == 1
    assert schedule.lateness == pytest.approx([1e-4], abs=1e-12)
    # a callback 3.2 ms late: ticks 2..5 are handed out together, three of them late
    assert schedule.due(10.0052) == 5
    assert schedule.lateness[1:] == pytest.approx([3.2e-3, 2.2e-3, 1.2e-3, 0.2e-3], abs=1e-12)
    assert schedule.late == 3
    summary = schedule.summary()
    assert summary["ticks"] == 5 and summary["count"] == 3
    assert summary["lateness_max"] == pytest.approx(3.2e-3, abs=1e-12)


def test_tick_schedule_never_goes_back():
    schedule = TickSchedule(period=0.01, start=0.0, tolerance=0.01)
    assert schedule.due(0.035) == 3
    assert schedule.due(0.02) == 3  # a clock reading from before: nothing new
    assert len(schedule.lateness) == 3


def test_tick_schedule_stops_at_the_last_tick():
    schedule = TickSchedule(period=1e-3, start=0.0, tolerance=1e-3, total=3)
    assert schedule.due(0.0105) == 3
    assert len(schedule.lateness) == 3


def test_watchdog_trips_once_after_the_timeout():
    watchdog = CommandWatchdog(timeout=0.2)
    assert not watchdog.check(5.0)  # not armed before the first command
    watchdog.feed(1.0)
    assert not watchdog.check(1.2)
    assert watchdog.check(1.2001)
    assert watchdog.tripped
    assert not watchdog.check(2.0)  # once only


def test_watchdog_disabled_with_zero_timeout():
    watchdog = CommandWatchdog(timeout=0.0)
    watchdog.feed(0.0)
    assert not watchdog.check(100.0)
