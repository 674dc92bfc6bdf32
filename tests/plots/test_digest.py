"""Decimation and the digest of a streamed table: every extreme, and so every peak, survives."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.plots import TableDigest, decimate, figure_limits
from orthoglide_cam.table import COLUMNS, Table, column_index


def test_decimate_keeps_extremes():
    rng = np.random.default_rng(1)
    y = rng.standard_normal(100_003)
    t = np.arange(y.size, dtype=float)
    td, yd = decimate(t, y, 1000)
    assert len(td) <= 1004 and np.all(np.diff(td) > 0)
    assert yd.max() == y.max() and yd.min() == y.min() and td[0] == 0 and td[-1] == t[-1]
    short = np.arange(10.0)
    assert decimate(short, short, 1000)[1] is short


def test_digest_keeps_every_bins_extremes(synthetic):
    rows = np.asarray(synthetic(50_000)).copy()
    rows[31_337, column_index("rho1_dot_m_s")] = 3.0  # one-sample spikes
    rows[777, column_index("rho1_ddot_m_s2")] = -20.0
    d = TableDigest(max_bins=256)
    for i in range(0, len(rows), 7_001):
        d.add(rows[i:i + 7_001])
    got = d.table()
    assert isinstance(got, Table) and d.rows == 50_000 and len(got) < 256 * 8
    assert np.all(np.diff(got["t_s"]) > 0) and got["t_s"][0] == 0 and got["t_s"][-1] == rows[-1, column_index("t_s")]
    full = Table(rows)
    for k in COLUMNS:
        assert got[k].max() == full[k].max() and got[k].min() == full[k].min(), k
    assert got["line"].dtype == np.int64
    # the limits figure finds the same peaks and lines from the digest as from the whole table
    # (given here as a mapping of columns: any table indexable by name draws)
    lab = lambda t: sorted(ln.get_label() for ax in figure_limits(t).axes for ln in ax.get_lines()  # noqa: E731
                           if not ln.get_label().startswith("_"))
    assert lab(got) == lab({k: full[k] for k in COLUMNS})


def test_digest_never_holds_more_than_twice_its_bins(synthetic, monkeypatch):
    """A chunk far longer than the bins allow is binned wide at once (no chunk-sized temporary
    of one-sample bins, which took 150 MB on a 65,536-row chunk), and the peaks survive."""
    rows = np.asarray(synthetic(60_000)).copy()
    rows[12_345, column_index("theta1_ddot_rad_s2")] = 99.0
    seen = []
    merge = TableDigest._merge

    def spy(self):
        seen.append(self._first.size)
        merge(self)

    monkeypatch.setattr(TableDigest, "_merge", spy)
    d = TableDigest(max_bins=128)
    for i in range(0, len(rows), 30_000):
        d.add(Table(rows[i:i + 30_000]))
    assert max(seen, default=0) <= 2 * 128 and d._first.size <= 128
    assert d.table()["theta1_ddot_rad_s2"].max() == 99.0


def test_digest_of_a_short_table_is_the_table(synthetic):
    t = synthetic(1000)
    d = TableDigest()
    d.add(t[:400])
    d.add(t[400:])
    assert np.array_equal(np.asarray(d.table()), np.asarray(t))
    got = d.table()
    got["x_m"][:] = 0.0  # the digest's table is a copy
    assert np.array_equal(np.asarray(d.table()), np.asarray(t))


def test_kept_rows_as_unique_and_searchsorted():
    """digest._kept (a mask and its running count) against its numpy reference: np.unique of
    the indices, and np.searchsorted of each index among them."""
    from orthoglide_cam.plots.digest import _kept

    rng = np.random.default_rng(17)
    for n in (1, 7, 1000, 65_536):
        parts = [rng.integers(0, n, size=s) for s in (rng.integers(1, 50), (rng.integers(1, 30), 32))]
        sel, pos = _kept(n, *parts)
        ref = np.unique(np.concatenate([p.ravel() for p in parts]))
        assert np.array_equal(sel, ref)
        for p in parts:
            assert np.array_equal(pos[p], np.searchsorted(ref, p))


def test_digest_bins_point_at_their_extremes_after_compaction(synthetic, monkeypatch):
    """The kept rows live in a buffer compacted in place, a few rows at a time (``_MOVE_ROWS``):
    after many merges, each bin's recorded rows are still the extremes of its samples, in every
    column (the table's and the joints' |changes of acceleration|), whatever the piece size."""
    from orthoglide_cam.plots import digest as dg

    rng = np.random.default_rng(7)
    rows = np.asarray(synthetic(40_000)).copy()
    rows[:, 2:] += rng.normal(0.0, 1e-3, rows[:, 2:].shape)  # noise: many rows kept per bin
    rows[:, 1] = np.arange(len(rows))  # the "line" column: each row's index
    full = np.concatenate([rows, dg.accel_change(rows[:, dg.JOINTS_DDOT:dg.JOINTS_DDOT + 5])], axis=1)
    tables = []
    for move in (5, 4096):
        monkeypatch.setattr(dg, "_MOVE_ROWS", move)
        d = TableDigest(max_bins=64)
        for i in range(0, len(rows), 3_001):
            d.add(rows[i:i + 3_001])
        R = d._buf[:d._n]
        starts = R[d._first, 1].astype(int)  # each bin's first row, then where the bins end
        ends = np.append(starts[1:], len(rows) - len(d._carry) - len(d._pending))
        assert d._first.size > 32 and np.all(ends - starts >= 256)
        cols = np.arange(full.shape[1])
        lo = np.array([full[a:b].min(axis=0) for a, b in zip(starts, ends)])
        hi = np.array([full[a:b].max(axis=0) for a, b in zip(starts, ends)])
        assert np.array_equal(R[d._imin, cols], lo) and np.array_equal(R[d._imax, cols], hi)
        tables.append(np.asarray(d.table()))
    assert np.array_equal(tables[0], tables[1])


def test_take_hands_over_the_rows_of_table_without_a_copy(synthetic):
    """``take`` gives the rows ``table`` gives, as views of one array that pickles out of band
    (the figures' process receives it without a copy), and the digest is spent then."""
    import pickle

    import pytest

    rows = np.asarray(synthetic(30_000)).copy()
    d = TableDigest(max_bins=64)
    for i in range(0, len(rows), 7_001):
        d.add(rows[i:i + 7_001])
    want = d.table()
    got = d.take()
    assert np.array_equal(np.asarray(got), np.asarray(want)) and np.array_equal(got.accel_change, want.accel_change)
    assert got.dt_s == want.dt_s and all(np.shares_memory(got._rows, a) for a in (np.asarray(got), got.accel_change))
    with pytest.raises(RuntimeError, match="taken"):
        d.add(rows[:10])
    buffers = []
    data = pickle.dumps(got, protocol=5, buffer_callback=buffers.append)
    assert len(buffers) == 1 and len(data) < 1000  # the rows went out of band
    back = pickle.loads(data, buffers=buffers)
    assert np.array_equal(np.asarray(back), np.asarray(want)) and np.array_equal(back.accel_change, want.accel_change)
