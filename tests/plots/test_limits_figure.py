"""The limits figure: each joint's peak share named with its line, readable on long tables."""

from __future__ import annotations


from .conftest import set_lines

import numpy as np
import pytest

from orthoglide_cam.plots import TableDigest, figure_limits
from orthoglide_cam.plots.limits_figure import JERK_VIEW, PEAK_GID, jerk_ratios
from orthoglide_cam.plots.report import png_bytes


def labels(fig) -> list[str]:
    return [ln.get_label() for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_limits_figure_names_the_peaks_lines(synthetic, full_summary):
    fig = figure_limits(synthetic(3000), full_summary)
    lbs = labels(fig)
    assert "limit (1.0 = 100 %)" in lbs and "speed scale K = 0.5" in lbs
    peaks = [lb for lb in lbs if ": peak " in lb]
    assert len(peaks) == 15 and all(" at line " in lb for lb in peaks)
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


def test_jerk_shares_are_the_change_of_acceleration_from_rest(synthetic):
    t = synthetic(3000)
    t["rho2_ddot_m_s2"][:] = 0.0
    t["rho2_ddot_m_s2"][:2] = 1.0  # from rest: a jump at sample 0, none at 1, one back at 2
    r = jerk_ratios(t, {"rate_hz": 1500.0, "machine": {"joints": {"prismatic_jerk_max_m_s3": 500.0}}})["rho2"]
    assert np.allclose(r[:4], [3.0, 0.0, 3.0, 0.0]) and not r[4:].any()  # 1 m/s^2 x 1500 Hz / 500 m/s^3


def test_jerk_panel_is_clipped_and_marks_the_peaks_beyond(synthetic):
    t = synthetic(200_000)
    t["rho1_ddot_m_s2"][150_000:] += 50.0  # a jump: thousands of percent of the jerk limit
    fig = figure_limits(t, None)
    jerk = fig.axes[2]
    assert jerk.get_ylim()[1] == JERK_VIEW and "jerk" in jerk.get_ylabel()
    dots = [ln for ln in jerk.get_lines() if ln.get_gid() == PEAK_GID]
    rho1 = next(d for d in dots if d.get_label().startswith("ρ1"))
    assert rho1.get_marker() == "^" and rho1.get_ydata()[0] == JERK_VIEW and rho1.get_label().endswith(" %" + " at line 4")
    assert rho1.get_xdata()[0] == t["t_s"][150_000]
    assert any("clipped at 150 %" in x.get_text() for x in jerk.texts)
    assert max(len(ln.get_xdata()) for ln in jerk.get_lines()) < 1000  # envelopes, not 200,000 points


# 12,000 rows in 64 bins (about 190 rows a bin, as 60,000 in 128: the slow tier's): single rows
# added 12,000 times, not 60,000 (2.4 s of CPU)
@pytest.mark.parametrize("n, bins", [(12_000, 64), pytest.param(60_000, 128, marks=pytest.mark.slow)])
def test_a_digest_in_chunks_draws_the_figure_of_the_table_digested_whole(synthetic, n, bins):
    """Whatever the chunks (single rows, pieces shorter or longer than a bin's rows, a few long
    ones), the digest is the whole table's, and so its limits figure."""
    t = synthetic(n)
    t["rho3_ddot_m_s2"][2 * n // 3 + 1:] += 3.0
    whole = TableDigest(max_bins=bins)
    whole.add(t)
    for step in (1, 999, 4096, 17_333 * n // 60_000):
        d = TableDigest(max_bins=bins)
        for i in range(0, len(t), step):
            d.add(t[i:i + step])
        a, b = whole.table(), d.table()
        assert np.array_equal(a.data, b.data) and np.array_equal(a.accel_change, b.accel_change)
    assert len(a) < len(t) // 10  # bounded: the digest keeps a few rows per bin
    # the jerk is the whole table's (each kept row's change from its true predecessor)
    assert np.isclose(jerk_ratios(a)["rho3"].max(), jerk_ratios(t)["rho3"].max(), rtol=1e-9)
    assert png_bytes(figure_limits, a, None) == png_bytes(figure_limits, b, None)
