"""Table writers against their baselines, measured in one process on one synthetic table.

    .venv/bin/python benchmarks/bench_writers.py              # 1,000,000 rows (issue 6 floors)
    .venv/bin/python benchmarks/bench_writers.py --rows 200000 --ideas --fsync

Prints rows/s for orthoglide-cam's csv, npz and mat writers (streamed in 16,384-row chunks, as
the pipeline hands them over, each written safely: temporary file + rename; also with each chunk
handed over, ``write(chunk, owned=True)``, and csv with its text through the page cache instead
of O_DIRECT) next to
numpy.savetxt("%.17g"), pyarrow's CSV writer (if importable), numpy.savez and
scipy.io.savemat; the csv writer also with its numpy reference formatter instead of the compiled
kernel, and both formatters alone (text of the same rows, no file; CPU time, alternated, best of
3). ``--ideas`` also times the ways of formatting CSV that were tried; ``--kernel-baseline
FILE`` times the compiled kernel alone in ns per field against another version of it (FILE: a
copy of ``orthoglide_cam/io/_csv_kernel.py``, e.g. ``git show main:orthoglide_cam/io/_csv_kernel.py
> /some/dir/csv_kernel_main.py``), the two alternated in this process, best of 7. Floors
(issue 6): csv >= 150,000 rows/s, npz and mat >= 1,000,000 rows/s. Exit code 1 if a floor is
missed with ``--check``.
"""

from __future__ import annotations

import argparse
import io
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orthoglide_cam.io import csv_stream, format_csv_rows, open_table_writer, read_table  # noqa: E402
from orthoglide_cam.io.csv_text import csv_blocks  # noqa: E402
from orthoglide_cam.table import COLUMNS  # noqa: E402

FLOORS = {"csv": 150_000, "npz": 1_000_000, "mat": 1_000_000}
CHUNK = 16384  # rows per write, as orthoglide_cam.run.CHUNK_SAMPLES
RATE_HZ = 1500.0


def synthetic_table(n: int) -> np.ndarray:
    """A deterministic (n, 32) table shaped like a real one: smooth motions at full precision.

    A Lissajous path with orientation changes, its exact rates, joints made of the same
    harmonics, G-code lines that advance every 0.4 s, and a rest at both ends (zeros).
    """
    t = np.arange(n) / RATE_HZ
    w = 2 * np.pi / 7.3
    cols = [t, 1 + np.floor(t / 0.4)]
    amp = [0.05, 0.04, 0.01, 0.3, 0.2]
    harm = [1.0, 2.0, 3.0, 1.5, 2.5]
    for d in range(3):  # position, rate, acceleration of x, y, z, alpha, beta
        for a, h in zip(amp, harm):
            k = w * h
            cols.append(a * k**d * np.sin(k * t + d * np.pi / 2) + (-0.072 if (d == 0 and a == 0.01) else 0.0))
    for d in range(3):  # joints theta1, theta2, rho1..rho3
        for j, (a, h) in enumerate(zip([0.3, 0.25, 0.05, 0.04, 0.03], [1.0, 1.2, 1.0, 2.0, 3.0])):
            k = w * h
            off = 0.7764571353075622 if (d == 0 and j >= 2) else 0.0
            cols.append(a * k**d * np.cos(k * t + d * np.pi / 2) + off)
    tab = np.column_stack(cols)
    rest = min(1500, n // 10)
    tab[:rest, 7:17] = 0.0
    tab[:rest, 22:32] = 0.0
    tab[n - rest:, 7:17] = 0.0
    tab[n - rest:, 22:32] = 0.0
    return tab


def timed(fn, repeat: int = 1) -> float:
    """Best wall time of ``repeat`` runs, each after os.sync(): the previous writer's dirty pages
    would otherwise throttle this one (gigabytes of csv are written before npz)."""
    best = float("inf")
    for _ in range(repeat):
        if hasattr(os, "sync"):
            os.sync()
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def ours(tab: np.ndarray, path: Path, fmt: str, fsync: bool, owned: bool = False) -> None:
    """The table written in CHUNK-row chunks; ``owned``: each chunk a fresh copy handed over (as
    the pipeline's are), the copy timed too."""
    with open_table_writer(path, fmt, summary={"program": "bench", "samples": int(tab.shape[0])}, fsync=fsync) as w:
        for i in range(0, tab.shape[0], CHUNK):
            if owned:
                w.write(tab[i:i + CHUNK].copy(), owned=True)
            else:
                w.write(tab[i:i + CHUNK])


def ours_cached_csv(tab: np.ndarray, path: Path, fsync: bool) -> None:
    """The csv writer with its text written through the page cache instead of O_DIRECT."""
    old = csv_stream.DIRECT
    csv_stream.DIRECT = False
    try:
        ours(tab, path, "csv", fsync)
    finally:
        csv_stream.DIRECT = old


def ours_numpy_csv(tab: np.ndarray, path: Path, fsync: bool) -> None:
    """The csv writer with the numpy reference formatter (the compiled kernel's baseline)."""
    old = csv_stream.csv_blocks, csv_stream.ENGINE
    csv_stream.csv_blocks = lambda rows, int_column: csv_blocks(rows, int_column, "numpy")
    csv_stream.ENGINE = "numpy"
    try:
        ours(tab, path, "csv", fsync)
    finally:
        csv_stream.csv_blocks, csv_stream.ENGINE = old


def formatters(tab: np.ndarray, repeat: int = 3) -> dict[str, float]:
    """CPU seconds each csv formatter takes for the table's text (65,536-row chunks, no file),
    best of ``repeat``, the two alternated; the texts must be equal."""
    best = {"compiled": float("inf"), "numpy": float("inf")}
    size = {}
    for _ in range(repeat):
        for engine in best:
            t0 = time.process_time()
            n = 0
            for i in range(0, tab.shape[0], CHUNK):
                for block in csv_blocks(tab[i:i + CHUNK], 1, engine):
                    n += len(block)
            best[engine] = min(best[engine], time.process_time() - t0)
            size[engine] = n
    sub = tab[:: max(1, tab.shape[0] // 20000)]
    assert format_csv_rows(sub, engine="compiled") == format_csv_rows(sub, engine="numpy")
    assert size["compiled"] == size["numpy"]
    return best


def kernel_ns(tab: np.ndarray, baseline: str, repeat: int = 7, block: int = 4096) -> dict[str, float]:
    """CPU ns per field of the compiled kernel alone (blocks of ``block`` rows, the line column an
    integer) and of the kernel in file ``baseline``, alternated, best of ``repeat``; their texts
    must be equal."""
    import importlib.util

    from orthoglide_cam.io import _csv_kernel
    from orthoglide_cam.io.csv_text import _kernel_tables

    name = "orthoglide_cam.io._csv_kernel_baseline"  # (in the package: its relative imports resolve)
    spec = importlib.util.spec_from_file_location(name, baseline)
    old = importlib.util.module_from_spec(spec)
    sys.modules[name] = old
    spec.loader.exec_module(old)
    powers = _kernel_tables()[:4]
    kernels = {"this tree": (_csv_kernel, _kernel_tables()),
               "baseline": (old, powers + (old.tables() if hasattr(old, "tables") else (old.p10_table(),)))}
    ncol = tab.shape[1]
    buf = np.empty(block * ncol * _csv_kernel.FIELD_BYTES, dtype=np.uint8)
    odd_field, odd_at = np.empty(block * ncol, dtype=np.int64), np.empty(block * ncol, dtype=np.int64)
    blocks = [np.ascontiguousarray(tab[i:i + block]) for i in range(0, tab.shape[0], block)]

    def run(mod, tables, keep=False):
        texts = []
        for x2 in blocks:
            end, nodd = mod.format_rows(x2, x2.view(np.uint64), 1, *tables, buf, odd_field, odd_at)
            if keep:
                texts.append((buf[:end].tobytes(), odd_field[:nodd].tolist()))
        return texts

    texts = [run(mod, tables, keep=True) for mod, tables in kernels.values()]
    assert texts[0] == texts[1], "the two kernels' texts differ"
    best = dict.fromkeys(kernels, float("inf"))
    for _ in range(repeat):
        for label, (mod, tables) in kernels.items():
            t0 = time.thread_time()
            run(mod, tables)
            best[label] = min(best[label], time.thread_time() - t0)
    return {label: secs / tab.size * 1e9 for label, secs in best.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--dir", default=None, help="folder for the files (default: a temporary folder)")
    ap.add_argument("--fsync", action="store_true", help="flush each file to disk before the rename")
    ap.add_argument("--ideas", action="store_true", help="also time the CSV formatting ideas")
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs for each writer")
    ap.add_argument("--kernel-baseline", metavar="FILE", default=None,
                    help="time the csv kernel alone against FILE (another version of io/_csv_kernel.py) and stop")
    ap.add_argument("--check", action="store_true", help="exit 1 if a floor is missed")
    args = ap.parse_args(argv)

    n = args.rows
    tab = synthetic_table(n)
    format_csv_rows(tab[:2], engine="compiled")  # the csv kernel compiled or loaded before any timing
    if args.kernel_baseline:
        ns = kernel_ns(tab, args.kernel_baseline)
        print(f"csv kernel alone on {n:,} rows x {tab.shape[1]} (CPU ns per field, alternated, best of 7; "
              f"the same text): this tree {ns['this tree']:.2f}, baseline {ns['baseline']:.2f}, "
              f"ratio {ns['this tree'] / ns['baseline']:.3f}")
        return 0
    tmp = Path(args.dir) if args.dir else Path(tempfile.mkdtemp(prefix="bench_writers_"))
    tmp.mkdir(parents=True, exist_ok=True)
    print(f"table: {n:,} rows x {len(COLUMNS)} columns (synthetic, deterministic); files in {tmp}")
    print(f"machine: {os.cpu_count()} CPU(s), Python {sys.version.split()[0]}, numpy {np.__version__}; "
          f"fsync {'on' if args.fsync else 'off'}")
    print()
    print(f"{'writer':<44}{'rows/s':>12}{'MB/s':>9}{'size MB':>10}   note")
    results = {}

    def report(name, secs, path, note="", keep=False):
        size = path.stat().st_size if path is not None and path.exists() else 0
        print(f"{name:<44}{n / secs:>12,.0f}{size / secs / 1e6:>9.0f}{size / 1e6:>10.1f}   {note}", flush=True)
        if not keep and path is not None:
            path.unlink(missing_ok=True)
        return n / secs

    for fmt in ("csv", "npz", "mat"):
        p = tmp / f"ours.{fmt}"
        secs = timed(lambda: ours(tab, p, fmt, args.fsync), args.repeat)
        results[fmt] = report(f"orthoglide-cam {fmt} (streamed, safe write)", secs, p,
                              f"floor {FLOORS[fmt]:,}: {'ok' if n / secs >= FLOORS[fmt] else 'MISSED'}", keep=True)
        back = read_table(p)
        exact = all(np.array_equal(back[c], tab[:, j]) for j, c in enumerate(COLUMNS))
        del back
        if not exact:
            print(f"  !! {fmt} did not read back exactly")
            return 2
        p.unlink()
        p = tmp / f"owned.{fmt}"
        report("  the same, chunks handed over (owned=True)", timed(lambda: ours(tab, p, fmt, args.fsync, True),
                                                                     args.repeat), p, "each chunk copied first")
        if fmt == "csv":
            p = tmp / "cached.csv"
            report("  the same, text through the page cache", timed(lambda: ours_cached_csv(tab, p, args.fsync),
                                                                     args.repeat), p, "no O_DIRECT")
            p = tmp / "numpy_formatter.csv"
            secs = timed(lambda: ours_numpy_csv(tab, p, args.fsync), args.repeat)
            report("  the same, numpy reference formatter", secs, p, "the kernel's baseline (before issue 17)")
            cpu = formatters(tab)
            for engine, note in (("compiled", "the csv writer's (numba)"), ("numpy", "the reference")):
                print(f"{'  formatter alone, ' + engine:<44}{n / cpu[engine]:>12,.0f}{'':>19}   CPU time; {note}")
            print(f"{'  formatter alone, compiled / numpy speed':<44}{cpu['numpy'] / cpu['compiled']:>12.2f}")
            p = tmp / "savetxt.csv"
            secs = timed(lambda: np.savetxt(p, tab, fmt="%.17g", delimiter=",", header=",".join(COLUMNS),
                                            comments=""), args.repeat)
            report("  baseline numpy.savetxt('%.17g')", secs, p, "17 digits, line as 3.0e+00-style float")
            try:
                import pyarrow as pa
                import pyarrow.csv as pacsv
            except ImportError:
                print(f"{'  baseline pyarrow.csv.write_csv':<44}{'skipped':>12}   (pyarrow is not installed)")
            else:
                p = tmp / "pyarrow.csv"

                def arrow():
                    cols = {c: tab[:, j].astype(np.int64) if c == "line" else tab[:, j] for j, c in enumerate(COLUMNS)}
                    pacsv.write_csv(pa.table(cols), p)

                secs = timed(arrow, args.repeat)
                report(f"  baseline pyarrow {pa.__version__} write_csv", secs, p, "in memory, not streamed")
        elif fmt == "npz":
            p = tmp / "savez.npz"
            cols = {c: tab[:, j].astype(np.int64) if c == "line" else np.ascontiguousarray(tab[:, j])
                    for j, c in enumerate(COLUMNS)}
            secs = timed(lambda: np.savez(p, **cols), args.repeat)
            report("  baseline numpy.savez (columns ready)", secs, p, "in memory, not streamed")
        else:
            import scipy
            import scipy.io

            p = tmp / "savemat.mat"
            cols = {c: np.ascontiguousarray(tab[:, j]) for j, c in enumerate(COLUMNS)}
            secs = timed(lambda: scipy.io.savemat(p, cols, oned_as="column"), args.repeat)
            report(f"  baseline scipy {scipy.__version__} io.savemat", secs, p, "in memory, not streamed")

    if args.ideas:
        m = min(n, 50_000)
        sub = np.ascontiguousarray(tab[:m])
        print()
        print(f"CSV formatting ideas on {m:,} rows (text only, no file), rows/s; exact = reads back bit for bit")

        def exact(text: str) -> bool:
            got = np.loadtxt(io.StringIO(text), delimiter=",", ndmin=2)
            return bool(np.array_equal(got, sub))

        def line_int_rows():
            rows = sub.tolist()
            for r in rows:
                r[1] = int(r[1])
            return rows

        ideas = {
            "per-row ','.join(map(repr, row))": lambda: "".join(
                ",".join(map(repr, r)) + "\n" for r in line_int_rows()),
            "str(tolist()) + replace": lambda: str(line_int_rows())[2:-2].replace("], [", "\n").replace(", ", ",")
            + "\n",
            "one big '%r,%d,%r...' % tuple(flat)": lambda: (("%r,%d," + "%r," * 29 + "%r\n") * m) % tuple(
                sub.ravel().tolist()),
            "one big '%.17g...' % tuple(flat)": lambda: (("%.17g,%d," + "%.17g," * 29 + "%.17g\n") * m) % tuple(
                sub.ravel().tolist()),
            "numpy astype('U24') + join": lambda: "\n".join(
                ",".join(r) for r in sub.astype("U24").tolist()) + "\n",
            "vectorized shortest digits (numpy reference)": lambda: format_csv_rows(sub, engine="numpy").decode(),
            "compiled shortest digits (ours, numba)": lambda: format_csv_rows(sub, engine="compiled").decode(),
        }
        for name, fn in ideas.items():
            t0 = time.perf_counter()
            text = fn()
            secs = time.perf_counter() - t0
            print(f"  {name:<42}{m / secs:>12,.0f}   exact: {exact(text)}")

    if not args.dir:
        shutil.rmtree(tmp, ignore_errors=True)
    missed = [f for f in FLOORS if results.get(f, 0) < FLOORS[f]]
    print()
    print("floors: " + ("all met" if not missed else "MISSED for " + ", ".join(missed)))
    return 1 if (missed and args.check) else 0


if __name__ == "__main__":
    raise SystemExit(main())
