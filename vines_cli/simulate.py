"""``vines simulate``: run a scene headless (no ROS) and write its CSV files and summary."""

from __future__ import annotations

import argparse
import sys

from vines_cli.common import add_scene_arguments


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="run a scene headless (no ROS): impacts.csv, events.csv, samples.csv, summary.json",
        description=(
            "Run a scene file, or a shipped scene named instead of a path, with the exact "
            "event-driven plant (and the PLL for excitation mode pll)."
        ),
    )
    add_scene_arguments(parser, positional=True)
    parser.add_argument("--out", metavar="DIR", help="output directory (default: out/<scene>)")
    parser.add_argument(
        "--force", action="store_true", help="replace earlier outputs in the output directory"
    )
    parser.add_argument("--list", action="store_true", help="list the shipped scenes and exit")
    parser.set_defaults(func=simulate_command)


def simulate_command(args: argparse.Namespace) -> int:
    from pathlib import Path

    from vines_cli.common import writable_output_path
    from vines_experiment.scene import load_scene, shipped_scenes

    if args.list:  # the scene module only: no plant, PLL or runner
        scenes = shipped_scenes()
        width = max((len(name) for name in scenes), default=0)
        for name, description in scenes.items():
            print(f"{name:<{width}}  {description}")
        return 0
    from vines_experiment.headless import run_scene, terminal_progress

    scene = load_scene(args.scene, args.set)
    out_dir = writable_output_path(
        Path("out") / scene.name if args.out is None else args.out, "--out"
    )
    summary = run_scene(scene, out_dir, terminal_progress(sys.stderr), force=args.force)
    counts = summary.get("counts", {})
    rtf = summary.get("real_time_factor")
    print(
        f"{scene.name}: {summary.get('duration', scene.duration):g} s simulated in "
        f"{summary['wall_time_s']:.3f} s" + (f" ({rtf:.0f}x real time)" if rtf else "") + "; "
        f"{counts.get('impact', 0)} impacts, {counts.get('samples', 0)} samples -> {out_dir}"
    )
    return 0
