"""The output checks of a block of samples in two compiled loops (numba), for speed.

The same operations as the numpy code of :class:`orthoglide_cam.run.checks.SampleChecks` (the
reference, used where numba is missing, with ``engine="numpy"`` and in the tests that compare the
two), so the same figures bit for bit: :func:`_block` makes, in one pass over a block, each
sample's binding (``binding.share_matrix`` and ``binding_index`` without the (n, 15) matrix), its
tip speed, the joints' peak shares, the cutting lengths, the shares of the slowed samples and the
binding tallies' runs of lines (``SampleChecks._rest``, ``BindingTally.add``), and says whether
any sample needs the exact (numpy) checks of positions or rates; :func:`_jerk` measures the jerk
and the sampling residuals of consecutive samples (``JerkMeter._measure``)."""

from __future__ import annotations

import numpy as np

from .._numba import Kernels
from ..table import JOINTS, JOINTS_DDOT, JOINTS_DOT, POSE, POSE_DDOT, POSE_DOT


def _block(X, V, A, qd, qdd, q, wc, margin, ok, feed, cutting, in_blend, lines, lim_f, speed, idx, wcut, wfeed,
           slow, rows, rec_k, rec_l, rec_c, counts, peak_v, peak_a, peak_v_line, peak_a_line,
           sizes):  # pragma: no cover - compiled
    """``lim_f`` (:func:`~.checks.kernel_limits`): the machine's joint speeds (5) and accelerations
    (5), joint min (5) and max (5), wrist centre min (3) and max (3), alpha and beta ranges (2 + 2),
    the singularity margin; the run's tip acceleration, angular speed and acceleration, speed
    scale and tip speed; 1 + LIMIT_SLACK, POSITION_SLACK, BIND_SHARE; the indices of the tip's
    acceleration, the corner, the ramp and the rest (as floats); the run's joint speeds (5) and
    accelerations (5), 1 where those are the machine's (else 0); the period dt [s] and
    FEED_ADHERENCE_SHARE.

    Per sample: its tip speed into ``speed`` (``np.linalg.norm``'s), its binding into ``idx``;
    the length of each cutting sample (speed x dt) into ``wcut`` and of those at the feed into
    ``wfeed``, in order; the slowed cutting samples' indices into ``slow`` and their shares
    (``binding.share_matrix``'s row) into ``rows``, in order. The binding tallies'
    runs (row 0: every sample, row 1: the cutting ones): the samples of one kind and line in a
    row, as ``(rec_k, rec_l, rec_c)`` records, and the block's counts per kind into ``counts``
    (2, kinds). ``sizes``: the records of wcut, wfeed, rows, the two runs, and 1 if the lines
    never decrease (then each kind's records have lines that never decrease). Updates the peaks
    (``SampleChecks._peaks``); returns whether a sample is out of reach or of a range (bit 1) or
    over a joint's rate limit (bit 2).

    A share is made by a division only where it can matter, the same division as numpy's: a
    peak where the value beats the block's largest so far (a correctly rounded division by a
    positive limit never decreases as the value grows: the first largest share is the first
    largest value's, or one tied with it after rounding, and a value not above the largest so
    far cannot beat its share); a binding where the sample is near a limit: each share is first
    made by multiplying by the limit's reciprocal (within 4e-16 of the quotient, relative), and
    only those within ``approx`` (1e-14, relative) of the largest are divided, the others being
    below it; none is when only one is that near and it is over BIND_SHARE by more than that (it
    binds), and when the largest is under BIND_SHARE by more than that, the sample is on a ramp."""
    n = V.shape[0]
    slack_r, slack_p, bind = lim_f[36], lim_f[37], lim_f[38]
    i_tip, i_corner, i_ramp, i_rest = int(lim_f[39]), int(lim_f[40]), int(lim_f[41]), int(lim_f[42])
    dt, adherence, scale = lim_f[54], lim_f[55], lim_f[34]
    approx = 1e-14  # the reciprocals' relative error allowed for (over 20 times the bound)
    lim = np.empty(15)  # the run's limits, in the columns of share_matrix (the feed's per sample)
    for c in range(10):
        lim[c] = lim_f[43 + c]
    lim[10], lim[11], lim[12], lim[13], lim[14] = lim_f[31], lim_f[32], lim_f[33], 1.0, lim_f[35]
    inv = np.zeros(15)
    fast = True  # reciprocals within the bound (normal numbers)
    for c in range(15):
        if 1e-150 < lim[c] < 1e150:
            inv[c] = 1.0 / lim[c]
        else:
            fast = False
    lo, hi = np.empty(10), np.empty(10)  # the ranges of the joints, the wrist centre, alpha and beta, with the slack
    for j in range(5):
        lo[j], hi[j] = lim_f[10 + j] - slack_p, lim_f[15 + j] + slack_p
    for j in range(3):
        lo[5 + j], hi[5 + j] = lim_f[20 + j] - slack_p, lim_f[23 + j] + slack_p
    for j in range(2):
        lo[8 + j], hi[8 + j] = lim_f[26 + 2 * j] - slack_p, lim_f[27 + 2 * j] + slack_p
    flags = 0
    raw, sh = np.empty(15), np.empty(15)  # a sample's values over its limits, and its shares
    pk, xmax = np.zeros(10), np.full(10, -1.0)  # the block's peak shares; the largest value so far
    ip, pn = np.zeros(10, np.int64), np.zeros(10, np.bool_)  # their samples; a NaN among them
    k0 = l0 = c0 = n0 = k1 = l1 = c1 = n1 = 0  # the two tallies' current runs and their records
    n_cut = n_feed = n_slow = 0
    mono = 1
    last_t, inv_t = 1.0, 1.0
    for i in range(n):
        oki = ok[i]
        # positions: reach, joint ranges, wrist centre, orientation, singularity margin
        if not oki:
            flags |= 1
        else:
            bad = margin[i] < lim_f[30]
            for j in range(5):
                x = q[i, j]
                bad |= (x < lo[j]) | (x > hi[j])
            if bad:
                flags |= 1
        bad = False
        for j in range(3):
            x = wc[i, j]
            bad |= (x < lo[5 + j]) | (x > hi[5 + j])
        for j in range(2):
            x = X[i, 3 + j]
            bad |= (x < lo[8 + j]) | (x > hi[8 + j])
        if bad:
            flags |= 1
        for j in range(5):
            raw[j] = abs(qd[i, j])
            raw[5 + j] = abs(qdd[i, j])
        # the joints' peak shares of the machine's limits (0 out of reach; np.argmax: a NaN
        # first, else the first largest)
        for c in range(10):
            x = raw[c] if oki else 0.0
            if x != x:
                pn[c] = True
            elif x > xmax[c]:
                xmax[c] = x
                h = x / lim_f[c]
                if i == 0 or h > pk[c]:
                    pk[c], ip[c] = h, i
        v0, v1, v2 = V[i, 0], V[i, 1], V[i, 2]
        sp3 = np.sqrt((v0 * v0 + v2 * v2) + v1 * v1)  # (einsum's order, share_matrix)
        spd = np.sqrt((v0 * v0 + v1 * v1) + v2 * v2)  # (np.linalg.norm's)
        speed[i] = spd
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        raw[10] = np.sqrt((a0 * a0 + a2 * a2) + a1 * a1)
        a, b = abs(V[i, 3]), abs(V[i, 4])
        raw[11] = a if (a >= b or a != a) else b
        a, b = abs(A[i, 3]), abs(A[i, 4])
        raw[12] = a if (a >= b or a != a) else b
        raw[14] = sp3
        target = feed[i] * scale
        finite = np.isfinite(target)
        has_t = finite and target > 0
        raw[13] = sp3 if has_t else 0.0
        cut = cutting[i] and finite
        at_feed = spd >= adherence * target
        is_slow = cut and not at_feed
        moving = not (v0 == 0.0 and v1 == 0.0 and v2 == 0.0 and V[i, 3] == 0.0 and V[i, 4] == 0.0)
        exact = is_slow or not fast or (has_t and not (1e-150 < target < 1e150))
        k = i_ramp
        if exact:  # every share by its division
            for c in range(15):
                sh[c] = raw[c] / lim[c]
            sh[13] = sp3 / target if has_t else 0.0
            best = 0
            for c in range(1, 15):
                if sh[best] == sh[best] and (sh[c] != sh[c] or sh[c] > sh[best]):
                    best = c
            if sh[best] >= bind:
                k = best
        elif moving:
            if has_t and target != last_t:
                last_t, inv_t = target, 1.0 / target
            m, m2, best, nan = -1.0, -1.0, 0, False  # the largest share, the second, its column
            for c in range(15):
                y = raw[c] * (inv_t if c == 13 else inv[c])
                sh[c] = y
                if y != y:
                    nan = True
                elif y > m:
                    m2, m, best = m, y, c
                elif y > m2:
                    m2 = y
            if not nan and m >= bind * (1.0 - approx):  # (a NaN share: np.argmax's, no bound)
                floor = m * (1.0 - approx) if m < np.inf else -1.0
                if m2 < floor and m >= bind * (1.0 + approx):  # the one near the largest, and bound
                    k = best
                else:  # the candidates' shares by their divisions, the first largest
                    best, bv = -1, -1.0
                    for c in range(15):
                        if sh[c] >= floor:
                            e = (sp3 / target if has_t else 0.0) if c == 13 else raw[c] / lim[c]
                            if best < 0 or e > bv:
                                best, bv = c, e
                    if bv >= bind:
                        k = best
        if k == i_tip and in_blend[i]:
            k = i_corner
        if not moving:
            k = i_rest
        idx[i] = k
        if is_slow:
            slow[n_slow] = i
            for c in range(15):
                rows[n_slow, c] = sh[c]
            n_slow += 1
        if cut:
            w = spd * dt
            wcut[n_cut] = w
            n_cut += 1
            if at_feed:
                wfeed[n_feed] = w
                n_feed += 1
        # the tallies' runs: samples of one kind and line in a row
        ln = lines[i]
        if i > 0 and ln < lines[i - 1]:
            mono = 0
        if c0 > 0 and (k != k0 or ln != l0):
            rec_k[0, n0], rec_l[0, n0], rec_c[0, n0] = k0, l0, c0
            n0, c0 = n0 + 1, 0
        k0, l0, c0 = k, ln, c0 + 1
        counts[0, k] += 1
        if cut:
            if c1 > 0 and (k != k1 or ln != l1):
                rec_k[1, n1], rec_l[1, n1], rec_c[1, n1] = k1, l1, c1
                n1, c1 = n1 + 1, 0
            k1, l1, c1 = k, ln, c1 + 1
            counts[1, k] += 1
    if c0 > 0:
        rec_k[0, n0], rec_l[0, n0], rec_c[0, n0] = k0, l0, c0
        n0 += 1
    if c1 > 0:
        rec_k[1, n1], rec_l[1, n1], rec_c[1, n1] = k1, l1, c1
        n1 += 1
    for c in range(10 if n else 0):  # SampleChecks._peaks: the block's argmax, then a strict rise
        if pk[c] > slack_r:
            flags |= 2
        peak, line = (peak_v, peak_v_line) if c < 5 else (peak_a, peak_a_line)
        if not pn[c] and pk[c] > peak[c % 5]:
            peak[c % 5], line[c % 5] = pk[c], lines[ip[c]]
    sizes[0], sizes[1], sizes[2], sizes[3], sizes[4], sizes[5] = n_cut, n_feed, n_slow, n0, n1, mono
    return flags


def _jerk(ln, V, A, qd, qdd, ok, scale_j, scale_r, half_dt, over_from, peak_j, line_j, peak_r, line_r, over,
          intervals):  # pragma: no cover - compiled
    """``JerkMeter._measure`` of consecutive samples (n >= 2): the 7 columns' jerks and residuals,
    their peaks (the first largest of the block if above the peak so far, a NaN first: no rise),
    the intervals above the share and those measured, updated in place. ``scale_j`` (7,) =
    rate / jerk limit, ``scale_r`` (7,) = acceleration limit x dt, ``over_from`` (7,) the
    smallest residual whose share (residual / scale_r) is above the share (NaN: none,
    ``JerkMeter``). A residual's share is divided only where the residual beats the block's
    largest so far (a correctly rounded division by a positive number never decreases as the
    value grows: see ``_block``)."""
    m = ln.size - 1
    bj, br = np.zeros(7), np.zeros(7)
    ij, ir = np.zeros(7, np.int64), np.zeros(7, np.int64)
    nj, nr = np.zeros(7, np.bool_), np.zeros(7, np.bool_)
    jk, rs, e, top = np.empty(7), np.empty(7), np.empty(5), np.full(7, -1.0)
    measured = 0
    for k in range(m):
        both = ok[k + 1] and ok[k]
        for j in range(5):
            if both:
                jk[j] = abs(qdd[k + 1, j] - qdd[k, j]) * scale_j[j]
                rs[j] = abs((qd[k + 1, j] - qd[k, j]) - half_dt * (qdd[k + 1, j] + qdd[k, j]))
            else:
                jk[j] = 0.0
                rs[j] = 0.0
        d0, d1, d2 = A[k + 1, 0] - A[k, 0], A[k + 1, 1] - A[k, 1], A[k + 1, 2] - A[k, 2]
        jk[5] = np.sqrt((d0 * d0 + d2 * d2) + d1 * d1) * scale_j[5]
        for j in range(5):
            e[j] = (V[k + 1, j] - V[k, j]) - half_dt * (A[k + 1, j] + A[k, j])
        rs[5] = np.sqrt((e[0] * e[0] + e[2] * e[2]) + e[1] * e[1])
        a, b = abs(A[k + 1, 3] - A[k, 3]), abs(A[k + 1, 4] - A[k, 4])
        jk[6] = (a if (a >= b or a != a) else b) * scale_j[6]
        a, b = abs(e[3]), abs(e[4])
        rs[6] = a if (a >= b or a != a) else b
        if both:
            measured += 1
        for j in range(7):
            r = rs[j]  # (the residual, before its division)
            if r >= over_from[j]:
                over[j] += 1
            if jk[j] != jk[j]:
                nj[j] = True
            elif k == 0 or jk[j] > bj[j]:
                bj[j], ij[j] = jk[j], k
            if r != r:
                nr[j] = True
            elif r > top[j]:
                top[j] = r
                h = r / scale_r[j]
                if k == 0 or h > br[j]:
                    br[j], ir[j] = h, k
    for j in range(7):
        intervals[j] += measured if j < 5 else m
        if not nj[j] and bj[j] > peak_j[j]:
            peak_j[j], line_j[j] = bj[j], ln[ij[j] + 1]
        if not nr[j] and br[j] > peak_r[j]:
            peak_r[j], line_r[j] = br[j], ln[ir[j] + 1]


def _rows(t, lines, X, V, A, q, qd, qdd, out):  # pragma: no cover - compiled
    """A block's table rows into out (n, 32): time, line, then the pose, its rates, the joints
    and theirs (n, 5 each), row by row (``checks.table_rows``' copies, one pass)."""
    for i in range(t.size):
        out[i, 0] = t[i]
        out[i, 1] = lines[i]
        for d in range(5):
            out[i, POSE + d] = X[i, d]
            out[i, POSE_DOT + d] = V[i, d]
            out[i, POSE_DDOT + d] = A[i, d]
            out[i, JOINTS + d] = q[i, d]
            out[i, JOINTS_DOT + d] = qd[i, d]
            out[i, JOINTS_DDOT + d] = qdd[i, d]


#: Tiered (``_numba``): past about the samples the numpy code checks in each kernel's compile
#: time (1.8 s and 0.85 s of CPU at 0.69 and 0.32 us a sample, measured together; ``_block``, since
#: it does the rest of the block's checks too, takes 1.7 times as long to compile as it did: 3.0 s).
_A, _M, _I, _B = "float64[::1]", "float64[:, ::1]", "int64[::1]", "boolean[::1]"
_IM = "int64[:, ::1]"
_KERNELS = Kernels(globals(), {
    "_block": f"({_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_A}, {_B}, {_A}, {_B}, {_B}, {_I}, {_A}, {_A}, {_I}, "
              f"{_A}, {_A}, {_I}, {_M}, {_IM}, {_IM}, {_IM}, {_IM}, {_A}, {_A}, {_I}, {_I}, {_I})",
    "_jerk": f"({_I}, {_M}, {_M}, {_M}, {_M}, {_B}, {_A}, {_A}, float64, {_A}, {_A}, {_I}, {_A}, {_I}, {_I}, {_I})",
    "_rows": f"({_A}, {_I}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M})",
}, "the output checks' kernels", tiers={"_block": 4.4e6, "_jerk": 2.7e6, "_rows": 2.7e6})
block = _KERNELS.get("_block")
jerk = _KERNELS.get("_jerk")
rows = _KERNELS.get("_rows")
