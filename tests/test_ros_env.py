"""ROS helpers: domain id reservation and the wait_for parameter (domain.py, handshake.py)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from vines_msgs_py import topics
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
    counts = {topics.SAMPLES.name: 2, topics.TRUE_SAMPLES.name: 2, "/clock": 1}
    assert parse_wait_for(format_wait_for(counts)) == counts
    assert format_wait_for({"/clock": 0}) == []  # a zero count is no condition
    for bad in ("/clock", "clock=1", "/clock=x"):
        with pytest.raises(ValueError, match="topic=count"):
            parse_wait_for([bad])


def test_ros_environment_leaves_the_shipped_profile_in_charge():
    from vines_ros.environment import FASTDDS_PROFILE, ros_environment

    hostile = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",  # rmw_fastrtps would add 0.0.0.0 and SHM
        "ROS_LOCALHOST_ONLY": "1",  # rcl would force LOCALHOST
        "ROS_DISCOVERY_SERVER": "192.0.2.1:11811",
        "FASTRTPS_DEFAULT_PROFILES_FILE": "/elsewhere.xml",
        "PATH": "/bin",
    }
    env = ros_environment(42, base=hostile)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_PROFILE.resolve())
    assert env["ROS_DOMAIN_ID"] == "42"
    assert env["SKIP_DEFAULT_XML_FILE"] == "1"  # no DEFAULT_FASTRTPS_PROFILES.xml from the cwd
    assert "ROS_LOCALHOST_ONLY" not in env and "ROS_DISCOVERY_SERVER" not in env
    assert env["PATH"] == "/bin"


def test_ros_environment_applied_restores_what_it_removed(monkeypatch):
    import os

    from vines_ros.environment import ros_environment_applied

    monkeypatch.setenv("ROS_LOCALHOST_ONLY", "1")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    with ros_environment_applied(7):
        assert "ROS_LOCALHOST_ONLY" not in os.environ
        assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
        assert os.environ["ROS_DOMAIN_ID"] == "7"
    assert os.environ["ROS_LOCALHOST_ONLY"] == "1"
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert "ROS_DOMAIN_ID" not in os.environ


def test_shipped_profile_has_one_loopback_udp_transport_and_loopback_locators():
    """The static half of tests/test_loopback_only.py: what the profile asks for."""
    import xml.etree.ElementTree as ET

    from vines_ros.environment import FASTDDS_PROFILE

    ns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(FASTDDS_PROFILE).getroot()
    (descriptor,) = root.findall("p:transport_descriptors/p:transport_descriptor", ns)
    assert descriptor.findtext("p:type", namespaces=ns) == "UDPv4"
    whitelist = descriptor.findall("p:interfaceWhiteList/p:address", ns)
    assert [a.text for a in whitelist] == ["127.0.0.1"]
    (participant,) = root.findall("p:participant", ns)
    rtps = participant.find("p:rtps", ns)
    assert rtps.findtext("p:useBuiltinTransports", namespaces=ns) == "false"
    user = [t.text for t in rtps.findall("p:userTransports/p:transport_id", ns)]
    assert user == [descriptor.findtext("p:transport_id", namespaces=ns)]
    for path in (
        "p:defaultUnicastLocatorList",
        "p:builtin/p:metatrafficUnicastLocatorList",
        "p:builtin/p:initialPeersList",
    ):
        addresses = [a.text for a in rtps.findall(f"{path}/p:locator/p:udpv4/p:address", ns)]
        assert addresses == ["127.0.0.1"], path
    assert not rtps.findall(".//p:metatrafficMulticastLocatorList/p:locator", ns)
    assert not rtps.findall(".//p:defaultMulticastLocatorList/p:locator", ns)
    for kind in ("data_writer", "data_reader"):  # no data-sharing segments in /dev/shm
        assert root.findtext(f"p:{kind}/p:qos/p:data_sharing/p:kind", namespaces=ns) == "OFF"
