"""The output stage's checks of a run's samples (``run.checks.SampleChecks.add``): the numpy
reference against the compiled kernels, on the same blocks, in the same process.

    .venv/bin/python benchmarks/bench_output_checks.py                 # 5,000 moves, 3 rounds
    .venv/bin/python benchmarks/bench_output_checks.py --moves 20000 --repeat 5

The program is the hour program's kind (benchmarks/bench_memory.py: 0.7 mm G01 steps at F600
along a smooth curve, the tool tilting), shorter. It is run once with every block of samples the
output checks are given recorded (what ``Pipeline._emit`` hands ``SampleChecks.add``); then each
engine checks all those blocks, the two alternated, best of ``--repeat`` rounds (wall time and
the process's CPU time), and the two engines' figures (peaks, violations, lengths, slowed
stretches, bindings, jerks) are compared: they must be equal. ``--with-jerk`` plans without the
jerk limits too (the bang-bang law: more slowed and ramp samples).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from orthoglide_cam.gcode import read_program
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Pipeline, Settings
from orthoglide_cam.run import checks as C

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_memory import make_program  # noqa: E402


def recorded(path: Path, settings: Settings) -> tuple[list, object, object, float]:
    """The blocks of samples a run's output checks are given, and its limits and rate."""
    m = default_machine()
    blocks, orig = [], C.SampleChecks.add

    def add(self, s):
        blocks.append(s)
        return orig(self, s)

    C.SampleChecks.add = add
    try:
        p = Pipeline(read_program(path, start_pose=m.home_pose), m, settings)
        p.run()
    finally:
        C.SampleChecks.add = orig
    return blocks, p.checks.hard, p.checks.planned, p.rate


def state(ch: C.SampleChecks) -> dict:
    ch.finish()
    return dict(peaks=(ch.peak_v.tolist(), ch.peak_a.tolist(), ch.peak_v_line.tolist(), ch.peak_a_line.tolist()),
                violations=ch.violations(), lengths=(ch.path_length, ch.cut_length, ch.cut_at_feed),
                slowed=(ch.slowed, ch.slowed_count), binding=ch.bindings(cutting=False),
                binding_cut=ch.bindings(cutting=True), jerk=ch.jerk_ratios())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-jerk-limit", action="store_true", help="plan with the bang-bang law")
    args = ap.parse_args()
    settings = Settings(jerk_limit=not args.no_jerk_limit)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "program.ngc"
        make_program(path, args.moves, 0.7, 600.0)
        blocks, hard, planned, rate = recorded(path, settings)
    n = sum(s.t.shape[0] for s in blocks)
    best: dict[str, list[float]] = {}
    states = {}
    for _ in range(args.repeat):
        for engine in ("numpy", "compiled"):
            ch = C.SampleChecks(hard, planned, rate, engine=engine)
            w, c = time.perf_counter(), time.process_time()
            for s in blocks:
                ch.add(s)
            w, c = time.perf_counter() - w, time.process_time() - c
            if engine not in best or w < best[engine][0]:
                best[engine] = [w, c]
            states[engine] = state(ch)
    same = states["numpy"] == states["compiled"]
    print(f"{args.moves:,} moves, {n:,} samples in {len(blocks)} blocks, best of {args.repeat}"
          f"{' (bang-bang law)' if args.no_jerk_limit else ''}; the two engines' figures equal: {same}")
    for engine in ("numpy", "compiled"):
        w, c = best[engine]
        print(f"  {engine:8s} {w:.3f} s (CPU {c:.3f} s), {w / n * 1e9:.1f} ns a sample")
    print(f"  numpy / compiled: {best['numpy'][0] / best['compiled'][0]:.2f}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
