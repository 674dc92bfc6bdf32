"""The csv text of a table formatted and written by a thread of its own, while the caller
computes the next rows.

The formatter (:func:`~orthoglide_cam.io.csv_text.csv_blocks`: the compiled kernel runs without
the GIL) and the file writes are most of a csv conversion's time; on a machine with a free core
they overlap the pipeline's sampling instead of following it. :meth:`CsvStream.write` copies the
rows (so the caller may reuse its array) and queues them: at most :data:`PENDING_CHUNKS` chunks
wait, then it waits for the oldest (memory stays bounded). The chunks are written in order, so
the file is byte for byte the one a plain loop writes; the first error of the thread (a full
disk) is raised by the next :meth:`write` or by :meth:`finish`.
"""

from __future__ import annotations

import collections
import contextlib
from concurrent.futures import Future, ThreadPoolExecutor
from typing import BinaryIO

import numpy as np

from .atomic import worker_ignores_signals
from .csv_text import csv_blocks
from .npz_stream import drop_cached, start_writeback

__all__ = ["CsvStream", "PENDING_CHUNKS", "KICK_BYTES", "THREADED"]

#: Chunks queued for the thread at most (each a copy of the caller's rows: 16 MiB for 65,536).
PENDING_CHUNKS = 2
#: Whether the chunks go to the thread; False: formatted and written in the caller's thread
#: (the same bytes; benchmarks/bench_pipeline.py --baselines compares the two).
THREADED = True
#: Every this many bytes written, the kernel is asked to start writing them to disk (so that the
#: final fsync has little left to wait for), and to drop the pages of those it was asked before.
KICK_BYTES = 1 << 24


class CsvStream:
    """Rows formatted as csv and appended to ``f`` (an open binary file) by a worker thread."""

    def __init__(self, f: BinaryIO, int_column: int | None):
        self._f = f
        self._int_column = int_column
        self._pool: ThreadPoolExecutor | None = None
        self._pending: collections.deque[Future] = collections.deque()
        self._kicked = self._dropped = f.tell()

    def write(self, rows: np.ndarray) -> None:
        """Queue float64 rows (n, ncol) (checked by the caller) for formatting and writing."""
        if not rows.shape[0]:
            return
        if not THREADED:
            self.finish()
            self._format_and_write(rows)
            return
        copy = np.array(rows, dtype=np.float64, order="C", copy=True)
        while len(self._pending) >= PENDING_CHUNKS:
            self._pending.popleft().result()
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="csv-writer", initializer=worker_ignores_signals)
        self._pending.append(self._pool.submit(self._format_and_write, copy))

    def _format_and_write(self, rows: np.ndarray) -> None:
        f = self._f
        for block in csv_blocks(rows, self._int_column):
            f.write(block)
        at = f.tell()
        if at - self._kicked >= KICK_BYTES:
            f.flush()
            start_writeback(f.fileno(), self._kicked, at - self._kicked)
            drop_cached(f.fileno(), self._dropped, self._kicked - self._dropped)  # on disk by now
            self._dropped, self._kicked = self._kicked, at

    def finish(self) -> None:
        """Wait until every queued chunk is written (the thread's error, if any, raised here)."""
        while self._pending:
            self._pending.popleft().result()

    def close(self) -> None:
        """Drop what is still queued, wait for the chunk being written, stop the thread."""
        for fut in self._pending:
            fut.cancel()
        for fut in self._pending:
            with contextlib.suppress(Exception):
                fut.result()
        self._pending.clear()
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
