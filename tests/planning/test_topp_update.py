"""The passes after a repair, made again only where the repair changed the rows
(``topp(..., state=Passes())``, ``_kernel.passes_update``): the law of the passes from scratch, bit
for bit, and so the numpy reference's to round-off."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orthoglide_cam.planning import _kernel
from orthoglide_cam.planning.topp import Passes, topp

needs_numba = pytest.mark.skipif(_kernel.passes is None, reason="numba not installed: only the reference engine")


def repairs(n: int, rounds: int, seed: int):
    """Scales as repairs make them: each round a few runs of intervals tightened a little more
    (and, some rounds, an interval at either end of the grid)."""
    rng = np.random.default_rng(seed)
    scale = np.ones(n)
    for r in range(rounds):
        for _ in range(int(rng.integers(1, 6))):
            a = int(rng.integers(0, n))
            scale[a:a + int(rng.integers(1, 30))] *= float(rng.uniform(0.85, 0.999))
        if r % 3 == 2:
            scale[0 if r % 2 else n - 1] *= 0.97
        yield scale.copy()


@needs_numba
@pytest.mark.parametrize("window", [False, True])
@pytest.mark.parametrize("x_start", [0.0, 0.0004])
def test_updated_passes_are_the_passes_made_whole(prob, window, x_start):
    n = prob.du.size
    for seed in range(3):
        st = Passes()
        first = topp(prob, x_start, scale=None, engine="compiled", window=window, state=st)
        ref = topp(prob, x_start, engine="compiled", window=window)
        for a, b in zip(first if window else (first,), ref if window else (ref,)):
            np.testing.assert_array_equal(a, b)
        for scale in repairs(n, 8, seed):
            got = topp(prob, x_start, scale=scale, engine="compiled", window=window, state=st)
            whole = topp(prob, x_start, scale=scale, engine="compiled", window=window)
            numpy = topp(prob, x_start, scale=scale, engine="numpy", window=window)
            if window:
                (got, same), (whole, same_whole), (numpy, same_numpy) = got, whole, numpy
                assert same == same_whole == same_numpy
            np.testing.assert_array_equal(got, whole)  # bit for bit
            np.testing.assert_allclose(got, numpy, rtol=1e-10, atol=1e-15)
        assert st.updates == 8  # (each made by update, not again from scratch)


@needs_numba
def test_passes_of_another_problem_or_kind_are_made_whole(prob):
    st = Passes()
    scale = next(repairs(prob.du.size, 1, 7))
    topp(prob, 0.0, 0.0, scale=scale, engine="compiled", state=st)
    got = topp(prob, 0.0, scale=scale, engine="compiled", window=True, state=st)  # another kind
    np.testing.assert_array_equal(got[0], topp(prob, 0.0, scale=scale, engine="compiled", window=True)[0])
    other = dataclasses.replace(prob, xmax=prob.xmax.copy())  # another problem
    got = topp(other, 0.0, 0.0003, scale=scale, engine="compiled", state=st)
    np.testing.assert_array_equal(got, topp(other, 0.0, 0.0003, scale=scale, engine="compiled"))
    assert st.updates == 0
    got = topp(other, 0.0, 0.0003, scale=scale, engine="compiled", state=st)  # the same: kept as it is
    np.testing.assert_array_equal(got, topp(other, 0.0, 0.0003, scale=scale, engine="compiled"))
    got[:] = -1.0  # a copy: the state's own law is untouched
    np.testing.assert_array_equal(st.x, topp(other, 0.0, 0.0003, scale=scale, engine="compiled"))


def test_the_numpy_engine_keeps_nothing(prob):
    st = Passes()
    x = topp(prob, engine="numpy", state=st)
    assert st.prob is None
    np.testing.assert_array_equal(x, topp(prob, engine="numpy"))


@needs_numba
@pytest.mark.parametrize("window", [False, True])
def test_new_end_or_start_speeds_are_updated_too(prob, window):
    """A held segment planned again to end lower, a window from a lower start: the state's
    passes updated (not made from scratch), the passes made whole, bit for bit."""
    st = Passes()
    scales = list(repairs(prob.du.size, 4, 11))
    topp(prob, 0.0004, 0.0003, scale=scales[0], engine="compiled", window=window, state=st)
    for scale, x_start, x_end in zip(scales[1:], (0.0004, 0.0002, 0.0002), (0.0001, 0.0001, 0.0)):
        for s in (scales[0], scale):  # the ends alone, then with the scale
            got = topp(prob, x_start, x_end, scale=s, engine="compiled", window=window, state=st)
            whole = topp(prob, x_start, x_end, scale=s, engine="compiled", window=window)
            for a, b in zip(got if window else (got,), whole if window else (whole,)):
                np.testing.assert_array_equal(a, b)
    assert st.updates == (5 if window else 6)  # (a window ignores its end speed: one kept as it was)


@needs_numba
@pytest.mark.parametrize("window", [False, True])
def test_the_kept_controllable_speed_at_the_start_is_the_fastest_start(prob, window):
    """RunPlanner takes the speed a window can start at, after a repair, from the state's K0[0]:
    the first speed of the passes from an unbounded start."""
    st = Passes()
    for scale in repairs(prob.du.size, 3, 5):
        topp(prob, 0.0002, scale=scale, engine="compiled", window=window, state=st)
        fastest = topp(prob, np.inf, scale=scale, engine="compiled", window=window)
        assert float(st.K0[0]) == float((fastest[0] if window else fastest)[0])


@needs_numba
def test_a_repair_of_most_intervals_makes_the_passes_again(prob):
    st = Passes()
    topp(prob, scale=None, engine="compiled", state=st)
    scale = np.full(prob.du.size, 0.97)  # (a uniform tightening)
    got = topp(prob, scale=scale, engine="compiled", state=st)
    np.testing.assert_array_equal(got, topp(prob, scale=scale, engine="compiled"))
    assert st.updates == 0 and np.array_equal(st.scale, scale)


@needs_numba
def test_the_scaled_problem_by_the_kernel_is_the_reference_bit_for_bit(prob):
    """A repair's rows and node bounds (``topp.scaled_problem``) by ``_kernel._scaled`` and by
    numpy: the same values, for scales as repairs make them, none, and an interval at 0."""
    from orthoglide_cam.planning.topp import scaled_problem

    n = prob.du.size
    scales = [np.ones(n)] + [s.copy() for s in repairs(n, 12, 7)]
    scales[-1][n // 2] = 0.0
    for scale in scales:
        got, ref = scaled_problem(prob, scale, engine="compiled"), scaled_problem(prob, scale, engine="numpy")
        for a, b in zip(got, ref):
            np.testing.assert_array_equal(a, b)
