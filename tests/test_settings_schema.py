"""The one configuration schema: scenes, --set overrides and ROS parameters share it."""

from __future__ import annotations

import dataclasses
import os

import pytest

from vines_cli.main import main
from vines_experiment.scene import (
    SceneError,
    load_scene,
    parse_scene,
    schema,
    shipped_scenes,
)
from vines_experiment.yaml_input import MAX_DEPTH, YamlInputError, parse_yaml
from vines_msgs_py.errors import VinesError
from vines_msgs_py.settings import flatten, nest


@pytest.mark.parametrize("name", sorted(shipped_scenes()))
def test_the_settings_of_a_scene_give_back_the_same_scene(name):
    """What ``vines run`` hands the nodes (dotted keys) is the whole validated scene."""
    scene = load_scene(name)
    again = parse_scene(nest(scene.settings()), source=scene.source)
    assert again == scene  # exact: the settings carry the validated floats themselves


@pytest.mark.parametrize("name", sorted(shipped_scenes()))
def test_every_setting_of_a_scene_is_a_declared_parameter(name):
    keys = {entry.key for entry in schema()}
    assert set(load_scene(name).settings()) <= keys


def test_schema_entries_carry_type_and_doc():
    entries = {entry.key: entry for entry in schema()}
    assert entries["rig.m"].type_name == "double" and entries["rig.m"].unit == "kg"
    assert entries["pll.lock_periods"].type_name == "integer"
    assert entries["pll.initial_phase"].type_name == "double|string"
    assert entries["end.decay_duration"].default == 30.0
    assert all(entry.doc for entry in entries.values())


def test_flatten_and_nest_are_inverse():
    tree = {"rig": {"m": 0.05}, "pll": {"K_p": 0.2}, "duration": 3.0}
    assert flatten(tree) == {"rig.m": 0.05, "pll.K_p": 0.2, "duration": 3.0}
    assert nest(flatten(tree)) == tree


def test_end_section_is_validated_and_ends_the_scene():
    scene = load_scene("paper_experiment", ["end.decay_duration=2.5"])
    assert scene.end.decay_duration == 2.5 and scene.pll is not None
    with pytest.raises(SceneError, match="unknown end key"):
        load_scene("paper_experiment", ["end.decay=1"])
    with pytest.raises(SceneError, match=r"moved to end\.decay_duration"):
        load_scene("paper_experiment", ["pll.decay_duration=1"])
    with pytest.raises(VinesError, match="unknown pll key"):
        load_scene("paper_experiment", ["pll.gain=1"])
    with pytest.raises(VinesError, match="inactive_periods must be an integer"):
        load_scene("paper_experiment", ["end.inactive_periods=0.5"])


# --- YAML 1.2 input ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "value"),
    [("1e-12", 1e-12), ("-2.5E3", -2500.0), ("010", 10), ("0x1f", 31), ("1:30", "1:30"),
     ("yes", "yes"), ("true", True), (".inf", float("inf"))],
)  # fmt: skip
def test_numbers_follow_yaml_1_2(text, value):
    assert parse_yaml(f"x: {text}", "test") == {"x": value}


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("a: 1\na: 2\n", "duplicate key 'a'"),
        ("a: &x [1, 2]\nb: *x\n", "aliases are not accepted"),
        ("a: " + "[" * (MAX_DEPTH + 2) + "]" * (MAX_DEPTH + 2), "nesting deeper"),
        ("[1: 2]: 3", "keys must be scalars"),
    ],
)
def test_hostile_yaml_is_one_clear_error(text, fragment):
    with pytest.raises(YamlInputError, match=fragment):
        parse_yaml(text, "test")


def test_scene_files_that_are_not_regular_files_are_refused(tmp_path, capsys):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path in (tmp_path, fifo):
        assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert "not a regular file" in err and "Traceback" not in err


def test_a_params_file_that_names_itself_as_its_base_is_an_error(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text(f"/**:\n  ros__parameters:\n    scene: {path}\n")
    with pytest.raises(SceneError, match="names itself"):
        load_scene(path)


def test_scene_dataclasses_are_frozen():
    scene = load_scene("paper_experiment")
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.end.decay_duration = 1.0  # type: ignore[misc]
