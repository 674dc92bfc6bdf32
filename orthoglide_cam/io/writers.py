"""Streaming table writers (csv, npz, mat) with safe writes.

``with open_table_writer(path, fmt) as w: w.write(chunk)`` takes any number of (n, 32) chunks (a
:class:`~orthoglide_cam.table.Table` or a float64 array in column order) with bounded memory.
The file is written to a temporary beside ``path`` and renamed into place only when the block
completes; an exception, a KeyboardInterrupt or :meth:`TableWriter.abort` leaves neither a partial
output nor a stray temporary. The same rows give byte-identical files however they are chunked.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rows = np.zeros((2, 32)); rows[:, 0] = [0.0, 1 / 1500]; rows[:, 1] = 7; rows[:, 2] = 0.1
>>> with open_table_writer(d / "t.csv", "csv") as w:
...     w.write(rows)
>>> (d / "t.csv").read_text().splitlines()[2][:40]
'0.0006666666666666666,7,0.1,0.0,0.0,0.0,'
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from ..table import COLUMNS, COLUMNS_WITH_JERK, LINE_COLUMN
from .atomic import atomic_path
from .csv_stream import CsvStream
from .csv_text import NOT_INTEGRAL, integral
from .formats import FORMATS, format_of
from .mat import assemble_mat
from .npz import assemble_npz
from .npz_stream import NpzStream, collapse_supported
from .spool import SPOOL_ROWS, ColumnSpool

__all__ = ["TableWriter", "open_table_writer"]


def _check_chunk(chunk: Any, width: int, lines: bool = True) -> np.ndarray:
    """The chunk as float64 rows (n, width), its shape checked and, with ``lines``, its line column."""
    a = np.asarray(chunk, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != width:
        raise ValueError(f"a table chunk has shape (n, {width}); got {a.shape}")
    if lines and not integral(a[:, LINE_COLUMN]):
        raise ValueError(NOT_INTEGRAL)
    return a


class TableWriter:
    """A table being written: call :meth:`write` with (n, 32) chunks (``with_jerk``: (n, 42),
    the ten jerk columns after the 32), then close.

    Use it as a context manager (see :func:`open_table_writer`): leaving the block normally
    completes the file and renames it into place; leaving it by an exception (KeyboardInterrupt
    included) discards everything. ``summary`` (a JSON-able dict) may be set any time before the
    end; npz and mat embed it, csv keeps it beside the table only if the caller writes
    ``STEM.summary.json`` (:func:`~orthoglide_cam.io.summary_path`,
    :func:`~orthoglide_cam.io.atomic_write_text`). npz and mat keep up to ``spool_rows`` rows in
    memory and spool the rest to a temporary file beside the output.

    Attributes: ``path`` (final path), ``fmt``, ``rows`` (rows written so far), ``summary``,
    ``columns`` (the names written).
    """

    def __init__(self, path: str | os.PathLike, fmt: str | None = None, *, summary: dict | None = None,
                 fsync: bool = True, spool_rows: int = SPOOL_ROWS, with_jerk: bool = False):
        self.path = Path(path)
        fmt = (fmt or format_of(self.path)).lower()
        if fmt not in FORMATS:
            raise ValueError(f"unknown table format {fmt!r}; expected one of {', '.join(FORMATS)}")
        self.fmt = fmt
        self.columns = COLUMNS_WITH_JERK if with_jerk else COLUMNS
        self.summary = summary
        self.rows = 0
        self._ctx = atomic_path(self.path, fsync=fsync)
        self._tmp = self._ctx.__enter__()
        self._closed = False
        self._f: BinaryIO | None = None
        self._spool: ColumnSpool | NpzStream | None = None
        self._csv: CsvStream | None = None
        try:
            if fmt == "csv":
                self._f = open(self._tmp, "wb")
                self._csv = CsvStream(self._f, LINE_COLUMN, header=(",".join(self.columns) + "\n").encode(),
                                      path=self._tmp)
            elif fmt == "npz" and collapse_supported(self.path.parent):
                self._spool = NpzStream(self._tmp, spool_rows=spool_rows, n_columns=len(self.columns),
                                        int_column=LINE_COLUMN)
            else:
                self._spool = ColumnSpool(self.path, spool_rows=spool_rows, n_columns=len(self.columns))
        except BaseException as e:
            self._abort(type(e), e, e.__traceback__)
            raise

    # -- context manager
    def __enter__(self) -> "TableWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self._abort(exc_type, exc, tb)

    def write(self, chunk: Any, *, owned: bool = False) -> None:
        """Append rows: a Table or a float64 array (n, 32), or (n, 42) ``with_jerk``, in column order (SI units).

        ``owned``: the caller hands the rows over and never changes them afterwards (it may still
        read them): the writer's threads take them as they are instead of a copy (csv), or gather
        them into columns themselves (npz streamed in place), and check their line column there
        (its strided read is a twentieth of the caller's sampling): a chunk whose line is not a
        whole number then raises its ValueError at a later :meth:`write` or at :meth:`close`,
        and the file is discarded all the same."""
        if self._closed:
            raise ValueError("write to a closed TableWriter")
        threaded = owned and (self._csv is not None or isinstance(self._spool, NpzStream))
        a = _check_chunk(chunk, len(self.columns), lines=not threaded)
        if self._csv is not None:
            self._csv.write(a, owned=owned)
        elif isinstance(self._spool, NpzStream):
            self._spool.add(a, owned=owned)
        else:
            self._spool.add(a)
        self.rows += a.shape[0]

    def close(self) -> Path:
        """Complete the file and rename it into place. Returns the path written."""
        if self._closed:
            return self.path
        try:
            if self.fmt == "csv":
                self._csv.finish()
                self._csv.close()
                self._f.close()
                self._f = None
            elif isinstance(self._spool, NpzStream):
                self._spool.finish(self.summary, self.columns)
                self._spool.close()
            else:
                with open(self._tmp, "wb") as f:
                    (assemble_npz if self.fmt == "npz" else assemble_mat)(f, self._spool, self.summary, self.columns)
                self._spool.close()
        except BaseException as e:
            self._abort(type(e), e, e.__traceback__)
            raise
        self._closed = True
        self._ctx.__exit__(None, None, None)
        return self.path

    def abort(self) -> None:
        """Discard the output: no file at ``path`` is made or changed, no temporary is left."""
        self._abort()

    def __del__(self) -> None:  # a writer dropped without close() is discarded, never half-kept
        if not getattr(self, "_closed", True):
            with contextlib.suppress(Exception):
                self._abort()

    def _abort(self, exc_type=None, exc=None, tb=None) -> None:
        if self._closed:
            return
        self._closed = True
        if self._csv is not None:
            self._csv.close()
        if self._f is not None:
            self._f.close()
            self._f = None
        if self._spool is not None:
            self._spool.close()
        exc = exc if exc is not None else _Aborted()
        with contextlib.suppress(_Aborted):
            self._ctx.__exit__(type(exc), exc, tb)


class _Aborted(Exception):
    pass


def open_table_writer(path: str | os.PathLike, fmt: str | None = None, *, summary: dict | None = None,
                      fsync: bool = True, spool_rows: int = SPOOL_ROWS, with_jerk: bool = False) -> TableWriter:
    """A :class:`TableWriter` for ``path`` in format "csv", "npz" or "mat" (None: from the suffix).

    ``with open_table_writer("out/part.csv", "csv") as w: w.write(rows)`` streams any number of
    rows with bounded memory; the file appears only when the block completes. ``fsync`` flushes
    the file to disk before the rename (crash-safe; costs ~0.2 s per 250 MB here); ``spool_rows``
    is how many rows npz and mat keep in memory before spooling to disk (16 MiB by default);
    ``with_jerk``: the table has the ten jerk columns after the 32 (``docs/formats.md``).
    """
    return TableWriter(path, fmt, summary=summary, fsync=fsync, spool_rows=spool_rows, with_jerk=with_jerk)
