"""RunGuard: a message counts only if it carries the run's id; the rest is counted."""

from __future__ import annotations

import json

import pytest
from rclpy.serialization import serialize_message

from vines_msgs_py import topics
from vines_ros.run_guard import RunGuard, RunIdError, check_run_id, new_run_id


def description(run_id):
    msg = topics.DESCRIPTION.msg_class()()
    msg.data = json.dumps({"rig": {}, "scene": {}, "run_id": run_id})
    return msg


def record(run_id):
    return topics.tag_run(topics.encode_record("impact", {"t": 1.0}), run_id)


def test_run_ids_are_random_and_valid():
    ids = {new_run_id() for _ in range(100)}
    assert len(ids) == 100
    assert all(check_run_id(i, allow_empty=False) == i for i in ids)
    for bad in ("UPPER", "a b", "x" * 65, "é", 7, None):
        with pytest.raises(RunIdError):
            check_run_id(bad)


def test_guard_accepts_its_run_and_counts_the_rest():
    warnings = []
    guard = RunGuard("mine", warn=warnings.append)
    name = topics.PLANT_EVENTS.name
    assert guard.accepts(name, record("mine"))
    for other in ("theirs", "", "mine2"):
        assert not guard.accepts(name, record(other))
    raw = serialize_message(record("mine"))
    assert guard.accepts_raw(topics.PLANT_EVENTS, raw)
    assert not guard.accepts_raw(topics.PLANT_EVENTS, raw[:9])  # torn
    assert not guard.accepts_raw(topics.PLANT_EVENTS, b"")
    assert guard.rejected[name] == 5
    assert len(warnings) == 1 and name in warnings[0]  # one warning per topic
    assert guard.rejected_fields() == {f"rejected.{name}": 5.0}
    assert guard.accepts_raw(topics.CLOCK, b"anything")  # /clock carries no id


def test_an_empty_run_id_adopts_the_first_description():
    guard = RunGuard("")
    name = topics.PLANT_EVENTS.name
    assert not guard.accepts(name, record("abc"))  # nobody named the run yet
    for bad in ("x" * 65, "Not Lower", "\u00e9t\u00e9"):  # not a run id: never adopted
        assert not guard.accepts(topics.DESCRIPTION.name, description(bad))
        assert guard.adopting
    assert guard.accepts(topics.DESCRIPTION.name, description("abc"))
    assert guard.run_id == "abc"
    assert guard.accepts(name, record("abc"))
    assert not guard.accepts(topics.DESCRIPTION.name, description("other"))  # no second adoption
    assert guard.run_id == "abc"
    raw = serialize_message(description("abc"))
    assert guard.accepts_raw(topics.DESCRIPTION, raw)
    assert not guard.accepts_raw(topics.DESCRIPTION, raw[: len(raw) // 2])  # does not decode
    for junk in ("[1, 2]", "not json", '{"run_id": 7}', "null"):
        msg = topics.DESCRIPTION.msg_class()(data=junk)
        assert not guard.accepts(topics.DESCRIPTION.name, msg)
