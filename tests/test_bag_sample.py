"""The shipped sample bag: its replay gives the points of the live analysis of the same run,
and ``--plot`` draws the paper's views from it (bags/, benchmarks/make_sample_bag.py).

After a change of the extraction, regenerate the bag and its live analysis with
``.venv/bin/python -m benchmarks.make_sample_bag``."""

from __future__ import annotations

import json
from pathlib import Path

from numeric import assert_close_tree

from vines_cli.main import main

BAGS = Path(__file__).resolve().parents[1] / "bags"
SAMPLE = BAGS / "default_experiment"
LIVE = BAGS / "default_experiment.live.json"


def test_replay_equals_the_live_analysis_of_the_recorded_run(capsys):
    assert main(["backbone", str(SAMPLE), "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    live = json.loads(LIVE.read_text())
    # the fixture was made on another machine: compared within the cross-machine tolerance
    assert_close_tree(replay["points"], live["points"])
    for key in ("release_time", "C2_at_release", "sigma_residual_median", "D_NES_measured"):
        assert_close_tree(replay[key], live[key], key)
    assert any(p["regime"] == "active" for p in replay["points"])


def test_the_bare_mcap_file_replays_like_the_bag_directory(capsys):
    assert main(["backbone", str(SAMPLE / "default_experiment_0.mcap"), "--json"]) == 0
    bare = json.loads(capsys.readouterr().out)
    assert_close_tree(bare["points"], json.loads(LIVE.read_text())["points"])


def test_sample_bag_is_intact_small_and_self_describing(capsys):
    from vines_ros.bag import read_run

    assert main(["bag", "check", str(SAMPLE)]) == 0
    assert "intact" in capsys.readouterr().out
    assert sum(p.stat().st_size for p in SAMPLE.iterdir()) < 5e6
    run = read_run(SAMPLE)
    assert {"plant", "pll"} <= set(run.description["nodes"])
    assert run.description["scene"]["excitation"] == {"mode": "pll", "G": 1.1}
    assert run.rig().as_dict() == run.description["rig"]


def test_plots_of_the_sample_bag(tmp_path, capsys):
    assert main(["backbone", str(SAMPLE), "--plot", str(tmp_path)]) == 0
    written = sorted(p.name for p in tmp_path.glob("*.png"))
    assert [name[:5] for name in written] == ["fig09", "fig10", "fig12", "fig15", "fig16"]
    assert all((tmp_path / name).stat().st_size > 10_000 for name in written)
    assert "wrote" in capsys.readouterr().out
