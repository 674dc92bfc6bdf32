"""The paper's planner: the quintic's duration, the time scaling."""

from __future__ import annotations

import math

import numpy as np

from orthoglide_cam.limits import Ratio
from orthoglide_cam.planning import PlannedStretch, QuinticLaw, plan_stretch, quintic_duration
from orthoglide_cam.planning.checks import SampleCheck
from orthoglide_cam.planning.paper import gamma_scale


def test_quintic_duration_respects_each_limit():
    D_T, D_R = 0.4, 0.3
    tf = quintic_duration(D_T, D_R, 1.2, 11.77, 3.27, 270.0)
    assert 15 / 8 * D_T / tf <= 1.2 + 1e-12
    assert 10 / math.sqrt(3) * D_T / tf**2 <= 11.77 + 1e-12
    assert 15 / 8 * D_R / tf <= 3.27 + 1e-12
    # and it is the smallest such time: one of them is tight
    assert min(abs(15 / 8 * D_T / tf - 1.2), abs(10 / math.sqrt(3) * D_T / tf**2 - 11.77)) < 1e-9


def test_time_scaling_ends_when_samples_creep_up():
    """If each scaling recovers only half of the excess at the new samples (a peak between
    samples), the later rounds overshoot so that it still ends within its 8 rounds."""
    need = 1.00025
    seen = []

    def check(ps):
        seen.append(ps.gamma)
        ratio = math.sqrt(need / ps.gamma) if ps.gamma < need else 1.0
        return SampleCheck(peak={Ratio.FEED: ratio}, bad_t=np.zeros(0), bad_worst=np.zeros(0))

    ps = PlannedStretch(None, QuinticLaw(1.0, 1.0), 1.0)
    gamma_scale(ps, check)
    assert need <= ps.gamma < need * 1.001 and len(seen) <= 8


def test_the_paper_planner_scales_a_run_within_the_joint_limits(machine, lim, run_stretch):
    st = run_stretch(60, tilt_deg=25)
    ps = plan_stretch(st, planner="paper", lim=lim, rate_hz=machine.rate_hz, t0=0.0, leg_length_m=machine.leg_length_m)
    cartesian = plan_stretch(st, planner="paper", lim=lim, rate_hz=machine.rate_hz, t0=0.0,
                             leg_length_m=machine.leg_length_m, joints=False)
    assert ps.gamma > 1.0 and cartesian.gamma == 1.0
    assert math.isclose(ps.duration, cartesian.duration * ps.gamma, rel_tol=1e-12)
