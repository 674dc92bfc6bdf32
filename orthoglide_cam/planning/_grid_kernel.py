"""The jerk bounds' range minimum (:func:`orthoglide_cam.planning.jerk.erode`) as a compiled loop.

The same sparse table of minima as the numpy reference (``jerk._range_min_numpy``, kept for the
tests and where numba is missing): level k holds the least of every run of 2^k values, and a
range [lo, hi] of length L is the least of the two runs of 2^floor(log2 L) that cover it. Minima
are exact, so the two give the same values to the last bit; here one table is kept and lowered in
place level by level, the nodes answered in the order of their levels (counting sort), without
the reference's per-level temporaries.
"""

from __future__ import annotations

import numpy as np

from .._numba import Kernels


def _range_min(src, lo, hi):  # pragma: no cover - compiled
    """Least of ``src[lo[i]:hi[i] + 1]`` (``lo <= hi``) for each i, as ``np.minimum`` takes it
    (NaN wins): (n,)."""
    n = src.size
    out = np.empty(n)
    level = np.empty(n, np.int64)
    top = 0
    for i in range(n):
        span = hi[i] - lo[i] + 1
        k = 0
        while (2 << k) <= span:
            k += 1
        level[i] = k
        if k > top:
            top = k
    start = np.zeros(top + 2, np.int64)  # nodes of level k: order[start[k]:start[k + 1]]
    for i in range(n):
        start[level[i] + 1] += 1
    for k in range(top + 1):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[level[i]]] = i
        fill[level[i]] += 1
    table = src.copy()
    width = 1
    for k in range(top + 1):
        for t in range(start[k], start[k + 1]):
            i = order[t]
            a, b = table[lo[i]], table[hi[i] - width + 1]
            out[i] = a if (a < b or a != a) else b
        if k < top:  # the next level, in place: table[j] = min of src[j:j + 2 width]
            for j in range(n - 2 * width + 1):
                a, b = table[j], table[j + width]
                table[j] = a if (a < b or a != a) else b
            width *= 2
    return out


def _erode(u, x, radius, breaks):  # pragma: no cover - compiled
    """:func:`orthoglide_cam.planning.jerk.erode` (its numpy code the reference): each node's range
    ``[u - radius, u + radius]`` found by galloping out from the node before's (the same indices
    as numpy's searchsorted there), clipped to its section between the ``breaks``, whose ends bound
    only themselves; then the range minima, and the least of those and x."""
    n = u.size
    lo = np.empty(n, np.int64)
    hi = np.empty(n, np.int64)
    src = x.copy()
    src[0] = np.inf
    src[n - 1] = np.inf
    for j in range(breaks.size):
        src[breaks[j]] = np.inf
    k = 0  # breaks at or before node i
    ga, gb = 0, 1  # (the node before's searches: this one's guesses)
    for i in range(n):
        while k < breaks.size and breaks[k] <= i:
            k += 1
        first = breaks[k - 1] if k > 0 else 0
        last = breaks[k] if k < breaks.size else n - 1
        ga = _left(u, u[i] - radius[i], i, ga)
        gb = _right(u, u[i] + radius[i], i, gb)
        a, b = ga, gb - 1
        a = a if a > first else first
        b = b if b < last else last
        lo[i] = a
        hi[i] = b if b > a else a
    out = _range_min(src, lo, hi)
    for i in range(n):
        a, b = out[i], x[i]
        out[i] = a if (a < b or a != a) else b
    return out


def _left(u, v, i, g):  # pragma: no cover - compiled
    """``np.searchsorted(u, v, side="left")`` for a v <= u[i] (or NaN): the first j with
    ``u[j] >= v``, searched for from the guess g (clipped to [0, i]; the node before's, whose
    range starts near this one's) by doubling steps, down or up, then by bisection."""
    if not u[i] >= v:  # NaN: numpy sorts it last
        return u.size if v != v else i + 1
    j = g if g < i else i
    if j < 0:
        j = 0
    step = 1
    if u[j] >= v:  # at or before the guess
        top = j  # u[top] >= v
        while top - step >= 0 and u[top - step] >= v:
            top -= step
            step *= 2
        low = top - step if top - step >= 0 else -1  # u[low] < v (or the start)
    else:  # after it (at most i)
        low = j
        while low + step < i and u[low + step] < v:
            low += step
            step *= 2
        top = low + step if low + step < i else i
    while top - low > 1:
        mid = (low + top) // 2
        if u[mid] >= v:
            top = mid
        else:
            low = mid
    return top


def _right(u, v, i, g):  # pragma: no cover - compiled
    """``np.searchsorted(u, v, side="right")`` for a v >= u[i]: the first j with ``u[j] > v``,
    searched for from the guess g (clipped to [i + 1, n]) as :func:`_left`."""
    n = u.size
    if v != v:
        return n
    if u[i] > v:
        return i
    j = g if g > i + 1 else i + 1
    if j > n:
        j = n
    step = 1
    if j < n and not u[j] > v:  # after the guess
        low = j  # u[low] <= v
        while low + step < n and u[low + step] <= v:
            low += step
            step *= 2
        top = low + step if low + step < n else n  # u[top] > v (or the end)
    else:  # at or before it (after i: u[i] <= v)
        top = j
        while top - step > i and u[top - step] > v:
            top -= step
            step *= 2
        low = top - step if top - step > i else i
    while top - low > 1:
        mid = (low + top) // 2
        if u[mid] <= v:
            low = mid
        else:
            top = mid
    return top


def _jerk_worst(D2, Q2, end, inv, tip_den, ang_den, joint_den):  # pragma: no cover - compiled
    """The jerk bound's largest share per unit of speed cubed of each interval
    (:func:`orthoglide_cam.planning.jerk.jerk_speed_bound`'s numpy code, the same operations):
    the second derivatives' differences between each interval's start (row i of D2, Q2) and end
    (row end[i]) over its length (inv = 1/du), the tip's norm, the angles' and the joints' largest
    (Q2 empty: no joints), each over its denominator."""
    n = inv.size
    out = np.empty(n)
    nj = Q2.shape[0]
    for i in range(n):
        e = end[i]
        w = inv[i]
        d0 = (D2[e, 0] - D2[i, 0]) * w
        d1 = (D2[e, 1] - D2[i, 1]) * w
        d2 = (D2[e, 2] - D2[i, 2]) * w
        a = abs((D2[e, 3] - D2[i, 3]) * w)
        b = abs((D2[e, 4] - D2[i, 4]) * w)
        t = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2) / tip_den
        g = (a if (a > b or a != a) else b) / ang_den
        worst = t if (t > g or t != t) else g
        if nj:
            q = abs(Q2[e, 0] - Q2[i, 0]) * w / joint_den[0]
            for j in range(1, joint_den.size):
                r = abs(Q2[e, j] - Q2[i, j]) * w / joint_den[j]
                q = q if (q > r or q != q) else r
            worst = worst if (worst > q or worst != worst) else q
        out[i] = worst
    return out


_I, _A = "int64[::1]", "float64[::1]"
#: Tiered (``_numba``): each compiled once its reference has taken about as many nodes as it takes
#: in the kernel's compile time.
_KERNELS = Kernels(globals(), {
    "_range_min": f"({_A}, {_I}, {_I})",
    "_left": f"({_A}, float64, int64, int64)",
    "_right": f"({_A}, float64, int64, int64)",
    "_erode": f"({_A}, {_A}, {_A}, {_I})",
    "_jerk_worst": f"(float64[:, ::1], float64[:, ::1], {_I}, {_A}, float64, float64, {_A})",
}, "the jerk bounds' kernels", calls={"_erode": ("_range_min", "_left", "_right")},
    tiers={"_erode": 2e6, "_jerk_worst": 2e6})
erode = _KERNELS.get("_erode")
jerk_worst = _KERNELS.get("_jerk_worst")
