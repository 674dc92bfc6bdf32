"""Figures against time: decimated curves that keep their peaks, the machine's limits drawn."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.plots import figure_joints, figure_limits, figure_tip
from orthoglide_cam.plots.digest import MAX_POINTS


def legend_labels(fig) -> list[str]:
    return [ln.get_label() for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_long_table_is_decimated(synthetic):
    t = synthetic(400_000)
    t["rho1_ddot_m_s2"][123_457] = 11.0  # a one-sample spike must survive decimation
    fig = figure_joints(t, None)
    ys = [line.get_ydata() for ax in fig.axes for line in ax.get_lines()]
    assert max(len(y) for y in ys) <= MAX_POINTS + 4
    assert any(np.max(y, initial=0) == 11.0 for y in ys)


def test_figures_draw_the_summarys_machine(synthetic, full_summary):
    t = synthetic(2000)
    assert "limit ±13 m/s²" in " ".join(legend_labels(figure_joints(t, None)))
    assert "limit ±10 m/s²" in " ".join(legend_labels(figure_joints(t, full_summary)))  # prismatic 10 m/s² there
    tip = " ".join(legend_labels(figure_tip(t, None)))
    assert "limit 1.2 m/s" in tip and "range" in tip


def test_limits_figure_names_the_peaks_lines(synthetic, full_summary):
    labels = legend_labels(figure_limits(synthetic(3000), full_summary))
    assert "limit (1.0)" in labels and "speed scale K = 0.5" in labels
    peaks = [lb for lb in labels if ": peak " in lb]
    assert len(peaks) == 10 and all(" at line " in lb for lb in peaks)
