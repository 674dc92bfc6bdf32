"""Corner blends sized and built, and the lines, arcs and blends of a path evaluated, in compiled
loops (numba), for speed.

The same polynomials as :func:`orthoglide_cam.path.primitives.blend_eval_numpy` (the reference,
used where numba is missing, with ``engine="numpy"`` and in the test that compares the two), by
Horner's rule, reading each blend's coefficients in place instead of gathering them into an
(n, 6, 5) array first. Blends are most of what the planner and the sample checks evaluate on CAM
finishing programs. Each kernel's numpy reference: ``blends.size_blends`` (``_size_corners``: the
blends' sizing, a window's corners in one call), ``blends.blend_curvature_numpy`` and
``blends.blend_derivatives_numpy`` (the blends' probes), ``blends.polyline_deviation_numpy`` (a
blend's distance from its two lines), the same values bit for bit.
"""

from __future__ import annotations

import numpy as np

from .._numba import Kernels


def _blend_eval(coef, length, rows, s):  # pragma: no cover - compiled
    """Pose and its first two derivatives (n, 5 each) along blends ``rows`` (n,) of ``coef``
    (nB, 6, 5), of lengths ``length`` (nB,), at local parameters s (n,) [m]."""
    n = rows.size
    X = np.empty((n, 5))
    D1 = np.empty((n, 5))
    D2 = np.empty((n, 5))
    for i in range(n):
        r = rows[i]
        inv = 1.0 / length[r]
        w = s[i] / length[r]
        for d in range(5):
            c0, c1, c2, c3, c4, c5 = coef[r, 0, d], coef[r, 1, d], coef[r, 2, d], coef[r, 3, d], coef[r, 4, d], coef[r, 5, d]
            X[i, d] = c0 + w * (c1 + w * (c2 + w * (c3 + w * (c4 + w * c5))))
            D1[i, d] = (c1 + w * (2.0 * c2 + w * (3.0 * c3 + w * (4.0 * c4 + w * 5.0 * c5)))) * inv
            D2[i, d] = (2.0 * c2 + w * (6.0 * c3 + w * (12.0 * c4 + w * 20.0 * c5))) * (inv * inv)
    return X, D1, D2


def _path_eval(kind, ref, u0, s0, lines_p, coef, length, arcs, u, idx, ud, udd, X, D1, D2):  # pragma: no cover
    """``Path.evaluate`` of the lines and arcs (orientation linear in alpha, beta) and blends at u
    (n,) on primitives idx (n,), into X, D1, D2 (n, 5), the same operations as the references
    (``line_eval``, ``arc_eval``, ``_blend_eval``); with ``ud`` and ``udd`` (n,) not empty, D1 and
    D2 receive the time derivatives ``V = X' ud`` and ``A = X' udd + X'' ud^2`` instead. Returns
    whether each point was left to the caller (great circles): (n,) bool."""
    n = u.size
    rest = np.zeros(n, np.bool_)
    motion = ud.size > 0
    g5, h5 = np.empty(5), np.empty(5)
    for i in range(n):
        p = idx[i]
        r = ref[p]
        s = s0[p] + (u[i] - u0[p])
        k = kind[p]
        if k == 0 and not lines_p[r, 2, 3] > 0:
            for d in range(5):
                g = lines_p[r, 1, d]
                X[i, d] = lines_p[r, 0, d] + g * s
                if motion:
                    D1[i, d] = g * ud[i]
                    D2[i, d] = g * udd[i] + 0.0 * (ud[i] * ud[i])
                else:
                    D1[i, d] = g
                    D2[i, d] = 0.0
        elif k == 2:
            inv = 1.0 / length[r]
            w = s / length[r]
            for d in range(5):
                c0, c1, c2, c3, c4, c5 = coef[r, 0, d], coef[r, 1, d], coef[r, 2, d], coef[r, 3, d], coef[r, 4, d], coef[r, 5, d]
                X[i, d] = c0 + w * (c1 + w * (c2 + w * (c3 + w * (c4 + w * c5))))
                g = (c1 + w * (2.0 * c2 + w * (3.0 * c3 + w * (4.0 * c4 + w * 5.0 * c5)))) * inv
                h = (2.0 * c2 + w * (6.0 * c3 + w * (12.0 * c4 + w * 20.0 * c5))) * (inv * inv)
                if motion:
                    D1[i, d] = g * ud[i]
                    D2[i, d] = g * udd[i] + h * (ud[i] * ud[i])
                else:
                    D1[i, d] = g
                    D2[i, d] = h
        elif k == 1 and not arcs[r, 17] > 0:
            a = arcs[r]
            ii, jj, kk = int(a[3]), int(a[4]), int(a[5])
            r0, dr, phi0, dphi, h0, dh, ln = a[6], a[7], a[8], a[9], a[10], a[11], a[16]
            sig = s / ln
            rr = r0 + dr * sig
            phi = phi0 + dphi * sig
            c, sn = np.cos(phi), np.sin(phi)
            inv = 1.0 / ln
            inv2 = inv * inv
            X[i, 0], X[i, 1], X[i, 2] = a[0], a[1], a[2]
            X[i, ii] = a[ii] + rr * c
            X[i, jj] = a[jj] + rr * sn
            X[i, kk] = h0 + dh * sig
            X[i, 3], X[i, 4] = a[12] + a[14] * sig, a[13] + a[15] * sig
            g5[ii] = (dr * c - rr * dphi * sn) * inv
            g5[jj] = (dr * sn + rr * dphi * c) * inv
            g5[kk] = dh * inv
            g5[3], g5[4] = a[14] * inv, a[15] * inv
            dphi2 = dphi * dphi
            h5[ii] = (-2 * dr * dphi * sn - rr * dphi2 * c) * inv2
            h5[jj] = (2 * dr * dphi * c - rr * dphi2 * sn) * inv2
            h5[kk], h5[3], h5[4] = 0.0, 0.0, 0.0
            for d in range(5):
                if motion:
                    D1[i, d] = g5[d] * ud[i]
                    D2[i, d] = g5[d] * udd[i] + h5[d] * (ud[i] * ud[i])
                else:
                    D1[i, d] = g5[d]
                    D2[i, d] = h5[d]
        else:
            rest[i] = True
    return rest


def _blend_curvature(coef, w, out):  # pragma: no cover - compiled
    """The largest tip curvature [1/m] of each blend (monomial coefficients coef (n, 6, 5)) over
    the points w (k,) of its parameter, into out (n,): ``blends.blend_curvature_numpy``'s
    operations in its order (Horner's derivatives, ``np.cross``, ``np.linalg.norm``'s sum of
    squares)."""
    d1 = np.empty(3)
    d2 = np.empty(3)
    for i in range(coef.shape[0]):
        best = 0.0
        for j in range(w.size):
            ww = w[j]
            for c in range(3):
                c1, c2, c3, c4, c5 = coef[i, 1, c], coef[i, 2, c], coef[i, 3, c], coef[i, 4, c], coef[i, 5, c]
                d1[c] = c1 + ww * (2 * c2 + ww * (3 * c3 + ww * (4 * c4 + ww * 5 * c5)))
                d2[c] = 2 * c2 + ww * (6 * c3 + ww * (12 * c4 + ww * 20 * c5))
            speed = np.sqrt((d1[0] * d1[0] + d1[1] * d1[1]) + d1[2] * d1[2])
            x = d1[1] * d2[2] - d1[2] * d2[1]
            y = d1[2] * d2[0] - d1[0] * d2[2]
            z = d1[0] * d2[1] - d1[1] * d2[0]
            cross = np.sqrt((x * x + y * y) + z * z)
            k = cross / (speed * speed * speed) if speed > 1e-9 else 0.0
            if j == 0 or not best >= k:  # max over the points (NaN stays)
                best = k if (j == 0 or best == best) else best
        out[i] = best


def _blend_derivatives(coef, w, dX, ddX):  # pragma: no cover - compiled
    """First and second derivatives with respect to w, into dX, ddX (n, k, 5), of blends of
    monomial coefficients coef (n, 6, 5) at the points w (k,) of their parameter:
    ``blends.blend_derivatives_numpy``'s Horner's rule in its order."""
    for i in range(coef.shape[0]):
        for j in range(w.size):
            ww = w[j]
            for c in range(5):
                c1, c2, c3, c4, c5 = coef[i, 1, c], coef[i, 2, c], coef[i, 3, c], coef[i, 4, c], coef[i, 5, c]
                dX[i, j, c] = c1 + ww * (2 * c2 + ww * (3 * c3 + ww * (4 * c4 + ww * 5 * c5)))
                ddX[i, j, c] = 2 * c2 + ww * (6 * c3 + ww * (12 * c4 + ww * 20 * c5))


def _polyline_deviation(coef, corner, ua, ub, w, out):  # pragma: no cover - compiled
    """The largest distance of the tip of each blend (coef (n, 6, 5)) over the points w (k,) of
    its parameter from the half-lines back from ``corner`` (n, 3) along ``-ua`` and forward along
    ``ub`` (unit (n, 3)), into out (n,): ``blends.polyline_deviation_numpy``'s operations in its
    order (Horner's positions, the sums of three products from the first, the square roots)."""
    rel = np.empty(3)
    for i in range(coef.shape[0]):
        best = 0.0
        for j in range(w.size):
            ww = w[j]
            for k in range(3):
                x = coef[i, 0, k] + ww * (coef[i, 1, k] + ww * (coef[i, 2, k] + ww * (coef[i, 3, k] + ww * (
                    coef[i, 4, k] + ww * coef[i, 5, k]))))
                rel[k] = x - corner[i, k]
            dist = 0.0
            for side in range(2):
                if side == 0:
                    u0, u1, u2 = -ua[i, 0], -ua[i, 1], -ua[i, 2]
                else:
                    u0, u1, u2 = ub[i, 0], ub[i, 1], ub[i, 2]
                sp = (rel[0] * u0 + rel[1] * u1) + rel[2] * u2
                sp = sp if sp > 0.0 else 0.0
                e0, e1, e2 = rel[0] - sp * u0, rel[1] - sp * u1, rel[2] - sp * u2
                d = np.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
                dist = d if (side == 0 or d < dist) else dist
            best = dist if (j == 0 or dist > best) else best
        out[i] = best


#: blends._HERMITE (rows P0, V0, A0, P1, V1, A1; columns w^0..w^5), a constant of the kernel.
_HERMITE = np.array([[1, 0, 0, -10, 15, -6], [0, 1, 0, -6, 8, -3], [0, 0, 0.5, -1.5, 1.5, -0.5],
                     [0, 0, 0, 10, -15, 6], [0, 0, 0, -4, 7, -3], [0, 0, 0, 0.5, -1, 0.5]], dtype=float)


def _size_corners(kind, ref, length, lines_p, arcs, c, corner, v, accel, tol, d_max, d_min, w,
                  coef, half, dev, kappa):  # pragma: no cover - compiled
    """``blends.size_blends`` of the corners after moves c (n,) (into moves c + 1) of a window's
    moves (``kind``, ``ref``, ``length`` (M,), ``lines_p``, ``arcs``: ``moves.Prims``; lines and
    arcs whose orientation is linear in alpha, beta only), the tip's corners ``corner`` (n, 3),
    feeds v, tolerances ``tol`` and bounds ``d_max``, ``d_min`` (n,), into coef (n, 6, 5), half,
    dev and kappa (n,). The reference's operations in its order: the ends by ``line_eval``'s and
    ``arc_eval``'s arithmetic, ``hermite``'s einsum as a sum from 0 over its six rows in order,
    the curvature of ``_blend_curvature`` over the points w, the deviation by
    ``np.linalg.norm``'s sum of squares; corner by corner instead of block by block (the
    reference rebuilds a corner within the tolerance with the same d, to the same values)."""
    ends = np.empty((6, 5))  # Pa, Va, Aa, Pb, Vb, Ab
    for i in range(c.size):
        d = d_max[i]
        lim = tol[i] * (1.0 + 1e-9)
        for it in range(5):  # built at d_max, then sized, then up to three passes for the tolerance
            for side in range(2):
                p = c[i] + side
                s = length[p] - d if side == 0 else d
                r, o = ref[p], 3 * side
                if kind[p] == 0:  # line_eval
                    for k in range(5):
                        g = lines_p[r, 1, k]
                        ends[o, k] = lines_p[r, 0, k] + g * s
                        ends[o + 1, k] = g
                        ends[o + 2, k] = 0.0
                else:  # arc_eval
                    a = arcs[r]
                    ii, jj, kk = int(a[3]), int(a[4]), int(a[5])
                    r0, dr, phi0, dphi, h0, dh, ln = a[6], a[7], a[8], a[9], a[10], a[11], a[16]
                    sig = s / ln
                    rr = r0 + dr * sig
                    phi = phi0 + dphi * sig
                    cs, sn = np.cos(phi), np.sin(phi)
                    inv = 1.0 / ln
                    inv2 = inv * inv
                    dphi2 = dphi * dphi
                    ends[o, 0], ends[o, 1], ends[o, 2] = a[0], a[1], a[2]
                    ends[o, ii] = a[ii] + rr * cs
                    ends[o, jj] = a[jj] + rr * sn
                    ends[o, kk] = h0 + dh * sig
                    ends[o, 3], ends[o, 4] = a[12] + a[14] * sig, a[13] + a[15] * sig
                    ends[o + 1, ii] = (dr * cs - rr * dphi * sn) * inv
                    ends[o + 1, jj] = (dr * sn + rr * dphi * cs) * inv
                    ends[o + 1, kk] = dh * inv
                    ends[o + 1, 3], ends[o + 1, 4] = a[14] * inv, a[15] * inv
                    ends[o + 2, ii] = (-2 * dr * dphi * sn - rr * dphi2 * cs) * inv2
                    ends[o + 2, jj] = (2 * dr * dphi * cs - rr * dphi2 * sn) * inv2
                    ends[o + 2, kk], ends[o + 2, 3], ends[o + 2, 4] = 0.0, 0.0, 0.0
            T = 2.0 * d
            for k in range(5):  # (Va T, Aa T^2, Pb, Vb T, Ab T^2)
                ends[1, k] = ends[1, k] * T
                ends[2, k] = ends[2, k] * (T * T)
                ends[4, k] = ends[4, k] * T
                ends[5, k] = ends[5, k] * (T * T)
            for j in range(6):
                for k in range(5):
                    acc = 0.0
                    for q in range(6):
                        acc += _HERMITE[q, j] * ends[q, k]
                    coef[i, j, k] = acc
            kap = 0.0
            for j in range(w.size):  # _blend_curvature
                ww = w[j]
                c1, c2, c3, c4, c5 = coef[i, 1, 0], coef[i, 2, 0], coef[i, 3, 0], coef[i, 4, 0], coef[i, 5, 0]
                x1 = c1 + ww * (2 * c2 + ww * (3 * c3 + ww * (4 * c4 + ww * 5 * c5)))
                x2 = 2 * c2 + ww * (6 * c3 + ww * (12 * c4 + ww * 20 * c5))
                c1, c2, c3, c4, c5 = coef[i, 1, 1], coef[i, 2, 1], coef[i, 3, 1], coef[i, 4, 1], coef[i, 5, 1]
                y1 = c1 + ww * (2 * c2 + ww * (3 * c3 + ww * (4 * c4 + ww * 5 * c5)))
                y2 = 2 * c2 + ww * (6 * c3 + ww * (12 * c4 + ww * 20 * c5))
                c1, c2, c3, c4, c5 = coef[i, 1, 2], coef[i, 2, 2], coef[i, 3, 2], coef[i, 4, 2], coef[i, 5, 2]
                z1 = c1 + ww * (2 * c2 + ww * (3 * c3 + ww * (4 * c4 + ww * 5 * c5)))
                z2 = 2 * c2 + ww * (6 * c3 + ww * (12 * c4 + ww * 20 * c5))
                speed = np.sqrt((x1 * x1 + y1 * y1) + z1 * z1)
                x = y1 * z2 - z1 * y2
                y = z1 * x2 - x1 * z2
                z = x1 * y2 - y1 * x2
                cross = np.sqrt((x * x + y * y) + z * z)
                kj = cross / (speed * speed * speed) if speed > 1e-9 else 0.0
                if j == 0 or not kap >= kj:  # max over the points (NaN stays)
                    kap = kj if (j == 0 or kap == kap) else kap
            e2 = 0.0
            for k in range(3):
                mid = coef[i, 0, k] + 0.5 * coef[i, 1, k] + 0.25 * coef[i, 2, k] + 0.125 * coef[i, 3, k] \
                    + 0.0625 * coef[i, 4, k] + 0.03125 * coef[i, 5, k]
                x = mid - corner[i, k]
                e2 = x * x if k == 0 else e2 + x * x
            e = np.sqrt(e2)
            if it == 0:  # d = min(d, d_tol, max(d_feed, d_min, 1e-12)), as np.minimum, np.maximum (NaN wins)
                d_tol = d * tol[i] / e if e > 0 else np.inf
                d_feed = d * kap * (v[i] * v[i]) / accel if kap > 0 else 0.0
                lo = d if (d <= d_tol or d != d) else d_tol
                hi = d_feed if (d_feed >= d_min[i] or d_feed != d_feed) else d_min[i]
                hi = hi if (hi >= 1e-12 or hi != hi) else 1e-12
                d = lo if (lo <= hi or lo != lo) else hi
            elif not e > lim:
                break
            else:
                d = d * tol[i] / e * 0.98  # (after the fourth pass, as the reference: d not built)
        half[i], dev[i], kappa[i] = d, e, kap


#: Each kernel's one signature (its arguments' types), compiled on first use (``_numba.Kernels``);
#: ``_path_eval`` tiered: past 3 M points, about what the references do in its compile time (0.45 s
#: at 0.16 us a point, measured together); ``_blend_derivatives`` past 750,000 points (0.14 s of
#: CPU to compile, the reference's 5 M points a second). The blends' kernel stays at first use: the
#: numpy reference of the blends (einsum) differs from it in the last bits, and the output must not
#: depend on the tier. So does the blends' sizing (``_size_corners``, 1.0 s of CPU to compile where
#: the reference's curvature kernel takes 0.3 s: a program's first run with a cold cache pays the
#: difference once; the demo, without blends, compiles neither).
_A1, _A3 = "float64[::1]", "float64[:, :, ::1]"
_KERNELS = Kernels(globals(), {
    "_blend_eval": f"({_A3}, {_A1}, int64[::1], {_A1})",
    "_blend_curvature": f"({_A3}, {_A1}, {_A1})",
    "_blend_derivatives": f"({_A3}, {_A1}, {_A3}, {_A3})",
    "_size_corners": f"(int8[::1], int64[::1], {_A1}, {_A3}, float64[:, ::1], int64[::1], float64[:, ::1], {_A1}, "
                     f"float64, {_A1}, {_A1}, {_A1}, {_A1}, {_A3}, {_A1}, {_A1}, {_A1})",
    "_polyline_deviation": f"({_A3}, float64[:, ::1], float64[:, ::1], float64[:, ::1], {_A1}, {_A1})",
    "_path_eval": f"(int8[::1], int64[::1], {_A1}, {_A1}, {_A3}, {_A3}, {_A1}, float64[:, ::1], {_A1}, int64[::1], "
                  f"{_A1}, {_A1}, float64[:, ::1], float64[:, ::1], float64[:, ::1])",
}, "the path's kernels", tiers={"_path_eval": 3e6, "_blend_derivatives": 7.5e5})
blend_eval = _KERNELS.get("_blend_eval")
path_eval = _KERNELS.get("_path_eval")
blend_curvature = _KERNELS.get("_blend_curvature")
blend_derivatives = _KERNELS.get("_blend_derivatives")
size_corners = _KERNELS.get("_size_corners")
polyline_deviation = _KERNELS.get("_polyline_deviation")
