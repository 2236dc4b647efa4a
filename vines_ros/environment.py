"""The DDS environment of every vines process, set before the first ``rclpy.init``: the
shipped Fast DDS profile (loopback-only transport, 200 ms lease announcement, 50 ms heartbeat)
with nothing in rmw_fastrtps overriding it.

Why ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` and not ``LOCALHOST`` (rmw_fastrtps
8.4, ``create_participant``, measured in docs/interfaces.md "Network exposure"): with
``LOCALHOST`` rmw_fastrtps appends its own shared-memory and UDPv4 transports (no interface
filter) to the profile's and adds an any-address unicast locator, so sockets bind to 0.0.0.0
and the interface's address whatever the profile says. With ``SYSTEM_DEFAULT`` it leaves the
participant to the profile, which keeps discovery and data on 127.0.0.1."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

FASTDDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")
DISCOVERY_RANGE = "SYSTEM_DEFAULT"
"""Leave discovery to the profile (its initial peer is 127.0.0.1, no multicast)."""
SKIP_WORKING_DIRECTORY_PROFILE = {"SKIP_DEFAULT_XML_FILE": "1"}
"""Fast DDS also loads ``DEFAULT_FASTRTPS_PROFILES.xml`` from the working directory, after
the profile; a default participant there replaces ours (measured: multicast on every
interface). This skips that file only, not ``FASTRTPS_DEFAULT_PROFILES_FILE``."""
REMOVED_VARIABLES = ("ROS_LOCALHOST_ONLY", "ROS_DISCOVERY_SERVER")
"""Unset for vines processes: ``ROS_LOCALHOST_ONLY=1`` makes rcl force the ``LOCALHOST``
range (transports on every interface again, shared memory); ``ROS_DISCOVERY_SERVER`` makes
Fast DDS a client of a server that a loopback-only transport cannot reach (nothing matches)."""


def ros_environment(
    domain_id: int | None = None, base: dict[str, str] | None = None
) -> dict[str, str]:
    """``base`` (default: os.environ) plus the variables vines requires for DDS traffic,
    without :data:`REMOVED_VARIABLES`.

    The shipped Fast DDS profile is loaded, and no other
    (:data:`SKIP_WORKING_DIRECTORY_PROFILE`), and rmw_fastrtps is told not to override its
    transports (:data:`DISCOVERY_RANGE`): every socket is bound to 127.0.0.1, there is no
    multicast and no shared memory. ``domain_id`` sets ``ROS_DOMAIN_ID``.
    """
    env = dict(os.environ if base is None else base)
    for name in REMOVED_VARIABLES:
        env.pop(name, None)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = DISCOVERY_RANGE
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE.resolve())
    env.update(SKIP_WORKING_DIRECTORY_PROFILE)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    return env


def apply_ros_environment(domain_id: int | None = None) -> None:
    """Set the vines DDS environment in this process (before the first ``rclpy.init``)."""
    for name in REMOVED_VARIABLES:
        os.environ.pop(name, None)
    os.environ.update(ros_environment(domain_id, base={}))


@contextlib.contextmanager
def ros_environment_applied(domain_id: int | None = None) -> Iterator[None]:
    """The vines DDS environment in ``os.environ`` within the block, restored after it."""
    changes = ros_environment(domain_id, base={})
    previous = {name: os.environ.get(name) for name in (*changes, *REMOVED_VARIABLES)}
    apply_ros_environment(domain_id)
    try:
        yield
    finally:
        for name, value in previous.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
