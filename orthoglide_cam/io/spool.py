"""Rows received in chunks, kept column by column, so that npz and mat files stream.

npz and mat need each column in one piece: :class:`ColumnSpool` copies the rows column-wise into
a buffer of ``spool_rows`` rows and spills full buffers to a temporary file beside the output;
:meth:`ColumnSpool.column` then reads one column back in row order. Memory stays at the buffer
(32 x 65,536 x 8 bytes = 16 MiB by default) whatever the table's length.

>>> import tempfile, pathlib
>>> s = ColumnSpool(pathlib.Path(tempfile.mkdtemp()) / "t.npz", spool_rows=4)
>>> s.add(np.arange(10 * 32, dtype=float).reshape(10, 32))
>>> [b.tolist() for b in s.column(1)], s.rows
([[1.0, 33.0, 65.0, 97.0], [129.0, 161.0, 193.0, 225.0], [257.0, 289.0]], 10)
>>> s.close()
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import BinaryIO, Iterator

import numpy as np

from ..table import N_COLUMNS
from .atomic import temp_name

__all__ = ["ColumnGather", "ColumnSpool", "SPOOL_ROWS"]

#: npz/mat writers keep up to this many rows in memory, then spool them to a temporary file in the
#: target folder (memory stays bounded: 65536 rows x 32 columns x 8 bytes = 16 MiB).
SPOOL_ROWS = 65536
#: Rows transposed at a time into the spool buffer: the piece stays in the CPU cache (2.5x
#: faster than transposing a 65,536-row chunk at once on the reference machine).
TRANSPOSE_ROWS = 1024


class ColumnGather:
    """Rows received in chunks gathered column by column into a (n_columns, spool_rows) buffer
    (``_buf``, ``_fill`` rows in it, ``rows`` in all), a piece of TRANSPOSE_ROWS at a time; a full
    buffer is handed to ``_spill`` (the subclass's: to a spool file, to the npz file in place)."""

    def _new_buffer(self) -> np.ndarray:
        return np.empty((self.n_columns, self.spool_rows))

    def add(self, a: np.ndarray) -> None:
        """Take rows: a float64 array (n, n_columns)."""
        i, n, cap = 0, a.shape[0], self.spool_rows
        while i < n:
            if self._buf is None:
                self._buf = self._new_buffer()
            take = min(cap - self._fill, n - i, TRANSPOSE_ROWS)
            self._buf[:, self._fill:self._fill + take] = a[i:i + take].T
            self._fill += take
            self.rows += take
            i += take
            if self._fill == cap:
                self._spill()


class ColumnSpool(ColumnGather):
    """Rows received in chunks, kept column by column: in memory up to ``spool_rows``, then on disk.

    Rows are copied into a (32, spool_rows) buffer; a full buffer is appended to a temporary
    spool file beside ``folder_file`` as 32 column segments. :meth:`column` yields one column's
    data in row order, in blocks of at most ``spool_rows`` values (the yielded array is reused).
    """

    def __init__(self, folder_file: Path, *, spool_rows: int = SPOOL_ROWS, n_columns: int = N_COLUMNS):
        if spool_rows < 1:
            raise ValueError(f"spool_rows must be at least 1, got {spool_rows}")
        self.spool_rows = int(spool_rows)
        self.n_columns = int(n_columns)  # 32, or 42 with the jerk columns
        self._spool_path = temp_name(folder_file)
        self._f: BinaryIO | None = None
        self._buf: np.ndarray | None = None
        self._fill = 0
        self._batches: list[tuple[int, int]] = []  # (offset, rows) of each spilled batch
        self._offset = 0
        self.rows = 0


    def _spill(self) -> None:
        if self._f is None:
            self._f = open(self._spool_path, "xb+")
        self._f.seek(self._offset)
        for j in range(self.n_columns):
            self._f.write(self._buf[j, :self._fill].view(np.uint8))
        self._batches.append((self._offset, self._fill))
        self._offset += self.n_columns * self._fill * 8
        self._fill = 0

    def column(self, j: int) -> Iterator[np.ndarray]:
        """Column ``j``'s values in row order, in blocks (float64 arrays, reused between blocks)."""
        if self._batches:
            rb = np.empty(self.spool_rows)
            for off, k in self._batches:
                self._f.seek(off + j * k * 8)
                got = self._f.readinto(rb[:k].view(np.uint8))
                if got != 8 * k:  # pragma: no cover - the spool is ours
                    raise OSError(f"short read from the spool file {self._spool_path}")
                yield rb[:k]
        if self._fill:
            yield self._buf[j, :self._fill]

    def close(self) -> None:
        """Free the buffer and delete the spool file."""
        self._buf = None
        if self._f is not None:
            self._f.close()
            self._f = None
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._spool_path)
