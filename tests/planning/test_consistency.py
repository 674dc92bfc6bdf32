"""The planner checks the sampling consistency (issue 16, point 4) at every sample, as it checks
the jerk: a short blend crossed between two samples leaves the accelerations at both samples
smooth, and their change within the jerk limit, yet the change of the speeds between them is an
acceleration pulse that the table's q-ddot column never shows. ``Ratio.CONSISTENCY`` catches it,
and the repair slows the law there."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.limits import RESIDUAL_SHARE, Ratio
from orthoglide_cam.machine import default_machine
from orthoglide_cam.path import blends
from orthoglide_cam.planning import shares

from ..programs import convert_text
from ..run.test_jerk import independent

M = default_machine()


def tiny_corner(feed_mm_min: float, angle_deg: float) -> str:
    """A blended run whose corner follows a 0.004 mm move: with blends of equal reach on both
    sides its blend is 0.008 mm long, crossed in less than a sample period at the feed."""
    dx = 5.0 * np.tan(np.radians(angle_deg))
    return (f"G21 G90 G94 G64 P0.1\nG01 X0 Y0 Z-150 F{feed_mm_min:g}\nG01 Y5\nG01 Y5.004\n"
            f"G01 X{dx:.4f} Y10.004\nG01 Y20\nM30\n")


#: A random polyline of moves from 0.4 um to 2 mm at F1500.
POLYLINE = """G21 G90 G94 G64 P0.1
G01 X0 Y0 Z-150 F1500
G01 X0.02734 Y-0.00057
G01 X0.09286 Y-0.00669
G01 X0.11018 Y-0.01818
G01 X0.12849 Y-0.06407
G01 X0.26428 Y-0.24945
G01 X0.82418 Y-0.45166
G01 X0.82569 Y-0.45156
G01 X0.84350 Y-0.46392
G01 X0.88981 Y-0.60343
G01 X0.89021 Y-0.60455
G01 X1.78560 Y-2.50392
G01 X1.88278 Y-2.64937
M30
"""


def worst_residual(T) -> float:
    return max(res for _, res, _ in independent(T, M, M.rate_hz).values())


@pytest.fixture(params=["unequal", "equal"])
def reaches(request, monkeypatch):
    """The builder's blends as they are, and with equal reaches on both sides of each corner
    (``REACH_RATIO`` 1: a corner after a very short move gets a blend a few microns long)."""
    if request.param == "equal":
        monkeypatch.setattr(blends, "REACH_RATIO", 1.0)
    return request.param


@pytest.mark.parametrize("text", [tiny_corner(1500.0, 12.0), tiny_corner(3000.0, 12.0), POLYLINE],
                         ids=["corner-F1500", "corner-F3000", "polyline"])
def test_a_blend_between_two_samples_is_slowed_until_the_table_is_consistent(text, reaches):
    res, T = convert_text(text)
    assert res.summary.feasible
    assert worst_residual(T) <= RESIDUAL_SHARE
    for name, (jerk, _, over) in independent(T, M, M.rate_hz).items():
        assert jerk <= 1.0 + 1e-9 and over == 0.0, name


def test_without_the_consistency_check_the_pulse_hides_between_samples(monkeypatch):
    """The measure can fail: without the consistency share (the jerk shares alone), with blends
    of equal reach, the polyline's table changes its speeds by far more than its accelerations
    account for."""
    monkeypatch.setattr(blends, "REACH_RATIO", 1.0)
    monkeypatch.setattr(shares, "RESIDUAL_SHARE", np.inf)  # (every consistency share 0)
    _, T = convert_text(POLYLINE)
    assert worst_residual(T) > 3 * RESIDUAL_SHARE


def test_the_share_is_the_residual_over_the_rule():
    """A pulse of speed between two samples at constant acceleration: the share at the sample
    after it is the pulse over (the acceleration limit x dt) over RESIDUAL_SHARE, the others 0."""
    from orthoglide_cam.limits import Limits

    lim = Limits.from_machine(M, 1.0, 1.0, True)
    dt = 1.0 / M.rate_hz
    n = 8
    t = np.arange(1, n + 1) * dt
    acc, qacc = np.array([0.5, -0.2, 0.1, 0.3, 0.0]), np.array([0.0, 0.1, 0.4, -0.3, 0.2])
    V, Acc = np.outer(t, acc), np.tile(acc, (n, 1))
    qd, qdd = np.outer(t, qacc), np.tile(qacc, (n, 1))
    V[5:, 0] += 1e-4  # the tip's x speed jumps between samples 4 and 5
    qd[5:, 2] += 3e-4  # and so does rho1's
    before = (None, np.zeros((1, 5)), acc[None, :])
    share = shares.consistency_row(V, Acc, qd, qdd, before, np.zeros((1, 5)), qacc[None, :], np.full(n, 0.5 * dt), lim,
                                   M.rate_hz)
    want = max(1e-4 / (lim.tip_accel * dt), 3e-4 / (lim.joint_accel[2] * dt)) / RESIDUAL_SHARE
    assert share[5] == pytest.approx(want, rel=1e-9)
    np.testing.assert_allclose(np.delete(share, 5), 0.0, atol=1e-9)
    assert Ratio.CONSISTENCY.value == "sampling consistency"


@pytest.mark.skipif(shares.ratios_kernel is None, reason="numba not installed: only the reference")
@pytest.mark.parametrize("joints", [True, False])
def test_the_ratios_kernel_gives_the_reference_bit_for_bit(joints):
    """The consistency row of ``_check_kernel._ratios`` against ``shares._consistency_numpy``:
    random rates and accelerations of every size, a first span from rest, NaN and infinite
    values (the other rows: tests/planning/test_check_kernel.py)."""
    from orthoglide_cam.limits import Limits

    rng = np.random.default_rng(16)
    lim = Limits.from_machine(M, 1.0, 1.0, True)
    n = 997
    V, A = rng.normal(0, 0.3, (n, 5)) * 10.0 ** rng.integers(-6, 2, (n, 1)), rng.normal(0, 3.0, (n, 5))
    qd, qdd = rng.normal(0, 0.2, (n, 5)), rng.normal(0, 4.0, (n, 5))
    V[7, 2], A[11, 4], qd[13, 1], qdd[17, 3], V[19, 0] = np.nan, np.nan, np.nan, np.inf, -np.inf
    before = (None, rng.normal(0, 0.3, (1, 5)), rng.normal(0, 3.0, (1, 5)))
    qd0, qdd0 = rng.normal(0, 0.2, (1, 5)), rng.normal(0, 4.0, (1, 5))
    span = np.full(n, 1.0 / M.rate_hz)
    span[0] = 0.3 / M.rate_hz
    factors = shares.consistency_factors(lim, M.rate_hz)
    args = (qd, qdd, before, qd0, qdd0) if joints else (None, None, before, None, None)
    ref = shares._consistency_numpy(V, A, *args, 0.5 * span, *factors)
    q, qq = (qd, qdd) if joints else (shares._NONE, shares._NONE)
    out, got = np.empty((10 if joints else 7, n)), np.empty(n)
    one = np.ones(5)
    shares.ratios_kernel(V, A, q, qq, np.ones(1), np.ones(1), np.zeros(n, np.int64), 1.0, 1.0, 1.0, 1.0, 1.0, one, one,
                         before[2][0], qdd0[0] if joints else np.zeros(5), span, 1.0, 1.0, one, before[1][0],
                         qd0[0] if joints else np.zeros(5), *factors, out, got)
    np.testing.assert_array_equal(got, ref)
    assert np.isnan(ref).any() and np.isfinite(ref).sum() > n // 2
