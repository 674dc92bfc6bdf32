"""What binds the motion (run/binding.py), and what the summary and the terminal say of it."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam import check, read_program, sample
from orthoglide_cam.cli import render
from orthoglide_cam.limits import Ratio
from orthoglide_cam.run.binding import CORNER, NAMES, RAMP, SHARES, BindingTally, binding_index


def test_each_sample_is_bound_by_its_largest_share_or_is_on_a_ramp():
    R = np.zeros((5, len(SHARES)))
    tip = SHARES.index(Ratio.TIP_ACCEL.value)
    R[0, 3] = 0.999  # a joint at its limit
    R[1, 3], R[1, tip] = 0.99, 1.0  # two near their limits: the larger
    R[2, tip] = 1.0  # the tip's acceleration in a blend: the corner
    R[3, 3] = 0.5  # moving, nothing near its limit: a ramp
    moving = np.array([True, True, True, True, False])
    idx = binding_index(R, moving, np.array([False, False, True, False, False]))
    assert [NAMES[k] for k in idx] == [SHARES[3], Ratio.TIP_ACCEL.value, CORNER, RAMP, "at rest"]


def test_the_tally_counts_time_and_the_busiest_lines():
    t = BindingTally()
    t.add(np.array([0, 0, 0, 1]), np.array([7, 7, 9, 4]))
    t.add(np.array([0]), np.array([9]))
    (name, time_s, share, lines), second = t.top(0.5, 2.5)
    assert (name, time_s, share, lines) == (NAMES[0], 2.0, 0.8, (7, 9)) and second[0] == NAMES[1]


@pytest.fixture(scope="module")
def circle():
    return check(sample("paper_circle.ngc")).summary


def test_the_circle_is_held_back_by_the_tip_acceleration(circle):
    """The paper's circle runs at sqrt(a R) < F: the centripetal acceleration binds most of the
    cut (on line 17, the circle), which the feed adherence of 0 % alone does not say."""
    assert circle.feed_adherence < 0.05
    top = circle.binding_cutting[0]
    assert top.limit == Ratio.TIP_ACCEL.value and top.share > 0.5 and 17 in top.lines
    assert sum(b.share for b in circle.binding) <= 1.0 + 1e-12
    assert all(s.limit != RAMP or s.ratio < 0.98 for s in circle.slowed_stretches)
    assert any(s.limit == Ratio.TIP_ACCEL.value and s.ratio >= 0.98 for s in circle.slowed_stretches)


def test_the_terminal_says_what_holds_the_cut_back(circle, capsys):
    render.print_result(circle)
    out = capsys.readouterr().out
    assert "what holds it back (share of the moving time): cartesian acceleration" in out
    assert "below the feed because of (share of the cutting time): cartesian acceleration" in out


def test_a_program_at_its_feed_is_held_back_by_the_feed(capsys):
    s = check(sample("pocket.ngc")).summary
    assert s.binding[0].limit == Ratio.FEED.value and s.binding[0].share > 0.9
    render.print_result(s)
    assert "below the feed because of" not in capsys.readouterr().out


def test_the_summary_records_the_settings_used_and_the_origin():
    s = check(sample("paper_linear.ngc"), origin_m=(0.001, 0.0, -0.002)).summary
    assert s.settings.rate_hz == 1500.0 and s.origin_m == (0.001, 0.0, -0.002)
    assert s.to_dict()["settings"]["rate_hz"] == 1500.0


def test_a_program_never_planned_has_no_peak():
    far = read_program("G21 G90\nG01 X500 Y0 Z-72 F600\nM30\n", name="far.ngc")
    s = check(far).summary
    assert s.samples == 0 and s.peak == (None, "")
