"""Fewer points that draw like the whole table: decimation of a curve, a digest of a stream.

:func:`decimate` thins one curve for drawing, keeping each bin's minimum and maximum so that a
one-sample spike is still drawn; :class:`TableDigest` keeps a bounded set of rows of a streamed
table that holds every bin's extremes in every column, so that a long conversion plots without
reading its table back (``docs/plots.md``).
"""

from __future__ import annotations

import numpy as np

from ..table import JOINTS_DDOT, N_COLUMNS, Table

__all__ = ["decimate", "decimate_indices", "TableDigest", "DigestTable", "accel_change", "MAX_POINTS", "SLICE_ROWS"]

#: Most points drawn per curve; longer series keep each bin's min and max (2 points per bin).
MAX_POINTS = 4000


#: The digest's rows: the table's columns, then each joint's |change of acceleration|.
_WIDTH = N_COLUMNS + 5
#: Rows moved at a time when the kept rows are compacted (the temporary's size).
_MOVE_ROWS = 4096
#: Rows of a chunk digested at a time (:meth:`TableDigest.add`; the bins do not depend on it).
SLICE_ROWS = 8192


def decimate_indices(y: np.ndarray, max_points: int = MAX_POINTS) -> np.ndarray:
    """The indices :func:`decimate` keeps: each bin's minimum and maximum, and both ends."""
    n = y.size
    if n <= max_points:
        return np.arange(n)
    bins = max(1, max_points // 2)
    k = -(-n // bins)  # samples per bin
    nb = n // k
    body = y[: nb * k].reshape(nb, k)
    offs = np.arange(nb) * k
    parts = [body.argmin(axis=1) + offs, body.argmax(axis=1) + offs, np.array([0, n - 1])]
    if nb * k < n:  # the last, partial bin
        tail = y[nb * k:]
        parts.append(np.array([nb * k + int(tail.argmin()), nb * k + int(tail.argmax())]))
    return np.unique(np.concatenate(parts))


def decimate(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``max_points`` (t, y) points that draw like the full series.

    The samples are cut into max_points/2 bins of consecutive indices; each bin keeps its
    minimum and its maximum, in time order, so that every peak is drawn. Shorter series are
    returned as they are. t, y: 1-D arrays of equal length n.

    >>> t = np.arange(10_000.0); y = np.zeros(10_000); y[4321] = 5.0
    >>> td, yd = decimate(t, y, 100)
    >>> len(td) <= 102, float(yd.max()), float(td[yd.argmax()])
    (True, 5.0, 4321.0)
    """
    if y.size <= max_points:
        return t, y
    idx = decimate_indices(y, max_points)
    return t[idx], y[idx]


def accel_change(qddot: np.ndarray, before: np.ndarray | None = None) -> np.ndarray:
    """Per sample k, |q_ddot[k] - q_ddot[k-1]| of each column of ``qddot`` (n, m): the change of
    acceleration from the sample before (``before``, (m,), for the first; the rest, zeros, if
    None). Over dt = 1 / rate, the discrete jerk the planners keep within the limits."""
    prev = np.zeros(qddot.shape[1]) if before is None else np.asarray(before, dtype=np.float64)
    return np.abs(np.diff(qddot, axis=0, prepend=prev[None, :]))


class DigestTable(Table):
    """The rows a :class:`TableDigest` kept, as a Table, with for each of them ``accel_change``
    (n, 5): the joints' |change of acceleration| from the sample before it in the *whole*
    table (:func:`accel_change`: a kept row's neighbour is usually not kept), and ``dt_s``, the
    period of the table (its first two samples' times; NaN for fewer than two)."""

    __slots__ = ("accel_change", "dt_s", "_rows")

    def __init__(self, data, accel_change: np.ndarray, dt_s: float = float("nan")) -> None:
        super().__init__(data)
        self.accel_change = np.asarray(accel_change, dtype=np.float64)
        self.dt_s = float(dt_s)
        self._rows = None

    @classmethod
    def of_rows(cls, rows: np.ndarray, dt_s: float) -> "DigestTable":
        """The table of the digest's rows (n, 37): views of its 32 columns and of the 5 changes."""
        t = cls(rows[:, :N_COLUMNS], rows[:, N_COLUMNS:], dt_s)
        t._rows = rows
        return t

    def __reduce__(self):
        if self._rows is not None:  # (one contiguous array: pickled out of band, not copied)
            return DigestTable.of_rows, (self._rows, self.dt_s)
        return DigestTable, (self.data, self.accel_change, self.dt_s)


def _kept(n: int, *indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sorted distinct indices into ``n`` rows that ``indices`` hold, and for every row its
    position among them: ``np.unique`` and ``np.searchsorted`` of them, in O(n) (a mask and its
    running count instead of a sort and binary searches)."""
    mask = np.zeros(n, dtype=bool)
    for i in indices:
        mask[i] = True
    return np.flatnonzero(mask), np.cumsum(mask) - 1


class TableDigest:
    """A bounded summary of a streamed table that draws like the whole table.

    Feed it the same (n, 32) chunks as the table writer (:meth:`add`); :meth:`table` then gives
    a Table of at most a few rows per bin that keeps, for every bin of consecutive samples,
    its first row and the rows holding each column's minimum and maximum: every peak, and so
    every peak share of a limit and its G-code line, survives. The joints' jerk is digested the
    same way: each row's |change of acceleration| from the row before (the previous chunk's last
    accelerations carried; from rest before the first), the rows of each bin's smallest and
    largest change kept, and given as :attr:`DigestTable.accel_change`. Bins start one sample wide and
    are merged in pairs whenever there are more than ``max_bins``, so memory stays bounded
    (typically ~3 to 15 rows per bin, at most 75, and fewer than a block of 4 x ``max_bins``
    rows not yet binned) however long the table. Use it to plot a long
    conversion without reading the table back. Chunks do not change what it keeps: the same
    rows as the table digested whole.

    >>> d = TableDigest(max_bins=64)
    >>> from orthoglide_cam.table import column_index
    >>> rows = np.zeros((10_000, 32)); rows[:, column_index("t_s")] = np.arange(10_000) / 1500
    >>> rows[6543, column_index("rho2_dot_m_s")] = 9.0
    >>> for i in range(0, 10_000, 3000):
    ...     d.add(rows[i:i + 3000])
    >>> t = d.table(); (d.rows, len(t) < 400, float(t["rho2_dot_m_s"].max()))
    (10000, True, 9.0)
    """

    def __init__(self, max_bins: int = 1024):
        self.max_bins = int(max_bins)
        self.rows = 0
        self._k = 1  # samples per new bin
        # kept rows, in time order: the 32 columns then the joints' 5 |changes of acceleration|;
        # the first _n rows of a buffer that grows by half when full and is compacted in place
        # (appending by concatenation copied every kept row at every block, twice the memory)
        self._buf = np.zeros((0, _WIDTH))
        self._n = 0
        self._first = np.zeros(0, dtype=np.int64)  # per bin: index of its first kept row
        self._imin = np.zeros((0, _WIDTH), dtype=np.int64)  # per bin and column: row of the minimum
        self._imax = np.zeros((0, _WIDTH), dtype=np.int64)
        self._carry = np.zeros((0, _WIDTH))
        self._acc = np.zeros(5)  # the last row's joint accelerations (the rest before the first)
        self._t = np.zeros(0)  # the first two rows' times
        self._pending = np.zeros((0, _WIDTH))  # rows not yet binned (fewer than a block)

    def add(self, chunk) -> None:
        """Take the next rows: a Table or a float64 array (n, 32) in column order (taken
        :data:`SLICE_ROWS` at a time: the temporaries stay that size, the bins the same)."""
        self._unspent()
        a = np.asarray(chunk, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != N_COLUMNS:
            raise ValueError(f"a table chunk has shape (n, {N_COLUMNS}); got {a.shape}")
        for i in range(0, max(1, a.shape[0]), SLICE_ROWS):
            self._add(a[i:i + SLICE_ROWS])

    def _add(self, a: np.ndarray) -> None:
        self.rows += a.shape[0]
        if not a.shape[0]:
            return
        qdd = a[:, JOINTS_DDOT:JOINTS_DDOT + 5]
        a = np.concatenate([a, accel_change(qdd, self._acc)], axis=1)
        self._acc = qdd[-1].copy()
        if self._t.size < 2:
            self._t = np.concatenate([self._t, a[:2 - self._t.size, 0]])
        # digested in blocks of a fixed size counted from the first row, whatever the chunks:
        # the bins (their widths, their merges) are then those of the table digested whole
        a = np.concatenate([self._pending, a]) if self._pending.shape[0] else a
        b = 4 * self.max_bins
        n = a.shape[0] // b * b
        for i in range(0, n, b):
            self._add_block(a[i:i + b])
        self._pending = a[n:].copy()

    def _add_block(self, a: np.ndarray) -> None:
        """Bin the next rows (n, 37) of the digest's width."""
        if self._carry.shape[0]:
            a = np.concatenate([self._carry, a])
        # bins wide enough that a chunk makes at most max_bins of them (the temporaries stay
        # small): widen the bins kept so far to match, so that all bins have the same width
        while a.shape[0] // self._k > self.max_bins:
            if self._first.size:
                self._merge()
            else:
                self._k *= 2
        k = self._k
        nb = a.shape[0] // k
        if nb:
            body = a[: nb * k].reshape(nb, k, _WIDTH)
            offs = (np.arange(nb) * k)[:, None]
            imin = body.argmin(axis=1) + offs
            imax = body.argmax(axis=1) + offs
            sel, pos = _kept(nb * k, offs[:, 0], imin, imax)
            base = self._n
            self._append(a[sel])
            self._first = np.concatenate([self._first, base + pos[offs[:, 0]]])
            self._imin = np.concatenate([self._imin, base + pos[imin]])
            self._imax = np.concatenate([self._imax, base + pos[imax]])
        self._carry = a[nb * k:].copy()
        while self._first.size > self.max_bins:
            self._merge()

    def _append(self, rows: np.ndarray) -> None:
        """Keep ``rows`` after the kept ones (the buffer grown by half, or to fit, when full)."""
        n = self._n + rows.shape[0]
        if n > self._buf.shape[0]:  # (a realloc: a large block is remapped, not copied)
            self._buf.resize((max(n, self._buf.shape[0] * 3 // 2), _WIDTH), refcheck=False)
        self._buf[self._n:n] = rows
        self._n = n

    def _merge(self) -> None:
        """Merge bins in pairs (an odd last bin stays) and drop the rows no bin needs."""
        R, nb = self._buf[:self._n], self._first.size
        m = nb // 2
        cols = np.arange(_WIDTH)
        lo_a, lo_b = self._imin[0:2 * m:2], self._imin[1:2 * m:2]
        hi_a, hi_b = self._imax[0:2 * m:2], self._imax[1:2 * m:2]
        imin = np.where(R[lo_b, cols] < R[lo_a, cols], lo_b, lo_a)
        imax = np.where(R[hi_b, cols] > R[hi_a, cols], hi_b, hi_a)
        first = self._first[0:2 * m:2]
        if nb % 2:
            imin = np.concatenate([imin, self._imin[-1:]])
            imax = np.concatenate([imax, self._imax[-1:]])
            first = np.concatenate([first, self._first[-1:]])
        keep, pos = _kept(R.shape[0], first, imin, imax)
        for a in range(0, keep.size, _MOVE_ROWS):  # in place, in order: a row only moves down
            part = keep[a:a + _MOVE_ROWS]
            R[a:a + part.size] = R[part]
        self._n = keep.size
        self._first = pos[first]
        self._imin = pos[imin]
        self._imax = pos[imax]
        self._k *= 2

    def table(self) -> DigestTable:
        """The kept rows, in time order, as a Table (a copy: later rows do not change it), with
        their joints' changes of acceleration and the table's period (:class:`DigestTable`)."""
        self._unspent()
        return DigestTable.of_rows(np.concatenate([self._buf[:self._n], self._carry, self._pending]), self._dt())

    def take(self) -> DigestTable:
        """:meth:`table` without a copy, the kept rows handed over: the digest is spent then (it
        takes no more rows). At a conversion's end, when the digest is only needed as a table."""
        self._unspent()
        self._append(self._carry)
        self._append(self._pending)
        rows, self._buf, self._n = self._buf[:self._n], None, 0
        self._carry = self._pending = self._buf
        return DigestTable.of_rows(rows, self._dt())

    def _unspent(self) -> None:
        if self._buf is None:
            raise RuntimeError("this digest's rows were taken (TableDigest.take): it takes no more")

    def _dt(self) -> float:
        return float(self._t[1] - self._t[0]) if self._t.size == 2 else float("nan")
