"""The csv text of a table formatted and written by threads of their own, while the caller
computes the next rows.

The formatter (the compiled kernel runs without the GIL) and the file writes are most of a csv
conversion's time; on a machine with a free core they overlap the pipeline's sampling instead of
following it. :meth:`CsvStream.write` cuts the rows (a copy, unless the caller hands them over
with ``owned=True``) into pieces of :data:`PIECE_ROWS` and queues each for :data:`FORMATTERS`
threads, which format it into a buffer of its own (:func:`~orthoglide_cam.io.csv_text.format_into`:
no bytes object per block); a writing thread takes the pieces' text in order into a page-aligned
staging buffer and, each :data:`STAGE_BYTES`, hands its whole pages to an I/O thread that
writes them with ``O_DIRECT`` (no page cache: the kernel's copy and its pages cost as much CPU
as the formatting) while it fills the other buffer; the last partial page goes through the page
cache at the end. At most :data:`PENDING_PIECES` pieces of rows are queued or formatted but not
yet taken (then :meth:`CsvStream.write` waits: memory stays bounded), and of those at most
:data:`TEXT_AHEAD` are formatted ahead of the writing order (the text, 2.5 times the rows'
bytes, is what the disk waits for; the rows are what the caller must not wait to hand over): so
while the caller computes the next rows, between bursts of them (a window of the planner), the
disk goes on writing the ones queued, and any thread free to format does, whichever chunk its
piece is of: on two cores the formatting takes whatever the caller's sampling leaves of both.
Where the file system refuses ``O_DIRECT``, the same buffers are written through the cache,
whose pages are dropped as they reach the disk. The pieces are
written in order, so the file is byte for byte the one a plain loop writes; the first error of
a thread (a full disk) is raised by the next :meth:`write` or by :meth:`finish`.
"""

from __future__ import annotations

import collections
import contextlib
import errno
import os
import queue
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from typing import BinaryIO

import numpy as np

from ._csv_kernel import FIELD_BYTES
from .atomic import worker_ignores_signals
from .csv_text import NOT_INTEGRAL, csv_blocks, format_into, integral
from .npz_stream import drop_cached, drop_futures, page_aligned, pwrite_all, start_writeback

__all__ = ["CsvStream", "PIECE_ROWS", "PENDING_PIECES", "TEXT_AHEAD", "FORMATTERS", "KICK_BYTES", "THREADED", "DIRECT",
           "STAGE_BYTES", "STAGES", "ENGINE"]

#: Rows formatted at a time by one thread, into a buffer of its own (room for 4,096 x 32 x 25
#: bytes: 3.3 MB; 4.3 MB with the jerk columns). Each piece costs its thread a wait for the GIL
#: once formatted, which the caller's thread may hold for up to the interpreter's switch
#: interval (5 ms): beside a thread running Python, two formatters did 18 M fields/s in pieces
#: of 2,048 rows, 26 M in pieces of 8,192 (which cost 10 MB more, for no clear gain in a run).
PIECE_ROWS = 4096
#: Pieces queued or formatted but not yet written out at most (each holds its rows: 1 MiB at 32
#: columns). The pipeline hands its rows over in bursts (a window's, once planned and checked),
#: and the disk writes the queued ones while it plans the next: with 3 pieces the hour program's
#: csv conversion waited 9.4 to 12.7 s of 17 to 24 s in :meth:`CsvStream.write`, with 32 pieces
#: 3.3 to 5.2 s of 14 to 17 s, for about 30 MB more at most (``benchmarks/bench_pipeline.py --csv-queue
#: 3,32``; docs/performance.md).
PENDING_PIECES = 32
#: Of the pieces pending, at most this many are formatted ahead of the one whose text is being
#: staged (each into a buffer of its own, 3.3 MB at 32 columns); the others wait as rows.
TEXT_AHEAD = 3
#: Threads that format the pieces (1: the writing order's own pace; 2: as many as this machine's
#: cores, so that whatever the caller's thread leaves of them is used).
FORMATTERS = 2
#: Whether the chunks go to the threads; False: formatted and written in the caller's thread,
#: through the page cache (the same bytes; benchmarks/bench_pipeline.py --baselines compares).
THREADED = True
#: Whether the text is written with O_DIRECT where the file system takes it.
DIRECT = True
#: The formatter's engine (``orthoglide_cam._numba.ENGINES``; the benchmarks' baselines set it).
ENGINE = "auto"
#: Bytes of text staged before they are written (one write, of whole pages with O_DIRECT).
STAGE_BYTES = 4 << 20
#: Staging buffers: one being filled while the other's write waits for the disk (writes of 4 MiB:
#: of 1 or 2 MiB, the hour program's conversion took about a tenth longer; three buffers or four
#: pieces in flight were no faster, for 4 and 3 MB more).
STAGES = 2
#: Every this many bytes written through the page cache, the kernel is asked to start writing
#: them to disk (so that the final fsync has little left to wait for), and to drop the pages of
#: those it was asked before.
KICK_BYTES = 1 << 24
_PAGE = 4096


class CsvStream:
    """Rows formatted as csv and appended to ``f`` (an open binary file, empty, at ``path``) by
    worker threads, after ``header``. Without ``path`` the text goes through the page cache."""

    def __init__(self, f: BinaryIO, int_column: int | None, *, header: bytes = b"",
                 path: str | os.PathLike | None = None):
        self._f = f
        self._int_column = int_column
        self._staged = THREADED and f.tell() == 0
        if not self._staged:  # the caller's thread, a bytes object per block (the previous writer)
            f.write(header)
            self._kicked = self._dropped = f.tell()
            return
        cap = STAGE_BYTES + len(header) + _PAGE  # (a piece's text goes in as far as there is room)
        self._buf = page_aligned((cap,), np.uint8)
        self._spare = collections.deque(page_aligned((cap,), np.uint8) for _ in range(STAGES - 1))
        self._buf[:len(header)] = np.frombuffer(header, dtype=np.uint8)
        self._fill = len(header)  # bytes of text in _buf, from file offset _offset
        self._offset = 0
        self._formatters: ThreadPoolExecutor | None = None
        self._io: ThreadPoolExecutor | None = None
        self._work: collections.deque[Future] = collections.deque()  # the pieces' formatting, in order
        self._slots = threading.Semaphore(PENDING_PIECES)
        self._lock = threading.Lock()  # over what follows: the staged text and its order
        # _next moved on, or an error: a piece may be formatted. (A lock of its own: the one above is
        # held through a wait for the disk, when the pieces ahead are to be formatted all the same.)
        self._turn = threading.Condition(threading.Lock())
        self._queued = 0  # pieces queued so far
        self._next = 0  # the next piece whose text is appended
        self._ready: dict[int, tuple[np.ndarray, int] | None] = {}  # formatted before their turn
        self._error: BaseException | None = None  # a thread's first error
        self._free: queue.SimpleQueue[np.ndarray] = queue.SimpleQueue()  # the pieces' text buffers
        self._local = threading.local()  # each formatting thread's scratch
        self._writing: collections.deque[tuple[Future, np.ndarray]] = collections.deque()  # (write, its buffer)
        self._cached: tuple[int, int] | None = None  # (offset, length) last written through the cache
        self._direct: int | None = None
        if DIRECT and path is not None and hasattr(os, "O_DIRECT"):
            with contextlib.suppress(OSError):
                self._direct = os.open(path, os.O_WRONLY | os.O_DIRECT)

    def write(self, rows: np.ndarray, owned: bool = False) -> None:
        """Queue float64 rows (n, ncol) for formatting and writing; ``owned``: the caller hands
        them over and never changes them again (no copy), and the formatting threads check that
        column ``int_column`` holds whole numbers (a ValueError raised by a later write or by
        :meth:`finish`); otherwise the caller has checked it."""
        if not rows.shape[0]:
            return
        check = owned and self._int_column is not None  # (the caller's rows, checked by the threads)
        if not self._staged:
            if check and not integral(rows[:, self._int_column]):
                raise ValueError(NOT_INTEGRAL)
            self.finish()
            self._format_and_write(rows)
            return
        if not (owned and rows.dtype == np.float64 and rows.flags.c_contiguous):
            rows = np.array(rows, dtype=np.float64, order="C", copy=True)
        if self._formatters is None:
            self._formatters = ThreadPoolExecutor(FORMATTERS, thread_name_prefix="csv-format",
                                                  initializer=worker_ignores_signals)
        for i in range(0, rows.shape[0], PIECE_ROWS):
            self._raise_error()
            while self._work and self._work[0].done():
                self._work.popleft()
            self._slots.acquire()  # (released once the piece's text is appended)
            try:
                self._work.append(self._formatters.submit(self._piece, self._queued, rows[i:i + PIECE_ROWS], check))
            except BaseException:
                self._slots.release()
                raise
            self._queued += 1

    def _raise_error(self) -> None:
        if self._error is not None:
            raise self._error

    # -- the threads' work (staged) --------------------------------------------------------------

    def _piece(self, index: int, rows: np.ndarray, check: bool = False) -> None:
        """A formatting thread's work: the text of piece ``index`` into a buffer of its own, then,
        if it is the next in order, appended to the staged text with the pieces after it that
        are ready (the thread that formats the earlier piece appends it otherwise)."""
        done: tuple[np.ndarray, int] | None = None
        with self._turn:  # (the piece next in order always may: whichever thread holds it goes on)
            while index >= self._next + TEXT_AHEAD and self._error is None:
                self._turn.wait()
        try:
            if self._error is None:
                if check and not integral(rows[:, self._int_column]):
                    raise ValueError(NOT_INTEGRAL)
                done = self._format(rows)
        except BaseException as e:
            with self._lock:
                if self._error is None:
                    self._error = e
            self._moved_on()
        with self._lock:
            self._ready[index] = done
            while self._next in self._ready:
                item = self._ready.pop(self._next)
                self._next += 1
                self._moved_on()
                try:
                    if item is not None and self._error is None:
                        self._append(item[0][:item[1]])
                except BaseException as e:
                    self._error = e
                    self._moved_on()
                finally:
                    if item is not None:
                        self._free.put(item[0])
                    self._slots.release()

    def _moved_on(self) -> None:
        """Wake the threads waiting to format a piece (``_next`` grew, or an error was set)."""
        with self._turn:
            self._turn.notify_all()

    def _format(self, rows: np.ndarray) -> tuple[np.ndarray, int]:
        """The text of rows into a buffer of the pool's: (buffer, length)."""
        need = PIECE_ROWS * rows.shape[1] * FIELD_BYTES
        try:
            buf = self._free.get_nowait()
        except queue.Empty:  # (at most TEXT_AHEAD + 1 made, those ahead and the one being staged,
            # in pages of their own; the rows' width is the stream's)
            buf = page_aligned((need,), np.uint8)
        scratch = getattr(self._local, "scratch", None)
        if scratch is None or scratch.size < 2 * rows.size:
            scratch = self._local.scratch = np.empty(2 * PIECE_ROWS * rows.shape[1], dtype=np.int64)
        try:
            return buf, format_into(rows, self._int_column, buf, 0, ENGINE, scratch)
        except BaseException:
            self._free.put(buf)
            raise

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
        """Hand the staged text to the I/O thread (its whole pages only, with O_DIRECT and
        ``final`` False), the rest carried over to the other buffer."""
        fill = self._fill
        k = fill if (final or self._direct is None) else fill - fill % _PAGE
        if not self._spare:  # (the oldest buffer's write done before its bytes are replaced)
            self._wait_oldest()
        buf, other = self._buf, self._spare.popleft()
        other[:fill - k] = buf[k:fill]
        if self._io is None:
            self._io = ThreadPoolExecutor(1, thread_name_prefix="csv-io", initializer=worker_ignores_signals)
        self._writing.append((self._io.submit(self._write_out, buf, k, self._offset, final), buf))
        self._buf = other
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

    def _wait_oldest(self) -> None:
        """Wait for the oldest write (its error raised here); its buffer is spare again."""
        f, done = self._writing.popleft()
        self._spare.append(done)
        f.result()

    def _wait_io(self) -> None:
        while self._writing:
            self._wait_oldest()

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
        """Wait until every queued piece is written (a thread's error, if any, raised here);
        staged, the last text written too."""
        if not self._staged:
            return
        while self._work:
            self._work.popleft().result()
        self._raise_error()
        if self._fill:
            self._flush(final=True)
        self._wait_io()

    def close(self) -> None:
        """Drop what is still queued, wait for the pieces being formatted or written, stop the
        threads."""
        if not self._staged:
            return
        # (what is formatted is not appended; what waits its turn is not formatted)
        self._error = self._error or _Closed()
        self._moved_on()
        drop_futures(self._work)
        self._work.clear()
        with contextlib.suppress(Exception):
            self._wait_io()
        for pool in (self._formatters, self._io):
            if pool is not None:
                pool.shutdown()
        self._formatters = self._io = None
        if self._direct is not None:
            os.close(self._direct)
            self._direct = None


class _Closed(Exception):
    """The stream was closed: what is left is dropped."""
