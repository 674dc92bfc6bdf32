"""Peak resident memory of `orthoglide-cam convert` against program length, by /usr/bin/time -v.

    .venv/bin/python benchmarks/bench_memory.py                  # 10k, 100k, 1M lines + an hour
    .venv/bin/python benchmarks/bench_memory.py --lines 10000 --hour 0

Each program is one blended run of short G01 moves along a smooth curve inside the workspace with
the tool tilting (like CAM finishing output): 0.05 mm steps at F1500 for the line counts, 0.7 mm
steps at F600 for the "hour" program (36 m at 10 mm/s: 5.4 million samples at 1.5 kHz). Each
convert writes a csv table and no plots, in a temporary folder. Printed next to each run: the
peak resident memory of a `check` of the paper's 3-move linear test (numba and the kernels
loaded: what every run pays); up to --whole-max lines, the same convert with the run planned
whole (the windows made longer than the program: the planner before windows); and the same
convert with its figures (png), as `convert` writes them by default.

To measure another version, set PYTHONPATH to a checkout of it (`git archive COMMIT orthoglide_cam
| tar -x -C TREE`): the conversions run from the temporary folder, so that the package found is
TREE's, not the working tree's (from the repository's root, `python -m` imports the latter first).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np

TIME = "/usr/bin/time"

#: The "whole run" column: what `convert PROGRAM -o OUT --plots none -q` does (api.convert_files:
#: read, stream the csv table, write the summary; the table of an infeasible program discarded;
#: exit 1 if infeasible, the error's exit code if unreadable), through the Python API with the
#: pipeline's windows longer than any program, so the run is planned whole. It imports the CLI
#: too, as the windowed column's process does, so that only the planning differs.
WHOLE_RUN = """
import sys
from pathlib import Path
import orthoglide_cam.cli
from orthoglide_cam.api import read
from orthoglide_cam.errors import ExitCode, OrthoglideError
from orthoglide_cam.io import atomic_write_text, open_table_writer, summary_to_json
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Pipeline, Settings

class Discard(Exception):
    pass

program, out = Path(sys.argv[1]), Path(sys.argv[2])
m = default_machine()
try:
    prog = read(program, m)
except OrthoglideError as e:
    print(e, file=sys.stderr)
    sys.exit(int(e.exit_code))
out.mkdir(parents=True, exist_ok=True)
try:
    with open_table_writer(out / f"{program.stem}.csv", "csv") as w:
        result = Pipeline(prog, m, Settings(), sink=w.write, window_rows=10**12).run()
        if not result.feasible:
            raise Discard
        w.summary = result.summary.to_dict()
except Discard:
    pass
del prog
atomic_write_text(out / f"{program.stem}.summary.json", summary_to_json(result.summary.to_dict()))
sys.exit(0 if result.feasible else int(ExitCode.INFEASIBLE))
"""


def make_program(path: Path, n: int, step_mm: float, feed_mm_min: float) -> None:
    """n - 1 G01 moves of step_mm each along a smooth closed-form curve inside the workspace
    (x, y in [-100, 20] mm, z in [-160, -130] mm), the tool tilting by up to 15 deg."""
    length = (n - 1) * step_mm
    # dense curve, then resampled at equal arc length
    t = np.linspace(0.0, length / 20.0, 4 * n)  # the curve runs at 20 to 90 mm per unit of t
    x = -40 + 60 * np.sin(t)
    y = -40 + 50 * np.sin(1.37 * t + 0.5)
    z = -145 + 15 * np.sin(0.21 * t)
    s = np.concatenate([[0.0], np.cumsum(np.sqrt(np.diff(x) ** 2 + np.diff(y) ** 2 + np.diff(z) ** 2))])
    sk = np.arange(n) * step_mm
    x, y, z = (np.interp(sk, s, c) for c in (x, y, z))
    a = 15 * np.sin(sk / 300.0)
    b = 15 * np.cos(sk / 370.0)
    with open(path, "w") as f:
        f.write(f"G21 G90 G94 G64 P0.01\nG00 X{x[0]:.3f} Y{y[0]:.3f} Z{z[0]:.3f} A{a[0]:.3f} B{b[0]:.3f}\n")
        f.write(f"G01 F{feed_mm_min:g}\n")
        for k0 in range(1, n, 100_000):
            k = np.arange(k0, min(n, k0 + 100_000))
            f.writelines(f"X{x[i]:.4f} Y{y[i]:.4f} Z{z[i]:.4f} A{a[i]:.3f} B{b[i]:.3f}\n" for i in k)
        f.write("M30\n")


def peak_rss_mb(cmd: list[str]) -> tuple[float, float, int]:
    # (run from the temporary folder: from the repository's root, ``-m`` would import its working
    # tree before a tree named by PYTHONPATH, which the comparisons of two versions set)
    t = time.perf_counter()
    r = subprocess.run([TIME, "-v", *cmd], capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    return (int(m.group(1)) / 1024 if m else float("nan")), wall, r.returncode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, nargs="*", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--hour", type=float, default=1.0, help="hours of machining for the long program (0: skip)")
    ap.add_argument("--whole-max", type=int, default=100_000, help="largest program also planned whole")
    ap.add_argument("--no-figures", action="store_true", help="skip the convert with figures (png)")
    args = ap.parse_args(argv)
    if not os.path.exists(TIME):
        print(f"{TIME} not found (Debian package 'time'): cannot measure peak memory")
        return 1
    exe = [sys.executable, "-m", "orthoglide_cam"]
    tiny = str(resources.files("orthoglide_cam") / "samples" / "paper_linear.ngc")
    base, _, _ = peak_rss_mb([*exe, "check", tiny, "-q"])  # (numba and the kernels loaded, a 3-move program)
    whole = [sys.executable, "-c", WHOLE_RUN]
    print(f"{'program':34s} {'lines':>9s} {'samples':>10s} {'peak RSS MB':>12s} {'wall s':>8s} "
          f"{'baseline MB':>12s} {'whole run MB':>13s} {'wall s':>8s} {'with figures MB':>16s}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        jobs = [(f"{n:,} lines, 0.05 mm steps, F1500", n, 0.05, 1500.0) for n in args.lines]
        if args.hour > 0:
            # at F600 (10 mm/s), an hour is 36 m of path: 0.7 mm steps
            n = int(args.hour * 3600 * 10.0 / 0.7)
            jobs.append((f"{args.hour:g} h of machining, F600", n, 0.7, 600.0))
        for label, n, step, feed in jobs:
            prog = d / f"p{n}.ngc"
            make_program(prog, n, step, feed)
            out = d / f"out{n}"
            rss, wall, rc = peak_rss_mb([*exe, "convert", str(prog), "-o", str(out), "--plots", "none", "-q"])
            samples = "?"
            sj = out / f"p{n}.summary.json"
            if sj.exists():
                import json

                samples = f"{json.loads(sj.read_text())['samples']:,}"
            status = "" if rc == 0 else f"  (exit {rc})"
            for f in out.glob("*"):
                f.unlink()
            w_rss, w_wall = "-", "-"
            if n <= args.whole_max:
                r2, t2, rc2 = peak_rss_mb([*whole, str(prog), str(out)])
                w_rss, w_wall = f"{r2:.0f}", f"{t2:.1f}"
                if rc2 != rc:
                    status += f"  (whole: exit {rc2})"
                for f in out.glob("*"):
                    f.unlink()
            f_rss = "-"
            if not args.no_figures:
                r3, _, rc3 = peak_rss_mb([*exe, "convert", str(prog), "-o", str(out), "--plots", "png", "-q"])
                f_rss = f"{r3:.0f}"
                if rc3 != rc:
                    status += f"  (with figures: exit {rc3})"
                for f in out.glob("*"):
                    f.unlink()
            print(f"{label:34s} {n:>9,} {samples:>10s} {rss:>12.0f} {wall:>8.1f} {base:>12.0f} {w_rss:>13s} "
                  f"{w_wall:>8s} {f_rss:>16s}{status}", flush=True)
            prog.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
