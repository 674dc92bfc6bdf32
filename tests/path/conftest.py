"""Stretches built from small G-code programs, for the path's tests (no pipeline)."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.path import PathBuilder, StretchKind


def _wander(n: int, *, seed: int, tilt_deg: float = 15.0, step_mm: float = 4.0) -> str:
    """A blended run of n short G01 moves wandering inside the workspace at F3000, tool tilting."""
    rng = np.random.default_rng(seed)
    p = np.array([-50.0, -50.0, -150.0])
    lines = ["G21 G90 G94 G64 P0.02", "G00 X-50 Y-50 Z-150 A0 B0", "G01 F3000"]
    for i in range(n):
        p = np.clip(p + rng.uniform(-1, 1, 3) * [step_mm, step_mm, step_mm / 4], [-150, -150, -200], [50, 50, -100])
        a, b = tilt_deg * np.sin(i / 7.0), tilt_deg * np.cos(i / 11.0)
        lines.append(f"G01 X{p[0]:.3f} Y{p[1]:.3f} Z{p[2]:.3f} A{a:.3f} B{b:.3f}")
    return "\n".join(lines + ["M30"]) + "\n"


@pytest.fixture
def wander():
    """``wander(n, seed=..., tilt_deg=..., step_mm=...)``: the text of a blended run of n moves."""
    return _wander


@pytest.fixture
def build(machine):
    """``build(text, tolerance_m=..., window_rows=None)``: the program read, and its stretches."""

    def build(text: str, *, tolerance_m: float = 2e-5, window_rows: int | None = None):
        prog = read_program(text, name="t.ngc", start_pose=machine.home_pose)
        builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=tolerance_m, speed_scale=1.0,
                              default_tool_length_m=machine.tool_length_m,
                              accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                              accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2)
        return prog, list(builder.iter_stretches(prog, home_pose=machine.home_pose, window_rows=window_rows))

    return build


@pytest.fixture
def main_run(build):
    """``main_run(text, tolerance_m=...)``: the longest blended run of a program, and the program."""

    def main_run(text: str, *, tolerance_m: float = 2e-5):
        prog, stretches = build(text, tolerance_m=tolerance_m)
        return max((s for s in stretches if s.kind == StretchKind.RUN), key=lambda s: len(s.path)), prog

    return main_run
