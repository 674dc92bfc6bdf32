"""The compiled kernels against their numpy references: the row compaction to the last bit, the
passes to round-off."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.planning import _kernel, topp
from orthoglide_cam.planning.grid import build_problem, make_grid

needs_numba = pytest.mark.skipif(_kernel.kernel is None, reason="numba not installed: only the reference engine")


@needs_numba
def test_compiled_kernel_equals_reference(machine, lim, run_stretch):
    st = run_stretch()
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    prob = build_problem(st.path, make_grid(st.path), kin, lim, 0.998)
    a = topp(prob, engine="compiled")
    b = topp(prob, engine="numpy")
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-15)
    assert a.max() > 0
    xa, same_a = topp(prob, engine="compiled", window=True)
    xb, same_b = topp(prob, engine="numpy", window=True)
    assert same_a == same_b and 0 < same_a < prob.u.size
    np.testing.assert_allclose(xa, xb, rtol=1e-10, atol=1e-15)


@needs_numba
@pytest.mark.parametrize("joints", [True, False])
def test_compiled_rows_equal_the_reference_rows(machine, lim, run_stretch, joints):
    """The compiled kernel builds and compacts the rows itself: the same rows, in the same order,
    with the same speed limits, as the numpy reference (to the last bit)."""
    st = run_stretch(80, tilt_deg=25)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m) if joints else None
    u = make_grid(st.path)
    a = build_problem(st.path, u, kin, lim, 0.998, engine="compiled")
    b = build_problem(st.path, u, kin, lim, 0.998, engine="numpy")
    assert np.array_equal(a.ptr, b.ptr) and a.ptr[-1] > u.size
    for f in ("A", "B", "C", "xmax", "mvc", "xv_start", "xv_end"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
