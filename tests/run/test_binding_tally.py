"""BindingTally.add (whole arrays: the kinds by one radix sort, a kind's lines as runs where they
are in order) tallies what the per-kind np.unique did: the same counts, the same lines, in the same
order (ties in the busiest lines keep it)."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.run import binding
from orthoglide_cam.run.binding import NAMES, BindingTally


def reference_add(tally: BindingTally, idx: np.ndarray, lines: np.ndarray) -> None:
    tally.counts += np.bincount(idx, minlength=len(NAMES))
    for k in np.unique(idx):
        ln, c = np.unique(lines[idx == k], return_counts=True)
        d = tally.lines[k]
        for a, b in zip(ln.tolist(), c.tolist()):
            d[a] = d.get(a, 0) + b
        if len(d) > binding.MAX_LINES_KEPT:
            tally.lines[k] = dict(sorted(d.items(), key=lambda kv: -kv[1])[:binding.MAX_LINES_KEPT // 4])


def test_the_tally_is_the_per_kind_unique_one(monkeypatch):
    monkeypatch.setattr(binding, "MAX_LINES_KEPT", 64)  # the pruning of the busiest lines, too
    rng = np.random.default_rng(17)
    got, want = BindingTally(), BindingTally()
    for block in range(30):
        n = int(rng.integers(0, 3000))
        idx = rng.integers(0, len(NAMES), n)
        if block % 3:  # a program's order: lines that only grow, in runs
            lines = np.sort(rng.integers(block * 50, block * 50 + 200, n))
        else:  # a subroutine's: lines out of order
            lines = rng.integers(0, 400, n)
        got.add(idx, lines)
        reference_add(want, idx, lines)
    np.testing.assert_array_equal(got.counts, want.counts)
    assert [list(d.items()) for d in got.lines] == [list(d.items()) for d in want.lines]
    assert got.top(1 / 1500, 10.0) == want.top(1 / 1500, 10.0)
