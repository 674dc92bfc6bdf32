"""Blends along chains of short moves (``blends.carry_corners``): unequal reaches, the curvature
carried where two blends meet at a line's middle, within the path tolerance; and the same
geometry built in windows as built whole (a blend depends on the moves two away on either side)."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.path import Path, PathBuilder, PrimKind, StretchKind

from .test_builder import _runs

TOL_M = 1e-4


def _chain(seed: int, n: int = 160, radius_mm: float = 1.5, tilt: bool = False) -> str:
    """A G64 P0.1 polyline of n moves of unequal lengths (0.05 to 0.6 mm) sampling arcs of about
    ``radius_mm`` that turn one way then the other, some moves very short, at a high feed."""
    rng = np.random.default_rng(seed)
    lines = ["G21 G90 G94 G64 P0.1", "G00 X-50 Y-50 Z-150 A0 B0", "G01 F6000"]
    p, heading = np.array([-50.0, -50.0]), 0.0
    for i in range(n):
        step = rng.choice([rng.uniform(0.05, 0.6), rng.uniform(0.005, 0.02)], p=[0.9, 0.1])
        sign = 1.0 if (i // 40) % 2 == 0 else -1.0
        heading += sign * step / radius_mm
        p = p + step * np.array([np.cos(heading), np.sin(heading)])
        z = -150.0 + 0.3 * np.sin(i / 9.0)
        ab = f" A{2.0 * np.sin(i / 13.0):.4f}" if tilt else ""
        lines.append(f"X{p[0]:.4f} Y{p[1]:.4f} Z{z:.4f}{ab}")
    return "\n".join(lines + ["M30"]) + "\n"


def _builder(machine, engine="auto"):
    return PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=TOL_M, speed_scale=1.0,
                       default_tool_length_m=machine.tool_length_m,
                       accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                       accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2, jerk_m_s3=500.0, jerk_prismatic_m_s3=800.0,
                       jerk_wrist_rad_s3=900.0, engine=engine)


def _stretches(machine, text, window_rows=None, engine="auto"):
    prog = read_program(text, name="t.ngc", start_pose=machine.home_pose)
    return prog, list(_builder(machine, engine).iter_stretches(prog, home_pose=machine.home_pose,
                                                               window_rows=window_rows))


def _main(stretches) -> Path:
    return max((p for k, p in _runs(stretches) if k == StretchKind.RUN), key=len)


@pytest.mark.parametrize("tilt", [False, True])
def test_the_curvature_is_carried_and_continuous(machine, tilt):
    """Most blends meet at the middle of a line and carry a common second derivative there: the
    path is C2 in u at every junction, and along the chain its curvature stays near the arcs'."""
    _, st = _stretches(machine, _chain(3, tilt=tilt))
    path = _main(st)
    b = np.flatnonzero(path.kind == PrimKind.BLEND)
    meet = b[1:][(np.diff(b) == 2) & (path.u0[b[1:]] == path.u0[b[1:] - 1])]  # a line of no length between
    assert meet.size > 0.6 * b.size
    u = path.u0[meet]
    left, right = path.evaluate(u, meet - 2), path.evaluate(u, meet)
    for x, y in zip(left, right):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-9 * max(1.0, np.abs(x).max()))
    D1, D2 = right[1], right[2]
    kappa = np.linalg.norm(np.cross(D1[:, :3], D2[:, :3]), axis=1) / np.linalg.norm(D1[:, :3], axis=1) ** 3
    carried = kappa > 0
    assert carried.mean() > 0.8
    # the meeting points of the long moves, on arcs of 1.5 mm: about the arcs' curvature
    assert 0.3 / 1.5e-3 < np.median(kappa[carried]) < 3.0 / 1.5e-3


def test_the_blends_keep_the_tolerance(machine):
    """Every point of the path is within the tolerance of the programmed polyline."""
    prog, st = _stretches(machine, _chain(5))
    path = _main(st)
    u = np.linspace(path.u0[0], path.u0[-1], 40_000)
    tip = path.evaluate(u)[0][:, :3]
    rows = np.flatnonzero(np.asarray(prog.kind) == 1)
    a, e = prog.end[rows - 1][:, :3], prog.end[rows][:, :3]
    d = e - a
    # distance of each point to the nearest programmed segment
    s = np.clip(np.einsum("pk,sk->ps", tip, d) - np.einsum("sk,sk->s", a, d)[None], 0, None) / np.einsum("sk,sk->s", d, d)
    s = np.minimum(s, 1.0)
    near = a[None] + s[..., None] * d[None]
    dist = np.linalg.norm(tip[:, None] - near, axis=2).min(axis=1)
    assert dist.max() <= TOL_M * (1 + 1e-6)


def test_unequal_reaches(machine, monkeypatch):
    """A blend next to a short move reaches further along the longer one: each reach at most half
    its own move and :data:`~orthoglide_cam.path.blends.REACH_RATIO` times the other side."""
    from orthoglide_cam.path import blends, builder

    seen = []
    carry = builder.carry_corners
    monkeypatch.setattr(builder, "carry_corners", lambda pr, c, *a, **k: seen.append((pr, c, carry(pr, c, *a, **k))) or seen[-1][2])
    _stretches(machine, _chain(7))
    (pr, c, res), = seen
    assert (res.d_in <= 0.5 * pr.length[c]).all() and (res.d_out <= 0.5 * pr.length[c + 1]).all()
    ratio = np.maximum(res.d_in, res.d_out) / np.minimum(res.d_in, res.d_out)
    assert (ratio <= blends.REACH_RATIO * (1 + 1e-12)).all()
    assert (ratio > 1.5).mean() > 0.2
    assert (res.deviation_m <= TOL_M).all()


@pytest.mark.parametrize("window", [1, 2, 4, 7, 64])
def test_windowed_chain_is_the_whole_chain(machine, window):
    """Built a few rows at a time, the run's pieces laid end to end are the run built whole, to the
    bit in the blends."""
    text = _chain(11, n=120)
    whole, windowed = _runs(_stretches(machine, text)[1]), _runs(_stretches(machine, text, window)[1])
    assert [k for k, _ in windowed] == [k for k, _ in whole]
    for (_, a), (_, b) in zip(whole, windowed):
        if a is None:
            continue
        assert a.kind.tolist() == b.kind.tolist() and a.line.tolist() == b.line.tolist()
        np.testing.assert_array_equal(a.blends, b.blends)
        np.testing.assert_array_equal(a.blend_len, b.blend_len)
        np.testing.assert_array_equal(a.s0, b.s0)
        np.testing.assert_allclose(b.u0 - a.u0, 0.0, rtol=0, atol=1e-12)


def test_either_engine_builds_the_same_chain(machine):
    text = _chain(13, n=120, tilt=True)
    a, b = _stretches(machine, text, 16, "compiled")[1], _stretches(machine, text, 16, "numpy")[1]
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if x.path is not None:
            np.testing.assert_array_equal(x.path.blends, y.path.blends)
            np.testing.assert_array_equal(x.path.u0, y.path.u0)


def test_the_deviation_kernel_is_its_reference():
    from orthoglide_cam.path import blends
    from orthoglide_cam.path._kernel import polyline_deviation as kernel

    if kernel is None:
        pytest.skip("numba not installed: only the reference")
    rng = np.random.default_rng(21)
    n = 5000
    coef = rng.normal(0, 1e-3, (n, 6, 5)) * 10.0 ** rng.uniform(-3, 0, (n, 1, 1))
    corner = rng.normal(0, 1e-3, (n, 3))
    ua, ub = (v / np.linalg.norm(v, axis=1)[:, None] for v in rng.normal(0, 1, (2, n, 3)))
    got = blends.polyline_deviation(coef, corner, ua, ub, engine="compiled")
    want = blends.polyline_deviation(coef, corner, ua, ub, engine="numpy")
    np.testing.assert_array_equal(got, want)
    assert (want > 0).all()
