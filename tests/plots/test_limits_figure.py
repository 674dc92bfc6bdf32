"""The limits figure: each joint's peak share named with its line, readable on long tables."""

from __future__ import annotations


from .conftest import set_lines

from orthoglide_cam.plots import figure_limits
from orthoglide_cam.plots.limits_figure import PEAK_GID


def labels(fig) -> list[str]:
    return [ln.get_label() for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_limits_figure_names_the_peaks_lines(synthetic, full_summary):
    fig = figure_limits(synthetic(3000), full_summary)
    lbs = labels(fig)
    assert "limit (1.0 = 100 %)" in lbs and "speed scale K = 0.5" in lbs
    peaks = [lb for lb in lbs if ": peak " in lb]
    assert len(peaks) == 10 and all(" at line " in lb for lb in peaks)
    assert all("share of limit" in ax.get_ylabel() and "[1]" not in ax.get_ylabel() for ax in fig.axes)


def test_line_0_and_a_joint_at_rest(synthetic):
    t = synthetic(3000)
    t["theta1_dot_rad_s"][:] = 0.0
    t["theta1_ddot_rad_s2"][:] = 0.0
    t = set_lines(t, 0)
    lbs = labels(figure_limits(t, None))
    assert "θ1: does not move" in lbs
    assert not any("θ1: peak" in lb for lb in lbs) and not any("line 0" in lb for lb in lbs if "peak" in lb)
    assert any(lb.startswith("ρ1: peak") and lb.endswith("at approach/return") for lb in lbs)


def test_long_acceleration_panel_is_a_band_with_every_peak_on_top(synthetic):
    t = synthetic(200_000)
    t["rho2_ddot_m_s2"][150_001] = 12.0
    fig = figure_limits(t, None)
    acc = fig.axes[1]
    assert len(acc.collections) >= 5  # one envelope band per joint, not 200,000-point lines
    assert max(len(ln.get_xdata()) for ln in acc.get_lines()) < 1000
    dots = [ln for ln in acc.get_lines() if ln.get_gid() == PEAK_GID]
    assert len(dots) == 5 and all(d.get_zorder() >= 10 and not d.get_clip_on() for d in dots)
    rho2 = next(d for d in dots if d.get_label().startswith("ρ2"))
    assert rho2.get_ydata()[0] == 12.0 / 13.0 and rho2.get_xdata()[0] == t["t_s"][150_001]
