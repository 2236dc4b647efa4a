"""samples.csv (and ground_truth.csv) rows, formatted in this process or in a forked one.

Formatting 17 significant digits of ten columns is ~0.45 µs per number in CPython: for the
default scene's 34,211 samples about 0.15-0.2 s, 40 % of a headless run with its samples.
On a machine with a second core a run with many samples hands its sample blocks to a forked
child that formats and writes the file while the closed loop goes on (the same
:func:`sample_lines`, so the same bytes; docs/benchmarks.md, "Headless run with its
samples"). The child is only used where a fork is safe and cheap: a single-threaded process
that is not a daemonic worker (a sweep's pool) and a file of at least
:data:`FORK_MIN_SAMPLES` rows. Faults end the run loudly: a child that dies or fails makes
:meth:`ForkedSampleCsv.close` raise, and the run's files are discarded as for any failure.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterable
from typing import TextIO

import numpy as np

from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import RigParameters
from vines_msgs_py.state import Samples

SAMPLE_COLUMNS = ("t", "q1", "q1_dot", "q2", "q2_dot", "v", "w", "v_prime", "w_prime", "e")
FLOAT_FORMAT = "%.17g"
SAMPLE_LINE = ",".join([FLOAT_FORMAT] * len(SAMPLE_COLUMNS)) + "\n"
SAMPLE_BLOCK = 1024
"""Samples formatted at a time (and buffered at most, from the closed loop's short steps)."""
FORK_MIN_SAMPLES = 20_000
"""A file of fewer rows is formatted in this process (a fork costs ~10 ms)."""
CLOSE_TIMEOUT_S = 60.0
"""How long :meth:`ForkedSampleCsv.close` waits for the child to finish the file."""
_STATE_FIELDS = ("t", "q1", "q1_dot", "q2", "q2_dot", "e")


class SampleWriterError(VinesError, RuntimeError):
    """The process formatting a samples file died or failed: the file is incomplete."""


def sample_lines(rig: RigParameters, samples: Samples) -> Iterable[str]:
    """samples.csv rows: SI state, normalized v, w, v', w' (Eqs. 4-6, d/dtau), base
    displacement e; in blocks of at most SAMPLE_BLOCK rows."""
    for start in range(0, len(samples), SAMPLE_BLOCK):
        part = slice(start, start + SAMPLE_BLOCK)
        q1, q1_dot, q2, q2_dot = (samples.q1[part], samples.q1_dot[part], samples.q2[part],
                                  samples.q2_dot[part])  # fmt: skip
        v, w, v_prime, w_prime = rig.to_normalized_state(q1, q1_dot, q2, q2_dot)
        table = np.column_stack(
            (samples.t[part], q1, q1_dot, q2, q2_dot, v, w, v_prime, w_prime, samples.e[part])
        )
        yield "".join([SAMPLE_LINE % tuple(row) for row in table.tolist()])


class InlineSampleCsv:
    """Formats and writes the rows in this process."""

    def __init__(self, stream: TextIO, rig: RigParameters) -> None:
        self.stream, self.rig = stream, rig

    def write(self, samples: Samples) -> None:
        self.stream.writelines(sample_lines(self.rig, samples))

    def close(self) -> None:
        """Nothing to wait for (the stream is closed by its owner)."""

    def abort(self) -> None:
        """Nothing runs elsewhere."""


class ForkedSampleCsv:
    """Sends sample blocks to a forked child that formats them into ``stream``.

    The parent flushes ``stream`` and never writes to it again; the child inherits it,
    writes every row and closes it. :meth:`close` waits for the child's row count and
    raises :class:`SampleWriterError` unless it equals the rows sent."""

    def __init__(self, stream: TextIO, rig: RigParameters) -> None:
        for buffered in (stream, sys.stdout, sys.stderr):  # the child must not write them again
            buffered.flush()
        context = multiprocessing.get_context("fork")
        self._conn, child_conn = context.Pipe()
        self._process = context.Process(
            target=_format_in_child, args=(child_conn, self._conn, stream, rig), daemon=True
        )
        self._process.start()
        child_conn.close()
        self.sent = 0

    def write(self, samples: Samples) -> None:
        block = np.column_stack([getattr(samples, name) for name in _STATE_FIELDS])
        try:
            self._conn.send_bytes(np.ascontiguousarray(block, dtype="<f8").tobytes())
        except OSError:  # the child is gone (BrokenPipeError)
            self._fail()
        self.sent += len(samples)

    def close(self) -> None:
        """Wait until the child has written and closed the file; raise if it did not."""
        try:
            self._conn.send_bytes(b"")  # no more blocks
            if not self._conn.poll(CLOSE_TIMEOUT_S):
                self.abort()
                raise SampleWriterError(
                    f"the samples file's writer did not finish within {CLOSE_TIMEOUT_S} s"
                )
            outcome = self._conn.recv()
        except (OSError, EOFError):
            self._fail()
        finally:
            self._process.join(CLOSE_TIMEOUT_S)
            self._conn.close()
        if outcome != ("written", self.sent):
            raise SampleWriterError(f"the samples file's writer failed: {outcome[1]}")

    def abort(self) -> None:
        """Stop the child (the run failed; its files are discarded)."""
        if self._process.is_alive():
            self._process.kill()
        self._process.join()
        self._conn.close()

    def _fail(self) -> None:
        """Raise for a child that is gone: its own report if it left one, else how it died."""
        try:
            report = self._conn.recv() if self._conn.poll(0) else None
        except (OSError, EOFError):
            report = None
        if report is not None and report[0] == "failed":
            raise SampleWriterError(f"the samples file's writer failed: {report[1]}")
        self._process.join(1.0)
        code = self._process.exitcode
        how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
        raise SampleWriterError(
            f"the process writing the samples file died ({how}): the file is incomplete"
        )


def _format_in_child(conn, parent_conn, stream: TextIO, rig: RigParameters) -> None:
    """The child: format every block into ``stream`` until the empty block, then report."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    parent_conn.close()
    rows, code = 0, 1
    try:
        while block := conn.recv_bytes():
            values = np.frombuffer(block, dtype="<f8").reshape(-1, len(_STATE_FIELDS))
            samples = Samples(*(values[:, k].copy() for k in range(len(_STATE_FIELDS))))
            stream.writelines(sample_lines(rig, samples))
            rows += len(samples)
        stream.close()
        conn.send(("written", rows))
        code = 0
    except Exception as exc:  # reported to the parent, which raises it
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()
        os._exit(code)  # no atexit handlers or buffers inherited from the parent


SampleFile = InlineSampleCsv | ForkedSampleCsv
"""A samples file's writer: ``write(samples)``, ``close()``, ``abort()``."""


def sample_csv(stream: TextIO, rig: RigParameters, expected_rows: int) -> SampleFile:
    """The writer of a samples file of about ``expected_rows`` rows: forked where that is
    safe and pays (see the module docstring), else in this process."""
    forkable = (
        expected_rows >= FORK_MIN_SAMPLES
        and (os.cpu_count() or 1) > 1
        and threading.active_count() == 1
        and not multiprocessing.current_process().daemon
        and "fork" in multiprocessing.get_all_start_methods()
    )
    return ForkedSampleCsv(stream, rig) if forkable else InlineSampleCsv(stream, rig)
