"""The sampling consistency's share at a block of samples (``Ratio.CONSISTENCY``) in one compiled
loop (numba), for speed: the operations of ``shares._consistency_numpy`` (the reference, used
where numba is missing, with ``engine="numpy"`` and in the tests), in the same order, so the same
values bit for bit, without the reference's arrays per intermediate quantity."""

from __future__ import annotations

import numpy as np

from .._numba import Kernels


def _consistency(V, A, qd, qdd, v0, a0, qd0, qdd0, half, inv_tip, inv_ang, inv_joint, inv_rule,
                 out):  # pragma: no cover - compiled
    """``out`` (n,): at each sample, the residual of the change of the tip's, the angles' and
    (qd, qdd (n, 5); (0, 5) without the joints) each joint's rate from the sample before (v0, a0,
    qd0, qdd0 (5,) before the first) against the trapezoid of the accelerations over the time
    between them (``half``: half of it, (n,)), as shares (the ``inv_*`` factors), the largest,
    times ``inv_rule``."""
    n = V.shape[0]
    joints = qd.shape[0] == n and n > 0
    for i in range(n):
        h = half[i]
        if i == 0:
            r0 = (V[i, 0] - v0[0]) - (a0[0] + A[i, 0]) * h
            r1 = (V[i, 1] - v0[1]) - (a0[1] + A[i, 1]) * h
            r2 = (V[i, 2] - v0[2]) - (a0[2] + A[i, 2]) * h
            r3 = (V[i, 3] - v0[3]) - (a0[3] + A[i, 3]) * h
            r4 = (V[i, 4] - v0[4]) - (a0[4] + A[i, 4]) * h
        else:
            r0 = (V[i, 0] - V[i - 1, 0]) - (A[i - 1, 0] + A[i, 0]) * h
            r1 = (V[i, 1] - V[i - 1, 1]) - (A[i - 1, 1] + A[i, 1]) * h
            r2 = (V[i, 2] - V[i - 1, 2]) - (A[i - 1, 2] + A[i, 2]) * h
            r3 = (V[i, 3] - V[i - 1, 3]) - (A[i - 1, 3] + A[i, 3]) * h
            r4 = (V[i, 4] - V[i - 1, 4]) - (A[i - 1, 4] + A[i, 4]) * h
        tip = np.sqrt((r0 * r0 + r2 * r2) + r1 * r1) * inv_tip  # einsum's order: x^2 + z^2 first
        p, q = abs(r3), abs(r4)
        ang = (p if (p >= q or p != p) else q) * inv_ang  # np.maximum: NaN stays
        m = tip if (tip >= ang or tip != tip) else ang
        if joints:
            w = 0.0
            for j in range(5):
                if i == 0:
                    r = (qd[i, j] - qd0[j]) - (qdd0[j] + qdd[i, j]) * h
                else:
                    r = (qd[i, j] - qd[i - 1, j]) - (qdd[i - 1, j] + qdd[i, j]) * h
                v = abs(r) * inv_joint[j]
                w = v if j == 0 else (w if (w >= v or w != w) else v)
            m = m if (m >= w or m != m) else w
        out[i] = m * inv_rule


_A, _M = "float64[::1]", "float64[:, ::1]"
#: Tiered (``_numba``), like the other sample checks' kernels.
_KERNELS = Kernels(globals(), {
    "_consistency": f"({_M}, {_M}, {_M}, {_M}, {_A}, {_A}, {_A}, {_A}, {_A}, float64, float64, {_A}, float64, {_A})",
}, "the sampling consistency's kernel", tiers={"_consistency": 3e6})
consistency = _KERNELS.get("_consistency")
