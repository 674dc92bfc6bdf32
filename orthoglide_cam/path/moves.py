"""A program's straight and circular moves as arrays, before blending (:func:`build_prims`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gcode import PLANE_AXES
from .primitives import PrimKind, arc_eval

__all__ = ["Prims", "build_prims", "MIN_MOVE_M"]

#: Moves shorter than this in the pose metric [m] are dropped.
MIN_MOVE_M = 1e-9


@dataclass
class Prims:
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
            X[m], D1[m], D2[m] = arc_eval(self.arcs[self.ref[idx[m]]], s[m])
        return X, D1, D2

    def move(self, i: int) -> "Prims":
        """Move i alone (its trimmed ends kept)."""
        sel = slice(i, i + 1)
        k, r = int(self.kind[i]), int(self.ref[i])
        lines_p = self.lines_p[r:r + 1] if k == PrimKind.LINE else self.lines_p[:0]
        arcs = self.arcs[r:r + 1] if k == PrimKind.ARC else self.arcs[:0]
        return Prims(kind=self.kind[sel].copy(), line=self.line[sel].copy(), length=self.length[sel].copy(),
                     feed_tip=self.feed_tip[sel].copy(), feed_ang=self.feed_ang[sel].copy(),
                     cutting=self.cutting[sel].copy(), ref=np.zeros(1, np.int64), row=self.row[sel].copy(),
                     tool=self.tool[sel].copy(), lines_p=lines_p.copy(), arcs=arcs.copy(), s0=self.s0[sel].copy(),
                     s1=self.s1[sel].copy())

    def then(self, b: "Prims") -> "Prims":
        """These moves, then those of b."""
        a = self
        ref = b.ref.copy()
        ref[b.kind == PrimKind.LINE] += a.lines_p.shape[0]
        ref[b.kind == PrimKind.ARC] += a.arcs.shape[0]
        cat = np.concatenate
        return Prims(kind=cat([a.kind, b.kind]), line=cat([a.line, b.line]), length=cat([a.length, b.length]),
                     feed_tip=cat([a.feed_tip, b.feed_tip]), feed_ang=cat([a.feed_ang, b.feed_ang]),
                     cutting=cat([a.cutting, b.cutting]), ref=cat([a.ref, ref]), row=cat([a.row, b.row]),
                     tool=cat([a.tool, b.tool]),
                     lines_p=cat([a.lines_p.reshape(-1, 2, 5), b.lines_p.reshape(-1, 2, 5)]),
                     arcs=cat([a.arcs.reshape(-1, 18), b.arcs.reshape(-1, 18)]), s0=cat([a.s0, b.s0]),
                     s1=cat([a.s1, b.s1]))


def _metric(delta: np.ndarray, angle_scale_m: np.ndarray) -> np.ndarray:
    """Lengths (n,) of pose differences (n, 5) in the path metric [m]."""
    return np.sqrt((delta[:, :3] ** 2).sum(axis=1) + angle_scale_m**2 * (delta[:, 3:] ** 2).sum(axis=1))


def build_prims(starts, ends, *, line, kind_is_arc, clockwise, centre, plane, turns, feed_tip, feed_ang, cutting,
                tool) -> Prims:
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
        axes = np.array([PLANE_AXES[int(pl)] for pl in (17, 18, 19)])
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
    return Prims(kind=kind[keep], line=np.asarray(line, np.int64)[keep], length=length[keep],
                 feed_tip=np.asarray(feed_tip, float)[keep], feed_ang=np.asarray(feed_ang, float)[keep],
                 cutting=np.asarray(cutting, bool)[keep], ref=ref[keep], row=np.arange(n)[keep],
                 tool=np.asarray(tool, float)[keep], lines_p=lines_p, arcs=arcs)
