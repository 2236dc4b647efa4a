"""``vines`` command line: assembles the subcommands each package registers.

Each entry names a module with ``add_parser(subparsers)``; the parser it adds sets
``func(args) -> int``. Modules keep heavy imports (rclpy, matplotlib) inside ``func`` so
that ``vines --help`` and the headless commands start fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from vines_msgs_py.errors import VinesError

SUBCOMMAND_MODULES = (
    "vines_cli.theory",  # theory, design
    "vines_cli.simulate",  # simulate
    "vines_cli.backbone_steps",  # backbone-steps
    "vines_cli.run",  # run
    "vines_cli.backbone",  # backbone, bag
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vines",
        description="Virtual LO-VI NES rig: theory, design, simulation, ROS 2 runs, analysis.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module_name in SUBCOMMAND_MODULES:
        importlib.import_module(module_name).add_parser(subparsers)
    return parser


def _format_warning(message, category, filename, lineno, line=None) -> str:
    return f"vines: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous_format = warnings.formatwarning
    warnings.formatwarning = _format_warning  # one "vines: warning: ..." line, restored below
    try:
        return int(args.func(args) or 0)
    except VinesError as exc:
        print(f"vines {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"vines {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    finally:
        warnings.formatwarning = previous_format


if __name__ == "__main__":
    sys.exit(main())
