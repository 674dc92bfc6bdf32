"""The grid's rows and the jerk bounds by compiled code against their numpy references, to the last
bit: the rows made from the path's derivatives (grid._compact_block), the range minimum of the
erosion (_grid_kernel.range_min), and the jerk speed bound with each point evaluated once."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.path import PathBuilder
from orthoglide_cam.planning import _grid_kernel, _kernel, grid, jerk
from orthoglide_cam.planning.grid import build_problem, make_grid, refine_problem
from orthoglide_cam.planning.planner import PLAN_MARGIN
from orthoglide_cam.planning.topp import topp

needs_numba = pytest.mark.skipif(_kernel.kernel is None, reason="numba not installed: only the reference engine")
FIELDS = ("u", "du", "A", "B", "C", "xmax", "ptr", "xv_start", "xv_end", "mvc")

ARCS = """G21 G90 G94 G64 P0.02
G00 X-60 Y-40 Z-150 A0 B0
G01 F2400 X-40 Y-40 Z-150 A5 B-3
G02 X-20 Y-40 Z-148 I10 J0 A10 B0
G03 X-20 Y-20 I0 J10 A0 B8
G18 G02 X-10 Y-18 Z-148 I5 K0
G17 G01 X-10 Y-10 A-10 B0
G01 X-10.2 Y-10 F600
G00 X-50 Y-50 Z-140
M30
"""


def _same(a, b):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and np.array_equal(x, y), f


def _arc_stretch(machine):
    prog = read_program(ARCS, name="arcs.ngc", start_pose=machine.home_pose)
    builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=2e-5, speed_scale=1.0,
                          default_tool_length_m=machine.tool_length_m,
                          accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                          accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2)
    runs = [s for s in builder.iter_stretches(prog, home_pose=machine.home_pose) if s.path is not None]
    return max(runs, key=lambda s: len(s.path))


@needs_numba
@pytest.mark.parametrize("joints", [True, False])
def test_rows_from_the_derivatives_equal_the_reference(machine, jerk_lim, run_stretch, joints):
    """Arcs, helices in two planes, a feed change, blends (their quarter points), lines with the
    tool still (flat rows: no angle term) and a rapid: the compiled rows and bounds are the
    reference's, bit for bit; so are those of a refinement (scattered intervals) and the passes."""
    for st in (_arc_stretch(machine), run_stretch(60, tilt_deg=30)):
        kin = Kinematics(machine.leg_length_m, st.tool_length_m) if joints else None
        u = make_grid(st.path)
        a = build_problem(st.path, u, kin, jerk_lim, PLAN_MARGIN, engine="compiled")
        b = build_problem(st.path, u, kin, jerk_lim, PLAN_MARGIN, engine="numpy")
        _same(a, b)
        assert a.ptr[-1] > u.size and np.isfinite(a.xmax).any()
        x = topp(a, engine="numpy")
        fa = refine_problem(a, x, st.path, kin, jerk_lim, PLAN_MARGIN, engine="compiled")
        fb = refine_problem(b, x, st.path, kin, jerk_lim, PLAN_MARGIN, engine="numpy")
        assert (fa is None) == (fb is None)
        if fa is not None:
            _same(fa, fb)


@needs_numba
def test_the_kernels_output_grows_when_full(machine, lim, run_stretch, monkeypatch):
    """Made for no rows per interval, the compaction's output grows as it fills: the same rows."""
    st = run_stretch(30)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    a = build_problem(st.path, u, kin, lim, 0.998, engine="compiled")
    monkeypatch.setattr(grid, "ROWS_KEPT_GUESS", 0)
    _same(build_problem(st.path, u, kin, lim, 0.998, engine="compiled"), a)


@needs_numba
def test_a_changed_row_is_seen(machine, lim, run_stretch):
    """The comparison above can fail: another margin changes the rows."""
    st = run_stretch(30)
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    u = make_grid(st.path)
    a = build_problem(st.path, u, kin, lim, 0.998, engine="compiled")
    b = build_problem(st.path, u, kin, lim, 0.997, engine="numpy")
    with pytest.raises(AssertionError):
        _same(a, b)


@functools.lru_cache(maxsize=None)
def _copy(name):
    """A standalone compiled copy of the jerk kernels' inner function ``name`` (the kernel's own is
    called from compiled code only: it has no Python wrapper), compiled once per process."""
    numba = pytest.importorskip("numba")
    return numba.njit(_grid_kernel._KERNELS._py[name])


def _range_cases(rng, n):
    src = rng.normal(size=n) * np.exp(rng.normal(size=n))
    src[rng.integers(0, n, 5)] = np.inf
    lo = rng.integers(0, n, n)
    span = np.where(rng.random(n) < 0.9, rng.integers(0, 6, n), rng.integers(0, n, n))
    hi = np.minimum(lo + span, n - 1)
    return src, lo.astype(np.int64), hi.astype(np.int64)


@needs_numba
@pytest.mark.parametrize("n", [1, 2, 3, 17, 1000, 4097])
def test_range_min_equals_the_sparse_table_of_arrays(n):
    rng = np.random.default_rng(n)
    src, lo, hi = _range_cases(rng, n)
    got = _copy("_range_min")(src, lo, hi)
    want = jerk._range_min_numpy(src, lo, hi)
    assert np.array_equal(got, want)
    brute = np.array([src[a:b + 1].min() for a, b in zip(lo, hi)])
    assert np.array_equal(got, brute)
    if n > 2:  # NaN wins, as with np.minimum
        src[lo[0]] = np.nan
        assert np.isnan(_copy("_range_min")(src, lo, hi)[0])


@needs_numba
@pytest.mark.parametrize("seed", [5, 6])
def test_erode_both_engines(seed):
    rng = np.random.default_rng(seed)
    u = np.cumsum(rng.random(3000) * 2e-3)
    u[100:103] = u[100]  # (equal nodes: the searches' sides)
    x = np.exp(rng.normal(size=u.size))
    x[rng.integers(0, u.size, 20)] = np.inf
    radius = rng.random(u.size) * (2e-2 if seed == 5 else 2.0)  # short reaches, then most of the grid
    radius[::7] = 0.0
    for breaks in (None, np.array([10, 11, 500, 2999]), np.array([0, 1, 1500])):
        a = jerk.erode(u, x, radius, breaks, engine="compiled")
        b = jerk.erode(u, x, radius, breaks, engine="numpy")
        assert np.array_equal(a, b)
        assert (a <= x).all() and (a < x).any()


@needs_numba
def test_the_galloping_searches_are_searchsorteds():
    rng = np.random.default_rng(3)
    u = np.sort(rng.integers(0, 400, 1000).astype(float))  # many equal values
    left, right = _copy("_left"), _copy("_right")
    for i in rng.integers(0, u.size, 300):
        for r in (0.0, 0.5, 1.0, 3.0, 1e3):
            want_lo = np.searchsorted(u, u[i] - r, side="left")
            want_hi = np.searchsorted(u, u[i] + r, side="right")
            # from any guess: none, the answer itself or next to it, far on either side, out of range
            for g in (-5, 0, i, want_lo - 1, want_lo, want_lo + 1, want_hi - 1, want_hi, want_hi + 1,
                      int(rng.integers(0, u.size)), u.size, u.size + 7):
                assert left(u, u[i] - r, i, g) == want_lo
                assert right(u, u[i] + r, i, g) == want_hi


def _jerk_speed_bound_twice(path, u, kin, lim):
    """The jerk bound as it was: both ends of every interval evaluated and projected."""
    du = np.diff(u)
    own = path.locate(0.5 * (u[:-1] + u[1:]))
    ends = [path.evaluate(w, own) for w in (u[:-1], u[1:])]
    share = jerk.JERK_BOUND_SHARE
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(du > 0, 1.0 / du, 0.0)
        d3 = (ends[1][2] - ends[0][2]) * inv[:, None]
        j = [np.linalg.norm(d3[:, :3], axis=1) / (share * lim.tip_jerk),
             np.abs(d3[:, 3:]).max(axis=1) / (share * lim.ang_jerk)]
        if kin is not None:
            q2a, q2b = (kin.joint_motion(*e).qddot for e in ends)
            j.append((np.abs(q2b - q2a) * inv[:, None] / (share * lim.joint_jerk)).max(axis=1))
        worst = np.maximum.reduce(j)
        per = np.where(worst > 0, worst ** (-2.0 / 3.0), np.inf)
    bound = np.full(u.size, np.inf)
    bound[:-1] = per
    bound[1:] = np.minimum(bound[1:], per)
    return bound


@pytest.mark.parametrize("engine", ["numpy", pytest.param("compiled", marks=needs_numba)])
@pytest.mark.parametrize("joints", [True, False])
def test_jerk_speed_bound_evaluates_each_point_once_with_the_same_values(machine, jerk_lim, run_stretch, joints,
                                                                          engine):
    for st in (_arc_stretch(machine), run_stretch(50, tilt_deg=20)):
        kin = Kinematics(machine.leg_length_m, st.tool_length_m) if joints else None
        u = make_grid(st.path)
        for part in (u, u[7:], u[:2]):
            got = jerk.jerk_speed_bound(st.path, part, kin, jerk_lim, engine=engine)
            assert np.array_equal(got, _jerk_speed_bound_twice(st.path, part, kin, jerk_lim))
        assert np.isfinite(got).all() or part.size == 2
