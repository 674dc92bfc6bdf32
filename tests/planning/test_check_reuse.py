"""The check of a repaired law takes over the first samples of the check before the repair.

A repair tightens a law where samples were over a limit; before the first grid node whose speed
changed, the repaired law's samples are the old law's to the bit (``checks._same_start``), so the
new check starts where they begin to differ. It must be the check made whole: the same worst
shares, the same samples over a limit, the same kept motion, bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.planning import checks as pchecks
from orthoglide_cam.planning.checks import CHECK_CHUNK, _same_start, check_samples, sample_motion
from orthoglide_cam.planning.grid import build_problem, make_grid
from orthoglide_cam.planning.jerk import jerk_bounds
from orthoglide_cam.planning.laws import FilteredLaw, GridLaw, PlannedStretch, sample_times
from orthoglide_cam.planning.planner import PLAN_MARGIN
from orthoglide_cam.planning.topp import topp

RATE = 1500.0
T0 = 0.0123


@pytest.fixture(scope="module")
def planned(machine, jerk_lim, run_stretch):
    """A run's grid problem, its law, and a repaired law: the intervals of the run's second half
    tightened (as a repair tightens those around samples over a limit)."""
    st = run_stretch(120, tilt_deg=20)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    prob = build_problem(st.path, u, kin, jerk_lim, PLAN_MARGIN)
    jerk_bounds(prob, st.path, kin, jerk_lim)
    x = topp(prob)
    scale = np.ones(u.size - 1)
    scale[u.size // 2 : u.size // 2 + 40] = 0.6
    x2 = topp(prob, scale=scale)
    return st, kin, u, x, x2


def laws(u, x, x2, filtered: bool, jerk_lim):
    make = (lambda xx: FilteredLaw(GridLaw(u, xx), jerk_lim.filter_time_s)) if filtered else (lambda xx: GridLaw(u, xx))
    return make(x), make(x2)


@pytest.mark.parametrize("filtered", [True, False])
def test_the_laws_agree_to_the_bit_before_the_time_found_and_not_after(planned, jerk_lim, filtered):
    st, _, u, x, x2 = planned
    old, new = laws(u, x, x2, filtered, jerk_lim)
    cut = _same_start(old, new)
    assert 0.0 < cut < old.duration
    t = sample_times(T0, min(old.duration, new.duration), RATE)
    before, after = t[t < cut], t[t >= cut]
    ps_old, ps_new = PlannedStretch(st, old, old.duration), PlannedStretch(st, new, new.duration)
    for a, b in zip(sample_motion(ps_old, before), sample_motion(ps_new, before)):
        np.testing.assert_array_equal(a, b)
    # the cut is tight: within the filter's width (or a grid interval) after it, the laws differ
    near = after[after < cut + (jerk_lim.filter_time_s if filtered else 0.0) + 0.05]
    assert not np.array_equal(sample_motion(ps_old, near)[0], sample_motion(ps_new, near)[0])


def test_laws_on_other_nodes_or_filters_share_nothing(planned, jerk_lim):
    st, _, u, x, x2 = planned
    old, new = laws(u, x, x2, True, jerk_lim)
    assert _same_start(old, FilteredLaw(new.base, 2 * jerk_lim.filter_time_s)) == 0.0
    assert _same_start(old, new.base) == 0.0  # a filtered law and a grid law
    assert _same_start(old, FilteredLaw(GridLaw(u * 1.0000001, x2), jerk_lim.filter_time_s)) == 0.0
    assert _same_start(old, FilteredLaw(old.base.scaled(1.1), jerk_lim.filter_time_s)) == 0.0  # time-scaled
    assert _same_start(old, FilteredLaw(GridLaw(u, x.copy()), jerk_lim.filter_time_s)) == np.inf  # the same law


@pytest.mark.parametrize("keep_max", [0, 3 * CHECK_CHUNK + 17, pchecks.CHECK_BLOCK, 10 ** 7])
@pytest.mark.parametrize("filtered", [True, False])
def test_the_check_taken_over_is_the_check_made_whole(planned, jerk_lim, monkeypatch, filtered, keep_max):
    st, kin, u, x, x2 = planned
    monkeypatch.setattr(pchecks, "CHECK_BLOCK", 4 * CHECK_CHUNK)  # several blocks, a repair inside one
    tight = dataclasses.replace(jerk_lim, joint_accel=0.9 * jerk_lim.joint_accel, tip_jerk=0.8 * jerk_lim.tip_jerk)
    old, new = laws(u, x, x2, filtered, jerk_lim)
    ps_old, ps_new = PlannedStretch(st, old, old.duration), PlannedStretch(st, new, new.duration)
    first = check_samples(ps_old, T0, RATE, kin, tight, keep_max=keep_max)
    computed = []
    orig = pchecks._ratio_rows

    def counting(ps, t, *a, **k):
        computed.append(t.size)
        return orig(ps, t, *a, **k)

    monkeypatch.setattr(pchecks, "_ratio_rows", counting)
    got = check_samples(ps_new, T0, RATE, kin, tight, keep_max=keep_max, previous=first)
    n_new = sample_times(T0, new.duration, RATE).size
    assert 0 < sum(computed) < n_new - CHECK_CHUNK  # the first samples were taken over
    computed.clear()
    whole = check_samples(ps_new, T0, RATE, kin, tight, keep_max=keep_max)
    assert sum(computed) == n_new
    assert got.peak == whole.peak and whole.bad_t.size > 0
    np.testing.assert_array_equal(got.bad_t, whole.bad_t)
    np.testing.assert_array_equal(got.bad_worst, whole.bad_worst)
    np.testing.assert_array_equal(got.record.chunks, whole.record.chunks)
    assert got.complete and whole.complete
    _same_blocks(got, whole)


def test_a_check_from_elsewhere_is_not_taken_over(planned, jerk_lim):
    st, kin, u, x, x2 = planned
    old, new = laws(u, x, x2, True, jerk_lim)
    ps_old, ps_new = PlannedStretch(st, old, old.duration), PlannedStretch(st, new, new.duration)
    first = check_samples(ps_old, T0, RATE, kin, jerk_lim)
    whole = check_samples(ps_new, T0 + 1e-3, RATE, kin, jerk_lim)
    moved = check_samples(ps_new, T0 + 1e-3, RATE, kin, jerk_lim, previous=first)  # another start time
    assert moved.peak == whole.peak
    np.testing.assert_array_equal(moved.bad_t, whole.bad_t)


def _same_blocks(got, whole):
    assert [b[0].size for b in got.blocks()] == [b[0].size for b in whole.blocks()]
    for bg, bw in zip(got.samples, whole.samples):
        for a, b in zip(bg[:-1], bw[:-1]):
            np.testing.assert_array_equal(a, b)
        for f in ("q", "qdot", "qddot", "wrist_centre"):
            np.testing.assert_array_equal(getattr(bg[-1], f), getattr(bw[-1], f))


@pytest.mark.parametrize("keep_max", [0, pchecks.CHECK_BLOCK, 10 ** 7])
@pytest.mark.parametrize("filtered", [True, False])
def test_a_check_that_stops_is_the_whole_check_up_to_where_it_stopped(planned, jerk_lim, monkeypatch, filtered,
                                                                       keep_max):
    """``stop_after``: the check stops that long after its first sample over a limit; up to there
    it is the whole check (its shares, its samples over a limit), and the check of a law repaired
    from it, taking over its first samples, is again the check made whole, its kept motion too."""
    st, kin, u, x, x2 = planned
    monkeypatch.setattr(pchecks, "CHECK_BLOCK", 4 * CHECK_CHUNK)
    monkeypatch.setattr(pchecks, "STOP_PIECE", CHECK_CHUNK)
    tight = dataclasses.replace(jerk_lim, joint_accel=0.9 * jerk_lim.joint_accel, tip_jerk=0.8 * jerk_lim.tip_jerk)
    old, new = laws(u, x, x2, filtered, jerk_lim)
    ps_old, ps_new = PlannedStretch(st, old, old.duration), PlannedStretch(st, new, new.duration)
    whole_old = check_samples(ps_old, T0, RATE, kin, tight, keep_max=keep_max)
    assert whole_old.bad_t.size > 1
    stop = 0.1 * (whole_old.bad_t[-1] - whole_old.bad_t[0])
    part = check_samples(ps_old, T0, RATE, kin, tight, keep_max=keep_max, stop_after=stop)
    assert not part.complete
    m = part.record.chunks.shape[0]
    assert 0 < m < whole_old.record.chunks.shape[0]
    np.testing.assert_array_equal(part.record.chunks, whole_old.record.chunks[:m])
    t_end = sample_times(T0, old.duration, RATE)[m * CHECK_CHUNK]
    assert t_end > part.bad_t[0] + stop  # it stopped after stop_after, no sooner
    assert t_end <= part.bad_t[0] + stop + CHECK_CHUNK / RATE + 1e-12  # within a piece of it
    np.testing.assert_array_equal(part.bad_t, whole_old.bad_t[whole_old.bad_t < t_end])
    # a repaired law's check from the stopped one: the whole check's
    got = check_samples(ps_new, T0, RATE, kin, tight, keep_max=keep_max, previous=part)
    whole = check_samples(ps_new, T0, RATE, kin, tight, keep_max=keep_max)
    assert got.complete and got.peak == whole.peak
    np.testing.assert_array_equal(got.bad_t, whole.bad_t)
    np.testing.assert_array_equal(got.record.chunks, whole.record.chunks)
    _same_blocks(got, whole)
    # and a check that stops has found samples over a limit: one that finds none is complete
    loose = dataclasses.replace(jerk_lim, tip_jerk=1e3 * jerk_lim.tip_jerk, ang_jerk=1e3 * jerk_lim.ang_jerk,
                                joint_jerk=1e3 * jerk_lim.joint_jerk)
    for lim in (jerk_lim, loose):
        c = check_samples(ps_new, T0, RATE, kin, lim, keep_max=keep_max, stop_after=1e-3)
        assert c.complete or c.bad_t.size > 0
        if c.bad_t.size == 0:
            assert c.complete and c.peak == check_samples(ps_new, T0, RATE, kin, lim, keep_max=keep_max).peak
