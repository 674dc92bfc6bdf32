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
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

__all__ = ["PrimKind", "Path", "Stretch", "StretchKind", "line_path", "PathBuilder"]


class PrimKind(IntEnum):
    LINE = 0
    ARC = 1
    BLEND = 2


class StretchKind(IntEnum):
    REST = 0  #: one move, rest to rest
    RUN = 1  #: blended run
    DWELL = 2  #: standing still


#: Blends are sampled at this many points to measure their deviation and curvature.
_BLEND_PROBE = 33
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
        return float(self.u0[-1])

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    def locate(self, u: np.ndarray) -> np.ndarray:
        """Index (n,) of the primitive holding each u (n,)."""
        idx = np.searchsorted(self.u0, u, side="right") - 1
        return np.clip(idx, 0, len(self) - 1)

    def evaluate(self, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose ``X`` (n, 5) and its derivatives ``X'``, ``X''`` with respect to ``u`` at u (n,).

        Derivatives are in metric units: pose units per metre of ``u``.
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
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
    w = (s / length)[:, None]
    c = coef
    X = c[:, 0] + w * (c[:, 1] + w * (c[:, 2] + w * (c[:, 3] + w * (c[:, 4] + w * c[:, 5]))))
    dX = c[:, 1] + w * (2 * c[:, 2] + w * (3 * c[:, 3] + w * (4 * c[:, 4] + w * 5 * c[:, 5])))
    ddX = 2 * c[:, 2] + w * (6 * c[:, 3] + w * (12 * c[:, 4] + w * 20 * c[:, 5]))
    inv = (1.0 / length)[:, None]
    return X, dX * inv, ddX * inv * inv


# --- building ------------------------------------------------------------------------------


@dataclass
class _Prim:
    """A move before blending: evaluated by the same code as a Path primitive."""

    kind: int
    line: int
    length: float
    params: np.ndarray  # line: (2, 5) start, direction; arc: (18,)
    feed_tip: float
    feed_ang: float
    cutting: bool
    s0: float = 0.0  # trimmed start
    s1: float = field(default=0.0)  # trimmed end (set to length)

    def eval(self, s: np.ndarray):
        s = np.asarray(s, dtype=float)
        if self.kind == PrimKind.LINE:
            p0, d = self.params
            return p0 + d * s[:, None], np.broadcast_to(d, (s.size, 5)).copy(), np.zeros((s.size, 5))
        return _arc_eval(np.broadcast_to(self.params, (s.size, 18)), s)


def metric_length(delta: np.ndarray, angle_scale_m: float) -> float:
    """Length of a pose difference (5,) in the path metric [m]."""
    return float(math.sqrt(delta[0] ** 2 + delta[1] ** 2 + delta[2] ** 2 + angle_scale_m**2 * (delta[3] ** 2 + delta[4] ** 2)))


def make_line(p0, p1, *, line: int, feed_tip: float, feed_ang: float, cutting: bool, angle_scale_m: float) -> _Prim | None:
    """A straight move from pose p0 to p1 (None if it has no length)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    delta = p1 - p0
    length = metric_length(delta, angle_scale_m)
    if length < MIN_MOVE_M:
        return None
    return _Prim(PrimKind.LINE, line, length, np.stack([p0, delta / length]), feed_tip, feed_ang, cutting, 0.0, length)


_PLANE_AXES = {17: (0, 1, 2), 18: (2, 0, 1), 19: (1, 2, 0)}


def make_arc(p0, p1, centre, *, plane: int, clockwise: bool, turns: int, line: int, feed_tip: float,
             feed_ang: float, cutting: bool, angle_scale_m: float) -> _Prim | None:
    """A circular (helical) move from pose p0 to p1 about ``centre`` (3,) in the given plane.

    Planes: 17 = XY (normal +Z), 18 = ZX (normal +Y), 19 = YZ (normal +X); clockwise as seen
    from the normal's positive end. A start and end at the same angle is a full circle;
    ``turns`` > 1 adds whole turns. The radius is interpolated linearly from start to end so
    that both end points are met exactly (the reader bounds their difference).
    """
    p0, p1, centre = np.asarray(p0, float), np.asarray(p1, float), np.asarray(centre, float)
    i, j, k = _PLANE_AXES[plane]
    r0 = math.hypot(p0[i] - centre[i], p0[j] - centre[j])
    r1 = math.hypot(p1[i] - centre[i], p1[j] - centre[j])
    phi0 = math.atan2(p0[j] - centre[j], p0[i] - centre[i])
    phi1 = math.atan2(p1[j] - centre[j], p1[i] - centre[i])
    two_pi = 2.0 * math.pi
    if clockwise:
        sweep = -((phi0 - phi1) % two_pi)
    else:
        sweep = (phi1 - phi0) % two_pi
    if abs(sweep) < 1e-12:
        sweep = -two_pi if clockwise else two_pi
    extra = max(int(turns), 1) - 1
    sweep += (-two_pi if clockwise else two_pi) * extra
    dh = p1[k] - p0[k]
    dth = p1[3:] - p0[3:]
    rm = 0.5 * (r0 + r1)
    length = math.sqrt((rm * sweep) ** 2 + dh**2 + angle_scale_m**2 * float(dth @ dth))
    if length < MIN_MOVE_M:
        return None
    params = np.zeros(18)
    params[0:3] = centre
    params[3:6] = (i, j, k)
    params[6:12] = (r0, r1 - r0, phi0, sweep, p0[k], dh)
    params[12:14] = p0[3:]
    params[14:16] = dth
    params[16] = length
    return _Prim(PrimKind.ARC, line, length, params, feed_tip, feed_ang, cutting, 0.0, length)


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


def size_blends(ends_a, starts_b, corner_tip, v_m_s, accel_m_s2, tolerance_m, d_max) -> BlendResult:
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
    d = np.minimum(np.minimum(d, d_tol), np.maximum(d_feed, 1e-12))
    for _ in range(4):
        coef, kappa, dev = build(d)
        over = dev > tolerance_m * (1.0 + 1e-9)
        if not over.any():
            break
        d = np.where(over, d * tolerance_m / dev * 0.98, d)
    return BlendResult(coef=coef, half=d, deviation_m=dev, curvature=kappa)


def assemble(prims: list[_Prim], blends: list[tuple[int, np.ndarray, float, bool]], angle_scale_m: float) -> Path:
    """Lay primitives (already trimmed) and blends end to end.

    ``blends``: (index of the primitive it follows, coefficients (6, 5), half reach d, slowed).
    """
    after = {i: (c, d, slowed) for i, c, d, slowed in blends}
    kind, line, length, s0, ftip, fang, cut, slow, ref = ([] for _ in range(9))
    lines_p, arcs, bco, blen = [], [], [], []
    for i, p in enumerate(prims):
        kind.append(p.kind)
        line.append(p.line)
        length.append(p.s1 - p.s0)
        s0.append(p.s0)
        ftip.append(p.feed_tip)
        fang.append(p.feed_ang)
        cut.append(p.cutting)
        slow.append(False)
        if p.kind == PrimKind.LINE:
            ref.append(len(lines_p))
            lines_p.append(p.params)
        else:
            ref.append(len(arcs))
            arcs.append(p.params)
        if i in after:
            c, d, slowed = after[i]
            nxt = prims[i + 1]
            kind.append(PrimKind.BLEND)
            line.append(nxt.line)  # a blend belongs to the block it leads into
            length.append(2.0 * d)
            s0.append(0.0)
            ftip.append(min(p.feed_tip, nxt.feed_tip))
            fang.append(min(p.feed_ang, nxt.feed_ang))
            cut.append(p.cutting and nxt.cutting)
            slow.append(slowed)
            ref.append(len(bco))
            bco.append(c)
            blen.append(2.0 * d)
    u0 = np.concatenate([[0.0], np.cumsum(length)])
    return Path(
        kind=np.array(kind, dtype=np.int8),
        line=np.array(line, dtype=np.int64),
        u0=u0,
        s0=np.array(s0),
        feed_tip_m_s=np.array(ftip),
        feed_ang_rad_s=np.array(fang),
        cutting=np.array(cut, dtype=bool),
        slowed=np.array(slow, dtype=bool),
        ref=np.array(ref, dtype=np.int64),
        lines_p=np.array(lines_p).reshape(-1, 2, 5),
        arcs=np.array(arcs).reshape(-1, 18),
        blends=np.array(bco).reshape(-1, 6, 5),
        blend_len=np.array(blen),
        angle_scale_m=angle_scale_m,
    )


def blend_run(prims: list[_Prim], *, accel_m_s2: float, tolerance_m: np.ndarray, speed_scale: float,
              angle_scale_m: float) -> list[Path]:
    """Blend the corners of a run of feed moves; split it at reversals. Returns the paths.

    ``tolerance_m`` (len(prims),): path tolerance of each move (the corner uses the tolerance
    of the move it leads into).
    """
    if not prims:
        return []
    # Tangents at the joins, in the u-metric.
    n = len(prims)
    t_out = np.array([p.eval(np.array([p.s1]))[1][0] for p in prims])
    t_in = np.array([p.eval(np.array([p.s0]))[1][0] for p in prims])
    # Split at reversals.
    groups: list[list[int]] = [[0]]
    corner_of: list[int] = []
    for i in range(n - 1):
        a, b = t_out[i], t_in[i + 1]
        cosang = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
        ang = math.acos(max(-1.0, min(1.0, cosang)))
        if ang > REVERSAL_ANGLE_RAD:
            groups.append([i + 1])
        else:
            groups[-1].append(i + 1)
            if ang > TANGENT_ANGLE_RAD:
                corner_of.append(i)
    corners = np.array(corner_of, dtype=int)
    blends: list[tuple[int, np.ndarray, float, bool]] = []
    if corners.size:
        lengths = np.array([p.length for p in prims])
        d_max = 0.5 * np.minimum(lengths[corners], lengths[corners + 1])
        feeds = np.array([p.feed_tip for p in prims])
        v = np.minimum(feeds[corners], feeds[corners + 1]) * speed_scale
        v = np.where(np.isfinite(v), v, 0.0)
        corner_pose = np.array([prims[i].eval(np.array([prims[i].length]))[0][0] for i in corners])
        tol = np.asarray(tolerance_m)[corners + 1]

        def ends_a(d):
            return _eval_many([prims[i] for i in corners], np.array([prims[i].length for i in corners]) - d)

        def starts_b(d):
            return _eval_many([prims[i + 1] for i in corners], d)

        res = size_blends(ends_a, starts_b, corner_pose[:, :3], v, accel_m_s2, tol, d_max)
        slowed = res.curvature * v**2 > accel_m_s2 * (1.0 + 1e-6)
        for c, i in enumerate(corners):
            prims[i].s1 = prims[i].length - res.half[c]
            prims[i + 1].s0 = res.half[c]
            blends.append((int(i), res.coef[c], float(res.half[c]), bool(slowed[c])))
    paths = []
    for g in groups:
        sub = [prims[i] for i in g]
        local = [(i - g[0], c, d, s) for i, c, d, s in blends if g[0] <= i < g[-1]]
        paths.append(assemble(sub, local, angle_scale_m))
    return paths


def _eval_many(prims: list[_Prim], s: np.ndarray):
    X = np.empty((len(prims), 5))
    D1 = np.empty_like(X)
    D2 = np.empty_like(X)
    for k, p in enumerate(prims):
        a, b, c = p.eval(np.array([s[k]]))
        X[k], D1[k], D2[k] = a[0], b[0], c[0]
    return X, D1, D2


def line_path(p0, p1, *, line: int = 0, feed_tip: float = math.inf, feed_ang: float = math.inf, cutting: bool = False,
              angle_scale_m: float = 0.072) -> Path | None:
    """A one-line path (used for rest-to-rest moves and in tests)."""
    prim = make_line(p0, p1, line=line, feed_tip=feed_tip, feed_ang=feed_ang, cutting=cutting, angle_scale_m=angle_scale_m)
    return None if prim is None else assemble([prim], [], angle_scale_m)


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

    @property
    def first_line(self) -> int:
        return int(self.path.line[0]) if self.path is not None else self.line

    @property
    def last_line(self) -> int:
        return int(self.path.line[-1]) if self.path is not None else self.line


class PathBuilder:
    """Turns a read program into stretches (see module docstring)."""

    def __init__(self, *, accel_m_s2: float, tolerance_m: float, speed_scale: float, default_tool_length_m: float):
        self.accel = accel_m_s2
        self.tolerance = tolerance_m
        self.scale = speed_scale
        self.tool = default_tool_length_m

    def stretches(self, program, *, home_pose, approach: bool = True) -> list[Stretch]:
        """All stretches of a program, with the approach from and the return to ``home_pose``."""
        from .gcode import MoveKind  # the reader's move kinds

        kind = program.kind
        n = len(program)
        out: list[Stretch] = []
        tool_len = np.where(np.isnan(program.tool_length_m), self.tool, program.tool_length_m)
        tol = np.where(np.isnan(program.tolerance_m), self.tolerance, program.tolerance_m)
        start = np.asarray(program.start, float)
        # The program's first pose is the end of its first straight move; the approach (line 0)
        # brings the tool there from home, so that move has nothing left to do.
        first = 0
        cur = start
        motion = np.flatnonzero(kind != MoveKind.DWELL)
        if motion.size and kind[motion[0]] in (MoveKind.RAPID, MoveKind.LINE):
            k = motion[0]
            cur = program.end[k].copy()
            first = k + 1
            # dwells before it happen at the start pose
            for d in range(k):
                out.append(self._dwell(program, d, start, tool_len[d]))
        home = np.asarray(home_pose, float)
        if approach:
            s = self._rest(home, cur, line=0, rapid=True, tool=tool_len[0] if n else self.tool)
            if s is not None:
                out.insert(0, s)
        run: list[_Prim] = []
        run_tol: list[float] = []
        run_tool = None

        def flush():
            nonlocal run, run_tol
            if run:
                for p in blend_run(run, accel_m_s2=self.accel, tolerance_m=np.array(run_tol),
                                   speed_scale=self.scale, angle_scale_m=run_tool):
                    out.append(Stretch(StretchKind.RUN, p, run_tool))
            run, run_tol = [], []

        for k in range(first, n):
            kk = kind[k]
            tl = float(tool_len[k])
            if kk == MoveKind.DWELL:
                flush()
                out.append(self._dwell(program, k, cur, tl))
                continue
            end = program.end[k]
            if kk == MoveKind.RAPID:
                flush()
                s = self._rest(cur, end, line=int(program.line[k]), rapid=True, tool=tl)
                if s is not None:
                    out.append(s)
                cur = end.copy()
                continue
            prim = self._feed_move(program, k, cur, end, tl)
            cur = end.copy()
            if prim is None:
                continue
            if program.exact_stop[k]:
                flush()
                out.append(Stretch(StretchKind.REST, assemble([prim], [], tl), tl))
                continue
            if run and tl != run_tool:
                flush()
            run_tool = tl
            run.append(prim)
            run_tol.append(float(tol[k]))
        flush()
        if approach:
            s = self._rest(cur, home, line=0, rapid=True, tool=float(tool_len[-1]) if n else self.tool)
            if s is not None:
                out.append(s)
        return out

    def _feed_move(self, program, k, cur, end, tl):
        from .gcode import MoveKind

        feed = float(program.feed_m_s[k])
        translates = np.linalg.norm(end[:3] - cur[:3]) > MIN_MOVE_M
        kk = program.kind[k]
        if kk in (MoveKind.ARC_CW, MoveKind.ARC_CCW):
            translates = True
        ftip, fang = (feed, math.inf) if translates else (math.inf, feed)
        common = dict(line=int(program.line[k]), feed_tip=ftip, feed_ang=fang, cutting=True, angle_scale_m=tl)
        if kk == MoveKind.LINE:
            return make_line(cur, end, **common)
        return make_arc(cur, end, program.centre[k], plane=int(program.plane[k]), clockwise=kk == MoveKind.ARC_CW,
                        turns=int(program.turns[k]), **common)

    def _rest(self, p0, p1, *, line, rapid, tool):
        path = line_path(p0, p1, line=line, angle_scale_m=tool)
        if path is None:
            return None
        return Stretch(StretchKind.REST, path, tool, rapid=rapid)

    def _dwell(self, program, k, pose, tool):
        return Stretch(StretchKind.DWELL, None, float(tool), pose=np.asarray(pose, float).copy(),
                       dwell_s=float(program.dwell_s[k]), line=int(program.line[k]))
