"""The nodes' console scripts: a Ctrl-C while the node's modules load is one line and exit
code 130, also when the import turns the interrupt into another error (as rclpy's C
extension loader does); any other import error is raised as it is."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from vines_ros import node_entry

SCRIPTS = Path(sys.executable).parent


@pytest.mark.parametrize("name", ["vines-plant", "vines-pll", "vines-analyzer"])
def test_the_console_script_runs_the_nodes_main(name):
    path = SCRIPTS / name
    if not path.exists():
        pytest.skip(f"{name} is not installed beside {sys.executable}")
    done = subprocess.run([str(path), "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and done.stdout.strip()


def _module(tmp_path, monkeypatch, name: str, body: str) -> str:
    (tmp_path / f"{name}.py").write_text(body)
    monkeypatch.syspath_prepend(str(tmp_path))
    return name


INTERRUPTED = "import os, signal\nos.kill(os.getpid(), signal.SIGINT)\n"


def test_a_ctrl_c_during_the_import_is_one_line(tmp_path, monkeypatch, capsys):
    module = _module(tmp_path, monkeypatch, "interrupted_node", INTERRUPTED)
    assert node_entry._start(module, "vines-test") == 130
    assert capsys.readouterr().err == "vines-test: interrupted while starting\n"


def test_an_interrupt_turned_into_an_import_error_is_still_one_line(tmp_path, monkeypatch, capsys):
    body = "try:\n    " + INTERRUPTED.replace("\n", "\n    ") + "pass\n"
    body += "except KeyboardInterrupt:\n    raise ImportError('library missing?') from None\n"
    module = _module(tmp_path, monkeypatch, "converted_node", body)
    assert node_entry._start(module, "vines-test") == 130
    assert capsys.readouterr().err == "vines-test: interrupted while starting\n"


def test_other_import_errors_are_not_hidden(tmp_path, monkeypatch):
    module = _module(tmp_path, monkeypatch, "broken_node", "raise ImportError('no such lib')\n")
    with pytest.raises(ImportError, match="no such lib"):
        node_entry._start(module, "vines-test")


def test_the_sigint_handler_is_restored(tmp_path, monkeypatch):
    import signal

    before = signal.getsignal(signal.SIGINT)
    module = _module(tmp_path, monkeypatch, "plain_node", "def main():\n    return 7\n")
    assert node_entry._start(module, "vines-test") == 7
    assert signal.getsignal(signal.SIGINT) is before
