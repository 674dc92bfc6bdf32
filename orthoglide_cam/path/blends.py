"""Corner blends: quintic Hermite curves in all five coordinates, sized for the feed.

A blend matches position, first and second derivative of both neighbours (the path is G2). Its
size ``d`` (how far it reaches back and forward along its two neighbours) is the smallest that
lets the corner be taken at the programmed feed ``v`` with a tip curvature radius
``R >= v^2 / a_max``, bounded by the path tolerance (deviation of the tip from the programmed
corner) and by half the length of each neighbour (:func:`size_corners`). Between two lines,
:func:`carry_corners` then lets a blend bound by the shorter line reach further along the longer
one (``d_in`` and ``d_out``, each at most half its own line), and where two blends meet at the
middle of a line both carry there a common second derivative instead of the line's zero, so that
a chain of short moves sampling a curve has about that curve's curvature all along.

>>> coef = hermite(*(np.zeros((1, 5)),) * 3, np.ones((1, 5)), np.zeros((1, 5)), np.zeros((1, 5)))
>>> dX, ddX = blend_derivatives(coef, np.array([0.0, 0.5, 1.0]))
>>> dX[0, :, 0].round(4).tolist(), ddX[0, :, 0].round(4).tolist()
([0.0, 1.875, 0.0], [0.0, 0.0, 0.0])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._numba import use_compiled
from ._kernel import blend_curvature as blend_curvature_kernel
from ._kernel import blend_derivatives as blend_derivatives_kernel
from ._kernel import polyline_deviation as polyline_deviation_kernel
from ._kernel import size_corners as size_corners_kernel

__all__ = ["BlendResult", "Blends", "BLEND_PROBE", "REACH_RATIO", "carry_corners", "polyline_deviation", "polyline_deviation_numpy", "blend_curvature", "blend_curvature_numpy", "blend_derivatives",
           "blend_derivatives_numpy", "hermite",
           "size_blends", "size_corners", "tip_curvature"]

#: Blends are probed at these points of their parameter w in [0, 1] to measure their deviation,
#: curvature and speed.
BLEND_PROBE = np.linspace(0.0, 1.0, 17)
#: Corners per block when sizing blends.
BLEND_BLOCK = 4096

# Quintic Hermite basis, monomial coefficients: rows = (P0, V0, A0, P1, V1, A1), cols = w^0..w^5.
_HERMITE = np.array(
    [
        [1, 0, 0, -10, 15, -6],
        [0, 1, 0, -6, 8, -3],
        [0, 0, 0.5, -1.5, 1.5, -0.5],
        [0, 0, 0, 10, -15, 6],
        [0, 0, 0, -4, 7, -3],
        [0, 0, 0, 0.5, -1, 0.5],
    ],
    dtype=float,
)


def hermite(P0, V0, A0, P1, V1, A1) -> np.ndarray:
    """Monomial coefficients (n, 6, 5) of quintic Hermite curves on w in [0, 1]."""
    data = np.stack([P0, V0, A0, P1, V1, A1], axis=1)  # (n, 6, 5)
    return np.einsum("kc,nkd->ncd", _HERMITE, data)


def blend_derivatives(coef: np.ndarray, w: np.ndarray, engine: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """First and second derivatives with respect to w (n, k, 5 each) of blends with monomial
    coefficients ``coef`` (n, 6, 5) at the points w (k,) of their parameter, by Horner's rule: by
    the compiled kernel (``engine``, see ``path.ENGINES``; tiered), the values of
    :func:`blend_derivatives_numpy` bit for bit."""
    coef = np.ascontiguousarray(coef, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    n, k = coef.shape[0], w.shape[0]
    if n and k and use_compiled(engine, blend_derivatives_kernel, n * k):
        dX, ddX = np.empty((n, k, 5)), np.empty((n, k, 5))
        blend_derivatives_kernel(coef, w, dX, ddX)
        return dX, ddX
    return blend_derivatives_numpy(coef, w)


def blend_derivatives_numpy(coef: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`blend_derivatives` by numpy (the reference)."""
    c = coef[:, None]  # (n, 1, 6, 5)
    ww = w[None, :, None]
    dX = c[:, :, 1] + ww * (2 * c[:, :, 2] + ww * (3 * c[:, :, 3] + ww * (4 * c[:, :, 4] + ww * 5 * c[:, :, 5])))
    ddX = 2 * c[:, :, 2] + ww * (6 * c[:, :, 3] + ww * (12 * c[:, :, 4] + ww * 20 * c[:, :, 5]))
    return dX, ddX


def tip_curvature(D1: np.ndarray, D2: np.ndarray) -> np.ndarray:
    """Curvature [1/m] of the tip path, from pose derivatives (n, 5) along any parameter."""
    p1, p2 = D1[..., :3], D2[..., :3]
    speed = np.linalg.norm(p1, axis=-1)
    cross = np.linalg.norm(np.cross(p1, p2), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = cross / (speed * speed * speed)  # (not speed**3: numpy's SIMD pow has no scalar twin for the kernel)
    return np.where(speed > 1e-9, k, 0.0)


def blend_curvature(coef: np.ndarray, engine: str = "auto") -> np.ndarray:
    """The largest tip curvature [1/m] of each blend (coefficients (n, 6, 5)) over its probe
    points :data:`BLEND_PROBE`: by the compiled kernel (``engine``, see ``path.ENGINES``), the
    values of :func:`blend_curvature_numpy` bit for bit."""
    coef = np.ascontiguousarray(coef, dtype=float)
    if coef.shape[0] and use_compiled(engine, blend_curvature_kernel, coef.shape[0] * BLEND_PROBE.size):
        out = np.empty(coef.shape[0])
        blend_curvature_kernel(coef, BLEND_PROBE, out)
        return out
    return blend_curvature_numpy(coef)


def blend_curvature_numpy(coef: np.ndarray) -> np.ndarray:
    """:func:`blend_curvature` by numpy (the reference)."""
    return tip_curvature(*blend_derivatives_numpy(coef, BLEND_PROBE)).max(axis=1)


@dataclass(frozen=True)
class BlendResult:
    coef: np.ndarray  # (n, 6, 5)
    half: np.ndarray  # (n,) d [m]
    deviation_m: np.ndarray  # (n,)
    curvature: np.ndarray  # (n,) max tip curvature [1/m]


def size_blends(ends_a, starts_b, corner_tip, v_m_s, accel_m_s2, tolerance_m, d_max, d_min=None) -> BlendResult:
    """Choose and build the corner blends of n corners at once (blocks of corners: bounded memory).

    ``ends_a(d, sl)`` and ``starts_b(d, sl)`` give, for an array d of reach lengths of the corners
    ``sl`` (a slice), the pose and its first and second u-derivatives (each (k, 5)) at distance d
    before the end of the move into the corner and d after the start of the move out of it.
    ``corner_tip`` (n, 3) are the programmed corners; ``v_m_s`` (n,) the feed through them.
    """
    n = np.asarray(d_max).shape[0]
    d_min = np.zeros(n) if d_min is None else np.asarray(d_min, float)
    parts = []
    for a in range(0, n, BLEND_BLOCK):
        sl = slice(a, min(a + BLEND_BLOCK, n))
        parts.append(_size_block(lambda d, sl=sl: ends_a(d, sl), lambda d, sl=sl: starts_b(d, sl), corner_tip[sl],
                                 v_m_s[sl], accel_m_s2, tolerance_m[sl], np.asarray(d_max)[sl], d_min[sl]))
    if not parts:
        z = np.zeros(0)
        return BlendResult(np.zeros((0, 6, 5)), z, z, z)
    return BlendResult(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("coef", "half", "deviation_m", "curvature")))


def _size_block(ends_a, starts_b, corner_tip, v_m_s, accel_m_s2, tolerance_m, d_max, d_min) -> BlendResult:
    """:func:`size_blends` on one block of corners (``ends_a(d)``, ``starts_b(d)`` on the block)."""

    def build(d):
        Pa, Va, Aa = ends_a(d)
        Pb, Vb, Ab = starts_b(d)
        T = (2.0 * d)[:, None]
        coef = hermite(Pa, Va * T, Aa * T**2, Pb, Vb * T, Ab * T**2)
        kappa = blend_curvature(coef)
        mid = coef[:, 0] + 0.5 * coef[:, 1] + 0.25 * coef[:, 2] + 0.125 * coef[:, 3] + 0.0625 * coef[:, 4] + 0.03125 * coef[:, 5]
        dev = np.linalg.norm(mid[:, :3] - corner_tip, axis=1)
        return coef, kappa, dev

    d = np.asarray(d_max, dtype=float).copy()
    coef, kappa, dev = build(d)
    # Deviation grows like d and curvature like 1/d (exactly so between two lines).
    with np.errstate(divide="ignore", invalid="ignore"):
        d_tol = np.where(dev > 0, d * tolerance_m / dev, np.inf)
        d_feed = np.where(kappa > 0, d * kappa * v_m_s**2 / accel_m_s2, 0.0)
    d = np.minimum(np.minimum(d, d_tol), np.maximum(np.maximum(d_feed, d_min), 1e-12))
    for _ in range(4):
        coef, kappa, dev = build(d)
        over = dev > tolerance_m * (1.0 + 1e-9)
        if not over.any():
            break
        d = np.where(over, d * tolerance_m / dev * 0.98, d)
    return BlendResult(coef=coef, half=d, deviation_m=dev, curvature=kappa)


def size_corners(pr, c: np.ndarray, corner_tip, v_m_s, accel_m_s2: float, tolerance_m, d_max, d_min,
                 engine: str = "auto") -> BlendResult:
    """:func:`size_blends` of the corners after moves c (n,) of ``pr`` (``moves.Prims``; each
    corner between move c and move c + 1, its blend reaching d back along the one and forward
    along the other; the other arguments (n,) or (n, 3) as there): by the compiled kernel
    (``engine``, see ``path.ENGINES``), the corners next to a great-circle move by the reference,
    the values of :func:`size_blends` bit for bit (each corner's blend depends only on its own
    data)."""
    c = np.asarray(c, np.int64)
    n = c.size
    corner_tip, v_m_s, tolerance_m, d_max, d_min = (np.ascontiguousarray(a, dtype=float) for a in
                                                     (corner_tip, v_m_s, tolerance_m, d_max, d_min))
    if n == 0 or not use_compiled(engine, size_corners_kernel, n):
        return size_blends(lambda d, sl: pr.evaluate(c[sl], pr.length[c[sl]] - d),
                           lambda d, sl: pr.evaluate(c[sl] + 1, d), corner_tip, v_m_s, accel_m_s2, tolerance_m,
                           d_max, d_min)
    lines_p = np.ascontiguousarray(pr.lines_p, dtype=float).reshape(-1, 4, 5)
    arcs = np.ascontiguousarray(pr.arcs, dtype=float).reshape(-1, 24)
    great = np.concatenate([lines_p[:, 2, 3] > 0, arcs[:, 17] > 0])  # (as pr.great_circle, by ref)
    great = great[pr.ref + np.where(pr.kind == 0, 0, lines_p.shape[0])]
    left = great[c] | great[c + 1]
    res = BlendResult(np.empty((n, 6, 5)), np.empty(n), np.empty(n), np.empty(n))
    if left.any():  # those corners by the reference, the others by the kernel
        for rows, by in ((np.flatnonzero(left), "numpy"), (np.flatnonzero(~left), engine)):
            if rows.size:
                sub = size_corners(pr, c[rows], corner_tip[rows], v_m_s[rows], accel_m_s2, tolerance_m[rows],
                                   d_max[rows], d_min[rows], engine=by)
                for f in _RESULT_FIELDS:
                    getattr(res, f)[rows] = getattr(sub, f)
        return res
    size_corners_kernel(np.ascontiguousarray(pr.kind, dtype=np.int8), np.ascontiguousarray(pr.ref, dtype=np.int64),
                        np.ascontiguousarray(pr.length, dtype=float), lines_p, arcs, c, corner_tip, v_m_s,
                        float(accel_m_s2), tolerance_m, d_max, d_min, BLEND_PROBE,
                        *(getattr(res, f) for f in _RESULT_FIELDS))
    return res

_RESULT_FIELDS = ("coef", "half", "deviation_m", "curvature")


# -- Unequal reaches and the curvature carried along chains of short moves ------------------------

#: A blend between two lines reaches at most this many times further along one than along the
#: other (the longer move's side; past it the longer move keeps a straight middle).
REACH_RATIO = 12.0
#: Shares of the extra reach tried, in turn, until the blend keeps the tolerance (else: none).
_REACH_TRIES = (1.0, 0.5, 0.25)


@dataclass(frozen=True)
class Blends:
    """The corner blends of a run: coefficients (n, 6, 5) in w over the blend's length
    ``d_in + d_out`` (the parameter u along it is ``(d_in + d_out) w``), how far each reaches
    back along the move into the corner ``d_in`` and forward along the move out of it ``d_out``
    (n,) [m], the deviation from the programmed path (n,) [m] and the largest tip curvature
    (n,) [1/m]."""

    coef: np.ndarray
    d_in: np.ndarray
    d_out: np.ndarray
    deviation_m: np.ndarray
    curvature: np.ndarray


def _hermite_sum(P0, V0, A0, P1, V1, A1) -> np.ndarray:
    """:func:`hermite` as a sum over its six rows in order, element by element (each corner's
    coefficients the same whatever the other corners computed with it)."""
    data = (P0, V0, A0, P1, V1, A1)
    coef = np.empty((P0.shape[0], 6, 5))
    for j in range(6):
        acc = np.zeros_like(P0)
        for q in range(6):
            if _HERMITE[q, j] != 0.0:
                acc = acc + _HERMITE[q, j] * data[q]
        coef[:, j] = acc
    return coef


def polyline_deviation(coef: np.ndarray, corner: np.ndarray, ua: np.ndarray, ub: np.ndarray,
                       engine: str = "auto") -> np.ndarray:
    """The largest distance [m] of the tip of blends ``coef`` (n, 6, 5), over the probe points
    :data:`BLEND_PROBE`, from the programmed corner: the half-line back from ``corner`` (n, 3)
    along the move into it (``-ua``, unit (n, 3)) and the half-line forward along the move out
    (``ub``). By the compiled kernel (``engine``, see ``path.ENGINES``), the values of
    :func:`polyline_deviation_numpy` bit for bit."""
    coef = np.ascontiguousarray(coef, dtype=float)
    corner, ua, ub = (np.ascontiguousarray(a, dtype=float) for a in (corner, ua, ub))
    if coef.shape[0] and use_compiled(engine, polyline_deviation_kernel, coef.shape[0] * BLEND_PROBE.size):
        out = np.empty(coef.shape[0])
        polyline_deviation_kernel(coef, corner, ua, ub, BLEND_PROBE, out)
        return out
    return polyline_deviation_numpy(coef, corner, ua, ub)


def polyline_deviation_numpy(coef: np.ndarray, corner: np.ndarray, ua: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """:func:`polyline_deviation` by numpy (the reference)."""
    w = BLEND_PROBE[None, :, None]
    c = coef[:, None, :, :3]  # (n, 1, 6, 3)
    X = c[..., 0, :] + w * (c[..., 1, :] + w * (c[..., 2, :] + w * (c[..., 3, :] + w * (c[..., 4, :] + w * c[..., 5, :]))))
    rel = X - corner[:, None, :]

    def to_ray(u):
        u = u[:, None, :]
        s = np.maximum((rel[..., 0] * u[..., 0] + rel[..., 1] * u[..., 1]) + rel[..., 2] * u[..., 2], 0.0)
        e = rel - s[..., None] * u
        return np.sqrt((e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1]) + e[..., 2] * e[..., 2])

    return np.minimum(to_ray(-ua), to_ray(ub)).max(axis=1)


def carry_corners(pr, c: np.ndarray, sym: BlendResult, corner_tip: np.ndarray, v_m_s: np.ndarray,
                  accel_m_s2: float, tolerance_m: np.ndarray, d_max: np.ndarray, d_min: np.ndarray,
                  engine: str = "auto") -> Blends:
    """The blends of corners after moves c (n,) of ``pr`` (``moves.Prims``, c increasing), from
    their symmetric sizing ``sym`` (:func:`size_corners`, the other arguments as there):

    1. Unequal reaches. A corner between two lines whose blend reaches half the shorter move and
       wants more (its need: the larger of ``d_min`` and the reach its curvature asks for at the
       feed, ``d kappa v^2 / a``, as :func:`size_blends`) reaches further along the longer move,
       up to half of it, :data:`REACH_RATIO` times the shorter side, and ``2 need - d`` (the blend's
       length ``d_in + d_out`` is what its curvature and jerk scale with), as long as the blend
       keeps the tolerance (its largest distance from the two lines over its probe points) and
       its curvature does not grow; else a smaller share (:data:`_REACH_TRIES`), else none.
    2. The curvature carried. Where the blends of two consecutive corners meet at the middle of
       a line (each reaching half of it), both take there, as their end second derivative
       (with respect to u), the average second derivative ``A`` of the two together: the change
       of direction from the move before the first corner to the move after the second over the
       two blends' length, ``(t_next - t_prev) / (T_1 + T_2)`` (``T = d_in + d_out``; a polyline
       sampling a circle at any steps gives its curvature), its component along the line taken
       out (the path stays G2 and C2 in u, through the line's middle tangent to it; a chain of
       short moves sampling an arc then has about the arc's curvature all along instead of one
       that rises from zero and falls back within each move). A meeting point carries ``A`` only if
       both blends keep the tolerance with it whatever their other end carries; else both keep
       the lines' zero there.

    Each blend depends on the moves two away on either side of its corner (the windows of
    ``builder.PathBuilder.iter_stretches`` hold them); element by element, the same values
    whatever the other corners. ``engine`` computes (see ``path.ENGINES``), never what.
    """
    c = np.asarray(c, np.int64)
    n = c.size
    d_in, d_out = sym.half.copy(), sym.half.copy()
    coef, dev, kappa = sym.coef.copy(), sym.deviation_m.copy(), sym.curvature.copy()
    if n == 0:
        return Blends(coef, d_in, d_out, dev, kappa)
    great = pr.great_circle
    plain = (pr.kind == 0) & ~great  # lines, orientation linear in alpha, beta
    _, t_a, _ = pr.evaluate(c, pr.length[c])
    _, t_b, _ = pr.evaluate(c + 1, np.zeros(n))
    na, nb = np.linalg.norm(t_a[:, :3], axis=1), np.linalg.norm(t_b[:, :3], axis=1)
    lines = plain[c] & plain[c + 1] & (na > 1e-6) & (nb > 1e-6)
    with np.errstate(invalid="ignore", divide="ignore"):
        ua, ub = t_a[:, :3] / na[:, None], t_b[:, :3] / nb[:, None]
    h_a, h_b = 0.5 * pr.length[c], 0.5 * pr.length[c + 1]

    def ends(rows, di, do):
        return pr.evaluate(c[rows], pr.length[c[rows]] - di) + pr.evaluate(c[rows] + 1, do) + ((di + do)[:, None],)

    def build(rows, e, A0=None, A1=None):
        Pa, Va, Aa, Pb, Vb, Ab, T = e
        if A0 is not None:
            Aa, Ab = A0, A1
        cf = _hermite_sum(Pa, Va * T, Aa * (T * T), Pb, Vb * T, Ab * (T * T))
        return cf, polyline_deviation(cf, corner_tip[rows], ua[rows], ub[rows], engine)

    # 1. unequal reaches
    with np.errstate(invalid="ignore"):
        need = np.maximum(d_min, sym.half * sym.curvature * v_m_s**2 / accel_m_s2)
    d_s = sym.half
    room = np.minimum(np.minimum(np.maximum(h_a, h_b), REACH_RATIO * d_s), 2.0 * need - d_s)
    ext = np.flatnonzero(lines & (sym.half == d_max) & (room > d_s) & (h_a != h_b))
    if ext.size:
        long_a = h_a[ext] > h_b[ext]
        left = ext
        for share in _REACH_TRIES:
            if left.size == 0:
                break
            la = long_a[np.searchsorted(ext, left)]
            dl = np.where(share == 1.0, room[left], d_s[left] + share * (room[left] - d_s[left]))
            di, do = np.where(la, dl, d_s[left]), np.where(la, d_s[left], dl)
            cf, dv = build(left, ends(left, di, do))
            kp = blend_curvature(cf, engine)
            ok = (dv <= tolerance_m[left]) & (kp <= kappa[left])
            rows = left[ok]
            coef[rows], dev[rows], kappa[rows], d_in[rows], d_out[rows] = cf[ok], dv[ok], kp[ok], di[ok], do[ok]
            left = left[~ok]

    # 2. the curvature carried where two blends meet at the middle of a line
    M = pr.kind.shape[0]
    pos = np.full(M + 1, -1, np.int64)
    pos[c] = np.arange(n)
    m = c[1:][np.diff(c) == 1]  # moves with a blend at both ends: blends pos[m - 1] (before), pos[m] (after)
    kb, ka = pos[m - 1], pos[m]
    h_m = 0.5 * pr.length[m]
    cand = lines[kb] & lines[ka] & (d_out[kb] == h_m) & (d_in[ka] == h_m)
    m, kb, ka = m[cand], kb[cand], ka[cand]
    if m.size == 0:
        return Blends(coef, d_in, d_out, dev, kappa)
    T = d_in + d_out
    mean = (t_b[ka] - t_a[kb]) / (T[kb] + T[ka])[:, None]  # the two blends' turn over their length
    t_m = t_a[ka]  # the line's direction (unit in the path metric)
    g = np.concatenate([np.ones((m.size, 3)), np.repeat(pr.tool[m, None] ** 2, 2, axis=1)], axis=1)
    A = mean - ((mean * t_m * g).sum(axis=1))[:, None] * t_m
    A_start, A_end = np.zeros((n, 5)), np.zeros((n, 5))
    has_s, has_e = np.zeros(n, bool), np.zeros(n, bool)
    A_start[ka], has_s[ka] = A, True
    A_end[kb], has_e[kb] = A, True
    rows = np.flatnonzero(has_s | has_e)
    di, do = d_in[rows], d_out[rows]
    z = np.zeros((rows.size, 5))
    tol = tolerance_m[rows]
    ok_s, ok_e = ~has_s[rows], ~has_e[rows]  # (nothing to carry: nothing to refuse)
    both = has_s[rows] & has_e[rows]
    e = ends(rows, di, do)
    cf_s, dv_s = build(rows, e, A_start[rows], z)
    cf_e, dv_e = build(rows, e, z, A_end[rows])
    cf_b, dv_b = build(rows, e, A_start[rows], A_end[rows])
    fine_b = ~both | (dv_b <= tol)
    ok_s = ok_s | ((dv_s <= tol) & fine_b)
    ok_e = ok_e | ((dv_e <= tol) & fine_b)
    good_s, good_e = np.ones(n, bool), np.ones(n, bool)
    good_s[rows], good_e[rows] = ok_s, ok_e
    carried = good_e[kb] & good_s[ka]
    use_s, use_e = np.zeros(n, bool), np.zeros(n, bool)
    use_s[ka[carried]], use_e[kb[carried]] = True, True
    us, ue = use_s[rows], use_e[rows]  # each blend as built with what it carries
    for pick, cf, dv in ((us & ~ue, cf_s, dv_s), (~us & ue, cf_e, dv_e), (us & ue, cf_b, dv_b)):
        if pick.any():
            r = rows[pick]
            coef[r], dev[r], kappa[r] = cf[pick], dv[pick], blend_curvature(cf[pick], engine)
    return Blends(coef, d_in, d_out, dev, kappa)
