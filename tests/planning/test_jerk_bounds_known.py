"""The jerk bounds of a refined grid take over those of the grid before the refinement where an
interval was not split (``jerk_bounds(..., known=)``): the same node bounds, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.planning.grid import build_problem, make_grid, refine_problem
from orthoglide_cam.planning.jerk import jerk_bounds
from orthoglide_cam.planning.planner import PLAN_MARGIN
from orthoglide_cam.planning.topp import topp


@pytest.mark.parametrize("joints", [True, False])
@pytest.mark.parametrize("first", [0, 40])
def test_bounds_taken_over_from_the_grid_before_refinement_are_the_bounds_made_whole(machine, jerk_lim, run_stretch,
                                                                                      joints, first):
    st = run_stretch(80, tilt_deg=25)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m) if joints else None
    prob = build_problem(st.path, make_grid(st.path), kin, jerk_lim, PLAN_MARGIN)
    rates = jerk_bounds(prob, st.path, kin, jerk_lim, first=first)
    assert rates is not None and rates.per_interval.size == prob.du.size - max(first - 1, 0)
    x = topp(prob)
    finer = refine_problem(prob, x, st.path, kin, jerk_lim, PLAN_MARGIN, first_interval=max(first - 1, 0))
    assert finer is not None and finer.u.size > prob.u.size
    whole = refine_problem(prob, x, st.path, kin, jerk_lim, PLAN_MARGIN, first_interval=max(first - 1, 0))
    for f in (finer, whole):
        f.xmax[:first] = prob.xmax[:first]
    got = jerk_bounds(finer, st.path, kin, jerk_lim, first=first, known=rates)
    ref = jerk_bounds(whole, st.path, kin, jerk_lim, first=first)
    np.testing.assert_array_equal(finer.xmax, whole.xmax)
    np.testing.assert_array_equal(got.per_interval, ref.per_interval)
    kept = np.isin(finer.u[:-1], prob.u) & np.isin(finer.u[1:], prob.u)
    assert kept.sum() > 0 and (~kept).sum() > 0  # some taken over, some computed


def test_without_jerk_limits_nothing_is_computed(machine, lim, run_stretch):
    st = run_stretch()
    prob = build_problem(st.path, make_grid(st.path), None, lim, PLAN_MARGIN)
    before = prob.xmax.copy()
    assert jerk_bounds(prob, st.path, None, lim) is None
    np.testing.assert_array_equal(prob.xmax, before)
