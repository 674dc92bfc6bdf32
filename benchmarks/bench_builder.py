"""Speed of the path builder (program -> stretches, blends sized), compiled sizing against the
numpy reference, in the same process.

Issue 17's floor "check of a 50,000-line 5-axis program / pygcode's parse" counts the path
builder's time (``PathBuilder.iter_stretches`` in windows of the pipeline's 2,048 rows, with the
jerk limits, as ``check`` builds it). This script builds two programs both ways, alternated,
pinned to one core, after a warm-up run of each (numba's kernels loaded or compiled):

* the 50,000-line 5-axis spiral of ``bench_reader.py --check-spiral`` (``make_spiral``);
* the hour program of ``bench_memory.py`` (``make_program(path, 51430, 0.7, 600.0)``);

``engine="numpy"`` sizes the blends by the reference (``blends.size_blends``: the moves'
evaluations, Hermite coefficients, curvature and deviation as whole-block numpy, the curvature by
its own kernel), ``engine="compiled"`` by ``path._kernel._size_corners`` (what ``"auto"`` runs);
the rest of the builder is the same code. It checks that both give the same stretches bit for bit, and
prints the best wall and CPU time of each and their ratio, with the machine's load.

    .venv/bin/python benchmarks/bench_builder.py              # both programs, best of 5
    .venv/bin/python benchmarks/bench_builder.py --repeat 9 --only spiral
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
from bench_memory import make_program
from bench_reader import make_spiral

from orthoglide_cam import api
from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import default_machine
from orthoglide_cam.path import PathBuilder
from orthoglide_cam.run.pipeline import WINDOW_ROWS
from orthoglide_cam.run.settings import Settings

PROGRAMS = {"spiral": ("50,000-line 5-axis spiral", lambda p: make_spiral(p, 50000)),
            "hour": ("hour program, 51,430 moves", lambda p: make_program(p, 51430, 0.7, 600.0))}
ENGINES = {"reference (numpy sizing)": "numpy", "compiled sizing": "compiled"}


def builder(machine, engine: str) -> PathBuilder:
    """The pipeline's builder (``run.pipeline.build_stretches``, default settings, jerk-limited)."""
    s = Settings()
    jerk = Limits.from_machine(machine, s.speed_scale, s.jerk_scale, s.jerk_limit)
    return PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=s.tolerance_m, speed_scale=s.speed_scale,
                       default_tool_length_m=machine.tool_length_m,
                       accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                       accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2, jerk_m_s3=jerk.tip_jerk,
                       jerk_prismatic_m_s3=float(jerk.joint_jerk[2:].min()),
                       jerk_wrist_rad_s3=float(jerk.joint_jerk[:2].min()), engine=engine)


def same(a: list, b: list) -> bool:
    """Whether two lists of stretches are the same, every array bit for bit."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if (x.kind, x.more, x.rapid, x.tool_length_m) != (y.kind, y.more, y.rapid, y.tool_length_m):
            return False
        if (x.path is None) != (y.path is None):
            return False
        for f in x.path.__dataclass_fields__ if x.path is not None else ():
            u, v = getattr(x.path, f), getattr(y.path, f)
            if isinstance(u, np.ndarray) and not (u.shape == v.shape and u.tobytes() == v.tobytes()):
                return False
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", choices=sorted(PROGRAMS))
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    m = default_machine()
    print(f"load average at the start: {os.getloadavg()[0]:.2f} (1 min); pinned to one core; "
          f"windows of {WINDOW_ROWS} rows; best of {args.repeat}, alternated")
    with tempfile.TemporaryDirectory() as tmp:
        for key, (title, make) in PROGRAMS.items():
            if args.only and key != args.only:
                continue
            path = Path(tmp) / f"{key}.ngc"
            make(path)
            prog = api.read(path, m)
            builders = {k: builder(m, e) for k, e in ENGINES.items()}
            runs = {k: (lambda b=b, prog=prog: list(b.iter_stretches(prog, home_pose=m.home_pose,
                                                                    window_rows=WINDOW_ROWS)))
                    for k, b in builders.items()}
            out = {k: fn() for k, fn in runs.items()}  # warm-up
            ok = same(*out.values())
            best = {k: (math.inf, math.inf) for k in runs}
            for _ in range(args.repeat):
                for k, fn in runs.items():
                    t0, c0 = time.perf_counter(), time.process_time()
                    fn()
                    w, c = time.perf_counter() - t0, time.process_time() - c0
                    best[k] = (min(best[k][0], w), min(best[k][1], c))
            base = best[next(iter(ENGINES))]
            print(f"\n{title}: {len(prog):,} rows, {len(out[next(iter(ENGINES))]):,} stretches; "
                  f"the same stretches bit for bit: {ok}")
            print(f"  {'builder':28s} {'wall s':>8s} {'CPU s':>8s} {'wall / ref':>11s} {'CPU / ref':>10s}")
            for k, (w, c) in best.items():
                print(f"  {k:28s} {w:8.4f} {c:8.4f} {w / base[0]:11.3f} {c / base[1]:10.3f}")
            if not ok:
                return 1
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f} (1 min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
