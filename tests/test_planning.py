"""Time laws and the reachability planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam import _topp_kernel
from orthoglide_cam.gcode import read_program
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.path import PathBuilder, StretchKind
from orthoglide_cam.planning import (GridLaw, Limits, PlannedStretch, QuinticLaw, _interval_rows, _node_bounds,
                                     build_problem, check_samples, make_grid, quintic_duration, topp)
from programs import zigzag


def _run_stretch(machine, text=None):
    prog = read_program(text or zigzag(40), name="t.ngc", start_pose=machine.home_pose)
    b = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=2e-5, speed_scale=1.0,
                    default_tool_length_m=machine.tool_length_m,
                    accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                    accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2)
    return next(s for s in b.stretches(prog, home_pose=machine.home_pose) if s.kind == StretchKind.RUN)


def test_quintic_law_peaks_and_ends():
    law = QuinticLaw(length=0.3, tf=0.5)
    t = np.linspace(0, 0.5, 20001)
    u, ud, udd = law.sample(t)
    assert u[0] == 0 and u[-1] == pytest.approx(0.3) and ud[0] == 0 and ud[-1] == pytest.approx(0, abs=1e-12)
    assert ud.max() == pytest.approx(15 / 8 * 0.3 / 0.5, rel=1e-6)
    assert np.abs(udd).max() == pytest.approx(10 / math.sqrt(3) * 0.3 / 0.5**2, rel=1e-4)
    np.testing.assert_allclose(np.gradient(u, t), ud, atol=1e-6)


def test_quintic_duration_respects_each_limit():
    D_T, D_R = 0.4, 0.3
    tf = quintic_duration(D_T, D_R, 1.2, 11.77, 3.27, 270.0)
    assert 15 / 8 * D_T / tf <= 1.2 + 1e-12
    assert 10 / math.sqrt(3) * D_T / tf**2 <= 11.77 + 1e-12
    assert 15 / 8 * D_R / tf <= 3.27 + 1e-12
    # and it is the smallest such time: one of them is tight
    assert min(abs(15 / 8 * D_T / tf - 1.2), abs(10 / math.sqrt(3) * D_T / tf**2 - 11.77)) < 1e-9


def test_grid_law_sampling_is_consistent():
    u = np.linspace(0, 1, 11)
    x = np.array([0, 1, 2, 3, 3, 3, 3, 2, 1, 0.5, 0.0])
    law = GridLaw(u, x)
    t = np.linspace(0, law.duration, 5001)
    uu, ud, udd = law.sample(t)
    assert uu[0] == 0 and uu[-1] == 1 and ud[-1] == 0
    np.testing.assert_allclose(ud[1:-1] ** 2, np.interp(uu[1:-1], u, x), rtol=1e-9, atol=1e-9)
    scaled = law.scaled(2.0)
    u2, ud2, udd2 = scaled.sample(2 * t)
    np.testing.assert_allclose(u2, uu, atol=1e-12)
    np.testing.assert_allclose(ud2, ud / 2, atol=1e-12)
    np.testing.assert_allclose(udd2, udd / 4, atol=1e-12)


@pytest.mark.skipif(_topp_kernel.kernel is None, reason="numba not installed: only the reference engine")
def test_compiled_kernel_equals_reference(machine):
    st = _run_stretch(machine)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    prob = build_problem(st.path, u, kin, Limits.from_machine(machine), 0.998)
    a = topp(prob, engine="compiled")
    b = topp(prob, engine="numpy")
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-15)
    assert a.max() > 0


def _full_rows(st, machine, u):
    """Every row of every interval, before compaction (what the compacted rows must imply)."""
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    idx = st.path.locate(0.5 * (u[:-1] + u[1:]))
    A, B, C, xs, xe = _interval_rows(st.path, u[:-1], u[1:], idx, kin, Limits.from_machine(machine), 1.0)
    return A, B, C, _node_bounds(xs, xe)


def test_topp_respects_limits_at_the_grid(machine):
    """At every grid interval, the planned (w, x_i) satisfy every row (start, middle, quarters,
    end) of the full set, not only the compacted rows the planner keeps."""
    st = _run_stretch(machine)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    prob = build_problem(st.path, u, kin, Limits.from_machine(machine), 1.0)
    assert prob.A.size < 0.5 * (u.size - 1) * 70  # compaction keeps a fraction of the rows
    x = topp(prob)
    A, B, C, xmax = _full_rows(st, machine, u)
    w = np.diff(x) / (2 * np.diff(u))
    lhs = A * w[:, None] + B * x[:-1, None]
    assert np.all(lhs <= C * (1 + 1e-7) + 1e-9)
    assert np.all(x <= xmax * (1 + 1e-9) + 1e-15)
    assert x[0] == 0 and x[-1] == 0


def test_topp_is_optimal_against_a_slower_law(machine):
    """Any admissible law is slower: scale the optimum down everywhere and it only gets slower,
    while the optimum is not dominated: raising one grid value breaks a row."""
    st = _run_stretch(machine)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    prob = build_problem(st.path, u, kin, Limits.from_machine(machine), 1.0)
    x = topp(prob)
    fast = GridLaw(u, x).duration
    assert GridLaw(u, 0.9 * x).duration > fast
    i = int(np.argmax(x))
    x2 = x.copy()
    x2[i] *= 1.05
    A, B, C, xmax = _full_rows(st, machine, u)
    w = np.diff(x2) / (2 * np.diff(u))
    lhs = A * w[:, None] + B * x2[:-1, None]
    assert np.any(lhs > C * (1 + 1e-9)) or np.any(x2 > xmax * (1 + 1e-9))


def test_compaction_is_exact(machine):
    """The law planned on the compacted rows equals the law planned on all of them."""
    from orthoglide_cam import planning

    st = _run_stretch(machine)
    u = make_grid(st.path)
    prob = build_problem(st.path, u, Kinematics(machine.leg_length_m, st.tool_length_m),
                         Limits.from_machine(machine), 0.998)
    A, B, C, xmax = _full_rows(st, machine, u)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    idx = st.path.locate(0.5 * (u[:-1] + u[1:]))
    A, B, C, xs, xe = _interval_rows(st.path, u[:-1], u[1:], idx, kin, Limits.from_machine(machine), 0.998)
    full = planning._topp_numpy(np.diff(u), A, B, C, _node_bounds(xs, xe), 0.0, 0.0)
    np.testing.assert_allclose(topp(prob), full, rtol=1e-10, atol=1e-15)


def test_every_sample_within_limits_after_planning(machine):
    from orthoglide_cam.planning import plan_stretch

    st = _run_stretch(machine, zigzag(60, seed=4, tilt_deg=25))
    lim = Limits.from_machine(machine)
    ps = plan_stretch(st, planner="optimal", lim=lim, rate_hz=1500.0, t0=0.123, leg_length_m=machine.leg_length_m)
    chk = check_samples(ps, 0.123, 1500.0, Kinematics(machine.leg_length_m, st.tool_length_m), lim)
    assert chk.bad_t.size == 0
    assert max(chk.peak.values()) <= 1.0
    assert chk.peak["joint_accel"] > 0.9 or chk.peak["tip_accel"] > 0.9  # and the limits are used


def test_planned_stretch_type():
    ps = PlannedStretch(stretch=None, law=QuinticLaw(1.0, 1.0), duration=1.0)
    assert ps.gamma == 1.0 and ps.repairs == 0


@pytest.mark.skipif(_topp_kernel.compact_scalars is None, reason="numba not installed: only the reference engine")
@pytest.mark.parametrize("joints", [True, False])
def test_compiled_rows_equal_the_reference_rows(machine, monkeypatch, joints):
    """The compiled kernel builds and compacts the rows itself: the same rows, in the same order,
    with the same speed limits, as the numpy reference (to the last bit)."""
    from orthoglide_cam import planning

    st = _run_stretch(machine, zigzag(80, seed=3, tilt_deg=25))
    kin = Kinematics(machine.leg_length_m, st.tool_length_m) if joints else None
    u = make_grid(st.path)
    lim = Limits.from_machine(machine)
    a = build_problem(st.path, u, kin, lim, 0.998)
    monkeypatch.setattr(planning, "ENGINE", "numpy")
    b = build_problem(st.path, u, kin, lim, 0.998)
    assert np.array_equal(a.ptr, b.ptr) and a.ptr[-1] > u.size
    for f in ("A", "B", "C", "xmax", "mvc", "xv_start", "xv_end"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
