"""The figures' digest of a long table: time and traced peak memory, against the same digest
appending its kept rows by concatenation (what it did before its buffer), in the same process.

    .venv/bin/python benchmarks/bench_digest.py [--copies 10] [--repeat 3]

The table: the finishing sample's, ``--copies`` times end to end (time made continuous), with a
little noise on the poses and joints so that many rows are kept per bin (1.26 million rows for
10 copies); fed in the 8,192-row slices `api.convert_files` feeds. Both digests must keep the same
rows (checked). Printed: the best time of each, alternated, and each one's traced peak
(tracemalloc: the numpy arrays alive at once).
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import orthoglide_cam as oc
from orthoglide_cam.api import DIGEST_SLICE
from orthoglide_cam.plots import TableDigest


class ConcatDigest(TableDigest):
    """The baseline: each block's kept rows appended by a concatenation of all of them."""

    def _append(self, rows: np.ndarray) -> None:
        self._buf = np.concatenate([self._buf[:self._n], rows])
        self._n = self._buf.shape[0]


def table_rows(copies: int) -> np.ndarray:
    rows = oc.convert(oc.sample("finishing_5axis.ngc")).table.contract.data
    big = np.concatenate([rows] * copies)
    big[:, 0] = np.arange(big.shape[0]) / 1500.0
    big[:, 2:] += np.random.default_rng(1).normal(0.0, 1e-3, big[:, 2:].shape)
    return big


def digest(cls, rows: np.ndarray) -> tuple[float, float, np.ndarray]:
    tracemalloc.start()
    t = time.perf_counter()
    d = cls()
    for a in range(0, rows.shape[0], DIGEST_SLICE):
        d.add(rows[a:a + DIGEST_SLICE])
    seconds = time.perf_counter() - t
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return seconds, peak, np.asarray(d.table())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, default=10, help="copies of the finishing table end to end")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, alternated; the best time kept")
    args = ap.parse_args(argv)
    rows = table_rows(args.copies)
    best: dict[str, list] = {}
    for _ in range(args.repeat):
        for name, cls in (("concatenation (before)", ConcatDigest), ("buffer (now)", TableDigest)):
            s, peak, kept = digest(cls, rows)
            b = best.setdefault(name, [s, peak, kept])
            b[0] = min(b[0], s)
    (s0, p0, k0), (s1, p1, k1) = best.values()
    if not np.array_equal(k0, k1):
        raise SystemExit("the two digests kept different rows")
    print(f"{rows.shape[0]:,} rows digested to {k1.shape[0]:,}, best of {args.repeat}")
    for name, (s, peak, _) in best.items():
        print(f"  {name:24s} {s:7.3f} s   traced peak {peak:6.1f} MB")
    print(f"  buffer / concatenation: time {s1 / s0:.2f}, traced peak {p1 / p0:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
