"""The tool path: lines, arcs, corner blends, and pieces of paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam import _path_kernel, path as pathmod
from orthoglide_cam.gcode import read_program
from orthoglide_cam.path import Path, PrimKind, StretchKind, tip_curvature
from orthoglide_cam.pipeline import Settings, build_stretches
from programs import zigzag


def _main_run(machine, text, tolerance_m=2e-5):
    prog = read_program(text, name="t.ngc", start_pose=machine.home_pose)
    runs = [s for s in build_stretches(prog, machine, Settings(tolerance_m=tolerance_m)) if s.kind == StretchKind.RUN]
    return max(runs, key=lambda s: len(s.path)), prog


def test_blends_join_their_neighbours_to_the_second_derivative(machine):
    st, _ = _main_run(machine, zigzag(60, seed=5, tilt_deg=20))
    p = st.path
    assert (p.kind == PrimKind.BLEND).sum() > 40
    b = p.u0[1:-1]  # every boundary between two primitives, from both sides
    left = p.evaluate(b, np.arange(len(p) - 1))
    right = p.evaluate(b, np.arange(1, len(p)))
    # round-off: blend coefficients are built from absolute poses (0.1 m), over blends of 0.1 mm
    every = p.evaluate(np.linspace(0, p.u_end, 20001))
    for k, (l, r) in enumerate(zip(left, right)):
        scale = np.abs(every[k]).max()
        np.testing.assert_allclose(l, r, rtol=0, atol=1e-9 * scale, err_msg=f"derivative {k}")
    assert np.abs(every[2]).max() > 100  # (the blends do curve: 1/m)


def test_blends_stay_within_the_tolerance_and_take_the_corner_at_feed(machine):
    tol = 2e-5
    st, prog = _main_run(machine, zigzag(60, seed=5, tilt_deg=20), tolerance_m=tol)
    p = st.path
    blends = np.flatnonzero(p.kind == PrimKind.BLEND)
    # the programmed corners are the ends of the moves; each blend's point nearest to its corner
    # is within the tolerance
    corners = prog.end[:, :3]
    for i in blends[:30]:
        u = np.linspace(p.u0[i], p.u0[i + 1], 201)
        X = p.evaluate(u, np.full(u.size, i))[0][:, :3]
        d = np.linalg.norm(X[:, None, :] - corners[None, :, :], axis=2).min()
        assert d <= tol * (1 + 1e-6)
    # at the programmed feed, a blend that is not slowed keeps the tip's normal acceleration
    # v^2 kappa within the machine's
    v = 3000 / 60e3
    for i in blends:
        if p.slowed[i]:
            continue
        u = np.linspace(p.u0[i], p.u0[i + 1], 101)
        _, D1, D2 = p.evaluate(u, np.full(u.size, i))
        assert (v**2 * tip_curvature(D1, D2)).max() <= machine.accel_max_m_s2 * 1.01


def test_arcs_lie_on_their_circle_and_helix():
    text = "G21 G90 G17 G64\nG00 X-20 Y-20 Z-150\nG01 F2000\nG02 X-20 Y-20 Z-140 I10 J0 P2\nG02 X0 Y-20 I10 J0\nM30\n"
    from orthoglide_cam.machine import default_machine

    m = default_machine()
    st, _ = _main_run(m, text)
    p = st.path
    arcs = np.flatnonzero(p.kind == PrimKind.ARC)
    assert arcs.size == 2
    i = arcs[0]
    u = np.linspace(p.u0[i], p.u0[i + 1], 500)
    X = p.evaluate(u, np.full(u.size, i))[0]
    np.testing.assert_allclose(np.hypot(X[:, 0] + 0.010, X[:, 1] + 0.020), 0.010, atol=1e-12)
    assert np.all(np.diff(X[:, 2]) > 0)  # the helix rises steadily


def test_compiled_blends_equal_the_reference(monkeypatch, machine):
    if _path_kernel.blend_eval is None:
        pytest.skip("numba not installed: only the reference")
    st, _ = _main_run(machine, zigzag(40, seed=2, tilt_deg=20))
    p = st.path
    u = np.sort(np.random.default_rng(0).uniform(0, p.u_end, 5000))
    a = p.evaluate(u)
    monkeypatch.setattr(pathmod, "COMPILED", False)
    b = p.evaluate(u)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13 * np.abs(y).max())


def test_pieces_of_a_path_evaluate_like_the_path(machine):
    st, _ = _main_run(machine, zigzag(50, seed=9))
    p = st.path
    k = len(p) // 3
    a, b = p.take(0, k), p.take(k, len(p))
    assert a.u_end == b.u0[0] and math.isclose(a.length + b.length, p.length, rel_tol=1e-12)
    assert a.blends.shape[0] + b.blends.shape[0] == p.blends.shape[0]  # only what they use
    joined = Path.concat(a, b)
    moved = b.shifted(1.0)
    assert moved.u0[0] == 1.0 and np.allclose(moved.u0 - 1.0, b.u0 - b.u0[0], rtol=0, atol=1e-12)
    u = np.linspace(0, p.u_end, 777)
    for x, y in zip(joined.evaluate(u), p.evaluate(u)):
        np.testing.assert_array_equal(x, y)
