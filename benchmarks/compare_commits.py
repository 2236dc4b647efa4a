"""The default experiment headless, this tree against another commit, side by side.

A git worktree of ``--base`` is made in a temporary directory; each round runs the scene in a
fresh interpreter of this venv once in each tree (interleaved), with and without 1 kHz
samples, and reports the medians, their ratio and whether impacts and the release instant
agree exactly (same machine: they must).

    .venv/bin/python -m benchmarks.compare_commits --base 9293b1c [--rounds 5] [--instructions]

Wall time on a shared machine is noisy (±10 % between rounds here); ``--instructions`` also
counts the instructions of one scene with valgrind's callgrind (the scene run three times
minus once, halved: imports cancel), which repeats exactly whatever else the machine does.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CHILD = """
import json, time
try:  # the layered packages
    from vines_experiment.closed_loop import run_scene_loop
    from vines_experiment.scene import load_scene
except ImportError:  # before the redesign
    from vines_pll_node.loop import run_scene_loop
    from vines_rig_sim.scene import load_scene
out = {}
for rate in ("0", "1000"):
    scene = load_scene("paper_experiment", ["output.sample_rate=" + rate])
    run_scene_loop(scene)  # warm-up
    times = []
    for _ in range(5):
        start = time.perf_counter()
        result = run_scene_loop(scene)
        times.append(time.perf_counter() - start)
    impacts = sum(e.type == "impact" for e in result.plant_events)
    out[rate] = [sorted(times)[2], impacts, result.event("release").t]
print(json.dumps(out))
"""


def run_in(tree: Path) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", CHILD], cwd=tree, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout)


INSTRUCTIONS_CHILD = (
    CHILD.split("out = {}")[0]
    + """
import sys
scene = load_scene("paper_experiment", ["output.sample_rate=0"])
for _ in range(int(sys.argv[1])):
    run_scene_loop(scene)
"""
)


def instructions_per_scene(tree: Path) -> int:
    """Instructions of one headless default scene (no samples), by callgrind."""
    counts = []
    for repeats in (1, 3):
        done = subprocess.run(
            ["valgrind", "--tool=callgrind", "--trace-children=yes",
             "--callgrind-out-file=/dev/null", sys.executable, "-c", INSTRUCTIONS_CHILD,
             str(repeats)],
            cwd=tree, capture_output=True, text=True, check=True,
        )  # fmt: skip
        refs = [line for line in done.stderr.splitlines() if "I   refs:" in line]
        counts.append(int(refs[-1].split(":")[-1].replace(",", "")))
    return (counts[1] - counts[0]) // 2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", required=True, help="the commit to compare with")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--instructions", action="store_true", help="callgrind counts too")
    args = parser.parse_args()
    counts: dict[str, int] = {}
    with tempfile.TemporaryDirectory(prefix="vines-base-") as scratch:
        base = Path(scratch) / "base"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-q", "--detach", str(base),
                        args.base], check=True)  # fmt: skip
        try:
            runs: dict[str, list[dict]] = {"base": [], "this": []}
            for _ in range(args.rounds):
                runs["base"].append(run_in(base))
                runs["this"].append(run_in(REPO))
            if args.instructions:
                counts = {
                    "base": instructions_per_scene(base),
                    "this": instructions_per_scene(REPO),
                }
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(base)],
                           check=False)  # fmt: skip
    print(f"| samples | {args.base} [s] | this tree [s] | ratio | impacts | release [s] |")
    print("|---|---|---|---|---|---|")
    for rate in ("0", "1000"):
        old = statistics.median(r[rate][0] for r in runs["base"])
        new = statistics.median(r[rate][0] for r in runs["this"])
        same = runs["base"][0][rate][1:] == runs["this"][0][rate][1:]
        impacts, release = runs["this"][0][rate][1:]
        label = "none" if rate == "0" else "1 kHz"
        print(
            f"| {label} | {old:.4f} | {new:.4f} | {new / old:.3f} | {impacts} | {release!r}"
            f" ({'identical' if same else 'DIFFERENT'} to base) |"
        )

    if counts:
        ratio = counts["this"] / counts["base"]
        print(
            f"\ninstructions per scene (callgrind): {args.base} {counts['base']:,}, "
            f"this tree {counts['this']:,}, ratio {ratio:.4f}"
        )


if __name__ == "__main__":
    main()
