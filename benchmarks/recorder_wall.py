"""Wall times of whole `vines` commands measured from outside (start-up included), for this
tree and optionally another checkout side by side, cases and trees interleaved per round
(results: docs/benchmarks.md, "Recorded run and replay").

    .venv/bin/python -m benchmarks.recorder_wall [--base /tmp/vines-rec-base] [--repeat 5]

Each tree runs ``python -m vines_cli ...`` from its own directory with this interpreter (so
a ``git worktree`` of another commit runs its own code, children of ``--processes``
included). Cases: ``run``, ``run --record``, ``run --processes --record``, ``run
--processes``, ``simulate`` (the headless run of the same default scene, 34.2 s simulated)
and ``backbone bags/default_experiment --json`` (each tree's own sample bag). Run it with
``env -u PYTHONDONTWRITEBYTECODE`` where that variable is set: an installed package keeps its
bytecode caches, and without them every start compiles the imported sources again.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIMULATED_S = 34.21


def cases(out: Path, tree: Path) -> dict[str, list[str]]:
    """The commands; ``backbone`` reads each tree's own sample bag (its own bag layout)."""
    return {
        "run": ["run"],
        "run --record": ["run", "--record", str(out / "bag")],
        "run --processes --record": ["run", "--processes", "--record", str(out / "bag")],
        "run --processes": ["run", "--processes"],
        "simulate": ["simulate", "--out", str(out / "sim")],
        "backbone --json": ["backbone", str(tree / "bags" / "default_experiment"), "--json"],
    }


def timed(tree: Path, args: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "vines_cli", *args],
        cwd=tree,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
        check=False,
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{tree}: vines {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", type=Path, help="another checkout to compare with")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--only", nargs="*", help="case names (default: all)")
    args = parser.parse_args()
    trees = {"this tree": Path(__file__).resolve().parent.parent}
    if args.base is not None:
        trees = {"base": args.base.resolve(), **trees}
    walls: dict[tuple[str, str], list[float]] = {}
    pyc = "not written" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "written and reused"
    print(f"bytecode caches (.pyc): {pyc}", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        names = list(cases(out, Path())) if not args.only else args.only
        for tree in trees.values():  # a first start of each tree writes its .pyc files
            timed(tree, ["--help"])
        for round_ in range(args.repeat):
            for name in names:
                for label, tree in trees.items():
                    for leftover in ("bag", "sim"):
                        shutil.rmtree(out / leftover, ignore_errors=True)
                    wall = timed(tree, cases(out, tree)[name])
                    walls.setdefault((name, label), []).append(wall)
            print(f"round {round_ + 1}/{args.repeat} done", file=sys.stderr)
    print(f"| case | {' | '.join(trees)} |")
    print(f"|---|{'---|' * len(trees)}")
    for name in names:
        cells = []
        for label in trees:
            values = walls[(name, label)]
            median = statistics.median(values)
            rtf = "" if name.startswith("backbone") else f" ({SIMULATED_S / median:.1f}x)"
            cells.append(f"{median:.2f} s{rtf} [{min(values):.2f}-{max(values):.2f}]")
        print(f"| {name} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
