"""``--with-jerk`` (issue 16, point 5): ten jerk columns after the 32 of the contract, each the
change of its acceleration column from the previous sample times the rate (the first from rest);
the same whether the table is made in chunks or at once, written and read back in every format,
within the jerk limits of a default run; and without it, the 32 columns of the contract."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from programs import convert_text, zigzag
from orthoglide_cam import api
from orthoglide_cam.cli import cli
from orthoglide_cam.errors import InputError
from orthoglide_cam.io import open_table_writer, read_table
from orthoglide_cam.limits import Limits
from orthoglide_cam.run import pipeline as pipeline_module
from orthoglide_cam.table import (COLUMNS, COLUMNS_WITH_JERK, JERK_COLUMNS, N_COLUMNS, UNITS, Table, add_jerk,
                                  column_index)

RATE = 1500.0
ACCEL = ("x_ddot_m_s2", "y_ddot_m_s2", "z_ddot_m_s2", "alpha_ddot_rad_s2", "beta_ddot_rad_s2",
         "theta1_ddot_rad_s2", "theta2_ddot_rad_s2", "rho1_ddot_m_s2", "rho2_ddot_m_s2", "rho3_ddot_m_s2")
TEXT = zigzag(30, step_mm=1.0, feed_mm_min=6000.0)


@pytest.fixture(scope="module")
def jerk_table():
    """The zigzag's table with the jerk columns (default settings: jerk-limited), and its result."""
    res, T = convert_text(TEXT, tuning=dict(with_jerk=True))
    return res, T


def test_the_ten_columns_names_and_units():
    assert COLUMNS_WITH_JERK[:N_COLUMNS] == COLUMNS and len(COLUMNS_WITH_JERK) == 42
    assert JERK_COLUMNS == ("x_dddot_m_s3", "y_dddot_m_s3", "z_dddot_m_s3", "alpha_dddot_rad_s3", "beta_dddot_rad_s3",
                            "theta1_dddot_rad_s3", "theta2_dddot_rad_s3", "rho1_dddot_m_s3", "rho2_dddot_m_s3",
                            "rho3_dddot_m_s3")
    # named like the others: the acceleration's name with one more dot and one more power of s
    assert [c.replace("dddot", "ddot")[:-1] + "2" for c in JERK_COLUMNS] == list(ACCEL)
    assert [UNITS[c] for c in JERK_COLUMNS] == ["m/s^3"] * 3 + ["rad/s^3"] * 4 + ["m/s^3"] * 3
    assert [column_index(c) for c in JERK_COLUMNS] == list(range(32, 42))
    with pytest.raises(KeyError):
        Table(np.zeros((2, 32)))["rho1_dddot_m_s3"]  # a table of the contract has no jerk columns
    t = Table(np.zeros((2, 42)))
    assert t.columns == COLUMNS_WITH_JERK and t.has_jerk and t.contract.data.shape == (2, 32)
    assert list(t.to_dict()) == list(COLUMNS_WITH_JERK) and t.to_structured().dtype.names == COLUMNS_WITH_JERK
    with pytest.raises(ValueError):
        Table(np.zeros((2, 37)))


def test_add_jerk_carries_the_previous_accelerations():
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(9, 32))
    whole, last = add_jerk(rows, np.zeros(10), 1000.0)
    a, la = add_jerk(rows[:4], np.zeros(10), 1000.0)
    b, lb = add_jerk(rows[4:], la, 1000.0)
    np.testing.assert_array_equal(np.concatenate([a, b]), whole)
    np.testing.assert_array_equal(lb, last)
    accel = np.concatenate([rows[:, 12:17], rows[:, 27:32]], axis=1)
    np.testing.assert_allclose(whole[1:, 32:], np.diff(accel, axis=0) * 1000.0, rtol=1e-15)
    np.testing.assert_allclose(whole[0, 32:], accel[0] * 1000.0)  # from rest
    np.testing.assert_array_equal(whole[:, :32], rows)
    empty, kept = add_jerk(rows[:0], last, 1000.0)
    assert empty.shape == (0, 42) and kept is last


def test_the_jerk_columns_are_the_differences_of_the_accelerations(jerk_table):
    _, T = jerk_table
    assert T.data.shape[1] == 42 and T.columns == COLUMNS_WITH_JERK
    for acc, jerk in zip(ACCEL, JERK_COLUMNS):
        a = T[acc]
        assert np.any(a != 0), acc
        np.testing.assert_allclose(T[jerk][1:], np.diff(a) * RATE, rtol=1e-12, atol=1e-9, err_msg=jerk)
        assert T[jerk][0] == a[0] * RATE == 0.0  # the first sample, from rest
    assert np.abs(T["rho1_dddot_m_s3"]).max() > 1.0  # the columns are not all zero


def test_with_jerk_changes_neither_the_32_columns_nor_the_summary(jerk_table):
    res, T = jerk_table
    res0, T0 = convert_text(TEXT)
    assert T0.data.shape[1] == 32 and T0.columns == COLUMNS
    np.testing.assert_array_equal(T.data[:, :32], T0.data)
    assert res.summary.to_dict() == res0.summary.to_dict()


def test_chunked_equals_whole(monkeypatch):
    """Planned in windows of 8 rows, handed on in chunks of 97 samples or of 65,536: the same
    table (the previous sample's accelerations carried across blocks and chunks)."""
    _, T = convert_text(TEXT, tuning=dict(with_jerk=True, window_rows=8))
    monkeypatch.setattr(pipeline_module, "CHUNK_SAMPLES", 97)
    _, T_c = convert_text(TEXT, tuning=dict(with_jerk=True, window_rows=8))
    assert len(T) > 20 * 97
    np.testing.assert_array_equal(T_c.data, T.data)
    np.testing.assert_allclose(T["rho2_dddot_m_s3"][1:], np.diff(T["rho2_ddot_m_s2"]) * RATE, rtol=1e-12, atol=1e-9)


def test_a_default_run_keeps_every_jerk_limit(jerk_table, machine):
    """The jerk columns of a jerk-limited run stay within each joint's limit and the tip's (the
    norm of x, y, z) and the orientation's."""
    res, T = jerk_table
    lim = Limits.from_machine(machine)
    J = T.data[:, 32:]
    share = np.abs(J[:, 5:]).max(axis=0) / lim.joint_jerk
    assert np.all(share <= 1.0 + 1e-9), share
    assert share.max() > 0.5  # the law uses its jerk
    assert np.linalg.norm(J[:, :3], axis=1).max() <= lim.tip_jerk * (1.0 + 1e-9)
    assert np.abs(J[:, 3:5]).max() <= lim.ang_jerk * (1.0 + 1e-9)
    # the summary's jerk shares are the columns' (measured against the same limits)
    names = list(res.summary.jerk_ratio)[:5]
    np.testing.assert_allclose([res.summary.jerk_ratio[n].jerk for n in names], share, rtol=1e-9)


@pytest.mark.parametrize("fmt", ["csv", "npz", "mat"])
def test_every_writer_writes_and_reads_back_42_columns(jerk_table, tmp_path, fmt):
    _, T = jerk_table
    path = tmp_path / f"t.{fmt}"
    with open_table_writer(path, fmt, with_jerk=True, spool_rows=50) as w:
        w.write(T[:123])
        w.write(T[123:])
    back = read_table(path)
    assert back.columns == COLUMNS_WITH_JERK
    np.testing.assert_array_equal(back.data, T.data)
    with pytest.raises(ValueError):  # a writer of 42 columns refuses 32, and the other way round
        with open_table_writer(tmp_path / f"u.{fmt}", fmt, with_jerk=True) as w:
            w.write(T.contract)
    with pytest.raises(ValueError):
        with open_table_writer(tmp_path / f"v.{fmt}", fmt) as w:
            w.write(T)


def test_api_convert_and_write(tmp_path):
    res = api.convert(_program(tmp_path), with_jerk=True)
    assert res.table.has_jerk
    table, _ = api.write(res, tmp_path / "out", format="npz")
    assert read_table(table).columns == COLUMNS_WITH_JERK
    assert not api.convert(_program(tmp_path)).table.has_jerk


def _program(tmp_path):
    p = tmp_path / "zz.ngc"
    p.write_text(TEXT)
    return p


def test_the_convert_command(tmp_path):
    """--with-jerk: 42 columns in the csv (and the figures still drawn from it)."""
    prog = _program(tmp_path)
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["convert", str(prog), "-o", str(out), "--plots", "png", "-q", "--with-jerk"],
                           catch_exceptions=False)
    _check_csv_figures_and_plot(r, out / "zz.csv", COLUMNS_WITH_JERK, tmp_path / "figs")


@pytest.mark.xdist_group("converted_with_figures")
def test_the_convert_command_without_the_flag(converted_with_figures):
    """Without --with-jerk: the 32 columns (conftest's ``convert lin.ngc -o out``: csv, PNG
    figures). ``plot`` of such a csv is tests/cli/test_cli.py's test_plot_redraws_an_existing_table
    in the fast tier, and the twin below's in the slow."""
    r, out = converted_with_figures
    _check_csv_figures_and_plot(r, out / "lin.csv", COLUMNS, None)


@pytest.mark.slow  # the figures of a 32-column csv drawn again (5 s)
@pytest.mark.xdist_group("converted_with_figures")
def test_the_convert_command_without_the_flag_and_plot(converted_with_figures, tmp_path):
    r, out = converted_with_figures
    _check_csv_figures_and_plot(r, out / "lin.csv", COLUMNS, tmp_path / "figs")


def _check_csv_figures_and_plot(r, csv, columns, figs):
    """The conversion's exit code, its csv's header, its figures, and ``plot`` of the csv (into
    figs; not without)."""
    assert r.exit_code == 0, r.output
    header = csv.read_text().splitlines()[0].split(",")
    assert header == list(columns)
    assert list(csv.parent.glob("*.png"))
    if figs is None:
        return
    r = CliRunner().invoke(cli, ["plot", str(csv), "-o", str(figs)], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    assert list(figs.glob("*.png"))


def test_the_batch_command(tmp_path):
    prog = _program(tmp_path)
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["batch", str(prog), "-o", str(out), "-j", "1", "--format", "mat", "-q",
                                 "--with-jerk"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    (table,) = out.rglob("zz.mat")
    assert read_table(table).columns == COLUMNS_WITH_JERK


def test_a_csv_with_some_jerk_columns_is_not_a_table(jerk_table, tmp_path):
    _, T = jerk_table
    p = tmp_path / "t.csv"
    with open_table_writer(p, "csv", with_jerk=True) as w:
        w.write(T[:3])
    lines = p.read_text().splitlines()
    p.write_text("\n".join([",".join(lines[0].split(",")[:40])] + [",".join(r.split(",")[:40]) for r in lines[1:]]))
    with pytest.raises(InputError, match="missing column.*rho2_dddot_m_s3"):
        read_table(p)
