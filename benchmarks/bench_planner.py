"""Planner benchmark: cycle times and planning times, each next to its baseline, in one run.

    .venv/bin/python benchmarks/bench_planner.py            # sample programs + corpus
    .venv/bin/python benchmarks/bench_planner.py --quick    # sample programs only

1. Cycle time of ``--planner optimal`` against ``--planner paper`` on every sample program and on
   the corpus programs that read and fit the workspace (../shared/corpus, if present).
2. Cycle time against toppra (``pip install toppra``) on the same path and the same joint limits:
   the joint path of the 5-axis finishing sample's main run, with only the joint speed and
   acceleration limits for both planners; toppra's table is sampled at 1.5 kHz and checked, as
   ours is.
3. Planning time per 1,000 segments: path with blends + time law (the floor's measure), and with
   every controller sample checked; the time law per 1,000 grid points next to toppra's.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np

from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import read_program
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.limits import Ratio
from orthoglide_cam.machine import default_machine
from orthoglide_cam.path import StretchKind
from orthoglide_cam.planning import Limits, check_samples, groupable, join_paths, joins_group, plan_stretch, topp
from orthoglide_cam.planning.grid import build_problem, make_grid, refine_problem
from orthoglide_cam.planning.planner import PLAN_MARGIN, optimal_problem
from orthoglide_cam.run import Settings, build_stretches, run

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "corpus"
RATE = 1500.0


def samples() -> list[Path]:
    folder = resources.files("orthoglide_cam").joinpath("samples")
    return sorted(Path(str(p)) for p in folder.iterdir() if str(p).endswith(".ngc"))


def plan_only(program, m, planner: str):
    """Path + time law + sample checks of every stretch; returns (cycle s, seconds, segments)."""
    t = time.perf_counter()
    sts = build_stretches(program, m)
    lim = Limits.from_machine(m)
    t0 = 0.0
    for st in sts:
        ps = plan_stretch(st, planner=planner, lim=lim, rate_hz=RATE, t0=t0, leg_length_m=m.leg_length_m)
        t0 += ps.duration
    return t0, time.perf_counter() - t, len(program)


def law_only(program, m, lim=None, repeat: int = 3) -> float:
    """Best time [s] of the path + the optimal time laws, grouped as the pipeline plans them,
    without sample checks (what the floor of 50 ms per 1,000 segments measures, and what
    toppra's time compares with)."""
    lim = lim or Limits.from_machine(m)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        group: list = []
        groups = []
        for st in build_stretches(program, m):
            if groupable(st):
                if not joins_group(group, st):
                    groups.append(group)
                    group = []
                group.append(st)
            elif st.path is not None:  # (pieces of long runs come only from iter_stretches)
                groups.append([st])
        groups.append(group)
        for g in (g for g in groups if g):
            joined, first = join_paths(g)
            kin = Kinematics(m.leg_length_m, g[0].tool_length_m)
            optimal_problem(joined, kin, lim, rests=joined.u0[first][1:-1])
        best = min(best, time.perf_counter() - t)
    return best


def cycle_table(paths: list[Path]) -> None:
    m = default_machine()
    print(f"{'program':<24}{'moves':>7}{'optimal s':>12}{'paper s':>12}{'shorter':>9}{'path+law ms/1k':>16}"
          f"{'+checks ms/1k':>15}{'paper+checks ms/1k':>20}")
    for p in paths:
        try:
            prog = read_program(p, start_pose=m.home_pose)
        except GCodeError as e:
            print(f"{p.name:<24} unreadable: {e}")
            continue
        res = run(prog, m, Settings(planner="optimal"))
        if not res.feasible:
            print(f"{p.name:<24} infeasible on this machine (skipped)")
            continue
        (to, so, n), (tp, sp, _) = plan_only(prog, m, "optimal"), plan_only(prog, m, "paper")
        sl = law_only(prog, m)
        print(f"{p.name:<24}{n:>7}{to:>12.3f}{tp:>12.3f}{(1 - to / tp) * 100:>8.1f}%{sl / n * 1e6:>16.1f}"
              f"{so / n * 1e6:>15.1f}{sp / n * 1e6:>20.1f}")


def versus_toppra(path_file: Path) -> None:
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError:
        print("toppra not installed (pip install toppra): comparison skipped")
        return
    m = default_machine()
    prog = read_program(path_file, start_pose=m.home_pose)
    run_st = max((s for s in build_stretches(prog, m) if s.kind == StretchKind.RUN),
                 key=lambda s: s.path.length)
    # Joint limits only, for both: no feed, no Cartesian limit.
    path = run_st.path
    path.feed_tip_m_s = np.full_like(path.feed_tip_m_s, np.inf)
    path.feed_ang_rad_s = np.full_like(path.feed_ang_rad_s, np.inf)
    inf = math.inf
    lim = replace(Limits.from_machine(m), tip_speed=inf, tip_accel=inf, ang_speed=inf, ang_accel=inf)
    kin = Kinematics(m.leg_length_m, run_st.tool_length_m)
    t = time.perf_counter()
    ps = plan_stretch(run_st, planner="optimal", lim=lim, rate_hz=RATE, t0=0.0, leg_length_m=m.leg_length_m)
    ours_s = time.perf_counter() - t
    law_s = math.inf
    for _ in range(3):  # the time law alone (grid, rows, passes, refinement), as toppra's time is
        t = time.perf_counter()
        prob = build_problem(path, make_grid(path), kin, lim, PLAN_MARGIN)
        finer = refine_problem(prob, topp(prob), path, kin, lim, PLAN_MARGIN)
        if finer is not None:
            topp(finer)
        law_s = min(law_s, time.perf_counter() - t)
    chk = check_samples(ps, 0.0, RATE, kin, lim)
    # toppra on the joint path through the same grid nodes.
    u = make_grid(path)
    u = u[np.concatenate([[True], np.diff(u) > 1e-9])]
    X, _, _ = path.evaluate(u)
    q = kin.joint_motion(X).q
    t = time.perf_counter()
    spline = ta.SplineInterpolator(u, q)
    cons = [constraint.JointVelocityConstraint(np.column_stack([-m.joint_speed_max, m.joint_speed_max])),
            constraint.JointAccelerationConstraint(np.column_stack([-m.joint_accel_max, m.joint_accel_max]))]
    inst = algo.TOPPRA(cons, spline, gridpoints=u, parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    theirs_s = time.perf_counter() - t
    if traj is None:
        print("toppra failed on this path")
        return
    tt = np.arange(0.0, traj.duration, 1.0 / RATE)
    qd, qdd = traj(tt, 1), traj(tt, 2)
    over_v = (np.abs(qd) / m.joint_speed_max).max()
    over_a = (np.abs(qdd) / m.joint_accel_max).max()
    print(f"\nvs toppra on {path_file.name}'s main run ({len(path)} primitives, {u.size} grid points), joint limits only:")
    print(f"{'planner':<22}{'cycle s':>10}{'plan ms':>10}{'peak |qdot|/lim':>17}{'peak |qddot|/lim':>18}")
    print(f"{'orthoglide-cam':<22}{ps.duration:>10.4f}{ours_s * 1e3:>10.1f}{chk.peak[Ratio.JOINT_SPEED]:>17.4f}"
          f"{chk.peak[Ratio.JOINT_ACCEL]:>18.4f}")
    print(f"{'toppra ' + ta.__dict__.get('__version__', ''):<22}{traj.duration:>10.4f}{theirs_s * 1e3:>10.1f}"
          f"{over_v:>17.4f}{over_a:>18.4f}")
    print(f"ours / toppra cycle time: {ps.duration / traj.duration:.4f}")
    print(f"time law alone per 1,000 grid points: ours {law_s / u.size * 1e6:.1f} ms (per 1,000 primitives "
          f"{law_s / len(path) * 1e6:.1f} ms), toppra {theirs_s / u.size * 1e6:.1f} ms; ours with every sample "
          f"checked and repaired: {ours_s / u.size * 1e6:.1f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sample programs only")
    args = ap.parse_args()
    paths = samples()
    if not args.quick and CORPUS.is_dir():
        paths += sorted(CORPUS.glob("*.ngc"))
    cycle_table(paths)
    fin = [p for p in samples() if "finishing" in p.name]
    if fin:
        versus_toppra(fin[0])


if __name__ == "__main__":
    main()
