"""Peak memory of headless runs (``vines simulate``), each in a fresh interpreter.

Cases: the Fig. 9 free decay at 1 kHz samples for 100, 1000 and 5000 s, and the paper's PLL
scene with samples off driving for 2000 s (``pll.release_on_settle: false``, so the loop runs
to the scene's end). Each case runs ``run_scene`` into a temporary directory in a subprocess,
which reports its peak resident set (``ru_maxrss``) before the run and after it; "before" is
after a 1 s warm-up run of the same scene, so that it includes every module the run imports.

    .venv/bin/python -m benchmarks.memory_peak [--base REV] [--cases free_100,pll_2000]

``--base REV`` measures a git worktree of REV too (made in a temporary directory and removed
afterwards), side by side with this tree.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASES: dict[str, tuple[str, list[str]]] = {
    "free_100": ("free_decay_fig9", ["duration=100"]),
    "free_1000": ("free_decay_fig9", ["duration=1000"]),
    "free_5000": ("free_decay_fig9", ["duration=5000"]),
    "pll_2000": (
        "paper_experiment",
        ["duration=2000", "output.sample_rate=0", "pll.release_on_settle=false"],
    ),
}
CHILD = """
import json, resource, sys, tempfile, time
from vines_experiment.headless import run_scene
from vines_experiment.scene import load_scene
scene = load_scene(sys.argv[1], sys.argv[2:])
with tempfile.TemporaryDirectory() as out:  # warm-up: every module the run imports lazily
    run_scene(load_scene(sys.argv[1], [*sys.argv[2:], "duration=1"]), out)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with tempfile.TemporaryDirectory() as out:
    start = time.perf_counter()
    summary = run_scene(scene, out)
    wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
counts = summary["counts"]
print(json.dumps({"warm_MB": before / 1024, "peak_MB": peak / 1024, "wall_s": wall,
                  "simulated_s": summary["duration"], "samples": counts["samples"],
                  "impacts": counts["impact"], "control_steps": counts.get("control_steps", 0)}))
"""


def measure(tree: Path, case: str) -> dict:
    """Run one case in a fresh interpreter whose working directory is ``tree``."""
    name, overrides = CASES[case]
    done = subprocess.run(
        [sys.executable, "-c", CHILD, name, *overrides],
        cwd=tree,
        capture_output=True,
        text=True,
    )
    if done.returncode:
        last = done.stderr.strip().splitlines()[-1:] or ["?"]
        return {"error": last[0]}
    return json.loads(done.stdout)


def row(case: str, label: str, result: dict) -> str:
    if "error" in result:
        return f"| {case} | {label} | failed: {result['error']} | | | |"
    work = f"{result['samples']} samples, {result['impacts']} impacts"
    if result["control_steps"]:
        work += f", {result['control_steps']} control steps"
    return (
        f"| {case} | {label} | {result['peak_MB']:.0f} | {result['warm_MB']:.0f} "
        f"| {result['wall_s']:.1f} | {work} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", help="also measure this commit (a temporary worktree)")
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    args = parser.parse_args()
    cases = [c for c in args.cases.split(",") if c]
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        parser.error(f"unknown cases {', '.join(unknown)}; known: {', '.join(CASES)}")
    print("| case | tree | peak RSS [MB] | after a 1 s warm-up [MB] | run wall [s] | work |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="vines-base-") as scratch:
        trees = [("this tree", REPO)]
        if args.base:
            base = Path(scratch) / "base"
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-q", "--detach",
                            str(base), args.base], check=True)  # fmt: skip
            trees.insert(0, (args.base, base))
        try:
            for case in cases:
                for label, tree in trees:
                    print(row(case, label, measure(tree, case)), flush=True)
        finally:
            if args.base:
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force",
                                str(Path(scratch) / "base")], check=False)  # fmt: skip


if __name__ == "__main__":
    main()
