"""Stretches to plan, built from small G-code programs (no pipeline), and the machine's limits."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.limits import Limits
from orthoglide_cam.path import PathBuilder
from orthoglide_cam.planning.grid import build_problem, make_grid
from orthoglide_cam.planning.jerk import jerk_bounds
from orthoglide_cam.planning.planner import PLAN_MARGIN


def _lissajous(n: int, tilt_deg: float, feed_mm_min: float, exact_stop: bool) -> str:
    """n short moves along a Lissajous curve in the workspace, the tool tilting as it goes."""
    k = np.arange(1, n + 1)
    x, y = -50 + 40 * np.sin(0.11 * k), -50 + 30 * np.sin(0.17 * k + 1.0)
    z, a, b = -150 + 5 * np.sin(0.05 * k), tilt_deg * np.sin(k / 7.0), tilt_deg * np.cos(k / 11.0)
    moves = [f"G01 X{x[i]:.3f} Y{y[i]:.3f} Z{z[i]:.3f} A{a[i]:.3f} B{b[i]:.3f}" for i in range(n)]
    head = ["G21 G90 G94 " + ("G61" if exact_stop else "G64 P0.02"), "G00 X-50 Y-20 Z-150 A0 B0",
            f"G01 F{feed_mm_min:g}"]
    return "\n".join(head + moves + ["M30"]) + "\n"


@pytest.fixture(scope="session")
def lim(machine):
    """The limits without the jerk's: the time-optimal grid laws as they are (most tests here
    are about them); :func:`jerk_lim` for the laws the planners make by default."""
    return Limits.from_machine(machine, jerk_limited=False)


@pytest.fixture(scope="session")
def jerk_lim(machine):
    """The machine's limits with the jerk limited (the default of a run)."""
    return Limits.from_machine(machine)


@pytest.fixture(scope="session")
def stretches(machine):
    """``stretches(n=40, tilt_deg=15, feed_mm_min=3000, exact_stop=False, window_rows=None)``: the
    stretches of a Lissajous program of n moves (blended, or each rest to rest under G61)."""

    def stretches(n: int = 40, *, tilt_deg: float = 15.0, feed_mm_min: float = 3000.0, exact_stop: bool = False,
                  window_rows: int | None = None):
        prog = read_program(_lissajous(n, tilt_deg, feed_mm_min, exact_stop), name="t.ngc",
                            start_pose=machine.home_pose)
        builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=2e-5, speed_scale=1.0,
                              default_tool_length_m=machine.tool_length_m,
                              accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                              accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2)
        return list(builder.iter_stretches(prog, home_pose=machine.home_pose, window_rows=window_rows))

    return stretches


@pytest.fixture(scope="session")
def run_stretch(stretches):
    """``run_stretch(n=40, tilt_deg=15)``: the blended run of a Lissajous program, whole."""

    def run_stretch(n: int = 40, *, tilt_deg: float = 15.0):
        return next(s for s in stretches(n, tilt_deg=tilt_deg) if s.path is not None and len(s.path) > 1)

    return run_stretch


@pytest.fixture(scope="session")
def prob(machine, jerk_lim, run_stretch):
    """The grid problem of a 120-move blended run with its jerk bounds (the TOPP passes' tests';
    read only: built once)."""
    st = run_stretch(120, tilt_deg=20)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    p = build_problem(st.path, make_grid(st.path), kin, jerk_lim, PLAN_MARGIN)
    jerk_bounds(p, st.path, kin, jerk_lim)
    return p
