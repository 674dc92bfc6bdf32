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


_I = "int64[::1]"
#: Tiered (``_numba``): compiled once the reference has taken about as many nodes as it takes in
#: the kernel's compile time.
_KERNELS = Kernels(globals(), {"_range_min": f"(float64[::1], {_I}, {_I})"}, "the jerk bounds' kernel",
                   tiers={"_range_min": 4e6})
range_min = _KERNELS.get("_range_min")
