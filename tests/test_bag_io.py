"""Bag writing, opening, salvage and decoding without ROS nodes (bagio.py, salvage.py)."""

from __future__ import annotations

import functools
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from vines_ros.bagio import (
    BagError,
    BagWriter,
    BrokenBagError,
    RunAssembler,
    jazzy_typestore,
    open_bag,
    read_raw_messages,
)
from vines_ros.salvage import salvage_bag

STATE_TYPE = "sensor_msgs/msg/JointState"


@functools.cache
def typestore():
    return jazzy_typestore()


def state_bytes(k: int) -> bytes:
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
        header=header(stamp=stamp(sec=k // 1000, nanosec=(k % 1000) * 1_000_000), frame_id=""),
        name=["primary", "particle"],
        position=np.array([float(k), 0.0]),
        velocity=np.zeros(2),
        effort=np.zeros(2),
    )
    return bytes(store.serialize_cdr(msg, STATE_TYPE))


def write_states(path, n: int, chunk_bytes: int = 4096) -> None:
    with BagWriter(path, chunk_bytes=chunk_bytes) as writer:
        connection = writer.add_topic("/vines/plant/state", STATE_TYPE)
        for k in range(n):
            writer.write(connection, 1_000_000 * (k + 1), state_bytes(k))


def test_written_bag_reads_back_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / "bag"
    write_states(bag, 500)
    reader = open_bag(bag)
    try:
        q1 = [reader.deserialize(d, c.msgtype).position[0] for c, _, d in reader.messages()]
    finally:
        reader.close()
    assert q1 == [float(k) for k in range(500)]
    with (bag / "bag.mcap").open("rb") as stream:
        mcap_reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [m.position[0] for _, _, _, m in mcap_reader.iter_decoded_messages()]
    assert decoded == q1


def test_chunks_are_bounded(tmp_path):
    """Every chunk closes once it exceeds chunk_bytes: its size is below that plus a record."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    write_states(tmp_path / "bag", 2000, chunk_bytes=4096)
    record = len(state_bytes(0)) + 31  # opcode, length, channel, sequence, 2 times
    with (tmp_path / "bag" / "bag.mcap").open("rb") as stream:
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) > 2000 * record // (4096 + record)
    assert max(c.uncompressed_size for c in chunks) < 4096 + record + 512  # + schema, channel


KILLED_WRITER = textwrap.dedent(
    """
    import os, sys
    sys.path.insert(0, {tests!r})
    from test_bag_io import state_bytes
    from vines_ros.bagio import BagWriter
    writer = BagWriter(sys.argv[1], chunk_bytes=4096)
    connection = writer.add_topic("/vines/plant/state", "sensor_msgs/msg/JointState")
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
        open_bag(bag / "bag.mcap")

    report = salvage_bag(bag, tmp_path / "fixed")
    q1 = [m.data for m in read_raw_messages(tmp_path / "fixed")]
    recovered = report.total
    assert recovered == len(q1)
    assert q1 == [state_bytes(k) for k in range(recovered)]  # a prefix, bytes unchanged
    record = len(state_bytes(0)) + 31
    assert (n - recovered) * record <= 4096 + record  # at most the pending chunk is lost


def test_salvage_of_a_file_torn_anywhere_recovers_every_complete_chunk(tmp_path):
    """A writer can die in the middle of any record (a power cut, a full disk): salvage then
    recovers exactly the messages of the chunks that lie wholly before the cut (their bytes
    unchanged), or says there is none; never a traceback."""
    from mcap.reader import make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    n = 400
    write_states(tmp_path / "bag", n, chunk_bytes=2048)
    mcap = tmp_path / "bag" / "bag.mcap"
    data = mcap.read_bytes()
    with mcap.open("rb") as stream:  # the complete file's own index: where each chunk ends
        indexes = make_reader(stream).get_summary().chunk_indexes
        ends = sorted(c.chunk_start_offset + c.chunk_length for c in indexes)
        stream.seek(0)
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records if isinstance(r, Chunk)]
    per_chunk = [sum(isinstance(r, Message) for r in breakup_chunk(c)) for c in chunks]
    assert len(ends) == len(per_chunk) > 5 and sum(per_chunk) == n
    expected = [state_bytes(k) for k in range(n)]
    for i, cut in enumerate(range(8, len(data), len(data) // 61)):
        torn = tmp_path / f"torn{i}"
        torn.mkdir()
        (torn / "bag.mcap").write_bytes(data[:cut])
        complete = sum(count for end, count in zip(ends, per_chunk, strict=True) if end <= cut)
        if complete == 0:
            with pytest.raises(BagError, match="no complete message"):
                salvage_bag(torn, tmp_path / f"out{i}")
            continue
        report = salvage_bag(torn, tmp_path / f"out{i}")
        recovered = [m.data for m in read_raw_messages(tmp_path / f"out{i}")]
        assert report.total == len(recovered) == complete, cut
        assert recovered == expected[:complete], cut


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


def test_salvage_refuses_existing_output(tmp_path):
    write_states(tmp_path / "bag", 10)
    (tmp_path / "out").mkdir()
    with pytest.raises(BagError, match="exists already"):
        salvage_bag(tmp_path / "bag", tmp_path / "out")


def assembled(result, description) -> RunAssembler:
    from benchmarks.recorder_workload import run_messages

    run = RunAssembler()
    for topic, msg in run_messages(result, description):
        run.add(topic.name, msg)
    return run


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
    from benchmarks.recorder_workload import DEFAULT_G, default_run

    result, description = default_run(decay_duration=0.5, sample_rate=200.0)
    data = assembled(result, description).decay_data()
    assert data.release_time == result.pll.release_time
    assert data.G == pytest.approx(DEFAULT_G, rel=1e-12)
    assert np.all(data.e[data.t >= data.release_time] == 0.0)
    np.testing.assert_array_equal(data.q1, result.samples.q1)
