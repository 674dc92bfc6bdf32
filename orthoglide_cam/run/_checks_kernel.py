"""The output checks of a block of samples in two compiled loops (numba), for speed.

The same operations as the numpy code of :class:`orthoglide_cam.run.checks.SampleChecks` (the
reference, used where numba is missing, with ``engine="numpy"`` and in the tests that compare the
two), in the same order, so the same figures bit for bit: :func:`_block` makes each sample's
binding (``binding.share_matrix`` and ``binding_index`` without the (n, 15) matrix), its tip
speed, the joints' peak shares, and says whether any sample needs the exact (numpy) checks of
positions or rates; :func:`_jerk` measures the jerk and the sampling residuals of consecutive
samples (``JerkMeter._measure``).
"""

from __future__ import annotations

import numpy as np

from .._numba import Kernels
from ..table import JOINTS, JOINTS_DDOT, JOINTS_DOT, POSE, POSE_DDOT, POSE_DOT


def _block(X, V, A, qd, qdd, q, wc, margin, ok, feed, in_blend, lines, lim_f, speed, idx,
           peak_v, peak_a, peak_v_line, peak_a_line):  # pragma: no cover - compiled
    """``lim_f`` (:func:`~.checks.kernel_limits`): the machine's joint speeds (5) and accelerations
    (5), joint min (5) and max (5), wrist centre min (3) and max (3), alpha and beta ranges (2 + 2),
    the singularity margin; the run's tip acceleration, angular speed and acceleration, speed
    scale and tip speed; 1 + LIMIT_SLACK, POSITION_SLACK, BIND_SHARE; the indices of the tip's
    acceleration, the corner, the ramp and the rest (as floats); the run's joint speeds (5) and
    accelerations (5), and 1 where those are the machine's (else 0). Fills ``speed`` (n,) (``np.linalg.norm``'s) and ``idx`` (n,) (the
    binding), updates the peaks (``SampleChecks._peaks``); returns whether a sample is out of
    reach or of a range (bit 1) or over a joint's rate limit (bit 2)."""
    n = V.shape[0]
    slack_r, slack_p, bind = lim_f[36], lim_f[37], lim_f[38]
    i_tip, i_corner, i_ramp, i_rest = int(lim_f[39]), int(lim_f[40]), int(lim_f[41]), int(lim_f[42])
    same = lim_f[53] != 0.0  # the run's joint limits are the machine's
    flags = 0
    sh, pk = np.empty(15), np.zeros(10)  # the shares of a sample; the block's peak shares
    ip, pn = np.zeros(10, np.int64), np.zeros(10, np.bool_)  # their samples; a NaN among them
    for i in range(n):
        # positions: reach, joint ranges, wrist centre, orientation, singularity margin
        if not ok[i]:
            flags |= 1
        else:
            for j in range(5):
                if q[i, j] < lim_f[10 + j] - slack_p or q[i, j] > lim_f[15 + j] + slack_p:
                    flags |= 1
            if margin[i] < lim_f[30]:
                flags |= 1
        for j in range(3):
            if wc[i, j] < lim_f[20 + j] - slack_p or wc[i, j] > lim_f[23 + j] + slack_p:
                flags |= 1
        for j in range(2):
            if X[i, 3 + j] < lim_f[26 + 2 * j] - slack_p or X[i, 3 + j] > lim_f[27 + 2 * j] + slack_p:
                flags |= 1
        # the joints' shares of the machine's limits (over a limit, and the peaks: 0 out of
        # reach), and of the run's, in the columns of binding.share_matrix, with the largest share
        # (np.argmax: a NaN first, else the first largest)
        for c in range(10):
            x = abs(qd[i, c]) if c < 5 else abs(qdd[i, c - 5])
            h = x / lim_f[c]
            sh[c] = h if same else x / lim_f[43 + c]
            if not ok[i]:
                h = 0.0
            if h > slack_r:
                flags |= 2
            if h != h:
                pn[c] = True
            elif i == 0 or h > pk[c]:
                pk[c], ip[c] = h, i
        sp3 = np.sqrt((V[i, 0] * V[i, 0] + V[i, 2] * V[i, 2]) + V[i, 1] * V[i, 1])
        target = feed[i] * lim_f[34]
        sh[10] = np.sqrt((A[i, 0] * A[i, 0] + A[i, 2] * A[i, 2]) + A[i, 1] * A[i, 1]) / lim_f[31]
        a, b = abs(V[i, 3]), abs(V[i, 4])
        sh[11] = (a if (a >= b or a != a) else b) / lim_f[32]
        a, b = abs(A[i, 3]), abs(A[i, 4])
        sh[12] = (a if (a >= b or a != a) else b) / lim_f[33]
        sh[13] = sp3 / target if (np.isfinite(target) and target > 0) else 0.0
        sh[14] = sp3 / lim_f[35]
        best = 0
        for c in range(1, 15):
            if sh[best] == sh[best] and (sh[c] != sh[c] or sh[c] > sh[best]):
                best = c
        bestv = sh[best]
        k = best if bestv >= bind else i_ramp
        if k == i_tip and in_blend[i]:
            k = i_corner
        if V[i, 0] == 0.0 and V[i, 1] == 0.0 and V[i, 2] == 0.0 and V[i, 3] == 0.0 and V[i, 4] == 0.0:
            k = i_rest
        idx[i] = k
        speed[i] = np.sqrt((V[i, 0] * V[i, 0] + V[i, 1] * V[i, 1]) + V[i, 2] * V[i, 2])
    for c in range(10 if n else 0):  # SampleChecks._peaks: the block's argmax, then a strict rise
        peak, line = (peak_v, peak_v_line) if c < 5 else (peak_a, peak_a_line)
        if not pn[c] and pk[c] > peak[c % 5]:
            peak[c % 5], line[c % 5] = pk[c], lines[ip[c]]
    return flags


def _jerk(ln, V, A, qd, qdd, ok, scale_j, scale_r, half_dt, share, peak_j, line_j, peak_r, line_r, over,
          intervals):  # pragma: no cover - compiled
    """``JerkMeter._measure`` of consecutive samples (n >= 2): the 7 columns' jerks and residuals,
    their peaks (the first largest of the block if above the peak so far, a NaN first: no rise),
    the intervals above ``share`` and those measured, updated in place. ``scale_j`` (7,) =
    rate / jerk limit, ``scale_r`` (7,) = acceleration limit x dt."""
    m = ln.size - 1
    bj, br = np.zeros(7), np.zeros(7)
    ij, ir = np.zeros(7, np.int64), np.zeros(7, np.int64)
    nj, nr = np.zeros(7, np.bool_), np.zeros(7, np.bool_)
    jk, rs, e = np.empty(7), np.empty(7), np.empty(5)
    measured = 0
    for k in range(m):
        both = ok[k + 1] and ok[k]
        for j in range(5):
            if both:
                jk[j] = abs(qdd[k + 1, j] - qdd[k, j]) * scale_j[j]
                rs[j] = abs((qd[k + 1, j] - qd[k, j]) - half_dt * (qdd[k + 1, j] + qdd[k, j])) / scale_r[j]
            else:
                jk[j] = 0.0
                rs[j] = 0.0
        d0, d1, d2 = A[k + 1, 0] - A[k, 0], A[k + 1, 1] - A[k, 1], A[k + 1, 2] - A[k, 2]
        jk[5] = np.sqrt((d0 * d0 + d2 * d2) + d1 * d1) * scale_j[5]
        for j in range(5):
            e[j] = (V[k + 1, j] - V[k, j]) - half_dt * (A[k + 1, j] + A[k, j])
        rs[5] = np.sqrt((e[0] * e[0] + e[2] * e[2]) + e[1] * e[1]) / scale_r[5]
        a, b = abs(A[k + 1, 3] - A[k, 3]), abs(A[k + 1, 4] - A[k, 4])
        jk[6] = (a if (a >= b or a != a) else b) * scale_j[6]
        a, b = abs(e[3]), abs(e[4])
        rs[6] = (a if (a >= b or a != a) else b) / scale_r[6]
        if both:
            measured += 1
        for j in range(7):
            if rs[j] > share:
                over[j] += 1
            if jk[j] != jk[j]:
                nj[j] = True
            elif k == 0 or jk[j] > bj[j]:
                bj[j], ij[j] = jk[j], k
            if rs[j] != rs[j]:
                nr[j] = True
            elif k == 0 or rs[j] > br[j]:
                br[j], ir[j] = rs[j], k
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
#: time (1.8 s and 0.85 s of CPU at 0.69 and 0.32 us a sample, measured together).
_A, _M, _I, _B = "float64[::1]", "float64[:, ::1]", "int64[::1]", "boolean[::1]"
_KERNELS = Kernels(globals(), {
    "_block": f"({_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_A}, {_B}, {_A}, {_B}, {_I}, {_A}, {_A}, {_I}, "
              f"{_A}, {_A}, {_I}, {_I})",
    "_jerk": f"({_I}, {_M}, {_M}, {_M}, {_M}, {_B}, {_A}, {_A}, float64, float64, {_A}, {_I}, {_A}, {_I}, {_I}, {_I})",
    "_rows": f"({_A}, {_I}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M}, {_M})",
}, "the output checks' kernels", tiers={"_block": 2.7e6, "_jerk": 2.7e6, "_rows": 2.7e6})
block = _KERNELS.get("_block")
jerk = _KERNELS.get("_jerk")
rows = _KERNELS.get("_rows")
