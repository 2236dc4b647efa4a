"""Damaged bags never lie: byte flips and truncations of a small recorded bag at many
offsets end in a clean one-line BagError or in exactly the analysis of the intact bag;
never a traceback, never a silently different result (vines_ros.bag: the CRCs, the record
lengths, the sample checks; metadata.yaml against the MCAP file).

The outcome counts are printed (``pytest -s tests/test_bag_fuzz.py`` shows them)."""

from __future__ import annotations

import random
import re
import shutil
import types
from collections import Counter
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.recorder_workload import run_messages, write_bag
from vines_cli.main import main
from vines_decay_analyzer.extraction import DecayData, extract_backbone
from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import TABLE1
from vines_ros.bag import read_run

SAMPLE_RATE = 500.0
DURATION = 2.0
NUMBER = re.compile(r"[0-9]+(\.[0-9]+)?")
KINDS = (
    (r"chunk \d+ at offset \d+ .*does not match its CRC", "a chunk's CRC does not match"),
    (r"chunk \d+ at offset \d+: its data does not decompress", "a chunk does not decompress"),
    (
        r"chunk \d+ at offset \d+: (its header|its zstd frame|its data decomp|its compression)",
        "a chunk header",
    ),
    (r"chunk \d+ at offset \d+: a message at log time", "a chunk header's time range"),
    (r"the message index of chunk", "a message index disagrees with its chunk"),
    (r"the data section does not match its CRC", "the data-section CRC does not match"),
    (r"the summary section .* does not match its CRC", "the summary CRC does not match"),
    (r"the summary's copy of", "the summary's copy of a schema or channel differs"),
    (r"the footer's summary offset", "the footer's summary offset is wrong"),
    (r"a damaged length", "a record length runs past the end of the file"),
    (r"cannot stand in the", "a record whose opcode cannot stand there"),
    (r"cut short|not UTF-8|entries are not", "a record's fields do not fit it"),
    (r"no MCAP footer", "no footer (the closing magic is damaged or cut off)"),
    (r"no MCAP magic", "no MCAP magic at the start"),
    (r"not valid YAML|bagfile_information|does not follow rosbag2", "metadata.yaml unreadable"),
    (r"metadata\.yaml: |is only in", "metadata.yaml disagrees with the MCAP file"),
)
"""The kind of damage an error message reports (the first pattern found counts)."""
FIG9 = (1.3501, -0.6667, 0.0602, 0.0602)
"""Normalized initial state (v, w, v', w') of Fig. 9: a free decay with impacts."""


def free_decay_messages() -> list:
    """A free decay of the Table 1 rig from the Fig. 9 state, as the plant node publishes it."""
    from vines_rig_sim import ImpactPlant

    plant = ImpactPlant.from_normalized(TABLE1, *FIG9)
    samples = plant.advance_to(DURATION, sample_times=np.arange(1001) / SAMPLE_RATE)
    result = types.SimpleNamespace(samples=samples, plant_events=plant.pop_events(), pll_events=[])
    description = {
        "rig": TABLE1.as_dict(),
        "scene": {"excitation": {"mode": "free"}, "output": {"sample_rate": SAMPLE_RATE}},
        "mode": "lockstep",
        "t0": 0.0,
        "nodes": ["plant"],
    }
    return run_messages(result, description)


@pytest.fixture(scope="module")
def intact(tmp_path_factory) -> tuple[Path, DecayData]:
    bag = tmp_path_factory.mktemp("fuzz") / "decay"
    write_bag(free_decay_messages(), bag, chunk_bytes=2048)
    data = read_run(bag).decay_data()
    report = extract_backbone(data)
    assert any(p["regime"] == "active" for p in report.to_json()["points"])
    return bag, data


def same_analysis(a: DecayData, b: DecayData) -> bool:
    """Identical inputs of the (deterministic) analysis: the same analysis."""
    arrays = ("t", "q1", "q1_dot", "q2", "q2_dot", "e")
    return (
        all(np.array_equal(getattr(a, n), getattr(b, n)) for n in arrays)
        and all(
            np.array_equal(x, y)
            for x, y in zip(asdict(a.impacts).values(), asdict(b.impacts).values(), strict=True)
        )
        and (a.release_time, a.G, a.rig) == (b.release_time, b.G, b.rig)
    )


def outcome(bag: Path, reference: DecayData) -> str:
    """``identical`` or the clean error's kind (its text without the path, the hint and the
    numbers); fails the test on anything else."""
    try:
        data = read_run(bag).decay_data()
    except VinesError as exc:
        text = str(exc)
        assert text and "\n" not in text, repr(text)
        kind = next((label for pattern, label in KINDS if re.search(pattern, text)), None)
        return f"{type(exc).__name__}: {kind or NUMBER.sub('N', text.replace(str(bag), 'BAG'))}"
    assert same_analysis(data, reference), "a damaged bag gave a different analysis"
    return "identical"


def damaged_copy(source: Path, target: Path, name: str, change) -> Path:
    """A copy of the bag ``source`` with the bytes of file ``name`` changed by ``change``."""
    shutil.copytree(source, target)
    path = target / name
    path.write_bytes(change(path.read_bytes()))
    return target


def flip(offset: int, mask: int):
    def change(data: bytes) -> bytes:
        damaged = bytearray(data)
        damaged[offset] ^= mask
        return bytes(damaged)

    return change


def report(title: str, outcomes: Counter[str]) -> None:
    print(f"\n{title}: {sum(outcomes.values())} trials")
    for kind, count in outcomes.most_common():
        print(f"  {count:4d}  {kind}")


def test_byte_flips_anywhere_in_the_mcap_file(intact, tmp_path):
    bag, reference = intact
    mcap = f"{bag.name}_0.mcap"
    size = (bag / mcap).stat().st_size
    rng = random.Random(2026)
    offsets = list(range(0, size, max(1, size // 200)))
    offsets += rng.sample(range(size), 100)
    offsets += list(range(size - 120, size))  # DataEnd, summary offsets, footer, magic
    outcomes: Counter[str] = Counter()
    for i, offset in enumerate(offsets):
        mask = (0x01, 0x80, 0xFF, 0x10, 0x24)[i % 5]
        damaged = damaged_copy(bag, tmp_path / f"f{i}", mcap, flip(offset, mask))
        outcomes[outcome(damaged, reference)] += 1
    report(f"single byte flips in the MCAP file ({size} bytes)", outcomes)
    assert "identical" not in outcomes  # every byte of the file is covered by a check


def test_64_flipped_bytes_in_every_chunk(intact, tmp_path):
    """The issue's case: 64 bytes flipped inside a chunk of a free decay."""
    from vines_ros.bag import scan_mcap

    bag, reference = intact
    mcap = f"{bag.name}_0.mcap"
    outcomes: Counter[str] = Counter()
    for chunk in scan_mcap(bag / mcap).chunks:
        start = chunk.offset + chunk.length - 70

        def change(data: bytes, start=start) -> bytes:
            return (
                data[:start]
                + bytes(b ^ 0xFF for b in data[start : start + 64])
                + data[start + 64 :]
            )

        damaged = damaged_copy(bag, tmp_path / f"c{chunk.index}", mcap, change)
        outcomes[outcome(damaged, reference)] += 1
    report("64 flipped bytes at the end of each chunk", outcomes)
    assert set(outcomes) <= {
        "BrokenBagError: a chunk's CRC does not match",
        "BrokenBagError: a chunk does not decompress",  # the zstd frame itself is broken
    }


def test_truncations_at_many_lengths(intact, tmp_path):
    bag, reference = intact
    mcap = f"{bag.name}_0.mcap"
    size = (bag / mcap).stat().st_size
    outcomes: Counter[str] = Counter()
    for i, cut in enumerate([*range(0, size, max(1, size // 80)), size - 1, size - 8]):
        damaged = damaged_copy(bag, tmp_path / f"t{i}", mcap, lambda data, cut=cut: data[:cut])
        outcomes[outcome(damaged, reference)] += 1
    report(f"truncations of the MCAP file ({size} bytes)", outcomes)
    assert "identical" not in outcomes


def test_byte_flips_in_metadata_yaml(intact, tmp_path):
    """metadata.yaml carries no CRC: a flip is either caught (YAML, counts, file list) or
    harmless to the analysis (a QoS value, a type hash): both outcomes are allowed."""
    bag, reference = intact
    size = (bag / "metadata.yaml").stat().st_size
    outcomes: Counter[str] = Counter()
    for i, offset in enumerate(range(0, size, max(1, size // 120))):
        damaged = damaged_copy(bag, tmp_path / f"m{i}", "metadata.yaml", flip(offset, 0x01))
        outcomes[outcome(damaged, reference)] += 1
    report(f"single byte flips in metadata.yaml ({size} bytes)", outcomes)


@settings(max_examples=80, deadline=None)
@given(
    st.floats(0.0, 1.0, exclude_max=True), st.integers(1, 512), st.binary(min_size=1, max_size=8)
)
def test_random_damage_of_any_length(intact, tmp_path_factory, where, length, pattern):
    bag, reference = intact
    mcap = f"{bag.name}_0.mcap"
    size = (bag / mcap).stat().st_size
    start = int(where * size)

    def change(data: bytes) -> bytes:
        junk = (pattern * (length // len(pattern) + 1))[:length]
        return (
            data[:start]
            + bytes(a ^ b for a, b in zip(data[start:], junk, strict=False))
            + data[start + length :]
        )

    target = tmp_path_factory.mktemp("random") / "bag"
    damaged = damaged_copy(bag, target, mcap, change)
    if damaged.joinpath(mcap).read_bytes() == bag.joinpath(mcap).read_bytes():
        return  # the pattern was all zeros: nothing changed
    assert outcome(damaged, reference) != "identical"


def test_the_command_line_says_one_line_and_exits_2(intact, tmp_path, capsys):
    bag, _ = intact
    mcap = f"{bag.name}_0.mcap"
    size = (bag / mcap).stat().st_size
    for i, offset in enumerate((100, size // 2, size - 20)):
        damaged = damaged_copy(bag, tmp_path / f"cli{i}", mcap, flip(offset, 0x08))
        assert main(["backbone", str(damaged)]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and "Traceback" not in err
        assert re.search(r"vines bag (check|salvage)", err)
        assert main(["bag", "check", str(damaged)]) == 1
        capsys.readouterr()
