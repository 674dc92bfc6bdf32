"""How long each stage of the main job takes, next to pygcode merely parsing the same file.

    .venv/bin/python benchmarks/bench_pipeline.py                       # the finishing sample
    .venv/bin/python benchmarks/bench_pipeline.py PROGRAM.ngc --repeat 3
    .venv/bin/python benchmarks/bench_pipeline.py --issue17 [PROGRAM.ngc] --repeat 1   # the hour program
    .venv/bin/python benchmarks/bench_pipeline.py --csv-queue 3,32 --repeat 3           # csv writer's queue depths

Stages, in one process after imports and a warm-up run (numba's kernel compiled and cached):
read (G-code to moves), path (moves, arcs, blends), the time law alone (grid, constraints,
reachability passes, refinement), plan (time laws with every controller sample checked), output (samples projected, checked, summarized), and whole conversions writing a csv,
npz or mat table (rows per second end to end). ``check``
is read + path + plan + output without a table: the issue's comparison is with pygcode's
``Line`` + ``Machine`` (axes XYZAB) on the same file, without any planning.

``--issue17`` prints issue 17's ratios instead, each against its baseline in the same run: ``check``
(read + run, no table) over a plain numpy IGM (``Kinematics.solve_inverse``) of as many samples
(blocks of 65,536 poses), and ``convert --format npz`` and ``--format csv`` (read + run + the
table written) over ``check``, next to the run whose rows go to a sink that drops them (no
writer), and with the rows handed over to the writer (``write(chunk, owned=True)``: no copy; what
``api.convert_files``' sink may do: the pipeline's chunks are fresh arrays it never touches again),
with ``--baselines`` the npz and csv tables by the previous writers (npz assembled from a
spool file at the end, csv formatted in the caller's thread) and the csv thread's text through the
page cache instead of O_DIRECT and formatted by one thread, and, with ``--csv-numpy``, the csv
table by the numpy reference formatter; each with the process's CPU time (all threads); and the
disk's share: as many bytes as each table written alone (zeros, in O_DIRECT writes of 4 MiB),
and written so by a thread while the check runs (the least the disk allows a conversion under
the pipeline's load: on a virtual machine the disk's rate falls when both cores are busy); without
PROGRAM, on the hour program of benchmarks/bench_memory.py (5.4 M samples).

``--csv-queue N,M,...`` converts the program (the hour program by default) to csv with the csv
writer's queue ``csv_stream.PENDING_PIECES`` set to each depth in turn, ``--repeat`` rounds, each
round a ``check`` then every depth: wall time, the process's CPU time and the time the pipeline's
thread waited in the writer's ``write`` (the queue full), each round's figures side by side.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np

from orthoglide_cam.gcode import read_program
from orthoglide_cam.io import csv_stream, format_csv_rows, open_table_writer, writers
from orthoglide_cam.io.csv_text import csv_blocks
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


def plain_igm(n: int) -> tuple[float, float]:
    """Seconds a plain numpy IGM takes for n poses in the workspace (a smooth curve, the tool
    tilting), in blocks of 65,536: with the joints' rates and accelerations
    (``Kinematics.joint_motion`` by its numpy code, what the issue's 1.8-2.2 s for 5.4 M samples
    measured: the compiled kernel is not the baseline), and the positions alone
    (``Kinematics.solve_inverse``)."""
    m = default_machine()
    kin = Kinematics(m.leg_length_m, m.tool_length_m)
    s = np.linspace(0.0, 1.0, 65536)
    X = np.column_stack([-0.04 + 0.06 * np.sin(7 * s), -0.04 + 0.05 * np.sin(9 * s), -0.145 + 0.015 * np.sin(s),
                         0.26 * np.sin(5 * s), 0.26 * np.cos(4 * s)])
    V, A = 0.01 * np.cos(X), 0.1 * np.sin(X)
    out = []
    for f in (lambda k: kin.joint_motion(X[:k], V[:k], A[:k], engine="numpy"), lambda k: kin.solve_inverse(X[:k])):
        t = time.perf_counter()
        for a in range(0, n, X.shape[0]):
            f(min(X.shape[0], n - a))
        out.append(time.perf_counter() - t)
    return out[0], out[1]


@contextlib.contextmanager
def numpy_csv_formatter():
    """The csv writer formats with the numpy reference instead of the compiled kernel (baseline)."""
    old = csv_stream.csv_blocks, csv_stream.ENGINE
    csv_stream.csv_blocks = lambda rows, int_column: csv_blocks(rows, int_column, "numpy")
    csv_stream.ENGINE = "numpy"
    try:
        yield
    finally:
        csv_stream.csv_blocks, csv_stream.ENGINE = old


@contextlib.contextmanager
def csv_unsplit():
    """The csv pieces formatted by one thread instead of two (baseline)."""
    old = csv_stream.FORMATTERS
    csv_stream.FORMATTERS = 1
    try:
        yield
    finally:
        csv_stream.FORMATTERS = old


@contextlib.contextmanager
def csv_through_cache():
    """The csv thread's text written through the page cache instead of O_DIRECT (baseline)."""
    old = csv_stream.DIRECT
    csv_stream.DIRECT = False
    try:
        yield
    finally:
        csv_stream.DIRECT = old


@contextlib.contextmanager
def previous_writers():
    """The writers as before issue 17's: npz assembled from the spool file at the end, csv
    formatted and written in the caller's thread, its pages left to the kernel (baselines; the
    same bytes)."""
    old = writers.collapse_supported, csv_stream.THREADED, csv_stream.start_writeback, csv_stream.drop_cached
    writers.collapse_supported, csv_stream.THREADED = (lambda folder: False), False
    csv_stream.start_writeback = csv_stream.drop_cached = lambda fd, offset, length: None
    try:
        yield
    finally:
        writers.collapse_supported, csv_stream.THREADED, csv_stream.start_writeback, csv_stream.drop_cached = old


def settle() -> None:
    """Let the disk settle after a table is removed (its blocks freed, and on a file system
    mounted with ``discard`` trimmed) before the next run is timed: removing the hour program's
    npz took 0.35 to 0.5 s in the kernel, which the next run would otherwise share."""
    os.sync()
    time.sleep(1.0)


def write_alone(folder: str, nbytes: int) -> None:
    """Write ``nbytes`` of zeros to a new file in ``folder`` as the csv writer writes its text
    (O_DIRECT where the file system takes it, in writes of ``csv_stream.STAGE_BYTES``; else
    through the page cache, then fsync), then remove it: the disk's share of a conversion."""
    import mmap

    block = csv_stream.STAGE_BYTES
    buf = mmap.mmap(-1, block)  # (page-aligned, zeros)
    f = Path(folder) / "disk.bin"
    flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC
    try:
        fd, direct = os.open(f, flags | getattr(os, "O_DIRECT", 0)), hasattr(os, "O_DIRECT")
    except OSError:
        fd, direct = os.open(f, flags), False
    try:
        for at in range(0, nbytes, block):
            try:
                os.pwrite(fd, buf, at)
            except OSError:  # (O_DIRECT refused after all: tmpfs)
                os.close(fd)
                fd, direct = os.open(f, os.O_WRONLY), False
                os.pwrite(fd, buf, at)
        if not direct:
            os.fsync(fd)
    finally:
        os.close(fd)
        f.unlink()


def beside(fn, other) -> None:
    """``fn()`` in this thread while ``other()`` runs in another (both to their end)."""
    import threading

    t = threading.Thread(target=other)
    t.start()
    try:
        fn()
    finally:
        t.join()


def issue17(path: Path, repeat: int, csv_numpy: bool = False, baselines: bool = False) -> None:
    """Issue 17's ratios on one program, each against its baseline in the same run (best of
    repeat; wall time, and the process's CPU time, all threads, beside it)."""
    m = default_machine()
    best: dict[str, list[float]] = {}
    samples = 0
    format_csv_rows(np.zeros((1, 32)), engine="compiled")  # the csv kernel compiled (or loaded from numba's cache)

    def timed(key, fn):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        w, c = time.perf_counter() - t, time.process_time() - c
        if key not in best or w < best[key][0]:
            best[key] = [w, c]
        return out

    def convert(fmt, key, context=contextlib.nullcontext, owned=False):
        def go():
            with context(), open_table_writer(Path(d) / f"t.{fmt}", fmt) as w:
                sink = (lambda chunk: w.write(chunk, owned=True)) if owned else w.write  # (the pipeline's chunks are fresh)
                run(read_program(path, start_pose=m.home_pose), m, Settings(), sink=sink)
        timed(key, go)
        size = (Path(d) / f"t.{fmt}").stat().st_size / 1e6
        (Path(d) / f"t.{fmt}").unlink()
        settle()
        return size

    with tempfile.TemporaryDirectory() as d:
        for _ in range(repeat):
            res = timed("check", lambda: run(read_program(path, start_pose=m.home_pose), m, Settings()))
            samples = res.summary.samples
            igm, ik = plain_igm(samples)
            best["igm"] = [min(best.get("igm", [igm])[0], igm), 0.0]
            best["ik"] = [min(best.get("ik", [ik])[0], ik), 0.0]
            timed("drop", lambda: run(read_program(path, start_pose=m.home_pose), m, Settings(),
                                      sink=lambda chunk: None))  # the rows handed to a sink that drops them
            npz_mb = convert("npz", "npz")
            size_mb = convert("csv", "csv")
            convert("npz", "npz owned", owned=True)
            convert("csv", "csv owned", owned=True)
            # the disk's share: the tables' bytes written alone, and beside a check (the pipeline's load)
            check = lambda: run(read_program(path, start_pose=m.home_pose), m, Settings())  # noqa: E731
            sizes = {"csv": int(size_mb * 1e6), "npz": int(npz_mb * 1e6)}
            for fmt, nbytes in sizes.items():
                timed(f"disk {fmt}", lambda: write_alone(d, nbytes))
                settle()
                timed(f"disk {fmt} beside", lambda: beside(check, lambda: write_alone(d, nbytes)))
                settle()
            if baselines:
                convert("csv", "csv cached", csv_through_cache)
                convert("csv", "csv unsplit", csv_unsplit)
                convert("npz", "npz before", previous_writers)
                convert("csv", "csv before", previous_writers)
            if csv_numpy:
                convert("csv", "csv numpy", numpy_csv_formatter)
    ck = best["check"][0]

    def line(label, key, note=""):
        w, c = best[key]
        print(f"{label} {w:.2f} s (CPU {c:.2f} s) / check: ratio {w / ck:.2f}{note}")

    def disk(fmt):
        w, wb = best[f"disk {fmt}"][0], best[f"disk {fmt} beside"][0]
        print(f"  its bytes written alone (zeros, O_DIRECT writes of 4 MiB) {w:.2f} s, and beside a check "
              f"{wb:.2f} s / check: ratio {wb / ck:.2f} (the least this disk allows; the conversion over it "
              f"{best[f'{fmt} owned'][0] / wb:.2f})")

    print(f"{path.name}: {samples:,} samples, best of {repeat}")
    print(f"check {ck:.2f} s (CPU {best['check'][1]:.2f} s); plain numpy IGM with rates and accelerations of as many "
          f"samples {best['igm'][0]:.2f} s: ratio {ck / best['igm'][0]:.1f} (issue 17: 11.5-14.5 before, floor 3); "
          f"positions alone {best['ik'][0]:.2f} s: ratio {ck / best['ik'][0]:.1f}")
    line("the rows handed to a sink that drops them (no writer)", "drop")
    line("convert --format npz (the rows handed over, as convert does: write(chunk, owned=True))", "npz owned",
         " (issue 17: 35 s / 25 s before, floor 1.3)")
    line("  the rows copied by the writer (write(chunk))", "npz")
    disk("npz")
    if baselines:
        line("  npz assembled from the spool file at the end (the previous writer)", "npz before")
    line(f"convert --format csv ({size_mb:,.0f} MB; the rows handed over, as convert does)", "csv owned",
         " (issue 17: 38 s, doc, before; floor 2.5)")
    line("  the rows copied by the writer (write(chunk))", "csv")
    disk("csv")
    if baselines:
        line("  the csv thread's text through the page cache (no O_DIRECT)", "csv cached")
        line("  the csv pieces formatted by one thread (not two)", "csv unsplit")
        line("  csv formatted and written in the caller's thread (the previous writer)", "csv before")
    if csv_numpy:
        line("  csv with the numpy reference formatter", "csv numpy")


def csv_queue(path: Path, depths: list[int], repeat: int) -> None:
    """Conversions to csv with the writer's queue at each depth, taking turns (see the module's doc)."""
    m = default_machine()
    format_csv_rows(np.zeros((1, 32)), engine="compiled")
    real_write = csv_stream.CsvStream.write
    waited = [0.0]

    def write(self, rows, owned=False):
        t = time.perf_counter()
        real_write(self, rows, owned)
        waited[0] += time.perf_counter() - t

    default = csv_stream.PENDING_PIECES
    print(f"{path.name}: csv conversions, the rows handed over (as convert does); wall s / process CPU s / "
          f"s waited in write, per queue depth (pieces of {csv_stream.PIECE_ROWS:,} rows; default {default})")
    print("round  check s  " + "  ".join(f"{f'depth {n}':>20s}" for n in depths))
    try:
        csv_stream.CsvStream.write = write
        with tempfile.TemporaryDirectory() as d:
            for r in range(repeat):
                t = time.perf_counter()
                run(read_program(path, start_pose=m.home_pose), m, Settings())
                cells = [f"{r + 1:5d}  {time.perf_counter() - t:7.2f}"]
                for n in depths:
                    csv_stream.PENDING_PIECES, waited[0] = n, 0.0
                    t, c = time.perf_counter(), time.process_time()
                    with open_table_writer(Path(d) / "t.csv", "csv") as w:
                        run(read_program(path, start_pose=m.home_pose), m, Settings(),
                            sink=lambda chunk: w.write(chunk, owned=True))
                    cells.append(f"{time.perf_counter() - t:6.2f} /{time.process_time() - c:6.2f} /{waited[0]:6.2f}")
                    (Path(d) / "t.csv").unlink()
                    settle()
                print("  ".join(cells), flush=True)
    finally:
        csv_stream.CsvStream.write, csv_stream.PENDING_PIECES = real_write, default


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("program", nargs="?", type=Path, default=None,
                    help="default: samples/finishing_5axis.ngc (--issue17: the hour program)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--planner", default="optimal", choices=["optimal", "paper"])
    ap.add_argument("--issue17", action="store_true", help="issue 17's ratios (default program: the hour program)")
    ap.add_argument("--csv-numpy", action="store_true", help="--issue17: also csv by the numpy reference formatter")
    ap.add_argument("--baselines", action="store_true",
                    help="--issue17: also npz and csv by the previous writers (spool file, csv in the caller's thread)")
    ap.add_argument("--csv-queue", default=None, metavar="N,M,...",
                    help="csv conversions with the writer's queue at these depths, taking turns (default program: the hour program)")
    args = ap.parse_args(argv)
    if args.issue17 or args.csv_queue:
        with tempfile.TemporaryDirectory() as d:
            program = args.program
            if program is None:
                sys.path.insert(0, str(Path(__file__).parent))
                from bench_memory import make_program  # noqa: E402 (a sibling script)
                program = Path(d) / "hour.ngc"
                make_program(program, 51430, 0.7, 600.0)  # 36 m of 0.7 mm moves at 10 mm/s: an hour
            if args.csv_queue:
                csv_queue(program, [int(n) for n in args.csv_queue.split(",")], args.repeat)
            else:
                issue17(program, args.repeat, args.csv_numpy, args.baselines)
        return 0
    if args.program is None:
        args.program = Path(str(resources.files("orthoglide_cam").joinpath("samples/finishing_5axis.ngc")))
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
