"""A refinement's rows spliced by the compiled kernel (``_kernel._splice_rows``) against the numpy
gather (``grid._spliced``'s reference), to the last bit, and on a real refinement."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.planning import _kernel, grid
from orthoglide_cam.planning.grid import build_problem, make_grid, refine_problem
from orthoglide_cam.planning.planner import PLAN_MARGIN
from orthoglide_cam.planning.topp import topp

needs_numba = pytest.mark.skipif(_kernel.kernel is None, reason="numba not installed: only the reference engine")
FIELDS = ("u", "du", "A", "B", "C", "xmax", "ptr", "xv_start", "xv_end", "mvc")


def _random_splice(seed: int):
    """Old rows of 50 intervals (0 to 6 rows each), some split into 4 new intervals of new rows."""
    rng = np.random.default_rng(seed)
    counts = rng.integers(0, 7, 50)
    old_ptr = np.concatenate([[0], np.cumsum(counts)])
    old = tuple(rng.normal(size=old_ptr[-1]) for _ in range(3))
    split = rng.random(50) < 0.3
    new_counts = rng.integers(0, 7, 4 * int(split.sum()))
    new_ptr = np.concatenate([[0], np.cumsum(new_counts)])
    new = tuple(rng.normal(size=new_ptr[-1]) for _ in range(3))
    seg_start, seg_len, k = [], [], 0
    for i in range(50):
        if split[i]:
            seg_start += list(old_ptr[-1] + new_ptr[4 * k:4 * k + 4])
            seg_len += list(new_counts[4 * k:4 * k + 4])
            k += 1
        else:
            seg_start.append(old_ptr[i])
            seg_len.append(counts[i])
    seg_start, seg_len = np.array(seg_start, np.int64), np.array(seg_len, np.int64)
    return np.concatenate([[0], np.cumsum(seg_len)]), seg_start, seg_len, old, new


@needs_numba
@pytest.mark.parametrize("seed", range(4))
def test_the_kernel_splices_as_the_reference(seed):
    ptr, seg_start, seg_len, old, new = _random_splice(seed)
    a = grid._spliced(ptr, seg_start, seg_len, old, new, "compiled")
    b = grid._spliced(ptr, seg_start, seg_len, old, new, "numpy")
    for x, y in zip(a, b):
        assert x.shape == y.shape and np.array_equal(x, y)
    joined = [np.concatenate([o, n]) for o, n in zip(old, new)]  # each interval's rows where they came from
    for j in range(seg_len.size):
        for x, rows in zip(a, joined):
            assert np.array_equal(x[ptr[j]:ptr[j + 1]], rows[seg_start[j]:seg_start[j] + seg_len[j]])


@needs_numba
def test_a_refinement_is_the_same_by_either_splice(machine, jerk_lim, run_stretch):
    """A refinement of real rows (some intervals split): the same problem by either engine's splice."""
    st = run_stretch(60, tilt_deg=30)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    prob = build_problem(st.path, make_grid(st.path), kin, jerk_lim, PLAN_MARGIN, engine="compiled")
    x = topp(prob, engine="compiled")
    a = refine_problem(prob, x, st.path, kin, jerk_lim, PLAN_MARGIN, engine="compiled")
    b = refine_problem(prob, x, st.path, kin, jerk_lim, PLAN_MARGIN, engine="numpy")
    assert a is not None and a.du.size > prob.du.size
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
