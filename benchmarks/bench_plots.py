"""What the figures cost: `convert` with and without them, and `plot` on a long and a short table.

Runs the CLI as a user does (a fresh interpreter each time, so matplotlib's import is counted):

1. ``convert samples/finishing_5axis.ngc`` with ``--plots none``, ``png`` (the default) and ``pdf``,
   alternated ``--repeat`` times, the best time of each kept; printed side by side with the
   ratios png/none and pdf/none (the floors: png <= 1.5, pdf <= 2);
2. ``plot`` of the finishing table (120,605 rows) and of paper_linear's (1,909 rows), png and pdf,
   next to the same interpreter doing nothing but importing the package (the start-up a command
   pays anyway); and, in this process, the drawing time of each figure of both tables.

    .venv/bin/python benchmarks/bench_plots.py [--repeat 3] [--cpu] [--convert-only] [--baseline TREE] [--tail]

The commands run the package of the tree this script is in (given as PYTHONPATH: they run outside
the repository, where an installed checkout would be imported otherwise). To compare with another
version, give ``--baseline TREE`` (a folder holding that version's ``orthoglide_cam``, e.g. from ``git archive
COMMIT orthoglide_cam | tar -x -C TREE``): part 1 then runs both versions, alternated in the same
run, and prints both rows, wall and CPU time (the CPU time of a command includes its drawing
processes'). With ``--tail`` it also prints the *tail* of each convert: the wall time from the
table's last row (the pipeline's run returning) to the process's exit, what the figures add to a
conversion once its table is done (the figures' import and their data are made before).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The tree this script belongs to: its package is the one run (the commands run outside the
#: repository, where an installed copy of another checkout would be imported instead).
TREE = Path(__file__).resolve().parent.parent
SAMPLES = TREE / "orthoglide_cam" / "samples"


#: Time measured: "wall" (what a person waits) or "cpu" (user + system time of the command: the
#: same on a busy machine, where the wall time of the three cases drifts apart).
CLOCK = "wall"


#: The command, run with ``-c``, that times the tail (``--tail``): the CLI, with the time of the
#: table's last row (the pipeline's run returning) printed at the exit.
TAIL_DRIVER = """
import atexit, sys, time
from orthoglide_cam.run import Pipeline
done, run = [float("nan")], Pipeline.run
def timed(self):
    try:
        return run(self)
    finally:
        done[0] = time.time()
Pipeline.run = timed
atexit.register(lambda: print(f"LAST_ROW_AT {done[0]!r}"))
from orthoglide_cam.cli import main
sys.argv[0] = "orthoglide-cam"
main(sys.argv[1:])
"""


def run(*args: str, tree: str | None = None, tail: bool = False) -> tuple[float, float] | tuple[float, float, float]:
    """Wall and CPU time [s] of one ``orthoglide-cam ARGS`` in a fresh interpreter (exit code 0
    or 1), of the package in ``tree`` (default: this script's); with ``tail``, also the wall
    time [s] from the table's last row to the exit."""
    env = dict(os.environ, PYTHONPATH=str(tree or TREE))
    u0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # (run outside the repository: ``python -m`` puts the working folder first on the path, before PYTHONPATH)
    cmd = [sys.executable, "-c", TAIL_DRIVER] if tail else [sys.executable, "-m", "orthoglide_cam"]
    r = subprocess.run([*cmd, *args], capture_output=True, text=True, env=env, cwd=tempfile.gettempdir())
    end = time.time()
    dt = time.perf_counter() - t0
    u1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode not in (0, 1):
        raise SystemExit(f"orthoglide-cam {' '.join(args)} failed: {r.stderr.strip()}")
    cpu = (u1.ru_utime - u0.ru_utime) + (u1.ru_stime - u0.ru_stime)
    if not tail:
        return dt, cpu
    last = [float(line.split()[1]) for line in r.stdout.splitlines() if line.startswith("LAST_ROW_AT ")]
    return dt, cpu, end - last[-1] if last else float("nan")


def cli(*args: str) -> float:
    """Time [s] of one ``orthoglide-cam ARGS`` (:data:`CLOCK`'s)."""
    wall, cpu = run(*args)
    return cpu if CLOCK == "cpu" else wall


def best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def draw_times(table_path: Path) -> dict[str, float]:
    """In this process: seconds to draw and save each PNG figure, and the PDF report."""
    from orthoglide_cam.io import read_summary, read_table
    from orthoglide_cam.plots import write_plots
    from orthoglide_cam.plots.report import FIGURE_BUILDERS

    table, summary = read_table(table_path), read_summary(table_path)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        write_plots(table, summary, d, "warm", "png", figures={"limits": FIGURE_BUILDERS["limits"]})  # imports
        for name, build in FIGURE_BUILDERS.items():
            t0 = time.perf_counter()
            write_plots(table, summary, d, "s", "png", figures={name: build})
            out[name] = time.perf_counter() - t0
        t0 = time.perf_counter()
        write_plots(table, summary, d, "s", "pdf")
        out["pdf"] = time.perf_counter() - t0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each case; the best is kept")
    ap.add_argument("--cpu", action="store_true", help="CPU time of the commands instead of the wall time")
    ap.add_argument("--convert-only", action="store_true", help="only the convert timings (part 1)")
    ap.add_argument("--baseline", metavar="TREE", help="also part 1 of the package in TREE, alternated with this one")
    ap.add_argument("--tail", action="store_true",
                    help="with --baseline: also the time from the table's last row to the exit")
    args = ap.parse_args()
    global CLOCK
    CLOCK = "cpu" if args.cpu else "wall"
    finishing, linear = str(SAMPLES / "finishing_5axis.ngc"), str(SAMPLES / "paper_linear.ngc")
    if args.baseline:
        compare(finishing, args.baseline, args.repeat, tail=args.tail)
        return
    with tempfile.TemporaryDirectory() as tmp:
        times = {"none": [], "png": [], "pdf": []}
        for _ in range(args.repeat):  # alternated, so that a slow moment of the machine hits all three
            for mode in times:
                times[mode].append(cli("convert", finishing, "-o", os.path.join(tmp, mode), "-q", "--plots", mode))
        t = {m: min(v) for m, v in times.items()}
        print(f"convert {Path(finishing).name} ({CLOCK} time, best of {args.repeat}):")
        print(f"  {'--plots none':>14} {'png':>8} {'pdf':>8}   {'png/none':>9} {'pdf/none':>9}")
        print(f"  {t['none']:>12.2f} s {t['png']:>6.2f} s {t['pdf']:>6.2f} s   {t['png'] / t['none']:>9.2f} "
              f"{t['pdf'] / t['none']:>9.2f}   (floors: 1.5, 2.0)")
        if args.convert_only:
            return
        cli("convert", linear, "-o", os.path.join(tmp, "linear"), "-q", "--plots", "none")
        tables = {"finishing (120,605 rows)": Path(tmp, "none", "finishing_5axis.csv"),
                  "paper_linear (1,909 rows)": Path(tmp, "linear", "paper_linear.csv")}
        start = best(lambda: cli("machine"), args.repeat)
        print(f"\nplot TABLE (best of {args.repeat}; a command that draws nothing, `machine`, takes {start:.2f} s):")
        print(f"  {'table':<27}{'png':>8}{'pdf':>8}   drawn in this process: " + " ".join(
            f"{n:>7}" for n in ("tip", "joints", "limits", "path", "pdf")))
        for name, path in tables.items():
            png = best(lambda: cli("plot", str(path)), args.repeat)
            pdf = best(lambda: cli("plot", str(path), "--plots", "pdf"), args.repeat)
            d = draw_times(path)
            print(f"  {name:<27}{png:>6.2f} s{pdf:>6.2f} s   {'':>22}" + " ".join(f"{v:>6.2f}s" for v in d.values()))


def compare(finishing: str, baseline: str, repeat: int, *, tail: bool = False) -> None:
    """Part 1 for the baseline tree and this package, every case alternated; both clocks, and
    with ``tail`` the time from the table's last row to the exit."""
    versions = {"baseline": os.path.abspath(baseline), "this tree": str(TREE)}
    modes = ("none", "png", "pdf")
    times = {(v, m): [] for v in versions for m in modes}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            for m in modes:
                for v, tree in versions.items():
                    times[v, m].append(run("convert", finishing, "-o", os.path.join(tmp, v[:4] + m), "-q", "--plots", m,
                                           tree=tree, tail=tail))
    print(f"convert {Path(finishing).name}, best of {repeat}, baseline {versions['baseline']} alternated:")
    print(f"  {'':<10}{'clock':<6}{'none':>8}{'png':>8}{'pdf':>8}   {'png/none':>9}{'pdf/none':>9}")
    for k, clock in enumerate(("wall", "cpu", "tail") if tail else ("wall", "cpu")):
        for v in versions:
            t = {m: min(x[k] for x in times[v, m]) for m in modes}
            ratios = "" if clock == "tail" else f"{t['png'] / t['none']:>9.2f}{t['pdf'] / t['none']:>9.2f}"
            print(f"  {v:<10}{clock:<6}{t['none']:>6.2f} s{t['png']:>6.2f} s{t['pdf']:>6.2f} s   {ratios}")
    print("  (floors: png/none <= 1.5, pdf/none <= 2" + ("; tail: from the table's last row to the exit)" if tail else ")"))


if __name__ == "__main__":
    main()
