"""The planning grid along a path and the constraints of its intervals (the optimal planner).

On each interval of the grid ``uddot`` is constant and ``x = udot^2`` linear in ``u``; every limit
is a linear inequality ``A uddot + B x_i <= C`` in the interval's start ``x_i``, imposed at its
start, middle and end (and the feed and Cartesian speed bounds at its quarters). The rows that
can never bind are dropped (:mod:`.compaction`); :func:`refine_problem` splits the intervals
that a ramp spans to a speed bound. See ``docs/planning.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import Kinematics
from ..limits import Limits
from ..path import Path, PrimKind, use_compiled
from ..path.blends import BLEND_PROBE, blend_derivatives
from ._kernel import compact_points, splice_rows
from .compaction import compact_rows
from .laws import PlanningError

__all__ = ["GridProblem", "make_grid", "build_problem", "refine_problem", "interval_rows", "node_bounds",
           "concat_problems", "slice_problem", "rowmax", "MAX_GRID_INTERVALS"]

#: Edges of the polygon inscribed in the (tangential, normal) acceleration half-disc that stands
#: for ``|tip acceleration| <= a_max``: with 8 edges over 180 deg, at worst 1.9 % of a_max is lost
#: (the pure tangential and pure normal directions are vertices, so they keep all of it).
ACCEL_POLYGON_EDGES = 8
#: The planner plans to this fraction of the programmed feed and the Cartesian speeds: what is
#: left between collocation points on a blend is a few parts in 10,000.
FEED_MARGIN = 0.9995
#: Grid spacing along u [m] and the fewest intervals per primitive kind.
GRID_STEP_M = 2e-3
MIN_INTERVALS = {PrimKind.LINE: 2, PrimKind.ARC: 4, PrimKind.BLEND: 6}
#: At most this many grid intervals per stretch by default (a bound on memory: about 300 bytes
#: each).
MAX_GRID_INTERVALS = 20_000_000
#: Angular step [rad] for arcs' grids.
ARC_GRID_RAD = math.pi / 16
#: Intervals whose constraints are built at a time (bounds the temporaries).
ROW_BLOCK = 8192
#: Rows kept per interval that the compiled compaction's output is first made for (about 5 of 69
#: are kept; it grows if need be).
ROWS_KEPT_GUESS = 8


def make_grid(path: Path, *, max_intervals: int = MAX_GRID_INTERVALS) -> np.ndarray:
    """Grid nodes (N,) along ``u``: every primitive boundary, and at most ``GRID_STEP_M`` apart;
    a path that needs more than ``max_intervals`` intervals is refused (PlanningError)."""
    lengths = np.diff(path.u0)
    n = np.ceil(lengths / GRID_STEP_M).astype(np.int64)
    mins = np.array([MIN_INTERVALS[PrimKind(k)] for k in range(3)])[path.kind]
    n = np.maximum(n, mins)
    is_arc = path.kind == PrimKind.ARC
    if is_arc.any():
        sweep = np.abs(path.arcs[path.ref[is_arc], 9]) * (lengths[is_arc] / path.arcs[path.ref[is_arc], 16])
        n[is_arc] = np.maximum(n[is_arc], np.ceil(sweep / ARC_GRID_RAD).astype(np.int64))
    is_blend = path.kind == PrimKind.BLEND
    if is_blend.any():
        # A sharp blend slows down along u (|X'| dips in its middle): cut it finer where |X'|
        # varies, so that it changes by about 5 % per interval at most.
        sp = np.linalg.norm(blend_derivatives(path.blends[path.ref[is_blend]], BLEND_PROBE)[0], axis=2)
        ratio = sp.max(axis=1) / np.maximum(sp.min(axis=1), 1e-12 * sp.max(axis=1) + 1e-300)
        extra = np.ceil(np.log(np.maximum(ratio, 1.0)) / np.log(1.05)).astype(np.int64)
        n[is_blend] = np.maximum(n[is_blend], np.minimum(MIN_INTERVALS[PrimKind.BLEND] + extra, 96))
    total = int(n.sum())
    if total > max_intervals:
        worst = int(np.argmax(n))
        raise PlanningError(f"a stretch of {path.length:.6g} m needs {total:,} planning grid intervals "
                            f"(at most {max_intervals:,}): split the program", line=int(path.line[worst]))
    owner = np.repeat(np.arange(len(path)), n)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    frac = (np.arange(total) - first[owner]) / n[owner]
    u = path.u0[owner] + frac * lengths[owner]
    return np.concatenate([u, [path.u0[-1]]])


@dataclass
class _Rows:
    """Constraints ``A uddot + B udot^2 <= C`` (n, R) and ``udot^2 <= xv`` (n,) at n points."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    xv: np.ndarray


def rowmax(a: np.ndarray) -> np.ndarray:
    """Largest of each row of a narrow (n, k) array (faster than ``max(axis=1)`` for small k)."""
    return np.maximum.reduce([a[:, j] for j in range(a.shape[1])]) if a.shape[1] else np.zeros(a.shape[0])


def rowmin(a: np.ndarray) -> np.ndarray:
    """Least of each row of a narrow (n, k) array, k >= 1 (faster than ``min(axis=1)``: seven times
    on (65536, 3); the same values, NaN included)."""
    out = a[:, 0].copy()
    for j in range(1, a.shape[1]):
        np.minimum(out, a[:, j], out=out)
    return out


#: Columns of the per-point quantities that the constraint rows are made of (see _point_scalars).
_S_SP, _S_G, _S_NRM, _S_TH1, _S_TH2, _S_QD, _S_QDD = 0, 1, 2, 3, 5, 7, 12


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of two (n, >=3) arrays' first three columns, summed as
    ``(a0 b0 + a2 b2) + a1 b1``: the order that ``np.einsum("ij,ij->i")`` used before took on the
    project's machine (numpy 2.4, AVX-512; the same values on 10^6 random rows), written out so that
    the compiled kernel takes the same order on any CPU (einsum's depends on its SIMD width)."""
    return (a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2]) + a[:, 1] * b[:, 1]


def _point_scalars(path: Path, u: np.ndarray, idx: np.ndarray, kin: Kinematics | None, lim: Limits,
                   margin: float):
    """What the constraints at points u (n,) of primitives idx (n,) are made of: ``S`` (n, 7 or
    17) = tip speed |p'|, tangential and normal parts of p'' (g, |p''_n|), theta' (2), theta''
    (2), and with ``kin`` q' (5), q'' (5); and the speed bound ``xv`` (n,) on ``udot^2``.

    ``margin`` scales the joint speeds (and, in the rows, the accelerations); the programmed
    feed and the Cartesian speeds take the much smaller FEED_MARGIN (a planner that slows well
    below the feed for safety would lose to the paper's on feed-bound programs); samples over any
    limit are repaired after the check.
    """
    X, D1, D2 = path.evaluate(u, idx)
    n = u.shape[0]
    S = np.empty((n, 17 if kin is not None else 7))

    def vel_bound(rate, vmax):
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            return np.where(rate > 0, (vmax / np.maximum(rate, 1e-300)) ** 2, np.inf)

    # Tip: programmed feed, Cartesian speed; the acceleration's tangential and normal parts.
    p1, p2 = D1[:, :3], D2[:, :3]
    sp = np.sqrt(_dot3(p1, p1))
    xv = vel_bound(sp, np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed) * FEED_MARGIN)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(sp > 0, 1.0 / np.where(sp > 0, sp, 1.0), 0.0)
    g = _dot3(p1, p2) * inv
    pn = p2 - (g * inv)[:, None] * p1
    S[:, _S_SP], S[:, _S_G], S[:, _S_NRM] = sp, g, np.sqrt(_dot3(pn, pn))
    th1 = D1[:, 3:]
    S[:, _S_TH1:_S_TH1 + 2], S[:, _S_TH2:_S_TH2 + 2] = th1, D2[:, 3:]
    angr = np.sqrt(th1[:, 0] * th1[:, 0] + th1[:, 1] * th1[:, 1])
    xv = np.minimum(xv, vel_bound(angr, path.feed_ang_rad_s[idx] * lim.speed_scale * FEED_MARGIN))
    xv = np.minimum(xv, vel_bound(rowmax(np.abs(th1)), lim.ang_speed * FEED_MARGIN))
    # Joints, through the inverse models: q' and q'' are qdot and qddot with u for time.
    if kin is not None:
        jm = kin.joint_motion(X, D1, D2)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            r = np.abs(jm.qdot) / (lim.joint_speed * margin)
            rm = rowmax(r)
            xv = np.minimum(xv, np.where(rm > 0, 1.0 / np.maximum(rm, 1e-300) ** 2, np.inf))
        S[:, _S_QD:_S_QD + 5], S[:, _S_QDD:_S_QDD + 5] = jm.qdot, jm.qddot
    return S, xv


def _row_constants(lim: Limits, margin: float, joints: bool):
    """The polygon's directions (cos, sin) and the right-hand sides of the acceleration rows."""
    K = ACCEL_POLYGON_EDGES
    half = math.pi / (2 * K)
    psi = (2 * np.arange(K) + 1) * half
    c_joint = lim.joint_accel * margin if joints else np.zeros(0)
    return np.cos(psi), np.sin(psi), lim.tip_accel * math.cos(half) * margin, lim.ang_accel * margin, c_joint


def _point_rows(path: Path, u: np.ndarray, idx: np.ndarray, kin: Kinematics | None, lim: Limits,
                margin: float) -> _Rows:
    """The constraints ``A uddot + B udot^2 <= C`` at points u (n,) of primitives idx (n,):
    the tip's acceleration within the polygon inscribed in its disc, each angle's acceleration,
    each joint's acceleration (the rows that :func:`._kernel.compact_points` makes itself
    from the same quantities)."""
    S, xv = _point_scalars(path, u, idx, kin, lim, margin)
    cps, sps, c_poly, c_ang, c_joint = _row_constants(lim, margin, kin is not None)
    n, K = u.shape[0], cps.size
    R = K + 4 + 2 * c_joint.size
    A, B, C = np.empty((n, R)), np.empty((n, R)), np.empty((n, R))
    A[:, :K] = S[:, _S_SP, None] * cps
    B[:, :K] = S[:, _S_G, None] * cps + S[:, _S_NRM, None] * sps
    C[:, :K] = c_poly
    # Orientation, per angle: rows +alpha, -alpha, +beta, -beta.
    th1, th2 = S[:, _S_TH1:_S_TH1 + 2], S[:, _S_TH2:_S_TH2 + 2]
    A[:, K:K + 4:2], A[:, K + 1:K + 4:2] = th1, -th1
    B[:, K:K + 4:2], B[:, K + 1:K + 4:2] = th2, -th2
    C[:, K:K + 4] = c_ang
    if kin is not None:  # per joint: rows +, -
        qd, qdd = S[:, _S_QD:_S_QD + 5], S[:, _S_QDD:_S_QDD + 5]
        j0 = K + 4
        A[:, j0::2], A[:, j0 + 1::2] = qd, -qd
        B[:, j0::2], B[:, j0 + 1::2] = qdd, -qdd
        C[:, j0::2] = c_joint
        C[:, j0 + 1::2] = c_joint
    return _Rows(A, B, C, xv)


@dataclass
class GridProblem:
    """Constraints of the intervals of a grid, in terms of the interval's start ``x_i``.

    For interval i with ``uddot = w``: ``A w + B x_i <= C`` for the rows ``ptr[i]:ptr[i + 1]`` of
    the compressed arrays: the rows that can bind (:func:`compact_rows`) of its start, middle
    and end (where ``x = x_i + du_i w`` and ``x_i + 2 du_i w`` are substituted), and the speed
    bounds at the middle and the quarters. ``xmax`` (N,) bounds ``x`` at the nodes.
    """

    u: np.ndarray
    du: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    xmax: np.ndarray
    ptr: np.ndarray  #: (N,) interval i's rows are A[ptr[i]:ptr[i + 1]] (B, C alike)
    xv_start: np.ndarray  #: speed bound at each interval's start (for refinement)
    xv_end: np.ndarray  #: and at its end
    mvc: np.ndarray  #: the acceleration's speed limit at each interval's start


def interval_rows(path: Path, ua: np.ndarray, ub: np.ndarray, idx: np.ndarray, kin, lim: Limits, margin: float):
    """Rows (A, B, C) of intervals [ua, ub] on primitives idx, and the speed bounds at both ends
    (the numpy reference of :func:`_compact_block`, before compaction)."""
    n = ua.size
    du = ub - ua
    e, src = _interval_ends(ua, ub, idx)
    pts, pidx = np.concatenate([ua, 0.5 * (ua + ub), ub[e]]), np.concatenate([idx, idx, idx[e]])
    allp = _point_rows(path, pts, pidx, kin, lim, margin)
    # The feed and Cartesian speed bounds at the quarters too: |X'| varies along a blend, and
    # these bounds are planned without a margin.
    q1 = np.full(n, np.inf)
    q3 = np.full(n, np.inf)
    bl = np.flatnonzero(path.kind[idx] == PrimKind.BLEND)  # |X'| is constant on lines and arcs
    if bl.size:
        q1[bl] = _feed_bound(path, ua[bl] + 0.25 * du[bl], idx[bl], lim)
        q3[bl] = _feed_bound(path, ua[bl] + 0.75 * du[bl], idx[bl], lim)
    start, midp = (_Rows(allp.A[k * n:(k + 1) * n], allp.B[k * n:(k + 1) * n], allp.C[k * n:(k + 1) * n],
                         allp.xv[k * n:(k + 1) * n]) for k in range(2))
    end = _Rows(allp.A[src], allp.B[src], allp.C[src], allp.xv[src])
    # x is linear in u over an interval: x(mid) = x_i + du w, x(end) = x_i + 2 du w.
    d = du[:, None]
    one = np.ones_like(d)
    A = np.concatenate([start.A, midp.A + d * midp.B, end.A + 2.0 * d * end.B, d, 0.5 * d, 1.5 * d], axis=1)
    B = np.concatenate([start.B, midp.B, end.B, one, one, one], axis=1)
    C = np.concatenate([start.C, midp.C, end.C, midp.xv[:, None], q1[:, None], q3[:, None]], axis=1)
    return A, B, C, start.xv, end.xv


def _interval_ends(ua: np.ndarray, ub: np.ndarray, idx: np.ndarray):
    """Which intervals' ends are evaluated (an interval's end is the next one's start, on the same
    primitive but at primitive boundaries, and gaps when called on scattered intervals): their
    indices e, and the row of each interval's end among the points ``[ua, mid, ub[e]]``."""
    n = ua.size
    own_end = np.ones(n, bool)
    own_end[:-1] = (idx[1:] != idx[:-1]) | (ub[:-1] != ua[1:])
    e = np.flatnonzero(own_end)
    src = np.empty(n, np.int64)
    src[:-1] = np.arange(1, n)
    src[e] = 2 * n + np.arange(e.size)
    return e, src


def _compact_block(path: Path, ua: np.ndarray, ub: np.ndarray, idx: np.ndarray, kin, lim: Limits, margin: float,
                   consts):
    """:func:`interval_rows` then :func:`compact_rows` of intervals [ua, ub] on primitives idx,
    by the compiled kernel (:func:`._kernel.compact_points`), from the path's derivatives at the
    points (the quarters of the blends' intervals among them) and the joints' there: the same
    values to the last bit. Returns the kept rows end to end (A, B, C), the acceleration's speed
    limit and the count of rows kept per interval, and the speed bounds at each interval's start
    and end."""
    n = ua.size
    du = ub - ua
    e, src = _interval_ends(ua, ub, idx)
    bl = np.flatnonzero(path.kind[idx] == PrimKind.BLEND)  # |X'| is constant on lines and arcs
    ua_bl, du_bl = ua[bl], du[bl]
    pts = np.concatenate([ua, 0.5 * (ua + ub), ub[e], ua_bl + 0.25 * du_bl, ua_bl + 0.75 * du_bl])
    pidx = np.concatenate([idx, idx, idx[e], idx[bl], idx[bl]]).astype(np.int64, copy=False)
    X, D1, D2 = path.evaluate(pts, pidx)
    m = 2 * n + e.size
    if kin is not None:
        jm = kin.joint_motion(X[:m], D1[:m], D2[:m])
        qd, qdd = np.ascontiguousarray(jm.qdot), np.ascontiguousarray(jm.qddot)
        jsm = np.ascontiguousarray(lim.joint_speed * margin, dtype=float)
    else:
        qd = qdd = np.zeros((0, 5))
        jsm = np.ones(0)
    qrow = np.full(n, -1, np.int64)
    qrow[bl] = m + np.arange(bl.size)
    xs, xe = np.empty(n), np.empty(n)
    cps, sps, c_poly, c_ang, c_joint = consts
    f64 = np.ascontiguousarray
    A, B, C, mvc, counts = compact_points(
        f64(D1), f64(D2), qd, qdd, f64(path.feed_tip_m_s, dtype=float), f64(path.feed_ang_rad_s, dtype=float), pidx, n,
        src, qrow, du, xs, xe, float(lim.speed_scale), float(lim.tip_speed), FEED_MARGIN,
        float(lim.ang_speed * FEED_MARGIN), jsm, cps, sps, float(c_poly), float(c_ang), f64(c_joint, dtype=float),
        ROWS_KEPT_GUESS)
    return A, B, C, mvc, counts, xs, xe


def _feed_bound(path: Path, u: np.ndarray, idx: np.ndarray, lim: Limits) -> np.ndarray:
    """Bound on x from the feed and the Cartesian and angular speeds alone at points u (n,)."""
    _, D1, _ = path.evaluate(u, idx)
    sp = np.sqrt(_dot3(D1, D1))
    ang = np.sqrt(D1[:, 3] * D1[:, 3] + D1[:, 4] * D1[:, 4])
    vt = np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed) * FEED_MARGIN
    va = path.feed_ang_rad_s[idx] * lim.speed_scale * FEED_MARGIN
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        b = np.where(sp > 0, (vt / np.maximum(sp, 1e-300)) ** 2, np.inf)
        b = np.minimum(b, np.where(ang > 0, (va / np.maximum(ang, 1e-300)) ** 2, np.inf))
        am = rowmax(np.abs(D1[:, 3:]))
        b = np.minimum(b, np.where(am > 0, (lim.ang_speed * FEED_MARGIN / np.maximum(am, 1e-300)) ** 2, np.inf))
    return b


def node_bounds(xv_start: np.ndarray, xv_end: np.ndarray) -> np.ndarray:
    xmax = np.empty(xv_start.size + 1)
    xmax[:-1] = xv_start
    xmax[-1] = xv_end[-1]
    xmax[1:-1] = np.minimum(xmax[1:-1], xv_end[:-1])
    return xmax


def build_problem(path: Path, u: np.ndarray, kin: Kinematics | None, lim: Limits, margin: float, *,
                  engine: str = "auto") -> GridProblem:
    """The constraints of every interval of the grid u (N,), compacted (see :func:`compact_rows`);
    ``engine`` (see :data:`~orthoglide_cam.path.ENGINES`) makes and compacts them, the same to
    the last bit."""
    idx = path.locate(0.5 * (u[:-1] + u[1:]))
    A, B, C, ptr, xs, xe, mvc = _rows_in_blocks(path, u[:-1], u[1:], idx, kin, lim, margin, engine)
    xmax = node_bounds(xs, xe)
    xmax[:-1] = np.minimum(xmax[:-1], mvc)
    return GridProblem(u, np.diff(u), A, B, C, xmax, ptr, xs, xe, mvc)


def _rows_in_blocks(path, ua, ub, idx, kin, lim, margin, engine):
    """:func:`interval_rows` then :func:`compact_rows`, block by block, into compressed rows:
    interval i's rows are ``A[ptr[i]:ptr[i + 1]]`` (B, C alike). Returns A, B, C, ptr and the
    speed bounds at each interval's start and end and its acceleration's speed limit."""
    n = ua.size
    xs, xe, mvc = np.empty(n), np.empty(n), np.empty(n)
    counts = np.zeros(n, np.int64)
    flat: list[list[np.ndarray]] = [[], [], []]
    compiled = use_compiled(engine, compact_points, n)
    consts = _row_constants(lim, margin, kin is not None)
    for a in range(0, n, ROW_BLOCK):
        b = min(n, a + ROW_BLOCK)
        if compiled:
            Af, Bf, Cf, mvc[a:b], counts[a:b], xs[a:b], xe[a:b] = _compact_block(path, ua[a:b], ub[a:b], idx[a:b],
                                                                                kin, lim, margin, consts)
            for k, M in enumerate((Af, Bf, Cf)):
                flat[k].append(M)
            continue
        A, B, C, xs[a:b], xe[a:b] = interval_rows(path, ua[a:b], ub[a:b], idx[a:b], kin, lim, margin)
        Ac, Bc, Cc, mvc[a:b], counts[a:b] = compact_rows(A, B, C, xs[a:b], xe[a:b], ub[a:b] - ua[a:b])
        live = np.arange(Ac.shape[1])[None, :] < counts[a:b, None]
        for k, M in enumerate((Ac, Bc, Cc)):
            flat[k].append(M[live])
    ptr = np.concatenate([[0], np.cumsum(counts)])
    A, B, C = (np.concatenate(f) if f else np.zeros(0) for f in flat)
    return A, B, C, ptr, xs, xe, mvc


#: Where a ramp is cut short by a grid interval, that interval is split at these fractions of its
#: length from the end where the speed changes (the ramp is shorter than the interval).
REFINE_FRACTIONS = (1 / 64, 1 / 16, 1 / 4)


def refine_problem(prob: GridProblem, x: np.ndarray, path: Path, kin, lim: Limits, margin: float, *,
                   first_interval: int = 0, engine: str = "auto"):
    """Split the intervals where the planned speed ramps across a whole interval into a speed
    bound at its far end: the fastest law would reach the bound inside the interval (a short
    ramp at a low feed, or after a slowed corner), which a constant uddot over the whole interval
    cannot express. Only the new intervals' rows are computed. Returns None if nothing to split.
    Intervals before ``first_interval`` are left as they are.
    """
    xm = prob.xmax
    tight_end = x[1:] >= xm[1:] * (1 - 1e-6)
    tight_start = x[:-1] >= xm[:-1] * (1 - 1e-6)
    up = tight_end & (x[:-1] < 0.8 * x[1:])  # accelerating into a bound
    down = tight_start & (x[1:] < 0.8 * x[:-1])  # decelerating out of a bound
    split = up | down
    split[:first_interval] = False
    if not split.any():
        return None
    iv = np.flatnonzero(split)
    f = np.array(REFINE_FRACTIONS)
    frac = np.where(up[iv, None], f, 1.0 - f[::-1])  # (k, 3) fractions from the interval start
    ua, du = prob.u[iv], prob.du[iv]
    new_nodes = ua[:, None] + frac * du[:, None]  # (k, 3)
    sub = np.concatenate([ua[:, None], new_nodes, (ua + du)[:, None]], axis=1)  # (k, 5)
    sa, sb = sub[:, :-1].ravel(), sub[:, 1:].ravel()
    owner = path.locate(0.5 * (prob.u[iv] + prob.u[iv + 1]))
    A2, B2, C2, ptr2, xs2, xe2, mvc2 = _rows_in_blocks(path, sa, sb, np.repeat(owner, 4), kin, lim, margin, engine)
    # splice: interval i becomes 4 intervals
    n_iv = prob.du.size
    reps = np.ones(n_iv, np.int64)
    reps[iv] = 4
    pos = np.concatenate([[0], np.cumsum(reps)])  # start position of each old interval
    total = int(pos[-1])
    keep = ~split
    old_pos = pos[:-1][keep]
    new_pos = (pos[:-1][iv][:, None] + np.arange(4)).ravel()
    xs, xe, mvc = np.empty(total), np.empty(total), np.empty(total)
    xs[old_pos], xe[old_pos], mvc[old_pos] = prob.xv_start[keep], prob.xv_end[keep], prob.mvc[keep]
    xs[new_pos], xe[new_pos], mvc[new_pos] = xs2, xe2, mvc2
    # rows: gather each output interval's segment from the old or the new compressed arrays
    n_old_rows = prob.A.size
    seg_start = np.empty(total, np.int64)
    seg_len = np.empty(total, np.int64)
    seg_start[old_pos], seg_len[old_pos] = prob.ptr[:-1][keep], np.diff(prob.ptr)[keep]
    seg_start[new_pos], seg_len[new_pos] = n_old_rows + ptr2[:-1], np.diff(ptr2)
    ptr = np.concatenate([[0], np.cumsum(seg_len)])
    A, B, C = _spliced(ptr, seg_start, seg_len, (prob.A, prob.B, prob.C), (A2, B2, C2), engine)
    u = np.empty(total + 1)
    u[pos[:-1][keep]] = prob.u[:-1][keep]
    u[new_pos] = sa
    u[-1] = prob.u[-1]
    xmax = node_bounds(xs, xe)
    xmax[:-1] = np.minimum(xmax[:-1], mvc)
    return GridProblem(u, np.diff(u), A, B, C, xmax, ptr, xs, xe, mvc)



def _spliced(ptr: np.ndarray, seg_start: np.ndarray, seg_len: np.ndarray, old: tuple, new: tuple, engine: str):
    """Rows (A, B, C) of a refined grid: output interval j's ``seg_len[j]`` rows (from ``ptr[j]``)
    are those from ``seg_start[j]`` on of the old rows followed by the new ones. ``engine``: by
    the compiled kernel (``_kernel._splice_rows``: interval by interval) or by a gather over the
    joined rows (the reference), the same values."""
    if use_compiled(engine, splice_rows, int(ptr[-1])):
        out = tuple(np.empty(ptr[-1]) for _ in old)
        rows = (np.ascontiguousarray(M, dtype=float) for M in (*old, *new))
        splice_rows(np.ascontiguousarray(ptr, dtype=np.int64), np.ascontiguousarray(seg_start, dtype=np.int64),
                    *rows, *out)
        return out
    src = np.arange(ptr[-1]) - np.repeat(ptr[:-1], seg_len) + np.repeat(seg_start, seg_len)
    return tuple(np.concatenate([o, n])[src] for o, n in zip(old, new))


def concat_problems(a: GridProblem, b: GridProblem) -> GridProblem:
    """The problem of a's grid followed by b's (``b.u[0] == a.u[-1]``)."""
    cat = np.concatenate
    xmax = cat([a.xmax[:-1], b.xmax])
    xmax[a.du.size] = min(a.xmax[-1], b.xmax[0])
    return GridProblem(cat([a.u[:-1], b.u]), cat([a.du, b.du]), cat([a.A, b.A]), cat([a.B, b.B]), cat([a.C, b.C]),
                       xmax, cat([a.ptr[:-1], b.ptr + a.ptr[-1]]), cat([a.xv_start, b.xv_start]),
                       cat([a.xv_end, b.xv_end]), cat([a.mvc, b.mvc]))


def slice_problem(p: GridProblem, j: int, k: int | None = None) -> GridProblem:
    """The problem from node j to node k (the end by default); copies, so the rest is freed."""
    k = p.u.size - 1 if k is None else k
    r0, r1 = p.ptr[j], p.ptr[k]
    return GridProblem(p.u[j:k + 1].copy(), p.du[j:k].copy(), p.A[r0:r1].copy(), p.B[r0:r1].copy(),
                       p.C[r0:r1].copy(), p.xmax[j:k + 1].copy(), p.ptr[j:k + 1] - r0, p.xv_start[j:k].copy(),
                       p.xv_end[j:k].copy(), p.mvc[j:k].copy())
