"""The blends' sizing by the compiled kernel (``path._kernel._size_corners``, through
``blends.size_corners``) against its numpy reference (``blends.size_blends`` on the moves'
evaluations): bit for bit, on random chains of lines, arcs and helices with tilting tools, some
turning on great circles (left to the reference), tolerances that take the passes, bounds that
bind; and the builder's stretches the same whichever sizes them."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.path import PathBuilder, StretchKind, blends
from orthoglide_cam.path._kernel import size_corners as kernel
from orthoglide_cam.path.moves import build_prims

from .test_eval_kernel import ARCS

pytestmark = pytest.mark.skipif(kernel is None, reason="numba not installed: only the reference")

FIELDS = ("coef", "half", "deviation_m", "curvature")


def random_chain(rng, n: int, *, great: float = 0.0):
    """n moves end to end (m, rad): lines and arcs (some helical, some changing radius), the tool
    tilting; a share ``great`` of them on great circles."""
    starts, ends, arc, cw, centre, plane = [], [], [], [], [], []
    p = np.array([-0.05, -0.04, -0.15, 0.0, 0.0])
    for _ in range(n):
        q = p.copy()
        is_arc = rng.random() < 0.4
        if is_arc:
            pl = int(rng.choice([17, 18, 19]))
            i, j, k = {17: (0, 1, 2), 18: (2, 0, 1), 19: (1, 2, 0)}[pl]
            r0 = rng.uniform(0.5e-3, 20e-3)
            phi0 = rng.uniform(-np.pi, np.pi)
            c = p[:3].copy()
            c[i], c[j] = p[i] - r0 * np.cos(phi0), p[j] - r0 * np.sin(phi0)
            phi1 = phi0 + rng.uniform(-2.5, 2.5)
            r1 = r0 * rng.uniform(0.999, 1.001)
            q[i], q[j] = c[i] + r1 * np.cos(phi1), c[j] + r1 * np.sin(phi1)
            q[k] += rng.choice([0.0, rng.normal(0, 2e-3)])
            centre.append(c), plane.append(pl), cw.append(bool(rng.random() < 0.5))
        else:
            q[:3] += rng.normal(0, 4e-3, 3) * rng.choice([1.0, 0.01, 10.0])
            centre.append(np.full(3, np.nan)), plane.append(17), cw.append(False)
        q[3:] = np.clip(q[3:] + rng.normal(0, 0.02, 2) * rng.choice([0.0, 1.0]), -0.3, 0.3)
        starts.append(p), ends.append(q), arc.append(is_arc)
        p = q
    n = len(starts)
    return build_prims(np.array(starts), np.array(ends), line=np.arange(n), kind_is_arc=arc, clockwise=cw,
                       centre=np.array(centre), plane=plane, turns=np.zeros(n, int), feed_tip=np.full(n, 0.05),
                       feed_ang=np.full(n, np.inf), cutting=np.ones(n, bool), tool=np.full(n, 0.1),
                       great_circle=rng.random(n) < great)


def corner_args(rng, pr):
    """The corners between every two moves and random sizing data for them."""
    c = np.arange(pr.kind.size - 1)
    corner = pr.evaluate(c, pr.length[c])[0][:, :3]
    v = rng.uniform(0.0, 0.2, c.size) * (rng.random(c.size) < 0.9)
    tol = 10.0 ** rng.uniform(-7, -3, c.size)
    d_max = 0.5 * np.minimum(pr.length[c], pr.length[c + 1])
    d_min = np.where(rng.random(c.size) < 0.7, 0.0, d_max * rng.uniform(0.0, 2.0, c.size))
    return c, corner, v, 3.0, tol, d_max, d_min


@pytest.mark.parametrize("great", [0.0, 0.3])
def test_the_kernel_sizes_the_corners_as_the_reference(monkeypatch, great):
    rng = np.random.default_rng(17 + int(10 * great))
    pr = random_chain(rng, 3000, great=great)
    args = corner_args(rng, pr)
    got = blends.size_corners(pr, *args, engine="compiled")
    built = []
    hermite = blends.hermite
    monkeypatch.setattr(blends, "hermite", lambda *a: built.append(a[0].shape[0]) or hermite(*a))
    want = blends.size_corners(pr, *args, engine="numpy")
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)
    n = args[0].size
    assert sum(built) > 2 * n + 100  # the tolerance's passes were taken (beyond the two builds of every corner)
    assert (got.curvature > 0).mean() > 0.9 and np.isfinite(got.half).all()
    assert (pr.great_circle.any()) == (great > 0)


def test_a_block_of_tangent_and_straight_corners():
    """Corners of no deviation (collinear moves: d_tol inf) and of no curvature, feeds of 0."""
    n = 6
    x = np.arange(n + 1) * 2.0**-8  # (exact: no deviation at d_max)
    starts = np.zeros((n, 5))
    ends = np.zeros((n, 5))
    starts[:, 0], ends[:, 0] = x[:-1], x[1:]
    pr = build_prims(starts, ends, line=np.arange(n), kind_is_arc=np.zeros(n, bool), clockwise=np.zeros(n, bool),
                     centre=np.full((n, 3), np.nan), plane=np.full(n, 17), turns=np.zeros(n, int),
                     feed_tip=np.full(n, 0.05), feed_ang=np.full(n, np.inf), cutting=np.ones(n, bool),
                     tool=np.full(n, 0.1))
    c = np.arange(n - 1)
    args = (c, pr.evaluate(c, pr.length[c])[0][:, :3], np.array([0.0, 0.1, 0.1, 0.0, 0.1]), 3.0, np.full(n - 1, 1e-5),
            0.5 * np.minimum(pr.length[c], pr.length[c + 1]), np.array([0.0, 0.0, 1e-3, 0.0, 1.0]))
    got, want = blends.size_corners(pr, *args, engine="compiled"), blends.size_corners(pr, *args, engine="numpy")
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)
    assert (got.deviation_m < 1e-15).all() and (got.deviation_m == 0).any() and (got.curvature == 0).all()


def _builder(machine, engine):
    return PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=2e-5, speed_scale=1.0,
                       default_tool_length_m=machine.tool_length_m,
                       accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                       accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2, jerk_m_s3=500.0, jerk_prismatic_m_s3=800.0,
                       jerk_wrist_rad_s3=900.0, engine=engine)


@pytest.mark.parametrize("name", ["wander", "arcs"])
def test_the_builder_builds_the_same_stretches_by_either(machine, wander, name):
    from orthoglide_cam.gcode import read_program

    text = wander(300, seed=9, tilt_deg=20, step_mm=1.0) if name == "wander" else ARCS
    prog = read_program(text, name="t.ngc", start_pose=machine.home_pose)
    runs = {e: list(_builder(machine, e).iter_stretches(prog, home_pose=machine.home_pose, window_rows=64))
            for e in ("compiled", "numpy")}
    assert len(runs["compiled"]) == len(runs["numpy"]) > 2
    assert any(s.kind == StretchKind.RUN for s in runs["compiled"])
    for a, b in zip(runs["compiled"], runs["numpy"]):
        assert (a.kind, a.more, a.tool_length_m) == (b.kind, b.more, b.tool_length_m)
        if a.path is not None:
            for f in a.path.__dataclass_fields__:
                x, y = getattr(a.path, f), getattr(b.path, f)
                if isinstance(x, np.ndarray):
                    np.testing.assert_array_equal(x, y, err_msg=f)
                else:
                    assert x == y
