"""The plant's state and its samples: what the plant hands the controller and the recorder."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlantState:
    """Absolute displacements and velocities in SI: primary q1, q1_dot; particle q2, q2_dot."""

    q1: float
    q1_dot: float
    q2: float
    q2_dot: float

    @property
    def relative_displacement(self) -> float:
        """u = q1 - q2 [m]; contact at |u| = b (Eq. 2)."""
        return self.q1 - self.q2

    @property
    def relative_velocity(self) -> float:
        """u' = q1' - q2' [m/s], the velocity Newton's law (2) acts on."""
        return self.q1_dot - self.q2_dot


@dataclass
class Samples:
    """States at the requested times: numpy arrays of equal length, e = base displacement [m]."""

    t: np.ndarray
    q1: np.ndarray
    q1_dot: np.ndarray
    q2: np.ndarray
    q2_dot: np.ndarray
    e: np.ndarray

    @classmethod
    def empty(cls, n: int = 0) -> Samples:
        return cls(*(np.empty(n) for _ in range(6)))

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def concatenate(cls, parts: list[Samples]) -> Samples:
        """Join consecutive sample blocks (e.g. one per control step)."""
        if not parts:
            return cls.empty()
        names = ("t", "q1", "q1_dot", "q2", "q2_dot", "e")
        return cls(*(np.concatenate([getattr(p, n) for p in parts]) for n in names))
