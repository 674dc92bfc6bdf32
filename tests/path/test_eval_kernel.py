"""The compiled evaluation of a path (``path._kernel.path_eval``: lines, arcs and blends in one
loop, great circles left to the numpy references) against the references: bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.cl import read_cl
from orthoglide_cam.kinematics import axis_of_alpha_beta
from orthoglide_cam.path import PathBuilder, PrimKind, StretchKind
from orthoglide_cam.path._kernel import blend_eval, path_eval

pytestmark = pytest.mark.skipif(path_eval is None, reason="numba not installed: only the reference")

ARCS = ("G21 G90 G17 G64 P0.02\nG00 X-20 Y-20 Z-150\nG01 F2000 X-10 Y-20 A5 B3\n"
        "G02 X-20 Y-20 Z-140 I-5 J0 P2 A-4 B6\nG01 X-30 Y-25 Z-145 A0 B0\nG03 X-40 Y-15 I0 J10\nG01 X-35 Y-10\nM30\n")


def reference(path, u, idx):
    """``Path.evaluate`` as it was: the numpy references, the blends by the compiled
    ``_blend_eval`` (what the tables were made with)."""
    X, D1, D2 = path.evaluate(u, idx, engine="numpy")
    m = path.kind[idx] == PrimKind.BLEND
    if m.any():
        X[m], D1[m], D2[m] = blend_eval(path.blends, path.blend_len, path.ref[idx[m]],
                                        path.s0[idx[m]] + (u[m] - path.u0[idx[m]]))
    return X, D1, D2


def great_circle_path(machine):
    cl = "UNITS/MM\nMULTAX\nFEDRAT/1200,MMPM\nINTOL/0.05\n" + "".join(
        f"GOTO/{x},{y},-72,{u[0]:.10f},{u[1]:.10f},{u[2]:.10f}\n"
        for x, y, u in ((0, 0, axis_of_alpha_beta(np.radians([0, 0]))[0]),
                        (10, 0, axis_of_alpha_beta(np.radians([20, 0]))[0]),
                        (10, 10, axis_of_alpha_beta(np.radians([0, 20]))[0]),
                        (0, 15, axis_of_alpha_beta(np.radians([-15, 10]))[0])))
    builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=5e-5, speed_scale=1.0,
                          default_tool_length_m=machine.tool_length_m)
    prog = read_cl(cl + "END\n", name="b.apt")
    return [st for st in builder.stretches(prog, home_pose=machine.home_pose) if st.kind == StretchKind.RUN][0].path


@pytest.fixture
def paths(main_run, wander, machine):
    return {"wander": main_run(wander(60, seed=3, tilt_deg=20))[0].path, "arcs": main_run(ARCS)[0].path,
            "great circles": great_circle_path(machine)}


@pytest.mark.parametrize("name", ["wander", "arcs", "great circles"])
def test_the_kernel_evaluates_the_path_as_the_references(paths, name):
    p = paths[name]
    rng = np.random.default_rng(5)
    u = np.concatenate([np.sort(rng.uniform(p.u0[0], p.u_end, 4000)), p.u0])  # and every boundary
    idx = p.locate(u)
    for x, y in zip(p.evaluate(u, idx, engine="compiled"), reference(p, u, idx)):
        np.testing.assert_array_equal(x, y)
    # each side of a boundary, as asked
    left = np.clip(idx - 1, 0, len(p) - 1)
    for x, y in zip(p.evaluate(u, left, engine="compiled"), reference(p, u, left)):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("name", ["wander", "arcs", "great circles"])
def test_the_motion_is_the_chain_rule_of_the_references(paths, name):
    p = paths[name]
    rng = np.random.default_rng(6)
    u = np.sort(rng.uniform(p.u0[0], p.u_end, 3001))
    ud, udd = rng.uniform(0, 0.2, u.size), rng.normal(0, 3, u.size)
    idx = p.locate(u)
    X, D1, D2 = reference(p, u, idx)
    want = (X, D1 * ud[:, None], D1 * udd[:, None] + D2 * (ud * ud)[:, None])
    for x, y in zip(p.motion(u, ud, udd, idx, engine="compiled"), want):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(p.motion(u, ud, udd, idx, engine="numpy"), want):  # blends by einsum: round-off
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(y).max())


def test_the_kernel_leaves_only_great_circles_to_the_references(paths):
    """Lines, arcs and blends in the kernel (the arcs' orientation linear); the moves whose tool
    axis turns on a great circle (lines here) left to the numpy references."""
    for name, left in (("arcs", set()), ("great circles", {PrimKind.LINE})):
        p = paths[name]
        u = 0.5 * (p.u0[:-1] + p.u0[1:])
        idx = np.arange(len(p))
        e = np.zeros((0,))
        rest = path_eval(p.kind, p.ref, p.u0, p.s0, p.lines_p, p.blends, p.blend_len, p.arcs.reshape(-1, 24), u, idx,
                         e, e, np.empty((u.size, 5)), np.empty((u.size, 5)), np.empty((u.size, 5)))
        assert set(p.kind[rest].tolist()) == left
        assert not rest[p.kind == PrimKind.BLEND].any()
    assert (paths["arcs"].kind == PrimKind.ARC).sum() >= 2
