"""Table writers and readers: exact round trips, determinism, safe writes, readable errors."""

from __future__ import annotations

import csv
import io
import json
import os
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orthoglide_cam import output
from orthoglide_cam.errors import InputError
from orthoglide_cam.output import (
    COLUMNS, FORMATS, UNITS, atomic_write_bytes, atomic_write_text, format_csv_rows, open_table_writer,
    read_summary, read_table, summary_path, summary_to_json,
)  # fmt: skip

TRICKY = [
    0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 0.5, 1e-5, 1e-4, 9.999999999999999e-5, 1e15, 1e16,
    9999999999999998.0, 1e22, 1e23, 1e-7, 123456.0, 2.0**52, 2.0**53, 2.0**53 + 2, 2.0**63, 2.0**-1074,
    5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308, 1e-280, 1e280,
    9.999999999999999e279, 1.0000000000000001e-280, 987947971728212.25, 5.4320884885483776e16,
    0.0006666666666666666, 299792458.0, 6.02214076e23, 1.2345678901234567e-10, 4.35e-6, 1.5e300,
    float("nan"), float("inf"), float("-inf"), 7.0e-17, -1.3877787807814457e-17,
]  # fmt: skip


def table(n: int, seed: int = 0) -> np.ndarray:
    """A random (n, 32) table: normal values over many magnitudes, zeros, integer lines."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, 32)) * 10.0 ** rng.integers(-12, 6, (n, 32))
    a[rng.random((n, 32)) < 0.05] = 0.0
    a[:, 0] = np.arange(n) / 1500.0
    a[:, 1] = rng.integers(0, 100_000, n)
    return a


def write(path, fmt, rows, chunk=1000, summary=None):
    with open_table_writer(path, fmt, summary=summary) as w:
        for i in range(0, max(len(rows), 1), chunk):
            w.write(rows[i:i + chunk])
    return path


# -- the contract ------------------------------------------------------------------------------


def test_columns_are_the_contract():
    assert len(COLUMNS) == 32 and len(set(COLUMNS)) == 32
    assert COLUMNS[:2] == ("t_s", "line") and COLUMNS[-1] == "rho3_ddot_m_s2"
    assert UNITS["t_s"] == "s" and UNITS["theta1_dot_rad_s"] == "rad/s" and UNITS["rho2_ddot_m_s2"] == "m/s^2"
    pipeline = pytest.importorskip("orthoglide_cam.pipeline")
    assert tuple(pipeline.COLUMNS) == COLUMNS


def test_output_imports_neither_matplotlib_nor_click():
    code = ("import sys, orthoglide_cam.output as o; o.format_csv_rows(o.np.zeros((2, 32)));"
            "print(any(m.split('.')[0] in ('matplotlib', 'click') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# -- csv number formatting -------------------------------------------------------------------


def check_fields(a: np.ndarray, int_column=None):
    text = format_csv_rows(a, int_column=int_column).decode()
    rows = text.split("\n")
    assert rows[-1] == ""
    rows = rows[:-1]
    assert len(rows) == a.shape[0]
    for i, row in enumerate(rows):
        fields = row.split(",")
        assert len(fields) == a.shape[1]
        for j, s in enumerate(fields):
            v = float(a[i, j])
            if j == int_column:
                assert s == str(int(v))
                continue
            assert s == repr(v), (i, j, s, repr(v))
            back = float(s)
            assert (np.isnan(back) and np.isnan(v)) or np.float64(back).view(np.uint64) == np.float64(v).view(np.uint64)


def test_csv_fields_are_python_repr_on_tricky_values():
    a = np.array(TRICKY + [-x for x in TRICKY])
    a = np.resize(a, (a.size // 4 + 1) * 4).reshape(-1, 4)
    check_fields(a)


def test_csv_fields_are_python_repr_on_random_bit_patterns():
    rng = np.random.default_rng(7)
    a = rng.integers(0, 2**64, size=(3000, 32), dtype=np.uint64).view(np.float64)
    check_fields(a)


def test_csv_fields_are_python_repr_across_magnitudes():
    rng = np.random.default_rng(11)
    a = rng.standard_normal((3000, 32)) * 10.0 ** rng.integers(-30, 30, (3000, 32))
    # values with few significant bits: exact decimal ties and midpoints between doubles
    a[::3] = np.round(a[::3] * 4) / 4 * 10.0 ** rng.integers(0, 18, (1000, 32))
    a[1::7] = np.ldexp(1.0, rng.integers(-1000, 1000, a[1::7].shape))
    check_fields(a)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=64))
def test_csv_fields_round_trip_exactly(values):
    check_fields(np.array(values, dtype=np.float64).reshape(1, -1))


def test_csv_integer_column_and_layout():
    a = np.array([[0.0, 0.0, -0.0], [1 / 1500, 12.0, 2.5e-7], [1.5, 123456789.0, -3.0]])
    assert format_csv_rows(a, int_column=1) == b"0.0,0,-0.0\n0.0006666666666666666,12,2.5e-07\n1.5,123456789,-3.0\n"
    with pytest.raises(ValueError):
        format_csv_rows(np.array([[0.0, 1.5]]), int_column=1)


# -- round trips -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_is_exact(tmp_path, fmt):
    a = table(2345)
    a[5, 7:12] = [-0.0, 5e-324, 1e-300, 1e300, 2.0**-1074]
    p = write(tmp_path / f"t.{fmt}", fmt, a, chunk=700)
    cols = read_table(p)
    assert list(cols) == list(COLUMNS)
    assert cols["line"].dtype == np.int64
    for j, c in enumerate(COLUMNS):
        assert np.array_equal(cols[c], a[:, j]), c
        if c != "line":
            assert np.array_equal(cols[c].view(np.uint64), a[:, j].view(np.uint64)), c  # -0.0 kept
    assert sorted(os.listdir(tmp_path)) == [f"t.{fmt}"]


@pytest.mark.parametrize("fmt", ["npz", "mat"])
def test_round_trip_through_the_spool(tmp_path, fmt, monkeypatch):
    monkeypatch.setattr(output, "SPOOL_ROWS", 300)
    a = table(1000, seed=3)
    p = write(tmp_path / f"t.{fmt}", fmt, a, chunk=170)
    cols = read_table(p)
    for j, c in enumerate(COLUMNS):
        assert np.array_equal(cols[c], a[:, j]), c
    assert sorted(os.listdir(tmp_path)) == [f"t.{fmt}"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_empty_table(tmp_path, fmt):
    p = tmp_path / f"e.{fmt}"
    with open_table_writer(p, fmt):
        pass
    cols = read_table(p)
    assert all(v.size == 0 for v in cols.values())


def test_csv_layout_and_other_readers(tmp_path):
    a = table(300, seed=5)
    p = write(tmp_path / "t.csv", "csv", a)
    with open(p, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(COLUMNS)
    got = np.array([[float(x) for x in r] for r in rows[1:]])
    assert np.array_equal(got, a)
    assert all(re.fullmatch(r"-?\d+", r[1]) for r in rows[1:])
    via_numpy = np.loadtxt(p, delimiter=",", skiprows=1)
    assert np.array_equal(via_numpy, a)


def test_npz_layout(tmp_path):
    a = table(50)
    summary = {"program": "p.ngc", "cycle_time_s": 1.25, "feed_adherence": None}
    p = write(tmp_path / "t.npz", "npz", a, summary=summary)
    with np.load(p, allow_pickle=False) as z:
        assert z.files == list(COLUMNS) + ["summary_json"]
        assert z["line"].dtype == np.int64 and z["t_s"].dtype == np.float64
        assert json.loads(str(z["summary_json"][()])) == summary
    with zipfile.ZipFile(p) as zf:
        assert {i.date_time for i in zf.infolist()} == {output.ZIP_DATE_TIME}
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_STORED}


def test_mat_layout(tmp_path):
    scipy_io = pytest.importorskip("scipy.io")
    a = table(40)
    summary = {
        "program": "p.ngc", "feasible": True, "cycle_time_s": 1.25, "feed_adherence": None,
        "peak_ratio": {"rho1": {"speed": 0.5, "speed_line": 3}}, "warnings": ["w1", "w2"],
        "violations": [{"line": 4, "quantity": "rho1 speed", "value": 1.3, "limit": 1.2, "unit": "m/s"}],
        "machine": {"joints": {"rho_range_mm": [317.0, 959.5]}, "tools": {}}, "bad key!": 1,
    }  # fmt: skip
    p = write(tmp_path / "t.mat", "mat", a, summary=summary)
    raw = p.read_bytes()
    assert raw[:116].decode().rstrip() == output.MAT_HEADER_TEXT
    m = scipy_io.loadmat(p, simplify_cells=True)
    assert m["t_s"].shape == (40,) and np.array_equal(m["rho3_ddot_m_s2"], a[:, 31])
    s = m["summary"]
    assert s["program"] == "p.ngc" and s["cycle_time_s"] == 1.25
    assert s["peak_ratio"]["rho1"]["speed_line"] == 3 and s["bad_key_"] == 1
    assert list(s["warnings"]) == ["w1", "w2"]
    assert s["violations"]["line"] == 4 and s["violations"]["unit"] == "m/s"  # records: struct of columns
    assert read_summary(p) == summary
    # each column is exactly what scipy.io.savemat writes for that variable alone
    for name, j in (("t_s", 0), ("x_m", 2), ("theta1_ddot_rad_s2", 27)):
        bio = io.BytesIO()
        scipy_io.savemat(bio, {name: a[:, j]}, oned_as="column", do_compression=False)
        assert bio.getvalue()[128:] in raw


# -- determinism -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_same_rows_give_identical_bytes(tmp_path, fmt, monkeypatch):
    monkeypatch.setattr(output, "SPOOL_ROWS", 512)
    a = table(2000, seed=9)
    summary = {"program": "x.ngc", "samples": 2000, "warnings": []}
    p1 = write(tmp_path / f"a.{fmt}", fmt, a, chunk=1000, summary=summary)
    p2 = write(tmp_path / f"b.{fmt}", fmt, a, chunk=333, summary=summary)  # other chunking, same bytes
    assert p1.read_bytes() == p2.read_bytes()


# -- safe writes -----------------------------------------------------------------------------


class Boom(Exception):
    pass


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_interrupted_write_leaves_nothing(tmp_path, fmt, exc, monkeypatch):
    monkeypatch.setattr(output, "SPOOL_ROWS", 100)  # so that npz/mat have a spool file by then
    a = table(1000)
    with pytest.raises(exc):
        with open_table_writer(tmp_path / f"t.{fmt}", fmt) as w:
            w.write(a)
            assert len(os.listdir(tmp_path)) >= 1  # the temporaries exist meanwhile
            raise exc()
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_failed_write_keeps_the_previous_file(tmp_path, fmt):
    p = write(tmp_path / f"t.{fmt}", fmt, table(10))
    before = p.read_bytes()
    with pytest.raises(Boom):
        with open_table_writer(p, fmt) as w:
            w.write(table(20, seed=1))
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
            bad[1, 1] = 2.5
            w.write(bad)
    assert os.listdir(tmp_path) == []
    with pytest.raises(ValueError, match="unknown table format"):
        open_table_writer(tmp_path / "t.xlsx", None)


def test_abort_discards(tmp_path):
    w = open_table_writer(tmp_path / "t.npz", "npz")
    w.write(table(10))
    w.abort()
    assert os.listdir(tmp_path) == []
    w = open_table_writer(tmp_path / "u.csv", "csv")
    w.write(table(10))
    del w  # dropped without close: discarded
    assert os.listdir(tmp_path) == []


def test_atomic_text_and_bytes(tmp_path, monkeypatch):
    p = atomic_write_text(tmp_path / "s.json", "{}\n")
    assert p.read_text() == "{}\n"
    atomic_write_bytes(p, b"[1]\n")
    assert p.read_bytes() == b"[1]\n"

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(output.os, "replace", fail)
    with pytest.raises(OSError):
        atomic_write_text(p, "lost\n")
    assert p.read_bytes() == b"[1]\n"
    assert os.listdir(tmp_path) == ["s.json"]


def test_atomic_path_permissions_follow_umask(tmp_path):
    p = atomic_write_text(tmp_path / "x.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~mask


# -- summaries -------------------------------------------------------------------------------


def test_summary_json_is_plain_and_deterministic():
    s = {"b": np.float64(1.5), "a": np.int64(3), "c": [np.nan, np.inf, True], "d": np.arange(2)}
    text = summary_to_json(s)
    assert json.loads(text) == {"b": 1.5, "a": 3, "c": [None, None, True], "d": [0, 1]}
    assert text == summary_to_json(dict(s)) and text.endswith("\n")


def test_read_summary(tmp_path):
    a = table(5)
    p = write(tmp_path / "t.csv", "csv", a)
    assert read_summary(p) is None
    assert summary_path(p) == tmp_path / "t.summary.json"
    atomic_write_text(summary_path(p), summary_to_json({"program": "t.ngc"}))
    assert read_summary(p) == {"program": "t.ngc"}
    q = write(tmp_path / "u.npz", "npz", a, summary={"program": "u.ngc"})
    assert read_summary(q) == {"program": "u.ngc"}
    r = write(tmp_path / "v.npz", "npz", a)
    assert read_summary(r) is None
    summary_path(p).write_text("{oops")
    with pytest.raises(InputError, match=r"t\.summary\.json:1:2: bad summary JSON"):
        read_summary(p)


# -- malformed tables ------------------------------------------------------------------------


def csv_text(rows: list[str], header: str | None = None) -> str:
    return (header if header is not None else ",".join(COLUMNS)) + "\n" + "".join(r + "\n" for r in rows)


GOOD_ROW = ",".join(["0.5", "3"] + ["1.0"] * 30)


@pytest.mark.parametrize(
    "text, where, what",
    [
        (csv_text([GOOD_ROW], header="t,line"), ":1: ", "missing column"),
        (csv_text([GOOD_ROW], header=",".join(COLUMNS[::-1])), ":1: ", "out of order"),
        (csv_text([GOOD_ROW], header=",".join(COLUMNS) + ",extra"), ":1: ", "unexpected column"),
        (csv_text([GOOD_ROW, GOOD_ROW, GOOD_ROW.replace("1.0", "abc", 1)]), ":4: ", "malformed table row"),
        (csv_text([GOOD_ROW, GOOD_ROW.rsplit(",", 1)[0]]), ":3: ", "malformed table row"),
        (csv_text([GOOD_ROW, GOOD_ROW.replace(",3,", ",3.5,")]), ":3: ", "not an integer"),
    ],
)  # fmt: skip
def test_malformed_csv(tmp_path, text, where, what):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        read_table(p)
    msg = str(e.value)
    assert msg.startswith(str(p) + where) and what in msg and "\n" not in msg


def test_malformed_npz_and_mat(tmp_path):
    cols = {c: np.zeros(3) for c in COLUMNS if c != "rho2_m"}
    np.savez(tmp_path / "m.npz", **cols)
    with pytest.raises(InputError, match=r"m\.npz: not a table: missing column\(s\) rho2_m"):
        read_table(tmp_path / "m.npz")
    cols["rho2_m"] = np.zeros(4)
    np.savez(tmp_path / "n.npz", **cols)
    with pytest.raises(InputError, match="has 4 values"):
        read_table(tmp_path / "n.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip file at all")
    with pytest.raises(InputError, match=r"junk\.npz: not a readable npz table"):
        read_table(tmp_path / "junk.npz")
    scipy_io = pytest.importorskip("scipy.io")
    scipy_io.savemat(tmp_path / "m.mat", {"t_s": np.zeros(3)})
    with pytest.raises(InputError, match=r"m\.mat: not a table: missing column"):
        read_table(tmp_path / "m.mat")
    (tmp_path / "junk.mat").write_bytes(b"\0" * 200)
    with pytest.raises(InputError, match=r"junk\.mat: not a readable MAT table"):
        read_table(tmp_path / "junk.mat")


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(InputError, match=r"nope\.csv: no such table file"):
        read_table(tmp_path / "nope.csv")
    (tmp_path / "t.parquet").write_bytes(b"")
    with pytest.raises(InputError, match="unknown table format"):
        read_table(tmp_path / "t.parquet")
