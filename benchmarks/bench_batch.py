"""Benchmark: ``run_batch`` on a library of small part programs, 1 job against 2 (or more).

Generates ``--programs`` (default 100) small, realistic finishing programs into a temporary
folder (ten sub-folders; each a blended G01 run of ``--moves`` short moves with the tool tilting
up to 15 deg, under G64 P0.02, at 3000 mm/min, after a G00 to its start), then converts the whole
library with each job count in ``--jobs`` (default 1,2), tables as csv, no plots, and prints
wall time and programs per second side by side, with the speed-up over the first job count and
the CPU time spent (this process and its workers: CPU [s] near jobs x wall means the cores were
free; much less means other processes were sharing them).
The job counts run in turn, ``--repeat`` rounds (default 3), and each figure is the best round
(the least disturbed by other processes; the load average is printed before the first).
jobs = 1 converts in the calling process, as ``orthoglide-cam batch -j 1`` does; larger counts
include starting the worker processes. Every run's outputs are checked to be byte-identical to
the first run's before anything is reported.

Run from the repository root:

    .venv/bin/python benchmarks/bench_batch.py
    .venv/bin/python benchmarks/bench_batch.py --programs 200 --jobs 1,2,4

Exit status 1 if the outputs of two job counts differ or a program is not converted.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the parallelism measured is the pool's, not numpy's.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from orthoglide_cam.batch import Status, collect_programs, default_jobs, run_batch  # noqa: E402
from orthoglide_cam.machine import default_machine  # noqa: E402
from orthoglide_cam.run import Settings  # noqa: E402

#: Programs per sub-folder of the generated library.
PER_FOLDER = 10
#: Largest move of the generated runs, per axis [mm]; CAM finishing moves are this short.
STEP_MM = 4.0
#: Largest tool tilt of the generated runs [deg], well inside the 45 deg range.
TILT_DEG = 15.0


def finishing_program(seed: int, moves: int) -> str:
    """A blended run of short G01 moves wandering inside the workspace, the tool tilting."""
    import random

    rng = random.Random(seed)
    x, y, z = rng.uniform(-60, 20), rng.uniform(-60, 20), rng.uniform(-140, -110)
    out = [f"(bench program {seed})", "G21 G90 G94 G64 P0.02", f"G00 X{x:.3f} Y{y:.3f} Z{z:.3f} A0 B0", "G01 F3000"]
    for i in range(moves):
        x = min(60.0, max(-100.0, x + rng.uniform(-STEP_MM, STEP_MM)))
        y = min(60.0, max(-100.0, y + rng.uniform(-STEP_MM, STEP_MM)))
        z = min(-90.0, max(-160.0, z + rng.uniform(-STEP_MM / 4, STEP_MM / 4)))
        a = TILT_DEG * math.sin((i + seed) / 7.0)
        b = TILT_DEG * math.cos((i + seed) / 11.0)
        out.append(f"G01 X{x:.3f} Y{y:.3f} Z{z:.3f} A{a:.3f} B{b:.3f}")
    out += ["G00 Z-90", "M30"]
    return "\n".join(out) + "\n"


def make_library(root: Path, n: int, moves: int) -> list[Path]:
    for k in range(n):
        p = root / f"cell{k // PER_FOLDER:02d}" / f"part{k:03d}.ngc"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(finishing_program(k, moves))
    return collect_programs([root])


def digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(p.relative_to(folder).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def cpu_s() -> float:
    """CPU time of this process and of its finished children (the pool's workers) [s]."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--programs", type=int, default=100, help="programs in the library (default 100)")
    ap.add_argument("--moves", type=int, default=60, help="G01 moves per program (default 60)")
    ap.add_argument("--jobs", default="1,2", help="job counts to compare, comma-separated (default 1,2)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds; the best of each is reported (default 3)")
    args = ap.parse_args(argv)
    job_counts = [int(j) for j in args.jobs.split(",")]

    m, settings = default_machine(), Settings()
    print(f"orthoglide-cam batch benchmark: {args.programs} programs of {args.moves} G01 moves, csv, no plots")
    print(f"Python {platform.python_version()} on {platform.machine()}, {default_jobs()} core(s) available, "
          f"{platform.platform(terse=True)}")
    with tempfile.TemporaryDirectory(prefix="bench_batch_") as tmp:
        tmp = Path(tmp)
        progs = make_library(tmp / "lib", args.programs, args.moves)
        # Warm up this process (imports, first-call caches), as a long-lived caller would be.
        run_batch(progs[:1], tmp / "warm", m, settings, jobs=1, progress=None)
        best: dict[int, float] = {}
        cpu: dict[int, float] = {}
        ref, failed, res = None, False, None
        print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        for _ in range(args.repeat):
            for j in job_counts:
                out = tmp / f"out_j{j}"
                shutil.rmtree(out, ignore_errors=True)
                c0, t0 = cpu_s(), time.perf_counter()
                res = run_batch(progs, out, m, settings, jobs=j, progress=None)
                wall = time.perf_counter() - t0
                if wall < best.get(j, math.inf):
                    best[j], cpu[j] = wall, cpu_s() - c0
                bad = [r for r in res.programs if r.status is not Status.OK]
                if bad:
                    print(f"jobs={j}: {len(bad)} program(s) not converted, first: {bad[0].program}: "
                          f"{bad[0].status.value}: {bad[0].message}", file=sys.stderr)
                    failed = True
                d = digest(out)
                if ref is None:
                    ref = d
                elif d != ref:
                    print(f"jobs={j}: outputs differ from jobs={job_counts[0]}", file=sys.stderr)
                    failed = True
        samples = sum(r.cycle_time_s or 0.0 for r in res.programs) * m.rate_hz
        rows = [(j, best[j], len(progs) / best[j], samples / best[j]) for j in job_counts]
        print()
        print(f"best of {args.repeat} round(s):")
        print(f"{'jobs':>4}  {'wall [s]':>9}  {'programs/s':>10}  {'samples/s':>10}  {'speed-up':>8}  {'CPU [s]':>8}")
        for j, wall, pps, sps in rows:
            print(f"{j:>4}  {wall:>9.2f}  {pps:>10.1f}  {sps / 1e3:>9.1f}k  {pps / rows[0][2]:>7.2f}x  {cpu[j]:>8.2f}")
        mean_cycle = sum(r.cycle_time_s or 0.0 for r in res.programs) / max(1, len(res.programs))
        print(f"\nmean cycle time {mean_cycle:.2f} s ({mean_cycle * m.rate_hz:.0f} samples) per program; "
              f"outputs identical across job counts: {'yes' if not failed else 'NO'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
