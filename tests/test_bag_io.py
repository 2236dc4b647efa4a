"""Bag writing, checking, opening, salvage and decoding without ROS nodes (vines_ros.bag,
salvage.py, bagcheck.py).

The written files are checked against the MCAP specification and rosbag2's conventions with
other readers (mcap's own records and CRC validation, rosbags, PyYAML), not with vines'
scanner: the scanner is what is under test."""

from __future__ import annotations

import functools
import math
import random
import re
import signal
import subprocess
import sys
import textwrap
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_ros2.decoder import DecoderFactory

from vines_msgs_py import topics
from vines_ros.bag import (
    CDR_VIEWS,
    BagError,
    BagWriter,
    BrokenBagError,
    NotAVinesRunError,
    RunAssembler,
    cdr_decoders,
    jazzy_typestore,
    open_bag,
    read_raw_messages,
    read_run,
)
from vines_ros.bagcheck import check_bag
from vines_ros.salvage import salvage_bag

STATE_TYPE = "sensor_msgs/msg/JointState"
STATE_TOPIC = "/test/joint_states"
"""The bag-writer tests' own JointState topic (test data, no vines semantics)."""
MCAP_MESSAGE_OVERHEAD = 31
"""Opcode, record length, channel id, sequence, log and publish times of an MCAP message."""


@functools.cache
def typestore():
    return jazzy_typestore()


def state_bytes(k: int, frame_id: str = "") -> bytes:
    """CDR bytes of a JointState whose q1 is the message number ``k``."""
    store = typestore()
    js, header, stamp = (
        store.types[name]
        for name in (
            "sensor_msgs/msg/JointState",
            "std_msgs/msg/Header",
            "builtin_interfaces/msg/Time",
        )
    )
    msg = js(
        header=header(
            stamp=stamp(sec=k // 1000, nanosec=(k % 1000) * 1_000_000), frame_id=frame_id
        ),
        name=["primary", "particle"],
        position=np.array([float(k), 0.0]),
        velocity=np.zeros(2),
        effort=np.zeros(2),
    )
    return bytes(store.serialize_cdr(msg, STATE_TYPE))


def write_states(path, n: int, chunk_bytes: int = 4096, **kwargs) -> None:
    with BagWriter(path, chunk_bytes=chunk_bytes, **kwargs) as writer:
        connection = writer.add_topic(STATE_TOPIC, STATE_TYPE)
        for k in range(n):
            writer.write(connection, 1_000_000 * (k + 1), state_bytes(k))


def mcap_of(bag: Path) -> Path:
    return bag / f"{bag.name}_0.mcap"


def records(path: Path, **kwargs) -> list:
    with path.open("rb") as stream:
        return list(StreamReader(stream, emit_chunks=True, **kwargs).records)


def record_ends(data: bytes) -> set[int]:
    """Where each top-level record of a complete MCAP file ends (the spec: magic, then
    records of opcode, uint64 length and content, then the magic)."""
    ends, offset = set(), 8
    while offset < len(data) - 8:
        offset += 9 + int.from_bytes(data[offset + 1 : offset + 9], "little")
        ends.add(offset)
    return ends


def chunk_messages(chunk: Chunk) -> list[Message]:
    return [r for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]


# --- the format -----------------------------------------------------------------------
def test_written_bag_is_what_rosbag2s_mcap_plugin_writes(tmp_path):
    """Profile ros2, schemas ros2msg with every dependency, channels cdr with the QoS and the
    type hash, a rosbag2 metadata record naming jazzy, publish time = log time."""
    from vines_ros.qos import qos
    from vines_ros.recorder import to_bag_qos

    bag = tmp_path / "bag"
    with BagWriter(bag) as writer:
        connection = writer.add_topic(
            topics.MEASUREMENT.name, STATE_TYPE, [to_bag_qos(qos(topics.MEASUREMENT))]
        )
        writer.write(connection, 5, state_bytes(0))
    found = records(mcap_of(bag))
    assert found[0].profile == "ros2"
    schemas = [r for r in found if isinstance(r, Schema)]
    assert {s.encoding for s in schemas} == {"ros2msg"}
    text = schemas[0].data.decode()
    assert schemas[0].name == STATE_TYPE
    for dependency in ("MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"):
        assert dependency in text
    channel = next(r for r in found if isinstance(r, Channel))
    assert channel.message_encoding == "cdr"
    assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", channel.metadata["topic_type_hash"])
    offered = yaml.safe_load(channel.metadata["offered_qos_profiles"])
    assert offered[0]["depth"] == topics.MEASUREMENT.depth
    assert offered[0]["reliability"] == "reliable" and offered[0]["durability"] == "volatile"
    metadata = {r.name: r.metadata for r in found if isinstance(r, Metadata)}
    assert metadata["rosbag2"] == {"ROS_DISTRO": "jazzy"}
    (message,) = [m for c in found if isinstance(c, Chunk) for m in chunk_messages(c)]
    assert message.publish_time == message.log_time == 5
    with mcap_of(bag).open("rb") as stream:  # the definition decodes the message
        decoded = next(
            make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
        )
    assert list(decoded.decoded_message.name) == ["primary", "particle"]


def test_every_crc_is_written_and_verifies(tmp_path):
    """Chunk CRCs, the data-section CRC and the summary CRC are non-zero and right."""
    bag = tmp_path / "bag"
    write_states(bag, 600, chunk_bytes=2048)
    found = records(mcap_of(bag), validate_crcs=True)  # raises on a wrong chunk or data CRC
    chunks = [r for r in found if isinstance(r, Chunk)]
    assert len(chunks) > 10
    for chunk in chunks:
        assert chunk.uncompressed_crc != 0
        chunk_messages(chunk)  # validates the CRC
    (data_end,) = [r for r in found if isinstance(r, DataEnd)]
    assert data_end.data_section_crc != 0
    data = mcap_of(bag).read_bytes()
    assert zlib.crc32(data[: data.rindex(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00")]) == (
        data_end.data_section_crc
    )
    (footer,) = [r for r in found if isinstance(r, Footer)]
    footer_at = len(data) - 8 - (9 + 20)  # the footer record, then the magic
    # the spec: from the summary start through the footer's summary_offset_start field
    assert footer.summary_crc == zlib.crc32(data[footer.summary_start : footer_at + 9 + 16]) != 0


def test_metadata_yaml_follows_rosbag2_version_9(tmp_path):
    from vines_ros.qos import qos
    from vines_ros.recorder import to_bag_qos

    bag = tmp_path / "bag"
    with BagWriter(bag, custom_data={"vines.log_time_clock": "sim"}) as writer:
        measurement = topics.MEASUREMENT
        state = writer.add_topic(measurement.name, STATE_TYPE, [to_bag_qos(qos(measurement))])
        for k, t in enumerate((2_000, 1_000, 7_000)):
            writer.write(state, t, state_bytes(k))
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["relative_file_paths"] == ["bag_0.mcap"] == [f["path"] for f in info["files"]]
    assert info["message_count"] == 3
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000
    assert info["duration"]["nanoseconds"] == 6_000
    assert info["custom_data"] == {"vines.log_time_clock": "sim"}
    (entry,) = info["topics_with_message_count"]
    assert entry["message_count"] == 3
    assert entry["topic_metadata"]["offered_qos_profiles"][0]["history"] == "keep_last"
    assert not (bag / "metadata.yaml.tmp").exists()


def test_written_bag_reads_back_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / "bag"
    write_states(bag, 500)
    reader = open_bag(bag)
    try:
        q1 = [reader.deserialize(d, c.msgtype).position[0] for c, _, d in reader.messages()]
    finally:
        reader.close()
    assert q1 == [float(k) for k in range(500)]
    with mcap_of(bag).open("rb") as stream:
        mcap_reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        decoded = [m.position[0] for _, _, _, m in mcap_reader.iter_decoded_messages()]
    assert decoded == q1
    assert [m.data for m in read_raw_messages(bag)] == [state_bytes(k) for k in range(500)]


def test_chunks_are_bounded(tmp_path):
    """Every chunk closes once it exceeds chunk_bytes: its size is below that plus a record."""
    write_states(tmp_path / "bag", 2000, chunk_bytes=4096)
    record = len(state_bytes(0)) + MCAP_MESSAGE_OVERHEAD
    chunks = [r for r in records(mcap_of(tmp_path / "bag")) if isinstance(r, Chunk)]
    assert len(chunks) > 2000 * record // (4096 + record)
    assert max(c.uncompressed_size for c in chunks) < 4096 + record + 512  # + schema, channel


def test_check_reports_every_chunk_of_an_intact_bag(tmp_path):
    bag = tmp_path / "bag"
    write_states(bag, 700, chunk_bytes=2048)
    check = check_bag(bag)
    assert check.intact, check.problems
    with mcap_of(bag).open("rb") as stream:
        indexes = make_reader(stream).get_summary().chunk_indexes
    (scan,) = check.scans
    assert [(c.offset, c.start_ns, c.end_ns) for c in scan.chunks] == [
        (i.chunk_start_offset, i.message_start_time, i.message_end_time) for i in indexes
    ]
    assert sum(c.message_count for c in scan.chunks) == 700
    assert {c.crc for c in scan.chunks} == {"ok"}
    assert scan.data_crc == scan.summary_crc == "ok"


# --- killed, torn and damaged files -------------------------------------------------------
KILLED_WRITER = textwrap.dedent(
    """
    import os, sys
    sys.path.insert(0, {tests!r})
    from test_bag_io import STATE_TOPIC, STATE_TYPE, state_bytes
    from vines_ros.bag import BagWriter
    writer = BagWriter(sys.argv[1], chunk_bytes=4096)
    connection = writer.add_topic(STATE_TOPIC, STATE_TYPE)
    for k in range(int(sys.argv[2])):
        writer.write(connection, 1_000_000 * (k + 1), state_bytes(k))
    os.kill(os.getpid(), 9)
    """
)


def test_killed_writer_is_detected_and_salvaged(tmp_path):
    bag, n = tmp_path / "bag", 3000
    script = KILLED_WRITER.format(tests=str(Path(__file__).parent))
    proc = subprocess.run([sys.executable, "-c", script, str(bag), str(n)], timeout=60)
    assert proc.returncode == -9
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BrokenBagError, match="vines bag salvage"):
        open_bag(bag)
    with pytest.raises(BrokenBagError, match="no MCAP footer"):
        open_bag(mcap_of(bag))
    assert not check_bag(bag).intact

    report = salvage_bag(bag, tmp_path / "fixed")
    q1 = [m.data for m in read_raw_messages(tmp_path / "fixed")]
    recovered = report.total
    assert recovered == len(q1)
    assert q1 == [state_bytes(k) for k in range(recovered)]  # a prefix, bytes unchanged
    record = len(state_bytes(0)) + MCAP_MESSAGE_OVERHEAD
    assert (n - recovered) * record <= 4096 + record  # at most the pending chunk is lost
    assert report.unclosed_files == ["bag_0.mcap"]
    assert "never closed" in report.summary()
    assert check_bag(tmp_path / "fixed").intact


def test_salvage_of_a_file_torn_anywhere_recovers_every_complete_chunk(tmp_path):
    """A writer can die in the middle of any record (a power cut, a full disk): salvage then
    recovers exactly the messages of the chunks that lie wholly before the cut (their bytes
    unchanged) and names the torn tail, or says there is none; never a traceback."""
    n = 400
    write_states(tmp_path / "bag", n, chunk_bytes=2048)
    mcap = mcap_of(tmp_path / "bag")
    data = mcap.read_bytes()
    with mcap.open("rb") as stream:  # the complete file's own index: where each chunk ends
        indexes = make_reader(stream).get_summary().chunk_indexes
    ends = sorted(c.chunk_start_offset + c.chunk_length for c in indexes)
    chunks = [r for r in records(mcap) if isinstance(r, Chunk)]
    per_chunk = [len(chunk_messages(c)) for c in chunks]
    assert len(ends) == len(per_chunk) > 5 and sum(per_chunk) == n
    expected = [state_bytes(k) for k in range(n)]
    for i, cut in enumerate(range(8, len(data), len(data) // 61)):
        torn = tmp_path / f"torn{i}"
        torn.mkdir()
        (torn / "torn_0.mcap").write_bytes(data[:cut])
        complete = sum(count for end, count in zip(ends, per_chunk, strict=True) if end <= cut)
        if complete == 0:
            with pytest.raises(BagError, match="no intact message"):
                salvage_bag(torn, tmp_path / f"out{i}")
            continue
        report = salvage_bag(torn, tmp_path / f"out{i}")
        recovered = [m.data for m in read_raw_messages(tmp_path / f"out{i}")]
        assert report.total == len(recovered) == complete, cut
        assert recovered == expected[:complete], cut
        if cut not in record_ends(data):  # a record cut in two
            assert "torn tail" in report.summary(), cut


def test_salvage_skips_a_damaged_chunk_and_names_what_it_held(tmp_path):
    bag = tmp_path / "bag"
    write_states(bag, 500, chunk_bytes=2048)
    mcap = mcap_of(bag)
    with mcap.open("rb") as stream:
        indexes = make_reader(stream).get_summary().chunk_indexes
    chunks = [r for r in records(mcap) if isinstance(r, Chunk)]
    damaged = 3
    data = bytearray(mcap.read_bytes())
    data[indexes[damaged].chunk_start_offset + indexes[damaged].chunk_length - 10] ^= 0x40
    mcap.write_bytes(bytes(data))

    with pytest.raises(BrokenBagError, match=f"chunk {damaged} at offset") as error:
        read_run(bag)
    assert "vines bag check" in str(error.value)
    check = check_bag(bag)
    assert [c.index for c in check.scans[0].chunks if c.problem] == [damaged]

    report = salvage_bag(bag, tmp_path / "out")
    lost = len(chunk_messages(chunks[damaged]))
    assert report.total == 500 - lost
    assert report.dropped_messages == {STATE_TOPIC: lost}
    (line,) = report.dropped
    assert f"chunk {damaged} at offset {indexes[damaged].chunk_start_offset}" in line
    kept = [c for i, c in enumerate(chunks) if i != damaged]
    assert [m.data for m in read_raw_messages(tmp_path / "out")] == [
        m.data for c in kept for m in chunk_messages(c)
    ]


SIGNALLED_WRITER = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from test_bag_io import STATE_TOPIC, STATE_TYPE, state_bytes
    from vines_ros.bag import BagWriter
    from vines_ros.signals import StopSignal, stop_signals_raise
    data = [state_bytes(k) for k in range(1000)]
    written = 0
    with stop_signals_raise():
        writer = BagWriter(sys.argv[1], chunk_bytes=1024)
        try:
            connection = writer.add_topic(STATE_TOPIC, STATE_TYPE)
            print("ready", flush=True)
            while True:
                writer.write(connection, written + 1, data[written % 1000])
                written += 1
                if written % 500 == 0:
                    writer.flush()
        except StopSignal:
            pass
        finally:
            writer.close()
    print(written, flush=True)
    """
)


def test_a_stop_signal_never_tears_a_record(tmp_path):
    """SIGINT or SIGTERM at a random instant of a busy writer: the bag is whole and holds
    every message whose write() returned, plus the one being written when the signal came
    (its write() completes, then raises StopSignal). (Without the signal hold, the handler's
    exception cut a record in half; close() then wrote a footer after the half record.)"""
    script = SIGNALLED_WRITER.format(tests=str(Path(__file__).parent))
    rng = random.Random(12)
    for trial in range(8):
        bag = tmp_path / f"bag{trial}"
        proc = subprocess.Popen(
            [sys.executable, "-c", script, str(bag)], stdout=subprocess.PIPE, text=True
        )
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.0, 0.3))
        proc.send_signal(rng.choice([signal.SIGINT, signal.SIGTERM]))
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0
        check = check_bag(bag)
        assert check.intact, check.problems
        returned = int(out.split()[-1])
        in_bag = [m.data for m in read_raw_messages(bag)]
        assert returned <= len(in_bag) <= returned + 1
        assert in_bag == [state_bytes(k % 1000) for k in range(len(in_bag))]


def test_open_bag_rejects_non_bags(tmp_path):
    with pytest.raises(BagError, match="no such bag"):
        open_bag(tmp_path / "missing")
    text = tmp_path / "notes.txt"
    text.write_text("not a bag")
    with pytest.raises(BagError, match="not an MCAP file"):
        open_bag(text)
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"holds no \.mcap"):
        open_bag(tmp_path / "empty")
    with pytest.raises(BagError, match="no MCAP magic"):
        salvage_bag(text, tmp_path / "out")
    with pytest.raises(BagError, match="no MCAP magic"):
        check_bag(text)


def test_salvage_refuses_existing_output(tmp_path):
    write_states(tmp_path / "bag", 10)
    (tmp_path / "out").mkdir()
    with pytest.raises(BagError, match="exists already"):
        salvage_bag(tmp_path / "bag", tmp_path / "out")


def test_metadata_that_disagrees_with_the_data_is_damage(tmp_path):
    bag = tmp_path / "bag"
    write_states(bag, 50)
    metadata = bag / "metadata.yaml"
    metadata.write_text(metadata.read_text().replace("message_count: 50", "message_count: 49"))
    with pytest.raises(BrokenBagError, match=r"message_count is 49, the MCAP file says 50"):
        open_bag(bag)
    assert not check_bag(bag).intact


# --- decoding -----------------------------------------------------------------------------
labels = st.text(st.characters(codec="utf-8", exclude_characters="\0"), max_size=12)
floats = st.lists(st.floats(allow_nan=False), max_size=4)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            labels,
            st.lists(labels, max_size=3),
            floats,
            floats,
            floats,
            st.integers(0, 2**31 - 1),
            st.integers(0, 10**9 - 1),
        ),
        min_size=1,
        max_size=6,
    ),
    st.lists(
        st.tuples(
            st.lists(st.tuples(labels, st.integers(0, 9), st.integers(0, 9)), max_size=3), floats
        ),
        min_size=1,
        max_size=3,
    ),
)
def test_cdr_views_decode_like_rosbags(states, arrays):
    """The CDR views (and the layout-caching JointState and array decoders, over a sequence
    of messages of changing layouts) give the fields rosbags' deserializer gives."""
    store = typestore()
    types = store.types
    decoder = cdr_decoders()["sensor_msgs/msg/JointState"]
    array_decoder = cdr_decoders()["std_msgs/msg/Float64MultiArray"]
    for frame_id, names, position, velocity, effort, sec, nanosec in states:
        msg = types[STATE_TYPE](
            header=types["std_msgs/msg/Header"](
                stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                frame_id=frame_id,
            ),
            name=names,
            position=np.array(position, dtype=float),
            velocity=np.array(velocity, dtype=float),
            effort=np.array(effort, dtype=float),
        )
        data = bytes(store.serialize_cdr(msg, STATE_TYPE))
        for view in (CDR_VIEWS[STATE_TYPE](data), decoder(data)):
            assert (view.header.stamp.sec, view.header.stamp.nanosec) == (sec, nanosec)
            assert (view.header.frame_id, view.name) == (frame_id, names)
            assert list(view.position) == position and list(view.velocity) == velocity
            assert list(view.effort) == effort
    array_type = "std_msgs/msg/Float64MultiArray"
    for dims, data_values in arrays:
        msg = types[array_type](
            layout=types["std_msgs/msg/MultiArrayLayout"](
                dim=[
                    types["std_msgs/msg/MultiArrayDimension"](label=a, size=b, stride=c)
                    for a, b, c in dims
                ],
                data_offset=len(dims),
            ),
            data=np.array(data_values, dtype=float),
        )
        data = bytes(store.serialize_cdr(msg, array_type))
        for view in (CDR_VIEWS[array_type](data), array_decoder(data), array_decoder(data)):
            assert [tuple(d) for d in view.layout.dim] == dims
            assert view.layout.data_offset == len(dims) and list(view.data) == data_values


def test_a_cut_or_foreign_message_is_one_clear_error():
    data = state_bytes(3, frame_id="run")
    for cut in (0, 3, 10, len(data) // 2, len(data) - 1):
        with pytest.raises(ValueError, match="CDR"):
            CDR_VIEWS[STATE_TYPE](data[:cut])


# --- what an analysis needs ----------------------------------------------------------------
def assembled(result, description) -> RunAssembler:
    from benchmarks.recorder_workload import run_messages

    run = RunAssembler()
    for topic, msg in run_messages(result, description):
        run.add(topic.name, msg)
    return run


@functools.cache
def short_run():
    from benchmarks.recorder_workload import default_run

    return default_run(decay_duration=0.5, sample_rate=200.0)


def test_assembler_rebuilds_the_base_displacement_of_the_plant():
    """e at the samples, from the excitation events alone, equals the plant's own e; a run
    still forced at its end is a clear "no release" error."""
    from vines_experiment.closed_loop import pll_scene, run_scene_loop
    from vines_msgs_py.params import TABLE1
    from vines_msgs_py.state import PlantState
    from vines_pll_node.config import PLLConfig

    result = run_scene_loop(
        pll_scene(TABLE1, PlantState(0.0, 0.0, 0.0, 0.0), PLLConfig(), 1.1, 2.0, 500.0)
    )
    run = assembled(result, {"rig": TABLE1.as_dict(), "scene": {}})
    e = run.base_displacement(result.samples.t)
    assert np.max(np.abs(e)) > 0.5 * TABLE1.E_from_G(1.1)
    np.testing.assert_allclose(e, result.samples.e, rtol=0, atol=1e-15)
    with pytest.raises(BagError, match="no release"):
        run.decay_data()


def test_assembler_takes_release_and_G_from_the_segments():
    from benchmarks.recorder_workload import DEFAULT_G

    result, description = short_run()
    data = assembled(result, description).decay_data()
    assert data.release_time == result.pll.release_time
    assert data.G == pytest.approx(DEFAULT_G, rel=1e-12)
    assert np.all(data.e[data.t >= data.release_time] == 0.0)
    np.testing.assert_array_equal(data.q1, result.samples.q1)


def without(messages, topic):
    return [(t, m) for t, m in messages if t != topic]


def test_a_run_without_plant_events_or_forcing_is_a_clear_error_not_a_free_decay():
    from benchmarks.recorder_workload import run_messages

    result, description = short_run()
    messages = run_messages(result, description)
    run = RunAssembler()
    for topic, msg in without(messages, topics.PLANT_EVENTS):
        run.add(topic.name, msg)
    with pytest.raises(NotAVinesRunError, match="no plant events"):
        run.decay_data()
    run = RunAssembler()
    for topic, msg in messages:
        record = topic == topics.PLANT_EVENTS and topics.decode_record(msg)
        if not (record and record.kind == "excitation"):
            run.add(topic.name, msg)
    with pytest.raises(NotAVinesRunError, match=r"excitation.mode pll\) but"):
        run.decay_data()
    # the same messages in a free-decay scene: no forcing is right, the decay starts at once
    free = {**description, "scene": {**description["scene"], "excitation": {"mode": "free"}}}
    run.add(topics.DESCRIPTION.name, topics.encode_description(free))
    assert run.decay_data().release_time is None


def sample_messages(change, number=100):
    """The short run's messages with the sample number ``number`` (of the run, counted over
    the samples messages) changed by ``change``."""
    from benchmarks.recorder_workload import run_messages

    result, description = short_run()
    messages = run_messages(result, description)
    first = 0
    for i, (topic, msg) in enumerate(messages):
        if topic != topics.SAMPLES:
            continue
        rows = topics.decode_samples(msg)
        if first <= number < first + len(rows):
            sample = rows[number - first]
            rows[number - first] = change(sample)
            changed = topics.tag_run(topics.encode_samples(rows), topics.run_id_of(msg))
            messages[i] = (topic, changed)
            return messages, sample.t
        first += len(rows)
    raise AssertionError(f"the run has {first} samples, not {number + 1}")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda s: s._replace(q1_dot=math.inf), r"is not finite \(q1_dot = inf\)"),
        (lambda s: s._replace(q2=math.nan), r"is not finite \(q2 = nan\)"),
        (lambda s: s._replace(t=s.t - 0.5), "sample times must increase"),
        (lambda s: s._replace(t=s.t + 1e-4), "off the 200 Hz sample grid"),
    ],
    ids=["inf", "nan", "back-in-time", "off-grid"],
)
def test_a_bad_sample_is_an_error_naming_topic_and_time(change, message):
    messages, _ = sample_messages(change)
    run = RunAssembler()
    for topic, msg in messages:
        run.add(topic.name, msg)
    with pytest.raises(BagError, match=message) as error:
        run.decay_data()
    assert str(error.value).startswith(topics.SAMPLES.name)
    assert re.search(r"t = \d+\.\d{9} s", str(error.value))


def test_a_second_connection_of_an_analysed_topic_with_another_type_is_a_clear_error(tmp_path):
    from std_msgs.msg import String

    from benchmarks.recorder_workload import run_messages, write_bag

    result, description = short_run()
    bag = tmp_path / "bag"
    write_bag(run_messages(result, description)[:50], bag)
    mixed = tmp_path / "mixed"
    with BagWriter(mixed) as writer:
        for message in read_raw_messages(bag):
            connection = writer.add_topic(message.topic, message.msgtype)
            writer.write(connection, message.log_time_ns, message.data)
        other = writer.add_topic(topics.SAMPLES.name, "std_msgs/msg/String")
        from rclpy.serialization import serialize_message

        writer.write(other, 10**9, serialize_message(String(data="not a state")))
    with pytest.raises(NotAVinesRunError, match="is recorded as std_msgs/msg/String"):
        read_run(mixed)


FORMER_STATE = topics.Topic("/vines/plant/state", STATE_TYPE, depth=1000)
"""The samples' topic before the batched samples: one JointState per sample."""


def former_layout(messages):
    """``messages`` as recorded before the batched samples: each sample of a samples message
    a JointState of its own on /vines/plant/state (same run id)."""
    former = []
    for topic, msg in messages:
        if topic == topics.SAMPLES:
            run_id = topics.run_id_of(msg)
            former += [
                (FORMER_STATE, topics.tag_run(topics.encode_state(sample), run_id))
                for sample in topics.decode_samples(msg)
            ]
        else:
            former.append((topic, msg))
    return former


def test_a_bag_of_the_former_per_sample_state_topic_is_refused(tmp_path):
    """A bag with its samples on /vines/plant/state and none on /vines/plant/samples cannot
    be analysed: one clear NotAVinesRunError that says to record the run again. The same
    messages with the samples in their current layout beside them read as without them."""
    from benchmarks.recorder_workload import run_messages, write_bag

    result, description = short_run()
    messages = run_messages(result, description)
    former = former_layout(messages)
    assert sum(t == FORMER_STATE for t, _ in former) == len(result.samples.t)
    write_bag(former, tmp_path / "former")
    with pytest.raises(NotAVinesRunError, match="record the run again") as error:
        read_run(tmp_path / "former")
    assert FORMER_STATE.name in str(error.value) and topics.SAMPLES.name in str(error.value)

    write_bag(messages, tmp_path / "current")
    write_bag(former + [(t, m) for t, m in messages if t == topics.SAMPLES], tmp_path / "both")
    current, both = (read_run(tmp_path / name).decay_data() for name in ("current", "both"))
    np.testing.assert_array_equal(both.t, current.t)
    np.testing.assert_array_equal(both.q1, result.samples.q1)


def test_the_true_samples_are_the_ground_truth_at_the_sample_times():
    """TRUE_SAMPLES messages beside the samples give ``ground_truth_data``: the decay data with
    the exact state in place of the measured one; none without them; other times are an
    error naming the topic."""
    from dataclasses import replace

    from benchmarks.recorder_workload import run_messages

    result, description = short_run()
    s = result.samples
    measured = replace(s, q1=s.q1 + 1e-6, q2_dot=s.q2_dot - 1e-3)
    messages = run_messages(replace(result, samples=measured), description, ground_truth=s)
    true_messages = [m for t, m in messages if t == topics.TRUE_SAMPLES]
    assert len(true_messages) == sum(t == topics.SAMPLES for t, _ in messages)
    run = RunAssembler()
    for topic, msg in messages:
        run.add(topic.name, msg)
    data, truth = run.decay_data(), run.ground_truth_data()
    np.testing.assert_array_equal(data.q1, measured.q1)
    for column in ("q1", "q1_dot", "q2", "q2_dot"):
        np.testing.assert_array_equal(getattr(truth, column), getattr(s, column))
    np.testing.assert_array_equal(truth.t, data.t)
    np.testing.assert_array_equal(truth.e, data.e)
    assert truth.noise is None and truth.release_time == data.release_time

    exact = RunAssembler()
    for topic, msg in run_messages(result, description):
        exact.add(topic.name, msg)
    assert exact.ground_truth_data() is None

    short = RunAssembler()
    for topic, msg in messages:
        if not (topic == topics.TRUE_SAMPLES and msg is true_messages[-1]):
            short.add(topic.name, msg)
    with pytest.raises(BagError, match=topics.TRUE_SAMPLES.name):
        short.ground_truth_data()
