"""Scene files: shipped scenes, validation errors naming the key, --set overrides."""

import re

import pytest

from vines_experiment.scene import (
    SceneError,
    load_scene,
    parse_scene,
    resolve_scene,
    shipped_scenes,
)
from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import TABLE1
from vines_pll_node import PLLConfig

OPEN_LOOP = ["free_decay_fig9", "fixed_G1.1", "stress_zeno_r0.3", "stress_plastic_r0"]


@pytest.mark.parametrize("name", OPEN_LOOP)
def test_shipped_open_loop_scenes_load_and_describe_themselves(name):
    scene = load_scene(name)
    assert scene.description
    assert shipped_scenes()[name] == scene.description
    assert scene.duration > 0
    assert scene.pll is None


def test_fig9_scene_starts_from_the_paper_normalized_state():
    scene = load_scene("free_decay_fig9")
    s = scene.initial_state
    v, w, vp, wp = scene.rig.to_normalized_state(s.q1, s.q1_dot, s.q2, s.q2_dot)
    assert (v, w, vp, wp) == pytest.approx((1.3501, -0.6667, 0.0602, 0.0602), rel=1e-14)
    assert scene.excitation_segments() == []


def test_fixed_scene_segment_uses_the_normalization_of_eq3():
    scene = load_scene("fixed_G1.1")
    (segment,) = scene.excitation_segments()
    rig = scene.rig
    assert segment.amplitude == pytest.approx(rig.m / rig.M * 1.1 * rig.b, rel=1e-15)
    assert segment.omega == pytest.approx(0.9901 * (rig.k / rig.M) ** 0.5, rel=1e-15)
    assert abs(scene.initial_state.relative_displacement) == rig.b  # on a wall


def test_overrides_set_nested_keys_and_values_parse_as_yaml():
    scene = load_scene("fixed_G1.1", ["rig.r=0.5", "output.sample_rate=0", "excitation.G=2"])
    assert scene.rig.r == 0.5 and scene.rig.M == TABLE1.M
    assert scene.sample_rate == 0.0
    assert scene.excitation.G == 2.0
    assert scene.as_mapping()["rig"]["r"] == 0.5


@pytest.mark.parametrize(
    ("document", "key"),
    [
        ({"duration": 1.0, "colour": "red"}, "colour"),
        ({"duration": 1.0, "rig": {"mass": 1.0}}, "mass"),
        ({"duration": 1.0, "initial": {"q3": 0.0}}, "q3"),
        ({"duration": 1.0, "initial": {"normalized": {"u": 0.0}}}, "u"),
        ({"duration": 1.0, "excitation": {"mode": "fixed", "G": 1, "Omega": 1, "f": 2}}, "f"),
        ({"duration": 1.0, "output": {"rate": 1}}, "rate"),
        ({"duration": 1.0, "excitation": {"mode": "chirp"}}, "excitation.mode"),
        ({"duration": 1.0, "excitation": {"mode": [1]}}, "excitation.mode"),
        ({"duration": 1.0, "excitation": {"mode": "pll", "G": 0.0}}, "excitation.G"),
        ({"duration": 1.0, "excitation": {"mode": "fixed", "G": 1.0}}, "excitation.Omega"),
        ({"duration": -1.0}, "duration"),
        ({}, "duration"),
        ({"duration": "long"}, "duration"),
        ({"duration": 1.0, "rig": {"r": 1.5}}, "r must lie in [0, 1]"),
        ({"duration": 1.0, "initial": {"q1": 0.02}}, "initial"),
        ({"duration": 1.0, "output": {"sample_rate": -5}}, "output.sample_rate"),
        ({"duration": 1.0, "pll": {"K_p": 1.0}}, "pll"),
    ],
)
def test_bad_scenes_name_the_key(document, key):
    """Each is a VinesError (the CLI prints it without a traceback) naming the key."""
    with pytest.raises(VinesError, match=re.escape(key)):
        parse_scene(document)


def test_unknown_scene_name_lists_the_shipped_ones():
    with pytest.raises(SceneError, match="free_decay_fig9"):
        resolve_scene("no_such_scene")
    assert resolve_scene("free_decay_fig9.yaml") == resolve_scene("free_decay_fig9")


def test_bad_override_syntax_is_an_error(tmp_path):
    with pytest.raises(SceneError, match="KEY=VALUE"):
        load_scene("free_decay_fig9", ["duration"])
    with pytest.raises(SceneError, match="duration is not a mapping"):
        load_scene("free_decay_fig9", ["duration.x=1"])
    path = tmp_path / "s.yaml"
    path.write_text("duration: [1\n")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(path)


def test_pll_mode_validates_the_pll_section_through_the_pll_package():
    pytest.importorskip("vines_pll_node.config")
    document = {"duration": 1.0, "excitation": {"mode": "pll", "G": 1.1}, "pll": {"gain": 1}}
    with pytest.raises(VinesError, match="gain"):
        parse_scene(document)
    document["pll"] = {}
    scene = parse_scene(document)
    assert scene.pll is not None and scene.pll == PLLConfig()
