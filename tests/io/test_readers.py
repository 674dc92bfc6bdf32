"""Reading tables and summaries back: a Table by column name, readable one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.errors import InputError
from orthoglide_cam.io import atomic_write_text, read_summary, read_table, summary_path, summary_to_json
from orthoglide_cam.table import COLUMNS, Table


@pytest.mark.parametrize("fmt", ["csv", "npz", "mat"])
def test_read_table_gives_a_table_by_name(tmp_path, fmt, rows_of, write):
    a = rows_of(30)
    t = read_table(write(tmp_path / f"t.{fmt}", fmt, a))
    assert isinstance(t, Table) and len(t) == 30 and t.columns == COLUMNS
    assert t["line"].dtype == np.int64 and np.array_equal(t["line"], a[:, COLUMNS.index("line")])
    assert np.array_equal(t["theta2_ddot_rad_s2"], a[:, COLUMNS.index("theta2_ddot_rad_s2")])


def test_read_summary(tmp_path, rows_of, write):
    a = rows_of(5)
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
    summary_path(p).write_text("[1]")
    with pytest.raises(InputError, match="not an object"):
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


def test_malformed_csv_names_the_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text(csv_text([GOOD_ROW, GOOD_ROW.replace("1.0", "abc", 1)]))
    with pytest.raises(InputError, match=r"bad\.csv:3: malformed table row: .*'abc'.* \(column 3, x_m\)"):
        read_table(p)


def test_malformed_npz_and_mat(tmp_path):
    cols = {c: np.zeros(3) for c in COLUMNS if c != "rho2_m"}
    np.savez(tmp_path / "m.npz", **cols)
    with pytest.raises(InputError, match=r"m\.npz: not a table: missing column\(s\) rho2_m"):
        read_table(tmp_path / "m.npz")
    cols["rho2_m"] = np.zeros(4)
    np.savez(tmp_path / "n.npz", **cols)
    with pytest.raises(InputError, match="has 4 values"):
        read_table(tmp_path / "n.npz")
    cols["rho2_m"] = np.array(["a", "b", "c"])
    np.savez(tmp_path / "s.npz", **cols)
    with pytest.raises(InputError, match="'rho2_m' is not numeric"):
        read_table(tmp_path / "s.npz")
    cols["rho2_m"], cols["line"] = np.zeros(3), np.array([1.0, 1.5, 2.0])
    np.savez(tmp_path / "l.npz", **cols)
    with pytest.raises(InputError, match="'line' holds a value that is not an integer"):
        read_table(tmp_path / "l.npz")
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
