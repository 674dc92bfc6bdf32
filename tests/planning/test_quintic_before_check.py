"""``planner._checked`` asks the quintic before it checks a repaired law: a law the quintic beats
is not checked (whatever its check found, the quintic would be chosen); the choice is the one
made checking every law and choosing at the end (``test_faster_rest``)."""

from __future__ import annotations

from functools import partial

import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.path import StretchKind
from orthoglide_cam.planning import planner as P
from orthoglide_cam.planning.checks import check_samples
from orthoglide_cam.planning.laws import FilteredLaw, QuinticLaw


@pytest.mark.parametrize("feed", [3000.0, 20000.0])
def test_no_law_the_quintic_beats_is_checked(machine, jerk_lim, stretches, feed):
    """Where the quintic wins once the optimal law is repaired, the repaired law it beats is not
    checked: every optimal law checked is at most as long as the quintic chosen."""
    rests = [s for s in stretches(14, feed_mm_min=feed, exact_stop=True) if s.kind == StretchKind.REST]
    after_repair = 0
    for st in rests:
        kin = Kinematics(machine.leg_length_m, st.tool_length_m)
        base = partial(check_samples, t0=0.0, rate_hz=machine.rate_hz, kin=kin, lim=jerk_lim)
        checked = []

        def check(ps, checked=checked, base=base, **k):
            checked.append(ps)
            return base(ps, **k)

        prob, x = P.optimal_problem(st.path, kin, jerk_lim)
        first = P.grid_law(prob.u, x, jerk_lim).duration
        got = P._checked_rest(st, prob, x, check, "auto", jerk_lim)
        filtered = [ps for ps in checked if isinstance(ps.law, FilteredLaw)]
        assert filtered and filtered[0].duration == first  # (the optimal law as planned: always checked)
        if isinstance(got.law, QuinticLaw):
            assert all(ps.duration <= got.duration for ps in filtered)
            after_repair += got.duration >= first  # (it could not beat the law as planned)
    assert after_repair > 0
