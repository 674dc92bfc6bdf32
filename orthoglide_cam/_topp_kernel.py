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


def _kernel(A, B, C, ptr, du, xmax_in, x_start, x_end):  # pragma: no cover - compiled
    """Rows of interval i are ``A[ptr[i]:ptr[i + 1]]`` (and B, C): compressed, as compacted."""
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
    # per interval: the speed bound from rows without w and from a non-empty w interval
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
        # x* = largest x in [0, xm] with max_lower(c - b x) <= min_upper(c - b x): Newton from xm
        x = xm if xm < 1e6 else 1e6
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
            x = x - g / slope
            if x <= 0.0:
                x = 0.0
                break
        if x < xm:
            xm = x
        xmax[i] = xm if xm > 0.0 else 0.0
    if xmax[n - 1] < 0.0:
        xmax[n - 1] = 0.0
    # backward pass
    K = np.empty(n)
    k = x_end if x_end < xmax[n - 1] else xmax[n - 1]
    K[n - 1] = k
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
    # forward pass
    out = np.empty(n)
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


def _compact(A, B, C, xs, xe, du):  # pragma: no cover - compiled
    """Compiled :func:`orthoglide_cam.planning._compact_rows` (same rules, same result)."""
    n, R = A.shape
    Ac = np.zeros((n, R))
    Bc = np.zeros((n, R))
    Cc = np.ones((n, R))
    mvc = np.empty(n)
    c = np.empty(R)
    b = np.empty(R)
    kind = np.zeros(R, np.int8)
    keep = np.zeros(R, np.bool_)
    G = np.empty(R)
    H = np.empty(R)
    width = 1
    count = np.zeros(n, np.int64)
    for i in range(n):
        xflat = np.inf
        for r in range(R):
            a = A[i, r]
            keep[r] = False
            if a > TINY:
                kind[r] = 1
            elif a < -TINY:
                kind[r] = -1
            else:
                kind[r] = 0
                if B[i, r] > 0.0:
                    v = C[i, r] / B[i, r]
                    if v < xflat:
                        xflat = v
            if kind[r] != 0:
                c[r] = C[i, r] / a
                b[r] = B[i, r] / a
        xhi = xs[i]
        if xflat < xhi:
            xhi = xflat
        if xhi > 1e6:
            xhi = 1e6
        # the acceleration's speed limit: Newton on g(x) = min_upper - max_lower from xhi
        x = xhi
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
                x = 0.0
                break
        mvc[i] = x if (moved and x < xflat) else xflat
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
        two = 2.0 * du[i]
        k1 = xe[i] if xe[i] < 1e6 else 1e6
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
                Ac[i, m] = A[i, r]
                Bc[i, m] = B[i, r]
                Cc[i, m] = C[i, r]
                m += 1
        count[i] = m
        if m > width:
            width = m
    return Ac[:, :width].copy(), Bc[:, :width].copy(), Cc[:, :width].copy(), mvc, count


kernel = njit(cache=True, nogil=True)(_kernel) if njit is not None else None
compact = njit(cache=True, nogil=True)(_compact) if njit is not None else None
