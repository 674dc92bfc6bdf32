"""The files: PNG figures and the PDF report, written safely, from a table or a table file."""

from __future__ import annotations

import os
import re

import numpy as np
import pytest

from orthoglide_cam.io import open_table_writer
from orthoglide_cam.plots import FIGURES, plot_table, write_plots
from orthoglide_cam.plots.report import FIGURE_BUILDERS
from orthoglide_cam.table import COLUMNS, Table, column_index

from .conftest import blank_figure


def count_pdf_pages(data: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page\b", data))


def _check_png_figures(paths, folder, stem):
    assert [p.name for p in paths] == [f"{stem}.{f}.png" for f in FIGURES]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert sorted(os.listdir(folder)) == sorted(p.name for p in paths)


# fast tier: the PNG files of a table without a summary are test_long_table_files_stay_small's,
# the four figures drawn with an empty summary test_constant_table_draws'
@pytest.mark.slow
@pytest.mark.parametrize("summary", ["none", "empty"])
def test_png_figures(tmp_path, synthetic, summary):
    _check_png_figures(write_plots(synthetic(), None if summary == "none" else {}, tmp_path, "part", "png"),
                       tmp_path, "part")


@pytest.mark.xdist_group("reference_pngs")
def test_png_figures_with_a_full_summary(reference_pngs):
    """write_plots(synthetic(), full_summary, folder, "p", "png", parallel=False), drawn once (the
    fixture; test_parallel: the same bytes drawn in two processes)."""
    _check_png_figures(reference_pngs, reference_pngs[0].parent, "p")


def _check_pdf_report(paths, folder):
    (path,) = paths
    assert path.name == "part.report.pdf"
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and count_pdf_pages(data) == 1 + len(FIGURES)
    assert os.listdir(folder) == ["part.report.pdf"]


@pytest.mark.slow
def test_pdf_report_without_summary(tmp_path, synthetic):
    """(The fast tier's: test_constant_table_draws, a report without a summary's data, and
    test_summary_page_without_summary, its first page's peaks of a moving table.)"""
    _check_pdf_report(write_plots(synthetic(), None, tmp_path, "part", "pdf"), tmp_path)


@pytest.mark.xdist_group("full_pdf")
def test_pdf_report(full_pdf):
    """write_plots(synthetic(), full_summary, folder, "part", "pdf"), drawn once (the fixture)."""
    _check_pdf_report(*full_pdf)


def test_none_writes_nothing_and_bad_format_is_refused(tmp_path, synthetic):
    assert write_plots(synthetic(10), None, tmp_path, "p", "none") == []
    with pytest.raises(ValueError):
        write_plots(synthetic(10), None, tmp_path, "p", "svg")
    assert os.listdir(tmp_path) == []


# 1 and 2 rows: the figures' edges (one sample: no time span; two: one step); 7, which takes
# their branches of 2, in the slow tier
@pytest.mark.parametrize("n", [1, 2, pytest.param(7, marks=pytest.mark.slow)])
def test_tiny_tables_draw(tmp_path, synthetic, n):
    assert len(write_plots(synthetic(n), None, tmp_path, "tiny", "png")) == 4


def test_constant_table_draws(tmp_path, synthetic):
    """A table at rest, and an empty summary: the report, its pages and no other file."""
    rows = np.asarray(synthetic(500)).copy()
    for k in COLUMNS:
        if k not in ("t_s", "line"):
            rows[:, column_index(k)] = 0.0
    _check_pdf_report(write_plots(Table(rows), {}, tmp_path, "part", "pdf"), tmp_path)


def test_summary_page_without_summary(synthetic):
    """Without a summary, the first page's peak shares are the table's own, each with its line."""
    from orthoglide_cam.plots.report import _issue_lines, _overview_lines

    over = _overview_lines(synthetic(3000), None)
    rows = [ln for ln in over if ln.startswith("  ") and "%" in ln]
    assert len(rows) == 5 and all(ln.count("%") == 2 and ln.count("line ") == 2 for ln in rows), over
    assert "does not move" not in "\n".join(over)
    assert _issue_lines(None)[:2] == ["warnings (0)", "  none"]


def test_failed_figure_leaves_no_file(tmp_path, synthetic):
    """The last figure fails after the others are drawn (and, in PNG, written to their
    temporaries): no file, no temporary. What write_plots does with the files does not depend on
    what the figures show, so the others are blank pages (tip, joints, limits: their names, so
    that the PNG figures are shared out between two processes as the real ones are)."""

    def boom(table, summary=None):
        raise RuntimeError("drawing failed")

    figures = {**{n: blank_figure for n in FIGURE_BUILDERS}, "path": boom}
    with pytest.raises(RuntimeError):
        write_plots(synthetic(), None, tmp_path, "p", "pdf", figures=figures)
    assert os.listdir(tmp_path) == []
    with pytest.raises(RuntimeError):
        write_plots(synthetic(), None, tmp_path, "p", "png", figures=figures)
    assert all(not n.startswith(".") for n in os.listdir(tmp_path))  # no temporaries
    assert "p.path.png" not in os.listdir(tmp_path)


def test_a_chosen_figure_only(tmp_path, synthetic):
    paths = write_plots(synthetic(100), None, tmp_path, "p", "png", figures={"limits": FIGURE_BUILDERS["limits"]})
    assert [p.name for p in paths] == ["p.limits.png"]


# 40,000 rows: ten times the points a curve keeps (plots.digest.MAX_POINTS), decimated as 400,000 are
@pytest.mark.parametrize("n", [40_000, pytest.param(400_000, marks=pytest.mark.slow)])
def test_long_table_files_stay_small(tmp_path, synthetic, n):
    """And the PNG files of a table without a summary (test_png_figures' checks)."""
    paths = write_plots(synthetic(n), None, tmp_path, "long", "png")
    _check_png_figures(paths, tmp_path, "long")
    for p in paths:
        assert p.stat().st_size < 1_000_000


@pytest.mark.xdist_group("full_pdf")
def test_plot_table_from_a_file(tmp_path, synthetic, full_summary, full_pdf):
    """The table and the summary read from the file, plotted beside it: the report of that table
    and summary (the fixture's, byte for byte)."""
    with open_table_writer(tmp_path / "part.npz", "npz", summary=full_summary) as w:
        w.write(synthetic(3000))
    paths = plot_table(tmp_path / "part.npz", fmt="pdf")
    assert paths == [tmp_path / "part.report.pdf"]
    (want,), _ = full_pdf  # write_plots(synthetic(3000), full_summary, ..., "part", "pdf")
    assert paths[0].read_bytes() == want.read_bytes()


def test_summary_page_names_approach_return_and_joints_at_rest(synthetic, full_summary):
    from orthoglide_cam.plots.report import _issue_lines, _overview_lines

    full_summary["peak_ratio"]["theta1"] = {"speed": 0.0, "acceleration": 0.0, "speed_line": 0,
                                            "acceleration_line": 0}
    full_summary["peak_ratio"]["rho1"]["speed_line"] = 0
    full_summary["violations"] = [dict(full_summary["violations"][0], line=0)]
    over = "\n".join(_overview_lines(synthetic(100), full_summary))
    assert "θ1     does not move" in over and " 0.0 %" not in over
    assert any(ln.startswith("  ρ1") and "approach/return" in ln for ln in over.splitlines())
    assert "verdict          INFEASIBLE" in over
    issues = "\n".join(_issue_lines(full_summary))
    assert "approach/return: rho1 acceleration 14.2 m/s^2 > 13" in issues and "line 0" not in issues
