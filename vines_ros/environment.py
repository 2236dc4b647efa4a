"""The DDS environment of every vines process: localhost discovery and the shipped Fast DDS
profile (200 ms lease announcement, 50 ms heartbeat), set before the first ``rclpy.init``."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

FASTDDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")


def ros_environment(
    domain_id: int | None = None, base: dict[str, str] | None = None
) -> dict[str, str]:
    """``base`` (default: os.environ) plus the variables vines requires for DDS traffic.

    Discovery stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and the shipped
    Fast DDS profile (200 ms lease announcement) is loaded. ``domain_id`` sets ``ROS_DOMAIN_ID``.
    """
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE.resolve())
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    return env


def apply_ros_environment(domain_id: int | None = None) -> None:
    """Set the vines DDS environment in this process (before the first ``rclpy.init``)."""
    os.environ.update(ros_environment(domain_id, base={}))


@contextlib.contextmanager
def ros_environment_applied(domain_id: int | None = None) -> Iterator[None]:
    """The vines DDS environment in ``os.environ`` within the block, restored after it."""
    changes = ros_environment(domain_id, base={})
    previous = {name: os.environ.get(name) for name in changes}
    os.environ.update(changes)
    try:
        yield
    finally:
        for name, value in previous.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
