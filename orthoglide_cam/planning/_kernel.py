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
            elif kind[r] < 0:  # (a lower row)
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


def _compact_points(D1, D2, QD, QDD, ft, fa, pidx, n, src, qrow, du, xs_out, xe_out, speed_scale, tip_speed,
                    feed_margin, ang_fm, jsm, cps, sps, c_poly, c_ang, c_joint, rows_guess):  # pragma: no cover - compiled
    """The compacted rows of n intervals, made here from the path's derivatives at the evaluated
    points: D1, D2 (m, 5), X' and X'' of the points (start of interval i at i, its middle at
    n + i, its end at src[i], the quarters of the blends' intervals at qrow[i] and qrow[i] +
    nq, nq = count of qrow >= 0, the last 2 nq points; -1 elsewhere), the joints' q', q'' (QD,
    QDD: rows of the first points, none without joints); ft, fa, pidx: the primitives' feeds and
    each point's primitive. First, per point, what :func:`orthoglide_cam.planning.grid._point_scalars`
    computes (the same operations in the same order, so the same values) and its speed bound (the
    quarters' without the joints, as ``grid._feed_bound``); then the rows of
    :func:`~.grid._point_rows`, in the same order, compacted as :func:`~.compaction.compact_rows`
    does (into arrays made for rows_guess rows per interval, grown when full). Fills xs_out,
    xe_out (n,): the speed bounds at each interval's start and end; returns the kept rows end to
    end, the acceleration's speed limit and the count of rows kept per interval.

    One function, with no call in its loops but the rare Newton's: a compiled function's array
    arguments are counted in and out (atomically) at every call, which cost more than the rows'
    arithmetic when the rows were put and compacted by calls (and so do arrays bound again in a
    loop: the output's, grown out of the loop over intervals)."""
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
        t0, t1 = D1[p, 3], D1[p, 4]
        if p < m - 2 * nq:  # (the quarters have only a speed bound)
            inv = 1.0 / sp if sp > 0.0 else 0.0
            b0, b1, b2 = D2[p, 0], D2[p, 1], D2[p, 2]
            g = ((a0 * b0 + a2 * b2) + a1 * b1) * inv
            gi = g * inv
            e0, e1, e2 = b0 - gi * a0, b1 - gi * a1, b2 - gi * a2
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
    # an interval's rows ``A w + B x <= C``, split by kind, each kind in row order: the upper
    # (A > TINY) and the lower (A < -TINY) ones' A, B, C, c = C / A, b = B / A, v = c - b xhi and
    # row; the lower ones' backward-pass line G K - H at K = 0 and k1 (NaN: none); the flat rows
    # only bound x (xflat)
    uA, uB, uC, uc, ub, uv = np.empty(R), np.empty(R), np.empty(R), np.empty(R), np.empty(R), np.empty(R)
    lA, lB, lC, lc, lb, lv = np.empty(R), np.empty(R), np.empty(R), np.empty(R), np.empty(R), np.empty(R)
    lf0, lf1 = np.empty(R), np.empty(R)
    ur, lr, ku, kl = np.empty(R, np.int64), np.empty(R, np.int64), np.empty(R, np.int64), np.empty(R, np.int64)
    kfu, kfl = np.empty(R, np.int64), np.empty(R, np.int64)  # kept or not
    nc, nb, nk = np.empty(R), np.empty(R), np.zeros(R, np.int8)  # Newton's rows
    pos = 0
    i0 = 0
    while i0 < n:
        stop = n
        for i in range(i0, n):
            if pos + R > cap:
                stop = i
                break
            d = du[i]
            xflat = np.inf
            nu = 0
            nl = 0
            for w in range(3):  # the start, the middle, the end (x = x_i + sh w there)
                p = i if w == 0 else (n + i if w == 1 else src[i])
                sh = w * d
                o = w * P
                sp, g, nrm = S[p, 0], S[p, 1], S[p, 2]
                for k in range(K):  # the polygon's edges
                    aa = sp * cps[k]
                    bb = g * cps[k] + nrm * sps[k]
                    if w:
                        aa = aa + sh * bb
                    if aa > TINY:
                        uA[nu], uB[nu], uC[nu], uc[nu], ub[nu], ur[nu] = aa, bb, c_poly, c_poly / aa, bb / aa, o + k
                        nu += 1
                    elif aa < -TINY:
                        lA[nl], lB[nl], lC[nl], lc[nl], lb[nl], lr[nl] = aa, bb, c_poly, c_poly / aa, bb / aa, o + k
                        nl += 1
                    elif bb > 0.0:
                        q = c_poly / bb
                        if q < xflat:
                            xflat = q
                o += K
                for j in range(2 + nj):  # rows +, - of each angle, then of each joint
                    r = o + 2 * j
                    aa = S[p, 3 + j] if j < 2 else QD[p, j - 2]
                    bb = S[p, 5 + j] if j < 2 else QDD[p, j - 2]
                    cc = c_ang if j < 2 else c_joint[j - 2]
                    if w:
                        aa = aa + sh * bb
                    if aa > TINY or aa < -TINY:
                        # the second row -aa w - bb x <= cc has c and b the first's negated and the
                        # same (IEEE division is exact under a sign change): one division each
                        cq = cc / aa
                        bq = bb / aa
                        if aa > 0.0:
                            uA[nu], uB[nu], uC[nu], uc[nu], ub[nu], ur[nu] = aa, bb, cc, cq, bq, r
                            lA[nl], lB[nl], lC[nl], lc[nl], lb[nl], lr[nl] = -aa, -bb, cc, -cq, bq, r + 1
                        else:
                            uA[nu], uB[nu], uC[nu], uc[nu], ub[nu], ur[nu] = -aa, -bb, cc, -cq, bq, r + 1
                            lA[nl], lB[nl], lC[nl], lc[nl], lb[nl], lr[nl] = aa, bb, cc, cq, bq, r
                        nu += 1
                        nl += 1
                    elif bb > 0.0:
                        q = cc / bb
                        if q < xflat:
                            xflat = q
                    elif -bb > 0.0:
                        q = cc / -bb
                        if q < xflat:
                            xflat = q
            o = 3 * P
            for k in range(3):  # the speed bounds at the middle and the quarters: d w + x <= xv
                if k == 0:
                    aa, cc = d, xv[n + i]
                elif k == 1:
                    aa, cc = 0.5 * d, (xv[qrow[i]] if qrow[i] >= 0 else np.inf)
                else:
                    aa, cc = 1.5 * d, (xv[qrow[i] + nq] if qrow[i] >= 0 else np.inf)
                if aa > TINY:
                    uA[nu], uB[nu], uC[nu], uc[nu], ub[nu], ur[nu] = aa, 1.0, cc, cc / aa, 1.0 / aa, o + k
                    nu += 1
                elif aa < -TINY:
                    lA[nl], lB[nl], lC[nl], lc[nl], lb[nl], lr[nl] = aa, 1.0, cc, cc / aa, 1.0 / aa, o + k
                    nl += 1
                else:
                    q = cc / 1.0
                    if q < xflat:
                        xflat = q
            xs_i, xe_i = xv[i], xv[src[i]]
            xs_out[i], xe_out[i] = xs_i, xe_i
            # compaction (the rules of compaction.compact_rows): each envelope's extreme rows at x = 0
            # and x = xhi (upper: min of c - b x; lower: max), and those of the lines G K - H of the
            # lower rows, K in [0, k1] (the first on ties, as np.argmin; NaN never)
            xhi = xs_i
            if xflat < xhi:
                xhi = xflat
            if xhi > 1e6:
                xhi = 1e6
            two = 2.0 * d
            k1 = xe_i if xe_i < 1e6 else 1e6
            for j in range(nu):
                uv[j] = uc[j] - ub[j] * xhi
            for j in range(nl):
                cj = lc[j]
                bj = lb[j]
                lv[j] = cj - bj * xhi
                alpha = 1.0 - two * bj
                ok = alpha > 0.0
                den = alpha if ok else 1.0
                G = 1.0 / den
                H = two * cj / den
                lf0[j] = -H if ok else np.nan
                lf1[j] = (G * k1 - H) if ok else np.nan
            up_c, iu0, up_v, iu1 = np.inf, -1, np.inf, -1
            for j in range(nu):
                cj = uc[j]
                q = uv[j]
                if cj < up_c:
                    up_c, iu0 = cj, j
                if q < up_v:
                    up_v, iu1 = q, j
            lo_c, il0, lo_v, il1 = -np.inf, -1, -np.inf, -1
            g0, ig0, g1, ig1 = np.inf, -1, np.inf, -1
            for j in range(nl):
                cj = lc[j]
                q = lv[j]
                if cj > lo_c:
                    lo_c, il0 = cj, j
                if q > lo_v:
                    lo_v, il1 = q, j
                f0 = lf0[j]
                f1 = lf1[j]
                if f0 < g0:
                    g0, ig0 = f0, j
                if f1 < g1:
                    g1, ig1 = f1, j
            # the acceleration's speed limit: where the w interval at xhi is empty, Newton from there
            # (on the upper rows, then the lower: each envelope sees its rows in row order)
            mvc_i = xflat
            if iu1 >= 0 and il1 >= 0 and up_v - lo_v < 0.0 and lb[il1] - ub[iu1] < 0.0:
                for j in range(nu):
                    nc[j], nb[j], nk[j] = uc[j], ub[j], 1
                for j in range(nl):
                    nc[nu + j], nb[nu + j], nk[nu + j] = lc[j], lb[j], -1
                x, moved = _newton_mvc(nc, nb, nk, nu + nl, xhi)
                if moved and x < xflat:
                    mvc_i = x
            # keep a row where it may be on an envelope that a pass reads (exact, see _keep_envelope),
            # then the kept rows of both kinds in row order
            ua1 = uv[iu0] if iu0 >= 0 else 0.0
            uct = uc[iu1] if iu1 >= 0 else 0.0
            la1 = lv[il0] if il0 >= 0 else 0.0
            lct = lc[il1] if il1 >= 0 else 0.0
            ga1 = lf1[ig0] if ig0 >= 0 else 0.0
            gb0 = lf0[ig1] if ig1 >= 0 else 0.0
            for j in range(nu):  # (the tests in loops of their own, which are vectorized)
                kfu[j] = ((uv[j] <= ua1) & (uc[j] <= uct)) | (j == iu0) | (j == iu1)
            for j in range(nl):
                kfl[j] = (((lv[j] >= la1) & (lc[j] >= lct)) | (j == il0) | (j == il1)
                          | ((lf1[j] <= ga1) & (lf0[j] <= gb0)) | (j == ig0) | (j == ig1))
            mu = 0
            for j in range(nu):
                ku[mu] = j
                mu += kfu[j]
            ml = 0
            for j in range(nl):
                kl[ml] = j
                ml += kfl[j]
            a = 0
            e = 0
            m = 0
            while a < mu or e < ml:
                if e >= ml or (a < mu and ur[ku[a]] < lr[kl[e]]):
                    j = ku[a]
                    outA[pos + m], outB[pos + m], outC[pos + m] = uA[j], uB[j], uC[j]
                    a += 1
                else:
                    j = kl[e]
                    outA[pos + m], outB[pos + m], outC[pos + m] = lA[j], lB[j], lC[j]
                    e += 1
                m += 1
            mvc[i], count[i] = mvc_i, m
            pos += m
        i0 = stop
        if stop < n:
            cap = 2 * cap
            grownA, grownB, grownC = np.empty(cap), np.empty(cap), np.empty(cap)
            for j in range(pos):  # (by a loop: slice assignments here took 2 s more to compile)
                grownA[j], grownB[j], grownC[j] = outA[j], outB[j], outC[j]
            outA, outB, outC = grownA, grownB, grownC
    return outA[:pos], outB[:pos], outC[:pos], mvc, count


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


def _splice_rows(ptr, seg_start, A, B, C, A2, B2, C2, outA, outB, outC):  # pragma: no cover - compiled
    """A refinement's rows (``grid.refine_problem``, its numpy the reference): output interval j's
    rows ``out[ptr[j]:ptr[j + 1]]`` are copied from ``seg_start[j]`` on in the old rows (A, B, C)
    followed by the new ones (A2, B2, C2), as if the two were joined: the same values, without
    the joined copies and the gathers over every row."""
    n_old = A.size
    for j in range(ptr.size - 1):
        p, s = ptr[j], seg_start[j]
        m = ptr[j + 1] - p
        if s >= n_old:
            s -= n_old
            for r in range(m):
                outA[p + r], outB[p + r], outC[p + r] = A2[s + r], B2[s + r], C2[s + r]
        else:
            for r in range(m):
                outA[p + r], outB[p + r], outC[p + r] = A[s + r], B[s + r], C[s + r]


#: Each kernel's one signature (its arguments' types; numba infers the result's), and what each
#: entry point calls (compiled first, on its first use: ``_numba.Kernels``).
_A, _I, _F2 = "float64[::1]", "int64[::1]", "float64[:, ::1]"
_KERNELS = Kernels(globals(), {
    "_newton_mvc": f"({_A}, {_A}, int8[::1], int64, float64)",
    "_compact_points": f"({_F2}, {_F2}, {_F2}, {_F2}, {_A}, {_A}, {_I}, int64, {_I}, {_I}, {_A}, {_A}, {_A}, "
                       f"float64, float64, float64, float64, {_A}, {_A}, {_A}, float64, float64, {_A}, int64)",
    "_node_bounds": f"({_A}, {_A}, {_A}, {_I}, {_A})",
    "_backward": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_forward": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_kernel": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64)",
    "_kernel_window": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64)",
    "_passes": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64, boolean)",
    "_scaled": f"({_A}, {_I}, {_A}, {_A}, {_A}, {_A})",
    "_splice_rows": f"({_I}, {_I}, {_A}, {_A}, {_A}, {_A}, {_A}, {_A}, {_A}, {_A}, {_A})",
    "_node_bound_one": f"({_A}, {_A}, {_A}, int64, int64, float64, {_A}, {_A}, int8[::1])",
    "_back_marked": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, {_A}, boolean[::1], boolean[::1])",
    "_passes_update": f"({_A}, {_A}, {_A}, {_I}, {_A}, {_A}, float64, float64, boolean, {_A}, {_A}, {_A}, {_A}, {_I}, "
                      "boolean)",
}, "the planner's kernels", calls={
    "_compact_points": ("_newton_mvc",),
    "_kernel": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_kernel_window": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_passes": ("_newton_mvc", "_node_bound_one", "_node_bounds", "_backward", "_forward"),
    "_passes_update": ("_newton_mvc", "_node_bound_one", "_back_marked"),
}, tiers={"_compact_points": 4.5e5, "_splice_rows": 2e6})  # (bit for bit compact_rows: compiled once 450,000 intervals
# went through the reference, about the 3 s its compilation costs (2 s before the point quantities
# were made in it); a refinement's splice once 2,000,000 rows went through its numpy, about its
# compilation's time; the TOPP passes are not tiered: their reference agrees to 1e-10 only)
kernel = _KERNELS.get("_kernel")
kernel_window = _KERNELS.get("_kernel_window")
passes = _KERNELS.get("_passes")
scaled = _KERNELS.get("_scaled")
passes_update = _KERNELS.get("_passes_update")
compact_points = _KERNELS.get("_compact_points")
splice_rows = _KERNELS.get("_splice_rows")
