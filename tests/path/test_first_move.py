"""The move from home to the program's first point follows the first motion block's own mode:
a G01 is a feed move at its feed carrying its line (never a rapid into material); a G00 a rapid."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam import Settings, convert
from orthoglide_cam.path import StretchKind

#: The first motion is a G01 at 600 mm/min from home (0, 0, -72) down to (40, 10, -90) mm.
G01_FIRST = "G21 G90 G94\nG01 X40 Y10 Z-90 F600\nG01 X0 Y0 Z-90\nM30\n"
#: The same path, the first motion a G00.
G00_FIRST = "G21 G90 G94\nG00 X40 Y10 Z-90\nG01 X0 Y0 Z-90 F600\nM30\n"
#: A first G01 that only turns the tool (no tip travel): its feed is an angular one.
TURN_FIRST = "G21 G90 G94\nG01 A10 F600\nG01 X10\nM30\n"

FEED_M_S = 0.6 / 60.0
APPROACH_M = float(np.linalg.norm([0.040, 0.010, -0.090 + 0.072]))


def test_a_first_g01_is_a_feed_move_with_its_line(build):
    _, stretches = build(G01_FIRST)
    first = stretches[0]
    assert first.kind == StretchKind.REST and not first.rapid
    assert first.first_line == 2
    assert first.path.feed_tip_m_s[0] == pytest.approx(FEED_M_S)
    assert bool(first.path.cutting[0])
    assert stretches[-1].rapid and stretches[-1].first_line == 0  # the return stays a rapid (line 0)


def test_a_first_g00_stays_a_rapid(build):
    _, stretches = build(G00_FIRST)
    first = stretches[0]
    assert first.kind == StretchKind.REST and first.rapid and first.first_line == 0
    assert not bool(first.path.cutting[0]) and np.isinf(first.path.feed_tip_m_s[0])


def test_a_first_g01_that_only_turns_the_tool_has_an_angular_feed(build):
    _, stretches = build(TURN_FIRST)
    first = stretches[0]
    assert not first.rapid and first.first_line == 2
    assert np.isinf(first.path.feed_tip_m_s[0]) and np.isfinite(first.path.feed_ang_rad_s[0])


@pytest.mark.parametrize("planner", ["optimal", "paper"])
def test_the_approach_of_a_first_g01_runs_at_its_feed(tmp_path, planner):
    """Planned and sampled: the approach's samples carry line 2, the tip never goes faster than
    the programmed 600 mm/min there, so it takes at least length / feed (4.6 s, not 0.2 s)."""
    prog = tmp_path / "g01.ngc"
    prog.write_text(G01_FIRST)
    res = convert(prog, settings=Settings(planner=planner))
    T = res.table
    line = np.asarray(T["line"])
    speed = np.linalg.norm(np.stack([np.asarray(T[c]) for c in ("x_dot_m_s", "y_dot_m_s", "z_dot_m_s")]), axis=0)
    approach = line == 2
    assert approach.any() and line[0] == 2
    assert 0 in set(line[~approach])  # only the return is line 0
    assert speed[approach].max() <= FEED_M_S * (1 + 1e-6)
    dt = float(T["t_s"][1] - T["t_s"][0])
    assert approach.sum() * dt >= APPROACH_M / FEED_M_S * (1 - 1e-3)


def test_the_approach_of_a_first_g00_is_fast(tmp_path):
    prog = tmp_path / "g00.ngc"
    prog.write_text(G00_FIRST)
    T = convert(prog).table
    line = np.asarray(T["line"])
    dt = float(T["t_s"][1] - T["t_s"][0])
    assert line[0] == 0 and (line == 0).sum() * dt < 1.0
