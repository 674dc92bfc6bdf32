"""Table writers: exact round trips in every format, determinism, safe writes."""

from __future__ import annotations

import csv
import os
import re

import numpy as np
import pytest

from orthoglide_cam.io import FORMATS, format_csv_rows, open_table_writer, read_table
from orthoglide_cam.table import COLUMNS, Table


class Boom(Exception):
    pass


def assert_same_table(got: Table, rows: np.ndarray) -> None:
    """Every column as written, bit for bit (-0.0 kept), ``line`` as int64."""
    assert isinstance(got, Table) and len(got) == len(rows)
    assert got["line"].dtype == np.int64
    for j, c in enumerate(COLUMNS):
        assert np.array_equal(got[c], rows[:, j]), c
        if c != "line":
            assert np.array_equal(got[c].view(np.uint64), rows[:, j].view(np.uint64)), c


# -- round trips -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_is_exact(tmp_path, fmt, rows_of, write):
    a = rows_of(2345)
    a[5, 7:12] = [-0.0, 5e-324, 1e-300, 1e300, 2.0**-1074]
    p = write(tmp_path / f"t.{fmt}", fmt, a, chunk=700)
    assert_same_table(read_table(p), a)
    assert sorted(os.listdir(tmp_path)) == [f"t.{fmt}"]


@pytest.mark.parametrize("fmt", ["npz", "mat"])
def test_round_trip_through_the_spool(tmp_path, fmt, rows_of, write):
    a = rows_of(1000, seed=3)
    p = write(tmp_path / f"t.{fmt}", fmt, a, chunk=170, spool_rows=300)
    assert_same_table(read_table(p), a)
    assert sorted(os.listdir(tmp_path)) == [f"t.{fmt}"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_writers_take_tables(tmp_path, fmt, rows_of, write):
    a = rows_of(500, seed=4)
    p = tmp_path / f"t.{fmt}"
    with open_table_writer(p, fmt) as w:
        w.write(Table(a[:200]))
        w.write(Table(a)[200:])
    assert w.rows == 500
    assert p.read_bytes() == write(tmp_path / f"u.{fmt}", fmt, a).read_bytes()


@pytest.mark.parametrize("fmt", FORMATS)
def test_empty_table(tmp_path, fmt):
    p = tmp_path / f"e.{fmt}"
    with open_table_writer(p, fmt):
        pass
    t = read_table(p)
    assert len(t) == 0 and t["rho1_m"].size == 0


def test_csv_layout_and_other_readers(tmp_path, rows_of, write):
    a = rows_of(300, seed=5)
    p = write(tmp_path / "t.csv", "csv", a)
    with open(p, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(COLUMNS)
    got = np.array([[float(x) for x in r] for r in rows[1:]])
    assert np.array_equal(got, a)
    line = COLUMNS.index("line")
    assert all(re.fullmatch(r"-?\d+", r[line]) for r in rows[1:])
    via_numpy = np.loadtxt(p, delimiter=",", skiprows=1)
    assert np.array_equal(via_numpy, a)


# -- determinism -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_same_rows_give_identical_bytes(tmp_path, fmt, rows_of, write):
    a = rows_of(2000, seed=9)
    summary = {"program": "x.ngc", "samples": 2000, "warnings": []}
    p1 = write(tmp_path / f"a.{fmt}", fmt, a, chunk=1000, summary=summary, spool_rows=512)
    p2 = write(tmp_path / f"b.{fmt}", fmt, a, chunk=333, summary=summary, spool_rows=512)  # other chunking
    p3 = write(tmp_path / f"c.{fmt}", fmt, a, chunk=2000, summary=summary)  # all in memory
    assert p1.read_bytes() == p2.read_bytes() == p3.read_bytes()


# -- safe writes -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_interrupted_write_leaves_nothing(tmp_path, fmt, exc, rows_of):
    a = rows_of(1000)
    with pytest.raises(exc):
        with open_table_writer(tmp_path / f"t.{fmt}", fmt, spool_rows=100) as w:  # npz/mat spool by then
            w.write(a)
            assert len(os.listdir(tmp_path)) >= 1  # the temporaries exist meanwhile (npz: one, written in place)
            raise exc()
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_failed_write_keeps_the_previous_file(tmp_path, fmt, rows_of, write):
    p = write(tmp_path / f"t.{fmt}", fmt, rows_of(10))
    before = p.read_bytes()
    with pytest.raises(Boom):
        with open_table_writer(p, fmt) as w:
            w.write(rows_of(20, seed=1))
            raise Boom()
    assert p.read_bytes() == before
    assert os.listdir(tmp_path) == [p.name]


def test_bad_chunk_is_refused_and_nothing_is_left(tmp_path):
    with pytest.raises(ValueError, match=r"\(n, 32\)"):
        with open_table_writer(tmp_path / "t.csv", "csv") as w:
            w.write(np.zeros((3, 31)))
    with pytest.raises(ValueError, match="line"):
        with open_table_writer(tmp_path / "t.npz", "npz") as w:
            bad = np.zeros((3, 32))
            bad[1, COLUMNS.index("line")] = 2.5
            w.write(bad)
    assert os.listdir(tmp_path) == []
    with pytest.raises(ValueError, match="unknown table format"):
        open_table_writer(tmp_path / "t.xlsx", None)
    with pytest.raises(ValueError, match="spool_rows"):
        open_table_writer(tmp_path / "t.mat", spool_rows=0)
    assert os.listdir(tmp_path) == []


def test_abort_discards(tmp_path, rows_of):
    w = open_table_writer(tmp_path / "t.npz", "npz")
    w.write(rows_of(10))
    w.abort()
    assert os.listdir(tmp_path) == []
    w = open_table_writer(tmp_path / "u.csv", "csv")
    w.write(rows_of(10))
    del w  # dropped without close: discarded
    assert os.listdir(tmp_path) == []


def test_csv_thread_error_is_raised_and_nothing_is_left(tmp_path, monkeypatch, rows_of):
    from orthoglide_cam.io import csv_stream

    def full_disk(rows, int_column):
        raise OSError(28, "No space left on device")
        yield b""

    monkeypatch.setattr(csv_stream, "csv_blocks", full_disk)
    monkeypatch.setattr(csv_stream, "format_into", lambda *a, **k: next(full_disk(None, None)))
    with pytest.raises(OSError, match="No space"):
        with open_table_writer(tmp_path / "t.csv", "csv") as w:
            for _ in range(5):  # queued, then the first failure surfaces in a write or at the end
                w.write(rows_of(10))
    assert os.listdir(tmp_path) == []


def test_csv_rows_are_copied_when_queued(tmp_path, rows_of, write):
    a = rows_of(300, seed=8)
    p = tmp_path / "t.csv"
    with open_table_writer(p, "csv") as w:
        buf = a[:150].copy()
        w.write(buf)
        buf[:] = a[150:]  # the caller reuses its array at once
        w.write(buf)
    assert p.read_bytes() == write(tmp_path / "u.csv", "csv", a).read_bytes()


#: The rows of test_a_bad_line_in_rows_handed_over_is_refused_and_nothing_is_left (n, chunk, the bad
#: row's index): three chunks of a csv piece (4,096 rows), the bad line in the last, in the fast tier;
#: four of 8,192 rows in the slow.
BAD_LINE_ROWS = [(12_000, 4_096, 10_000), pytest.param(30_000, 8_192, 25_000, marks=pytest.mark.slow)]


@pytest.mark.parametrize("n, chunk, bad_at", BAD_LINE_ROWS)
@pytest.mark.parametrize("form, threaded", [("csv", True), ("csv", False), ("npz", True), ("mat", True)])
def test_a_bad_line_in_rows_handed_over_is_refused_and_nothing_is_left(tmp_path, monkeypatch, rows_of, form,
                                                                        threaded, n, chunk, bad_at):
    """Rows handed over (owned=True) have their line column checked by the writer's threads (csv,
    npz in place), by the caller's thread otherwise (csv unthreaded, mat): a value that is not a
    whole number, in a chunk after good ones, is a ValueError by the end of the block at the
    latest, and the file that was there stays as it was, no temporary left."""
    from orthoglide_cam.io import csv_stream

    monkeypatch.setattr(csv_stream, "THREADED", threaded)
    p = tmp_path / f"t.{form}"
    p.write_bytes(b"the earlier run's")
    good = rows_of(n, seed=11)
    assert bad_at >= 2 * chunk
    for bad_value in (2.5, np.nan, np.inf, 2.0**62):
        a = good.copy()
        a[bad_at, COLUMNS.index("line")] = bad_value
        with pytest.raises(ValueError, match="'line' column"):
            with open_table_writer(p, form) as w:
                for at in range(0, n, chunk):
                    w.write(a[at:at + chunk].copy(), owned=True)
        assert sorted(os.listdir(tmp_path)) == [p.name] and p.read_bytes() == b"the earlier run's", bad_value


@pytest.mark.parametrize("fmt", ["csv", "npz", "mat"])
def test_rows_handed_over_give_the_same_file(tmp_path, rows_of, write, fmt):
    """write(rows, owned=True): the rows taken as they are (csv) or gathered into columns by the
    writer's thread (npz in place), mixed with rows not handed over: the same bytes."""
    a = rows_of(70_000, seed=9)
    p = tmp_path / f"t.{fmt}"
    with open_table_writer(p, fmt) as w:
        for i, n in enumerate((16_384, 40_000, 3, 13_613)):
            at = sum((16_384, 40_000, 3, 13_613)[:i])
            chunk = a[at:at + n].copy()
            w.write(chunk, owned=i != 2)
    assert p.read_bytes() == write(tmp_path / f"u.{fmt}", fmt, a, chunk=65_536).read_bytes()


@pytest.mark.parametrize("mode", ["direct", "cache", "caller", "unsplit"])
def test_csv_stream_modes_give_the_same_file(tmp_path, monkeypatch, rows_of, write, mode):
    """The csv text staged in small buffers (many flushes, each carrying a partial page over),
    written with O_DIRECT, through the page cache, or in the caller's thread, the pieces
    formatted by two threads or one: the same bytes as a plain loop's (2,000 rows: 1.2 MiB of
    text, some 100 stages of 12 KiB; chunks of 777 rows in three pieces of 300 or less, of 1,250,
    and the whole)."""
    from orthoglide_cam.io import csv_stream

    a = rows_of(2_000, seed=10)
    want = b"".join([(",".join(COLUMNS) + "\n").encode(), format_csv_rows(a)])
    monkeypatch.setattr(csv_stream, "STAGE_BYTES", 3 * 4096 + 17)
    monkeypatch.setattr(csv_stream, "DIRECT", mode != "cache")
    monkeypatch.setattr(csv_stream, "THREADED", mode != "caller")
    monkeypatch.setattr(csv_stream, "FORMATTERS", 1 if mode == "unsplit" else 2)
    monkeypatch.setattr(csv_stream, "PIECE_ROWS", 300)  # (pieces of the chunks, and chunks of part of a piece)
    for chunk in (777, 1_250, 2_000):
        assert write(tmp_path / "t.csv", "csv", a, chunk=chunk).read_bytes() == want, chunk
    assert write(tmp_path / "e.csv", "csv", a[:0]).read_bytes() == want[:want.index(b"\n") + 1]


def test_csv_io_thread_error_is_raised_and_nothing_is_left(tmp_path, monkeypatch, rows_of):
    from orthoglide_cam.io import csv_stream

    def full_disk(fd, data, offset):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(csv_stream, "STAGE_BYTES", 8192)
    monkeypatch.setattr(csv_stream, "pwrite_all", full_disk)
    with pytest.raises(OSError, match="No space"):
        with open_table_writer(tmp_path / "t.csv", "csv") as w:
            for _ in range(20):
                w.write(rows_of(100))
    assert os.listdir(tmp_path) == []


def test_csv_formatting_thread_error_is_raised_and_nothing_is_left(tmp_path, monkeypatch, rows_of):
    """A formatting thread's error (here on the third piece) is raised by a later write or by
    the end, and the writer leaves no file."""
    from orthoglide_cam.io import csv_stream

    calls = []
    real = csv_stream.format_into

    def failing(rows, *args):
        calls.append(rows.shape[0])
        if len(calls) == 3:
            raise MemoryError("the third piece")
        return real(rows, *args)

    monkeypatch.setattr(csv_stream, "PIECE_ROWS", 50)
    monkeypatch.setattr(csv_stream, "format_into", failing)
    with pytest.raises(MemoryError, match="third piece"):
        with open_table_writer(tmp_path / "t.csv", "csv") as w:
            for _ in range(20):
                w.write(rows_of(100))
    assert len(calls) >= 3
    assert os.listdir(tmp_path) == []


def test_csv_pieces_formatted_out_of_order_are_written_in_order(tmp_path, monkeypatch, rows_of, write):
    """Every other piece takes longer to format, so that the next one is ready first: the
    file is still the rows in order, byte for byte."""
    import time

    from orthoglide_cam.io import csv_stream

    real = csv_stream.format_into

    def uneven(rows, *args):
        if int(rows[0, 0] * 7) % 2 == 0:
            time.sleep(0.01)
        return real(rows, *args)

    a = rows_of(2_000, seed=11)
    a[:, 0] = np.arange(a.shape[0]) // 100 / 7  # (the piece's first time tells which it is)
    want = b"".join([(",".join(COLUMNS) + "\n").encode(), format_csv_rows(a)])
    monkeypatch.setattr(csv_stream, "PIECE_ROWS", 100)
    monkeypatch.setattr(csv_stream, "format_into", uneven)
    assert write(tmp_path / "t.csv", "csv", a, chunk=700).read_bytes() == want


def test_csv_rows_wait_as_rows_while_the_disk_is_held_up(tmp_path, monkeypatch, rows_of):
    """With the disk held up (the first piece's text stuck in its staging), the caller still hands
    over its pieces without waiting (up to PENDING_PIECES), only TEXT_AHEAD of them are formatted
    beyond the one being written (a text buffer each: the rest wait as rows, though four threads
    are free to format them), and once the disk goes on the file is the same."""
    import threading
    import time

    from orthoglide_cam.io import csv_stream

    held = threading.Event()
    real_pwrite, real_format = csv_stream.pwrite_all, csv_stream.format_into
    formatted, buffers = [], set()

    def held_disk(fd, data, offset):
        held.wait(10)
        return real_pwrite(fd, data, offset)

    def counted(rows, col, buf, *args):
        formatted.append(rows.shape[0])
        buffers.add(buf.ctypes.data)
        return real_format(rows, col, buf, *args)

    for name, value in (("PIECE_ROWS", 50), ("STAGE_BYTES", 8192), ("PENDING_PIECES", 12), ("TEXT_AHEAD", 2), ("FORMATTERS", 4),
                        ("pwrite_all", held_disk), ("format_into", counted)):
        monkeypatch.setattr(csv_stream, name, value)
    a = rows_of(500, seed=12)
    p = tmp_path / "t.csv"
    with open_table_writer(p, "csv") as w:
        start = time.perf_counter()
        w.write(a)  # 10 pieces, the first stuck in its write
        handed_s = time.perf_counter() - start
        deadline = time.perf_counter() + 5
        while len(formatted) < 3 and time.perf_counter() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)  # (time to format more, were any allowed)
        ahead, made = len(formatted), len(buffers)
        held.set()
    assert handed_s < 5  # (not held until the disk went on)
    assert (ahead, made) == (3, 3)  # the piece being written and TEXT_AHEAD after it
    want = b"".join([(",".join(COLUMNS) + "\n").encode(), format_csv_rows(a)])
    assert p.read_bytes() == want
