"""The planner's sample checks by the compiled kernels (``planning._check_kernel.ratios``, the
path's and the kinematics' kernels) against the numpy references: bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.limits import Ratio
from orthoglide_cam.planning import check_samples, plan_stretch
from orthoglide_cam.planning._check_kernel import ratios
from orthoglide_cam.planning.checks import sample_block, sample_motion, sample_ratios, sample_ratios_numpy
from orthoglide_cam.planning.laws import PlannedStretch, sample_stretch, sample_times

pytestmark = pytest.mark.skipif(ratios is None, reason="numba not installed: only the reference")


@pytest.fixture(scope="module")
def planned(machine, lim, run_stretch):
    st = run_stretch(60, tilt_deg=25)
    ps = plan_stretch(st, planner="optimal", lim=lim, rate_hz=1500.0, t0=0.123, leg_length_m=machine.leg_length_m)
    return ps, Kinematics(machine.leg_length_m, st.tool_length_m)


def test_the_sampled_motion_is_the_reference_bit_for_bit(planned):
    ps, kin = planned
    t = sample_times(0.123, ps.duration, 1500.0)
    for x, y in zip(sample_motion(ps, t, "compiled"), sample_stretch(ps, t)):
        np.testing.assert_array_equal(x, y)
    got, ref = sample_block(ps, t, kin, engine="compiled"), sample_block(ps, t, kin, engine="numpy")
    for f in ("q", "qdot", "qddot", "wrist_centre"):
        np.testing.assert_array_equal(getattr(got[-1], f), getattr(ref[-1], f))


@pytest.mark.parametrize("joints", [True, False])
def test_the_ratios_are_the_reference_bit_for_bit(planned, lim, joints):
    ps, kin = planned
    t = sample_times(0.123, ps.duration, 1500.0)
    got, ref = sample_ratios(ps, t, kin, lim, joints, engine="compiled"), sample_ratios_numpy(ps, t, kin, lim, joints)
    assert list(got) == list(ref) and (Ratio.JOINT_ACCEL in got) == joints
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k.value)
    # and on random motions, the limits scaled (a feed of zero: numpy's inf and NaN, no error)
    rng = np.random.default_rng(3)
    n = 5000
    V, A, qd, qdd = (rng.normal(0, s, (n, 5)) for s in (0.1, 3.0, 0.2, 4.0))
    V[:10] = 0.0
    feed_tip, feed_ang = rng.uniform(0.01, 0.1, 7), np.array([np.inf, 0.0, 1.0, 2.0, 0.5, np.inf, 3.0])
    idx = rng.integers(0, 7, n)
    lim2 = dataclasses.replace(lim, speed_scale=0.7)
    out = np.empty((7, n))
    ratios(V, A, qd, qdd, feed_tip, feed_ang, idx, 0.7, lim2.tip_speed, 1 / lim2.tip_accel, 1 / lim2.ang_speed,
           1 / lim2.ang_accel, 1 / lim2.joint_speed, 1 / lim2.joint_accel, np.zeros(5), np.zeros(5), np.zeros(0), 0.0,
           0.0, np.zeros(5), np.zeros(5), np.zeros(5), 0.0, 0.0, np.zeros(5), 0.0, out, np.zeros(0))
    norm = (lambda a: np.sqrt(np.einsum("ij,ij->i", a, a)))
    with np.errstate(divide="ignore", invalid="ignore"):
        want = [norm(V[:, :3]) / np.minimum(feed_tip[idx] * 0.7, lim2.tip_speed),
                norm(A[:, :3]) * (1 / lim2.tip_accel), norm(V[:, 3:]) / (feed_ang[idx] * 0.7),
                np.abs(V[:, 3:]).max(axis=1) * (1 / lim2.ang_speed), np.abs(A[:, 3:]).max(axis=1) * (1 / lim2.ang_accel),
                (np.abs(qd) * (1 / lim2.joint_speed)).max(axis=1), (np.abs(qdd) * (1 / lim2.joint_accel)).max(axis=1)]
    for k, w in enumerate(want):
        np.testing.assert_array_equal(out[k], w)
    assert np.isnan(out[2][(idx == 1) & (V[:, 3] == 0)]).all() and np.isinf(out[2][(idx == 1) & (V[:, 3] != 0)]).all()


def test_the_check_is_the_reference_check(planned, lim):
    ps, kin = planned
    tight = dataclasses.replace(lim, joint_accel=0.8 * lim.joint_accel)  # samples over a limit
    for limits in (lim, tight):
        got = check_samples(ps, 0.123, 1500.0, kin, limits, engine="compiled")
        ref = check_samples(ps, 0.123, 1500.0, kin, limits, engine="numpy")
        assert got.peak == ref.peak
        np.testing.assert_array_equal(got.bad_t, ref.bad_t)
        np.testing.assert_array_equal(got.bad_worst, ref.bad_worst)
    assert ref.bad_t.size > 0


def test_the_grid_law_kernel_samples_and_locates_as_the_references(planned):
    from orthoglide_cam.planning._check_kernel import grid_law
    from orthoglide_cam.planning.laws import GridLaw

    ps, _ = planned
    law, path = ps.law, ps.stretch.path
    assert isinstance(law, GridLaw)
    rng = np.random.default_rng(8)
    for k in (1.0, 1.37):
        lw = law.scaled(k) if k != 1.0 else law
        t = np.concatenate([sample_times(0.0, lw.duration, 1500.0), rng.uniform(-0.01, lw.duration * 1.01, 3000),
                            lw.t * lw.k, [lw.duration, lw.duration + 1.0]])
        n = t.size
        u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
        grid_law(lw.t, lw.u, lw.x, float(lw.k), float(lw.k**2), t, path.u0, u, ud, udd, idx)
        for x, y in zip((u, ud, udd), lw.sample(t)):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(idx, path.locate(u))


@pytest.fixture(scope="module")
def filtered(machine, jerk_lim, run_stretch):
    """A jerk-limited run planned whole, and its law cut into three segments planned window by
    window (each filtered across the joins: a history)."""
    from orthoglide_cam.planning.laws import FilteredLaw, GridLaw

    st = run_stretch(60, tilt_deg=25)
    ps = plan_stretch(st, planner="optimal", lim=jerk_lim, rate_hz=1500.0, t0=0.0, leg_length_m=machine.leg_length_m)
    assert isinstance(ps.law, FilteredLaw)
    base = ps.law.base
    cuts = [0, base.u.size // 3, 2 * base.u.size // 3, base.u.size - 1]
    segments, history = [], []
    for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        law = FilteredLaw(GridLaw(base.u[a:b + 1], base.x[a:b + 1]), ps.law.tf, history=list(history),
                          tail=i == len(cuts) - 2)
        segments.append(law)
        history.append(law)
    return ps, segments, Kinematics(machine.leg_length_m, st.tool_length_m)


def test_the_filtered_law_kernel_samples_and_locates_as_the_reference(filtered):
    """Whole, time-scaled, and as segments with a history (their first tf by the reference, the
    rest by the kernel), at the controller's instants, at random times and at the nodes."""
    from orthoglide_cam.planning._check_kernel import filtered_law

    ps, segments, _ = filtered
    path = ps.stretch.path
    rng = np.random.default_rng(11)
    for law in (ps.law, ps.law.scaled(1.37), *segments):
        b = law.base
        t = np.concatenate([sample_times(0.0, law.duration, 1500.0), rng.uniform(-0.01, law.duration * 1.01, 3000),
                            b.t * b.k, b.t * b.k + law.tf, [law.duration, law.duration + 1.0]])
        late = ~((t - law.tf) < 0.0)
        tl = np.ascontiguousarray(t[late])
        n = tl.size
        u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
        filtered_law(b.t, b.u, b.x, law.area, float(b.k), float(law.tf), law.u_lowest, np.nan, tl, path.u0, u, ud, udd,
                     idx)
        for x, y in zip((u, ud, udd), law.sample(tl)):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(idx, path.locate(u))
        if not law._chain:  # without history, also before tf (and before 0): the rest before the base
            n = t.size
            u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
            filtered_law(b.t, b.u, b.x, law.area, float(b.k), float(law.tf), law.u_lowest, law._rest_u, t, path.u0,
                         u, ud, udd, idx)
            for x, y in zip((u, ud, udd), law.sample(t)):
                np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(idx, path.locate(u))
        seg = PlannedStretch(ps.stretch, law, law.duration)  # through sample_motion: both parts, in order
        for x, y in zip(sample_motion(seg, t, "compiled"), sample_stretch(seg, t)):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("joints", [True, False])
def test_the_jerk_shares_are_the_reference_bit_for_bit(filtered, jerk_lim, joints):
    """The jerk rows of the compiled check (kernel ``_jerk``) are numpy's, whole and in blocks that
    start inside the stretch (the sample before at its own time), rest at either end included."""
    ps, segments, kin = filtered
    for law in (ps.law, *segments):
        seg = PlannedStretch(ps.stretch, law, law.duration)
        t = sample_times(0.0, law.duration, 1500.0)
        for a, b in ((0, t.size), (0, 700), (700, t.size)):
            tb = None if a == 0 else float(t[a - 1])
            got = sample_ratios(seg, t[a:b], kin, jerk_lim, joints, engine="compiled", rate_hz=1500.0, t_before=tb)
            ref = sample_ratios_numpy(seg, t[a:b], kin, jerk_lim, joints, rate_hz=1500.0, t_before=tb)
            assert list(got) == list(ref) and (Ratio.JOINT_JERK in got) == joints and Ratio.TIP_JERK in got
            for k in ref:
                np.testing.assert_array_equal(got[k], ref[k], err_msg=k.value)
        whole = sample_ratios(seg, t, kin, jerk_lim, joints, engine="compiled", rate_hz=1500.0)
        parts = [sample_ratios(seg, t[:700], kin, jerk_lim, joints, engine="compiled", rate_hz=1500.0),
                 sample_ratios(seg, t[700:], kin, jerk_lim, joints, engine="compiled", rate_hz=1500.0,
                               t_before=float(t[699]))]
        for k in whole:  # in blocks as whole
            np.testing.assert_array_equal(whole[k], np.concatenate([p[k] for p in parts]), err_msg=k.value)


@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("limits", ["distinct", "grouped", "legs first", "unlimited"])
def test_the_jerk_rows_of_the_ratios_kernel_are_the_reference_bit_for_bit(uniform, limits, jerk_lim):
    """The jerk rows of the kernel ``_ratios`` (one division per group of joints with the same
    limit: the machine's two angles and three legs, written out; other groups, every limit its
    own, a joint without a limit, inverse 0: the general case) against ``checks._jerk_rows``'s
    numpy operations, with changes of every size, none, and NaN; its other rows as without the
    jerks."""
    jj = jerk_lim.joint_jerk  # (the groups written out are the machine's: theta1, theta2; rho1 to rho3)
    assert jj[0] == jj[1] != jj[2] and jj[2] == jj[3] == jj[4]
    rng = np.random.default_rng(16)
    n = 1000
    A, qdd = rng.normal(0, 3.0, (n, 5)), rng.normal(0, 4.0, (n, 5))
    A *= 10.0 ** rng.integers(-6, 6, (n, 5))
    qdd *= 10.0 ** rng.integers(-6, 6, (n, 5))
    A[100:110] = A[99]  # (no change: zeros)
    qdd[200:205, 2:] = qdd[199, 2:]
    A[300, 3], A[350, 1], qdd[301, 4], qdd[400, 0] = np.nan, np.nan, np.nan, np.nan
    V, qd = rng.normal(0, 0.1, (n, 5)), rng.normal(0, 0.2, (n, 5))
    feed, idx = rng.uniform(0.01, 0.1, 3), rng.integers(0, 3, n)
    a0, q0 = rng.normal(0, 3.0, 5), rng.normal(0, 4.0, 5)
    span = np.full(n, 1 / 1500.0) if uniform else rng.uniform(1e-4, 1e-3, n)
    span[0] = 2e-4
    inv_tip, inv_ang = 1 / 50.0, 1 / 900.0
    inv_joint = {"distinct": 1 / rng.uniform(10.0, 100.0, 5), "grouped": 1 / np.array([13500.0, 13500.0, 650.0, 650.0, 650.0]),
                 "legs first": 1 / np.array([650.0, 650.0, 650.0, 13500.0, 13500.0]),
                 "unlimited": np.array([1 / 13500.0, 0.0, 1 / 650.0, 0.0, 1 / 650.0])}[limits]
    dA = (A - np.concatenate([a0[None], A[:-1]])) / span[:, None]
    dq = (qdd - np.concatenate([q0[None], qdd[:-1]])) / span[:, None]
    want = [np.sqrt(np.einsum("ij,ij->i", dA[:, :3], dA[:, :3])) * inv_tip,
            np.abs(dA[:, 3:]).max(axis=1) * inv_ang, (np.abs(dq) * inv_joint).max(axis=1)]
    for joints in (True, False):
        k = 7 if joints else 5
        q, qq = (qd, qdd) if joints else (np.zeros((0, 5)), np.zeros((0, 5)))
        args = (V, A, q, qq, feed, feed, idx, 1.0, 0.05, 1 / 10.0, 1 / 3.0, 1 / 270.0, np.full(5, 0.5), np.full(5, 0.1))
        out, alone = np.empty((k + (3 if joints else 2), n)), np.empty((k, n))
        ratios(*args, a0, q0 if joints else np.zeros(5), span, inv_tip, inv_ang, inv_joint, np.zeros(5), np.zeros(5), 0.0, 0.0, np.zeros(5), 0.0, out, np.zeros(0))
        ratios(*args, np.zeros(5), np.zeros(5), np.zeros(0), 0.0, 0.0, np.zeros(5), np.zeros(5), np.zeros(5), 0.0, 0.0, np.zeros(5), 0.0, alone, np.zeros(0))
        np.testing.assert_array_equal(out[:k], alone)
        for r in range(out.shape[0] - k):
            np.testing.assert_array_equal(out[k + r], want[r])
            assert np.isnan(out[k + r]).any()


def test_the_repair_factors_by_the_kernels_are_the_reference_bit_for_bit(filtered, planned, lim, jerk_lim):
    """``planner.repair_factors`` (the base law's u and interval by ``_grid_law``, the factors by
    ``_repair_fill``) against its numpy, for a filtered law, its segments with a history, a grid
    law and one time-scaled, on the samples over limits lowered to a half, a fifth and a tenth."""
    from orthoglide_cam.planning.planner import repair_factors

    ps, segments, kin = filtered
    grid_ps, grid_kin = planned
    cases = [(ps, kin, jerk_lim), (grid_ps, grid_kin, lim)]
    cases += [(dataclasses.replace(ps, law=seg, duration=seg.duration), kin, jerk_lim) for seg in segments]
    scaled = dataclasses.replace(grid_ps, law=grid_ps.law.scaled(1.3), duration=grid_ps.law.scaled(1.3).duration)
    cases.append((scaled, grid_kin, lim))
    seen = 0
    for case, k, limits in cases:
        u = case.law.base.u if hasattr(case.law, "base") else case.law.u
        for share in (0.5, 0.2, 0.1):
            tight = dataclasses.replace(limits, joint_accel=share * limits.joint_accel, tip_accel=share * limits.tip_accel)
            chk = check_samples(case, 0.0, 1500.0, k, tight, engine="numpy")
            got = repair_factors(case.law, u, chk, engine="compiled")
            ref = repair_factors(case.law, u, chk, engine="numpy")
            np.testing.assert_array_equal(got, ref)
            seen += chk.bad_t.size
            assert got.min() < 1.0 or chk.bad_t.size == 0
    assert seen > 1000


def test_the_quintic_law_kernel_samples_and_locates_as_the_references(planned):
    """A rest-to-rest quintic (``_check_kernel._quintic_law``: ``QuinticLaw.sample`` and
    ``Path.locate`` in one loop), as it is and time-scaled, at the controller's instants, at its
    ends and beyond them: the numpy's values bit for bit."""
    from orthoglide_cam.planning.laws import QuinticLaw

    ps, _ = planned
    path = ps.stretch.path
    for law in (QuinticLaw(path.length, 0.7, float(path.u0[0])), QuinticLaw(path.length, 0.7, float(path.u0[0])).scaled(1.37)):
        q = dataclasses.replace(ps, law=law, duration=law.duration)
        t = np.concatenate([sample_times(0.123, law.duration, 1500.0), [0.0, law.duration, law.duration + 0.01]])
        for x, y in zip(sample_motion(q, t, "compiled"), sample_stretch(q, t)):
            np.testing.assert_array_equal(x, y)


def test_the_kernels_spans_are_the_spans(planned):
    """``shares._kernel_spans`` (a slice of periods kept per rate) gives ``_spans``' values: from
    the rest before a law, inside it, and longer than the periods kept so far."""
    from orthoglide_cam.planning.shares import _kernel_spans, _spans

    ps, _ = planned
    for rest in ((True, True), (False, True)):
        for t in (np.arange(5) / 1500.0, 0.01 + np.arange(300) / 1500.0, np.arange(70000) / 1500.0,
                  np.arange(3) / 1000.0):
            for rate in (1500.0, 1000.0):
                np.testing.assert_array_equal(_kernel_spans(t, rate, rest), _spans(ps, t, rate, rest))
