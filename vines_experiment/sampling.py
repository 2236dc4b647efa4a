"""The output sample grid of a scene."""

from __future__ import annotations

import math

import numpy as np


def sample_times(t0: float, duration: float, sample_rate: float) -> np.ndarray:
    """t0 + k / sample_rate in [t0, t0 + duration]; empty for sample_rate 0."""
    if sample_rate <= 0.0:
        return np.empty(0)
    count = math.floor(duration * sample_rate * (1.0 + 1e-12)) + 1
    times = t0 + np.arange(count) / sample_rate
    return times[times <= t0 + duration]
