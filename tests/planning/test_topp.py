"""The grid, its constraint rows and the reachability passes."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.planning import GridLaw, PlanningError, topp
from orthoglide_cam.planning.grid import build_problem, interval_rows, make_grid, node_bounds
from orthoglide_cam.planning.topp import topp_numpy


def _full_rows(machine, lim, st, u, margin=1.0):
    """Every row of every interval, before compaction (what the compacted rows must imply)."""
    kin = Kinematics(machine.leg_length_m, st.tool_length_m)
    idx = st.path.locate(0.5 * (u[:-1] + u[1:]))
    A, B, C, xs, xe = interval_rows(st.path, u[:-1], u[1:], idx, kin, lim, margin)
    return A, B, C, node_bounds(xs, xe)


@pytest.fixture(scope="module")
def problem(machine, lim, run_stretch):
    """A run, its grid and its problem at the full limits."""
    st = run_stretch()
    u = make_grid(st.path)
    return st, u, build_problem(st.path, u, Kinematics(machine.leg_length_m, st.tool_length_m), lim, 1.0)


def test_topp_respects_limits_at_the_grid(machine, lim, problem):
    """At every grid interval, the planned (w, x_i) satisfy every row (start, middle, quarters,
    end) of the full set, not only the compacted rows the planner keeps."""
    st, u, prob = problem
    assert prob.A.size < 0.5 * (u.size - 1) * 70  # compaction keeps a fraction of the rows
    x = topp(prob)
    A, B, C, xmax = _full_rows(machine, lim, st, u)
    w = np.diff(x) / (2 * np.diff(u))
    lhs = A * w[:, None] + B * x[:-1, None]
    assert np.all(lhs <= C * (1 + 1e-7) + 1e-9)
    assert np.all(x <= xmax * (1 + 1e-9) + 1e-15)
    assert x[0] == 0 and x[-1] == 0


def test_topp_is_optimal_against_a_slower_law(machine, lim, problem):
    """Any admissible law is slower: scale the optimum down everywhere and it only gets slower,
    while the optimum is not dominated: raising one grid value breaks a row."""
    st, u, prob = problem
    x = topp(prob)
    fast = GridLaw(u, x).duration
    assert GridLaw(u, 0.9 * x).duration > fast
    i = int(np.argmax(x))
    x2 = x.copy()
    x2[i] *= 1.05
    A, B, C, xmax = _full_rows(machine, lim, st, u)
    w = np.diff(x2) / (2 * np.diff(u))
    lhs = A * w[:, None] + B * x2[:-1, None]
    assert np.any(lhs > C * (1 + 1e-9)) or np.any(x2 > xmax * (1 + 1e-9))


def test_compaction_is_exact(machine, lim, run_stretch):
    """The law planned on the compacted rows equals the law planned on all of them."""
    st = run_stretch()
    u = make_grid(st.path)
    prob = build_problem(st.path, u, Kinematics(machine.leg_length_m, st.tool_length_m), lim, 0.998)
    A, B, C, xmax = _full_rows(machine, lim, st, u, 0.998)
    full = topp_numpy(np.diff(u), A, B, C, xmax, 0.0, 0.0)
    np.testing.assert_allclose(topp(prob), full, rtol=1e-10, atol=1e-15)


def test_a_grid_too_large_is_refused_with_its_line(run_stretch):
    st = run_stretch()
    n = make_grid(st.path).size - 1
    assert make_grid(st.path, max_intervals=n).size == n + 1
    with pytest.raises(PlanningError, match=f"needs {n:,} planning grid intervals") as e:
        make_grid(st.path, max_intervals=n - 1)
    assert e.value.line in set(st.path.line.tolist())
