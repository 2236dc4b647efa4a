"""The bag writer's table of message definitions is what rosbags' Jazzy type store gives, for
every type a vines topic carries (a rosbags upgrade that changes one fails here)."""

from vines_msgs_py import topics
from vines_ros.bag import jazzy_typestore
from vines_ros.bag.msgdefs import DEFINITIONS


def test_every_vines_type_has_the_type_stores_definition_and_hash():
    store = jazzy_typestore()
    types = {t.type_name for t in topics.ALL_TOPICS} | {topics.BACKBONE.type_name}
    assert set(DEFINITIONS) == types
    for name, (msgdef, type_hash) in DEFINITIONS.items():
        assert msgdef == store.generate_msgdef(name, ros_version=2)[0], name
        assert type_hash == store.hash_rihs01(name), name
