"""The kept passes of a window's head (``topp.head_passes``: a committed segment planned again
alone, ``windows.RunPlanner``) taken from the window's: the passes of the head made from scratch,
bit for bit, and so are the updates after its repairs."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.planning import _kernel
from orthoglide_cam.planning.grid import slice_problem
from orthoglide_cam.planning.topp import Passes, head_passes, topp

needs_numba = pytest.mark.skipif(_kernel.passes is None, reason="numba not installed: only the reference engine")
KEPT = ("C", "xmax_in", "xmax", "K0", "x")


def _window(prob, x_start, seed):
    """A window's kept passes after a few repairs (runs of intervals tightened), and its scale."""
    rng = np.random.default_rng(seed)
    n = prob.du.size
    st, scale = Passes(), np.ones(n)
    topp(prob, x_start, engine="compiled", window=True, state=st)
    for _ in range(4):
        a = int(rng.integers(0, n))
        scale[a:a + int(rng.integers(1, 40))] *= float(rng.uniform(0.8, 0.99))
        topp(prob, x_start, scale=scale, engine="compiled", window=True, state=st)
    return st, scale


@needs_numba
@pytest.mark.parametrize("x_start", [0.0, 0.0004])
def test_a_heads_passes_are_its_passes_from_scratch(prob, x_start):
    n = prob.du.size
    for seed in range(3):
        st, scale = _window(prob, x_start, seed)
        for k in (1, n // 3, n // 2, n - 1):
            head = slice_problem(prob, 0, k)
            got = head_passes(st, head, x_start, scale[:k])
            assert got is not None and got.prob is head and not got.window
            ref = Passes()  # (the head's passes from scratch, to the same end speed)
            x = topp(head, x_start, got.x_end, scale=scale[:k].copy(), engine="compiled", state=ref)
            assert ref.updates == 0 and np.array_equal(x, got.x)
            for f in KEPT:
                assert np.array_equal(getattr(got, f), getattr(ref, f)), f
            # the head repaired (its end tightened) and planned to lower end speeds: updated, the same
            s = scale[:k].copy()
            for x_end in (0.5 * got.x_end, 0.0):
                s[max(k - 5, 0):] *= 0.97
                a = topp(head, x_start, x_end, scale=s, engine="compiled", state=got)
                b = topp(head, x_start, x_end, scale=s, engine="compiled")
                assert np.array_equal(a, b)
            assert got.updates == (2 if 5 <= k // 4 else 0)  # (more changed: from scratch, see topp)


@needs_numba
def test_no_head_passes_from_other_passes(prob):
    """Not the window's start speed, nor its scale, nor a window: none (the head made from scratch)."""
    st, scale = _window(prob, 0.0004, 0)
    k = prob.du.size // 2
    head = slice_problem(prob, 0, k)
    assert head_passes(st, head, 0.0004, scale[:k]) is not None
    assert head_passes(st, head, 0.0003, scale[:k]) is None
    other = scale[:k].copy()
    other[3] *= 0.9
    assert head_passes(st, head, 0.0004, other) is None
    plain = Passes()
    topp(prob, 0.0004, scale=scale, engine="compiled", state=plain)
    assert head_passes(plain, head, 0.0004, scale[:k]) is None
    assert head_passes(Passes(), head, 0.0004, scale[:k]) is None
