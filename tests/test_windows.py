"""Long programs in windows: the path built a window of rows at a time, long runs planned window
by window (``PathBuilder.iter_stretches``, ``planning.RunPlanner``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam import pipeline, planning
from orthoglide_cam.gcode import read_program
from orthoglide_cam.path import Path, StretchKind
from orthoglide_cam.pipeline import build_stretches
from orthoglide_cam.planning import Limits, RunPlanner, plan_stretch
from programs import convert_text, zigzag

QD, QDD = slice(22, 27), slice(27, 32)

#: A program with every kind of boundary: runs, arcs, a dwell, an exact stop, a rapid, a reversal,
#: zero-length moves and a tool tilt.
MIXED = "\n".join([
    "G21 G90 G94 G64 P0.02",
    "G00 X-50 Y-50 Z-150 A0 B0",
    "G01 F3000",
    *[f"G01 X{-50 + 2 * i:.3f} Y{-50 + (i % 3):.3f} Z-150 A{i % 5:.1f} B0" for i in range(1, 30)],
    "G01 X8 Y-49",
    "G01 X8 Y-49",  # zero length: dropped
    "G02 X18 Y-49 I5 J0",
    "G03 X28 Y-49 I5 J0",
    "G01 X10 Y-49",  # a reversal: the run splits here
    "G04 P0.1",
    *[f"G01 X{10 - 1.5 * i:.3f} Y{-49 + (i % 4):.3f}" for i in range(1, 25)],
    "G61",
    "G01 X-30 Y-30",
    "G64",
    "G00 X-40 Y-40 Z-140",
    *[f"G01 X{-40 + i:.3f} Y{-40 - (i % 2):.3f} B{i % 7:.1f}" for i in range(1, 40)],
    "M30",
]) + "\n"


def _runs(stretches):
    """Stretches with the pieces of each long run joined into one path (a run's pieces are
    shifted end to end along u, as the planner sees them)."""
    out, open_path = [], None
    for st in stretches:
        if st.path is not None and (st.more or open_path is not None):
            p = st.path.shifted(open_path.u_end if open_path is not None else 0.0)
            open_path = p if open_path is None else Path.concat(open_path, p)
            if not st.more:
                out.append((st.kind, open_path))
                open_path = None
            continue
        out.append((st.kind, st.path if st.path is not None else st.dwell_s))
    assert open_path is None
    return out


@pytest.mark.parametrize("window", [1, 2, 7, 50])
def test_windowed_geometry_is_the_whole_geometry(window, machine):
    prog = read_program(MIXED, name="m.ngc", start_pose=machine.home_pose)
    whole = _runs(build_stretches(prog, machine))
    pieces = list(build_stretches(prog, machine, window_rows=window))
    assert any(st.more for st in pieces) or window >= len(prog)
    win = _runs(pieces)
    assert [k for k, _ in win] == [k for k, _ in whole]
    for (_, a), (_, b) in zip(whole, win):
        if not isinstance(a, Path):
            assert a == b
            continue
        assert np.array_equal(a.kind, b.kind) and np.array_equal(a.line, b.line)
        np.testing.assert_allclose(a.u0, b.u0, rtol=0, atol=1e-12)
        u = 0.5 * (a.u0[:-1] + a.u0[1:])
        for da, db in zip(a.evaluate(u, np.arange(len(a))), b.evaluate(u, np.arange(len(b)))):
            np.testing.assert_allclose(da, db, rtol=0, atol=1e-9)


def _independent_check(T, machine):
    assert np.isfinite(T).all()
    dt = np.diff(T[:, 0])
    np.testing.assert_allclose(dt, 1.0 / machine.rate_hz, rtol=0, atol=1e-9)
    assert np.all(np.abs(T[:, QD]) <= machine.joint_speed_max * (1 + 1e-9))
    assert np.all(np.abs(T[:, QDD]) <= machine.joint_accel_max * (1 + 1e-9))
    # no jump in speed anywhere (a window joined at the wrong speed would show here): the joint
    # speeds change by no more than the largest acceleration allows over a sample, with room for
    # the acceleration's change between samples
    assert np.all(np.abs(np.diff(T[:, QD], axis=0)) <= 1.5 * machine.joint_accel_max * dt[:, None] + 1e-12)


def test_windowed_plan_holds_every_limit_and_matches_the_whole(monkeypatch, machine):
    text = zigzag(600, step_mm=1.0, feed_mm_min=6000.0, tilt_deg=10.0)
    whole_res, whole_T = convert_text(text)
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 37)
    res, T = convert_text(text)
    assert res.feasible and whole_res.feasible
    _independent_check(T, machine)
    s, w = res.summary, whole_res.summary
    assert s["stretches"] == w["stretches"] and s["blends"] == w["blends"]
    assert s["cycle_time_s"] == pytest.approx(w["cycle_time_s"], rel=2e-3)
    assert s["feed_adherence"] == pytest.approx(w["feed_adherence"], abs=2e-3)


def _pieces(machine, text, window):
    prog = read_program(text, name="t.ngc", start_pose=machine.home_pose)
    sts = list(build_stretches(prog, machine, window_rows=window))
    first = next(i for i, s in enumerate(sts) if s.more)
    run = [sts[first]]
    while run[-1].more:
        run.append(sts[first + len(run)])
    return run


def test_windows_join_at_the_committed_speed(machine):
    lim = Limits.from_machine(machine)
    run = _pieces(machine, zigzag(300, step_mm=1.0, feed_mm_min=6000.0), 20)
    rp = RunPlanner(lim=lim, rate_hz=machine.rate_hz, leg_length_m=machine.leg_length_m,
                    tool_length_m=run[0].tool_length_m, t0=0.0)
    segs = [ps for st in run for ps in rp.push(st)]
    assert len(segs) >= 5
    for a, b in zip(segs[:-1], segs[1:]):
        assert a.law.u[-1] == b.law.u[0]  # continuous along the path
        assert a.law.x[-1] == b.law.x[0]  # and in speed: the next starts where this one ends
        assert a.law.x[-1] > 0  # (not by stopping)
    assert segs[0].law.x[0] == 0 and segs[-1].law.x[-1] == 0
    # the same run planned whole lasts as long, to a few parts in ten thousand
    joined = _runs(run)[0][1]
    whole = plan_stretch(planning.Stretch(StretchKind.RUN, joined, run[0].tool_length_m), planner="optimal", lim=lim,
                         rate_hz=machine.rate_hz, t0=0.0, leg_length_m=machine.leg_length_m)
    assert sum(ps.duration for ps in segs) == pytest.approx(whole.duration, rel=1e-3)


def test_a_stopping_distance_longer_than_the_window(monkeypatch, machine):
    """Tiny steps at a high feed on a gentle curve: a piece is much shorter than the stopping
    distance, so the window grows to MAX_WINDOW_PIECES and commits its first half anyway
    (slower than planned whole, still safe)."""
    th = np.linspace(0.0, 0.5, 2000)
    pts = np.column_stack([-100 + 100 * np.sin(th), -60 + 40 * (1 - np.cos(th))])
    text = ("G21 G90 G64 P0.01\nG00 X%.4f Y%.4f Z-150\nG01 F30000\n" % tuple(pts[0])
            + "".join("X%.4f Y%.4f\n" % tuple(p) for p in pts[1:]) + "M30\n")
    planners = []
    init = RunPlanner.__init__

    def spy(self, *args, **kw):
        init(self, *args, **kw)
        planners.append(self)

    monkeypatch.setattr(RunPlanner, "__init__", spy)
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 10)
    res, T = convert_text(text)
    assert sum(p.forced for p in planners) >= 10
    assert res.feasible, res.summary["violations"][:3]
    _independent_check(T, machine)
    assert np.linalg.norm(T[:, 7:10], axis=1).max() > 1.0  # it does run fast: 1.2 m/s


def test_windowed_plan_is_the_same_with_the_reference_engine(monkeypatch, machine):
    if planning._topp_kernel.kernel is None:
        pytest.skip("numba not installed: only the reference engine")
    text = zigzag(120, step_mm=1.0, feed_mm_min=6000.0)
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 25)
    a = convert_text(text)[1]
    monkeypatch.setattr(planning, "ENGINE", "numpy")
    b = convert_text(text)[1]
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_the_paper_planner_plans_long_runs_whole(monkeypatch, machine):
    """Its time scaling slows a whole run by its worst sample: the pieces are joined first, and
    the table is the one of the run built whole (to round-off: the joined pieces' u differs from
    the whole run's in the last bits, which the accelerations, differences of x over short
    intervals, magnify)."""
    text = zigzag(200, step_mm=1.0, feed_mm_min=6000.0)
    whole_res, whole_T = convert_text(text, planner="paper")
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 30)
    res, T = convert_text(text, planner="paper")
    assert res.summary["time_scaled_stretches"] == whole_res.summary["time_scaled_stretches"] >= 1
    assert T.shape == whole_T.shape
    where = np.r_[0:7, 17:22]  # time, line, pose, joint positions
    rates = np.r_[7:17, 22:32]
    np.testing.assert_allclose(T[:, where], whole_T[:, where], rtol=0, atol=1e-9)
    np.testing.assert_allclose(T[:, rates], whole_T[:, rates], rtol=1e-4, atol=1e-6)


def test_rest_to_rest_stretches_planned_together_are_planned_as_alone(monkeypatch, machine):
    """Many short rest-to-rest moves (G61, rapids between) share one grid and one pass: the table
    is the one of each planned alone, to round-off."""
    text = zigzag(150, step_mm=3.0, feed_mm_min=4000.0).replace("G64 P0.02", "G61")
    lines = text.splitlines()
    lines[10:10] = ["G00 X-40 Y-40 Z-140", "G01 F2500"]  # a rapid in the middle
    text = "\n".join(lines) + "\n"
    res, T = convert_text(text)
    monkeypatch.setattr(pipeline, "BATCH_STRETCHES", 1)
    alone_res, alone_T = convert_text(text)
    assert res.summary["stretches"] == alone_res.summary["stretches"] >= 150
    assert res.feasible and alone_res.feasible
    _independent_check(T, machine)
    assert T.shape == alone_T.shape
    where, rates = np.r_[0:7, 17:22], np.r_[7:17, 22:32]
    np.testing.assert_allclose(T[:, where], alone_T[:, where], rtol=0, atol=1e-9)
    np.testing.assert_allclose(T[:, rates], alone_T[:, rates], rtol=1e-4, atol=1e-6)


def test_a_repair_just_after_a_join_slows_the_segment_before_it(monkeypatch, machine):
    """Tiny windows put joins everywhere; a sample over a limit just after one needs the speed at
    the join lowered: the held segment before it is planned again to end slower (found by review:
    this used to be an error)."""
    text = zigzag(200, step_mm=1.0, feed_mm_min=3000.0)
    whole = convert_text(text)[0]
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 5)
    res, T = convert_text(text)
    assert res.feasible and whole.feasible
    _independent_check(T, machine)
    assert res.summary["cycle_time_s"] == pytest.approx(whole.summary["cycle_time_s"], rel=5e-3)


def test_a_run_leaving_the_legs_reach_between_nodes_is_infeasible_in_windows_too(monkeypatch):
    """An arc that leaves the legs' reach by a few nanometres between grid nodes: reported as
    infeasible, windowed or not (found by review: windowed, the error escaped)."""
    text = ("G21 G90 G94 G64 P0.02\nG00 X0 Y-6 Z-120 A0 B0\nG01 F3000\nG01 X0 Y-4 Z-120\nG01 X0 Y-2 Z-120\n"
            "G01 X0 Y0 Z-120\nG19 G03 Y3.6422250 Z-120.0182113 J0 K-364.2285687\nG17 G01 X0 Y5 Z-121\n"
            "G01 X0 Y8 Z-120\nG01 X0 Y10 Z-119\nM30\n")
    whole = convert_text(text)[0]
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", 2)
    res = convert_text(text)[0]
    assert not whole.feasible and not res.feasible
    assert {v["quantity"] for v in res.summary["violations"]} == {v["quantity"] for v in whole.summary["violations"]}


def test_time_scaling_ends_when_samples_creep_up(monkeypatch):
    """If each scaling recovers only half of the excess at the new samples (a peak between
    samples), the later rounds overshoot so that it still ends within its 8 rounds."""
    need = 1.00025
    total = []

    def fake_check(ps, *a, **k):
        total.append(ps.gamma)
        ratio = math.sqrt(need / ps.gamma) if ps.gamma < need else 1.0
        return planning._Check(peak={"tip_speed": ratio}, bad_t=np.zeros(0), bad_worst=np.zeros(0))

    monkeypatch.setattr(planning, "check_samples", fake_check)
    ps = planning.PlannedStretch(None, planning.QuinticLaw(1.0, 1.0), 1.0)
    planning._gamma_scale(ps, None, None, 1500.0, 0.0)
    assert need <= ps.gamma < need * 1.001 and len(total) <= 8


def test_progress_never_goes_backwards():
    """By program line; the return to home (line 0) comes last and must not send it back to 0."""
    from orthoglide_cam.machine import default_machine

    seen = []
    m = default_machine()
    prog = read_program(zigzag(20), name="p.ngc", start_pose=m.home_pose)
    pipeline.run(prog, m, pipeline.Settings(planner="paper"), progress=seen.append)
    assert len(seen) >= 3 and seen[-1] == 1.0 and all(b >= a for a, b in zip(seen, seen[1:]))


@pytest.mark.parametrize("window", [1, 2, 3])
def test_the_last_segment_repaired_just_after_a_join(monkeypatch, machine, window):
    """Shrunk from a random program of the stress tests: the last segment breaks a joint's
    acceleration 4.8 ms after a join (windows of 1 and 3 rows used to raise)."""
    text = ("G01 F12201\nG01 X-5.734 Y-16.822 A-14.065 B-23.998\nG01 X-5.745 Y-16.922 Z-168.369\nF1158\n"
            "G01 X-5.787 Y-16.824 Z-168.380 A-15.259 B-21.507\nG01 X-5.630 Y-16.911 Z-168.406 A-13.734 B-20.515\n"
            "G01 X-4.426 Y-32.358 Z-168.678 A-13.436 B-20.597\nM30\n")
    whole = convert_text(text)[0]
    monkeypatch.setattr(pipeline, "WINDOW_ROWS", window)
    res, T = convert_text(text)
    assert res.feasible and whole.feasible
    _independent_check(T, machine)
    assert res.summary["cycle_time_s"] == pytest.approx(whole.summary["cycle_time_s"], rel=5e-3)
