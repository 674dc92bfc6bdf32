"""How long each stage of the main job takes, next to pygcode merely parsing the same file.

    .venv/bin/python benchmarks/bench_pipeline.py                       # the finishing sample
    .venv/bin/python benchmarks/bench_pipeline.py PROGRAM.ngc --repeat 3

Stages, in one process after imports and a warm-up run (numba's kernel compiled and cached):
read (G-code to moves), path (moves, arcs, blends), the time law alone (grid, constraints,
reachability passes, refinement), plan (time laws with every controller sample checked), output (samples projected, checked, summarized), and whole conversions writing a csv,
npz or mat table (rows per second end to end). ``check``
is read + path + plan + output without a table: the issue's comparison is with pygcode's
``Line`` + ``Machine`` (axes XYZAB) on the same file, without any planning.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

from orthoglide_cam.gcode import read_program
from orthoglide_cam.io import open_table_writer
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.machine import default_machine
from orthoglide_cam.planning import Limits, plan_stretch, topp
from orthoglide_cam.planning.grid import build_problem, make_grid, refine_problem
from orthoglide_cam.planning.planner import PLAN_MARGIN
from orthoglide_cam.run import Settings, build_stretches, run


def pygcode_parse(path: Path) -> float:
    """Seconds pygcode takes to parse the file into a Machine's positions (comments stripped
    first: pygcode mis-reads some comment forms)."""
    import pygcode

    class Machine5(pygcode.Machine):
        axes = set("XYZAB")

    lines = [re.sub(r"\(.*?\)|;.*$", "", ln).strip() for ln in path.read_text().splitlines()]
    lines = [ln for ln in lines if ln and ln != "%"]
    t = time.perf_counter()
    m = Machine5()
    for ln in lines:
        m.process_block(pygcode.Line(ln).block)
    return time.perf_counter() - t


def stages(path: Path, planner: str) -> dict[str, float]:
    m = default_machine()
    out = {}
    t = time.perf_counter()
    prog = read_program(path, start_pose=m.home_pose)
    out["read"] = time.perf_counter() - t
    t = time.perf_counter()
    sts = build_stretches(prog, m)
    out["path"] = time.perf_counter() - t
    t = time.perf_counter()
    lim = Limits.from_machine(m)
    for st in sts:  # the time law alone: grid, constraints, passes, refinement (no sample checks)
        if st.path is None:
            continue
        kin = Kinematics(m.leg_length_m, st.tool_length_m)
        prob = build_problem(st.path, make_grid(st.path), kin, lim, PLAN_MARGIN)
        x = topp(prob)
        finer = refine_problem(prob, x, st.path, kin, lim, PLAN_MARGIN)
        if finer is not None:
            topp(finer)
    out["time law only (no sample checks)"] = time.perf_counter() - t
    t = time.perf_counter()
    t0 = 0.0
    for st in sts:
        t0 += plan_stretch(st, planner=planner, lim=lim, rate_hz=m.rate_hz, t0=t0, leg_length_m=m.leg_length_m).duration
    out["plan"] = time.perf_counter() - t
    t = time.perf_counter()
    res = run(prog, m, Settings(planner=planner))
    out["run (path+plan+output)"] = time.perf_counter() - t
    out["output"] = out["run (path+plan+output)"] - out["path"] - out["plan"]
    out["check (read+run)"] = out["read"] + out["run (path+plan+output)"]
    with tempfile.TemporaryDirectory() as d:
        for fmt in ("csv", "npz", "mat"):
            t = time.perf_counter()
            with open_table_writer(Path(d) / f"t.{fmt}", fmt) as w:
                run(prog, m, Settings(planner=planner), sink=w.write)
            out[f"convert to {fmt} (read excluded)"] = time.perf_counter() - t
    out["samples"] = res.summary.samples
    out["moves"] = len(prog)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("program", nargs="?", type=Path,
                    default=Path(str(resources.files("orthoglide_cam").joinpath("samples/finishing_5axis.ngc"))))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--planner", default="optimal", choices=["optimal", "paper"])
    args = ap.parse_args(argv)
    stages(args.program, args.planner)  # warm-up: imports, numba cache
    best: dict[str, float] = {}
    for _ in range(args.repeat):
        for k, v in stages(args.program, args.planner).items():
            best[k] = min(best.get(k, float("inf")), v)
    py = min(pygcode_parse(args.program) for _ in range(max(1, args.repeat // 2)))
    n, samples = int(best.pop("moves")), int(best.pop("samples"))
    print(f"{args.program.name}: {n} moves, {samples} samples at 1.5 kHz, planner {args.planner}, best of {args.repeat}")
    print(f"{'stage':34s} {'seconds':>9s} {'per 1000 moves':>15s}")
    for k, v in best.items():
        print(f"{k:34s} {v:9.3f} {v / n * 1e3 * 1e3:12.1f} ms")
    print(f"{'pygcode parse only (baseline)':34s} {py:9.3f} {py / n * 1e6:12.1f} ms")
    for fmt in ("csv", "npz", "mat"):
        v = best[f"convert to {fmt} (read excluded)"]
        print(f"end to end, {fmt}: {samples / v:,.0f} rows/s")
    ratio = best["check (read+run)"] / py
    print(f"check / pygcode parse: {ratio:.2f} ({'faster' if ratio < 1 else 'SLOWER'} than merely parsing with pygcode)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
