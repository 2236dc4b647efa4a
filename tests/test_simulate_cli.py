"""`vines simulate`: output files, round-trip precision, errors and --list."""

import csv
import io
import json

import numpy as np
import pytest

from vines_cli.main import main
from vines_experiment.headless import sample_times, terminal_progress, write_samples_csv
from vines_experiment.scene import load_scene
from vines_msgs_py.params import TABLE1
from vines_msgs_py.state import Samples
from vines_rig_sim.plant import ImpactPlant


def read_csv(path):
    with open(path) as handle:
        return list(csv.DictReader(handle))


def test_simulate_writes_files_that_round_trip_the_plant_exactly(tmp_path, capsys):
    out = tmp_path / "run"
    overrides = ["duration=0.7", "output.sample_rate=500"]
    argv = ["simulate", "fixed_G1.1", "--out", str(out)]
    assert main(argv + [arg for o in overrides for arg in ("--set", o)]) == 0
    assert "impacts" in capsys.readouterr().out
    # independent expectation: the same plant run directly, in one call
    scene = load_scene("fixed_G1.1", overrides)
    plant = ImpactPlant(scene.rig, scene.initial_state)
    for segment in scene.excitation_segments():
        plant.add_segment(segment)
    times = sample_times(0.0, 0.7, 500.0)
    direct = plant.advance_to(0.7, times)
    events = plant.pop_events()
    rows = read_csv(out / "samples.csv")
    assert len(rows) == len(times) == 351
    written = {c: np.array([float(r[c]) for r in rows]) for c in rows[0]}
    np.testing.assert_array_equal(written["t"], times)
    for column, scale in (("q1", 1e-17), ("q1_dot", 1e-15), ("q2", 1e-17), ("e", 1e-19)):
        np.testing.assert_allclose(written[column], getattr(direct, column), rtol=0, atol=scale)
    v, w, vp, wp = scene.rig.to_normalized_state(
        written["q1"], written["q1_dot"], written["q2"], written["q2_dot"]
    )
    for column, expected in zip(("v", "w", "v_prime", "w_prime"), (v, w, vp, wp), strict=True):
        np.testing.assert_array_equal(written[column], expected)
    impacts = read_csv(out / "impacts.csv")
    expected_impacts = [e for e in events if e.type == "impact"]
    assert len(impacts) == len(expected_impacts) > 0
    for row, event in zip(impacts, expected_impacts, strict=True):
        assert float(row["t"]) == event.t and int(row["wall"]) == event.wall
        assert float(row["q2_dot"]) == event.state.q2_dot
    kinds = [r["type"] for r in read_csv(out / "events.csv")]
    assert kinds == [e.type for e in events]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["counts"]["impact"] == len(impacts)
    assert summary["counts"]["samples"] == len(rows)
    assert summary["final_state"]["q1"] == plant.state.q1
    assert summary["wall_time_s"] > 0


def test_csv_writers_round_trip_float64_exactly(tmp_path):
    rng = np.random.default_rng(1)
    values = [rng.standard_normal(50) * 10.0 ** rng.integers(-300, 300, 50) for _ in range(6)]
    samples = Samples(*values)
    write_samples_csv(tmp_path / "s.csv", TABLE1, samples)
    rows = read_csv(tmp_path / "s.csv")
    for column, expected in zip(("t", "q1", "q1_dot", "q2", "q2_dot", "e"), values, strict=True):
        np.testing.assert_array_equal([float(r[column]) for r in rows], expected)


def test_unknown_key_is_exit_2_naming_the_key(tmp_path, capsys):
    code = main(["simulate", "free_decay_fig9", "--out", str(tmp_path), "--set", "rig.mass=2"])
    assert code == 2
    err = capsys.readouterr().err
    assert "mass" in err and "Traceback" not in err


def test_missing_scene_is_a_clear_error(tmp_path, capsys):
    assert main(["simulate", "nope", "--out", str(tmp_path)]) == 2
    assert "free_decay_fig9" in capsys.readouterr().err


def test_list_shows_shipped_scenes_with_descriptions(capsys):
    assert main(["simulate", "--list"]) == 0
    out = capsys.readouterr().out
    line = next(line for line in out.splitlines() if line.startswith("free_decay_fig9"))
    assert load_scene("free_decay_fig9").description in line


def test_no_samples_requested_writes_an_empty_table(tmp_path):
    argv = ["simulate", "free_decay_fig9", "--out", str(tmp_path), "--set", "output.sample_rate=0"]
    assert main(argv) == 0
    assert read_csv(tmp_path / "samples.csv") == []
    assert json.loads((tmp_path / "summary.json").read_text())["counts"]["impact"] > 0


@pytest.mark.parametrize(
    "name", ["stress_zeno_r0.3", "stress_elastic_undamped", "stress_plastic_r0", "stress_grazing"]
)
def test_stress_scenes_run(tmp_path, name):
    assert main(["simulate", name, "--out", str(tmp_path), "--set", "duration=2"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["counts"]["impact"] > 10
    if name == "stress_elastic_undamped":
        energy = summary["energy"]
        assert energy["final"] == pytest.approx(energy["initial"], rel=1e-12)
    elif name == "stress_grazing":  # first contact at ~1e-6 of the typical impact speed
        first = read_csv(tmp_path / "impacts.csv")[0]
        assert 0 < abs(float(first["rel_vel_before"])) < 1e-5
    else:
        assert summary["counts"]["stick"] > 0 and summary["counts"]["separation"] > 0


def test_progress_is_shown_only_on_a_tty():
    class Stream(io.StringIO):
        def __init__(self, tty):
            super().__init__()
            self.tty = tty

        def isatty(self):
            return self.tty

    assert terminal_progress(Stream(False)) is None
    stream = Stream(True)
    show = terminal_progress(stream)
    show(2.5, 5.0)
    show(5.0, 5.0)
    assert " 50.0%" in stream.getvalue() and stream.getvalue().endswith("100.0% of 5 s\n")


def test_unusable_output_directory_and_unreadable_scene_are_clear_errors(tmp_path, capsys):
    not_a_directory = tmp_path / "file"
    not_a_directory.write_text("")
    assert main(["simulate", "free_decay_fig9", "--out", str(not_a_directory)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
    binary = tmp_path / "scene.yaml"
    binary.write_bytes(b"\xff\xfe\x00")
    assert main(["simulate", str(binary), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "cannot read scene" in err and "Traceback" not in err


# --- the output directory: no mixing with earlier outputs, nothing left of a failed run ---
def _files(directory):
    return sorted(p.name for p in directory.iterdir())


def test_rerun_into_earlier_outputs_is_refused_without_force(tmp_path, capsys):
    argv = ["simulate", "free_decay_fig9", "--out", str(tmp_path), "--set", "duration=1"]
    assert main(argv) == 0
    before = {name: (tmp_path / name).read_bytes() for name in _files(tmp_path)}
    capsys.readouterr()
    assert main([*argv, "--set", "rig.r=0.5"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "--force" in err
    assert all(name in err for name in ("samples.csv", "impacts.csv", "summary.json"))
    assert {name: (tmp_path / name).read_bytes() for name in _files(tmp_path)} == before


def test_force_replaces_every_earlier_output(tmp_path):
    pll = ["simulate", "paper_experiment", "--out", str(tmp_path), "--set", "duration=0.5"]
    assert main(pll) == 0 and (tmp_path / "pll.csv").exists()
    free = ["simulate", "free_decay_fig9", "--out", str(tmp_path), "--set", "duration=1"]
    assert main([*free, "--force"]) == 0
    assert _files(tmp_path) == ["events.csv", "impacts.csv", "samples.csv", "summary.json"]
    assert json.loads((tmp_path / "summary.json").read_text())["mode"] == "free"


def test_a_failed_run_leaves_no_files(tmp_path, monkeypatch, capsys):
    """Neither half-written files nor, with --force, the earlier outputs it was to replace."""
    from vines_experiment import limits

    argv = ["simulate", "free_decay_fig9", "--out", str(tmp_path)]
    assert main(argv) == 0
    monkeypatch.setattr(limits, "MAX_EVENTS_PER_RUN", 10)  # the decay has many more impacts
    assert main(argv) == 2  # refused: earlier outputs, they stay
    assert "summary.json" in _files(tmp_path)
    assert main([*argv, "--force"]) == 2
    assert "MAX_EVENTS_PER_RUN" in capsys.readouterr().err
    assert _files(tmp_path) == []


def test_partial_files_of_a_killed_run_are_not_outputs_and_are_replaced(tmp_path):
    (tmp_path / "samples.csv.partial").write_text("t,q1\n0.0,")
    (tmp_path / "pll.csv.partial").write_text("t")
    assert main(["simulate", "free_decay_fig9", "--out", str(tmp_path)]) == 0
    assert _files(tmp_path) == ["events.csv", "impacts.csv", "samples.csv", "summary.json"]
    assert read_csv(tmp_path / "samples.csv")[0]["t"] == "0"


def test_huge_sample_rate_is_a_one_line_error_not_an_array_error(tmp_path, capsys):
    argv = ["simulate", "free_decay_fig9", "--out", str(tmp_path / "out")]
    assert main([*argv, "--set", "output.sample_rate=1e9"]) == 2  # 5e9 samples
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "sample_rate" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
