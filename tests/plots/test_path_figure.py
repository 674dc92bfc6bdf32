"""The path figure: colour scale of the cutting feeds, rapids apart, blends and slowed corners marked."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.plots import figure_path
from orthoglide_cam.plots.draw import tip_speed_mm_s


def test_path_marks_blends_and_slowed_corners(synthetic, full_summary):
    fig = figure_path(synthetic(3000), full_summary)
    labels = {c.get_label() for ax in fig.axes for c in ax.collections}
    assert {"blend (2)", "slowed corner (1)", "start", "end"} <= labels
    assert any("blends: 3" in tx.get_text() and "slowed corners: 1" in tx.get_text() for tx in fig.axes[1].texts)


def test_corners_as_the_api_gives_them(synthetic, full_summary):
    """Summary.to_dict() keeps tuples: the corners were silently not drawn from convert."""
    full_summary["corners"] = tuple(full_summary["corners"])
    labels = {c.get_label() for ax in fig_axes(figure_path(synthetic(3000), full_summary)) for c in ax.collections}
    assert {"blend (2)", "slowed corner (1)"} <= labels


def fig_axes(fig):
    return fig.axes


def test_colour_scale_spans_the_cutting_feeds(synthetic):
    t = synthetic(3000)
    t["line"][:300] = 0  # a fast approach: drawn apart, thin grey
    t["x_dot_m_s"][:300] = 1.0
    fig = figure_path(t, None)
    ax2 = fig.axes[1]
    (cut,) = [c for c in ax2.collections if c.get_gid() == "cutting"]
    (rapid,) = [c for c in ax2.collections if c.get_gid() == "rapid"]
    assert cut.norm.vmax == float(tip_speed_mm_s(t)[300:].max()) and cut.norm.vmin == 0.0
    assert np.allclose(rapid.get_colors()[0][:3], 0.6) and rapid.get_linewidths()[0] < cut.get_linewidths()[0]


def test_path_of_a_resting_table(synthetic):
    t = synthetic(1)
    assert figure_path(t, None).axes
