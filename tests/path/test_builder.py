"""A program into stretches: their kinds and order, and the same geometry built in windows."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.path import Path, StretchKind

#: Every kind of boundary: a dwell first, runs, a zero-length move, an arc starting with a
#: reversal, a dwell inside the program, an exact stop, a rapid.
MIXED = """G21 G90 G94 G64 P0.02
G04 P0.2
G00 X-60 Y-40 Z-150 A0 B0
G01 F3000 X-56 Y-41 A1
X-52 Y-39 A2
X-48 Y-41 A3
X-44 Y-39 A4
X-40 Y-41 A5
X-36 Y-38
X-36 Y-40
X-36 Y-40
G02 X-26 Y-40 I5 J0
G01 X-38 Y-40
G04 P0.1
G01 X-40 Y-38
X-42 Y-41 B2
X-44 Y-38 B4
X-46 Y-41 B2
G61 G01 X-46 Y-30
G64 G00 X-40 Y-40 Z-140
M30
"""


def _kinds(stretches):
    return [(s.kind, s.rapid) for s in stretches]


def test_stretches_of_a_program(build):
    _, stretches = build(MIXED)
    R, RUN, D = StretchKind.REST, StretchKind.RUN, StretchKind.DWELL
    # the dwell, the approach to the first pose, the run to the reversal, the run from it, the
    # dwell, the run after it, the exact stop, the rapid, the return home
    assert _kinds(stretches) == [(D, False), (R, True), (RUN, False), (RUN, False), (D, False), (RUN, False),
                                 (R, False), (R, True), (R, True)]
    assert [s.first_line for s in stretches] == [2, 0, 4, 12, 14, 15, 19, 20, 0]
    assert not any(s.more for s in stretches)


def _runs(stretches):
    """(kind, path) of each stretch, the pieces of a long run laid end to end in one path."""
    out, pieces = [], []
    for s in stretches:
        pieces.append(s.path)
        if not s.more:
            shifted = []
            for p in pieces if pieces[0] is not None else []:
                shifted.append(p.shifted(shifted[-1].u_end if shifted else 0.0))
            out.append((s.kind, Path.concat(*shifted) if shifted else None))
            pieces = []
    return out


@pytest.mark.parametrize("window", [1, 2, 5])
def test_windowed_geometry_is_the_whole_geometry(build, window):
    """A corner blend depends only on its two moves: built a few rows at a time, each run's pieces
    laid end to end are the run built whole."""
    pieces = build(MIXED, window_rows=window)[1]
    assert any(s.more for s in pieces)
    whole, windowed = _runs(build(MIXED)[1]), _runs(pieces)
    assert [k for k, _ in windowed] == [k for k, _ in whole]
    for (_, a), (_, b) in zip(whole, windowed):
        assert (a is None) == (b is None)
        if a is not None:  # the same primitives, to round-off (the pieces' u is summed piece by piece)
            assert a.kind.tolist() == b.kind.tolist() and a.line.tolist() == b.line.tolist()
            mid = 0.5 * (a.u0[:-1] + a.u0[1:])
            np.testing.assert_allclose(b.u0 - a.u0, 0.0, rtol=0, atol=1e-12)
            np.testing.assert_allclose(np.hstack(b.evaluate(mid)), np.hstack(a.evaluate(mid)), rtol=0, atol=1e-9)
