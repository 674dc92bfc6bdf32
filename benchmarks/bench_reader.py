"""Speed of the G-code reader, side by side with pygcode and a plain regex reader.

The test program is the one of issue 3: N lines of ``G01 X.. Y.. Z.. A.. B.. F..`` (random,
deterministic, 3 decimals as CAM posts write them). All readers run in this process, pinned to
one core. pygcode is slow (about 10,000 lines/s), so by default it reads a slice of the program
and its rate is extrapolated to the whole file (rate = slice lines / slice time; it is linear in
the number of lines for short lines). The three readers' end positions are compared on the
slice, so that the fast reader is not fast by being wrong.

    .venv/bin/python benchmarks/bench_reader.py            # 200,000 lines, pygcode on 10,000
    .venv/bin/python benchmarks/bench_reader.py --lines 50000 --pygcode-lines 50000
    .venv/bin/python benchmarks/bench_reader.py --variants   # also other shapes of program
    .venv/bin/python benchmarks/bench_reader.py --check-spiral 50000 --repeat 3

``--check-spiral N`` measures issue 17's "check of a 50,000-line 5-axis program / pygcode's
parse of it" instead: N lines of a 5-axis spiral (:func:`make_spiral`: the tool tilting towards
the centre of a dome, 0.4 mm steps at F2400), checked as ``orthoglide-cam check`` checks it (read
whole, then planned, sampled and checked without a table: ``api.check(api.read(path))``) and as
``api.check(path)`` does (the program streamed), alternated with pygcode's ``Line`` + ``Machine``
(axes XYZAB) parsing the same file, all pinned to one core, after a warm-up run; best of
--repeat each, and the ratios.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from orthoglide_cam.gcode import read_program  # noqa: E402

ZERO = (0.0, 0.0, 0.0, 0.0, 0.0)


def make_program(path: Path, n: int, seed: int = 2015) -> None:
    """Write n lines of G01 X Y Z A B F (mm, deg) to path."""
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-200, 150, (n, 3))
    ab = rng.uniform(-40, 40, (n, 2))
    f = rng.choice([600, 1500, 3000, 72000], n)
    with open(path, "w") as fh:
        for (x, y, z), (a, b), ff in zip(xyz, ab, f):
            fh.write(f"G01 X{x:.3f} Y{y:.3f} Z{z:.3f} A{a:.3f} B{b:.3f} F{ff}\n")


# --- the baseline: a straightforward strict regex reader with modal carry-over ------------------
_WORD = re.compile(r"([A-Z])([-+]?(?:\d+\.?\d*|\.\d+))")
_COMMENT = re.compile(r"\([^()]*\)|;.*")
_AXIS = {"X": 0, "Y": 1, "Z": 2, "A": 3, "B": 4}


def regex_reader(path: Path) -> np.ndarray:
    """(N, 5) end poses [mm, deg] of the G0/G1 moves of a program: one regex per line."""
    pos = [0.0] * 5
    motion = None
    incremental = False
    ends = []
    with open(path) as fh:
        for lineno, raw in enumerate(fh, 1):
            text = _COMMENT.sub(" ", raw).upper().replace(" ", "").replace("\t", "").rstrip("\r\n")
            words = _WORD.findall(text)
            if sum(len(w) + len(v) for w, v in words) != len(text):
                raise ValueError(f"{path}:{lineno}: junk in line")
            moved = False
            for letter, value in words:
                v = float(value)
                if letter == "G":
                    if v in (0.0, 1.0):
                        motion = int(v)
                    elif v in (90.0, 91.0):
                        incremental = v == 91.0
                    else:
                        raise ValueError(f"{path}:{lineno}: G{value} not supported")
                elif letter in _AXIS:
                    k = _AXIS[letter]
                    pos[k] = pos[k] + v if incremental else v
                    moved = True
                elif letter not in "FN":
                    raise ValueError(f"{path}:{lineno}: {letter} not supported")
            if moved:
                if motion is None:
                    raise ValueError(f"{path}:{lineno}: no motion mode")
                ends.append(tuple(pos))
    return np.array(ends)


def make_spiral(path: Path, n: int) -> None:
    """n lines of a 5-axis finishing spiral: an Archimedean spiral in x, y from r = 5 to 55 mm about
    (-40, -30) mm, on a dome z = -130 + 12 (1 - (r / 60)^2) mm, 0.4 mm steps at F2400, the tool
    tilted towards the centre by up to 20 deg (A, B), as a CAM system posts a 5-axis finish."""
    step, r0, r1 = 0.4, 5.0, 55.0
    pitch = (math.pi * (r1 ** 2 - r0 ** 2)) * 1.0 / (step * (n - 1))  # radial advance per turn [mm]
    # arc length of r = r0 + pitch theta / 2 pi, sampled densely, then resampled at equal steps
    theta = np.linspace(0.0, 2 * math.pi * (r1 - r0) / pitch, 8 * n)
    r = r0 + pitch * theta / (2 * math.pi)
    x, y = -40 + r * np.cos(theta), -30 + r * np.sin(theta)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    sk = np.linspace(0.0, s[-1], n)
    x, y, r, theta = (np.interp(sk, s, c) for c in (x, y, r, theta))
    z = -130 + 12 * (1 - (r / 60) ** 2)
    tilt = 20 * r / r1
    a, b = tilt * np.sin(theta), -tilt * np.cos(theta)
    with open(path, "w") as f:
        f.write(f"G21 G90 G94 G64 P0.01\nG00 X{x[0]:.3f} Y{y[0]:.3f} Z{z[0] + 5:.3f} A{a[0]:.3f} B{b[0]:.3f}\n")
        f.write(f"G01 Z{z[0]:.4f} F2400\n")
        f.writelines(f"X{x[i]:.4f} Y{y[i]:.4f} Z{z[i]:.4f} A{a[i]:.3f} B{b[i]:.3f}\n" for i in range(1, n - 3))
        f.write("M30\n")


def check_spiral(n: int, repeat: int) -> int:
    """Issue 17's ratio: check of an n-line 5-axis spiral over pygcode's parse of it (one core)."""
    from orthoglide_cam import api
    from orthoglide_cam.machine import default_machine

    m = default_machine()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spiral.ngc"
        make_spiral(path, n)
        res = api.check(api.read(path, m), m)  # warm-up: numba's kernels loaded (or compiled)
        print(f"program: {n:,} lines, 5-axis spiral, {res.summary.samples:,} samples "
              f"({res.summary.cycle_time_s:.1f} s), feasible {res.feasible}; pinned to one core")
        runs = {"check (read whole, as the CLI)": lambda: api.check(api.read(path, m), m),
                "check (program streamed)": lambda: api.check(path, m),
                "pygcode parse (baseline)": lambda: pygcode_reader(path, n)}
        best = {k: (math.inf, math.inf) for k in runs}
        for _ in range(repeat):  # alternated
            for k, fn in runs.items():
                w, c = best_of(fn, 1)
                best[k] = (min(best[k][0], w), min(best[k][1], c))
    base = best["pygcode parse (baseline)"]
    head = f"run (best of {repeat})"
    print(f"{head:34s} {'wall s':>8s} {'CPU s':>8s} {'wall / pygcode':>15s} {'CPU / pygcode':>14s}")
    for k, (w, c) in best.items():
        print(f"{k:34s} {w:8.3f} {c:8.3f} {w / base[0]:15.3f} {c / base[1]:14.3f}")
    return 0


# --- pygcode ----------------------------------------------------------------------------------
def pygcode_reader(path: Path, nlines: int) -> np.ndarray:
    """(N, 5) end poses [mm, deg] of the first nlines lines, by pygcode Line + Machine (XYZAB)."""
    import pygcode

    class Machine5(pygcode.Machine):
        axes = set("XYZAB")

    m = Machine5()
    ends = []
    with open(path) as fh:
        for _, raw in zip(range(nlines), fh):
            m.process_block(pygcode.Line(raw).block)
            v = m.pos.values
            ends.append((v["X"], v["Y"], v["Z"], v["A"], v["B"]))
    return np.array(ends)


def variant_programs(n: int, seed: int = 7) -> dict[str, str]:
    """Other shapes of program (n lines each), for the fast reader alone."""
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-100, 100, (n, 3))
    ab = rng.uniform(-30, 30, (n, 2))
    rows = list(zip(xyz.tolist(), ab.tolist()))
    return {
        "modal: X Y Z A B only": "G01 F3000\n" + "".join(
            f"X{x:.3f} Y{y:.3f} Z{z:.3f} A{a:.3f} B{b:.3f}\n" for (x, y, z), (a, b) in rows[1:]),
        "N words, lowercase, 6 decimals": "".join(
            f"n{10 * i} g1 x{x:.6f} y{y:.6f} z{z:.6f} a{a:.6f} b{b:.6f} f3000\n"
            for i, ((x, y, z), (a, b)) in enumerate(rows)),
        "a comment on every line": "".join(
            f"G01 X{x:.3f} Y{y:.3f} Z{z:.3f} A{a:.3f} B{b:.3f} F3000 (cut)\n" for (x, y, z), (a, b) in rows),
        "G17 G91 G02 .. R.. on every line": "G21 F3000\n" + "".join(
            f"G17 G91 G2 X{x / 50:.3f} Y{y / 50:.3f} R500\n" for (x, y, z), _ in rows[1:]),
        "M03 on every line (exact path only)": "".join(
            f"G01 X{x:.3f} Y{y:.3f} Z{z:.3f} F3000 M3\n" for (x, y, z), _ in rows),
    }


def best_of(fn, repeat: int) -> tuple[float, float]:
    """Best wall time and best CPU time of this process [s] over repeat runs."""
    best, best_cpu = math.inf, math.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu


def peak_memory_mb(fn) -> float:
    """Peak memory traced by tracemalloc (numpy's arrays included) while fn runs [MB]."""
    import tracemalloc

    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lines", type=int, default=200_000)
    ap.add_argument("--pygcode-lines", type=int, default=10_000,
                    help="lines pygcode reads (its rate is extrapolated to --lines)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of the fast reader (best counts)")
    ap.add_argument("--variants", action="store_true", help="also time other shapes of program")
    ap.add_argument("--check-spiral", type=int, metavar="N", help="issue 17's check / pygcode ratio on N lines")
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    if args.check_spiral:
        return check_spiral(args.check_spiral, args.repeat)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.ngc"
        make_program(path, args.lines)
        size = path.stat().st_size
        print(f"program: {args.lines:,} lines of G01 X Y Z A B F ({size / 1e6:.1f} MB); "
              f"pinned to {cores} core(s); python {sys.version.split()[0]}, numpy {np.__version__}")

        t_ours, cpu_ours = best_of(lambda: read_program(path, start_pose=ZERO), args.repeat)
        prog = read_program(path, start_pose=ZERO)
        peak = peak_memory_mb(lambda: read_program(path, start_pose=ZERO))
        t_regex, _ = best_of(lambda: regex_reader(path), 1)
        regex_ends = regex_reader(path)
        n_py = min(args.pygcode_lines, args.lines)
        t0 = time.perf_counter()
        py_ends = pygcode_reader(path, n_py)
        t_py = time.perf_counter() - t0

    ours = prog.end.copy()
    ours[:, :3] *= 1e3
    ours[:, 3:] *= 180 / math.pi
    agree_regex = np.allclose(ours, regex_ends, rtol=0, atol=1e-9)
    agree_py = np.allclose(ours[:n_py], py_ends, rtol=0, atol=1e-9)

    rows = [
        ("orthoglide_cam.gcode.read_program", args.lines, t_ours, f"best of {args.repeat}"),
        ("regex reader (baseline, in this script)", args.lines, t_regex, "1 run"),
        ("pygcode 0.2.1 Line + Machine(XYZAB)", n_py, t_py,
         "1 run" + (f" on the first {n_py:,} lines, extrapolated" if n_py < args.lines else "")),
    ]
    print(f"{'reader':42s} {'lines read':>11s} {'seconds':>9s} {'lines/s':>11s}  {'vs pygcode':>10s}")
    py_rate = n_py / t_py
    for name, n, t, note in rows:
        rate = n / t
        print(f"{name:42s} {n:11,d} {t:9.3f} {rate:11,.0f}  {rate / py_rate:9.1f}x  ({note})")
    out_mb = sum(v.nbytes for v in vars(prog).values() if isinstance(v, np.ndarray)) / 1e6
    print(f"fast reader: CPU time {cpu_ours:.3f} s ({args.lines / cpu_ours:,.0f} lines per CPU second); "
          f"peak memory {peak:.0f} MB for {size / 1e6:.1f} MB of text and {out_mb:.0f} MB of result")
    print(f"end positions agree: regex {'yes' if agree_regex else 'NO'}, "
          f"pygcode (on its slice) {'yes' if agree_py else 'NO'} (1e-9 mm / deg)")
    floor = 500_000
    rate = args.lines / t_ours
    print(f"floor {floor:,} lines/s: {'met' if rate >= floor else 'NOT MET'} ({rate / floor:.2f}x)")
    if args.variants:
        print(f"other programs of {args.lines:,} lines, fast reader, best of {args.repeat}:")
        with tempfile.TemporaryDirectory() as tmp:
            for name, text in variant_programs(args.lines).items():
                path = Path(tmp) / "v.ngc"
                path.write_text(text)
                t, _ = best_of(lambda: read_program(path, start_pose=ZERO), args.repeat)
                print(f"  {name:40s} {args.lines / t:11,.0f} lines/s")
    return 0 if (agree_regex and agree_py) else 1


if __name__ == "__main__":
    raise SystemExit(main())
