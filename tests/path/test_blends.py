"""Corner blends: G2 joins, the path tolerance, the feed through the corner."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.path import PrimKind, tip_curvature
from orthoglide_cam.path.blends import BLEND_PROBE, blend_derivatives
from orthoglide_cam.path.primitives import blend_eval_numpy


def test_blends_join_their_neighbours_to_the_second_derivative(main_run, wander):
    st, _ = main_run(wander(60, seed=5, tilt_deg=20))
    p = st.path
    assert (p.kind == PrimKind.BLEND).sum() > 40
    b = p.u0[1:-1]  # every boundary between two primitives, from both sides
    left = p.evaluate(b, np.arange(len(p) - 1))
    right = p.evaluate(b, np.arange(1, len(p)))
    # round-off: blend coefficients are built from absolute poses (0.1 m), over blends of 0.1 mm
    every = p.evaluate(np.linspace(0, p.u_end, 20001))
    for k, (l, r) in enumerate(zip(left, right)):
        scale = np.abs(every[k]).max()
        np.testing.assert_allclose(l, r, rtol=0, atol=1e-9 * scale, err_msg=f"derivative {k}")
    assert np.abs(every[2]).max() > 100  # (the blends do curve: 1/m)


def test_blends_stay_within_the_tolerance_and_take_the_corner_at_feed(machine, main_run, wander):
    tol = 2e-5
    st, prog = main_run(wander(60, seed=5, tilt_deg=20), tolerance_m=tol)
    p = st.path
    blends = np.flatnonzero(p.kind == PrimKind.BLEND)
    # the programmed corners are the ends of the moves; each blend's point nearest to its corner
    # is within the tolerance
    corners = prog.end[:, :3]
    for i in blends[:30]:
        u = np.linspace(p.u0[i], p.u0[i + 1], 201)
        X = p.evaluate(u, np.full(u.size, i))[0][:, :3]
        d = np.linalg.norm(X[:, None, :] - corners[None, :, :], axis=2).min()
        assert d <= tol * (1 + 1e-6)
    # at the programmed feed, a blend that is not slowed keeps the tip's normal acceleration
    # v^2 kappa within the machine's
    v = 3000 / 60e3
    for i in blends:
        if p.slowed[i]:
            continue
        u = np.linspace(p.u0[i], p.u0[i + 1], 101)
        _, D1, D2 = p.evaluate(u, np.full(u.size, i))
        assert (v**2 * tip_curvature(D1, D2)).max() <= machine.accel_max_m_s2 * 1.01


def test_blend_derivatives_are_the_blends_derivatives(main_run, wander):
    """The probe derivatives (in w) are the evaluated ones (in s = w * length) times the length."""
    p = main_run(wander(20, seed=1, tilt_deg=20))[0].path
    coef, length = p.blends, p.blend_len
    dX, ddX = blend_derivatives(coef, BLEND_PROBE)
    rows = np.repeat(np.arange(length.size), BLEND_PROBE.size)
    _, D1, D2 = blend_eval_numpy(coef[rows], length[rows], np.tile(BLEND_PROBE, length.size) * length[rows])
    scale = np.abs(dX).max()
    np.testing.assert_allclose(dX.reshape(-1, 5), D1 * length[rows, None], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(ddX.reshape(-1, 5), D2 * length[rows, None] ** 2, rtol=0,
                               atol=1e-12 * np.abs(ddX).max())
