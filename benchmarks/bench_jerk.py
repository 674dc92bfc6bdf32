"""Jerk-limited time laws against their anchors, in one run (issue 16, point 6).

    .venv/bin/python benchmarks/bench_jerk.py            # sample programs + corpus, 50 moves
    .venv/bin/python benchmarks/bench_jerk.py --quick    # sample programs only, 15 moves

Four tables, each figure next to its baseline from the same process:

1. Cycle time with the jerk limits (the default) and without (``--no-jerk-limit``), for
   ``--planner optimal`` and ``--planner paper``, on every sample program
   (orthoglide_cam/samples/*.ngc) and every program of ../shared/corpus that converts (read in
   place with ``--origin auto``; the A/C-table ones with ``--posted-for xyzac``): the price of
   smoothness in % (issue 16 aims at <= 5 % on the finishing sample), and from the summary
   (``Summary.jerk_ratio``) the peak jerk share of either run (the largest over the joints, the
   tip and the angles: |a[k+1] - a[k]| x rate / the jerk limit) and the jerk-limited run's largest
   sampling residual (|v[k+1] - v[k] - (a[k] + a[k+1]) dt / 2| / (acceleration limit x dt)).
2. Per rest-to-rest move, our planned duration against ruckig's time-optimal jerk-limited motion
   between the same two states at rest: in the joints (the inverse model at both ends, every
   joint's speed, acceleration and jerk limit), and in the task (the tip along the chord under
   the feed and the tip's limits, alpha and beta under the angular ones; or, if longer, the tip
   along its path's length under the feed and the tip's acceleration, without jerk: an arc).
   Ruckig ignores the path: each is a lower bound, and so is the larger of the two. The moves: a G61 program of random
   moves in the workspace (tilted tool; G00, G00 reorientations of the tool about a tip that moves
   at most 10 mm, G01 at three feeds) and the rest-to-rest moves of the sample programs. The ratio ours / bound: min, median, 90th percentile, max, per kind of
   move and planner, then the moves farthest above the bound.
3. The default planner against ``paper``: cycle time ratio, with and without the jerk limits (the
   issue's floor: <= 0.90 on the finishing sample).
4. CPU time with the jerk limits and without, best of ``--repeat`` runs alternated: of the
   planning (the path and the time laws with their sample checks and repairs, :class:`PlannerClock`;
   the issue's floor: at most 2x) and of the whole check (plan, sample, check; the program read
   before).

Needs ``ruckig`` (the ``bench`` extra) for table 2; without it that table is skipped.
"""

from __future__ import annotations

import argparse
import math
import time
from importlib import resources
from pathlib import Path

import numpy as np

import orthoglide_cam as oc
from orthoglide_cam.errors import InputError
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import Machine, default_machine
from orthoglide_cam.path import Stretch, StretchKind
from orthoglide_cam.planning import plan_stretch
from orthoglide_cam.run import build_stretches
from orthoglide_cam.run.summary import JERK_RATIO_NAMES

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "corpus"
PLANNERS = ("optimal", "paper")
#: Corpus programs posted for an A/C rotary table (read with --posted-for xyzac).
POSTED_XYZAC = {"boat-xyzac.ngc", "lcnc_impeller-7bl-xyzac.ngc"}
FINISHING = "finishing_5axis.ngc"
#: The kinds of random moves, in turn: (G00 or G01, feed [mm/min], a reorientation: the tip
#: within :data:`REORIENT_M` of where it was, the angles drawn anew).
MOVES = (("G00", None, False), ("G00", None, True), ("G01", 1000.0, False), ("G01", 5000.0, False),
         ("G01", 20000.0, False))
REORIENT_M = 0.01
#: Random moves: wrist centre this far inside the workspace cube [m], tilt within this [deg].
MOVE_MARGIN_M = 0.03
MOVE_TILT_DEG = 30.0


# -- 1, 3, 4: whole programs -----------------------------------------------------------------------

def programs(quick: bool) -> list[tuple[str, Path, dict]]:
    """(label, path, reading keywords) of the sample programs, then of the corpus's."""
    folder = resources.files("orthoglide_cam").joinpath("samples")
    out = [(p.name, p, {}) for p in sorted(Path(str(f)) for f in folder.iterdir() if str(f).endswith(".ngc"))]
    if not quick and CORPUS.is_dir():
        for p in sorted(f for f in CORPUS.iterdir() if f.suffix in (".ngc", ".nc", ".gcode")):
            kw = {"origin_m": "auto"}
            if p.name in POSTED_XYZAC:
                kw["posted_for"] = "xyzac"
            out.append((f"corpus {p.name}", p, kw))
    return out


def configs() -> list[tuple[str, bool]]:
    """(planner, jerk_limit) of the four runs of each program."""
    return [(p, j) for p in PLANNERS for j in (True, False)]


class PlannerClock:
    """CPU time spent planning during a check: building the path (``build_stretches``'s pieces)
    and the planners' calls (``plan_rests``, ``plan_within_reach``, the run planners' ``push``),
    their sample checks and repairs included; not the output stage (the emission of the
    samples, the output checks, the summary), which is the same work per sample either way."""

    def __init__(self):
        self.cpu_s = 0.0
        self._saved: list = []

    def _timed(self, fn):
        def timed(*a, **k):
            t = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                self.cpu_s += time.process_time() - t
        return timed

    def _timed_iter(self, fn):
        def timed(*a, **k):
            it = iter(fn(*a, **k))
            while True:
                t = time.process_time()
                try:
                    item = next(it)
                except StopIteration:
                    self.cpu_s += time.process_time() - t
                    return
                self.cpu_s += time.process_time() - t
                yield item
        return timed

    def __enter__(self):
        from orthoglide_cam.planning import RunPlanner, WholeRunPlanner
        from orthoglide_cam.run import pipeline

        for owner, name, wrap in ((pipeline, "plan_rests", self._timed), (pipeline, "plan_within_reach", self._timed),
                                  (pipeline, "build_stretches", self._timed_iter), (RunPlanner, "push", self._timed),
                                  (WholeRunPlanner, "push", self._timed)):
            fn = getattr(owner, name)
            self._saved.append((owner, name, fn))
            setattr(owner, name, wrap(fn))
        return self

    def __exit__(self, *exc):
        for owner, name, fn in reversed(self._saved):
            setattr(owner, name, fn)


def measure(prog: oc.Program, planner: str, jerk_limit: bool) -> dict:
    """One check of a program already read: cycle time, peak jerk share, largest residual, CPU s
    of the whole check and of its planning (:class:`PlannerClock`)."""
    cpu = time.process_time()
    with PlannerClock() as clock:
        s = oc.check(prog, settings=oc.Settings(planner=planner, jerk_limit=jerk_limit)).summary
    cpu = time.process_time() - cpu
    jr = s.jerk_ratio
    if not s.samples or not jr:
        return {"error": "not planned (a programmed pose out of range)"}
    worst = max(JERK_RATIO_NAMES, key=lambda k: jr[k].jerk)
    res = max(JERK_RATIO_NAMES, key=lambda k: jr[k].residual)
    return {"cycle_s": s.cycle_time_s, "jerk": jr[worst].jerk, "jerk_of": worst, "residual": jr[res].residual,
            "feasible": s.feasible, "cpu_s": cpu, "plan_cpu_s": clock.cpu_s}


def measure_program(path: Path, kw: dict, repeat: int) -> dict:
    """The four runs of a program, each ``repeat`` times alternated; the CPU times are the best."""
    try:
        prog = oc.read(path, **kw)
    except InputError as e:
        return {"error": e.message.split(";")[0][:70]}
    rows: dict = {}
    for _ in range(repeat):
        for c in configs():
            try:
                r = measure(prog, *c)
            except InputError as e:
                return {"error": e.message.split(";")[0][:70]}
            if "error" in r:
                return r
            if c in rows:
                r["cpu_s"] = min(r["cpu_s"], rows[c]["cpu_s"])
                r["plan_cpu_s"] = min(r["plan_cpu_s"], rows[c]["plan_cpu_s"])
            rows[c] = r
    return rows


def price_cells(rows: dict, planner: str) -> str:
    j, f = rows[(planner, True)], rows[(planner, False)]
    mark = "" if j["feasible"] and f["feasible"] else "!"
    return (f"{j['cycle_s']:9.3f} {f['cycle_s']:9.3f} {(j['cycle_s'] / f['cycle_s'] - 1) * 100:+6.1f}%{mark:1} "
            f"{j['jerk'] * 100:5.1f}% {j['jerk_of'][:4]:<4} {f['jerk'] * 100:6.0f}% {j['residual'] * 100:5.1f}%")


def table_cycle(results: list[tuple[str, dict]]) -> None:
    head = f"{'jerk s':>9} {'free s':>9} {'price':>7} {'jerk':>11} {'free jerk':>8} {'resid.':>6}"
    print(f"\n1. Cycle time with the jerk limits (jerk) and without (free, --no-jerk-limit)\n"
          f"{'program':<40} | {'optimal':<{len(head)}} | paper\n{'':<40} | {head} | {head}")
    for label, rows in results:
        if "error" in rows:
            print(f"{label[:40]:<40} | {rows['error']}")
            continue
        print(f"{label[:40]:<40} | {price_cells(rows, 'optimal')} | {price_cells(rows, 'paper')}")
    print("price: the cycle time's increase from the jerk limits (issue 16: <= 5 % on the finishing sample; ! a run "
          "infeasible); jerk, free jerk: the peak jerk share of the jerk-limited run (and of what) and of the free "
          "one, the largest over the joints, the tip and the angles; resid.: the jerk-limited run's largest sampling "
          "residual as a share of (acceleration limit x dt)")


def table_paper(results: list[tuple[str, dict]]) -> None:
    print(f"\n3. The default planner against paper: optimal cycle / paper cycle\n"
          f"{'program':<40} {'jerk-limited':>13} {'free':>8}")
    for label, rows in results:
        if "error" in rows:
            continue
        ratio = [rows[("optimal", j)]["cycle_s"] / rows[("paper", j)]["cycle_s"] for j in (True, False)]
        floor = "  (floor <= 0.90: " + ("met)" if ratio[0] <= 0.90 else "NOT met)") if label == FINISHING else ""
        print(f"{label[:40]:<40} {ratio[0]:>13.3f} {ratio[1]:>8.3f}{floor}")


def table_cpu(results: list[tuple[str, dict]], repeat: int) -> None:
    print(f"\n4. CPU time, best of {repeat}, with the jerk limits / without: planning (path and time laws,"
          f" their sample checks and repairs:\n   PlannerClock) and the whole check (plan, sample, check, summary)\n"
          f"{'program':<40} {'plan jerk':>9} {'free':>7} {'ratio':>6} {'check jerk':>10} {'free':>7} {'ratio':>6}"
          f" {'paper plan':>10} {'ratio':>6}")
    keys = ("plan_cpu_s", "cpu_s")
    tot = {(c, k): 0.0 for c in configs() for k in keys}
    for label, rows in results:
        if "error" in rows:
            continue
        for c in configs():
            for k in keys:
                tot[(c, k)] += rows[c][k]
        o, of, p, pf = (rows[c] for c in (("optimal", True), ("optimal", False), ("paper", True), ("paper", False)))
        print(f"{label[:40]:<40} {o['plan_cpu_s']:>9.3f} {of['plan_cpu_s']:>7.3f} {o['plan_cpu_s'] / of['plan_cpu_s']:>6.2f}"
              f" {o['cpu_s']:>10.3f} {of['cpu_s']:>7.3f} {o['cpu_s'] / of['cpu_s']:>6.2f}"
              f" {p['plan_cpu_s']:>10.3f} {p['plan_cpu_s'] / pf['plan_cpu_s']:>6.2f}")
    t = (lambda c, k: tot[((c, True), k)] / tot[((c, False), k)])  # noqa: E731
    print(f"{'all of them':<40} {tot[(('optimal', True), 'plan_cpu_s')]:>9.3f} {tot[(('optimal', False), 'plan_cpu_s')]:>7.3f}"
          f" {t('optimal', 'plan_cpu_s'):>6.2f} {tot[(('optimal', True), 'cpu_s')]:>10.3f}"
          f" {tot[(('optimal', False), 'cpu_s')]:>7.3f} {t('optimal', 'cpu_s'):>6.2f}"
          f" {tot[(('paper', True), 'plan_cpu_s')]:>10.3f} {t('paper', 'plan_cpu_s'):>6.2f}\n"
          "(the issue's floor: planning time with the jerk limits at most 2x planning without)")


# -- 2: rest-to-rest moves against ruckig -----------------------------------------------------------

def random_moves_gcode(n: int, machine: Machine | None = None, seed: int = 16) -> str:
    """A G61 program of ``n`` random moves in the workspace (machine frame = program frame) after a
    first pose (where the tool is taken to be): the wrist centre uniform in the cube less
    :data:`MOVE_MARGIN_M`, alpha and beta uniform within :data:`MOVE_TILT_DEG`; the kinds of
    :data:`MOVES` in turn."""
    m = machine or default_machine()
    rng = np.random.default_rng(seed)
    lo, hi = np.array(m.wrist_centre_min_m) + MOVE_MARGIN_M, np.array(m.wrist_centre_max_m) - MOVE_MARGIN_M
    l = m.tool_length_m

    def offset(ab):  # wrist centre - tip
        sa, ca, sb, cb = np.sin(ab[0]), np.cos(ab[0]), np.sin(ab[1]), np.cos(ab[1])
        return l * np.array([sb, -sa * cb, ca * cb])

    lines = ["G21 G90 G94 G17", "G61 (exact stop: every move rest to rest)"]
    tip = None
    for k in range(n + 1):
        move, feed, reorient = MOVES[0] if k == 0 else MOVES[(k - 1) % len(MOVES)]
        while True:
            ab = np.radians(rng.uniform(-MOVE_TILT_DEG, MOVE_TILT_DEG, 2))
            if reorient:
                new_tip = tip + rng.uniform(-REORIENT_M, REORIENT_M, 3)
            else:
                new_tip = rng.uniform(lo, hi) - offset(ab)
            c = new_tip + offset(ab)
            if np.all(c >= lo) and np.all(c <= hi):
                break
        tip = new_tip
        x, y, z = tip * 1e3
        a, b = np.degrees(ab)
        lines.append(f"{move} X{x:.4f} Y{y:.4f} Z{z:.4f} A{a:.4f} B{b:.4f}" + ("" if feed is None else f" F{feed:g}"))
    return "\n".join(lines + ["M30", ""])


def rest_stretches(prog: oc.Program, machine: Machine) -> list[Stretch]:
    """The program's rest-to-rest moves as the pipeline builds them (from the home pose, without
    the approach and the return)."""
    sts = build_stretches(prog, machine, oc.Settings(approach=False))
    return [s for s in sts if s.kind == StretchKind.REST and s.path is not None and s.path.length > 0.0]


def ruckig_duration(p0: np.ndarray, p1: np.ndarray, v: np.ndarray, a: np.ndarray, j: np.ndarray) -> float:
    """Ruckig's time-optimal duration [s] from rest at p0 to rest at p1 (n,) within the speeds v,
    accelerations a and jerks j (n,), every degree of freedom on its own limits, synchronized."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory  # the bench extra

    n = p0.size
    inp = InputParameter(n)
    inp.current_position, inp.target_position = p0.tolist(), p1.tolist()
    inp.current_velocity = inp.current_acceleration = inp.target_velocity = inp.target_acceleration = [0.0] * n
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = v.tolist(), a.tolist(), j.tolist()
    traj = Trajectory(n)
    res = Ruckig(n).calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig: {res}")
    return float(traj.duration)


def trapezoid_duration(length_m: float, v: float, a: float) -> float:
    """The least duration [s] of a rest-to-rest motion over ``length_m`` within the speed v and the
    acceleration a (no jerk limit): a bound on the tip along its path, whatever its curvature
    (the tip's acceleration is at least its tangential one)."""
    if length_m >= v * v / a:
        return length_m / v + v / a
    return 2.0 * math.sqrt(length_m / a)


def tip_length_m(path, n: int = 4001) -> float:
    """The length [m] of the tip's path (u also counts the angles), by a fine polyline."""
    x = path.evaluate(np.linspace(path.u0[0], path.u_end, n))[0][:, :3]
    return float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())


def move_kind(st: Stretch, chord_m: float) -> str:
    if st.rapid:
        return "G00" if chord_m > 2 * REORIENT_M else f"G00 < {2 * REORIENT_M * 1e3:g} mm"
    return f"G01 F{float(st.path.feed_tip_m_s[0]) * 60e3:g}"


def compare_move(st: Stretch, machine: Machine, lim: Limits) -> dict:
    """One rest-to-rest move: our duration per planner (the default settings: jerk-limited) and
    ruckig's bounds in the joints and in the task."""
    path = st.path
    poses = path.evaluate(np.array([path.u0[0], path.u_end]))[0]
    q = Kinematics(machine.leg_length_m, st.tool_length_m).inverse(poses)
    joints = ruckig_duration(q[0], q[1], lim.joint_speed, lim.joint_accel, lim.joint_jerk)
    chord = float(np.linalg.norm(poses[1, :3] - poses[0, :3]))
    feed = min(float(path.feed_tip_m_s.min()), lim.tip_speed)
    task = ruckig_duration(np.r_[0.0, poses[0, 3:]], np.r_[chord, poses[1, 3:]], np.r_[feed, lim.ang_speed, lim.ang_speed],
                           np.r_[lim.tip_accel, lim.ang_accel, lim.ang_accel], np.r_[lim.tip_jerk, lim.ang_jerk, lim.ang_jerk])
    task = max(task, trapezoid_duration(tip_length_m(path), feed, lim.tip_accel))
    ours = {p: plan_stretch(st, planner=p, lim=lim, rate_hz=machine.rate_hz, t0=0.0,
                            leg_length_m=machine.leg_length_m).duration for p in PLANNERS}
    return {"kind": move_kind(st, chord), "line": st.first_line, "length_mm": path.length * 1e3, "chord_mm": chord * 1e3,
            "tilt_deg": float(np.degrees(np.abs(poses[1, 3:] - poses[0, 3:]).max())), "ours": ours,
            "joints": joints, "task": task}


def compare_moves(stretches: list[Stretch], machine: Machine | None = None, origin: str = "") -> list[dict]:
    m = machine or default_machine()
    lim = Limits.from_machine(m)
    return [dict(compare_move(st, m, lim), origin=origin) for st in stretches]


def spread(r: np.ndarray) -> str:
    return f"{r.min():6.3f} {np.median(r):6.3f} {np.quantile(r, 0.9):6.3f} {r.max():6.3f}"


def table_moves(moves: list[dict]) -> None:
    head = f"{'min':>6} {'median':>6} {'p90':>6} {'max':>6}"
    print(f"\n2. Rest-to-rest moves: our duration / ruckig's (joints: the joint limits; both: the larger of the joint "
          f"and the task bounds)\n{'moves':<28} {'n':>3} | {'optimal / joints':<27} | {'optimal / both':<27} | "
          f"{'paper / joints':<27} | paper / both\n{'':<28} {'':>3} | {head} | {head} | {head} | {head}")
    groups = {}
    for mv in moves:
        groups.setdefault(f"{mv['origin']} {mv['kind']}", []).append(mv)
    groups["all"] = moves
    for name, g in groups.items():
        cells = []
        for p in PLANNERS:
            ours = np.array([mv["ours"][p] for mv in g])
            cells += [spread(ours / np.array([mv["joints"] for mv in g])),
                      spread(ours / np.array([max(mv["joints"], mv["task"]) for mv in g]))]
        print(f"{name[:28]:<28} {len(g):>3} | " + " | ".join(cells))
    print("the moves farthest above the larger bound (optimal planner):")
    print(f"  {'move':<28} {'line':>5} {'length mm':>10} {'tilt deg':>9} {'optimal s':>10} {'paper s':>9} "
          f"{'joints s':>9} {'task s':>8} {'ratio':>6}")
    worst = sorted(moves, key=lambda mv: mv["ours"]["optimal"] / max(mv["joints"], mv["task"]), reverse=True)[:5]
    for mv in worst:
        b = max(mv["joints"], mv["task"])
        print(f"  {(mv['origin'] + ' ' + mv['kind'])[:28]:<28} {mv['line']:>5} {mv['length_mm']:>10.1f} "
              f"{mv['tilt_deg']:>9.1f} {mv['ours']['optimal']:>10.4f} {mv['ours']['paper']:>9.4f} {mv['joints']:>9.4f} "
              f"{mv['task']:>8.4f} {mv['ours']['optimal'] / b:>6.3f}")


def sample_moves(machine: Machine) -> list[dict]:
    """The rest-to-rest moves of the sample programs, compared."""
    out = []
    for label, path, kw in programs(quick=True):
        out += compare_moves(rest_stretches(oc.read(path, machine, **kw), machine), machine, Path(label).stem)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sample programs only, 15 random moves")
    ap.add_argument("--moves", type=int, default=None, help="random moves (default 50, 15 with --quick)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each check for its CPU time (best of)")
    args = ap.parse_args()
    t_start = time.perf_counter()
    m = default_machine()
    results = []
    for label, path, kw in programs(args.quick):
        results.append((label, measure_program(path, kw, args.repeat)))
        print(f"  ({label}: {time.perf_counter() - t_start:.0f} s)", flush=True)
    table_cycle(results)
    try:
        import ruckig  # noqa: F401
    except ImportError:
        print("\n2. skipped: ruckig is not installed (pip install ruckig, or the bench extra)")
    else:
        n = args.moves if args.moves is not None else (15 if args.quick else 50)
        prog = oc.read(random_moves_gcode(n, m).encode(), m, name="random-moves.ngc")
        table_moves(compare_moves(rest_stretches(prog, m), m, "random") + sample_moves(m))
    table_paper(results)
    table_cpu(results, args.repeat)
    print(f"\n({time.perf_counter() - t_start:.0f} s in all)")


if __name__ == "__main__":
    main()
