"""Figures against time: decimated curves and bands that keep their peaks, the machine's limits
drawn, the broken ones always, the tip speed on the cutting feeds' scale."""

from __future__ import annotations

import numpy as np

from .conftest import set_lines

from orthoglide_cam.plots import figure_joints, figure_tip
from orthoglide_cam.plots.draw import LINE_POINTS, rapid_mask, tip_speed_mm_s


def legend_labels(fig) -> list[str]:
    return [ln.get_label() for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def band_max(fig) -> float:
    return max(float(p.vertices[:, 1].max()) for ax in fig.axes for c in ax.collections for p in c.get_paths()
               if len(p.vertices))


def test_long_table_is_decimated_and_keeps_its_spikes(synthetic):
    t = synthetic(400_000)
    t["rho1_ddot_m_s2"][123_457] = 11.0  # a one-sample spike must survive (in the acceleration band)
    t["rho1_dot_m_s"][222_222] = 0.9  # and in a decimated line
    fig = figure_joints(t, None)
    ys = [line.get_ydata() for ax in fig.axes for line in ax.get_lines()]
    assert max(len(y) for y in ys) <= LINE_POINTS + 4
    assert any(np.max(y, initial=0) == 900.0 for y in ys)  # mm/s
    assert band_max(fig) == 11.0


def test_figures_draw_the_summarys_machine(synthetic, full_summary):
    t = synthetic(2000)
    assert "limit ±13 m/s²" in " ".join(legend_labels(figure_joints(t, None)))
    assert "limit ±10 m/s²" in " ".join(legend_labels(figure_joints(t, full_summary)))  # prismatic 10 m/s² there
    joints = " ".join(legend_labels(figure_joints(t, None)))
    assert "limit ±1200 mm/s" in joints and "limit ±3.27 rad/s" in joints  # speeds for people: mm/s
    tip = " ".join(legend_labels(figure_tip(t, None)))
    assert "limit 1200 mm/s" in tip and "range" in tip and "workspace box" in tip and "minimum 0.3" in tip


def _far_box(summary):
    summary["machine"] = {"workspace": {"wrist_centre_min_mm": [-500.0] * 3, "wrist_centre_max_mm": [500.0] * 3}}
    return summary


def test_a_broken_limit_is_always_drawn(synthetic, full_summary):
    """The wrist centre's box far from the data is named off scale, but drawn when broken."""
    t = synthetic(2000)
    ok = _far_box(dict(full_summary, feasible=True, violations=[]))
    assert any("workspace box" in lb and "off scale" in lb for lb in legend_labels(figure_tip(t, ok)))
    bad = _far_box(dict(full_summary, violations=[dict(line=3, quantity="wrist centre y", value=510.0,
                                                        limit=500.0, unit="mm", time_s=1.2)]))
    fig = figure_tip(t, bad)
    drawn = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label().startswith("workspace box")]
    assert drawn and "off scale" not in drawn[0].get_label() and drawn[0].get_ydata()[0] in (-500.0, 500.0)


def test_tip_speed_on_the_cutting_scale(synthetic):
    """Fast approach/return samples (line 0) are drawn apart; the panel's scale is the cutting feed's."""
    t = synthetic(3000)
    t = set_lines(t, np.where(np.arange(len(t)) < 300, 0, t["line"]))
    t["x_dot_m_s"][:300] = 1.0  # 1000 mm/s approach
    v = tip_speed_mm_s(t)
    rapid = rapid_mask(t, v)
    assert rapid[:300].all() and not rapid[300:].any()
    cut = float(v[300:].max())
    fig = figure_tip(t, None)
    ax = next(a for a in fig.axes if a.get_ylabel() == "tip speed [mm/s]")
    assert ax.get_ylim()[1] < 2 * cut < 1000.0
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert any("rapid, approach/return" in lb and "off scale" in lb for lb in labels)
    assert any(lb.startswith("cutting: ≤") for lb in labels)
