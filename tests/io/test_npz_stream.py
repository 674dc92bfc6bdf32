"""The npz file written in place (sparse regions, holes collapsed) is byte for byte the file
assembled from the spool, whatever the chunks, zip64 fields, a failed collapse or the jerk columns."""

from __future__ import annotations

import os
import zipfile
import zlib

import numpy as np
import pytest

from orthoglide_cam.io import npz, npz_stream, read_table, writers
from orthoglide_cam.io.npz import ALIGN, crc32_combine
from orthoglide_cam.table import COLUMNS, COLUMNS_WITH_JERK

pytestmark = pytest.mark.skipif(not npz_stream.collapse_supported(npz_stream.Path(os.getcwd())),
                                reason="this file system does not collapse ranges")

SUMMARY = {"program": "p.ngc", "samples": 3, "warnings": ["a"]}


def by_spool(monkeypatch, *args, **kw):
    with monkeypatch.context() as m:
        m.setattr(writers, "collapse_supported", lambda folder: False)
        return args[0](*args[1:], **kw)


def check_archive(p, rows, columns=COLUMNS):
    with zipfile.ZipFile(p) as zf:
        assert zf.testzip() is None  # every CRC-32
        for info in zf.infolist():  # each member's data on a block boundary
            zf.fp.seek(info.header_offset + 26)
            name_len, extra_len = (int(v) for v in np.frombuffer(zf.fp.read(4), "<u2"))
            start = info.header_offset + 30 + name_len + extra_len
            if info.filename != "summary_json.npy":  # the data after the .npy header
                zf.fp.seek(start + 8)
                start += 10 + int(np.frombuffer(zf.fp.read(2), "<u2")[0])
            assert start % ALIGN == 0, info.filename
    with np.load(p, allow_pickle=False) as z:
        assert z.files == list(columns) + ["summary_json"]
        for j, c in enumerate(columns):
            want = rows[:, j].astype(np.int64) if c == "line" else rows[:, j]
            assert z[c].dtype == want.dtype and np.array_equal(z[c].view(np.uint64), want.view(np.uint64)), c


@pytest.mark.parametrize("n, chunk, spool_rows", [(1000, 170, 300), (900, 900, 300), (600, 250, 300), (5, 2, 1),
                                                  (2000, 700, 512), (1536, 512, 512)])  # 512: O_DIRECT batches
def test_in_place_is_the_spooled_file(tmp_path, monkeypatch, rows_of, write, n, chunk, spool_rows):
    a = rows_of(n, seed=n)
    a[3, 5:9] = [-0.0, 5e-324, np.inf, np.nan]
    p = write(tmp_path / "a.npz", "npz", a, chunk=chunk, summary=SUMMARY, spool_rows=spool_rows)
    q = by_spool(monkeypatch, write, tmp_path / "b.npz", "npz", a, chunk=chunk, summary=SUMMARY, spool_rows=spool_rows)
    r = write(tmp_path / "c.npz", "npz", a, chunk=n, summary=SUMMARY, spool_rows=n + 1)  # never spilled
    assert p.read_bytes() == q.read_bytes() == r.read_bytes()
    check_archive(p, a)
    assert sorted(os.listdir(tmp_path)) == ["a.npz", "b.npz", "c.npz"]


def test_zip64_fields(tmp_path, monkeypatch, rows_of, write):
    monkeypatch.setattr(npz, "ZIP64_AT", 3000)  # members and offsets from 3000 bytes on: zip64
    a = rows_of(700, seed=2)
    p = write(tmp_path / "a.npz", "npz", a, chunk=100, summary=SUMMARY, spool_rows=256)
    q = by_spool(monkeypatch, write, tmp_path / "b.npz", "npz", a, chunk=100, summary=SUMMARY, spool_rows=256)
    assert p.read_bytes() == q.read_bytes()
    assert b"PK\006\006" in p.read_bytes()[-200:]  # the zip64 end of central directory
    check_archive(p, a)


def test_a_collapse_that_fails_copies_instead(tmp_path, monkeypatch, rows_of, write):
    a = rows_of(800, seed=7)
    p = write(tmp_path / "a.npz", "npz", a, chunk=300, summary=SUMMARY, spool_rows=128)

    def refuse(fd, offset, length):
        raise OSError(95, "not here")

    monkeypatch.setattr(npz_stream, "_collapse", refuse)
    q = write(tmp_path / "b.npz", "npz", a, chunk=300, summary=SUMMARY, spool_rows=128)
    assert p.read_bytes() == q.read_bytes()
    check_archive(q, a)


def test_jerk_columns_and_no_summary(tmp_path, monkeypatch, rows_of, write):
    a = np.concatenate([rows_of(400, seed=5), rows_of(400, seed=6)[:, :10]], axis=1)
    p = write(tmp_path / "a.npz", "npz", a, chunk=64, spool_rows=100, with_jerk=True)
    q = by_spool(monkeypatch, write, tmp_path / "b.npz", "npz", a, chunk=64, spool_rows=100, with_jerk=True)
    assert p.read_bytes() == q.read_bytes()
    with np.load(p) as z:
        assert z.files == list(COLUMNS_WITH_JERK)
        assert np.array_equal(z["rho3_dddot_m_s3"], a[:, -1])
    assert np.array_equal(read_table(p).data, a)


def test_the_temporary_stays_sparse(tmp_path, rows_of):
    a = rows_of(2000, seed=1)
    with writers.open_table_writer(tmp_path / "t.npz", "npz", spool_rows=500) as w:
        w.write(a)
        (tmp,) = os.listdir(tmp_path)
        st = os.stat(tmp_path / tmp)
        assert st.st_size > 31 * npz_stream.REGION_BYTES  # the columns' regions
        assert st.st_blocks * 512 < 4 * a.nbytes  # but only the rows written take room
    assert os.path.getsize(tmp_path / "t.npz") < a.nbytes + 40 * ALIGN


def test_crc32_combine():
    rng = np.random.default_rng(0)
    for n1, n2 in [(0, 0), (0, 5), (7, 0), (1, 1), (100, 3000), (4096, 65536)]:
        x, y = rng.bytes(n1), rng.bytes(n2)
        assert crc32_combine(zlib.crc32(x), zlib.crc32(y), n2) == zlib.crc32(x + y)


def test_full_batches_go_around_the_page_cache(tmp_path, rows_of):
    a = rows_of(1100, seed=4)
    w = writers.open_table_writer(tmp_path / "t.npz", "npz", spool_rows=512)
    assert w._spool._direct is not None  # this file system takes O_DIRECT: the test above used it
    with w:
        w.write(a)
    assert np.array_equal(read_table(tmp_path / "t.npz").data, a)


def test_the_columns_crc_is_zlibs(tmp_path, monkeypatch, rows_of, write):
    """The batches' CRC-32 (zlib-ng's where it is installed) gives the file zlib's gives, handed
    over or not, with O_DIRECT batches and a partial one."""
    a = rows_of(1300, seed=13)
    p = write(tmp_path / "a.npz", "npz", a, chunk=170, summary=SUMMARY, spool_rows=512)
    monkeypatch.setattr(npz_stream, "crc32", zlib.crc32)
    q = tmp_path / "b.npz"
    with writers.open_table_writer(q, "npz", summary=SUMMARY, spool_rows=512) as w:
        for i in range(0, 1300, 600):
            w.write(a[i:i + 600].copy(), owned=True)
    assert p.read_bytes() == q.read_bytes()
    check_archive(q, a)
