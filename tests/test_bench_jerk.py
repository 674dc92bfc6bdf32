"""benchmarks/bench_jerk.py: its comparison with ruckig runs, and ruckig's durations are lower bounds
of ours (a bound that fails would mean a law over a limit between the samples, or a wrong bound)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import orthoglide_cam as oc

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_jerk.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_jerk", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_ruckig_bounds_our_rest_to_rest_moves():
    pytest.importorskip("ruckig")
    bench = _bench()
    m = oc.default_machine()
    prog = oc.read(bench.random_moves_gcode(3, m).encode(), m, name="random-moves.ngc")
    stretches = bench.rest_stretches(prog, m)
    assert len(stretches) == 3
    moves = bench.compare_moves(stretches, m, "random")
    for mv in moves:
        for planner in bench.PLANNERS:
            assert mv["ours"][planner] >= mv["joints"] * (1 - 1e-9)
            assert mv["ours"][planner] >= mv["task"] * (1 - 1e-9)
    assert [mv["kind"] for mv in moves] == ["G00", "G00 < 20 mm", "G01 F1000"]


def test_bounds_of_one_degree_of_freedom():
    pytest.importorskip("ruckig")
    import numpy as np

    bench = _bench()
    # 4 m within 1 m/s, 1 m/s^2, 1 m/s^3: the S-curve reaches 1 m/s in 2 s (1 s of jerk up, 1 s
    # down) over 1 m, cruises 2 m, and stops in 2 s over 1 m.
    t = bench.ruckig_duration(np.zeros(1), np.array([4.0]), np.ones(1), np.ones(1), np.ones(1))
    assert t == pytest.approx(6.0)
    assert bench.trapezoid_duration(4.0, 1.0, 1.0) == pytest.approx(5.0)
    assert bench.trapezoid_duration(0.25, 1.0, 1.0) == pytest.approx(1.0)


def test_the_planner_clock_times_the_planning_within_the_check():
    """Table 4's planning time: positive, within the whole check's, and the functions it wraps
    are the package's own again afterwards."""
    import time

    from orthoglide_cam.planning import RunPlanner
    from orthoglide_cam.run import pipeline

    bench = _bench()
    before = (pipeline.plan_rests, pipeline.build_stretches, RunPlanner.push)
    prog = oc.read(b"G21 G90 G64 P0.05\nG00 X0 Y0 Z-72\nG01 X20 F3000\nG01 Y20\nG01 X0\nG00 Z-60\nM30\n",
                   name="clock.ngc")
    cpu = time.process_time()
    with bench.PlannerClock() as clock:
        oc.check(prog)
    cpu = time.process_time() - cpu
    assert 0.0 < clock.cpu_s <= cpu
    assert (pipeline.plan_rests, pipeline.build_stretches, RunPlanner.push) == before
    row = bench.measure(prog, "optimal", True)
    assert 0.0 < row["plan_cpu_s"] <= row["cpu_s"]
