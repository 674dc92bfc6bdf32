"""The tool path: primitives (lines, arcs, corner blends) in the 5-D pose space.

A program becomes a sequence of *stretches*, each starting and ending at rest:

- a rest-to-rest move (G00, a move under exact stop G61/G61.1, the approach and the return);
- a blended run: consecutive G01/G02/G03 moves under G64, with a corner blend at every corner;
- a dwell (G04), standing still.

Geometry of a stretch is a :class:`Path`: primitives laid end to end along a parameter ``u``
[m]. ``u`` measures length in the pose space with the metric ``du^2 = |dp|^2 + (l_a |dtheta|)^2``,
where ``p`` is the tip position, ``theta = (alpha, beta)`` and ``l_a`` (``angle_scale_m``) turns
radians into metres (the tool length: tilting the tool by ``dtheta`` about its tip moves the
wrist centre by about ``l_a dtheta``). Lines and arcs are parameterized by this length; a blend
by ``2 d`` where ``d`` is how far it reaches back and forward along its two neighbours. All
derivatives are with respect to ``u``; the time law ``u(t)`` comes from ``planning``.

Corner blends are quintic Hermite curves in all five coordinates that match position, first and
second derivative of both neighbours: position, orientation and their rates and accelerations are
continuous (the path is G2). Their size ``d`` is the smallest that lets the corner be taken at the
programmed feed ``v`` with a tip curvature radius ``R >= v^2 / a_max``, bounded by the path
tolerance (deviation of the tip from the programmed corner) and by half the length of each
neighbour; where a bound binds, the corner is *slowed* to ``sqrt(a_max R)``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from . import _path_kernel

__all__ = ["PrimKind", "Path", "Stretch", "StretchKind", "PathBuilder", "build_prims", "size_blends"]


class PrimKind(IntEnum):
    LINE = 0
    ARC = 1
    BLEND = 2


class StretchKind(IntEnum):
    REST = 0  #: one move, rest to rest
    RUN = 1  #: blended run
    DWELL = 2  #: standing still


#: Evaluate blends with the compiled kernel where numba is installed (False: the numpy reference).
COMPILED = True
#: Blends are sampled at this many points to measure their deviation and curvature.
_BLEND_PROBE = 17
#: A corner turning by more than this (rad) is a reversal: no blend, the run stops there.
REVERSAL_ANGLE_RAD = math.radians(175.0)
#: A corner turning by less than this (rad) is tangent: no blend needed.
TANGENT_ANGLE_RAD = 1e-6
#: Moves shorter than this in the pose metric [m] are dropped.
MIN_MOVE_M = 1e-9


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


@dataclass
class Path:
    """Primitives laid end to end along ``u`` (see module docstring). Arrays have M rows.

    ``u0`` (M + 1,) start of each primitive along the path and the total length at the end;
    ``s0`` (M,) where each primitive starts in its own parameter (a trimmed line or arc starts
    past 0); ``line`` (M,) G-code line; ``feed_tip_m_s``, ``feed_ang_rad_s`` (M,) programmed
    feeds (``inf``: none); ``cutting`` (M,) True for feed moves (G01-G03).
    """

    kind: np.ndarray
    line: np.ndarray
    u0: np.ndarray
    s0: np.ndarray
    feed_tip_m_s: np.ndarray
    feed_ang_rad_s: np.ndarray
    cutting: np.ndarray
    slowed: np.ndarray  # (M,) bool: a blend whose size bound slows the corner
    ref: np.ndarray  # (M,) row into the kind's parameter array
    lines_p: np.ndarray  # (nL, 2, 5): start, unit direction (u-metric) of each line
    arcs: np.ndarray  # (nA, 18): see _arc_eval
    blends: np.ndarray  # (nB, 6, 5): monomial coefficients in w, and length in blend_len
    blend_len: np.ndarray  # (nB,)
    angle_scale_m: float

    @property
    def length(self) -> float:
        """Length along ``u`` [m] (a piece of a longer run starts at ``u0[0] > 0``)."""
        return float(self.u0[-1] - self.u0[0])

    @property
    def u_end(self) -> float:
        return float(self.u0[-1])

    def take(self, i0: int, i1: int) -> "Path":
        """Primitives i0..i1-1, at the same ``u``; only the parameters they use are kept."""
        sel = slice(i0, i1)
        kind, ref = self.kind[sel], self.ref[sel].copy()
        params = {}
        for k, name in ((PrimKind.LINE, "lines_p"), (PrimKind.ARC, "arcs"), (PrimKind.BLEND, "blends")):
            m = kind == k
            used = ref[m]
            params[name] = getattr(self, name)[used]
            ref[m] = np.arange(used.size)
        m = kind == PrimKind.BLEND
        return Path(kind=kind.copy(), line=self.line[sel].copy(), u0=self.u0[i0:i1 + 1].copy(), s0=self.s0[sel].copy(),
                    feed_tip_m_s=self.feed_tip_m_s[sel].copy(), feed_ang_rad_s=self.feed_ang_rad_s[sel].copy(),
                    cutting=self.cutting[sel].copy(), slowed=self.slowed[sel].copy(), ref=ref,
                    blend_len=self.blend_len[self.ref[sel][m]], angle_scale_m=self.angle_scale_m, **params)

    def shifted(self, offset_m: float) -> "Path":
        """The same primitives starting at ``u = offset_m`` (a shallow copy)."""
        out = Path(**{f: getattr(self, f) for f in self.__dataclass_fields__})
        out.u0 = self.u0 - self.u0[0] + offset_m
        return out

    @staticmethod
    def concat(*paths: "Path") -> "Path":
        """Paths laid end to end, each starting where the one before ends (``u0[0]`` of each
        equal to ``u0[-1]`` of the one before: see :meth:`shifted`)."""
        refs, offs = [], {name: 0 for name in ("lines_p", "arcs", "blends")}
        for p in paths:
            ref = p.ref.copy()
            for k, name in ((PrimKind.LINE, "lines_p"), (PrimKind.ARC, "arcs"), (PrimKind.BLEND, "blends")):
                ref[p.kind == k] += offs[name]
                offs[name] += getattr(p, name).shape[0]
            refs.append(ref)

        def cat(field):
            return np.concatenate([getattr(p, field) for p in paths])

        return Path(kind=cat("kind"), line=cat("line"), u0=np.concatenate([p.u0[:-1] for p in paths] + [paths[-1].u0[-1:]]),
                    s0=cat("s0"), feed_tip_m_s=cat("feed_tip_m_s"), feed_ang_rad_s=cat("feed_ang_rad_s"),
                    cutting=cat("cutting"), slowed=cat("slowed"), ref=np.concatenate(refs), lines_p=cat("lines_p"),
                    arcs=cat("arcs"), blends=cat("blends"), blend_len=cat("blend_len"),
                    angle_scale_m=paths[0].angle_scale_m)

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    def locate(self, u: np.ndarray) -> np.ndarray:
        """Index (n,) of the primitive holding each u (n,)."""
        idx = np.searchsorted(self.u0, u, side="right") - 1
        return np.clip(idx, 0, len(self) - 1)

    def evaluate(self, u, idx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose ``X`` (n, 5) and its derivatives ``X'``, ``X''`` with respect to ``u`` at u (n,).

        Derivatives are in metric units: pose units per metre of ``u``. ``idx`` (n,) names the
        primitive of each point (a point on a boundary then takes the side asked for); by
        default the one that holds it (:meth:`locate`).
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if idx is None:
            idx = self.locate(u)
        s = self.s0[idx] + (u - self.u0[idx])
        n = u.shape[0]
        X = np.empty((n, 5))
        D1 = np.empty((n, 5))
        D2 = np.empty((n, 5))
        kinds = self.kind[idx]
        for kind, fn in ((PrimKind.LINE, self._lines), (PrimKind.ARC, self._arcs), (PrimKind.BLEND, self._blends)):
            m = kinds == kind
            if m.any():
                X[m], D1[m], D2[m] = fn(self.ref[idx[m]], s[m])
        return X, D1, D2

    def _lines(self, r, s):
        p0, d = self.lines_p[r, 0], self.lines_p[r, 1]
        return p0 + d * s[:, None], d, np.zeros_like(d)

    def _arcs(self, r, s):
        return _arc_eval(self.arcs[r], s)

    def _blends(self, r, s):
        if _path_kernel.blend_eval is not None and COMPILED:
            return _path_kernel.blend_eval(self.blends, self.blend_len, r, s)
        return _blend_eval(self.blends[r], self.blend_len[r], s)


def _arc_eval(a: np.ndarray, s: np.ndarray):
    """Arc rows ``a`` (n, 18) at local parameter s (n,) [m].

    Row layout: centre (3), axis indices i, j, k (3), r0, dr, phi0, dphi, h0, dh, theta0 (2),
    dtheta (2), length, (unused). With sigma = s / length: radius r0 + dr sigma, angle
    phi0 + dphi sigma in the (i, j) plane, axial coordinate h0 + dh sigma, orientation linear.
    """
    C = a[:, 0:3]
    ii, jj, kk = a[:, 3].astype(int), a[:, 4].astype(int), a[:, 5].astype(int)
    r0, dr, phi0, dphi, h0, dh = (a[:, 6 + k] for k in range(6))
    th0, dth, length = a[:, 12:14], a[:, 14:16], a[:, 16]
    sig = s / length
    r = r0 + dr * sig
    phi = phi0 + dphi * sig
    c, sn = np.cos(phi), np.sin(phi)
    n = s.shape[0]
    rows = np.arange(n)
    X = np.empty((n, 5))
    D1 = np.zeros((n, 5))
    D2 = np.zeros((n, 5))
    X[:, :3] = C
    X[rows, ii] += r * c
    X[rows, jj] += r * sn
    X[rows, kk] = h0 + dh * sig
    X[:, 3:] = th0 + dth * sig[:, None]
    inv = 1.0 / length
    D1[rows, ii] = (dr * c - r * dphi * sn) * inv
    D1[rows, jj] = (dr * sn + r * dphi * c) * inv
    D1[rows, kk] = dh * inv
    D1[:, 3:] = dth * inv[:, None]
    inv2 = inv * inv
    D2[rows, ii] = (-2 * dr * dphi * sn - r * dphi**2 * c) * inv2
    D2[rows, jj] = (2 * dr * dphi * c - r * dphi**2 * sn) * inv2
    return X, D1, D2


def _blend_eval(coef: np.ndarray, length: np.ndarray, s: np.ndarray):
    """Blend rows: coef (n, 6, 5) monomials in w = s / length; derivatives w.r.t. s."""
    w = s / length
    one, zero = np.ones_like(w), np.zeros_like(w)
    w2 = w * w
    w3 = w2 * w
    w4 = w3 * w
    # powers of w and their derivatives, contracted with the coefficients in one pass each
    P0 = np.stack([one, w, w2, w3, w4, w4 * w], axis=1)
    P1 = np.stack([zero, one, 2 * w, 3 * w2, 4 * w3, 5 * w4], axis=1)
    P2 = np.stack([zero, zero, 2 * one, 6 * w, 12 * w2, 20 * w3], axis=1)
    inv = (1.0 / length)[:, None]
    return (np.einsum("nk,nkd->nd", P0, coef), np.einsum("nk,nkd->nd", P1, coef) * inv,
            np.einsum("nk,nkd->nd", P2, coef) * inv * inv)


# --- building ------------------------------------------------------------------------------


_PLANE_AXES = {17: (0, 1, 2), 18: (2, 0, 1), 19: (1, 2, 0)}


@dataclass
class _Prims:
    """All straight and circular moves of a program, as arrays (M rows), before blending.

    ``s0``/``s1`` are the trimmed ends of each move in its own parameter (a blend takes ``d``
    from each side); ``ref`` indexes ``lines_p`` or ``arcs``; ``row`` is the program row.
    """

    kind: np.ndarray
    line: np.ndarray
    length: np.ndarray
    feed_tip: np.ndarray
    feed_ang: np.ndarray
    cutting: np.ndarray
    ref: np.ndarray
    row: np.ndarray
    tool: np.ndarray
    lines_p: np.ndarray
    arcs: np.ndarray
    s0: np.ndarray = None  # type: ignore[assignment]
    s1: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self):
        if self.s0 is None:
            self.s0 = np.zeros(self.kind.shape[0])
        if self.s1 is None:
            self.s1 = self.length.copy()

    def evaluate(self, idx: np.ndarray, s: np.ndarray):
        """Pose and u-derivatives (n, 5) of moves idx (n,) at their own parameter s (n,)."""
        n = idx.shape[0]
        X, D1, D2 = np.empty((n, 5)), np.empty((n, 5)), np.zeros((n, 5))
        k = self.kind[idx]
        m = k == PrimKind.LINE
        if m.any():
            r = self.ref[idx[m]]
            p0, d = self.lines_p[r, 0], self.lines_p[r, 1]
            X[m], D1[m] = p0 + d * s[m, None], d
        m = k == PrimKind.ARC
        if m.any():
            X[m], D1[m], D2[m] = _arc_eval(self.arcs[self.ref[idx[m]]], s[m])
        return X, D1, D2


def _prims_take(pr: _Prims, i: int) -> _Prims:
    """Move i of ``pr`` alone (its trimmed ends kept)."""
    sel = slice(i, i + 1)
    k, r = int(pr.kind[i]), int(pr.ref[i])
    lines_p = pr.lines_p[r:r + 1] if k == PrimKind.LINE else pr.lines_p[:0]
    arcs = pr.arcs[r:r + 1] if k == PrimKind.ARC else pr.arcs[:0]
    return _Prims(kind=pr.kind[sel].copy(), line=pr.line[sel].copy(), length=pr.length[sel].copy(),
                  feed_tip=pr.feed_tip[sel].copy(), feed_ang=pr.feed_ang[sel].copy(), cutting=pr.cutting[sel].copy(),
                  ref=np.zeros(1, np.int64), row=pr.row[sel].copy(), tool=pr.tool[sel].copy(), lines_p=lines_p.copy(),
                  arcs=arcs.copy(), s0=pr.s0[sel].copy(), s1=pr.s1[sel].copy())


def _prims_cat(a: _Prims, b: _Prims) -> _Prims:
    """Moves of a, then those of b."""
    ref = b.ref.copy()
    ref[b.kind == PrimKind.LINE] += a.lines_p.shape[0]
    ref[b.kind == PrimKind.ARC] += a.arcs.shape[0]
    cat = np.concatenate
    return _Prims(kind=cat([a.kind, b.kind]), line=cat([a.line, b.line]), length=cat([a.length, b.length]),
                  feed_tip=cat([a.feed_tip, b.feed_tip]), feed_ang=cat([a.feed_ang, b.feed_ang]),
                  cutting=cat([a.cutting, b.cutting]), ref=cat([a.ref, ref]), row=cat([a.row, b.row]),
                  tool=cat([a.tool, b.tool]), lines_p=cat([a.lines_p.reshape(-1, 2, 5), b.lines_p.reshape(-1, 2, 5)]),
                  arcs=cat([a.arcs.reshape(-1, 18), b.arcs.reshape(-1, 18)]), s0=cat([a.s0, b.s0]),
                  s1=cat([a.s1, b.s1]))


def _metric(delta: np.ndarray, angle_scale_m: np.ndarray) -> np.ndarray:
    """Lengths (n,) of pose differences (n, 5) in the path metric [m]."""
    return np.sqrt((delta[:, :3] ** 2).sum(axis=1) + angle_scale_m**2 * (delta[:, 3:] ** 2).sum(axis=1))


def build_prims(starts, ends, *, line, kind_is_arc, clockwise, centre, plane, turns, feed_tip, feed_ang, cutting,
                tool) -> _Prims:
    """Straight (kind_is_arc False) and circular moves from start to end poses, all at once.

    Arcs: ``centre`` (n, 3), ``plane`` 17 = XY (normal +Z), 18 = ZX (normal +Y), 19 = YZ (normal
    +X); clockwise as seen from the normal's positive end. A start and end at the same angle is a
    full circle; ``turns`` > 1 adds whole turns. The radius is interpolated linearly from start to
    end so that both ends are met exactly (the reader bounds their difference). Helical motion and
    the orientation are linear along the arc. Moves of no length are dropped.
    """
    starts, ends = np.asarray(starts, float), np.asarray(ends, float)
    n = starts.shape[0]
    delta = ends - starts
    length = _metric(delta, tool)
    arcs = np.zeros((0, 18))
    is_arc = np.asarray(kind_is_arc, bool)
    if is_arc.any():
        ia = np.flatnonzero(is_arc)
        axes = np.array([_PLANE_AXES[int(pl)] for pl in (17, 18, 19)])
        pl = np.asarray(plane)[ia].astype(int) - 17
        i, j, k = axes[pl, 0], axes[pl, 1], axes[pl, 2]
        rows = np.arange(ia.size)
        p0, p1, C = starts[ia], ends[ia], np.asarray(centre, float)[ia]
        di0, dj0 = p0[rows, i] - C[rows, i], p0[rows, j] - C[rows, j]
        di1, dj1 = p1[rows, i] - C[rows, i], p1[rows, j] - C[rows, j]
        r0, r1 = np.hypot(di0, dj0), np.hypot(di1, dj1)
        phi0, phi1 = np.arctan2(dj0, di0), np.arctan2(dj1, di1)
        two_pi = 2.0 * math.pi
        cw = np.asarray(clockwise, bool)[ia]
        sweep = np.where(cw, -np.mod(phi0 - phi1, two_pi), np.mod(phi1 - phi0, two_pi))
        full = np.abs(sweep) < 1e-12
        sweep = np.where(full, np.where(cw, -two_pi, two_pi), sweep)
        extra = np.maximum(np.asarray(turns)[ia].astype(int), 1) - 1
        sweep = sweep + np.where(cw, -two_pi, two_pi) * extra
        dh = p1[rows, k] - p0[rows, k]
        dth = p1[:, 3:] - p0[:, 3:]
        rm = 0.5 * (r0 + r1)
        alen = np.sqrt((rm * sweep) ** 2 + dh**2 + tool[ia] ** 2 * (dth**2).sum(axis=1))
        length[ia] = alen
        arcs = np.zeros((ia.size, 18))
        arcs[:, 0:3] = C
        arcs[:, 3], arcs[:, 4], arcs[:, 5] = i, j, k
        arcs[:, 6], arcs[:, 7], arcs[:, 8], arcs[:, 9] = r0, r1 - r0, phi0, sweep
        arcs[:, 10], arcs[:, 11] = p0[rows, k], dh
        arcs[:, 12:14], arcs[:, 14:16], arcs[:, 16] = p0[:, 3:], dth, alen
    keep = length >= MIN_MOVE_M
    kind = np.where(is_arc, PrimKind.ARC, PrimKind.LINE).astype(np.int8)
    ref = np.zeros(n, dtype=np.int64)
    ref[~is_arc] = np.arange(int((~is_arc).sum()))
    ref[is_arc] = np.arange(int(is_arc.sum()))
    with np.errstate(invalid="ignore", divide="ignore"):
        lines_p = np.stack([starts[~is_arc], delta[~is_arc] / length[~is_arc, None]], axis=1)
    return _Prims(kind=kind[keep], line=np.asarray(line, np.int64)[keep], length=length[keep],
                  feed_tip=np.asarray(feed_tip, float)[keep], feed_ang=np.asarray(feed_ang, float)[keep],
                  cutting=np.asarray(cutting, bool)[keep], ref=ref[keep], row=np.arange(n)[keep],
                  tool=np.asarray(tool, float)[keep], lines_p=lines_p, arcs=arcs)


def tip_curvature(D1: np.ndarray, D2: np.ndarray) -> np.ndarray:
    """Curvature [1/m] of the tip path, from pose derivatives (n, 5) along any parameter."""
    p1, p2 = D1[..., :3], D2[..., :3]
    speed = np.linalg.norm(p1, axis=-1)
    cross = np.linalg.norm(np.cross(p1, p2), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = cross / speed**3
    return np.where(speed > 1e-9, k, 0.0)


def _hermite(P0, V0, A0, P1, V1, A1) -> np.ndarray:
    """Monomial coefficients (n, 6, 5) of quintic Hermite curves on w in [0, 1]."""
    data = np.stack([P0, V0, A0, P1, V1, A1], axis=1)  # (n, 6, 5)
    return np.einsum("kc,nkd->ncd", _HERMITE, data)


@dataclass(frozen=True)
class BlendResult:
    coef: np.ndarray  # (n, 6, 5)
    half: np.ndarray  # (n,) d [m]
    deviation_m: np.ndarray  # (n,)
    curvature: np.ndarray  # (n,) max tip curvature [1/m]


def size_blends(ends_a, starts_b, corner_tip, v_m_s, accel_m_s2, tolerance_m, d_max, d_min=None) -> BlendResult:
    """Choose and build the corner blends of n corners at once (blocks of corners: bounded memory)."""
    n = np.asarray(d_max).shape[0]
    d_min = np.zeros(n) if d_min is None else np.asarray(d_min, float)
    parts = []
    for a in range(0, n, _BLEND_BLOCK):
        sl = slice(a, min(a + _BLEND_BLOCK, n))
        parts.append(_size_blends(lambda d, sl=sl: ends_a(d, sl), lambda d, sl=sl: starts_b(d, sl), corner_tip[sl],
                                  v_m_s[sl], accel_m_s2, tolerance_m[sl], np.asarray(d_max)[sl], d_min[sl]))
    if not parts:
        z = np.zeros(0)
        return BlendResult(np.zeros((0, 6, 5)), z, z, z)
    return BlendResult(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("coef", "half", "deviation_m", "curvature")))


#: Corners per block when sizing blends.
_BLEND_BLOCK = 4096


def _size_blends(ends_a, starts_b, corner_tip, v_m_s, accel_m_s2, tolerance_m, d_max, d_min) -> BlendResult:
    """Choose and build the corner blends of n corners at once.

    ``ends_a(d)`` and ``starts_b(d)`` give, for an array d (n,) of reach lengths, the pose and
    its first and second u-derivatives (each (n, 5)) at distance d before the end of the move
    into the corner and d after the start of the move out of it. ``corner_tip`` (n, 3) are the
    programmed corners; ``v_m_s`` (n,) the feed through them.
    """
    probe = np.linspace(0.0, 1.0, _BLEND_PROBE)

    def build(d):
        Pa, Va, Aa = ends_a(d)
        Pb, Vb, Ab = starts_b(d)
        T = (2.0 * d)[:, None]
        coef = _hermite(Pa, Va * T, Aa * T**2, Pb, Vb * T, Ab * T**2)
        n = d.shape[0]
        w = np.broadcast_to(probe, (n, probe.size))
        c = coef[:, None]  # (n, 1, 6, 5)
        ww = w[..., None]
        dX = c[:, :, 1] + ww * (2 * c[:, :, 2] + ww * (3 * c[:, :, 3] + ww * (4 * c[:, :, 4] + ww * 5 * c[:, :, 5])))
        ddX = 2 * c[:, :, 2] + ww * (6 * c[:, :, 3] + ww * (12 * c[:, :, 4] + ww * 20 * c[:, :, 5]))
        kappa = tip_curvature(dX, ddX).max(axis=1)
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




@dataclass
class Stretch:
    """A part of the motion between two rests."""

    kind: StretchKind
    path: Path | None
    tool_length_m: float
    rapid: bool = False  #: G00 (rest-to-rest at the machine's rapid limits)
    pose: np.ndarray | None = None  #: DWELL: where the tool stands
    dwell_s: float = 0.0
    line: int = 0  #: DWELL: its line
    more: bool = False  #: RUN: the next stretch continues this run (a piece of a long run)

    @property
    def first_line(self) -> int:
        return int(self.path.line[0]) if self.path is not None else self.line

    @property
    def last_line(self) -> int:
        return int(self.path.line[-1]) if self.path is not None else self.line


def _path_of(pr: _Prims, idx: np.ndarray, blend_after: np.ndarray, blends: "BlendResult | None",
             slowed: np.ndarray | None, bref: np.ndarray | None) -> Path:
    """A Path of moves idx (k,) of ``pr`` with the blends after each (``blend_after`` (k,) index
    into the blend arrays, or -1)."""
    k = idx.size
    has = blend_after >= 0
    nb = int(has.sum())
    total = k + nb
    pos_prim = np.arange(k) + np.concatenate([[0], np.cumsum(has)[:-1]])
    pos_blend = pos_prim[has] + 1
    kind = np.empty(total, np.int8)
    line = np.empty(total, np.int64)
    length = np.empty(total)
    s0 = np.zeros(total)
    ftip = np.empty(total)
    fang = np.empty(total)
    cut = np.empty(total, bool)
    slow = np.zeros(total, bool)
    ref = np.empty(total, np.int64)
    kind[pos_prim] = pr.kind[idx]
    line[pos_prim] = pr.line[idx]
    length[pos_prim] = pr.s1[idx] - pr.s0[idx]
    s0[pos_prim] = pr.s0[idx]
    ftip[pos_prim] = pr.feed_tip[idx]
    fang[pos_prim] = pr.feed_ang[idx]
    cut[pos_prim] = pr.cutting[idx]
    ref[pos_prim] = pr.ref[idx]
    if nb:
        b = blend_after[has]
        a_i = idx[has]
        n_i = a_i + 1  # (idx is contiguous; a piece's last blend leads into the held move)
        kind[pos_blend] = PrimKind.BLEND
        line[pos_blend] = pr.line[n_i]  # a blend belongs to the block it leads into
        length[pos_blend] = 2.0 * blends.half[b]
        ftip[pos_blend] = np.minimum(pr.feed_tip[a_i], pr.feed_tip[n_i])
        fang[pos_blend] = np.minimum(pr.feed_ang[a_i], pr.feed_ang[n_i])
        cut[pos_blend] = pr.cutting[a_i] & pr.cutting[n_i]
        slow[pos_blend] = slowed[b]
        ref[pos_blend] = bref[b]
    u0 = np.concatenate([[0.0], np.cumsum(length)])
    whole = Path(kind=kind, line=line, u0=u0, s0=s0, feed_tip_m_s=ftip, feed_ang_rad_s=fang, cutting=cut, slowed=slow,
                 ref=ref, lines_p=pr.lines_p, arcs=pr.arcs, blends=_BLENDS_EMPTY if blends is None else blends.coef,
                 blend_len=np.zeros(0) if blends is None else 2.0 * blends.half, angle_scale_m=float(pr.tool[idx[0]]))
    return whole.take(0, total)  # with only the parameters of its own primitives


_BLENDS_EMPTY = np.zeros((0, 6, 5))


class PathBuilder:
    """Turns a read program into stretches (see module docstring)."""

    def __init__(self, *, accel_m_s2: float, tolerance_m: float, speed_scale: float, default_tool_length_m: float,
                 accel_prismatic_m_s2: float = math.inf, accel_wrist_rad_s2: float = math.inf):
        self.accel = accel_m_s2
        self.accel_prismatic = accel_prismatic_m_s2
        self.accel_wrist = accel_wrist_rad_s2
        self.tolerance = tolerance_m
        self.scale = speed_scale
        self.tool = default_tool_length_m

    def stretches(self, program, *, home_pose, approach: bool = True) -> list[Stretch]:
        """All stretches of a program, each blended run whole (see :meth:`iter_stretches`)."""
        return list(self.iter_stretches(program, home_pose=home_pose, approach=approach))

    def iter_stretches(self, program, *, home_pose, approach: bool = True, window_rows: int | None = None):
        """The stretches of a program, one after the other, with the approach from and the
        return to ``home_pose``.

        The program's first pose is the end of its first straight move: the approach (line 0)
        brings the tool there from home, so that move has nothing left to do (with
        ``approach=False`` the tool is taken to be there already).

        With ``window_rows``, the program is built that many rows at a time (bounded memory on
        long programs): a blended run longer than a window comes as several pieces, each but
        the last with ``more`` set; the geometry is the same as built whole (a corner blend
        depends only on its two moves, so the last move of a window waits for the next one).
        """
        from .gcode import MoveKind

        n = len(program)
        kind = np.asarray(program.kind)
        ends = program.end
        exact = np.asarray(program.exact_stop)
        is_motion = kind != MoveKind.DWELL
        any_motion = bool(is_motion.any())
        m_first = int(np.argmax(is_motion)) if any_motion else -1
        m_last = n - 1 - int(np.argmax(is_motion[::-1])) if any_motion else -1

        def tool_of(rows):
            t = program.tool_length_m[rows]
            return np.where(np.isnan(t), self.tool, t)

        first = 0
        first_pose = np.asarray(program.start, float)
        if any_motion and kind[m_first] in (MoveKind.RAPID, MoveKind.LINE):
            first = m_first + 1
            first_pose = ends[m_first].copy()
        for d in np.flatnonzero(kind[:first] == MoveKind.DWELL):
            yield self._dwell(program, int(d), np.asarray(program.start, float), float(tool_of(d)))
        if approach:
            yield from self._rest(np.asarray(home_pose, float), first_pose,
                                  tool=float(tool_of(0)) if n else self.tool)
        window = max(int(window_rows or (n - first)), 1)
        carry: tuple[_Prims, int] | None = None  # the last move of the previous window, its row
        dwells: deque[int] = deque()
        pose_before = first_pose
        for r0 in range(first, n, window):
            r1 = min(n, r0 + window)
            hold = r1 < n  # keep the last move for the next window's corner
            rows = np.arange(r0, r1)
            dwells.extend(rows[kind[rows] == MoveKind.DWELL].tolist())
            mrows = rows[is_motion[r0:r1]]
            mk = kind[mrows]
            is_arc = (mk == MoveKind.ARC_CW) | (mk == MoveKind.ARC_CCW)
            st0 = ends[np.maximum(mrows - 1, 0)].copy()  # a row starts where the one before ends
            st0[mrows == 0] = program.start
            en0 = ends[mrows]
            feed = program.feed_m_s[mrows]
            rapid = mk == MoveKind.RAPID
            translates = is_arc | (np.linalg.norm(en0[:, :3] - st0[:, :3], axis=1) > MIN_MOVE_M)
            ftip = np.where(rapid, np.inf, np.where(translates, feed, np.inf))
            fang = np.where(rapid, np.inf, np.where(translates, np.inf, feed))
            pr = build_prims(st0, en0, line=program.line[mrows], kind_is_arc=is_arc, clockwise=mk == MoveKind.ARC_CW,
                             centre=program.centre[mrows], plane=program.plane[mrows], turns=program.turns[mrows],
                             feed_tip=ftip, feed_ang=fang, cutting=~rapid, tool=tool_of(mrows))
            prow = mrows[pr.row]  # program row of each move
            if carry is not None:
                pr = _prims_cat(carry[0], pr)
                prow = np.concatenate([[carry[1]], prow])
            M = prow.size
            if M == 0:
                continue
            blended = (kind[prow] != MoveKind.RAPID) & ~exact[prow]
            # Runs: consecutive blended moves with no rapid, exact stop, dwell or tool change between.
            joinable = np.zeros(M, bool)  # move i joins the run of move i-1
            if M > 1:
                lo = int(prow[0])
                cum = np.concatenate([[0], np.cumsum(kind[lo:r1] == MoveKind.DWELL)])
                between = (cum[prow[1:] - lo] - cum[prow[:-1] + 1 - lo]) > 0
                joinable[1:] = blended[1:] & blended[:-1] & ~between & (pr.tool[1:] == pr.tool[:-1])
            tol = program.tolerance_m[prow]
            tol = np.where(np.isnan(tol), self.tolerance, tol)
            blends, slowed, bref, blend_after, split = self._blend(pr, joinable, tol)
            bounds = np.concatenate([np.flatnonzero(~joinable | split), [M]])
            bounds[0] = 0
            for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
                more = hold and b == M
                if more:
                    b -= 1  # the held move
                    if b == a:
                        break
                while dwells and dwells[0] < prow[a]:
                    r = dwells.popleft()
                    yield self._dwell(program, r, pose_before, float(tool_of(r)))
                idx = np.arange(a, b)
                after = blend_after[a:b].copy()
                if not more:
                    after[-1] = -1
                path = _path_of(pr, idx, after, blends, slowed, bref)
                if b - a == 1 and not blended[a] and not more:
                    yield Stretch(StretchKind.REST, path, float(pr.tool[a]),
                                  rapid=bool(kind[prow[a]] == MoveKind.RAPID))
                else:
                    yield Stretch(StretchKind.RUN if blended[a] else StretchKind.REST, path, float(pr.tool[a]),
                                  more=more)
                pose_before = ends[prow[b - 1]]
            carry = (_prims_take(pr, M - 1), int(prow[M - 1])) if hold else None
        for r in dwells:
            yield self._dwell(program, r, pose_before, float(tool_of(r)))
        if approach:
            last = ends[m_last] if any_motion else first_pose
            yield from self._rest(last, np.asarray(home_pose, float), tool=float(tool_of(n - 1)) if n else self.tool)

    def _blend(self, pr: _Prims, joinable: np.ndarray, tol: np.ndarray):
        """Blends at every corner between joinable moves; reversals split the run instead."""
        M = pr.kind.shape[0]
        split = np.zeros(M, bool)
        blend_after = np.full(M, -1, np.int64)
        c = np.flatnonzero(joinable[1:])  # corner between move c and c + 1
        if c.size == 0:
            return None, None, None, blend_after, split
        _, t_out, _ = pr.evaluate(c, pr.length[c])
        _, t_in, _ = pr.evaluate(c + 1, np.zeros(c.size))
        cosang = (t_out * t_in).sum(axis=1) / (np.linalg.norm(t_out, axis=1) * np.linalg.norm(t_in, axis=1))
        ang = np.arccos(np.clip(cosang, -1.0, 1.0))
        rev = ang > REVERSAL_ANGLE_RAD
        split[c[rev] + 1] = True
        keep = (~rev) & (ang > TANGENT_ANGLE_RAD)
        c = c[keep]
        if c.size == 0:
            return None, None, None, blend_after, split
        d_max = 0.5 * np.minimum(pr.length[c], pr.length[c + 1])
        v = np.minimum(pr.feed_tip[c], pr.feed_tip[c + 1]) * self.scale
        v = np.where(np.isfinite(v), v, 0.0)
        corner = pr.evaluate(c, pr.length[c])[0]

        def ends_a(d, sl):
            cc = c[sl]
            return pr.evaluate(cc, pr.length[cc] - d)

        def starts_b(d, sl):
            return pr.evaluate(c[sl] + 1, d)

        # The tool's orientation and the wrist centre turn at the corner too: reach far enough
        # that their rates change within the wrist's and the sliders' acceleration (a quintic
        # blend changes a rate dX' over 2 d with a peak acceleration 15/8 dX' v^2 / (2 d)).
        ta, tb = t_out[keep], t_in[keep]
        tool = pr.tool[c]
        sa, ca, sb, cb = (f(corner[:, k]) for k, f in ((3, np.sin), (3, np.cos), (4, np.sin), (4, np.cos)))
        z = np.zeros_like(sa)
        d_a = np.stack([z, -ca * cb, -sa * cb], axis=1)
        d_b = np.stack([cb, sa * sb, -ca * sb], axis=1)
        dth = tb[:, 3:] - ta[:, 3:]
        dc = (tb[:, :3] - ta[:, :3]) + tool[:, None] * (d_a * dth[:, :1] + d_b * dth[:, 1:])
        v_u = v / np.maximum(np.linalg.norm(ta[:, :3], axis=1), 1e-9)
        d_joint = 15.0 / 16.0 * v_u**2 * np.maximum(np.linalg.norm(dc, axis=1) / self.accel_prismatic,
                                                      np.abs(dth).max(axis=1) / self.accel_wrist)
        res = size_blends(ends_a, starts_b, corner[:, :3], v, self.accel, tol[c + 1], d_max, d_joint)
        slowed = res.curvature * v**2 > self.accel * (1.0 + 1e-6)
        pr.s1[c] = pr.length[c] - res.half
        pr.s0[c + 1] = res.half
        blend_after[c] = np.arange(c.size)
        return res, slowed, np.arange(c.size), blend_after, split

    def _rest(self, p0, p1, *, tool: float):
        p0, p1 = np.asarray(p0, float)[None], np.asarray(p1, float)[None]
        pr = build_prims(p0, p1, line=[0], kind_is_arc=[False], clockwise=[False], centre=np.full((1, 3), np.nan),
                         plane=[17], turns=[0], feed_tip=[np.inf], feed_ang=[np.inf], cutting=[False],
                         tool=np.array([tool]))
        if pr.kind.size:
            yield Stretch(StretchKind.REST, _path_of(pr, np.array([0]), np.array([-1]), None, None, None), tool,
                          rapid=True)

    def _dwell(self, program, k, pose, tool):
        return Stretch(StretchKind.DWELL, None, float(tool), pose=np.asarray(pose, float).copy(),
                       dwell_s=float(program.dwell_s[k]), line=int(program.line[k]))
