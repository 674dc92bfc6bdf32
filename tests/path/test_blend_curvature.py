"""The blends' largest tip curvature by the compiled kernel (``path._kernel._blend_curvature``)
against its numpy reference (``blends.blend_curvature_numpy``): bit for bit, on random blends,
blends at rest (no speed: curvature 0) and NaN coefficients (NaN speeds: 0, as numpy's where gives)."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.path import blends
from orthoglide_cam.path._kernel import blend_curvature as kernel

pytestmark = pytest.mark.skipif(kernel is None, reason="numba not installed: only the reference")


def test_the_kernel_is_the_reference_bit_for_bit():
    rng = np.random.default_rng(5)
    coef = rng.normal(0.0, 1e-3, (5000, 6, 5)) * rng.uniform(0.01, 100.0, (5000, 1, 1))
    coef[:20] = 0.0
    coef[20:30, 1] = 0.0
    coef[30:35, 2, 1] = np.nan  # (NaN speeds everywhere, 0 x NaN at w = 0 too: curvature 0, as numpy's where)
    got, want = blends.blend_curvature(coef, "compiled"), blends.blend_curvature_numpy(coef)
    np.testing.assert_array_equal(got, want)
    assert (got[:20] == 0.0).all() and (got[30:35] == 0.0).all() and (got[40:] > 0).all()
    np.testing.assert_array_equal(blends.blend_curvature(coef, "numpy"), want)


def test_a_circle_like_blend_has_its_curvature():
    """A quarter circle of radius 2 m in x, y by its Hermite data (position, first and second
    derivative at both ends, parameter w in [0, 1] for an angle of pi/2): curvature 1/2 about."""
    r, th = 2.0, np.pi / 2
    P0, P1 = np.array([[r, 0, 0, 0, 0]]), np.array([[0, r, 0, 0, 0]])
    V0, V1 = np.array([[0, r * th, 0, 0, 0]]), np.array([[-r * th, 0, 0, 0, 0]])
    A0, A1 = np.array([[-r * th**2, 0, 0, 0, 0]]), np.array([[0, -r * th**2, 0, 0, 0]])
    k = blends.blend_curvature(blends.hermite(P0, V0, A0, P1, V1, A1))
    assert k[0] == pytest.approx(0.5, rel=0.02)


def test_the_derivatives_kernel_is_the_reference_bit_for_bit():
    """``blend_derivatives`` by its kernel (``path._kernel._blend_derivatives``, what the planner's
    grid probes) and by numpy, on random blends, NaN and infinite coefficients among them."""
    rng = np.random.default_rng(8)
    coef = rng.normal(0.0, 1e-3, (3000, 6, 5)) * rng.uniform(0.01, 100.0, (3000, 1, 1))
    coef[:5, 3, 2] = np.nan
    coef[5:8, 4, 0] = np.inf
    w = np.concatenate([blends.BLEND_PROBE, rng.uniform(0, 1, 5)])
    got = blends.blend_derivatives(coef, w, "compiled")
    with np.errstate(invalid="ignore"):  # (inf x 0)
        want = blends.blend_derivatives_numpy(coef, w)
        by_numpy = blends.blend_derivatives(coef, w, "numpy")
    for g, x in zip(got, want):
        assert g.shape == x.shape == (3000, w.size, 5)
        np.testing.assert_array_equal(g, x)
    assert np.isnan(got[0][:5]).any() and np.isinf(got[1][5:8]).any()
    for g, x in zip(by_numpy, want):
        np.testing.assert_array_equal(g, x)
