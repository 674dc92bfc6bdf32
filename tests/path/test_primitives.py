"""Lines, arcs and blends along a path, and pieces of paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam.path import Path, PrimKind, use_compiled
from orthoglide_cam.path._kernel import blend_eval


def test_arcs_lie_on_their_circle_and_helix(main_run):
    text = "G21 G90 G17 G64\nG00 X-20 Y-20 Z-150\nG01 F2000\nG02 X-20 Y-20 Z-140 I10 J0 P2\nG02 X0 Y-20 I10 J0\nM30\n"
    p = main_run(text)[0].path
    arcs = np.flatnonzero(p.kind == PrimKind.ARC)
    assert arcs.size == 2
    i = arcs[0]
    u = np.linspace(p.u0[i], p.u0[i + 1], 500)
    X = p.evaluate(u, np.full(u.size, i))[0]
    np.testing.assert_allclose(np.hypot(X[:, 0] + 0.010, X[:, 1] + 0.020), 0.010, atol=1e-12)
    assert np.all(np.diff(X[:, 2]) > 0)  # the helix rises steadily


@pytest.mark.skipif(blend_eval is None, reason="numba not installed: only the reference")
def test_compiled_blends_equal_the_reference(main_run, wander):
    p = main_run(wander(40, seed=2, tilt_deg=20))[0].path
    u = np.sort(np.random.default_rng(0).uniform(0, p.u_end, 5000))
    for x, y in zip(p.evaluate(u, engine="compiled"), p.evaluate(u, engine="numpy")):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13 * np.abs(y).max())
    for x, y in zip(p.evaluate(u), p.evaluate(u, engine="compiled")):
        np.testing.assert_array_equal(x, y)  # "auto" is the compiled one where numba is installed


def test_engines_are_named():
    assert not use_compiled("numpy", blend_eval)
    assert use_compiled("auto", blend_eval) == (blend_eval is not None)
    with pytest.raises(ValueError, match="unknown engine"):
        use_compiled("fast", blend_eval)
    with pytest.raises(RuntimeError, match="needs numba"):
        use_compiled("compiled", None)


def test_pieces_of_a_path_evaluate_like_the_path(main_run, wander):
    p = main_run(wander(50, seed=9))[0].path
    k = len(p) // 3
    a, b = p.take(0, k), p.take(k, len(p))
    assert a.u_end == b.u0[0] and math.isclose(a.length + b.length, p.length, rel_tol=1e-12)
    assert a.blends.shape[0] + b.blends.shape[0] == p.blends.shape[0]  # only what they use
    joined = Path.concat(a, b)
    moved = b.shifted(1.0)
    assert moved.u0[0] == 1.0 and np.allclose(moved.u0 - 1.0, b.u0 - b.u0[0], rtol=0, atol=1e-12)
    u = np.linspace(0, p.u_end, 777)
    for x, y in zip(joined.evaluate(u), p.evaluate(u)):
        np.testing.assert_array_equal(x, y)
