"""samples.csv formatted in a forked child: the same bytes as in process, and every fault of
the child (death, failure) ends the run with an error and leaves no file behind."""

from __future__ import annotations

import io
import multiprocessing
import os
import signal

import numpy as np
import pytest

from vines_experiment import headless, sample_csv
from vines_experiment.sample_csv import (
    ForkedSampleCsv,
    InlineSampleCsv,
    SampleWriterError,
    sample_lines,
)
from vines_experiment.scene import load_scene
from vines_msgs_py.params import TABLE1
from vines_msgs_py.state import Samples


def _samples(n: int, seed: int = 0) -> Samples:
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 100.0, n))
    return Samples(t, *(rng.normal(scale=10.0 ** rng.integers(-9, 2), size=n) for _ in range(5)))


def _write_forked(path, blocks) -> ForkedSampleCsv:
    with open(path, "w", encoding="utf-8") as stream:
        stream.write("header\n")  # buffered before the fork: must appear once
        writer = ForkedSampleCsv(stream, TABLE1)
        for block in blocks:
            writer.write(block)
        writer.close()
    return writer


def test_forked_rows_are_the_inline_rows(tmp_path):
    blocks = [_samples(n, seed) for seed, n in enumerate((1, 1023, 1024, 1025, 3000))]
    _write_forked(tmp_path / "forked.csv", blocks)
    inline = io.StringIO()
    inline.write("header\n")
    writer = InlineSampleCsv(inline, TABLE1)
    for block in blocks:
        writer.write(block)
    expected = "header\n" + "".join("".join(sample_lines(TABLE1, b)) for b in blocks)
    assert inline.getvalue() == expected
    assert (tmp_path / "forked.csv").read_text() == expected


def test_a_child_that_dies_makes_close_raise(tmp_path):
    with open(tmp_path / "s.csv", "w", encoding="utf-8") as stream:
        writer = ForkedSampleCsv(stream, TABLE1)
        writer.write(_samples(10))
        os.kill(writer._process.pid, signal.SIGKILL)
        writer._process.join(5.0)
        with pytest.raises(SampleWriterError, match=r"died \(signal 9\).*incomplete"):
            for _ in range(50):  # a write may still fit the pipe's buffer; close cannot
                writer.write(_samples(2000))
            writer.close()


def test_a_child_that_fails_reports_why(tmp_path, monkeypatch):
    def broken(rig, samples):
        raise OSError("disk full")

    monkeypatch.setattr(sample_csv, "sample_lines", broken)  # the forked child inherits it
    with open(tmp_path / "s.csv", "w", encoding="utf-8") as stream:
        writer = ForkedSampleCsv(stream, TABLE1)
        writer.write(_samples(10))
        with pytest.raises(SampleWriterError, match="OSError: disk full"):
            writer.close()


def test_abort_stops_the_child(tmp_path):
    with open(tmp_path / "s.csv", "w", encoding="utf-8") as stream:
        writer = ForkedSampleCsv(stream, TABLE1)
        writer.abort()
    assert writer._process.exitcode is not None  # reaped, not left running


def _single_threaded(monkeypatch) -> None:
    """Threads another test left running would keep the writer in process: pretend none."""
    monkeypatch.setattr(sample_csv.threading, "active_count", lambda: 1)


def test_the_fork_is_used_only_where_it_is_safe_and_pays(tmp_path, monkeypatch):
    _single_threaded(monkeypatch)
    stream = io.StringIO()
    assert isinstance(sample_csv.sample_csv(stream, TABLE1, 100), InlineSampleCsv)
    with open(tmp_path / "s.csv", "w", encoding="utf-8") as file:
        forked = sample_csv.sample_csv(file, TABLE1, 10**6)
        assert isinstance(forked, ForkedSampleCsv) == ((os.cpu_count() or 1) > 1)
        forked.abort()
    monkeypatch.setattr(sample_csv.threading, "active_count", lambda: 2)
    assert isinstance(sample_csv.sample_csv(stream, TABLE1, 10**6), InlineSampleCsv)
    monkeypatch.setattr(sample_csv.threading, "active_count", lambda: 1)
    monkeypatch.setattr(multiprocessing.current_process(), "_config", {"daemon": True})
    assert isinstance(sample_csv.sample_csv(stream, TABLE1, 10**6), InlineSampleCsv)


def test_a_failed_forked_run_leaves_no_files(tmp_path, monkeypatch):
    """The default scene (34,211 samples) takes the forked writer; when the child fails the
    run raises and removes its partial files, as for any failure."""

    def broken(rig, samples):
        raise ValueError("cannot format")

    monkeypatch.setattr(sample_csv, "sample_lines", broken)
    _single_threaded(monkeypatch)
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one CPU: samples are formatted in process")
    scene = load_scene("paper_experiment")
    assert headless.scene_sample_count(scene) >= sample_csv.FORK_MIN_SAMPLES
    out = tmp_path / "run"
    with pytest.raises(SampleWriterError, match="cannot format"):
        headless.run_scene(scene, out)
    assert list(out.iterdir()) == []
