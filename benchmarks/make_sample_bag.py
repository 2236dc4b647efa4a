"""Regenerate the sample bag ``bags/default_experiment`` and its live analysis.

    .venv/bin/python -m benchmarks.make_sample_bag [--out bags/default_experiment]

Runs the default experiment (``vines run``: the paper's scene, Table 1 rig, PLL at G = 1.1
from the Fig. 9 state, lock, release at a zero crossing, free decay) in lock-step with
``--record``, shortened to keep the bag small: 3 s of decay after the release and samples
at 500 Hz. The analyzer node's live backbone analysis of that run is stored next to the bag
as ``<out>.live.json``; the tests check that replaying the bag gives the same points. The
new bag must pass ``vines bag check`` (it is checked before the live analysis is written).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "bags" / "default_experiment"
SHORTENED = ("end.decay_duration=3.0", "output.sample_rate=500")


def record_sample(out: Path) -> dict:
    """``vines run --record out`` (replacing ``out``); returns the run's JSON summary."""
    shutil.rmtree(out, ignore_errors=True)
    command = [sys.executable, "-m", "vines_cli", "run", "--mode", "lockstep", "--json"]
    command += ["--record", str(out)]
    for override in SHORTENED:
        command += ["--set", override]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"vines run failed ({proc.returncode}):\n{proc.stderr}")
    return json.loads(proc.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="bag directory to write")
    args = parser.parse_args()
    from vines_ros.bagcheck import check_bag

    analyzer = record_sample(args.out)["analyzer"]
    if analyzer["gaps"]:
        raise SystemExit(f"the recording lost messages: {analyzer['gaps']}")
    check = check_bag(args.out)
    if not check.intact:
        raise SystemExit(f"the new bag is damaged: {'; '.join(check.problems)}")
    live = args.out.with_name(args.out.name + ".live.json")
    live.write_text(json.dumps(analyzer["backbone"], indent=1, allow_nan=False) + "\n")
    size = sum(p.stat().st_size for p in args.out.iterdir())
    print(f"wrote {args.out} ({size / 1e6:.2f} MB) and {live}")


if __name__ == "__main__":
    main()
