"""Figures' layouts made ahead of their data (draw.prebuild, as a drawing process does while the
conversion runs): the same files as layouts made with the figure, each layout used once."""

from __future__ import annotations

import pytest

from orthoglide_cam.plots import draw
from orthoglide_cam.plots.report import FIGURE_BUILDERS, FIGURES, LAYOUTS, pdf_bytes, png_bytes


@pytest.fixture
def pool(monkeypatch):
    ready: dict = {}
    monkeypatch.setattr(draw, "_READY", ready)
    return ready


def test_every_figure_has_a_layout():
    assert set(LAYOUTS) == set(FIGURES)


@pytest.mark.xdist_group("reference_pngs")
@pytest.mark.parametrize("name", FIGURES)
def test_a_figure_drawn_on_its_layout_made_ahead_is_the_same_file(pool, synthetic, full_summary, reference_pngs,
                                                                 name):
    """The file of the figure drawn on a layout made ahead, and then on a new one (none left), is
    the file drawn without layouts made ahead: the fixture's (write_plots of the same table and
    summary, its PNG file png_bytes' bytes, drawn in a process that made no layout ahead)."""
    synthetic = synthetic()
    (want,) = [p.read_bytes() for p in reference_pngs if p.name == f"p.{name}.png"]
    draw.prebuild({name: LAYOUTS[name]})
    made = pool[name][0]
    fig = made[0]
    assert fig.axes and all(len(ax.xaxis.majorTicks) > 1 for ax in fig.axes)  # (its ticks made too)
    got = FIGURE_BUILDERS[name](synthetic, full_summary)
    assert got is fig and pool[name] == []  # (taken, once)
    assert png_bytes(lambda *_: got, synthetic, full_summary) == want
    assert png_bytes(FIGURE_BUILDERS[name], synthetic, full_summary) == want  # (none left: a new one)


@pytest.mark.xdist_group("full_pdf")
def test_the_report_drawn_on_layouts_made_ahead_is_the_same_file(pool, synthetic, full_summary, full_pdf):
    """The report drawn on layouts made ahead is the fixture's file (write_plots of the same table
    and summary, its bytes pdf_bytes', drawn without layouts made ahead); every layout used."""
    synthetic = synthetic()
    (path,), _ = full_pdf
    want = path.read_bytes()
    draw.prebuild(LAYOUTS)
    assert pdf_bytes(FIGURE_BUILDERS, synthetic, full_summary) == want
    assert all(v == [] for v in pool.values())
