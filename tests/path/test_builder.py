"""A program into stretches: their kinds and order, and the same geometry built in windows."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.path import Path, StretchKind

MIXED = "\n".join([
    "G21 G90 G94 G64 P0.02",
    "G04 P0.2",  # a dwell before the first move
    "G00 X-50 Y-50 Z-150 A0 B0",
    "G01 F3000",
    *[f"G01 X{-50 + 2 * i:.3f} Y{-50 + (i % 3):.3f} Z-150 A{i % 5:.1f} B0" for i in range(1, 12)],
    "G01 X-28 Y-49",
    "G01 X-28 Y-49",  # zero length: dropped
    "G02 X-18 Y-49 I5 J0",  # a reversal (the arc starts back up): the run splits here
    "G01 X-30 Y-49",
    "G04 P0.1",
    *[f"G01 X{-30 - 1.5 * i:.3f} Y{-49 + (i % 4):.3f}" for i in range(1, 8)],
    "G61",
    "G01 X-30 Y-30",
    "G64",
    "G00 X-40 Y-40 Z-140",
    "M30",
]) + "\n"


def _kinds(stretches):
    return [(s.kind, s.rapid) for s in stretches]


def test_stretches_of_a_program(build):
    _, stretches = build(MIXED)
    R, RUN, D = StretchKind.REST, StretchKind.RUN, StretchKind.DWELL
    # the dwell, the approach to the first pose, the run to the reversal, the run from it, the
    # dwell, the run after it, the exact stop, the rapid, the return home
    assert _kinds(stretches) == [(D, False), (R, True), (RUN, False), (RUN, False), (D, False), (RUN, False),
                                 (R, False), (R, True), (R, True)]
    assert [s.first_line for s in stretches] == [2, 0, 5, 18, 20, 21, 29, 31, 0]
    assert not any(s.more for s in stretches)


@pytest.mark.parametrize("window", [1, 2, 5])
def test_windowed_geometry_is_the_whole_geometry(build, window):
    whole = build(MIXED)[1]
    pieces = build(MIXED, window_rows=window)[1]
    assert any(s.more for s in pieces)
    joined, open_path = [], None
    for s in pieces:  # the pieces of each run laid end to end, as the planner sees them
        if s.more or open_path is not None:
            p = s.path.shifted(open_path.u_end if open_path is not None else 0.0)
            open_path = p if open_path is None else Path.concat(open_path, p)
            if not s.more:
                joined.append((s.kind, open_path))
                open_path = None
            continue
        joined.append((s.kind, s.path))
    assert [k for k, _ in joined] == [s.kind for s in whole]
    for (_, b), s in zip(joined, whole):
        a = s.path
        if a is None:
            assert b is None
            continue
        assert np.array_equal(a.kind, b.kind) and np.array_equal(a.line, b.line)
        np.testing.assert_allclose(a.u0, b.u0, rtol=0, atol=1e-12)
        u = 0.5 * (a.u0[:-1] + a.u0[1:])
        for da, db in zip(a.evaluate(u, np.arange(len(a))), b.evaluate(u, np.arange(len(b)))):
            np.testing.assert_allclose(da, db, rtol=0, atol=1e-9)
