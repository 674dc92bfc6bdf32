"""The csv text of a table formatted and written by a thread of its own, while the caller
computes the next rows.

The formatter (the compiled kernel runs without the GIL) and the file writes are most of a csv
conversion's time; on a machine with a free core they overlap the pipeline's sampling instead of
following it. :meth:`CsvStream.write` queues the rows (a copy, unless the caller hands them over
with ``owned=True``): at most :data:`PENDING_CHUNKS` chunks wait, then it waits for the oldest
(memory stays bounded). The thread formats them straight into a page-aligned staging buffer
(:func:`~orthoglide_cam.io.csv_text.format_into`: no bytes object per block; the second half of
a chunk of 2,048 rows or more by a helper thread meanwhile, into a buffer of its own, copied in
after the first half) and, each
:data:`STAGE_BYTES` of text, hands its whole pages to a second thread that writes them with
``O_DIRECT`` (no page cache: the kernel's copy and its pages cost as much CPU as the formatting)
while it formats into the other buffer; the last partial page goes through the page cache at the
end. Where the file system refuses ``O_DIRECT``, the same buffers are written through the cache,
whose pages are dropped as they reach the disk. The chunks are written in order, so the file is
byte for byte the one a plain loop writes; the first error of a thread (a full disk) is raised by
the next :meth:`write` or by :meth:`finish`.
"""

from __future__ import annotations

import collections
import contextlib
import errno
import os
from concurrent.futures import Future, ThreadPoolExecutor
from typing import BinaryIO

import numpy as np

from ._csv_kernel import FIELD_BYTES
from .atomic import worker_ignores_signals
from .csv_text import KERNEL_BLOCK_ROWS, csv_blocks, format_into
from .npz_stream import drop_cached, page_aligned, pwrite_all, start_writeback

__all__ = ["CsvStream", "PENDING_CHUNKS", "KICK_BYTES", "THREADED", "DIRECT", "SPLIT", "STAGE_BYTES", "ENGINE"]

#: Chunks queued for the thread at most (each a copy of the caller's rows unless handed over:
#: 4 MiB for 16,384 rows).
PENDING_CHUNKS = 2
#: Whether the chunks go to the thread; False: formatted and written in the caller's thread,
#: through the page cache (the same bytes; benchmarks/bench_pipeline.py --baselines compares).
THREADED = True
#: Whether the thread's text is written with O_DIRECT where the file system takes it.
DIRECT = True
#: The formatter's engine (``orthoglide_cam._numba.ENGINES``; the benchmarks' baselines set it).
ENGINE = "auto"
#: Bytes of text staged before they are written (one write, of whole pages with O_DIRECT).
STAGE_BYTES = 1 << 20
#: Whether a chunk's second half is formatted by a helper thread meanwhile (its text then copied
#: in after the first half's): the formatter is most of the work, and a free core halves it.
SPLIT = True
#: Every this many bytes written through the page cache, the kernel is asked to start writing
#: them to disk (so that the final fsync has little left to wait for), and to drop the pages of
#: those it was asked before.
KICK_BYTES = 1 << 24
_PAGE = 4096
_MAX_COLUMNS = 42


class CsvStream:
    """Rows formatted as csv and appended to ``f`` (an open binary file, empty, at ``path``) by a
    worker thread, after ``header``. Without ``path`` the text goes through the page cache."""

    def __init__(self, f: BinaryIO, int_column: int | None, *, header: bytes = b"",
                 path: str | os.PathLike | None = None):
        self._f = f
        self._int_column = int_column
        self._pool: ThreadPoolExecutor | None = None
        self._pending: collections.deque[Future] = collections.deque()
        self._staged = THREADED and f.tell() == 0
        if not self._staged:  # the caller's thread, a bytes object per block (the previous writer)
            f.write(header)
            self._kicked = self._dropped = f.tell()
            return
        cap = STAGE_BYTES + KERNEL_BLOCK_ROWS * _MAX_COLUMNS * FIELD_BYTES + len(header) + _PAGE
        self._buf, self._other = page_aligned((cap,), np.uint8), page_aligned((cap,), np.uint8)
        self._buf[:len(header)] = np.frombuffer(header, dtype=np.uint8)
        self._fill = len(header)  # bytes of text in _buf, from file offset _offset
        self._offset = 0
        self._scratch = np.empty(2 * KERNEL_BLOCK_ROWS * _MAX_COLUMNS, dtype=np.int64)
        self._io: ThreadPoolExecutor | None = None
        self._helper: ThreadPoolExecutor | None = None
        self._side: np.ndarray | None = None  # the helper's text of a chunk's second half
        self._side_scratch: np.ndarray | None = None
        self._io_pending: Future | None = None
        self._cached: tuple[int, int] | None = None  # (offset, length) last written through the cache
        self._direct: int | None = None
        if DIRECT and path is not None and hasattr(os, "O_DIRECT"):
            with contextlib.suppress(OSError):
                self._direct = os.open(path, os.O_WRONLY | os.O_DIRECT)

    def write(self, rows: np.ndarray, owned: bool = False) -> None:
        """Queue float64 rows (n, ncol) (checked by the caller) for formatting and writing;
        ``owned``: the caller hands them over and never changes them again (no copy)."""
        if not rows.shape[0]:
            return
        if not self._staged:
            self.finish()
            self._format_and_write(rows)
            return
        if not (owned and rows.dtype == np.float64 and rows.flags.c_contiguous):
            rows = np.array(rows, dtype=np.float64, order="C", copy=True)
        while len(self._pending) >= PENDING_CHUNKS:
            self._pending.popleft().result()
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="csv-writer", initializer=worker_ignores_signals)
        self._pending.append(self._pool.submit(self._format_staged, rows))

    # -- the thread's work (staged) --------------------------------------------------------------

    def _format_staged(self, rows: np.ndarray) -> None:
        n = rows.shape[0]
        half = n // 2 if SPLIT and n >= 2 * KERNEL_BLOCK_ROWS else n
        side = None
        if half < n:
            if self._helper is None:
                self._helper = ThreadPoolExecutor(1, thread_name_prefix="csv-helper", initializer=worker_ignores_signals)
            side = self._helper.submit(self._format_side, rows[half:])
        try:
            step = self._step(rows.shape[1])
            for i in range(0, half, step):
                self._fill = format_into(rows[i:min(i + step, half)], self._int_column, self._buf, self._fill, ENGINE,
                                         self._scratch)
                if self._fill >= STAGE_BYTES:
                    self._flush(final=False)
        finally:
            end = side.result() if side is not None else 0  # (waited for, whatever happened)
        if side is not None:
            self._append(self._side[:end])

    def _step(self, ncol: int) -> int:
        """Rows formatted at a time into the staging buffer (its room after STAGE_BYTES)."""
        return max(1, min(KERNEL_BLOCK_ROWS, (self._buf.size - STAGE_BYTES - _PAGE) // (ncol * FIELD_BYTES)))

    def _format_side(self, rows: np.ndarray) -> int:
        """The helper thread's work: the text of rows into the side buffer; returns its length."""
        need = rows.shape[0] * rows.shape[1] * FIELD_BYTES
        if self._side is None or self._side.size < need:  # (in pages of its own: no hole left when it grows)
            self._side = None
            self._side = page_aligned((need,), np.uint8)
            self._side_scratch = np.empty(2 * KERNEL_BLOCK_ROWS * rows.shape[1], dtype=np.int64)
        end = 0
        for i in range(0, rows.shape[0], KERNEL_BLOCK_ROWS):
            end = format_into(rows[i:i + KERNEL_BLOCK_ROWS], self._int_column, self._side, end, ENGINE,
                              self._side_scratch)
        return end

    def _append(self, text: np.ndarray) -> None:
        """Text (uint8) appended to the staged text, flushed as the buffer fills."""
        i = 0
        while i < text.size:
            take = min(text.size - i, self._buf.size - self._fill)
            self._buf[self._fill:self._fill + take] = text[i:i + take]
            self._fill += take
            i += take
            if self._fill >= STAGE_BYTES:
                self._flush(final=False)

    def _flush(self, final: bool) -> None:
        """Hand the staged text to the writing thread (its whole pages only, with O_DIRECT and
        ``final`` False), the rest carried over to the other buffer."""
        fill = self._fill
        k = fill if (final or self._direct is None) else fill - fill % _PAGE
        self._wait_io()  # (the other buffer's write done before its bytes are replaced)
        buf, other = self._buf, self._other
        other[:fill - k] = buf[k:fill]
        if self._io is None:
            self._io = ThreadPoolExecutor(1, thread_name_prefix="csv-io", initializer=worker_ignores_signals)
        self._io_pending = self._io.submit(self._write_out, buf, k, self._offset, final)
        self._buf, self._other = other, buf
        self._offset += k
        self._fill = fill - k

    def _write_out(self, buf: np.ndarray, k: int, offset: int, final: bool) -> None:
        if not k:
            return
        if self._direct is not None and not final:
            try:
                pwrite_all(self._direct, buf[:k], offset)
                return
            except OSError as e:  # the file system refused it after all: through the cache
                if e.errno != errno.EINVAL:
                    raise
                os.close(self._direct)
                self._direct = None
        fd = self._f.fileno()
        pwrite_all(fd, buf[:k], offset)
        if final:
            return
        start_writeback(fd, offset, k)
        if self._cached is not None:  # the write before, on disk by now
            drop_cached(fd, *self._cached)
        self._cached = (offset, k)

    def _wait_io(self) -> None:
        if self._io_pending is not None:
            f, self._io_pending = self._io_pending, None
            f.result()

    # -- the caller's thread (not staged: the previous writer) -----------------------------------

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
        """Wait until every queued chunk is written (a thread's error, if any, raised here); staged,
        the last text written too."""
        while self._pending:
            self._pending.popleft().result()
        if self._staged:
            if self._fill:
                self._flush(final=True)
            self._wait_io()

    def close(self) -> None:
        """Drop what is still queued, wait for the chunk being written, stop the threads."""
        for fut in self._pending:
            fut.cancel()
        for fut in self._pending:
            with contextlib.suppress(Exception):
                fut.result()
        self._pending.clear()
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        if self._staged:
            with contextlib.suppress(Exception):
                self._wait_io()
            for pool in (self._helper, self._io):
                if pool is not None:
                    pool.shutdown()
            self._helper = self._io = None
            self._side = None
            if self._direct is not None:
                os.close(self._direct)
                self._direct = None
