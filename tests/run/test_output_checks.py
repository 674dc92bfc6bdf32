"""The output checks' compiled pass (``run._checks_kernel._block`` and ``_jerk``) against the numpy
reference on blocks made to sit on its edges: shares a few ulps either side of BIND_SHARE, shares
tied to the bit or by one ulp, values that round to the same peak share, NaN and infinite values,
rests, rapids, slowed cutting samples, residuals at the first one over RESIDUAL_SHARE; each value
the kernel hands on (bindings, speeds, lengths, the slowed samples' shares, the tallies' runs) as
numpy's, and the summary's figures equal."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import binding
from orthoglide_cam.run import checks as C
from orthoglide_cam.run._checks_kernel import block as block_kernel
from orthoglide_cam.run._checks_kernel import jerk as jerk_kernel
from orthoglide_cam.run.binding import BIND_SHARE, NAMES, SHARES, BindingTally, binding_index, share_matrix

pytestmark = pytest.mark.skipif(block_kernel is None or jerk_kernel is None,
                                reason="numba not installed: only the reference")
M = default_machine()
HARD = Limits.from_machine(M)
RATE = M.rate_hz


def _ulps(x: np.ndarray, k: np.ndarray) -> np.ndarray:
    """x moved by k ulps (k may be negative)."""
    out = np.array(x, dtype=float)
    for _ in range(int(np.abs(k).max(initial=0))):
        step = np.abs(k) > 0
        out[step] = np.nextafter(out[step], np.where(k[step] > 0, np.inf, -np.inf))
        k = k - np.sign(k)
    return out


def edge_block(rng, n: int, lim: Limits, line0: int = 1, ordered: bool = True) -> C.Samples:
    """n samples inside the workspace whose shares of ``lim`` sit on the kernel's edges."""
    feed = np.where(rng.random(n) < 0.15, np.inf, rng.choice([0.01, 0.02, 0.05], n) / lim.speed_scale)
    target = feed * lim.speed_scale
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    speed = np.where(np.isfinite(target), target, 0.2) * rng.choice([0.5, 0.985, 0.99, 0.995, 1.0], n)
    V = np.zeros((n, 5))
    V[:, :3] = direction * speed[:, None]
    V[:, 3:] = rng.uniform(-0.3, 0.3, (n, 2)) * lim.ang_speed
    A = rng.uniform(-0.5, 0.5, (n, 5)) * np.r_[[lim.tip_accel] * 3, [lim.ang_accel] * 2]
    qd = rng.uniform(-0.9, 0.9, (n, 5)) * lim.joint_speed
    qdd = rng.uniform(-0.9, 0.9, (n, 5)) * lim.joint_accel
    case = rng.integers(0, 10, n)
    j = rng.integers(0, 5, n)
    r = np.arange(n)
    near = BIND_SHARE * lim.joint_speed[j]  # a joint's speed share within ulps of BIND_SHARE
    qd[case == 0, j[case == 0]] = _ulps(near, rng.integers(-3, 4, n))[case == 0]
    qdd[case == 1, j[case == 1]] = _ulps(BIND_SHARE * lim.joint_accel[j], rng.integers(-3, 4, n))[case == 1]
    tie = case == 2  # two sliders at one share (the same limit): a tie to the bit, or by one ulp
    qd[tie, 3] = lim.joint_speed[3] * 0.999
    qd[tie, 4] = _ulps(qd[tie, 3], rng.integers(-1, 2, int(tie.sum())))
    tip = case == 3  # the tip's acceleration at the limit, in and out of blends
    A[tip, :3] = direction[tip] * lim.tip_accel * rng.choice([0.979999999999, 0.98, 1.0], int(tip.sum()))[:, None]
    V[case == 4] = 0.0  # at rest
    nan = case == 5
    V[nan & (r % 2 == 0), 4] = np.nan
    qdd[nan & (r % 2 == 1), 1] = np.nan
    big = case == 6
    A[big, 3] = 1e200  # (a huge value: the reference warns on inf - inf)
    same = case == 7  # the feed's share tied with the tip speed's
    feed[same] = lim.tip_speed / lim.speed_scale
    V[same, :3] = direction[same] * lim.tip_speed
    lines = line0 + np.cumsum(rng.random(n) < 0.05) if ordered else line0 + rng.integers(0, 40, n)
    q = np.broadcast_to((lim.joint_min + lim.joint_max) / 2, (n, 5)).copy()
    wc = np.broadcast_to((lim.wrist_centre_min_m + lim.wrist_centre_max_m) / 2, (n, 3)).copy()
    X = np.zeros((n, 5))
    ok = rng.random(n) > 0.02
    joints = C.JointState(q, wc, ok, np.full(n, 0.5), qd, qdd)
    t = (line0 * 1000 + np.arange(n)) / RATE
    return C.Samples(t, lines.astype(np.int64), X, V, A, joints, feed, rng.random(n) < 0.8, rng.random(n) < 0.4)


def state(ch: C.SampleChecks) -> dict:
    ch.finish()
    return dict(peaks=(ch.peak_v.tolist(), ch.peak_a.tolist(), ch.peak_v_line.tolist(), ch.peak_a_line.tolist()),
                violations=ch.violations(), n=ch.n_violating, lengths=(ch.path_length, ch.cut_length, ch.cut_at_feed),
                slowed=(ch.slowed, ch.slowed_count), binding=ch.bindings(cutting=False),
                binding_cut=ch.bindings(cutting=True), counts=ch.binding.counts.tolist(),
                counts_cut=ch.binding_cut.counts.tolist(), lines=[list(d.items()) for d in ch.binding.lines],
                lines_cut=[list(d.items()) for d in ch.binding_cut.lines], jerk=ch.jerk_ratios(),
                intervals=ch.jerk.intervals.tolist(), over=ch.jerk.over.tolist())


def kernel_outputs(s: C.Samples, ch: C.SampleChecks) -> dict:
    """What ``_block`` hands on for one block (as ``SampleChecks.add`` calls it)."""
    n, j = s.t.shape[0], s.joints
    speed, idx, wcut, wfeed, sel = np.empty(n), np.empty(n, np.int64), np.empty(n), np.empty(n), np.empty(n, np.int64)
    rows, rec = np.empty((n, len(SHARES))), np.empty((3, 2, n), np.int64)
    counts, sizes = np.zeros((2, len(NAMES)), np.int64), np.zeros(6, np.int64)
    peaks = np.zeros(5), np.zeros(5), np.zeros(5, np.int64), np.zeros(5, np.int64)
    flags = block_kernel(s.X, s.V, s.A, j.qdot, j.qddot, j.q, j.wrist_centre, j.leg_margin, j.reachable, s.feed,
                         s.cutting, s.in_blend, s.lines, ch._lim_f, speed, idx, wcut, wfeed, sel, rows, rec[0], rec[1],
                         rec[2], counts, *peaks, sizes)
    c, f, k, a, b, ordered = sizes.tolist()
    return dict(flags=flags, speed=speed, idx=idx, wcut=wcut[:c], wfeed=wfeed[:f], sel=sel[:k], rows=rows[:k],
                runs=(rec[:, 0, :a], rec[:, 1, :b]), counts=counts, ordered=ordered)


@pytest.mark.parametrize("speed_scale", [1.0, 0.5])
def test_the_kernel_hands_on_the_reference_values(speed_scale):
    rng = np.random.default_rng(int(speed_scale * 10))
    planned = Limits.from_machine(M, speed_scale)
    ch = C.SampleChecks(HARD, planned, RATE, engine="compiled")
    s = edge_block(rng, 20000, planned)
    got = kernel_outputs(s, ch)
    R = share_matrix(s.V, s.A, s.joints.qdot, s.joints.qddot, s.feed, planned)
    idx = binding_index(R, np.any(s.V != 0, axis=1), s.in_blend)
    np.testing.assert_array_equal(got["idx"], idx)
    speed = np.linalg.norm(s.V[:, :3], axis=1)
    assert got["speed"].tobytes() == speed.tobytes()
    target = s.feed * planned.speed_scale
    cut = s.cutting & np.isfinite(target)
    at_feed = speed >= C.FEED_ADHERENCE_SHARE * target
    w = speed * ch.dt
    assert got["wcut"].tobytes() == w[cut].tobytes() and got["wfeed"].tobytes() == w[cut & at_feed].tobytes()
    slow = cut & ~at_feed
    np.testing.assert_array_equal(got["sel"], np.flatnonzero(slow))
    assert got["rows"].tobytes() == R[slow].tobytes()  # the slowed samples' shares, NaN included, to the bit
    # the edges were reached: bound and unbound samples within ulps of BIND_SHARE, ties, NaN
    moving = np.any(s.V != 0, axis=1)
    best = R[moving].max(axis=1)
    assert ((best >= BIND_SHARE) & (best < BIND_SHARE * (1 + 1e-15))).any()
    assert ((best < BIND_SHARE) & (best > BIND_SHARE * (1 - 1e-15))).any()
    assert np.isnan(R).any() and slow.any() and (~moving).any()
    assert got["ordered"] == 1
    for tally_rows, which in ((got["runs"][0], slice(None)), (got["runs"][1], cut)):
        ref, new = BindingTally(), BindingTally()
        ref.add(idx[which], s.lines[which])
        new.add_runs(*tally_rows, np.bincount(idx[which], minlength=len(NAMES)))
        assert [list(d.items()) for d in new.lines] == [list(d.items()) for d in ref.lines]
    np.testing.assert_array_equal(got["counts"][0], np.bincount(idx, minlength=len(NAMES)))
    np.testing.assert_array_equal(got["counts"][1], np.bincount(idx[cut], minlength=len(NAMES)))


@pytest.mark.parametrize("speed_scale", [1.0, 0.5])
def test_edge_blocks_give_the_reference_figures(monkeypatch, speed_scale):
    monkeypatch.setattr(binding, "MAX_LINES_KEPT", 64)  # the pruning of the busiest lines, too
    rng = np.random.default_rng(7 + int(speed_scale * 10))
    planned = Limits.from_machine(M, speed_scale)
    tight = dataclasses.replace(HARD, joint_speed=0.95 * planned.joint_speed)  # some samples over a limit
    for hard in (HARD, tight):
        got, ref = (C.SampleChecks(hard, planned, RATE, engine=e) for e in ("compiled", "numpy"))
        line = 1
        for b in range(8):
            s = edge_block(rng, int(rng.integers(1, 6000)), planned, line, ordered=b % 4 != 3)
            line = int(s.lines.max()) + 1
            got.add(s)
            ref.add(s)
        a, b = state(got), state(ref)
        assert repr(a) == repr(b)  # (floats to the bit; a NaN share equal to a NaN)
        assert b["slowed"][1] > 0 and b["binding"]
        quantities = {v.quantity for v in b["violations"]}
        assert "reach" in quantities and any(q.endswith(" speed") for q in quantities) == (hard is tight)


def test_peak_lines_where_two_values_round_to_one_share():
    """x and the next float above it give the same share x / limit: the first one's line."""
    lim = HARD.joint_speed[2]
    x = np.float64(0.5) * lim
    while np.nextafter(x, np.inf) / lim != x / lim:
        x = np.nextafter(x, np.inf)
    rng = np.random.default_rng(3)
    s = edge_block(rng, 50, HARD)
    qd = np.zeros((50, 5))
    qd[10, 2], qd[30, 2] = x, np.nextafter(x, np.inf)
    s = dataclasses.replace(s, lines=np.arange(50, dtype=np.int64), joints=dataclasses.replace(
        s.joints, qdot=qd, reachable=np.ones(50, bool)))
    got, ref = (C.SampleChecks(HARD, HARD, RATE, engine=e) for e in ("compiled", "numpy"))
    got.add(s)
    ref.add(s)
    assert ref.peak_v_line[2] == 10 and got.peak_v_line[2] == 10 and got.peak_v[2] == ref.peak_v[2]


def test_first_above_is_the_first_float_over_the_share():
    rng = np.random.default_rng(5)
    for scale in np.r_[rng.uniform(1e-6, 10, 50), HARD.joint_accel / RATE, 1e-300, 1e300]:
        x = C.first_above(C.RESIDUAL_SHARE, scale)
        assert x / scale > C.RESIDUAL_SHARE and not np.nextafter(x, 0) / scale > C.RESIDUAL_SHARE
    assert np.isnan(C.first_above(C.RESIDUAL_SHARE, np.inf))
    assert C.first_above(-1.0, 2.0) == 0.0


def test_residuals_at_the_share_are_counted_as_numpy_counts_them():
    """Joint residuals exactly at the first float over RESIDUAL_SHARE and the one before it, NaN and
    infinite ones, across blocks: the kernel's count, peaks and lines are the reference's."""
    m = 4000
    rng = np.random.default_rng(11)
    meters = [C.JerkMeter(HARD, RATE, engine=e) for e in ("compiled", "numpy")]
    qd = np.zeros((m, 5))
    first = np.array([C.first_above(C.RESIDUAL_SHARE, s) for s in meters[0]._scale_r[:5]])
    for j in range(5):  # (zero accelerations: a change of speed is its residual, exactly)
        steps = rng.choice([first[j], np.nextafter(first[j], 0), 0.5 * first[j], 2 * first[j]], m)
        qd[:, j] = np.cumsum(steps * np.where(rng.random(m) < 0.5, 1, -1))
    qd[rng.random(m) < 0.001, 3] = np.nan
    qd[rng.random(m) < 0.001, 1] = np.inf
    V, A = rng.normal(size=(m, 5)) * 1e-3, rng.normal(size=(m, 5))
    ok = rng.random(m) > 0.01
    lines = np.arange(m, dtype=np.int64)
    for a, b in ((0, 1000), (1000, 1001), (1001, 2500), (2500, m)):
        for meter in meters:
            meter.add(lines[a:b], V[a:b], A[a:b], qd[a:b], np.zeros((b - a, 5)), ok[a:b])
    got, ref = meters
    assert got.ratios() == ref.ratios()
    np.testing.assert_array_equal(got.over, ref.over)
    np.testing.assert_array_equal(got.intervals, ref.intervals)
    assert 0 < ref.over[:5].min() < ref.intervals[:5].min()
