"""Hard caps on one run, so that no scene can exhaust the machine's memory, disk or patience.

Headless runs stream their samples and events to files (``vines_experiment.headless``), so
memory does not grow with a scene's duration; these caps bound what is left: the size of
the output files, the run time, and the samples and events one chunk of a run holds at a time.
A run that would exceed a cap fails with a :class:`RunLimitError` naming the cap and how to get
under it; caps on the scene's size (duration × rate) are checked before the run starts.

The caps are module constants, read at call time: raise one for a single long run by setting
it before the run (``vines_experiment.limits.MAX_SAMPLES_PER_RUN = 10**8``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from vines_experiment.sampling import SampleGrid
from vines_msgs_py.errors import VinesError

if TYPE_CHECKING:
    from vines_experiment.scene import Scene

MAX_SAMPLES_PER_RUN = 20_000_000
"""Output samples of one run: samples.csv holds about 230 bytes per sample (4.6 GB here)."""
MAX_SAMPLES_PER_CHUNK = 100_000
"""Output samples one advance of the plant evaluates at once (about 20 MB of arrays): a
headless open-loop run cuts its chunks shorter to stay below it, a closed loop evaluates one
control interval at a time, so ``output.sample_rate / pll.control_rate`` must stay below it."""
MAX_EVENTS_PER_RUN = 5_000_000
"""Plant events (impacts, sticks, separations, excitation segments) of one run: about
300 bytes each in impacts.csv and events.csv, and some 10 µs of plant time each."""
MAX_CONTROL_STEPS_PER_RUN = 5_000_000
"""Control steps of one closed-loop run, ``duration × pll.control_rate`` (about 0.3 ms each,
so 25 minutes, and 150 bytes each in pll.csv)."""
MAX_OPEN_LOOP_DURATION_S = 1e8
"""Duration of an open-loop headless run (free decay, fixed forcing): it advances in chunks of
at most ``CHUNK_SPAN_S``, so its cost has a part proportional to the duration."""
CHUNK_SPAN_S = 10.0
"""Longest chunk of an open-loop headless run: the events one chunk holds in memory grow with
its span, not with the scene's duration."""


class RunLimitError(VinesError, RuntimeError):
    """A run would exceed one of the caps of this module."""


def exceeded(what: str, cap_name: str, remedy: str) -> RunLimitError:
    """The error for ``what`` over the cap ``cap_name`` (a constant of this module)."""
    cap = globals()[cap_name]
    shown = f"{cap:,}" if isinstance(cap, int) else f"{cap:g}"
    return RunLimitError(
        f"{what}: more than {cap_name} = {shown} (vines_experiment.limits); {remedy}, "
        f"or raise vines_experiment.limits.{cap_name}"
    )


def check_scene(scene: Scene) -> None:
    """The caps that follow from the scene's size, before a headless run starts: samples
    (duration × output.sample_rate), control steps (duration × pll.control_rate) or, open
    loop, the duration."""
    grid = SampleGrid(scene.t0, scene.duration, scene.sample_rate)
    check_sample_count(grid.count, scene.duration, scene.sample_rate)
    if scene.pll is not None:
        check_control_steps(scene.duration, scene.pll.control_rate)
    else:
        check_open_loop_duration(scene.duration)


def check_sample_count(count: int, duration: float, sample_rate: float) -> None:
    """``count`` output samples over ``duration`` s at ``sample_rate`` Hz, before the run."""
    if count > MAX_SAMPLES_PER_RUN:
        raise exceeded(
            f"output.sample_rate = {sample_rate:g} Hz over duration = {duration:g} s "
            f"({count:,} samples)",
            "MAX_SAMPLES_PER_RUN",
            "lower output.sample_rate or duration",
        )


def check_samples_per_interval(sample_rate: float, interval: float, what: str) -> None:
    """At most MAX_SAMPLES_PER_CHUNK samples in one ``interval`` (s) the plant advances over."""
    count = math.floor(sample_rate * interval) + 1
    if count > MAX_SAMPLES_PER_CHUNK:
        raise exceeded(
            f"output.sample_rate = {sample_rate:g} Hz gives up to {count:,} samples per {what} "
            f"of {interval:g} s",
            "MAX_SAMPLES_PER_CHUNK",
            "lower output.sample_rate",
        )


def check_control_steps(duration: float, control_rate: float) -> None:
    """At most MAX_CONTROL_STEPS_PER_RUN control steps in ``duration`` s, before the run."""
    steps = math.floor(duration * control_rate) + 1
    if steps > MAX_CONTROL_STEPS_PER_RUN:
        raise exceeded(
            f"pll.control_rate = {control_rate:g} Hz over duration = {duration:g} s "
            f"({steps:,} control steps)",
            "MAX_CONTROL_STEPS_PER_RUN",
            "lower pll.control_rate or duration",
        )


def check_open_loop_duration(duration: float) -> None:
    """An open-loop headless run's duration, before the run."""
    if duration > MAX_OPEN_LOOP_DURATION_S:
        raise exceeded(
            f"duration = {duration:g} s of an open-loop run",
            "MAX_OPEN_LOOP_DURATION_S",
            "lower duration",
        )


def events_exceeded(t: float) -> RunLimitError:
    """The error for a run whose plant reached MAX_EVENTS_PER_RUN events at ``t``."""
    return exceeded(
        f"the plant's events up to t = {t!r} s",
        "MAX_EVENTS_PER_RUN",
        "shorten the scene (duration, end.decay_duration)",
    )
