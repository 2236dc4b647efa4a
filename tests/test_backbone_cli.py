"""``vines backbone BAG`` and ``vines bag salvage`` on good and bad input (vines_cli.backbone)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks.recorder_workload import run_messages, write_bag
from vines_cli.main import main
from vines_experiment.closed_loop import pll_scene, run_scene_loop
from vines_msgs_py import topics
from vines_msgs_py.params import TABLE1
from vines_msgs_py.state import PlantState
from vines_pll_node.config import PLLConfig
from vines_ros.bag import read_raw_messages

SAMPLE_BAG = Path(__file__).resolve().parents[1] / "bags" / "default_experiment"


def run_cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


FORCED_MESSAGES = run_messages(
    run_scene_loop(pll_scene(TABLE1, PlantState(0.0, 0.0, 0.0, 0.0), PLLConfig(), 1.1, 0.5, 200.0)),
    {"rig": TABLE1.as_dict(), "scene": {}},
)
"""A run still forced when it ends (no release)."""


def forced_run_bag(path: Path) -> Path:
    """A vines bag of :data:`FORCED_MESSAGES`, in small chunks."""
    write_bag(FORCED_MESSAGES, path, chunk_bytes=2048)
    return path


def foreign_bag(path: Path) -> Path:
    from std_msgs.msg import String

    foreign = topics.Topic("/chatter", "std_msgs/msg/String", depth=10)
    write_bag([(foreign, String(data="hello"))], path)
    return path


def malformed_samples_bag(path: Path) -> Path:
    """A vines bag whose samples message has rows of five values, not six (a foreign
    driver's bug)."""
    description = topics.encode_description({"rig": TABLE1.as_dict(), "scene": {}})
    bad = topics.encode_samples([(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])
    bad.layout.dim[2].label = ",".join(topics.SAMPLE_COLUMNS[:5])
    bad.layout.dim[2].size = bad.layout.dim[2].stride = 5
    bad.data = bad.data[:5]
    write_bag([(topics.DESCRIPTION, description), (topics.SAMPLES, bad)], path)
    return path


def former_state_bag(path: Path) -> Path:
    """A bag recorded before the batched samples: one JointState per sample on
    /vines/plant/state, beside a description and the plant's events."""
    former = topics.Topic("/vines/plant/state", "sensor_msgs/msg/JointState", depth=1000)
    messages = [(topics.DESCRIPTION, FORCED_MESSAGES[0][1])]
    messages += [
        (former, topics.encode_state(s))
        for t, m in FORCED_MESSAGES
        if t == topics.SAMPLES
        for s in topics.decode_samples(m)
    ]
    messages += [(t, m) for t, m in FORCED_MESSAGES if t == topics.PLANT_EVENTS]
    write_bag(messages, path)
    return path


def damaged_chunk_bag(path: Path) -> Path:
    """A complete vines bag (footer and metadata intact) with bytes flipped inside a chunk."""
    write_bag(FORCED_MESSAGES, path, chunk_bytes=2048)
    mcap = path / f"{path.name}_0.mcap"
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 4  # inside the chunk records, well before the summary section
    data[middle : middle + 512] = bytes(b ^ 0xFF for b in data[middle : middle + 512])
    mcap.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize(
    ("make_input", "message"),
    [
        (lambda tmp: tmp / "missing", "no such bag"),
        (lambda tmp: (tmp / "notes.txt", (tmp / "notes.txt").write_text("x"))[0], "not an MCAP"),
        (lambda tmp: foreign_bag(tmp / "foreign"), "none of the vines topics"),
        (lambda tmp: forced_run_bag(tmp / "forced"), "no release"),
        (lambda tmp: malformed_samples_bag(tmp / "malformed"), "does not follow"),
        (lambda tmp: former_state_bag(tmp / "former"), "record the run again"),
        (lambda tmp: damaged_chunk_bag(tmp / "damaged"), "vines bag salvage"),
    ],
    ids=[
        "missing",
        "not-a-bag",
        "foreign-topics",
        "no-release",
        "malformed-samples",
        "former-state-topic",
        "damaged",
    ],
)
def test_bad_input_is_one_clear_error(capsys, tmp_path, make_input, message):
    code, out, err = run_cli(capsys, "backbone", str(make_input(tmp_path)))
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert out == ""


def test_broken_bag_points_to_salvage_and_salvage_repairs_it(capsys, tmp_path):
    bag = forced_run_bag(tmp_path / "bag")
    mcap = bag / "bag_0.mcap"
    (bag / "metadata.yaml").unlink()
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])  # no footer, a torn chunk at the end
    code, _, err = run_cli(capsys, "backbone", str(bag))
    assert code == 2
    assert f"vines bag salvage {bag} OUTDIR" in err

    code, out, _ = run_cli(capsys, "bag", "salvage", str(bag), str(tmp_path / "fixed"))
    assert code == 0
    recovered = int(out.split()[1])
    written = sum(1 for _ in read_raw_messages(tmp_path / "fixed"))
    assert recovered == written
    assert recovered >= len(FORCED_MESSAGES) // 2  # all but the torn tail of 1/3
    with pytest.warns(UserWarning, match="stops before the run's end"):  # the tail is lost
        code, _, err = run_cli(capsys, "backbone", str(tmp_path / "fixed"))
    assert "no release" in err  # readable again: now the analysis itself answers


def test_salvage_of_a_missing_bag_is_an_error(capsys, tmp_path):
    code, _, err = run_cli(capsys, "bag", "salvage", str(tmp_path / "nope"), str(tmp_path / "o"))
    assert code == 2
    assert "no such bag" in err


def test_json_output_has_the_documented_fields(capsys):
    code, out, _ = run_cli(capsys, "backbone", str(SAMPLE_BAG), "--json", "--method", "hilbert")
    assert code == 0
    result = json.loads(out)
    for key in (
        "points",
        "release_time",
        "C2_at_release",
        "sigma_residual_median",
        "sigma_residual_max",
        "D_NES_measured",
        "D_NES_theory",
    ):
        assert key in result
    assert result["method"] == "hilbert"
    regimes = {p["regime"] for p in result["points"]}
    assert regimes <= {"active", "irregular", "inactive"}
    assert {"t", "C2", "Omega", "sigma", "regime", "sigma_theory"} <= set(result["points"][0])


def test_no_traceback_in_a_real_process(tmp_path):
    """The installed entry point, as a user runs it, on a bag without a release."""
    bag = forced_run_bag(tmp_path / "forced")
    proc = subprocess.run(
        [sys.executable, "-m", "vines_cli", "backbone", str(bag)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "no release" in proc.stderr
    assert "Traceback" not in proc.stderr
