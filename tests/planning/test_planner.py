"""Planning stretches: every sample within every limit; groups of rest-to-rest stretches."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.limits import Ratio
from orthoglide_cam.path import Stretch, StretchKind
from orthoglide_cam.planning import (GROUP_STRETCHES, PlanningError, check_samples, groupable, joins_group,
                                     plan_rests, plan_stretch, plan_within_reach)


def test_every_sample_within_limits_after_planning(machine, lim, run_stretch):
    st = run_stretch(60, tilt_deg=25)
    ps = plan_stretch(st, planner="optimal", lim=lim, rate_hz=1500.0, t0=0.123, leg_length_m=machine.leg_length_m)
    chk = check_samples(ps, 0.123, 1500.0, Kinematics(machine.leg_length_m, st.tool_length_m), lim)
    assert chk.bad_t.size == 0
    assert max(chk.peak.values()) <= 1.0
    assert chk.peak[Ratio.JOINT_ACCEL] > 0.9 or chk.peak[Ratio.TIP_ACCEL] > 0.9  # and the limits are used


def test_a_group_is_planned_as_each_alone(machine, lim, stretches):
    """Rest-to-rest stretches planned together get, each, the law it gets alone (a node at rest
    decouples the passes), from its own start time."""
    group = [s for s in stretches(30, exact_stop=True) if groupable(s)]
    assert len(group) > 20 and all(s.kind == StretchKind.REST for s in group)
    args = dict(lim=lim, rate_hz=machine.rate_hz, leg_length_m=machine.leg_length_m)
    together = plan_rests(group, t0=0.5, **args)
    t0 = 0.5
    for st, ps in zip(group, together):
        alone = plan_stretch(st, planner="optimal", t0=t0, **args)
        assert ps.stretch.path.u0[0] > 0 or st is group[0]  # (a part of the joined path)
        np.testing.assert_allclose(ps.law.x, alone.law.x, rtol=1e-9, atol=1e-12)
        assert ps.duration == pytest.approx(alone.duration, rel=1e-9)
        t0 += ps.duration


def test_which_stretches_join_a_group(stretches):
    group = [s for s in stretches(GROUP_STRETCHES + 3, exact_stop=True) if groupable(s)]
    tool = group[0].tool_length_m
    assert not groupable(Stretch(StretchKind.DWELL, None, tool))
    assert not groupable(Stretch(StretchKind.RUN, group[0].path, tool, more=True))  # a piece of a long run
    assert joins_group([], group[0]) and joins_group(group[:3], group[3])
    assert not joins_group(group[:GROUP_STRETCHES], group[GROUP_STRETCHES])  # full
    assert not joins_group(group[:3], Stretch(StretchKind.REST, group[3].path, tool + 0.01))


def test_within_reach_falls_back_to_the_cartesian_limits(machine, lim, run_stretch):
    """A tool too long for the legs: the stretch is still planned, on the Cartesian limits."""
    st = run_stretch(20)
    far = Stretch(st.kind, st.path, 5.0)
    args = dict(planner="optimal", lim=lim, rate_hz=machine.rate_hz, t0=0.0, leg_length_m=machine.leg_length_m)
    ps = plan_within_reach(far, **args)
    assert ps.duration > 0
    assert ps.duration == plan_stretch(far, joints=False, **args).duration


def test_the_grid_bound_reaches_the_planner(machine, lim, run_stretch):
    with pytest.raises(PlanningError, match="grid intervals"):
        plan_stretch(run_stretch(), planner="optimal", lim=lim, rate_hz=machine.rate_hz, t0=0.0,
                     leg_length_m=machine.leg_length_m, max_grid_intervals=10)
