"""Time laws and their samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam.planning import GridLaw, QuinticLaw, sample_index
from orthoglide_cam.planning.laws import PlanningError, sample_times


def test_quintic_law_peaks_and_ends():
    law = QuinticLaw(length=0.3, tf=0.5)
    t = np.linspace(0, 0.5, 20001)
    u, ud, udd = law.sample(t)
    assert u[0] == 0 and u[-1] == pytest.approx(0.3) and ud[0] == 0 and ud[-1] == pytest.approx(0, abs=1e-12)
    assert ud.max() == pytest.approx(15 / 8 * 0.3 / 0.5, rel=1e-6)
    assert np.abs(udd).max() == pytest.approx(10 / math.sqrt(3) * 0.3 / 0.5**2, rel=1e-4)
    np.testing.assert_allclose(np.gradient(u, t), ud, atol=1e-6)


def test_grid_law_sampling_is_consistent():
    u = np.linspace(0, 1, 11)
    x = np.array([0, 1, 2, 3, 3, 3, 3, 2, 1, 0.5, 0.0])
    law = GridLaw(u, x)
    t = np.linspace(0, law.duration, 5001)
    uu, ud, udd = law.sample(t)
    assert uu[0] == 0 and uu[-1] == 1 and ud[-1] == 0
    np.testing.assert_allclose(ud[1:-1] ** 2, np.interp(uu[1:-1], u, x), rtol=1e-9, atol=1e-9)
    scaled = law.scaled(2.0)
    u2, ud2, udd2 = scaled.sample(2 * t)
    np.testing.assert_allclose(u2, uu, atol=1e-12)
    np.testing.assert_allclose(ud2, ud / 2, atol=1e-12)
    np.testing.assert_allclose(udd2, udd / 4, atol=1e-12)


def test_samples_fall_on_the_controller_clock():
    """A stretch's samples are the controller's ticks in [t0, t0 + duration): consecutive
    stretches share none and miss none, also where a boundary falls on a tick to round-off."""
    rate = 1500.0
    assert sample_index(2.0, rate) == 3000 and sample_index(2.0 - 1e-13, rate) == 3000
    assert sample_index(2.0 + 1e-6, rate) == 3001
    t0, cuts = 0.0, [0.1, 1 / 3, 2 / rate, 0.25]
    ticks = []
    for d in cuts:
        ticks.append(np.round((sample_times(t0, d, rate) + t0) * rate).astype(int))
        t0 += d
    assert np.array_equal(np.concatenate(ticks), np.arange(sample_index(t0, rate)))


def test_a_law_with_new_speeds_takes_over_the_times_of_the_intervals_it_keeps():
    """GridLaw.with_speeds (a repair's law on the same nodes) is GridLaw made whole, bit for bit."""
    rng = np.random.default_rng(5)
    u = np.cumsum(rng.uniform(1e-4, 2e-3, 500))
    x = rng.uniform(1e-4, 0.05, 500)
    x[0] = 0.0
    law = GridLaw(u, x)
    for _ in range(5):
        x = x.copy()
        a = int(rng.integers(0, 490))
        x[a:a + int(rng.integers(1, 10))] *= 0.9
        x[-1] = 0.0 if rng.uniform() < 0.5 else x[-1]
        new = law.with_speeds(u.copy(), x)
        whole = GridLaw(u, x)
        assert np.array_equal(new.t, whole.t) and new.duration == whole.duration
        for got, ref in zip(new.sample(np.linspace(0, whole.duration, 301)), whole.sample(np.linspace(0, whole.duration, 301))):
            np.testing.assert_array_equal(got, ref)
        law = new
    assert law.with_speeds(u, x).t is law.t  # nothing changed: the same times
    with pytest.raises(PlanningError):
        law.with_speeds(u, np.where(np.arange(u.size) % 2 == 0, 0.0, x))  # stands still inside


def test_a_law_with_new_speeds_takes_over_the_integral_of_u_up_to_the_first_change():
    """The filtered law's integral of its base (laws._grid_area) made from the law it repairs is
    the integral made whole, bit for bit."""
    from orthoglide_cam.planning.laws import FilteredLaw, _grid_area

    rng = np.random.default_rng(9)
    u = np.cumsum(rng.uniform(1e-4, 2e-3, 800))
    x = rng.uniform(1e-4, 0.05, 800)
    x[0] = x[-1] = 0.0
    law = GridLaw(u, x)
    FilteredLaw(law, 0.02)
    for first in (0, 1, 2, 300, 798, 799):
        x = x.copy()
        x[first:first + 5] *= 0.95
        new = law.with_speeds(u, x)
        got = FilteredLaw(new, 0.02).area
        whole = GridLaw(u, x)
        np.testing.assert_array_equal(got, _grid_area(whole))
        assert whole._like is None and new._like is None  # (nothing held once made)
        law = new


def test_the_integral_of_u_by_the_kernel_is_numpy_s_bit_for_bit():
    """laws._grid_area by the compiled kernel (``_check_kernel._grid_area``) and by numpy, whole
    and taken over from the law repaired, on laws with nodes of equal u and one or two nodes."""
    from orthoglide_cam.planning import _check_kernel
    from orthoglide_cam.planning.laws import _grid_area

    if _check_kernel.grid_area is None:
        pytest.skip("numba not installed: only the reference")
    rng = np.random.default_rng(10)
    u = np.cumsum(rng.uniform(1e-4, 2e-3, 800)) - 0.3
    x = rng.uniform(1e-4, 0.05, 800)
    x[0] = x[-1] = 0.0
    cases = [(u, x), (u[:2], np.array([0.0, 0.01])), (u[:1], x[:1])]
    for uu, xx in cases:
        a, b = GridLaw(uu, xx), GridLaw(uu, xx)
        np.testing.assert_array_equal(_grid_area(a, "compiled"), _grid_area(b, "numpy"))
    laws = {e: GridLaw(u, x) for e in ("compiled", "numpy")}
    for e, law in laws.items():
        _grid_area(law, e)
    for first in (0, 1, 2, 300, 798, 799):
        x = x.copy()
        x[first:first + 5] *= 0.95
        for e in laws:
            laws[e] = laws[e].with_speeds(u, x)
            _grid_area(laws[e], e)
        np.testing.assert_array_equal(laws["compiled"]._area, laws["numpy"]._area)


def test_the_sample_times_by_the_kernel_are_numpy_s_bit_for_bit():
    """laws.sample_times by the compiled kernel and by numpy: starts on and between samples,
    late in a long run, none and one sample."""
    from orthoglide_cam.planning import _check_kernel
    from orthoglide_cam.planning.laws import sample_times

    if _check_kernel.sample_times is None:
        pytest.skip("numba not installed: only the reference")
    for t0, d, rate in ((0.0, 3.0, 1500.0), (0.123, 7.5, 1500.0), (3600.0 + 1 / 3, 12.0, 1500.0),
                        (2.0 / 1500.0, 1e-9, 1500.0), (0.5, 0.0, 1000.0), (1e5 + 0.7, 40.0, 1500.0)):
        got, ref = sample_times(t0, d, rate, "compiled"), sample_times(t0, d, rate, "numpy")
        assert got.dtype == ref.dtype and got.shape == ref.shape
        np.testing.assert_array_equal(got.view(np.int64), ref.view(np.int64))
