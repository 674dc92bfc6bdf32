"""The npz file written in place while the rows stream: each column straight into its own region
of a sparse file, the gaps between them collapsed when the table is complete.

An npz member holds a whole column, so a file of rows that arrive in order cannot be written
front to back without knowing the number of rows. :class:`NpzStream` gives column j the room
from ``HEAD_ROOM + j * REGION_BYTES`` in a sparse temporary (holes cost no disk), writes each
full buffer of rows there column by column (once: no spool file read back and copied), asks the
kernel to start writing them to disk meanwhile (and to drop the previous buffer's pages from its
cache), and keeps each column's CRC-32 as it goes. At the
end it writes the zip headers just before each column's data and removes the holes with
``fallocate(FALLOC_FL_COLLAPSE_RANGE)`` (Linux: ext4, XFS), which moves extents, not bytes: the
file is then byte for byte what :func:`~orthoglide_cam.io.npz.assemble_npz` writes (each member's
data starts at a multiple of :data:`~orthoglide_cam.io.npz.ALIGN`, which is what lets the holes,
whole blocks, go). :func:`collapse_supported` tries it once per file system; elsewhere the
writers keep the rows in a :class:`~orthoglide_cam.io.spool.ColumnSpool`. Rows that never fill
the buffer are written as :func:`~orthoglide_cam.io.npz.write_npz` writes them.
"""

from __future__ import annotations

import collections
import contextlib
import ctypes
import ctypes.util
import errno
import functools
import mmap
import os
import sys
import zlib
from collections.abc import Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .atomic import temp_name, worker_ignores_signals
from .csv_text import NOT_INTEGRAL, integral
from .npz import ALIGN, NpzLayout, column_dtypes, crc32_combine, summary_npy, write_npz
from .spool import SPOOL_ROWS, ColumnGather

try:  # zlib-ng's CRC-32, where installed: the same values, about 5 times zlib's speed here
    from zlib_ng.zlib_ng import crc32
except ImportError:
    from zlib import crc32

__all__ = ["NpzStream", "collapse_supported", "start_writeback", "drop_cached", "page_aligned", "pwrite_all",
           "drop_futures", "REGION_BYTES", "HEAD_ROOM", "PENDING_ROWS"]

#: Each column's room in the sparse file: 2**35 bytes, 4.3 billion rows (33 days at 1.5 kHz).
REGION_BYTES = 1 << 35
#: Room before the first column's data, for its headers.
HEAD_ROOM = 1 << 16
_MAX_COLUMNS = 42
#: Rows handed over (``owned``) that may wait for the gathering thread at most (16 MiB of 32
#: columns; one chunk waits, whatever its size): deep enough that the caller does not wait while
#: the thread waits for a buffer's write.
PENDING_ROWS = 65536
_FALLOC_FL_COLLAPSE_RANGE = 0x08
_SYNC_FILE_RANGE_WRITE = 2
_COPY_BYTES = 1 << 24  # blocks of the copy that replaces a collapse that failed
_DIRECT_ALIGN = 4096  # O_DIRECT: buffers, offsets and lengths on this boundary


@functools.cache
def _libc():
    """libc's fallocate and sync_file_range (Linux), or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        try:  # glibc's name first: find_library runs ldconfig in a subprocess
            lib = ctypes.CDLL("libc.so.6", use_errno=True)
        except OSError:
            lib = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        lib.fallocate.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int64, ctypes.c_int64]
        lib.sync_file_range.argtypes = [ctypes.c_int, ctypes.c_int64, ctypes.c_int64, ctypes.c_uint]
    except (OSError, AttributeError):
        return None
    return lib


def _collapse(fd: int, offset: int, length: int) -> None:
    """Remove ``length`` bytes at ``offset`` (both multiples of the block size) from the file."""
    lib = _libc()
    if lib is None:
        raise OSError(95, "fallocate(FALLOC_FL_COLLAPSE_RANGE) is not available here")
    if lib.fallocate(fd, _FALLOC_FL_COLLAPSE_RANGE, offset, length) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e))


def start_writeback(fd: int, offset: int, length: int) -> None:
    """Ask the kernel to start writing these bytes to disk now, without waiting (best effort)."""
    lib = _libc()
    if lib is not None and length > 0:
        lib.sync_file_range(fd, offset, length, _SYNC_FILE_RANGE_WRITE)


def drop_cached(fd: int, offset: int, length: int) -> None:
    """Let the kernel forget these bytes' pages once they are on disk (best effort: they are read
    back from the disk if needed). Writing a long file through a few recycled pages costs a
    fraction of the CPU time of taking fresh ones all along (``POSIX_FADV_DONTNEED``)."""
    if length > 0 and hasattr(os, "posix_fadvise"):
        with contextlib.suppress(OSError):
            os.posix_fadvise(fd, offset, length, os.POSIX_FADV_DONTNEED)


_SUPPORTED: dict[int, bool] = {}


def collapse_supported(folder: Path) -> bool:
    """Whether the file system of ``folder`` takes sparse files of the regions' size and
    collapses ranges (tried once per device, on a small temporary file)."""
    try:
        dev = os.stat(folder).st_dev
    except OSError:
        return False
    if dev not in _SUPPORTED:
        _SUPPORTED[dev] = _probe(Path(folder))
    return _SUPPORTED[dev]


def _probe(folder: Path) -> bool:
    if _libc() is None:
        return False
    p = temp_name(folder / "probe.npz")
    far = HEAD_ROOM + _MAX_COLUMNS * REGION_BYTES
    try:
        fd = os.open(p, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError:
        return False
    try:
        os.pwrite(fd, b"a" * ALIGN, 0)
        os.pwrite(fd, b"z" * ALIGN, far)
        if os.fstat(fd).st_blocks * 512 > 1 << 20:  # not sparse
            return False
        _collapse(fd, ALIGN, far - ALIGN)
        return os.fstat(fd).st_size == 2 * ALIGN and os.pread(fd, 2 * ALIGN, 0) == b"a" * ALIGN + b"z" * ALIGN
    except OSError:
        return False
    finally:
        os.close(fd)
        with contextlib.suppress(OSError):
            os.unlink(p)


def page_aligned(shape: tuple[int, ...], dtype) -> np.ndarray:
    """An array of zeros whose data starts on a page (for O_DIRECT writes), in pages of its own
    (an anonymous map): the buffers of a writer, held for the whole run, then stay out of the
    allocator's heap, where they would leave a hole when freed (docs/performance.md, "Memory")."""
    nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
    if not nbytes:
        return np.zeros(shape, dtype)
    private = {"flags": mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS} if hasattr(mmap, "MAP_ANONYMOUS") else {}
    return np.frombuffer(mmap.mmap(-1, nbytes, **private), dtype=dtype).reshape(shape)


def drop_futures(futures: Iterable[Future]) -> None:
    """Cancel the futures not started yet, then wait for the others, their errors dropped (a
    writer being closed: what it was still doing is discarded)."""
    futures = list(futures)
    for fut in futures:
        fut.cancel()
    for fut in futures:
        with contextlib.suppress(Exception):
            fut.result()


def pwrite_all(fd: int, data, offset: int) -> None:
    mv = memoryview(data).cast("B")
    while mv.nbytes:
        k = os.pwrite(fd, mv, offset)
        mv, offset = mv[k:], offset + k


class NpzStream(ColumnGather):
    """The npz file of rows received in chunks, written in place into ``path`` (an existing empty
    file): :meth:`add` rows, then :meth:`finish` once, then :meth:`close`."""

    def __init__(self, path: Path, *, n_columns: int, spool_rows: int = SPOOL_ROWS, int_column: int | None = None):
        if spool_rows < 1:
            raise ValueError(f"spool_rows must be at least 1, got {spool_rows}")
        self._int_column = int_column  # (checked whole numbers in the rows handed over: see add)
        if n_columns > _MAX_COLUMNS:
            raise ValueError(f"at most {_MAX_COLUMNS} columns, got {n_columns}")
        self.spool_rows = int(spool_rows)
        self.n_columns = int(n_columns)
        self._dts = column_dtypes(self.n_columns)
        self._fd: int | None = os.open(path, os.O_RDWR)
        self._buf: np.ndarray | None = None  # the rows being gathered, column by column
        self._spare: np.ndarray | None = None  # the other buffer (being written meanwhile)
        self._pool: ThreadPoolExecutor | None = None  # gathers the rows handed over
        self._io: ThreadPoolExecutor | None = None  # writes the full buffers
        self._pending: Future | None = None  # the batch being written
        self._queued: collections.deque[tuple[int, Future]] = collections.deque()  # (rows, their gathering)
        self._queued_rows = 0
        self._fill = 0
        self._written = 0  # rows already in the file
        self._crcs = [0] * self.n_columns  # of each column's data written so far
        self._last_batch: tuple[int, int] | None = None  # (offset, length) the last batch spans
        self.rows = 0
        # Full batches go straight from the buffer to the disk (O_DIRECT: no page cache, hardly
        # any CPU time) where the file system takes it and the buffer's rows are whole blocks.
        self._direct: int | None = None
        self._int_scratch: np.ndarray | None = None
        if hasattr(os, "O_DIRECT") and (8 * self.spool_rows) % _DIRECT_ALIGN == 0:
            with contextlib.suppress(OSError):
                self._direct = os.open(path, os.O_WRONLY | os.O_DIRECT)

    def _at(self, j: int) -> int:
        return HEAD_ROOM + j * REGION_BYTES  # where column j's data lies until the end

    def _new_buffer(self) -> np.ndarray:
        return page_aligned((self.n_columns, self.spool_rows), np.float64)  # (page-aligned: O_DIRECT)

    def _segment(self, buf: np.ndarray, j: int, k: int) -> np.ndarray:
        seg = buf[j, :k]
        return (seg.astype(self._dts[j]) if self._dts[j] != seg.dtype else seg).view(np.uint8)

    def add(self, a: np.ndarray, owned: bool = False) -> None:
        """Take rows: a float64 array (n, n_columns); ``owned``: handed over, never changed by
        the caller again, so the writing thread gathers them into columns itself (at most
        :data:`PENDING_ROWS` wait), instead of the caller's thread, and checks that column
        ``int_column`` holds whole numbers (a ValueError raised by a later add or finish)."""
        if not owned:
            self._wait_queued()  # (the rows handed over before these gathered first)
            super().add(a)
            return
        while self._queued and self._queued_rows + a.shape[0] > PENDING_ROWS:
            rows, fut = self._queued.popleft()
            fut.result()
            self._queued_rows -= rows
        self._queued.append((a.shape[0], self._executor().submit(self._gather, a)))
        self._queued_rows += a.shape[0]

    def _gather(self, a: np.ndarray) -> None:
        """The gathering thread's work on rows handed over: their integer column checked, then gathered."""
        if self._int_column is not None and not integral(a[:, self._int_column]):
            raise ValueError(NOT_INTEGRAL)
        ColumnGather.add(self, a)

    def _wait_queued(self) -> None:
        while self._queued:
            rows, fut = self._queued.popleft()
            fut.result()
            self._queued_rows -= rows

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="npz-writer", initializer=worker_ignores_signals)
        return self._pool

    def _spill(self) -> None:
        """Hand the full buffer to the I/O thread (which waits for the disk, computes the CRCs:
        both without the GIL) and gather the next rows in the other buffer meanwhile (in the
        caller's thread, or in the gathering thread for rows handed over)."""
        k, done = self._fill, self._written
        if 8 * (done + k) + 2 * HEAD_ROOM > REGION_BYTES:
            raise ValueError(f"a table of over {(REGION_BYTES - 2 * HEAD_ROOM) // 8:,} rows does not stream to npz")
        self._wait()
        buf, self._buf, self._spare = self._buf, self._spare, self._buf
        if self._io is None:
            self._io = ThreadPoolExecutor(1, thread_name_prefix="npz-io", initializer=worker_ignores_signals)
        self._pending = self._io.submit(self._write_batch, buf, k, done)
        self._written += k
        self._fill = 0

    def _write_batch(self, buf: np.ndarray, k: int, done: int) -> None:
        direct = self._direct is not None and k == self.spool_rows
        for j in range(self.n_columns):
            if direct and self._dts[j] != buf.dtype:  # line: int64, into an aligned scratch
                if self._int_scratch is None:
                    self._int_scratch = page_aligned((self.spool_rows,), np.int64)
                np.copyto(self._int_scratch, buf[j], casting="unsafe")
                seg = self._int_scratch.view(np.uint8)
            else:
                seg = self._segment(buf, j, k)
            self._crcs[j] = crc32(seg, self._crcs[j])  # (the hour program's table: 1.4 GB)
            if direct:
                try:
                    pwrite_all(self._direct, seg, self._at(j) + 8 * done)
                    continue
                except OSError as e:  # pragma: no cover - the file system refused it after all
                    if e.errno != errno.EINVAL:
                        raise
                    os.close(self._direct)
                    self._direct, direct = None, False
            pwrite_all(self._fd, seg, self._at(j) + 8 * done)
        if direct:
            return
        first, last = self._at(0) + 8 * done, self._at(self.n_columns - 1) + 8 * (done + k)
        start_writeback(self._fd, first, last - first)
        if self._last_batch is not None:  # the batch before, on disk by now
            drop_cached(self._fd, *self._last_batch)
        self._last_batch = (first, last - first)

    def _wait(self) -> None:
        """Wait for the batch being written (its error, if any, raised here)."""
        if self._pending is not None:
            f, self._pending = self._pending, None
            f.result()

    def finish(self, summary: dict | None, names: Sequence[str]) -> None:
        """Complete the npz file of the rows added, with ``names`` (and the summary, if any)."""
        self._wait_queued()
        tail = summary_npy(summary) if summary is not None else None
        layout = NpzLayout(names, self.rows, self._dts, None if tail is None else len(tail))
        if not self._written:  # everything still in memory: write it front to back
            with open(self._fd, "r+b", closefd=False) as f:
                cols = ([self._segment(self._buf, j, self._fill)] if self._buf is not None else []
                        for j in range(self.n_columns))
                write_npz(f, layout, cols, tail)
            return
        if self._fill:
            self._spill()
        self._wait()
        n8 = 8 * self.rows
        crcs = [crc32_combine(zlib.crc32(m.npy), c, n8) for m, c in zip(layout.members, self._crcs)]
        if tail is not None:
            crcs.append(zlib.crc32(tail))
        cuts = []  # (offset, length) of each hole to collapse, in the sparse file
        end = 0  # the end of the previous column's data, in the sparse file
        for j in range(self.n_columns):
            m = layout.members[j]
            head = layout.local_header(j, crcs[j]) + m.npy
            assert len(head) == m.data_at - m.header_at
            pwrite_all(self._fd, head, end)
            cuts.append((end + len(head), self._at(j) - end - len(head)))
            end = self._at(j) + n8
        shift = end - layout.members[self.n_columns - 1].end  # sparse minus final offsets from there on
        if tail is not None:
            m = layout.members[-1]
            pwrite_all(self._fd, layout.local_header(len(crcs) - 1, crcs[-1]) + tail, m.header_at + shift)
        cd = layout.central_directory(crcs)
        pwrite_all(self._fd, cd, layout.cd_at + shift)
        for i, (off, length) in enumerate(c for c in reversed(cuts) if c[1]):
            try:
                _collapse(self._fd, off, length)
            except OSError:
                if i:  # pragma: no cover - the file system collapsed the others
                    raise
                self._compact_by_copy(layout, crcs, tail, cd)
                break
        size = os.fstat(self._fd).st_size
        if size != layout.cd_at + len(cd):  # pragma: no cover - ours
            raise OSError(f"the npz file has {size} bytes after its holes were removed, not {layout.cd_at + len(cd)}")

    def _compact_by_copy(self, layout: NpzLayout, crcs: list[int], tail: bytes | None, cd: bytes) -> None:
        """Move every column to its final place by copying, where collapsing failed: forward, a
        column at a time (its data only moves down, below the columns not yet moved)."""
        n8 = 8 * self.rows
        for j in range(self.n_columns):
            m = layout.members[j]
            pwrite_all(self._fd, layout.local_header(j, crcs[j]) + m.npy, m.header_at)
            for i in range(0, n8, _COPY_BYTES):
                block = os.pread(self._fd, min(_COPY_BYTES, n8 - i), self._at(j) + i)
                pwrite_all(self._fd, block, m.data_at + i)
        if tail is not None:
            m = layout.members[-1]
            pwrite_all(self._fd, layout.local_header(len(crcs) - 1, crcs[-1]) + tail, m.header_at)
        pwrite_all(self._fd, cd, layout.cd_at)
        os.ftruncate(self._fd, layout.cd_at + len(cd))

    def close(self) -> None:
        """Free the buffer and close the file (which the caller renames or removes)."""
        drop_futures(fut for _, fut in self._queued)
        self._queued.clear()
        self._queued_rows = 0
        with contextlib.suppress(Exception):
            self._wait()
        for pool in (self._pool, self._io):
            if pool is not None:
                pool.shutdown()
        self._pool = self._io = None
        self._buf = self._spare = self._int_scratch = None
        if self._direct is not None:
            os.close(self._direct)
            self._direct = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
