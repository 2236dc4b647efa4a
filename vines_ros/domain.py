"""ROS domain ids: one per run or test, reserved machine-wide with a lock file."""

from __future__ import annotations

import os
import random
import tempfile
from pathlib import Path

DOMAIN_ID_RANGE = (1, 101)


def pick_domain_id(rng: random.Random | None = None) -> int:
    """A domain id in the safe range 1-101 (each run or test takes its own)."""
    return (rng or random.SystemRandom()).randint(*DOMAIN_ID_RANGE)


DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / "vines-ros-domains"
"""One lock file per domain id: runs and tests on this machine never share a domain."""


class DomainReservation:
    """A domain id held by this process (an exclusive ``flock``) until :meth:`release`.

    Concurrent vines runs and test sessions on one machine (all on loopback discovery)
    would otherwise see each other's topics whenever their random ids collide. The lock
    file descriptor is not inherited by child processes; the lock dies with this process.
    """

    def __init__(self, domain_id: int, fd: int | None) -> None:
        self.domain_id = domain_id
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # drops the lock
            self._fd = None

    def __enter__(self) -> DomainReservation:
        return self

    def __exit__(self, *exc_info) -> None:
        self.release()


def reserve_domain_id(rng: random.Random | None = None) -> DomainReservation:
    """A free domain id in 1-101, reserved machine-wide (random order; if every id is taken
    or the lock directory is unusable, an unreserved random id)."""
    import fcntl

    ids = list(range(DOMAIN_ID_RANGE[0], DOMAIN_ID_RANGE[1] + 1))
    (rng or random.SystemRandom()).shuffle(ids)
    try:
        if not DOMAIN_LOCK_DIR.is_dir():
            DOMAIN_LOCK_DIR.mkdir(exist_ok=True)
            DOMAIN_LOCK_DIR.chmod(0o1777)  # shared by every user, like /tmp itself
    except OSError:
        return DomainReservation(ids[0], None)
    for domain_id in ids:
        try:
            fd = os.open(DOMAIN_LOCK_DIR / f"{domain_id}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)  # held by another run
            continue
        return DomainReservation(domain_id, fd)
    return DomainReservation(ids[0], None)
