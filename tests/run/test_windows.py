"""Long programs in windows, end to end: the path built a window of rows at a time, long runs
planned window by window (``PathBuilder.iter_stretches``, ``planning.RunPlanner``), the table the
same as the one planned whole. (The geometry alone: tests/path/test_builder.py; the windows'
joins: tests/planning/test_windows.py.)"""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.machine import default_machine
from orthoglide_cam.planning import RunPlanner, _kernel
from orthoglide_cam.run import Settings, run
from programs import convert_text, zigzag

def _independent_check(T, machine):
    assert np.isfinite(T.data).all()
    dt = np.diff(T["t_s"])
    np.testing.assert_allclose(dt, 1.0 / machine.rate_hz, rtol=0, atol=1e-9)
    assert np.all(np.abs(T.q_dot) <= machine.joint_speed_max * (1 + 1e-9))
    assert np.all(np.abs(T.q_ddot) <= machine.joint_accel_max * (1 + 1e-9))
    # no jump in speed anywhere (a window joined at the wrong speed would show here): the joint
    # speeds change by no more than the largest acceleration allows over a sample, with room for
    # the acceleration's change between samples
    assert np.all(np.abs(np.diff(T.q_dot, axis=0)) <= 1.5 * machine.joint_accel_max * dt[:, None] + 1e-12)


@pytest.mark.parametrize("jerk_limit, rel", [(False, 2e-3), (True, 1e-2)])
def test_windowed_plan_holds_every_limit_and_matches_the_whole(machine, jerk_limit, rel):
    """Within 0.2 % of the run planned whole; with the jerk limited, 1 %: a window lowers the
    bounds of its new piece only (the erosion of the part before it does not see the piece),
    and repairs across joins are local to the held segment."""
    text = zigzag(600, step_mm=1.0, feed_mm_min=6000.0, tilt_deg=10.0)
    whole_res, whole_T = convert_text(text, jerk_limit=jerk_limit)
    res, T = convert_text(text, tuning=dict(window_rows=37), jerk_limit=jerk_limit)
    assert res.feasible and whole_res.feasible
    _independent_check(T, machine)
    s, w = res.summary, whole_res.summary
    assert s.stretches == w.stretches and s.blends == w.blends
    assert s.cycle_time_s == pytest.approx(w.cycle_time_s, rel=rel)
    assert s.feed_adherence == pytest.approx(w.feed_adherence, abs=5 * rel)
    if jerk_limit:
        assert max(r.jerk for r in s.jerk_ratio.values()) <= 1.0 + 1e-9


@pytest.mark.parametrize("points, arc_rad", [(1000, 0.25), pytest.param(2000, 0.5, marks=pytest.mark.slow)])
def test_a_stopping_distance_longer_than_the_window(monkeypatch, machine, points, arc_rad):
    """Tiny steps at a high feed on a gentle curve: a piece is much shorter than the stopping
    distance, so the window grows to MAX_WINDOW_PIECES and commits its first half anyway
    (slower than planned whole, still safe). The fast tier's curve is half the slow tier's, with
    the same steps (0.025 mm) and corners: 38 forced commits, 77 on the whole one."""
    th = np.linspace(0.0, arc_rad, points)
    pts = np.column_stack([-100 + 100 * np.sin(th), -60 + 40 * (1 - np.cos(th))])
    text = ("G21 G90 G64 P0.01\nG00 X%.4f Y%.4f Z-150\nG01 F30000\n" % tuple(pts[0])
            + "".join("X%.4f Y%.4f\n" % tuple(p) for p in pts[1:]) + "M30\n")
    planners = []
    init = RunPlanner.__init__

    def spy(self, *args, **kw):
        init(self, *args, **kw)
        planners.append(self)

    monkeypatch.setattr(RunPlanner, "__init__", spy)
    # Without the jerk limits (with them, a segment must also last twice the filter's 20 ms: the
    # window then grows on its own, and commits are forced less often; checked just below).
    res, T = convert_text(text, tuning=dict(window_rows=10), jerk_limit=False)
    assert sum(p.forced for p in planners) >= 10
    assert res.feasible, res.summary.violations[:3]
    _independent_check(T, machine)
    assert np.linalg.norm(T.pose_dot[:, :3], axis=1).max() > 1.0  # it does run fast: 1.2 m/s
    jerk, _ = convert_text(text, tuning=dict(window_rows=10))
    assert jerk.feasible and max(r.jerk for r in jerk.summary.jerk_ratio.values()) <= 1.0 + 1e-9
    # The polyline's 2,000 corners of 0.014 deg, 0.025 mm apart, each a blend of 0.0125 mm: along
    # them the curvature swings between 0 and twice the curve's every 0.025 mm, so at 0.5 m/s the
    # tip's acceleration would change by metres per second squared from one sample to the next;
    # within the jerk limits the run is about 3 times slower (2.5 on the half curve, whose start
    # and stop weigh more; a program that wants this curve at speed should give it as arcs, or as
    # fewer, longer moves).
    assert res.summary.cycle_time_s < jerk.summary.cycle_time_s < 4.0 * res.summary.cycle_time_s


def test_windowed_plan_is_the_same_with_the_reference_engine(machine):
    if _kernel.kernel is None:
        pytest.skip("numba not installed: only the reference engine")
    text = zigzag(120, step_mm=1.0, feed_mm_min=6000.0)
    # (without the jerk limits: with them, a repair decided on a share within an ulp of 1 may
    # go either way, and the laws part; both engines then keep every limit, below)
    a = convert_text(text, tuning=dict(window_rows=25), jerk_limit=False)[1]
    b = convert_text(text, tuning=dict(window_rows=25, engine="numpy"), jerk_limit=False)[1]
    assert len(a) == len(b)
    np.testing.assert_allclose(a.data, b.data, rtol=0, atol=1e-9)
    ra, _ = convert_text(text, tuning=dict(window_rows=25))
    rb, _ = convert_text(text, tuning=dict(window_rows=25, engine="numpy"))
    assert ra.feasible and rb.feasible
    assert ra.summary.cycle_time_s == pytest.approx(rb.summary.cycle_time_s, rel=1e-2)


def test_the_paper_planner_plans_long_runs_whole(machine):
    """Its time scaling slows a whole run by its worst sample: the pieces are joined first, and
    the table is the one of the run built whole (to round-off: the joined pieces' u differs from
    the whole run's in the last bits, which the accelerations, differences of x over short
    intervals, magnify)."""
    text = zigzag(200, step_mm=1.0, feed_mm_min=6000.0)
    whole_res, whole_T = convert_text(text, planner="paper")
    res, T = convert_text(text, planner="paper", tuning=dict(window_rows=30))
    assert res.summary.time_scaled_stretches == whole_res.summary.time_scaled_stretches >= 1
    assert len(T) == len(whole_T)
    for col in ("t_s", "line"):
        np.testing.assert_allclose(T[col], whole_T[col], rtol=0, atol=1e-9)
    for group in ("pose", "q"):
        np.testing.assert_allclose(getattr(T, group), getattr(whole_T, group), rtol=0, atol=1e-9)
    for group in ("pose_dot", "pose_ddot", "q_dot", "q_ddot"):
        np.testing.assert_allclose(getattr(T, group), getattr(whole_T, group), rtol=1e-4, atol=1e-6)


def test_a_repair_just_after_a_join_slows_the_segment_before_it(machine):
    """Tiny windows put joins everywhere; a sample over a limit just after one needs the speed at
    the join lowered: the held segment before it is planned again to end slower (found by review:
    this used to be an error)."""
    text = zigzag(200, step_mm=1.0, feed_mm_min=3000.0)
    # (the cycle's band: without the jerk limits the windows' law is the whole run's; with them,
    # the repairs act segment by segment and the joins move where they land, which moves the
    # cycle either way, docs/planning.md "Long runs": 15.17 s in windows against 15.54 s whole on
    # one processor, within 2 % on another. Slower is what windows must not cost much.)
    for jerk_limit, slower, faster in ((False, 5e-3, 5e-3), (True, 2e-2, 5e-2)):
        whole = convert_text(text, jerk_limit=jerk_limit)[0]
        res, T = convert_text(text, tuning=dict(window_rows=5), jerk_limit=jerk_limit)
        assert res.feasible and whole.feasible
        _independent_check(T, machine)
        ratio = res.summary.cycle_time_s / whole.summary.cycle_time_s
        assert 1.0 - faster <= ratio <= 1.0 + slower, (jerk_limit, ratio)


def test_a_run_leaving_the_legs_reach_between_nodes_is_infeasible_in_windows_too():
    """An arc that leaves the legs' reach by a few nanometres between grid nodes: reported as
    infeasible, windowed or not (found by review: windowed, the error escaped)."""
    text = ("G21 G90 G94 G64 P0.02\nG00 X0 Y-6 Z-120 A0 B0\nG01 F3000\nG01 X0 Y-4 Z-120\nG01 X0 Y-2 Z-120\n"
            "G01 X0 Y0 Z-120\nG19 G03 Y3.6422250 Z-120.0182113 J0 K-364.2285687\nG17 G01 X0 Y5 Z-121\n"
            "G01 X0 Y8 Z-120\nG01 X0 Y10 Z-119\nM30\n")
    whole = convert_text(text)[0]
    res = convert_text(text, tuning=dict(window_rows=2))[0]
    assert not whole.feasible and not res.feasible
    assert {v.quantity for v in res.summary.violations} == {v.quantity for v in whole.summary.violations}


def test_progress_never_goes_backwards():
    """By program line; the return to home (line 0) comes last and must not send it back to 0."""
    seen = []
    m = default_machine()
    prog = read_program(zigzag(20), name="p.ngc", start_pose=m.home_pose)
    run(prog, m, Settings(planner="paper"), progress=seen.append)
    assert len(seen) >= 3 and seen[-1] == 1.0 and all(b >= a for a, b in zip(seen, seen[1:]))


@pytest.mark.parametrize("window", [1, 2, 3])
def test_the_last_segment_repaired_just_after_a_join(machine, window):
    """Shrunk from a random program of the stress tests: the last segment breaks a joint's
    acceleration 4.8 ms after a join (windows of 1 and 3 rows used to raise)."""
    text = ("G01 F12201\nG01 X-5.734 Y-16.822 A-14.065 B-23.998\nG01 X-5.745 Y-16.922 Z-168.369\nF1158\n"
            "G01 X-5.787 Y-16.824 Z-168.380 A-15.259 B-21.507\nG01 X-5.630 Y-16.911 Z-168.406 A-13.734 B-20.515\n"
            "G01 X-4.426 Y-32.358 Z-168.678 A-13.436 B-20.597\nM30\n")
    for jerk_limit, rel in ((False, 5e-3), (True, 3e-2)):
        whole = convert_text(text, jerk_limit=jerk_limit)[0]
        res, T = convert_text(text, tuning=dict(window_rows=window), jerk_limit=jerk_limit)
        assert res.feasible and whole.feasible
        _independent_check(T, machine)
        assert res.summary.cycle_time_s == pytest.approx(whole.summary.cycle_time_s, rel=rel)
