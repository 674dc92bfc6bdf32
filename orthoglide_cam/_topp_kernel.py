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


def _kernel(A, B, C, du, xmax_in, x_start, x_end):  # pragma: no cover - compiled
    n1, R = A.shape
    n = n1 + 1
    xmax = xmax_in.copy()
    c = np.empty(R)
    b = np.empty(R)
    kind = np.zeros(R, np.int8)  # 1 upper, -1 lower, 0 flat
    # per interval: the speed bound from rows without w and from a non-empty w interval
    for i in range(n1):
        xm = xmax[i]
        for r in range(R):
            a = A[i, r]
            if a > TINY:
                kind[r] = 1
                c[r] = C[i, r] / a
                b[r] = B[i, r] / a
            elif a < -TINY:
                kind[r] = -1
                c[r] = C[i, r] / a
                b[r] = B[i, r] / a
            else:
                kind[r] = 0
                if B[i, r] > 0.0:
                    v = C[i, r] / B[i, r]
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
        for r in range(R):
            a = A[i, r]
            if a < -TINY:
                cl = C[i, r] / a
                bl = B[i, r] / a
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
        for r in range(R):
            a = A[i, r]
            if a > TINY:
                v = x + two * (C[i, r] - B[i, r] * x) / a
                if v < best:
                    best = v
        x = best if best > 0.0 else 0.0
        out[i + 1] = x
    return out


kernel = njit(cache=True, nogil=True)(_kernel) if njit is not None else None
