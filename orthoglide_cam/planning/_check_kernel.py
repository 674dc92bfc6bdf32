"""The time law's samples and the shares of the limits at a block of samples in compiled loops
(numba), for speed.

The same operations as :func:`orthoglide_cam.planning.checks.sample_ratios_numpy` (the reference,
used where numba is missing, with ``engine="numpy"`` and in the tests that compare the two), in
the same order, so the same values bit for bit, without an array per intermediate quantity;
and :func:`_grid_law`, ``GridLaw.sample`` and ``Path.locate`` (their references) in one loop (and
so :func:`_quintic_law` and :func:`_filtered_law` for their laws). The small loops of the laws and
the repairs, each the operations of its numpy reference: :func:`_sample_times`
(``laws.sample_times``), :func:`_grid_area` (``laws._grid_area``), :func:`_repair_fill`
(``planner.repair_factors``).
"""

from __future__ import annotations

import numpy as np

from .._numba import Kernels


def _ratios(V, A, qd, qdd, feed_tip, feed_ang, idx, speed_scale, tip_speed, inv_tip_accel, inv_ang_speed,
            inv_ang_accel, inv_joint_speed, inv_joint_accel, a_before, q_before, span, inv_tip_jerk, inv_ang_jerk,
            inv_joint_jerk, v_before, qd_before, inv_tip_res, inv_ang_res, inv_joint_res, inv_rule, out,
            consistency):  # pragma: no cover - compiled
    """Rows of ``out`` (k, n): the feed's share, the tip's acceleration, the angular feed, the
    angular speed and acceleration, with the joints (qd, qdd (n, 5)) their speed and
    acceleration (the largest share of the five), and with ``span`` (n,) [s] (empty: none) the
    jerks' after them: the tip's, the angles' and with the joints theirs (the largest of the
    five), from each sample's acceleration A (n, 5) and the one before it (a_before, q_before (5,)
    before the first) over its span. k = 5 or 7 (the joints) without the jerks, 7 or 10 with them.
    One pass over the samples, the operations of ``checks``' numpy references (each sample's
    motion read once: a pass of the jerks after that of the ratios took a third longer).

    The jerks with fewer divisions: dividing by a span s > 0 and multiplying by a limit's inverse
    keep the order of the values (rounded or not), so the larger of two changes' shares against
    the same limit is the share of the larger change: the angles' share is max(|d alpha''|,
    |d beta''|) / s x inv (one division, not two), and the joints' that of each group of joints
    with the same limit; the machine's groups (the two angles theta1, theta2, then the three legs
    rho1 to rho3) written out, the general case's operations in its order (the same values): its
    loops over the groups take the samples' loop an eighth longer.

    With the jerks, ``consistency`` (n,) (empty: none) receives the sampling consistency's share
    (``shares.consistency_row``, its numpy reference ``shares._consistency_numpy``): the residual
    of each rate's change from the sample before (v_before, qd_before (5,) before the first)
    against the trapezoid of the accelerations over half the span, as shares (``inv_*_res``), the
    largest, times ``inv_rule``."""
    n = V.shape[0]
    jerks = span.size > 0
    cons = jerks and consistency.size > 0
    joints = out.shape[0] > (7 if jerks else 5)
    r = 7 if joints else 5  # the first jerk row
    g = np.empty(5, np.int64)  # g[j]: the first joint with joint j's jerk limit
    for j in range(5):
        g[j] = j
        for h in range(j):
            if inv_joint_jerk[h] == inv_joint_jerk[j]:
                g[j] = g[h]
                break
    big = np.empty(5)  # each group's largest change (at its first joint)
    angles_legs = g[0] == 0 and g[1] == 0 and g[2] == 2 and g[3] == 2 and g[4] == 2  # (the machine's)
    p0, p1, p2, p3, p4 = q_before[0], q_before[1], q_before[2], q_before[3], q_before[4]
    e0, e1, e2, e3, e4 = qd_before[0], qd_before[1], qd_before[2], qd_before[3], qd_before[4]
    b0, b1, b2, b3, b4 = a_before[0], a_before[1], a_before[2], a_before[3], a_before[4]
    c0, c1, c2, c3, c4 = v_before[0], v_before[1], v_before[2], v_before[3], v_before[4]
    for i in range(n):
        p = idx[i]
        f = feed_tip[p] * speed_scale
        if f == f and not f < tip_speed:  # np.minimum(f, tip_speed): NaN stays
            f = tip_speed
        x, y, z = V[i, 0], V[i, 1], V[i, 2]
        v = np.sqrt((x * x + z * z) + y * y)  # einsum's order: x^2 + z^2 first
        # as numpy divides (inf or NaN for 0, where numba would raise)
        out[0, i] = v / f if f != 0.0 else (np.nan if (v != v or v == 0.0) else np.copysign(np.inf, f) * v)
        x, y, z = A[i, 0], A[i, 1], A[i, 2]
        out[1, i] = np.sqrt((x * x + z * z) + y * y) * inv_tip_accel
        x, y = V[i, 3], V[i, 4]
        v, f = np.sqrt(x * x + y * y), feed_ang[p] * speed_scale
        out[2, i] = v / f if f != 0.0 else (np.nan if (v != v or v == 0.0) else np.copysign(np.inf, f) * v)
        x, y = abs(x), abs(y)
        out[3, i] = (x if (x >= y or x != x) else y) * inv_ang_speed  # np.maximum: NaN stays
        x, y = abs(A[i, 3]), abs(A[i, 4])
        out[4, i] = (x if (x >= y or x != x) else y) * inv_ang_accel
        if joints:
            s = abs(qd[i, 0]) * inv_joint_speed[0]
            a = abs(qdd[i, 0]) * inv_joint_accel[0]
            for j in range(1, 5):
                x = abs(qd[i, j]) * inv_joint_speed[j]
                s = s if (s >= x or s != s) else x
                y = abs(qdd[i, j]) * inv_joint_accel[j]
                a = a if (a >= y or a != a) else y
            out[5, i] = s
            out[6, i] = a
        if not jerks:
            continue
        s = span[i]
        x, y, z = (A[i, 0] - b0) / s, (A[i, 1] - b1) / s, (A[i, 2] - b2) / s
        a, b = abs(A[i, 3] - b3), abs(A[i, 4] - b4)
        out[r, i] = np.sqrt((x * x + z * z) + y * y) * inv_tip_jerk  # einsum's order
        out[r + 1, i] = ((a if (a >= b or a != a) else b) / s) * inv_ang_jerk
        if joints and angles_legs:  # (the general case's operations for these groups, in its order)
            d0, d1, d2 = abs(qdd[i, 0] - p0), abs(qdd[i, 1] - p1), abs(qdd[i, 2] - p2)
            d3, d4 = abs(qdd[i, 3] - p3), abs(qdd[i, 4] - p4)
            d0 = d0 if (d0 >= d1 or d0 != d0) else d1
            d2 = d2 if (d2 >= d3 or d2 != d2) else d3
            d2 = d2 if (d2 >= d4 or d2 != d2) else d4
            m = (d0 / s) * inv_joint_jerk[0]
            v = (d2 / s) * inv_joint_jerk[2]
            out[r + 2, i] = m if (m >= v or m != m) else v
        elif joints:
            for j in range(5):
                v = abs(qdd[i, j] - (q_before[j] if i == 0 else qdd[i - 1, j]))
                h = g[j]
                if h == j:
                    big[j] = v
                else:
                    w = big[h]
                    big[h] = w if (w >= v or w != w) else v
            m = 0.0
            for j in range(5):
                if g[j] == j:
                    v = (big[j] / s) * inv_joint_jerk[j]
                    m = v if j == 0 else (m if (m >= v or m != m) else v)
            out[r + 2, i] = m
        if not cons:
            b0, b1, b2, b3, b4 = A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4]
            if joints:
                p0, p1, p2, p3, p4 = qdd[i, 0], qdd[i, 1], qdd[i, 2], qdd[i, 3], qdd[i, 4]
            continue
        h = 0.5 * s
        x = (V[i, 0] - c0) - (b0 + A[i, 0]) * h
        y = (V[i, 1] - c1) - (b1 + A[i, 1]) * h
        z = (V[i, 2] - c2) - (b2 + A[i, 2]) * h
        tip = np.sqrt((x * x + z * z) + y * y) * inv_tip_res  # einsum's order
        a = abs((V[i, 3] - c3) - (b3 + A[i, 3]) * h)
        b = abs((V[i, 4] - c4) - (b4 + A[i, 4]) * h)
        ang = (a if (a >= b or a != a) else b) * inv_ang_res
        m = tip if (tip >= ang or tip != tip) else ang
        if joints:
            w = abs((qd[i, 0] - e0) - (p0 + qdd[i, 0]) * h) * inv_joint_res[0]
            v = abs((qd[i, 1] - e1) - (p1 + qdd[i, 1]) * h) * inv_joint_res[1]
            w = w if (w >= v or w != w) else v
            v = abs((qd[i, 2] - e2) - (p2 + qdd[i, 2]) * h) * inv_joint_res[2]
            w = w if (w >= v or w != w) else v
            v = abs((qd[i, 3] - e3) - (p3 + qdd[i, 3]) * h) * inv_joint_res[3]
            w = w if (w >= v or w != w) else v
            v = abs((qd[i, 4] - e4) - (p4 + qdd[i, 4]) * h) * inv_joint_res[4]
            w = w if (w >= v or w != w) else v
            m = m if (m >= w or m != m) else w
        consistency[i] = m * inv_rule
        b0, b1, b2, b3, b4 = A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4]
        c0, c1, c2, c3, c4 = V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4]
        if joints:
            p0, p1, p2, p3, p4 = qdd[i, 0], qdd[i, 1], qdd[i, 2], qdd[i, 3], qdd[i, 4]
            e0, e1, e2, e3, e4 = qd[i, 0], qd[i, 1], qd[i, 2], qd[i, 3], qd[i, 4]


def _search_from(a, x, h):  # pragma: no cover - compiled
    """``np.searchsorted(a, x, side="right")`` for one x (the index after the last a[i] <= x; a.size
    for NaN, which numpy sorts last), found from h, the index found for an earlier x: forward by
    galloping where x has not gone back (the samples' times increase, so it is a step or two),
    else over the whole array; the same index either way."""
    n = a.size
    if x != x:
        return n
    if h < 0 or h > n or (h > 0 and a[h - 1] > x):
        lo, hi = 0, n
    else:
        lo, hi, step = h, h, 1  # every a[:lo] <= x
        while hi < n and a[hi] <= x:
            lo = hi + 1
            hi = lo + step
            step *= 2
        if hi > n:
            hi = n
    while lo < hi:  # a[hi] > x, or hi == n
        mid = (lo + hi) >> 1
        if a[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


def _grid_law(t_nodes, u_nodes, x_nodes, k, k2, t_local, u0, u, ud, udd, idx):  # pragma: no cover - compiled
    """``GridLaw.sample`` at t_local (n,) into u, ud, udd (n,), and ``Path.locate`` of u into idx
    (n,) on a path starting its primitives at u0 (M + 1,): the same operations as numpy's."""
    N = u_nodes.size
    M = u0.size - 1
    t_end, u_end = t_nodes[t_nodes.size - 1], u_nodes[N - 1]
    hi, hj = 0, 0
    for s in range(t_local.size):
        tt = t_local[s] / k
        hi = _search_from(t_nodes, tt, hi)
        i = hi - 1
        i = 0 if i < 0 else (N - 2 if i > N - 2 else i)
        tau = tt - t_nodes[i]
        if tau < 0.0:  # np.clip(tau, 0.0, None)
            tau = 0.0
        du = u_nodes[i + 1] - u_nodes[i]
        a = (x_nodes[i + 1] - x_nodes[i]) / (2.0 * du)
        xi = x_nodes[i]
        v0 = np.sqrt(xi if (xi >= 0.0 or xi != xi) else 0.0)
        w = u_nodes[i] + v0 * tau + 0.5 * a * tau * tau
        top = u_nodes[i + 1]
        w = w if (w <= top or w != w) else top  # np.minimum
        r = v0 + a * tau
        r = r if (r >= 0.0 or r != r) else 0.0  # np.maximum
        if tt >= t_end:
            w, r, a = u_end, 0.0, 0.0
        u[s], ud[s], udd[s] = w, r / k, a / k2
        hj = _search_from(u0, w, hj)
        j = hj - 1
        idx[s] = 0 if j < 0 else (M - 1 if j > M - 1 else j)


def _quintic_law(length, tf, tf2, start, t_local, u0, u, ud, udd, idx):  # pragma: no cover - compiled
    """``QuinticLaw.sample`` at t_local (n,) into u, ud, udd (n,) (tf2: the law's tf**2), and
    ``Path.locate`` of u into idx (n,) on a path starting its primitives at u0 (M + 1,): the same
    operations as numpy's."""
    M = u0.size - 1
    hj = 0
    for s in range(t_local.size):
        tau = t_local[s] / tf
        tau = tau if (tau >= 0.0 or tau != tau) else 0.0  # np.clip(., 0, 1): NaN stays
        tau = tau if (tau <= 1.0 or tau != tau) else 1.0
        t2 = tau * tau
        w = 1.0 - tau
        r = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        u[s] = start + length * r
        ud[s] = length * (30.0 * t2 * (w * w) / tf)
        udd[s] = length * (60.0 * tau * w * (1.0 - 2.0 * tau) / tf2)
        hj = _search_from(u0, u[s], hj)
        j = hj - 1
        idx[s] = 0 if j < 0 else (M - 1 if j > M - 1 else j)


def _filtered_law(t_nodes, u_nodes, x_nodes, area, k, tf, lowest, rest, t_local, u0, u, ud, udd,
                  idx):  # pragma: no cover - compiled
    """``FilteredLaw.sample`` at times t_local (n,) (the filter's window within this segment's
    base, of two nodes or more, or, with ``rest`` not NaN, before it the base at rest at u =
    ``rest``: a law without history) into u, ud, udd (n,), and ``Path.locate`` of u into idx (n,)
    on a path starting its primitives at u0 (M + 1,): the same operations as numpy's
    (``laws._grid_state`` at t and at t - tf, and ``FilteredLaw._at``'s rest before the start,
    written out here: a called kernel per state took five times as long). The node searches start
    from the last sample's (:func:`_search_from`); each state keeps its interval's slope and
    start speed while it stays in it (the same values, computed once), and at k = 1 the
    divisions and products by k are left out (exact)."""
    N, M, nt = u_nodes.size, u0.size - 1, t_nodes.size
    inv = 1.0 / tf
    top, t_end = u_nodes[N - 1], t_nodes[nt - 1]
    at_rest = rest == rest
    unit = k == 1.0
    h0, h1, hj = 0, 0, 0
    c0, c1 = -1, -1  # the interval of each state's kept slope and start speed
    a0 = a1 = v00 = v01 = 0.0
    for s in range(t_local.size):
        w0 = r0 = s0 = w1 = r1 = s1 = 0.0
        for e in range(2):  # the base's state at t (e = 0) and at t - tf (e = 1)
            tr = t_local[s] if e == 0 else t_local[s] - tf
            if at_rest and tr < 0.0:  # before the base: at rest (FilteredLaw._at, no history)
                w, inside = rest, 0.0 - rest * (0.0 - tr)
                if e == 0:
                    w0, r0, s0 = w, 0.0, inside
                else:
                    w1, r1, s1 = w, 0.0, inside
                continue
            tt = tr if unit else tr / k
            h = _search_from(t_nodes, tt, h0 if e == 0 else h1)
            i = h - 1
            i = 0 if i < 0 else (N - 2 if i > N - 2 else i)
            tau = tt - t_nodes[i]
            if tau < 0.0:  # np.clip(tau, 0.0, None)
                tau = 0.0
            ui, ui1, xi = u_nodes[i], u_nodes[i + 1], x_nodes[i]
            if i == (c0 if e == 0 else c1):
                a, v0 = (a0, v00) if e == 0 else (a1, v01)
            else:
                du = ui1 - ui
                a = (x_nodes[i + 1] - xi) / (2.0 * du) if du > 0 else 0.0
                v0 = np.sqrt(xi if (xi >= 0.0 or xi != xi) else 0.0)
                if e == 0:
                    c0, a0, v00 = i, a, v0
                else:
                    c1, a1, v01 = i, a, v0
            tau2 = tau * tau
            w = ui + v0 * tau + 0.5 * a * tau2
            w = w if (w <= ui1 or w != w) else ui1  # np.minimum
            r = v0 + a * tau
            r = r if (r >= 0.0 or r != r) else 0.0  # np.maximum
            inside = area[i] + ui * tau + v0 * tau2 / 2.0 + a * tau2 * tau / 6.0
            if tt >= t_end:
                w, r = top, 0.0
                inside = area[area.size - 1] + top * (tt - t_end)
            if not unit:
                r, inside = r / k, inside * k
            if e == 0:
                h0, w0, r0, s0 = h, w, r, inside
            else:
                h1, w1, r1, s1 = h, w, r, inside
        f = (s0 - s1) * inv
        f = f if (f >= lowest or f != f) else lowest  # np.clip: maximum, then minimum
        f = f if (f <= top or f != f) else top
        u[s], ud[s], udd[s] = f, (w0 - w1) * inv, (r0 - r1) * inv
        hj = _search_from(u0, f, hj)
        j = hj - 1
        idx[s] = 0 if j < 0 else (M - 1 if j > M - 1 else j)


def _grid_area(t, u, x, dt3, i0, start, area):  # pragma: no cover - compiled
    """``laws._grid_area``'s numpy (its reference) from node i0 on: each interval's integral of u
    (its time's cube ``dt3`` given: numpy's power, which has no twin here) and their running sum
    into ``area`` (N,), from 0 at node 0 (i0 = 0) or from ``start`` at node i0 (the law repaired's)."""
    s = start
    for k in range(u.size - 1 - i0):
        i = i0 + k
        dt = t[i + 1] - t[i]
        du = u[i + 1] - u[i]
        xa = x[i]
        v0 = np.sqrt(xa if (xa >= 0.0 or xa != xa) else 0.0)  # np.maximum: NaN stays
        a = (x[i + 1] - xa) / (2.0 * du) if du > 0 else 0.0
        inc = u[i] * dt + v0 * dt * dt / 2.0 + a * dt3[k] / 6.0
        if k == 0:
            area[i0] = start
            s = inc if i0 == 0 else s + inc  # (np.cumsum's first term alone)
        else:
            s = s + inc
        area[i + 1] = s
    if u.size - 1 - i0 <= 0:
        area[i0] = start


def _sample_times(k0, rate_hz, t0, out):  # pragma: no cover - compiled
    """``laws.sample_times``' numpy (its reference): out[i] = (k0 + i) / rate_hz - t0."""
    for i in range(out.size):
        out[i] = float(k0 + i) / rate_hz - t0


def _repair_fill(lo, hi, factor, f):  # pragma: no cover - compiled
    """``planner.repair_factors``' numpy (its reference) on the intervals of each sample over a
    limit: f (N - 1,) lowered to ``factor[k]`` over the intervals lo[k] to hi[k] (np.minimum.at),
    then each interval to the square root of the one before it, then of the one after it (each
    step from the values before it: the first pass runs backwards, the second forwards)."""
    for k in range(lo.size):
        c = factor[k]
        for j in range(lo[k], hi[k] + 1):
            w = f[j]
            f[j] = w if (w <= c or w != w) else c  # np.minimum
    for j in range(f.size - 1, 0, -1):
        w, c = f[j], np.sqrt(f[j - 1])
        f[j] = w if (w <= c or w != w) else c
    for j in range(f.size - 1):
        w, c = f[j], np.sqrt(f[j + 1])
        f[j] = w if (w <= c or w != w) else c


#: Tiered (``_numba``): past about the samples the references do in each kernel's compile time
#: (0.5 s each at 0.17 and 0.05 us a sample, measured together).
_A, _M = "float64[::1]", "float64[:, ::1]"
_KERNELS = Kernels(globals(), {
    "_ratios": f"({_M}, {_M}, {_M}, {_M}, {_A}, {_A}, int64[::1], float64, float64, float64, float64, float64, "
               f"{_A}, {_A}, {_A}, {_A}, {_A}, float64, float64, {_A}, {_A}, {_A}, float64, float64, {_A}, "
               f"float64, {_M}, {_A})",
    "_grid_law": f"({_A}, {_A}, {_A}, float64, float64, {_A}, {_A}, {_A}, {_A}, {_A}, int64[::1])",
    "_search_from": f"int64({_A}, float64, int64)",
    "_quintic_law": f"(float64, float64, float64, float64, {_A}, {_A}, {_A}, {_A}, {_A}, int64[::1])",
    "_repair_fill": f"(int64[::1], int64[::1], {_A}, {_A})",
    "_sample_times": f"(int64, float64, float64, {_A})",
    "_grid_area": f"({_A}, {_A}, {_A}, {_A}, int64, float64, {_A})",
    "_filtered_law": f"({_A}, {_A}, {_A}, {_A}, float64, float64, float64, float64, {_A}, {_A}, {_A}, {_A}, {_A}, "
                     "int64[::1])",
}, "the sample checks' kernels", calls={"_grid_law": ("_search_from",),
                                         "_filtered_law": ("_search_from",), "_quintic_law": ("_search_from",)},
    tiers={"_ratios": 3e6, "_grid_law": 9e6, "_filtered_law": 3e6, "_grid_area": 2e6, "_sample_times": 2e6,
           "_quintic_law": 3e6})
ratios = _KERNELS.get("_ratios")
grid_law = _KERNELS.get("_grid_law")
filtered_law = _KERNELS.get("_filtered_law")
quintic_law = _KERNELS.get("_quintic_law")
repair_fill = _KERNELS.get("_repair_fill")
grid_area = _KERNELS.get("_grid_area")
sample_times = _KERNELS.get("_sample_times")
