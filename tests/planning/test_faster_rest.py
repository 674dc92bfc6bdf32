"""A rest-to-rest move takes the quintic where it is faster (``planner.faster_rest``): where the
quintic's first check already scales it past the optimal law, it is not scaled and checked again;
the choice is the one made scaling it to the end."""

from __future__ import annotations

from functools import partial

import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.path import StretchKind
from orthoglide_cam.planning import planner as P
from orthoglide_cam.planning.checks import check_samples
from orthoglide_cam.planning.laws import PlannedStretch
from orthoglide_cam.planning.paper import gamma_scale, paper_rest_law


def reference(ps, lim, check):
    """faster_rest as it was: the quintic scaled to the end whenever it starts faster."""
    quintic = paper_rest_law(ps.stretch, lim)
    if not quintic.duration < ps.duration:
        return ps
    alt = PlannedStretch(ps.stretch, quintic, quintic.duration)
    gamma_scale(alt, check)
    return alt if alt.duration < ps.duration else ps


@pytest.mark.parametrize("feed", [300.0, 3000.0, 20000.0])
def test_the_choice_is_the_choice_made_scaling_the_quintic_to_the_end(machine, jerk_lim, stretches, feed):
    rests = [s for s in stretches(14, feed_mm_min=feed, exact_stop=True) if s.kind == StretchKind.REST]
    assert len(rests) >= 5
    calls = {"checks": 0}
    for st in rests:
        kin = Kinematics(machine.leg_length_m, st.tool_length_m)
        base = partial(check_samples, t0=0.0, rate_hz=machine.rate_hz, kin=kin, lim=jerk_lim)

        def check(ps, **k):
            calls["checks"] += 1
            return base(ps, **k)

        prob, x = P.optimal_problem(st.path, kin, jerk_lim)
        ps = P._checked(st, prob, x, base, "auto", jerk_lim)
        got, ref = P.faster_rest(ps, jerk_lim, check), reference(ps, jerk_lim, base)
        assert type(got.law) is type(ref.law) and got.duration == ref.duration and got.gamma == ref.gamma
    assert calls["checks"] > 0


@pytest.mark.parametrize("feed", [300.0, 3000.0, 20000.0])
def test_repairs_stopped_once_the_quintic_is_faster_make_the_same_choice(machine, jerk_lim, stretches, feed, monkeypatch):
    """``_checked_rest`` stops the optimal law's repairs once the quintic, checked and scaled, is
    faster than the law so far: the same law as repairing to the end and choosing then."""
    rests = [s for s in stretches(14, feed_mm_min=feed, exact_stop=True) if s.kind == StretchKind.REST]
    stopped = []
    beats = P._Quintic.beats
    monkeypatch.setattr(P._Quintic, "beats", lambda q, ps: stopped.append(beats(q, ps)) or stopped[-1])
    for st in rests:
        kin = Kinematics(machine.leg_length_m, st.tool_length_m)
        check = partial(check_samples, t0=0.0, rate_hz=machine.rate_hz, kin=kin, lim=jerk_lim)
        prob, x = P.optimal_problem(st.path, kin, jerk_lim)
        ref = P.faster_rest(P._checked(st, prob, x.copy(), check, "auto", jerk_lim), jerk_lim, check)
        got = P._checked_rest(st, prob, x.copy(), check, "auto", jerk_lim)
        assert type(got.law) is type(ref.law) and got.duration == ref.duration and got.gamma == ref.gamma
    assert any(stopped)  # (the repairs were stopped early on some moves)
