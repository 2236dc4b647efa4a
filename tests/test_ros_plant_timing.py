"""Real-time tick accounting and the command watchdog of the plant node (no ROS traffic)."""

from __future__ import annotations

import pytest

from vines_experiment.realtime import CommandWatchdog, TickSchedule


def test_tick_schedule_hands_out_every_tick_and_counts_late_ones():
    schedule = TickSchedule(period=1e-3, start=10.0, tolerance=1e-3)
    assert schedule.due(10.0005) == 0
    assert schedule.due(10.0011) == 1
    assert schedule.lateness.total == 1
    assert schedule.lateness.maximum == pytest.approx(1e-4, abs=1e-12)
    # a callback 3.2 ms late: ticks 2..5 are handed out together, three of them late
    assert schedule.due(10.0052) == 5
    assert schedule.late == 3
    summary = schedule.summary()
    assert summary["ticks"] == 5 and summary["count"] == 3
    assert summary["lateness_max"] == pytest.approx(3.2e-3, abs=1e-12)
    # lateness 0.1, 3.2, 2.2, 1.2, 0.2 ms: the median is 1.2 ms, to the histogram's 1 %
    assert summary["lateness_p50"] == pytest.approx(1.2e-3, rel=0.01)


def test_lateness_percentiles_hold_to_one_percent_in_bounded_memory():
    """Against numpy's percentiles of the same values (uniform ranks, 'higher' method)."""
    import numpy as np

    from vines_experiment.realtime import LatenessHistogram

    values = np.random.default_rng(3).lognormal(mean=-8.0, sigma=1.5, size=20_000)
    histogram = LatenessHistogram()
    for value in values:
        histogram.add(float(value))
    assert histogram.total == len(values)
    assert histogram.counts.nbytes < 20_000  # a fixed size, whatever the number of ticks
    for q in (50, 90, 99, 99.9):
        exact = np.percentile(values, q, method="higher")
        assert exact <= histogram.percentile(q) <= exact * 1.01 + 1e-12
    assert histogram.percentile(100) == histogram.maximum == values.max()


def test_tick_schedule_never_goes_back():
    schedule = TickSchedule(period=0.01, start=0.0, tolerance=0.01)
    assert schedule.due(0.035) == 3
    assert schedule.due(0.02) == 3  # a clock reading from before: nothing new
    assert schedule.lateness.total == 3


def test_tick_schedule_stops_at_the_last_tick():
    schedule = TickSchedule(period=1e-3, start=0.0, tolerance=1e-3, total=3)
    assert schedule.due(0.0105) == 3
    assert schedule.lateness.total == 3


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
