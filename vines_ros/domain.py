"""ROS domain ids: one per run or test, reserved machine-wide with a lock file."""

from __future__ import annotations

import os
import random
import tempfile
from pathlib import Path

from vines_msgs_py.errors import VinesError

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


class DomainInUseError(VinesError):
    """The domain id asked for is held by another vines run on this machine."""


def _lock_directory() -> bool:
    try:
        if not DOMAIN_LOCK_DIR.is_dir():
            DOMAIN_LOCK_DIR.mkdir(exist_ok=True)
            DOMAIN_LOCK_DIR.chmod(0o1777)  # shared by every user, like /tmp itself
    except OSError:
        return False
    return True


def _try_lock(domain_id: int) -> int | None:
    """The descriptor of domain ``domain_id``'s lock file, locked; None if another holds it."""
    import fcntl

    try:
        fd = os.open(DOMAIN_LOCK_DIR / f"{domain_id}.lock", os.O_CREAT | os.O_RDWR, 0o666)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)  # held by another run
        return None
    return fd


def reserve_domain_id(rng: random.Random | None = None) -> DomainReservation:
    """A free domain id in 1-101, reserved machine-wide (random order; if every id is taken
    or the lock directory is unusable, an unreserved random id)."""
    ids = list(range(DOMAIN_ID_RANGE[0], DOMAIN_ID_RANGE[1] + 1))
    (rng or random.SystemRandom()).shuffle(ids)
    if not _lock_directory():
        return DomainReservation(ids[0], None)
    for domain_id in ids:
        fd = _try_lock(domain_id)
        if fd is not None:
            return DomainReservation(domain_id, fd)
    return DomainReservation(ids[0], None)


RESERVED_BY_CALLER = "VINES_DOMAIN_RESERVED"
"""Environment variable: the domain id that the calling process has reserved for this one
(a test or a script that watches the run on its domain); that id is not locked again."""


def reserve_domain(domain_id: int) -> DomainReservation:
    """Domain ``domain_id`` reserved machine-wide; :class:`DomainInUseError` if another vines
    run holds it (two runs on one domain would mix their messages), unless the caller says it
    holds it for us (``$VINES_DOMAIN_RESERVED``)."""
    if os.environ.get(RESERVED_BY_CALLER) == str(domain_id):
        return DomainReservation(domain_id, None)
    if not _lock_directory():
        return DomainReservation(domain_id, None)
    fd = _try_lock(domain_id)
    if fd is None:
        raise DomainInUseError(
            f"ROS domain {domain_id} is in use by another vines run on this machine; "
            "choose another --domain-id or leave it out (a free one is picked)"
        )
    return DomainReservation(domain_id, fd)


MAX_DOMAIN_ID = 232
"""The largest ROS domain id (Fast DDS port arithmetic; ROS 2 docs, "The ROS_DOMAIN_ID")."""


def parse_domain_id(text: str | int, where: str) -> int:
    """A domain id 0-232 from an option or ``$ROS_DOMAIN_ID`` (``where`` names the source)."""
    try:
        domain_id = int(str(text).strip(), 10)
    except ValueError:
        raise VinesError(f"{where} must be an integer 0-{MAX_DOMAIN_ID}, got {text!r}") from None
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise VinesError(f"{where} must lie in 0-{MAX_DOMAIN_ID}, got {domain_id}")
    return domain_id
