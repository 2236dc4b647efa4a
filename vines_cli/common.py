"""The one configuration channel of every command that needs a rig: a scene (file, ROS params
file or shipped name) and ``--set key=value`` overrides."""

from __future__ import annotations

import argparse

from vines_experiment.scene import DEFAULT_SCENE, Scene, load_scene

SCENE_HELP = "scene file, ROS params file or shipped scene name (default: {})"


def add_scene_arguments(parser: argparse.ArgumentParser, positional: bool = False) -> None:
    """``SCENE`` (positional) or ``--scene SCENE``, and ``--set KEY=VALUE`` (repeatable)."""
    if positional:
        parser.add_argument(
            "scene", nargs="?", default=DEFAULT_SCENE, help=SCENE_HELP.format(DEFAULT_SCENE)
        )
    else:
        parser.add_argument(
            "--scene", default=DEFAULT_SCENE, metavar="SCENE", help=SCENE_HELP.format(DEFAULT_SCENE)
        )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key, e.g. --set rig.r=0.5 --set pll.K_p=0.2",
    )


def scene_from_args(args: argparse.Namespace) -> Scene:
    return load_scene(args.scene, args.set)
