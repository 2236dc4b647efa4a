"""Data the plant hands out: its state, its events, its samples, and its error type."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vines_msgs_py.errors import VinesError
from vines_rig_sim.excitation import ExcitationSegment


class PlantError(VinesError, RuntimeError):
    """The plant cannot carry out a request (bad state, bad times, event cap reached)."""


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


@dataclass(frozen=True)
class ImpactEvent:
    """An impact at wall ``wall`` (= sign(q1 - q2) at contact) at time ``t`` [s].

    ``rel_vel_before``/``rel_vel_after`` are q1' - q2' just before/after (Eq. 2:
    after = -r before); ``state`` is the state just after.
    """

    t: float
    wall: int
    rel_vel_before: float
    rel_vel_after: float
    state: PlantState
    type: str = field(default="impact", init=False)


@dataclass(frozen=True)
class StickEvent:
    """From ``t`` on the particle rides on wall ``wall`` (plastic impact or summed Zeno cascade)."""

    t: float
    wall: int
    type: str = field(default="stick", init=False)


@dataclass(frozen=True)
class SeparationEvent:
    """At ``t`` the contact force on the sticking particle reaches zero and it leaves the wall."""

    t: float
    wall: int
    type: str = field(default="separation", init=False)


@dataclass(frozen=True)
class ExcitationEvent:
    """At ``t`` the excitation segment ``segment`` takes over."""

    t: float
    segment: ExcitationSegment
    type: str = field(default="excitation", init=False)


PlantEvent = ImpactEvent | StickEvent | SeparationEvent | ExcitationEvent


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
