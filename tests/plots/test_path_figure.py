"""The path figure: blends and slowed corners marked from the summary."""

from __future__ import annotations

from orthoglide_cam.plots import figure_path


def test_path_marks_blends_and_slowed_corners(synthetic, full_summary):
    fig = figure_path(synthetic(3000), full_summary)
    labels = {c.get_label() for ax in fig.axes for c in ax.collections}
    assert {"blend (2)", "slowed corner (1)", "start", "end"} <= labels
    assert any("blends: 3" in tx.get_text() and "slowed corners: 1" in tx.get_text() for tx in fig.axes[1].texts)


def test_path_of_a_resting_table(synthetic):
    t = synthetic(1)
    assert figure_path(t, None).axes
