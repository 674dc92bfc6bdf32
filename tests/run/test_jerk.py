"""The summary's jerk and sampling-consistency figures (issue 16, points 1, 4, 5): worked values
on hand-built samples, block splits that change nothing, and an independent check of the written
table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from programs import convert_text, zigzag
from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import default_machine, load_machine
from orthoglide_cam.run import pipeline as pipeline_module
from orthoglide_cam.run.checks import RESIDUAL_SHARE, JerkMeter
from orthoglide_cam.run.settings import Settings, SettingsError
from orthoglide_cam.run.summary import JERK_RATIO_NAMES

RATE = 1000.0  # dt = 1 ms: round numbers below
DT = 1.0 / RATE
N = 10  # samples, so 9 intervals


def hand_samples():
    """Ten samples at 1 kHz (lines 1..10) whose accelerations are built by hand, speeds their
    exact trapezoid integral, so every residual is 0 but the one planted at sample 5.

    rho1 (joint 2): q_ddot 0, 0, 6.5, 13, 13, 13, 6.5, 0, 0, 0 m/s^2 (a trapezoid law, ramps of
    one sample). Its largest step is 6.5 m/s^2 in 1 ms: 6500 m/s^3, 10 x its 650 m/s^3 limit
    (13 m/s^2 reached in 20 ms). q_dot[5] is raised by 0.00065 m/s: the intervals 4-5 and 5-6
    are off by 0.00065 m/s = 5 % of (13 m/s^2 x 1 ms), 2 of 9 intervals above 2 %.
    theta1 (joint 0): q_ddot steps from 0 to 270 rad/s^2 between samples 2 and 3 (line 4):
    270 000 rad/s^3, 20 x its 13 500 rad/s^3 limit.
    Tip: its x, y, z acceleration steps from 0 to (3, 4, 0) m/s^2 between samples 6 and 7
    (line 8): |step| 5 m/s^2 in 1 ms, 5000 / 588.399 = 8.4976 of the limit.
    Orientation: alpha_ddot steps by 27, beta_ddot by 13.5 rad/s^2 between samples 0 and 1
    (line 2): the larger, 27 000 rad/s^3, is 2 x 13 500.
    """
    qdd = np.zeros((N, 5))
    qdd[:, 2] = [0, 0, 6.5, 13, 13, 13, 6.5, 0, 0, 0]
    qdd[3:, 0] = 270.0
    A = np.zeros((N, 5))
    A[7:, :3] = [3.0, 4.0, 0.0]
    A[1:, 3], A[1:, 4] = 27.0, 13.5

    def integral(a):
        return np.concatenate([np.zeros((1, a.shape[1])), np.cumsum(0.5 * DT * (a[1:] + a[:-1]), axis=0)])

    qd, V = integral(qdd), integral(A)
    qd[5, 2] += 0.00065
    lines = np.arange(1, N + 1)
    return lines, V, A, qd, qdd, np.ones(N, bool)


def meter_of(blocks, reachable=None):
    m = JerkMeter(Limits.from_machine(default_machine()), RATE)
    lines, V, A, qd, qdd, ok = hand_samples()
    if reachable is not None:
        ok = reachable
    a = 0
    for size in blocks:
        b = a + size
        m.add(lines[a:b], V[a:b], A[a:b], qd[a:b], qdd[a:b], ok[a:b])
        a = b
    assert a == N
    return m.ratios()


def test_the_default_jerk_limits_are_the_acceleration_limits_reached_in_20_ms():
    m = default_machine()
    assert m.prismatic_jerk_max_m_s3 == pytest.approx(13.0 / 0.02)  # 650 m/s^3
    assert m.wrist_jerk_max_rad_s3 == pytest.approx(270.0 / 0.02)  # 13 500 rad/s^3
    assert m.jerk_max_m_s3 == pytest.approx(11.76798 / 0.02)  # 588.399 m/s^3
    assert m.angular_jerk_max_rad_s3 == pytest.approx(270.0 / 0.02)
    lim = Limits.from_machine(m, speed_scale=0.5, jerk_scale=0.25)
    np.testing.assert_allclose(lim.joint_jerk, [3375, 3375, 162.5, 162.5, 162.5])  # x 0.25
    assert (lim.tip_jerk, lim.ang_jerk, lim.jerk_scale) == (pytest.approx(147.09975), 3375.0, 0.25)
    np.testing.assert_allclose(lim.joint_accel, m.joint_accel_max)  # the jerk scale changes no acceleration


def test_the_machine_file_sets_and_bounds_the_jerk_keys(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("[joints]\nprismatic_jerk_max_m_s3 = 1300\n[cartesian]\nangular_jerk_max_rad_s3 = 500\n")
    m = load_machine(f)
    assert m.prismatic_jerk_max_m_s3 == 1300.0 and m.angular_jerk_max_rad_s3 == 500.0
    assert m.wrist_jerk_max_rad_s3 == 13500.0  # the default's
    from orthoglide_cam.errors import MachineError
    for text, phrase in (("[joints]\nwrist_jerk_max_rad_s3 = 0\n", "must be positive"),
                         ("[cartesian]\njerk_max_m_s3 = 2e6\n", "must be in (0, 1e+06]")):
        f.write_text(text)
        with pytest.raises(MachineError, match=re_escape(phrase)):
            load_machine(f)


def re_escape(s: str) -> str:
    import re
    return re.escape(s)


def test_the_jerk_scale_is_a_setting_in_its_bounds():
    assert Settings(jerk_scale=0.5).jerk_scale == 0.5
    for bad in (0.0, 1.5, math.nan, -1.0):
        with pytest.raises(SettingsError, match=r"^jerk_scale: "):
            Settings(jerk_scale=bad)


def test_worked_values_of_the_hand_built_samples():
    r = meter_of([N])
    assert set(r) == set(JERK_RATIO_NAMES)
    rho1, theta1 = r["rho1"], r["theta1"]
    assert rho1.jerk == pytest.approx(10.0) and rho1.jerk_line in (3, 7)  # +6.5 at 1-2 (line 3), -6.5 at 6-7
    assert rho1.residual == pytest.approx(0.05) and rho1.residual_line in (5, 6)
    assert rho1.residual_over == pytest.approx(2 / 9)
    assert theta1.jerk == pytest.approx(20.0) and theta1.jerk_line == 4
    assert theta1.residual == pytest.approx(0.0, abs=1e-12) and theta1.residual_over == 0.0
    assert r["theta2"].jerk == 0.0 and r["rho3"].residual == 0.0
    assert r["cartesian"].jerk == pytest.approx(5000 / 588.399) and r["cartesian"].jerk_line == 8
    assert r["angular"].jerk == pytest.approx(2.0) and r["angular"].jerk_line == 2
    assert r["cartesian"].residual == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("blocks", [[1] * N, [3, 1, 6], [9, 1], [1, 9], [2, 2, 2, 2, 2]])
def test_block_splits_change_nothing(blocks):
    """The last sample of a block is carried: the interval across a block boundary is measured."""
    assert meter_of(blocks) == meter_of([N])


def test_intervals_out_of_reach_are_left_out_of_the_joints():
    ok = np.ones(N, bool)
    ok[5] = False  # the intervals 4-5 and 5-6, the two planted residuals, are not the joints' any more
    r = meter_of([4, 6], reachable=ok)
    assert r["rho1"].residual == pytest.approx(0.0, abs=1e-12) and r["rho1"].residual_over == 0.0
    assert r["rho1"].jerk == pytest.approx(10.0)  # 1-2 is still measured
    assert r["cartesian"].jerk == pytest.approx(5000 / 588.399)  # the tip's are all measured


def test_a_bang_bang_line_jumps_its_whole_acceleration_between_two_samples():
    """One G01 of 100 mm at 6 m/min from rest to rest, no approach: the optimal law speeds up at
    the tip's acceleration limit (0.1 m/s in 8.5 ms), cruises and slows down; where it reaches
    the feed the tip's acceleration drops from about 11.77 m/s^2 to 0 between two samples:
    11.77 m/s^2 x 1500 Hz / 588.399 m/s^3 = 30 (20 ms x 1500 Hz); never +a to -a. Within that
    interval the change of speed is a x tau for tau in [0, dt], the trapezoid's a dt / 2: the
    residual is at most half of (a_max x dt)."""
    text = "G21 G90 G94\nG00 X0 Y0 Z-72 A0 B0\nG01 X100 F6000\nM30\n"
    res, T = convert_text(text, approach=False, jerk_limit=False)
    c = res.summary.jerk_ratio["cartesian"]
    a_peak = np.linalg.norm(T.pose_ddot[:, :3], axis=1).max()
    assert a_peak == pytest.approx(11.76798, rel=5e-3)
    assert c.jerk == pytest.approx(a_peak * 1500 / 588.399, rel=1e-9) and c.jerk == pytest.approx(30.0, rel=5e-3)
    assert c.jerk_line == 3 and 0 < c.residual <= 0.5 + 1e-9
    assert res.feasible  # without the jerk limits, measured, never a violation
    # With them (the default): the same line, the filtered law (a moving average of 20 ms, the
    # time 11.77 m/s^2 takes at 588.4 m/s^3). The bang-bang ramp to 0.1 m/s lasts 8.5 ms, less
    # than the filter: the filtered acceleration rises at 11.77 / 0.02 = 588.4 m/s^3 (the jerk
    # limit, exactly) for 8.5 ms, holds 0.1 m/s / 20 ms = 5 m/s^2 and falls; the trapezoid of the
    # accelerations is exact but where a ramp starts or ends inside an interval (a residual of at
    # most 1/8 of (jerk dt) dt: 1/8 x 1/30 of (a_max dt)).
    smooth, Ts = convert_text(text, approach=False)
    c = smooth.summary.jerk_ratio["cartesian"]
    assert np.linalg.norm(Ts.pose_ddot[:, :3], axis=1).max() == pytest.approx(0.1 / 0.02, rel=1e-3)
    assert 0.99 < c.jerk <= 1.0 + 1e-9 and c.residual < 1 / 8 / 30 + 1e-9
    assert smooth.summary.cycle_time_s == pytest.approx(res.summary.cycle_time_s + 0.02, abs=2 / 1500)


def independent(T, machine, rate):
    """The figures of the written table itself, all intervals at once (every sample reachable)."""
    lim = Limits.from_machine(machine)
    dt = 1.0 / rate
    out = {}
    cols = [(T.q_dot[:, j], T.q_ddot[:, j], lim.joint_jerk[j], lim.joint_accel[j]) for j in range(5)]
    for name, (v, a, jl, al) in zip(JERK_RATIO_NAMES, cols):
        jerk = np.abs(np.diff(a)) / dt / jl
        res = np.abs(np.diff(v) - 0.5 * dt * (a[1:] + a[:-1])) / (al * dt)
        out[name] = (jerk.max(), res.max(), np.mean(res > RESIDUAL_SHARE))
    V, A = T.pose_dot, T.pose_ddot
    tip_res = np.linalg.norm(np.diff(V[:, :3], axis=0) - 0.5 * dt * (A[1:, :3] + A[:-1, :3]), axis=1) / (lim.tip_accel * dt)
    out["cartesian"] = (np.linalg.norm(np.diff(A[:, :3], axis=0), axis=1).max() / dt / lim.tip_jerk, tip_res.max(),
                        np.mean(tip_res > RESIDUAL_SHARE))
    ang_res = np.abs(np.diff(V[:, 3:], axis=0) - 0.5 * dt * (A[1:, 3:] + A[:-1, 3:])).max(axis=1) / (lim.ang_accel * dt)
    out["angular"] = (np.abs(np.diff(A[:, 3:], axis=0)).max() / dt / lim.ang_jerk, ang_res.max(),
                      np.mean(ang_res > RESIDUAL_SHARE))
    return out


@pytest.mark.parametrize("planner", ["optimal", "paper"])
def test_the_summary_is_the_written_table_measured_whole(planner, monkeypatch, machine):
    """Planned in windows of 8 rows and handed on in chunks of 97 samples, the run's figures are
    those of its whole table measured at once; and the chunks change neither table nor figures."""
    text = zigzag(60, step_mm=1.0, feed_mm_min=6000.0)
    res, T = convert_text(text, planner=planner, tuning=dict(window_rows=8))
    monkeypatch.setattr(pipeline_module, "CHUNK_SAMPLES", 97)
    res_c, T_c = convert_text(text, planner=planner, tuning=dict(window_rows=8))
    np.testing.assert_array_equal(T.data, T_c.data)
    assert res.summary.jerk_ratio == res_c.summary.jerk_ratio
    assert np.all(T.q_dot[[0, -1]] == 0)
    for name, (jerk, residual, over) in independent(T, machine, 1500.0).items():
        r = res.summary.jerk_ratio[name]
        assert r.jerk == pytest.approx(jerk, rel=1e-12, abs=1e-12), name
        assert r.residual == pytest.approx(residual, rel=1e-9, abs=1e-12), name
        assert r.residual_over == pytest.approx(over, rel=1e-12, abs=1e-15), name


def test_the_jerk_scale_lowers_every_jerk_limit():
    """--jerk-scale 0.5: every jerk within half the machine's (shares are measured against the
    machine's own limits), at the price of a longer law."""
    text = zigzag(20)
    a, Ta = convert_text(text)
    b, Tb = convert_text(text, jerk_scale=0.5)
    assert b.summary.settings.jerk_scale == 0.5 and b.summary.to_dict()["settings"]["jerk_scale"] == 0.5
    assert max(r.jerk for r in a.summary.jerk_ratio.values()) > 0.9
    assert max(r.jerk for r in b.summary.jerk_ratio.values()) <= 0.5 + 1e-9
    assert b.summary.cycle_time_s > a.summary.cycle_time_s
    d = b.summary.to_dict()["jerk_ratio"]
    assert list(d) == list(JERK_RATIO_NAMES) and set(d["rho1"]) == {"jerk", "jerk_line", "residual",
                                                                     "residual_line", "residual_over"}


@pytest.mark.parametrize("which", ["finishing", "sub-millimetre"])
def test_the_finishing_sample_and_sub_millimetre_moves_measured_whole(which, machine):
    """Issue 16's two programs of point 4, converted as the command line does (default windows
    and chunks): the summary's figures are the written table's, measured at once; and that table
    keeps every jerk limit between consecutive samples, its accelerations' trapezoids within 2 %
    of (the acceleration limit x dt) of the change of speed (issue 16, point 4)."""
    import orthoglide_cam as oc
    if which == "finishing":
        res = oc.convert(str(oc.api.sample("finishing_5axis.ngc")), machine)
        T = res.table
    else:
        res, T = convert_text(zigzag(150, step_mm=0.3, feed_mm_min=6000.0, tilt_deg=5.0))
    s = res.summary
    for name, (jerk, residual, over) in independent(T, machine, 1500.0).items():
        r = s.jerk_ratio[name]
        assert r.jerk == pytest.approx(jerk, rel=1e-12, abs=1e-12), name
        assert r.residual == pytest.approx(residual, rel=1e-9, abs=1e-12), name
        assert r.residual_over == pytest.approx(over, rel=1e-12, abs=1e-15), name
        assert jerk <= 1.0 + 1e-9 and residual <= RESIDUAL_SHARE and over == 0.0, name
    assert s.feasible


def test_the_summary_warns_of_a_limit_or_rule_the_planner_could_not_keep():
    """plan_warnings names a jerk over its limit and a residual over the consistency rule, with
    their lines, and says nothing of figures within them."""
    from orthoglide_cam.run.summary import JerkRatio, plan_warnings

    within = JerkRatio(jerk=1.0, jerk_line=3, residual=RESIDUAL_SHARE, residual_line=4, residual_over=0.0)
    assert plan_warnings({"rho1": within}, {}) == []
    over = JerkRatio(jerk=1.2, jerk_line=7, residual=0.031, residual_line=9, residual_over=0.01)
    w = plan_warnings({"rho1": over}, {})
    assert len(w) == 2 and "rho1 jerk reaches 120.0 %" in w[0] and "line 7" in w[0]
    assert "rho1 sampling residual reaches 3.1 %" in w[1] and "line 9" in w[1] and "2 % rule" in w[1]
