"""The reachability passes as one compiled loop (numba), for speed.

Same mathematics as :func:`orthoglide_cam.planning.topp.topp_numpy` (the reference, used when numba is
missing and in the tests that compare the two): rows ``A w + B x_i <= C`` per interval, speed
bounds ``xmax`` per node; the largest ``x`` with a non-empty ``w`` interval, a backward pass of
controllable ``x``, a forward pass taking the largest admissible ``w``. The passes are sequential
by nature (each step needs the previous one), which is why they are compiled rather than
vectorized; numba compiles them once and caches the machine code next to this file.
"""

from __future__ import annotations

import numpy as np

from .._numba import Kernels

TINY = 1e-12


def _newton_mvc(c, b, kind, R, x):  # pragma: no cover - compiled
    """Largest x in [0, x] where max over lower rows of (c - b x) <= min over upper rows.

    ``g(x) = min_upper - max_lower`` is concave and piecewise linear with g(0) > 0: Newton's
    steps from the right land on its root exactly, after as many steps as kinks on the way.
    Returns (x, whether it moved).
    """
    moved = False
    for _ in range(64):
        up = np.inf
        ku = -1
        lo = -np.inf
        kl = -1
        for r in range(R):
            if kind[r] == 1:
                v = c[r] - b[r] * x
                if v < up:
                    up = v
                    ku = r
            elif kind[r] < 0:  # (-2: lower too, see _compact_one)
                v = c[r] - b[r] * x
                if v > lo:
                    lo = v
                    kl = r
        g = up - lo
        if ku < 0 or kl < 0 or g >= 0.0:
            break
        slope = b[kl] - b[ku]
        if slope >= 0.0:
            break
        moved = True
        x = x - g / slope
        if x <= 0.0:
            return 0.0, moved
    return x, moved


def _node_bounds(A, B, C, ptr, xmax_in):  # pragma: no cover - compiled
    """Speed bound at each node: ``xmax_in`` lowered by the rows without ``w`` and by the largest
    ``x`` with a non-empty ``w`` interval (the acceleration's speed limit) of its interval."""
    n1 = ptr.size - 1
    n = n1 + 1
    R = 0
    for i in range(n1):
        if ptr[i + 1] - ptr[i] > R:
            R = ptr[i + 1] - ptr[i]
    xmax = xmax_in.copy()
    c = np.empty(R)
    b = np.empty(R)
    kind = np.zeros(R, np.int8)  # 1 upper, -1 lower, 0 flat
    for i in range(n1):
        xmax[i] = _node_bound_one(A, B, C, ptr[i], ptr[i + 1] - ptr[i], xmax[i], c, b, kind)
    if xmax[n - 1] < 0.0:
        xmax[n - 1] = 0.0
    return xmax


def _backward(A, B, C, ptr, du, xmax, x_end):  # pragma: no cover - compiled
    """Controllable ``x`` at each node: the largest from which the path's end is reached at
    ``x_end`` or below (monotone in ``x_end``, also in floating point)."""
    n1 = ptr.size - 1
    K = np.empty(n1 + 1)
    k = x_end if x_end < xmax[n1] else xmax[n1]
    K[n1] = k
    for i in range(n1 - 1, -1, -1):
        best = xmax[i]
        two = 2.0 * du[i]
        for r in range(ptr[i], ptr[i + 1]):
            a = A[r]
            if a < -TINY:
                cl = C[r] / a
                bl = B[r] / a
                alpha = 1.0 - two * bl
                if alpha > 0.0:
                    v = (k - two * cl) / alpha
                    if v < best:
                        best = v
        k = best if best > 0.0 else 0.0
        K[i] = k
    return K


def _forward(A, B, C, ptr, du, K, x_start):  # pragma: no cover - compiled
    """The largest admissible ``w`` per interval that stays within the controllable ``K``."""
    n1 = ptr.size - 1
    out = np.empty(n1 + 1)
    x = x_start if x_start < K[0] else K[0]
    out[0] = x
    for i in range(n1):
        two = 2.0 * du[i]
        best = K[i + 1]
        for r in range(ptr[i], ptr[i + 1]):
            a = A[r]
            if a > TINY:
                v = x + two * (C[r] - B[r] * x) / a
                if v < best:
                    best = v
        x = best if best > 0.0 else 0.0
        out[i + 1] = x
    return out


def _kernel(A, B, C, ptr, du, xmax_in, x_start, x_end):  # pragma: no cover - compiled
    """Rows of interval i are ``A[ptr[i]:ptr[i + 1]]`` (and B, C): compressed, as compacted."""
    xmax = _node_bounds(A, B, C, ptr, xmax_in)
    K = _backward(A, B, C, ptr, du, xmax, x_end)
    return _forward(A, B, C, ptr, du, K, x_start)


def _kernel_window(A, B, C, ptr, du, xmax_in, x_start):  # pragma: no cover - compiled
    """The passes of a window that ends at rest, and how far its end does not matter: returns
    x and the number of leading nodes whose controllable x is the same whether the window ends
    at rest or at its speed bound (there the fastest law is that of any longer path)."""
    xmax = _node_bounds(A, B, C, ptr, xmax_in)
    K0 = _backward(A, B, C, ptr, du, xmax, 0.0)
    K1 = _backward(A, B, C, ptr, du, xmax, xmax[ptr.size - 1])
    same = 0
    while same < K0.size and K0[same] == K1[same]:
        same += 1
    return _forward(A, B, C, ptr, du, K0, x_start), same


def _passes(A, B, C, ptr, du, xmax_in, x_start, x_end, window):  # pragma: no cover - compiled
    """:func:`_kernel` (or, with ``window``, :func:`_kernel_window`) keeping what an update needs
    (:func:`_passes_update`): returns x, the node bounds, the controllable K (to ``x_end``; to
    rest with ``window``) and, with ``window``, K to the end's speed bound (else K again)."""
    xmax = _node_bounds(A, B, C, ptr, xmax_in)
    if window:
        K0 = _backward(A, B, C, ptr, du, xmax, 0.0)
        K1 = _backward(A, B, C, ptr, du, xmax, xmax[ptr.size - 1])
    else:
        K0 = _backward(A, B, C, ptr, du, xmax, x_end)
        K1 = K0
    return _forward(A, B, C, ptr, du, K0, x_start), xmax, K0, K1


def _node_bound_one(A, B, C, p0, R, xm, c, b, kind):  # pragma: no cover - compiled
    """One interval's node bound (rows ``p0:p0 + R``, the bound given ``xm``): the rows' speed
    limits, then x* = the largest x in [0, xm] with max_lower(c - b x) <= min_upper(c - b x);
    ``c``, ``b``, ``kind`` are scratch of at least R."""
    for r in range(R):
        a = A[p0 + r]
        if a > TINY:
            kind[r] = 1
            c[r] = C[p0 + r] / a
            b[r] = B[p0 + r] / a
        elif a < -TINY:
            kind[r] = -1
            c[r] = C[p0 + r] / a
            b[r] = B[p0 + r] / a
        else:
            kind[r] = 0
            if B[p0 + r] > 0.0:
                v = C[p0 + r] / B[p0 + r]
                if v < xm:
                    xm = v
    x, _moved = _newton_mvc(c, b, kind, R, xm if xm < 1e6 else 1e6)
    if x < xm:
        xm = x
    return xm if xm > 0.0 else 0.0


def _back_marked(A, B, C, ptr, du, xmax, x_end, K, mark, changed):  # pragma: no cover - compiled
    """:func:`_backward`'s K updated in place where the nodes ``mark``-ed changed (their bounds or
    their intervals' rows): a node is computed again where it is marked or where the K after it
    changed; ``changed`` (N,) is set where K changed."""
    n1 = ptr.size - 1
    carry = False
    if mark[n1]:
        k = x_end if x_end < xmax[n1] else xmax[n1]
        carry = k != K[n1]
        K[n1] = k
    changed[n1] = carry
    for i in range(n1 - 1, -1, -1):
        if not (mark[i] or carry):
            changed[i] = False
            continue
        k = K[i + 1]
        best = xmax[i]
        two = 2.0 * du[i]
        for r in range(ptr[i], ptr[i + 1]):
            a = A[r]
            if a < -TINY:
                cl = C[r] / a
                bl = B[r] / a
                alpha = 1.0 - two * bl
                if alpha > 0.0:
                    v = (k - two * cl) / alpha
                    if v < best:
                        best = v
        k = best if best > 0.0 else 0.0
        carry = k != K[i]
        changed[i] = carry
        K[i] = k


def _passes_update(A, B, C, ptr, du, xmax_in, x_start, x_end, window, xmax, K0, K1, x,
                   nodes, restart):  # pragma: no cover - compiled
    """:func:`_passes` again after the rows of some intervals and the bounds ``xmax_in`` of the
    nodes ``nodes`` (those intervals' ends; the last node also where ``x_end`` changed) changed,
    and from the start where ``x_start`` did (``restart``), updating its outputs xmax, K0, K1
    and x in place: only the node bounds of those nodes, and in each pass only the nodes whose
    inputs changed (marked, or after a node whose value changed). The same values as
    :func:`_passes` from scratch, bit for bit (the same operations on the same inputs; a node
    whose inputs are the same would come out the same)."""
    n1 = ptr.size - 1
    R = 0
    for i in range(n1):
        if ptr[i + 1] - ptr[i] > R:
            R = ptr[i + 1] - ptr[i]
    c = np.empty(R)
    b = np.empty(R)
    kind = np.zeros(R, np.int8)
    mark = np.zeros(n1 + 1, np.bool_)
    for j in nodes:
        mark[j] = True
        if j < n1:
            xmax[j] = _node_bound_one(A, B, C, ptr[j], ptr[j + 1] - ptr[j], xmax_in[j], c, b, kind)
        else:
            xmax[j] = xmax_in[j] if xmax_in[j] >= 0.0 else 0.0
    changed = np.zeros(n1 + 1, np.bool_)
    if window:
        spare = np.zeros(n1 + 1, np.bool_)
        _back_marked(A, B, C, ptr, du, xmax, 0.0, K0, mark, changed)
        _back_marked(A, B, C, ptr, du, xmax, xmax[n1], K1, mark, spare)
    else:
        _back_marked(A, B, C, ptr, du, xmax, x_end, K0, mark, changed)
    # forward: x[i + 1] needs x[i], interval i's rows (marked with node i) and K0[i + 1]
    carry = False
    if changed[0] or restart:
        v = x_start if x_start < K0[0] else K0[0]
        carry = v != x[0]
        x[0] = v
    for i in range(n1):
        if not (mark[i] or changed[i + 1] or carry):
            continue
        xv = x[i]
        two = 2.0 * du[i]
        best = K0[i + 1]
        for r in range(ptr[i], ptr[i + 1]):
            a = A[r]
            if a > TINY:
                v = xv + two * (C[r] - B[r] * xv) / a
                if v < best:
                    best = v
        v = best if best > 0.0 else 0.0
        carry = v != x[i + 1]
        x[i + 1] = v


def _compact_one(ar, br, cr, R, xflat, xs_i, xe_i, du_i, c, b, kind, v, G, H, outA, outB, outC, pos):  # pragma: no cover
    """Keep the rows of one interval that can bind (the rules of
    :func:`orthoglide_cam.planning.compaction.compact_rows`), appending them to outA/outB/outC at
    ``pos``; the rows' kinds, c and b and the flat rows' bound ``xflat`` are given
    (:func:`_put_row`); returns (the acceleration's speed limit, rows kept)."""
    xhi = xs_i
    if xflat < xhi:
        xhi = xflat
    if xhi > 1e6:
        xhi = 1e6
    # 2: each envelope's extreme rows at x = 0 and x = xhi (upper: min of c - b x; lower: max),
    # and the backward pass's lines G K - H of the lower rows, K in [0, xe]
    two = 2.0 * du_i
    k1 = xe_i if xe_i < 1e6 else 1e6
    up_c, iu0, up_v, iu1 = np.inf, -1, np.inf, -1
    lo_c, il0, lo_v, il1 = -np.inf, -1, -np.inf, -1
    g0, ig0, g1, ig1 = np.inf, -1, np.inf, -1
    for r in range(R):
        k = kind[r]
        if k == 0:
            continue
        q = c[r] - b[r] * xhi
        v[r] = q
        if k == 1:
            if c[r] < up_c:
                up_c, iu0 = c[r], r
            if q < up_v:
                up_v, iu1 = q, r
        else:
            if c[r] > lo_c:
                lo_c, il0 = c[r], r
            if q > lo_v:
                lo_v, il1 = q, r
            alpha = 1.0 - two * b[r]
            if alpha > 0.0:
                kind[r] = -2  # a lower row with a line in the backward pass
                G[r] = 1.0 / alpha
                H[r] = two * c[r] / alpha
                f0 = -H[r]
                f1 = G[r] * k1 - H[r]
                if f0 < g0:
                    g0, ig0 = f0, r
                if f1 < g1:
                    g1, ig1 = f1, r
    # the acceleration's speed limit: where the w interval at xhi is empty, Newton from there
    mvc = xflat
    if iu1 >= 0 and il1 >= 0 and up_v - lo_v < 0.0 and b[il1] - b[iu1] < 0.0:
        x, moved = _newton_mvc(c, b, kind, R, xhi)
        if moved and x < xflat:
            mvc = x
    # 3: keep a row where it may be on an envelope that a pass reads (exact, see _keep_envelope)
    ua1 = v[iu0] if iu0 >= 0 else 0.0
    uc = c[iu1] if iu1 >= 0 else 0.0
    la1 = v[il0] if il0 >= 0 else 0.0
    lc = c[il1] if il1 >= 0 else 0.0
    ga1 = G[ig0] * k1 - H[ig0] if ig0 >= 0 else 0.0
    gb0 = -H[ig1] if ig1 >= 0 else 0.0
    m = 0
    for r in range(R):
        k = kind[r]
        if k == 0:
            continue
        keep = False
        if k == 1:
            keep = (v[r] <= ua1 and c[r] <= uc) or r == iu0 or r == iu1
        else:
            keep = (v[r] >= la1 and c[r] >= lc) or r == il0 or r == il1
            if not keep and k == -2:
                keep = ((G[r] * k1 - H[r] <= ga1) and (-H[r] <= gb0)) or r == ig0 or r == ig1
        if keep:
            outA[pos + m] = ar[r]
            outB[pos + m] = br[r]
            outC[pos + m] = cr[r]
            m += 1
    return mvc, m


def _compact_points(D1, D2, QD, QDD, ft, fa, pidx, n, src, qrow, du, xs_out, xe_out, speed_scale, tip_speed,
                    feed_margin, ang_fm, jsm, cps, sps, c_poly, c_ang, c_joint, rows_guess):  # pragma: no cover - compiled
    """The compacted rows of n intervals, made here from the path's derivatives at the evaluated
    points: D1, D2 (m, 5), X' and X'' of the points (start of interval i at i, its middle at
    n + i, its end at src[i], the quarters of the blends' intervals at qrow[i] and qrow[i] +
    nq, nq = count of qrow >= 0; -1 elsewhere), the joints' q', q'' (QD, QDD: rows of the first
    points, none without joints); ft, fa, pidx: the primitives' feeds and each point's primitive.
    First, per point, what :func:`orthoglide_cam.planning.grid._point_scalars` computes (the same
    operations in the same order, so the same values) and its speed bound (the quarters' without
    the joints, as ``grid._feed_bound``); then the rows of :func:`~.grid._point_rows`, in the same
    order, compacted as :func:`~.compaction.compact_rows` does (into arrays made for rows_guess rows
    per interval, grown when full). Fills xs_out, xe_out (n,): the
    speed bounds at each interval's start and end; returns the kept rows end to end, the
    acceleration's speed limit and the count of rows kept per interval."""
    m = D1.shape[0]
    mj = QD.shape[0]
    nq = 0
    for i in range(n):
        if qrow[i] >= 0:
            nq += 1
    S = np.empty((m, 7))
    xv = np.empty(m)
    for p in range(m):
        a0, a1, a2 = D1[p, 0], D1[p, 1], D1[p, 2]
        sp = np.sqrt((a0 * a0 + a2 * a2) + a1 * a1)
        inv = 1.0 / sp if sp > 0.0 else 0.0
        b0, b1, b2 = D2[p, 0], D2[p, 1], D2[p, 2]
        g = ((a0 * b0 + a2 * b2) + a1 * b1) * inv
        gi = g * inv
        e0, e1, e2 = b0 - gi * a0, b1 - gi * a1, b2 - gi * a2
        t0, t1 = D1[p, 3], D1[p, 4]
        S[p, 0], S[p, 1], S[p, 2] = sp, g, np.sqrt((e0 * e0 + e2 * e2) + e1 * e1)
        S[p, 3], S[p, 4], S[p, 5], S[p, 6] = t0, t1, D2[p, 3], D2[p, 4]
        # the speed bounds, each (vmax / rate)^2 where rate > 0 (else none), the least (NaN wins, as
        # with np.minimum): the feed and the tip's speed, the angles' feed, each angle's speed
        x = np.inf
        if sp > 0.0:
            tv = ft[pidx[p]] * speed_scale
            q = (tv if tv < tip_speed else tip_speed) * feed_margin / (sp if sp > 1e-300 else 1e-300)
            x = q * q
        rate = np.sqrt(t0 * t0 + t1 * t1)
        if rate > 0.0:
            q = fa[pidx[p]] * speed_scale * feed_margin / (rate if rate > 1e-300 else 1e-300)
            q = q * q
            x = x if (x < q or x != x) else q
        r0, r1 = abs(t0), abs(t1)
        rate = r0 if (r0 > r1 or r0 != r0) else r1
        if rate > 0.0:
            q = ang_fm / (rate if rate > 1e-300 else 1e-300)
            q = q * q
            x = x if (x < q or x != x) else q
        if p < mj:  # the joints' speeds
            rate = abs(QD[p, 0]) / jsm[0]
            for j in range(1, jsm.size):
                r0 = abs(QD[p, j]) / jsm[j]
                rate = rate if (rate > r0 or rate != rate) else r0
            if rate > 0.0:
                r0 = rate if rate > 1e-300 else 1e-300
                q = 1.0 / (r0 * r0)
                x = x if (x < q or x != x) else q
        xv[p] = x
    K = cps.size
    nj = c_joint.size
    P = K + 4 + 2 * nj
    R = 3 * P + 3
    cap = rows_guess * n + R  # grown when full
    outA, outB, outC = np.empty(cap), np.empty(cap), np.empty(cap)
    mvc = np.empty(n)
    count = np.zeros(n, np.int64)
    ar, br, cr = np.empty(R), np.empty(R), np.empty(R)
    c, b, v, G, H = np.empty(R), np.empty(R), np.empty(R), np.empty(R), np.empty(R)
    kind = np.zeros(R, np.int8)
    pos = 0
    for i in range(n):
        d = du[i]
        xflat = np.inf
        for w in range(3):
            p = i if w == 0 else (n + i if w == 1 else src[i])
            sh = w * d  # x at this point is x_i + sh w (at the start, the rows as they are)
            o = w * P
            sp, g, nrm = S[p, 0], S[p, 1], S[p, 2]
            for k in range(K):
                aa = sp * cps[k]
                bb = g * cps[k] + nrm * sps[k]
                xflat = _put_row(ar, br, cr, c, b, kind, o + k, (aa + sh * bb) if w else aa, bb, c_poly, xflat)
            o += K
            for j in range(2 + nj):  # rows +, - of each angle, then of each joint
                aa = S[p, 3 + j] if j < 2 else QD[p, j - 2]
                bb = S[p, 5 + j] if j < 2 else QDD[p, j - 2]
                cc = c_ang if j < 2 else c_joint[j - 2]
                xflat = _put_pair(ar, br, cr, c, b, kind, o + 2 * j, (aa + sh * bb) if w else aa, bb, cc, xflat)
        o = 3 * P
        q1 = xv[qrow[i]] if qrow[i] >= 0 else np.inf
        q3 = xv[qrow[i] + nq] if qrow[i] >= 0 else np.inf
        xflat = _put_row(ar, br, cr, c, b, kind, o, d, 1.0, xv[n + i], xflat)
        xflat = _put_row(ar, br, cr, c, b, kind, o + 1, 0.5 * d, 1.0, q1, xflat)
        xflat = _put_row(ar, br, cr, c, b, kind, o + 2, 1.5 * d, 1.0, q3, xflat)
        xs_out[i], xe_out[i] = xv[i], xv[src[i]]
        if pos + R > cap:
            cap = 2 * cap
            grownA, grownB, grownC = np.empty(cap), np.empty(cap), np.empty(cap)
            for j in range(pos):  # (by a loop: slice assignments here took 2 s more to compile)
                grownA[j], grownB[j], grownC[j] = outA[j], outB[j], outC[j]
            outA, outB, outC = grownA, grownB, grownC
        mvc[i], count[i] = _compact_one(ar, br, cr, R, xflat, xs_out[i], xe_out[i], d, c, b, kind, v, G, H,
                                        outA, outB, outC, pos)
        pos += count[i]
    return outA[:pos], outB[:pos], outC[:pos], mvc, count


def _put_row(ar, br, cr, c, b, kind, r, aa, bb, cc, xflat):  # pragma: no cover - compiled
    """Row r is ``aa w + bb x <= cc``: stored, its kind (1 upper, -1 lower, 0 flat) and, divided
    by its w coefficient, c and b; returns the bound of the flat rows so far, lowered by it."""
    ar[r], br[r], cr[r] = aa, bb, cc
    if aa > TINY:
        kind[r] = 1
        c[r] = cc / aa
        b[r] = bb / aa
    elif aa < -TINY:
        kind[r] = -1
        c[r] = cc / aa
        b[r] = bb / aa
    else:
        kind[r] = 0
        if bb > 0.0:
            q = cc / bb
            if q < xflat:
                xflat = q
    return xflat


def _put_pair(ar, br, cr, c, b, kind, r, aa, bb, cc, xflat):  # pragma: no cover - compiled
    """Rows r and r + 1, ``aa w + bb x <= cc`` and ``-aa w - bb x <= cc`` (:func:`_put_row`
    twice): the second's c and b are the first's negated and the same (IEEE division is exact
    under a sign change), one division each for both."""
    ar[r], br[r], cr[r] = aa, bb, cc
    ar[r + 1], br[r + 1], cr[r + 1] = -aa, -bb, cc
    if aa > TINY or aa < -TINY:
        k = 1 if aa > 0.0 else -1
        cq = cc / aa
        bq = bb / aa
        kind[r], c[r], b[r] = k, cq, bq
        kind[r + 1], c[r + 1], b[r + 1] = -k, -cq, bq
        return xflat
    kind[r] = 0
    kind[r + 1] = 0
    if bb > 0.0:
        q = cc / bb
        if q < xflat:
            xflat = q
    elif -bb > 0.0:
        q = cc / -bb
        if q < xflat:
            xflat = q
    return xflat


def _scaled(C, ptr, xmax0, scale, C_out, xmax_out):  # pragma: no cover - compiled
    """A repair's scaled problem (``topp._topp_kept``'s numpy, its reference): each interval's
    rows C * scale (C_out), and the node bounds xmax0 lowered to xmax0 * scale^2 of the interval
    after each node, then of the one before it (xmax_out)."""
    n1 = ptr.size - 1
    for i in range(n1):
        f = scale[i]
        for r in range(ptr[i], ptr[i + 1]):
            C_out[r] = C[r] * f
    for i in range(xmax0.size):
        xmax_out[i] = xmax0[i]
    for i in range(n1):
        w, c = xmax_out[i], xmax0[i] * (scale[i] * scale[i])
        xmax_out[i] = w if (w <= c or w != w) else c  # np.minimum
    for i in range(1, n1 + 1):
        w, c = xmax_out[i], xmax0[i] * (scale[i - 1] * scale[i - 1])
        xmax_out[i] = w if (w <= c or w != w) else c


#: Each kernel's one signature (its arguments' types; numba infers the result's), and what each
#: entry point calls (compiled first, on its first use: ``_numba.Kernels``).
_A, _I, _F2 = "float64[::1]", "int64[::1]", "float64[:, ::1]"
_KERNELS = Kernels(globals(), {
    "_newton_mvc": f"({_A}, {_A}, int8[::1], int64, float64)",
    "_compact_one": f"({_A}, {_A}, {_A}, int64, float64, float64, float64, float64, {_A}, {_A}, "
                    f"int8[::1], {_A}, {_A}, {_A}, {_A}, {_A}, {_A}, int64)",
    "_put_row": f"({_A}, {_A}, {_A}, {_A}, {_A}, int8[::1], int64, float64, float64, float64, float64)",
    "_put_pair": f"({_A}, {_A}, {_A}, {_A}, {_A}, int8[::1], int64, float64, float64, float64, float64)",
    "_compact_points": f"({_F2}, {_F2}, {_F2}, {_F2}, {_A}, {_A}, {_I}, int64, {_I}, {_I}, {_A}, {_A}, {_A}, "
                       f"float64, float64, float64, float64, {_A}, {_A}, {_A}, float64, float64, {_A}, int64)",
    "_node_bounds": f"({_A}, {_A}, {_A}, {_I}, {_A})",
    "_backward": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_forward": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_kernel": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64)",
    "_kernel_window": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_passes": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64, boolean)",
    "_scaled": f"({_A}, {_I}, {_A}, {_A}, {_A}, {_A})",
    "_node_bound_one": f"({_A}, {_A}, {_A}, int64, int64, float64, {_A}, {_A}, int8[::1])",
    "_back_marked": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, {_A}, boolean[::1], boolean[::1])",
    "_passes_update": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64, boolean, {_A}, {_A}, {_A}, {_A}, {_I}, "
                      "boolean)",
}, "the planner's kernels", calls={
    "_compact_points": ("_newton_mvc", "_compact_one", "_put_row", "_put_pair"),
    "_kernel": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_kernel_window": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_passes": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_passes_update": ("_newton_mvc", "_node_bound_one", "_back_marked"),
}, tiers={"_compact_points": 4.5e5})  # (bit for bit compact_rows: compiled once 450,000 intervals
# went through the reference, about the 3 s its compilation costs (2 s before the point quantities
# were made in it); the TOPP passes are not tiered: their reference agrees to 1e-10 only)
kernel = _KERNELS.get("_kernel")
kernel_window = _KERNELS.get("_kernel_window")
passes = _KERNELS.get("_passes")
scaled = _KERNELS.get("_scaled")
passes_update = _KERNELS.get("_passes_update")
compact_points = _KERNELS.get("_compact_points")
