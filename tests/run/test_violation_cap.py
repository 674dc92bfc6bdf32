"""The violations a run keeps once it has more than MAX_VIOLATIONS (line, quantity) records: the
earliest, as a plain search of the latest record at every candidate would keep them
(``SampleChecks._flag`` keeps the latest record's key known instead of searching for it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import checks as C

M = default_machine()
HARD = Limits.from_machine(M)


def reference_flag(kept: dict, mask, quantity, value, limit, lines, t) -> None:
    """What ``_flag`` keeps, the latest record searched for at every candidate."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return
    excess = np.abs(value[idx] - limit)
    ln = lines[idx]
    order = np.lexsort((-excess, ln))
    first = np.concatenate([[True], ln[order][1:] != ln[order][:-1]])
    for i in idx[order[first]]:
        key = (int(lines[i]), quantity)
        v = float(value[i])
        ts = None if math.isnan(t[i]) else float(t[i])
        rec = kept.get(key)
        if rec is None:
            new = dict(line=int(lines[i]), quantity=quantity, value=v, limit=float(limit), unit="",
                       time_s=ts)
            if len(kept) >= C.MAX_VIOLATIONS:
                last = max(kept, key=lambda k: C._order(kept[k]))
                if C._order(new) >= C._order(kept[last]):
                    continue
                del kept[last]
            kept[key] = new
        elif abs(v - limit) > abs(rec["value"] - limit):
            rec["value"], rec["time_s"] = v, ts


@pytest.mark.parametrize("blocks", [30, pytest.param(60, marks=pytest.mark.slow)])
def test_full_set_keeps_the_earliest_as_a_search_would(blocks):
    """Blocks of 400 samples against the reference (a Python search, 3 s for 60 blocks): 30 in
    the fast tier (every kind of block below, the lines narrowed from the 21st, the cap reached
    by then), 60 in the slow."""
    rng = np.random.default_rng(17)
    checks = C.SampleChecks(HARD, HARD, M.rate_hz)
    kept: dict = {}
    t0 = 0.0
    for block in range(blocks):
        n = 400
        # times mostly increasing, with blocks that go back (another stretch's samples), programmed
        # poses (NaN), and lines that come back with worse values later
        if block % 7 == 3:
            t = np.full(n, np.nan)
        else:
            start = rng.uniform(0.0, t0) if block % 3 == 2 else t0
            t = start + np.sort(rng.uniform(0.0, 2.0, n))
            t0 = max(t0, float(t[-1]))
        lines = rng.integers(1, 900 if block < 20 else 260, n)
        value = rng.uniform(0.5, 3.0 + block / 20.0, n)
        for quantity, limit in (("rho1 speed", 1.0), ("x range", 2.0)):
            mask = value > limit
            checks._flag(mask, quantity, value, limit, "", lines, t)
            reference_flag(kept, mask, quantity, value, limit, lines, t)
        got = [(r.line, r.quantity, r.value, r.time_s) for r in checks.violations()]
        want = [(r["line"], r["quantity"], r["value"], r["time_s"]) for r in sorted(kept.values(), key=C._order)]
        assert got == want, block
        if block == 20:
            assert len(kept) == C.MAX_VIOLATIONS  # the cap is reached before the lines narrow
    assert len(kept) == C.MAX_VIOLATIONS  # the cap was reached and exercised


def test_latest_record_moved_earlier():
    """The latest record, updated by a worse value at an earlier time, is no longer the latest."""
    checks = C.SampleChecks(HARD, HARD, M.rate_hz)
    kept: dict = {}
    n = C.MAX_VIOLATIONS

    def flag(lines, t, value):
        lines, t, value = np.asarray(lines), np.asarray(t, float), np.asarray(value, float)
        checks._flag(value > 1.0, "rho1 speed", value, 1.0, "", lines, t)
        reference_flag(kept, value > 1.0, "rho1 speed", value, 1.0, lines, t)

    flag(np.arange(1, n + 1), np.arange(n, dtype=float), np.full(n, 1.5))  # full: line k at k - 1 s
    flag([1000], [500.0], [1.5])  # later than all: not kept (the latest is line n, at n - 1 s)
    flag([n], [0.5], [2.0])  # line n worse, at 0.5 s: line n - 1 is the latest now
    flag([1001], [n - 2.5], [1.5])  # earlier than line n - 1 (at n - 2 s): replaces it
    got = [(r.line, r.time_s) for r in checks.violations()]
    want = [(r["line"], r["time_s"]) for r in sorted(kept.values(), key=C._order)]
    assert got == want
    assert (1001, n - 2.5) in got and (n - 1, n - 2.0) not in got
