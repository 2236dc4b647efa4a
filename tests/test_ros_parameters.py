"""Node parameters come from the one schema: scene keys and node settings, validated once;
unknown names are errors, an integer is accepted for a double, ``--help`` lists them."""

from __future__ import annotations

import subprocess
import sys

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from vines_experiment.scene import load_scene
from vines_msgs_py import topics
from vines_msgs_py.errors import VinesError
from vines_ros.node_settings import NodeSettingsError
from vines_ros.plant_node import PlantNode
from vines_ros.pll_node import PLLNode
from vines_ros.qos import qos

pytestmark = [pytest.mark.ros]


def test_a_rig_parameter_changes_the_rig_the_plant_simulates(ros):
    received = []
    listener = ros.add(Node("listener", context=ros.context))
    listener.create_subscription(
        topics.DESCRIPTION.msg_class(),
        topics.DESCRIPTION.name,
        lambda msg: received.append(topics.decode_description(msg)),
        qos(topics.DESCRIPTION),
    )
    overrides = [Parameter("rig.m", value=0.05), Parameter("startup_timeout", value=30)]
    plant = ros.add(PlantNode(overrides, context=ros.context))
    assert plant.scene.rig.m == 0.05 and plant.settings.startup_timeout == 30.0
    assert ros.spin_until(lambda: received, 10.0)
    assert received[0]["rig"]["m"] == 0.05  # visible in /vines/rig/description
    assert received[0]["rig"]["M"] == load_scene("paper_experiment").rig.M
    # every other setting is declared, typed by its validated value and documented
    assert plant.get_parameter("rig.k").value == load_scene("paper_experiment").rig.k
    assert plant.describe_parameter("rig.b").description.endswith("[m]")


def test_pll_parameters_reach_the_pll(ros):
    pll = ros.add(PLLNode([Parameter("pll.K_p", value=0.2)], context=ros.context))
    assert pll.pll.config.K_p == 0.2
    assert pll.get_parameter("pll.K_I").value == load_scene("paper_experiment").pll.K_I


@pytest.mark.parametrize(
    ("name", "value", "fragment"),
    [
        ("typo", 1, "unknown parameter(s) typo"),
        ("rig.mass", 1.0, "unknown parameter(s) rig.mass"),
        ("rig.m", -1.0, r"m must lie in \["),
        ("mode", "fast", "mode must be one of"),
        ("watchdog_timeout", float("nan"), "watchdog_timeout must be finite"),
        ("pll.K_p", "high", "pll.K_p must be a number"),
    ],
)
def test_a_bad_parameter_is_one_clear_error(ros, name, value, fragment):
    with pytest.raises(VinesError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        PlantNode([Parameter(name, value=value)], context=ros.context)


def test_the_validated_scene_alone_is_a_complete_parameter_set(ros):
    """What ``vines run`` passes: scene:="" and every setting of the validated scene."""
    scene = load_scene("paper_experiment", ["rig.r=0.5", "duration=3"])
    overrides = [Parameter("scene", value="")]
    overrides += [Parameter(k, value=v) for k, v in scene.settings().items()]
    plant = ros.add(PlantNode(overrides, context=ros.context))
    assert plant.scene.rig == scene.rig and plant.scene.initial_state == scene.initial_state
    assert plant.scene.pll == scene.pll and plant.scene.duration == 3.0


def _node_process(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vines_ros.plant_node", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_node_process_help_and_errors():
    shown = _node_process("--help")
    assert shown.returncode == 0 and "rig.m" in shown.stdout and "pll.K_p" in shown.stdout
    for args, fragment in [
        (("--ros-args", "-p", "typo:=1"), "unknown parameter(s) typo"),
        (("--frobnicate",), "unexpected arguments"),
        (("--ros-args", "-p", "rig.m"), "bad --ros-args"),
    ]:
        done = _node_process(*args)
        assert done.returncode == 2, done.stderr
        assert fragment in done.stderr and "Traceback" not in done.stderr


def test_node_settings_errors_name_the_setting():
    from vines_ros.node_settings import PlantSettings

    with pytest.raises(NodeSettingsError, match="tick_period"):
        PlantSettings(tick_period=0.0)
