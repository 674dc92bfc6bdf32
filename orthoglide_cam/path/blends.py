"""Corner blends: quintic Hermite curves in all five coordinates, sized for the feed.

A blend matches position, first and second derivative of both neighbours (the path is G2). Its
size ``d`` (how far it reaches back and forward along its two neighbours) is the smallest that
lets the corner be taken at the programmed feed ``v`` with a tip curvature radius
``R >= v^2 / a_max``, bounded by the path tolerance (deviation of the tip from the programmed
corner) and by half the length of each neighbour.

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
from ._kernel import size_corners as size_corners_kernel

__all__ = ["BlendResult", "BLEND_PROBE", "blend_curvature", "blend_curvature_numpy", "blend_derivatives",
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
