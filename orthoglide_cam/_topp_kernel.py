"""The reachability passes as one compiled loop (numba), for speed.

Same mathematics as :func:`orthoglide_cam.planning.topp_numpy` (the reference, used when numba is
missing and in the tests that compare the two): rows ``A w + B x_i <= C`` per interval, speed
bounds ``xmax`` per node; the largest ``x`` with a non-empty ``w`` interval, a backward pass of
controllable ``x``, a forward pass taking the largest admissible ``w``. The passes are sequential
by nature (each step needs the previous one), which is why they are compiled rather than
vectorized; numba compiles them once and caches the machine code next to this file.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised by the import itself
    from numba import njit
except ImportError:  # pragma: no cover
    njit = None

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
            elif kind[r] == -1:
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
        xm = xmax[i]
        p0 = ptr[i]
        R = ptr[i + 1] - p0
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
        # x* = largest x in [0, xm] with max_lower(c - b x) <= min_upper(c - b x)
        x, _moved = _newton_mvc(c, b, kind, R, xm if xm < 1e6 else 1e6)
        if x < xm:
            xm = x
        xmax[i] = xm if xm > 0.0 else 0.0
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


def _compact_one(a_row, b_row, c_row, R, xs_i, xe_i, du_i, c, b, kind, keep, G, H, outA, outB, outC, i):
    """Compact the R rows of one interval into row i of outA/outB/outC; returns (mvc, count)."""
    xflat = np.inf
    for r in range(R):
        a = a_row[r]
        keep[r] = False
        if a > TINY:
            kind[r] = 1
        elif a < -TINY:
            kind[r] = -1
        else:
            kind[r] = 0
            if b_row[r] > 0.0:
                v = c_row[r] / b_row[r]
                if v < xflat:
                    xflat = v
        if kind[r] != 0:
            c[r] = c_row[r] / a
            b[r] = b_row[r] / a
    xhi = xs_i
    if xflat < xhi:
        xhi = xflat
    if xhi > 1e6:
        xhi = 1e6
    # the acceleration's speed limit
    x, moved = _newton_mvc(c, b, kind, R, xhi)
    mvc = x if (moved and x < xflat) else xflat
    # envelopes: upper min of (c - b x), lower max of (c - b x), on [0, xhi]
    for side in (1, -1):
        ia = -1
        ib = -1
        fa0 = np.inf
        fb1 = np.inf
        for r in range(R):
            if kind[r] == side:
                f0 = side * c[r]
                f1 = side * (c[r] - b[r] * xhi)
                if f0 < fa0:
                    fa0 = f0
                    ia = r
                if f1 < fb1:
                    fb1 = f1
                    ib = r
        if ia < 0:
            continue
        fa1 = side * (c[ia] - b[ia] * xhi)
        fb0 = side * c[ib]
        for r in range(R):
            if kind[r] == side:
                f0 = side * c[r]
                f1 = side * (c[r] - b[r] * xhi)
                if (f1 <= fa1 and f0 <= fb0) or r == ia or r == ib:
                    keep[r] = True
    # the backward pass's lines G K - H of the lower rows, K in [0, xe]
    two = 2.0 * du_i
    k1 = xe_i if xe_i < 1e6 else 1e6
    ia = -1
    ib = -1
    fa0 = np.inf
    fb1 = np.inf
    for r in range(R):
        G[r] = 0.0
        if kind[r] == -1:
            alpha = 1.0 - two * b[r]
            if alpha > 0.0:
                G[r] = 1.0 / alpha
                H[r] = two * c[r] / alpha
                f0 = -H[r]
                f1 = G[r] * k1 - H[r]
                if f0 < fa0:
                    fa0 = f0
                    ia = r
                if f1 < fb1:
                    fb1 = f1
                    ib = r
    if ia >= 0:
        fa1 = G[ia] * k1 - H[ia]
        fb0 = -H[ib]
        for r in range(R):
            if G[r] > 0.0:
                f0 = -H[r]
                f1 = G[r] * k1 - H[r]
                if (f1 <= fa1 and f0 <= fb0) or r == ia or r == ib:
                    keep[r] = True
    m = 0
    for r in range(R):
        if keep[r]:
            outA[i, m] = a_row[r]
            outB[i, m] = b_row[r]
            outC[i, m] = c_row[r]
            m += 1
    return mvc, m


def _compact(A, B, C, xs, xe, du):  # pragma: no cover - compiled
    """Compiled :func:`orthoglide_cam.planning._compact_rows` (same rules, same result)."""
    n, R = A.shape
    outA, outB, outC = np.zeros((n, R)), np.zeros((n, R)), np.ones((n, R))
    mvc = np.empty(n)
    count = np.zeros(n, np.int64)
    c, b, G, H = np.empty(R), np.empty(R), np.empty(R), np.empty(R)
    kind = np.zeros(R, np.int8)
    keep = np.zeros(R, np.bool_)
    width = 1
    for i in range(n):
        mvc[i], count[i] = _compact_one(A[i], B[i], C[i], R, xs[i], xe[i], du[i], c, b, kind, keep, G, H,
                                        outA, outB, outC, i)
        if count[i] > width:
            width = count[i]
    return outA[:, :width].copy(), outB[:, :width].copy(), outC[:, :width].copy(), mvc, count


def _compact_points(PA, PB, PC, pxv, n, src, q1, q3, du, xs, xe):  # pragma: no cover - compiled
    """The same, reading each interval's rows straight from the evaluated points: start point i,
    middle n + i, end src[i] (x there is x_i + du w and x_i + 2 du w), and the speed bounds at
    the middle and the quarters; no (n, rows) arrays are formed."""
    P = PA.shape[1]
    R = 3 * P + 3
    outA, outB, outC = np.zeros((n, R)), np.zeros((n, R)), np.ones((n, R))
    mvc = np.empty(n)
    count = np.zeros(n, np.int64)
    ar, br, cr = np.empty(R), np.empty(R), np.empty(R)
    c, b, G, H = np.empty(R), np.empty(R), np.empty(R), np.empty(R)
    kind = np.zeros(R, np.int8)
    keep = np.zeros(R, np.bool_)
    width = 1
    for i in range(n):
        d = du[i]
        m_ = n + i
        e = src[i]
        for k in range(P):
            ar[k], br[k], cr[k] = PA[i, k], PB[i, k], PC[i, k]
            ar[P + k], br[P + k], cr[P + k] = PA[m_, k] + d * PB[m_, k], PB[m_, k], PC[m_, k]
            ar[2 * P + k], br[2 * P + k], cr[2 * P + k] = PA[e, k] + 2.0 * d * PB[e, k], PB[e, k], PC[e, k]
        ar[3 * P], br[3 * P], cr[3 * P] = d, 1.0, pxv[m_]
        ar[3 * P + 1], br[3 * P + 1], cr[3 * P + 1] = 0.5 * d, 1.0, q1[i]
        ar[3 * P + 2], br[3 * P + 2], cr[3 * P + 2] = 1.5 * d, 1.0, q3[i]
        mvc[i], count[i] = _compact_one(ar, br, cr, R, xs[i], xe[i], d, c, b, kind, keep, G, H, outA, outB, outC, i)
        if count[i] > width:
            width = count[i]
    return outA[:, :width].copy(), outB[:, :width].copy(), outC[:, :width].copy(), mvc, count


if njit is not None:
    _newton_mvc = njit(cache=True, nogil=True)(_newton_mvc)
    _compact_one = njit(cache=True, nogil=True)(_compact_one)
    _node_bounds = njit(cache=True, nogil=True)(_node_bounds)
    _backward = njit(cache=True, nogil=True)(_backward)
    _forward = njit(cache=True, nogil=True)(_forward)
kernel = njit(cache=True, nogil=True)(_kernel) if njit is not None else None
kernel_window = njit(cache=True, nogil=True)(_kernel_window) if njit is not None else None
compact = njit(cache=True, nogil=True)(_compact) if njit is not None else None
compact_points = njit(cache=True, nogil=True)(_compact_points) if njit is not None else None
