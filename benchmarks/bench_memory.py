"""Peak resident memory of `orthoglide-cam convert` against program length, by /usr/bin/time -v.

    .venv/bin/python benchmarks/bench_memory.py                  # 10k, 50k, 200k lines + an hour
    .venv/bin/python benchmarks/bench_memory.py --lines 10000 1000000 --hour 0

Each program is a blended run of short G01 moves wandering inside the workspace with the tool
tilting (like CAM finishing output); the "hour" program runs about an hour at the controller rate
(5.4 million samples). Each convert writes a csv table and no plots, in a temporary folder. The
baseline printed next to each run is the resident memory of the same interpreter after importing
the package and numba's compiled kernel, doing nothing (what every run pays before any work).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TIME = "/usr/bin/time"


def make_program(path: Path, n: int, step_mm: float, feed_mm_min: float, seed: int = 8) -> None:
    rng = np.random.default_rng(seed)
    i = np.arange(n)
    # a smooth wandering path, steps of about step_mm, inside x, y in [-120, 40], z in [-180, -110]
    ang = np.cumsum(rng.normal(0.0, 0.15, n))
    x = np.clip(-40 + np.cumsum(step_mm * np.cos(ang)), -120, 40)
    y = np.clip(-40 + np.cumsum(step_mm * np.sin(ang)), -120, 40)
    x = -40 + 80 * np.sin(np.cumsum(np.full(n, step_mm)) / 80.0 / math.pi) * 0.5 + (x - x.mean()) * 0.0
    y = -40 + 60 * np.sin(np.cumsum(np.full(n, step_mm)) / 47.0 / math.pi)
    z = -145 + 20 * np.sin(i / 500.0)
    a = 15 * np.sin(i / 300.0)
    b = 15 * np.cos(i / 370.0)
    with open(path, "w") as f:
        f.write(f"G21 G90 G94 G64 P0.01\nG00 X{x[0]:.3f} Y{y[0]:.3f} Z{z[0]:.3f} A{a[0]:.3f} B{b[0]:.3f}\n")
        f.write(f"G01 F{feed_mm_min:g}\n")
        f.writelines(f"X{x[k]:.4f} Y{y[k]:.4f} Z{z[k]:.4f} A{a[k]:.3f} B{b[k]:.3f}\n" for k in range(1, n))
        f.write("M30\n")


def peak_rss_mb(cmd: list[str]) -> tuple[float, float, int]:
    t = time.perf_counter()
    r = subprocess.run([TIME, "-v", *cmd], capture_output=True, text=True)
    wall = time.perf_counter() - t
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    return (int(m.group(1)) / 1024 if m else float("nan")), wall, r.returncode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, nargs="*", default=[10_000, 50_000, 200_000])
    ap.add_argument("--hour", type=float, default=1.0, help="hours of machining for the long program (0: skip)")
    args = ap.parse_args(argv)
    if not os.path.exists(TIME):
        print(f"{TIME} not found (Debian package 'time'): cannot measure peak memory")
        return 1
    exe = [sys.executable, "-m", "orthoglide_cam"]
    base, _, _ = peak_rss_mb([sys.executable, "-c", "import orthoglide_cam.cli, orthoglide_cam.planning as p, "
                              "orthoglide_cam._topp_kernel as k; import numpy as np"])
    print(f"{'program':34s} {'lines':>9s} {'samples':>10s} {'peak RSS MB':>12s} {'baseline MB':>12s} {'wall s':>8s}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        jobs = [(f"{n:,} lines, 1 mm steps, F3000", n, 1.0, 3000.0) for n in args.lines]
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
            print(f"{label:34s} {n:>9,} {samples:>10s} {rss:>12.0f} {base:>12.0f} {wall:>8.1f}{status}")
            for f in out.glob("*"):
                f.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
