"""What makes a directory a rosbag2 MCAP bag as ``ros2 bag record -s mcap`` leaves it on
Jazzy: the file names, the keys of the channel and metadata records, the type store."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

ROS_DISTRO = "jazzy"
METADATA_FILE = "metadata.yaml"
QOS_KEY = "offered_qos_profiles"
"""Channel metadata key: the offered QoS profiles as the YAML text rosbag2 writes."""
TYPE_HASH_KEY = "topic_type_hash"
"""Channel metadata key: the message type's RIHS01 hash."""
LOG_TIME_CLOCK_KEY = "vines.log_time_clock"
"""``custom_data`` key of metadata.yaml naming the clock of the log times (``sim``, ``plant``)."""
CUSTOM_DATA_RECORD = "custom_data"
"""MCAP metadata record holding metadata.yaml's ``custom_data`` (a bare .mcap keeps it too)."""


def jazzy_typestore() -> Typestore:
    """rosbags' type store with every ROS 2 Jazzy common_interfaces message definition."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)
