"""Foxglove reads vines bags: the Node.js reader of tests/foxglove (``@mcap/core`` with CRC
validation, ``@foxglove/rosmsg`` + ``@foxglove/rosmsg2-serialization``) decodes every message
of the shipped sample bag as Python does, and refuses a damaged one.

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
    expected = []
    for message in messages:
        if message.topic == topics.STATE.name:
            state = CDR_VIEWS[message.msgtype](message.data)
            stamp = state.header.stamp
            expected.append(
                [
                    stamp.sec,
                    stamp.nanosec,
                    message.log_time_ns,
                    state.position[0],
                    state.velocity[0],
                ]
            )
    assert found["states"] == expected


def test_foxglove_refuses_a_damaged_chunk(node, tmp_path):
    (mcap,) = SAMPLE.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0x20
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    proc = read_with_foxglove(node, damaged)
    assert proc.returncode == 1
    assert "CRC" in proc.stderr or "decompress" in proc.stderr.lower(), proc.stderr
