"""A program's straight and circular moves as arrays, before blending (:func:`build_prims`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gcode import PLANE_AXES
from ..kinematics import axis_of_alpha_beta
from .primitives import PrimKind, arc_eval, great_circle_params, line_eval

__all__ = ["Prims", "build_prims", "MIN_MOVE_M", "great_circle_of", "great_circle_extremes",
           "great_circle_feed_ratios", "GREAT_CIRCLE_MIN_RAD"]

#: Moves shorter than this in the pose metric [m] are dropped.
MIN_MOVE_M = 1e-9
#: A great-circle move whose end axes are closer than this [rad] turns the tool linearly in
#: alpha and beta (the two then differ by less than ~1e-24 rad); so does one whose end axes are
#: within this of opposite (no single great circle joins them).
GREAT_CIRCLE_MIN_RAD = 1e-12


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
            X[m], D1[m], D2[m] = line_eval(self.lines_p, self.ref[idx[m]], s[m])
        m = k == PrimKind.ARC
        if m.any():
            X[m], D1[m], D2[m] = arc_eval(self.arcs[self.ref[idx[m]]], s[m])
        return X, D1, D2

    @property
    def great_circle(self) -> np.ndarray:
        """(M,) bool: moves whose tool axis turns on a great circle (Theta > 0)."""
        return great_circle_params(self.kind, self.ref, self.lines_p, self.arcs)[0] > 0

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

    def take(self, i0: int, i1: int) -> "Prims":
        """Moves i0..i1-1 (their trimmed ends kept), with only the parameters they use."""
        sel = slice(i0, i1)
        kind, ref = self.kind[sel], self.ref[sel].copy()
        params = {}
        for k, name in ((PrimKind.LINE, "lines_p"), (PrimKind.ARC, "arcs")):
            m = kind == k
            params[name] = getattr(self, name)[ref[m]].copy()
            ref[m] = np.arange(int(m.sum()))
        return Prims(kind=kind.copy(), line=self.line[sel].copy(), length=self.length[sel].copy(),
                     feed_tip=self.feed_tip[sel].copy(), feed_ang=self.feed_ang[sel].copy(),
                     cutting=self.cutting[sel].copy(), ref=ref, row=self.row[sel].copy(), tool=self.tool[sel].copy(),
                     s0=self.s0[sel].copy(), s1=self.s1[sel].copy(), **params)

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
                     lines_p=cat([a.lines_p.reshape(-1, 4, 5), b.lines_p.reshape(-1, 4, 5)]),
                     arcs=cat([a.arcs.reshape(-1, ARC_COLUMNS), b.arcs.reshape(-1, ARC_COLUMNS)]), s0=cat([a.s0, b.s0]),
                     s1=cat([a.s1, b.s1]))


def _metric(delta: np.ndarray, angle_scale_m: np.ndarray) -> np.ndarray:
    """Lengths (n,) of pose differences (n, 5) in the path metric [m]."""
    return np.sqrt((delta[:, :3] ** 2).sum(axis=1) + angle_scale_m**2 * (delta[:, 3:] ** 2).sum(axis=1))


#: Columns of an arc row (primitives.arc_eval).
ARC_COLUMNS = 24


def great_circle_of(ab0: np.ndarray, ab1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The great circles from orientations ab0 to ab1 (n, 2) [rad]: Theta (n,) the angle between
    the tool axes [rad], axis0 (n, 3) the start axis and w (n, 3) the unit vector orthogonal to it
    in the circle's plane towards the end axis (``axis1 = cos(Theta) axis0 + sin(Theta) w``).
    Theta is 0 (orientation linear in alpha, beta) where the axes are within
    :data:`GREAT_CIRCLE_MIN_RAD` of equal or of opposite."""
    a0, a1 = axis_of_alpha_beta(ab0), axis_of_alpha_beta(ab1)
    dot = np.einsum("ij,ij->i", a0, a1)
    perp = a1 - dot[:, None] * a0
    sin_t = np.sqrt(np.einsum("ij,ij->i", perp, perp))
    theta = np.arctan2(sin_t, dot)
    ok = (theta >= GREAT_CIRCLE_MIN_RAD) & (theta <= np.pi - GREAT_CIRCLE_MIN_RAD)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(ok[:, None], perp / np.where(ok, sin_t, 1.0)[:, None], 0.0)
    return np.where(ok, theta, 0.0), a0, w


def build_prims(starts, ends, *, line, kind_is_arc, clockwise, centre, plane, turns, feed_tip, feed_ang, cutting,
                tool, great_circle=None) -> Prims:
    """Straight (kind_is_arc False) and circular moves from start to end poses, all at once.

    Arcs: ``centre`` (n, 3), ``plane`` 17 = XY (normal +Z), 18 = ZX (normal +Y), 19 = YZ (normal
    +X); clockwise as seen from the normal's positive end. A start and end at the same angle is a
    full circle; ``turns`` > 1 adds whole turns. The radius is interpolated linearly from start to
    end so that both ends are met exactly (the reader bounds their difference). Helical motion and
    the orientation are linear along the arc. Moves of no length are dropped.

    ``great_circle`` (n,) bool (None: none): those moves turn the tool axis on the great circle
    between their end axes (:func:`great_circle_of`), on the same parameter as their tip (the
    length stays the pose metric's of the end poses' difference); the others, and the tip of
    all, are as above.
    """
    starts, ends = np.asarray(starts, float), np.asarray(ends, float)
    n = starts.shape[0]
    delta = ends - starts
    length = _metric(delta, tool)
    arcs = np.zeros((0, ARC_COLUMNS))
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
        arcs = np.zeros((ia.size, ARC_COLUMNS))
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
    lines_p = np.zeros((int((~is_arc).sum()), 4, 5))
    with np.errstate(invalid="ignore", divide="ignore"):
        lines_p[:, 0], lines_p[:, 1] = starts[~is_arc], delta[~is_arc] / length[~is_arc, None]
    great = np.zeros(n, bool) if great_circle is None else np.asarray(great_circle, bool) & (length >= MIN_MOVE_M)
    if great.any():
        theta, a0, w = great_circle_of(starts[great, 3:], ends[great, 3:])
        gl, ga = great[~is_arc], great[is_arc]
        on_line = ~is_arc[great]
        q = lines_p[gl]
        q[:, 2, :3], q[:, 2, 3], q[:, 2, 4], q[:, 3, :3] = a0[on_line], theta[on_line], length[great & ~is_arc], w[on_line]
        lines_p[gl] = q
        if ga.any():
            arcs[ga, 17], arcs[ga, 18:21], arcs[ga, 21:24] = theta[~on_line], a0[~on_line], w[~on_line]
    return Prims(kind=kind[keep], line=np.asarray(line, np.int64)[keep], length=length[keep],
                 feed_tip=np.asarray(feed_tip, float)[keep], feed_ang=np.asarray(feed_ang, float)[keep],
                 cutting=np.asarray(cutting, bool)[keep], ref=ref[keep], row=np.arange(n)[keep],
                 tool=np.asarray(tool, float)[keep], lines_p=lines_p, arcs=arcs)


def _axis_x_range(theta: np.ndarray, a0: np.ndarray, w: np.ndarray):
    """On great circles (n,) from angle 0 to Theta: the angles (n, 4) where the axis's x
    component is extreme (NaN where not strictly inside), and the least and largest |a_x| (n,).
    ``a_x(phi) = a0_x cos(phi) + w_x sin(phi) = A cos(phi - phi*)``, ``phi* = atan2(w_x, a0_x)``:
    extreme at ``phi* + j pi``, zero in between."""
    phis = np.arctan2(w[:, 0], a0[:, 0])[:, None] + np.pi * np.arange(-1, 3)[None, :]
    inside = (phis > 0) & (phis < theta[:, None])
    ax0, ax1 = np.abs(a0[:, 0]), np.abs(np.cos(theta) * a0[:, 0] + np.sin(theta) * w[:, 0])
    amp = np.hypot(a0[:, 0], w[:, 0])
    hi = np.where(inside.any(axis=1), amp, np.maximum(ax0, ax1))
    crosses = a0[:, 0] * (np.cos(theta) * a0[:, 0] + np.sin(theta) * w[:, 0]) <= 0
    lo = np.where(crosses, 0.0, np.minimum(ax0, ax1))
    return np.where(inside, phis, np.nan), lo, hi


def great_circle_extremes(pr: Prims) -> tuple[np.ndarray, np.ndarray]:
    """Where beta is extreme strictly inside the great-circle moves of ``pr``: the moves
    ``idx`` (k,) and their own parameter ``s`` (k,) [m] there (``pr.evaluate(idx, s)`` gives the
    poses). Along a great circle alpha is monotonic (``alpha' = k n_x / cos^2 beta``, see
    primitives.great_circle_eval) and ``sin beta = a_x`` is extreme at ``phi* + j pi`` (see
    :func:`_axis_x_range`): so a move whose end poses are within the wrist's range leaves it
    between them only there. Moves of the whole length, before any blend trims them."""
    theta, a0, w, length = great_circle_params(pr.kind, pr.ref, pr.lines_p, pr.arcs)
    g = np.flatnonzero(theta > 0)
    phis, _, _ = _axis_x_range(theta[g], a0[g], w[g])
    rows, col = np.nonzero(np.isfinite(phis))
    idx = g[rows]
    return idx, phis[rows, col] / theta[idx] * length[idx]


def great_circle_feed_ratios(pr: Prims) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Theta (M,) [rad] of each move (0: not a great circle), and the least and largest ratio
    (M,) along it of the planner's angular rate ``|(alpha', beta')|`` to the tool axis's rate on
    the sphere ``|a'| = Theta / L`` (1 where not a great circle).

    From ``|a'|^2 = cos^2(beta) alpha'^2 + beta'^2`` and ``alpha' = k n_x / cos^2 beta``: the
    ratio is ``sqrt(1 + n_x^2 a_x^2 / (1 - a_x^2)^2)`` (n = axis0 x w the circle's normal),
    increasing with ``|a_x|``: at least 1, and 1 where the tool turns in beta alone."""
    theta, a0, w, _ = great_circle_params(pr.kind, pr.ref, pr.lines_p, pr.arcs)
    lo, hi = np.ones_like(theta), np.ones_like(theta)
    g = theta > 0
    if g.any():
        nx = np.cross(a0[g], w[g])[:, 0]
        _, ax_lo, ax_hi = _axis_x_range(theta[g], a0[g], w[g])

        def ratio(ax):  # infinite where the axis reaches +-x (beta +-90 deg: beyond any wrist's reach)
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.sqrt(1.0 + (nx * ax / (1.0 - ax * ax)) ** 2)

        lo[g], hi[g] = ratio(ax_lo), ratio(ax_hi)
    return theta, lo, hi
