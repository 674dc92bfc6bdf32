"""The planner's grid rows and jerk bounds: this tree's code against an older commit's, same inputs.

Records every ``build_problem`` and ``jerk_bounds`` call that a ``check`` of each program makes
(this tree's code, the program streamed as ``api.check(path)`` reads it), then runs those calls
again with this tree's functions and with the older commit's (``--baseline``, unpacked with ``git
archive`` into a temporary folder and imported as another package: its grid, compaction, jerk and
planning kernels; the path and the kinematics are this tree's, given to both), alternated, best of
--repeat, in CPU and wall time. Both are run with ``engine="compiled"`` and their kernels compiled
before timing. Every result is compared, bit for bit.

    .venv/bin/python benchmarks/bench_grid.py                   # the spiral and the hour program
    .venv/bin/python benchmarks/bench_grid.py --spiral 20000 --hour 0 --repeat 5
    .venv/bin/python benchmarks/bench_grid.py --check --repeat 3   # whole checks, old and new code

``--check`` times whole ``api.check(path)`` runs instead, the planner given the older commit's
``build_problem``, ``refine_problem`` and ``jerk_bounds`` or this tree's (everything else this
tree's), alternated, best of --repeat, and compares their summaries.

Programs: the 50,000-line 5-axis spiral of ``bench_reader.py`` (``make_spiral``) and the hour
program of ``bench_memory.py`` (``make_program(path, 51430, 0.7, 600.0)``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_memory import make_program  # noqa: E402
from bench_reader import make_spiral  # noqa: E402

from orthoglide_cam import api  # noqa: E402
from orthoglide_cam.machine import default_machine  # noqa: E402
from orthoglide_cam.planning import _grid_kernel, _kernel, grid, jerk, planner, windows  # noqa: E402

#: The commit before the grid's rows and jerk bounds were compiled (issue 17).
BASELINE = "9712587"
BASE_PACKAGE = "orthoglide_cam_base"


def baseline_package(rev: str):
    """The older commit's package, unpacked once into a temporary folder and imported under
    another name (its imports are relative); returns its grid and jerk modules."""
    where = Path(tempfile.gettempdir()) / f"orthoglide-cam-bench-grid-{rev}"
    pkg = where / BASE_PACKAGE
    if not pkg.exists():
        where.mkdir(parents=True, exist_ok=True)
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "orthoglide_cam"], check=True,
                             capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=tar, check=True)
        (where / "orthoglide_cam").rename(pkg)
    sys.path.insert(0, str(where))
    return (importlib.import_module(f"{BASE_PACKAGE}.planning.grid"),
            importlib.import_module(f"{BASE_PACKAGE}.planning.jerk"))


def record(program: Path, machine):
    """The build_problem and jerk_bounds calls of ``api.check(program)``: their arguments (each
    jerk_bounds problem copied as it was given)."""
    builds, bounds = [], []
    build0, bounds0 = grid.build_problem, jerk.jerk_bounds

    def build(*a, **k):
        builds.append((a, k))
        return build0(*a, **k)

    def jb(prob, *a, **k):
        bounds.append((_copy(prob), a, k))
        return bounds0(prob, *a, **k)

    saved = windows.build_problem, planner.build_problem, windows.jerk_bounds, planner.jerk_bounds
    windows.build_problem = planner.build_problem = build
    windows.jerk_bounds = planner.jerk_bounds = jb
    try:
        api.check(str(program), machine)
    finally:
        windows.build_problem, planner.build_problem, windows.jerk_bounds, planner.jerk_bounds = saved
    return builds, bounds


def _copy(prob):
    return grid.GridProblem(*[getattr(prob, f).copy() for f in grid.GridProblem.__dataclass_fields__])


def run_builds(fn, builds):
    return [fn(*a, **dict(k, engine="compiled")) for a, k in builds]


def run_bounds(fn, bounds):
    probs = [_copy(p) for p, _, _ in bounds]
    t = _clock()
    for p, (_, a, k) in zip(probs, bounds):
        fn(p, *a, **k)
    return _clock(t), [p.xmax for p in probs]


def _clock(t0=None):
    now = (time.process_time(), time.perf_counter())
    return now if t0 is None else (now[0] - t0[0], now[1] - t0[1])


def timed_builds(fn, builds):
    t = _clock()
    out = run_builds(fn, builds)
    return _clock(t), out


def same_problems(a, b) -> bool:
    fields = grid.GridProblem.__dataclass_fields__
    return all(np.array_equal(getattr(x, f), getattr(y, f)) and getattr(x, f).shape == getattr(y, f).shape
               for x, y in zip(a, b) for f in fields) and len(a) == len(b)


def bench(name: str, program: Path, machine, base, repeat: int) -> list[str]:
    builds, bounds = record(program, machine)
    intervals = sum(int(a[1].size) - 1 for a, _ in builds)
    nodes = sum(int(p.u.size) for p, _, _ in bounds)
    fns = {"new": (grid.build_problem, jerk.jerk_bounds), "old": (base[0].build_problem, base[1].jerk_bounds)}
    for b_fn, j_fn in fns.values():  # warm-up: every kernel compiled (or loaded) before timing
        run_builds(b_fn, builds[:1])
        run_bounds(j_fn, bounds[:1])
    best = {(who, what): (np.inf, np.inf) for who in fns for what in ("build", "bounds")}
    results = {}
    for _ in range(repeat):
        for who, (b_fn, j_fn) in fns.items():
            tb, rb = timed_builds(b_fn, builds)
            tj, rj = run_bounds(j_fn, bounds)
            best[who, "build"] = tuple(map(min, best[who, "build"], tb))
            best[who, "bounds"] = tuple(map(min, best[who, "bounds"], tj))
            results[who] = (rb, rj)
    same_b = same_problems(results["new"][0], results["old"][0])
    same_j = all(np.array_equal(x, y) for x, y in zip(results["new"][1], results["old"][1]))
    rows = []
    for what, calls, size in (("build_problem", len(builds), f"{intervals:,} intervals"),
                              ("jerk_bounds", len(bounds), f"{nodes:,} nodes")):
        key = "build" if what == "build_problem" else "bounds"
        (oc, ow), (nc, nw) = best["old", key], best["new", key]
        same = same_b if key == "build" else same_j
        rows.append(f"| {name} | {what} ({calls} calls, {size}) | {oc:.3f} | {nc:.3f} | {oc / nc:.2f} | "
                    f"{ow:.3f} | {nw:.3f} | {ow / nw:.2f} | {'yes' if same else 'NO'} |")
    return rows


PATCHED = ("build_problem", "refine_problem", "jerk_bounds")


def bench_check(name: str, program: Path, machine, base, repeat: int) -> str:
    """Whole checks with the older commit's grid and jerk functions or this tree's."""
    mods = (windows, planner)
    ours = {f: getattr(windows, f) for f in PATCHED}
    theirs = {"build_problem": base[0].build_problem, "refine_problem": base[0].refine_problem,
              "jerk_bounds": base[1].jerk_bounds}
    best = {"old": (np.inf, np.inf), "new": (np.inf, np.inf)}
    inside = {"old": np.inf, "new": np.inf}  # CPU s within the three functions, best run
    summaries = {}
    spent = [0.0]

    def timed(fn):
        def call(*a, **k):
            t0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                spent[0] += time.process_time() - t0
        return call

    try:
        for _ in range(repeat + 1):  # (the first round a warm-up)
            for who, fns in (("old", theirs), ("new", ours)):
                for m in mods:
                    for f, fn in fns.items():
                        setattr(m, f, timed(fn))
                spent[0] = 0.0
                t = _clock()
                summaries[who] = api.check(str(program), machine).summary
                t = _clock(t)
                if _:
                    best[who] = tuple(map(min, best[who], t))
                    inside[who] = min(inside[who], spent[0])
    finally:
        for m in mods:
            for f, fn in ours.items():
                setattr(m, f, fn)
    (oc, ow), (nc, nw) = best["old"], best["new"]
    same = repr(summaries["old"]) == repr(summaries["new"])
    return (f"| {name} | check | {oc:.3f} | {nc:.3f} | {oc / nc:.2f} | {ow:.3f} | {nw:.3f} | {ow / nw:.2f} | "
            f"{'yes' if same else 'NO'} (summaries) |\n| {name} | of which the three functions (CPU) | "
            f"{inside['old']:.3f} | {inside['new']:.3f} | {inside['old'] / inside['new']:.2f} | | | | |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spiral", type=int, default=50_000, help="lines of the spiral (0: none)")
    ap.add_argument("--hour", type=int, default=51_430, help="lines of the hour program (0: none)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", default=BASELINE, help="the commit to compare with")
    ap.add_argument("--check", action="store_true", help="whole checks instead of the recorded calls")
    args = ap.parse_args(argv)
    machine = default_machine()
    base = baseline_package(args.baseline)
    _kernel._KERNELS.compiled("_compact_points")
    if _grid_kernel.erode is not None:
        for name in ("_erode", "_jerk_worst"):
            _grid_kernel._KERNELS.compiled(name)
    print(f"load average at start: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} CPUs")
    print("| program | call | old CPU s | new CPU s | old/new | old wall s | new wall s | old/new | "
          "bit for bit |\n|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        programs = []
        if args.spiral:
            make_spiral(Path(tmp) / "spiral.ngc", args.spiral)
            programs.append((f"spiral, {args.spiral:,} lines", Path(tmp) / "spiral.ngc"))
        if args.hour:
            make_program(Path(tmp) / "hour.ngc", args.hour, 0.7, 600.0)
            programs.append((f"hour program, {args.hour:,} lines", Path(tmp) / "hour.ngc"))
        ok = True
        for name, path in programs:
            rows = [bench_check(name, path, machine, base, args.repeat)] if args.check else \
                bench(name, path, machine, base, args.repeat)
            for row in rows:
                print(row, flush=True)
                ok &= "| yes" in row
    print(f"load average at end: {os.getloadavg()[0]:.2f} (1 min); baseline {args.baseline}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
