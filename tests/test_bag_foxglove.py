"""Foxglove reads vines bags: the Node.js reader of tests/foxglove (``@mcap/core`` with CRC
validation, ``@foxglove/rosmsg`` + ``@foxglove/rosmsg2-serialization``) decodes every message
of the shipped sample bag as Python does (every sample in the batched samples messages), and
refuses a damaged one.

Needs ``node`` on PATH (else skipped); the packages are installed on first use with
``npm ci --prefix tests/foxglove`` (pinned by its package-lock.json; skipped if that fails)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from vines_msgs_py import topics
from vines_ros.bag import CDR_VIEWS, read_raw_messages

FOXGLOVE = Path(__file__).resolve().parent / "foxglove"
SAMPLE = Path(__file__).resolve().parents[1] / "bags" / "default_experiment"


@pytest.fixture(scope="module")
def node() -> str:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not on PATH")
    if not (FOXGLOVE / "node_modules").is_dir():
        npm = shutil.which("npm")
        if npm is None:
            pytest.skip("npm is not on PATH to install tests/foxglove's packages")
        proc = subprocess.run(
            [npm, "ci", "--no-audit", "--no-fund", "--prefix", str(FOXGLOVE)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        if proc.returncode != 0:
            pytest.skip(f"npm ci --prefix tests/foxglove failed: {proc.stderr.strip()[:200]}")
    return node


def read_with_foxglove(node: str, mcap: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [node, str(FOXGLOVE / "read_bag.mjs"), str(mcap)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_foxglove_decodes_the_sample_bag_as_python_does(node):
    (mcap,) = SAMPLE.glob("*.mcap")
    proc = read_with_foxglove(node, mcap)
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout)
    assert found["profile"] == "ros2" and found["rosbag2"]
    messages = list(read_raw_messages(SAMPLE))
    counts: dict[str, int] = {}
    for message in messages:
        counts[message.topic] = counts.get(message.topic, 0) + 1
    assert found["counts"] == counts
    sample_messages, samples = [], []
    for message in messages:
        if message.topic == topics.SAMPLES.name:
            view = CDR_VIEWS[message.msgtype](message.data)
            rows = topics.decode_samples(view)
            sample_messages.append([message.log_time_ns, view.layout.dim[0].label, len(rows)])
            samples += [list(row) for row in rows]
    assert found["sampleMessages"] == sample_messages
    assert found["samples"] == samples
    # every sample of the run: the scene's grid t0 + k / rate from t0 to the plant's end, the
    # sample at t0 alone in the first message, each message logged at its first sample's time
    description = next(
        topics.decode_description(CDR_VIEWS[m.msgtype](m.data))
        for m in messages
        if m.topic == topics.DESCRIPTION.name
    )
    rate, t0 = description["scene"]["output"]["sample_rate"], description["t0"]
    run_label = topics.RUN_LABEL_PREFIX + description["run_id"]
    t = [row[0] for row in found["samples"]]
    assert t == [t0 + k / rate for k in range(len(t))]
    (end,) = [
        record
        for m in messages
        if m.topic == topics.PLANT_EVENTS.name
        and (record := topics.decode_record(CDR_VIEWS[m.msgtype](m.data))).kind == "end"
    ]
    assert end.fields["t"] - 1.0 / rate < t[-1] <= end.fields["t"]
    assert found["sampleMessages"][0][2] == 1
    first = 0
    for log_time, label, k in found["sampleMessages"]:
        assert label == run_label and log_time == round(t[first] * 1e9)
        first += k
    assert first == len(t)


def test_foxglove_refuses_a_damaged_chunk(node, tmp_path):
    (mcap,) = SAMPLE.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0x20
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    proc = read_with_foxglove(node, damaged)
    assert proc.returncode == 1
    assert "CRC" in proc.stderr or "decompress" in proc.stderr.lower(), proc.stderr


def test_foxglove_reader_refuses_samples_off_the_layout(node, tmp_path):
    """The reader checks each samples message's layout: rows of five values are an error."""
    from benchmarks.recorder_workload import write_bag

    bad = topics.tag_run(topics.encode_samples([(0.0, 1.0, 2.0, 3.0, 4.0, 5.0)]), "r")
    bad.layout.dim[2].label = ",".join(topics.SAMPLE_COLUMNS[:5])
    bad.layout.dim[2].size = bad.layout.dim[2].stride = 5
    bad.data = bad.data[:5]
    write_bag([(topics.SAMPLES, bad)], tmp_path / "bad")
    proc = read_with_foxglove(node, tmp_path / "bad" / "bad_0.mcap")
    assert proc.returncode == 1
    assert "is not k x 6" in proc.stderr, proc.stderr
