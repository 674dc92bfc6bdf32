"""Runs in pieces: window by window (RunPlanner), or joined whole (WholeRunPlanner)."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.path import Stretch, StretchKind
from orthoglide_cam.planning import RunPlanner, WholeRunPlanner, _kernel, join_paths, plan_stretch


def _pieces(stretches, window_rows):
    pieces = [s for s in stretches(150, feed_mm_min=6000.0, window_rows=window_rows) if s.kind == StretchKind.RUN]
    assert len(pieces) > 3 and pieces[0].more and not pieces[-1].more
    return pieces


def test_windows_join_at_the_committed_speed(machine, lim, stretches):
    pieces = _pieces(stretches, 20)
    args = dict(lim=lim, rate_hz=machine.rate_hz, leg_length_m=machine.leg_length_m)
    rp = RunPlanner(tool_length_m=pieces[0].tool_length_m, t0=0.0, **args)
    segments = [ps for st in pieces for ps in rp.push(st)]
    assert len(segments) >= 3
    for a, b in zip(segments[:-1], segments[1:]):
        assert a.law.u[-1] == b.law.u[0] and a.law.x[-1] == b.law.x[0] > 0
    assert segments[0].law.x[0] == 0 and segments[-1].law.x[-1] == 0
    whole = plan_stretch(Stretch(StretchKind.RUN, join_paths(pieces)[0], pieces[0].tool_length_m),
                         planner="optimal", t0=0.0, **args)
    assert sum(ps.duration for ps in segments) == pytest.approx(whole.duration, rel=1e-3)


@pytest.mark.skipif(_kernel.kernel is None, reason="numba not installed: only the reference engine")
def test_windows_are_the_same_with_the_reference_engine(machine, lim, stretches):
    pieces = _pieces(stretches, 25)
    laws = []
    for engine in ("compiled", "numpy"):
        rp = RunPlanner(lim=lim, rate_hz=machine.rate_hz, leg_length_m=machine.leg_length_m,
                        tool_length_m=pieces[0].tool_length_m, t0=0.0, engine=engine)
        laws.append([ps.law for st in pieces for ps in rp.push(st)])
    assert len(laws[0]) == len(laws[1])
    for a, b in zip(*laws):
        assert np.array_equal(a.u, b.u)
        np.testing.assert_allclose(a.x, b.x, rtol=1e-9, atol=1e-12)


def test_the_paper_planner_plans_the_pieces_whole(machine, lim, stretches):
    pieces = _pieces(stretches, 30)
    args = dict(lim=lim, rate_hz=machine.rate_hz, leg_length_m=machine.leg_length_m)
    wp = WholeRunPlanner(tool_length_m=pieces[0].tool_length_m, t0=0.25, **args)
    out = [wp.push(st) for st in pieces]
    assert all(o == [] for o in out[:-1]) and len(out[-1]) == 1
    whole = plan_stretch(Stretch(StretchKind.RUN, join_paths(pieces)[0], pieces[0].tool_length_m), planner="paper",
                         t0=0.25, **args)
    assert out[-1][0].duration == whole.duration and out[-1][0].gamma == whole.gamma
