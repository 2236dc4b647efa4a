"""ROS helpers: domain id reservation and the wait_for parameter (domain.py, handshake.py)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from vines_ros.domain import DOMAIN_ID_RANGE, reserve_domain_id
from vines_ros.handshake import format_wait_for, parse_wait_for

HOLDER = textwrap.dedent(
    """
    import sys
    from vines_ros.domain import reserve_domain_id
    reservation = reserve_domain_id()
    print(reservation.domain_id, flush=True)
    sys.stdin.read()  # hold it until the test closes our stdin
    """
)


def test_reserved_domain_ids_are_distinct_and_in_range():
    reservations = [reserve_domain_id() for _ in range(20)]
    try:
        ids = [r.domain_id for r in reservations]
        assert len(set(ids)) == len(ids)
        assert all(DOMAIN_ID_RANGE[0] <= i <= DOMAIN_ID_RANGE[1] for i in ids)
    finally:
        for reservation in reservations:
            reservation.release()
            reservation.release()  # idempotent


def test_another_process_never_gets_a_domain_id_this_one_holds():
    with subprocess.Popen(
        [sys.executable, "-c", HOLDER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    ) as child:
        try:
            theirs = int(child.stdout.readline())
            mine = [reserve_domain_id() for _ in range(30)]
            assert theirs not in {r.domain_id for r in mine}
            for reservation in mine:
                reservation.release()
        finally:
            child.stdin.close()
            child.wait(timeout=10)


def test_wait_for_round_trip_and_errors():
    counts = {"/vines/plant/state": 2, "/clock": 1}
    assert parse_wait_for(format_wait_for(counts)) == counts
    assert format_wait_for({"/clock": 0}) == []  # a zero count is no condition
    for bad in ("/clock", "clock=1", "/clock=x"):
        with pytest.raises(ValueError, match="topic=count"):
            parse_wait_for([bad])
