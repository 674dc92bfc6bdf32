"""The speed bounds that let a filtered law keep the jerk limits (see :class:`~.laws.FilteredLaw`).

A moving average of width ``tf`` makes the bang-bang law's acceleration continuous, but it also
averages the speed over ``tf``: at a dip of the speed bound (a corner) the filtered law arrives
with the mean of the speeds around the dip, above the bound. So the law is planned below the
bound *eroded* over the filter's reach (at each grid node, the lowest bound within the distance
the tool covers in about half the filter's width; :func:`erode`), and below the speed at which the
path's own geometry makes the jerk at constant speed reach its limit (``|q'''| udot^3 <= J``, with
q''' the third derivative of every joint, the tip and the angles along the path;
:func:`jerk_speed_bound`). What the bounds leave over a limit at the samples (the terms in
``q'' udot uddot``, the approximations) the planner's sample checks repair.

>>> u = np.linspace(0.0, 1.0, 11)
>>> erode(u, np.array([4.0, 4, 4, 4, 4, 1, 4, 4, 4, 4, 4]), np.full(11, 0.15)).tolist()
[4.0, 4.0, 4.0, 4.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0]
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Kinematics
from ..limits import Limits
from ..path import Path, use_compiled
from ._grid_kernel import erode as erode_kernel
from ._grid_kernel import jerk_worst
from .grid import rowmax
from .laws import filter_time

__all__ = ["erode", "jerk_speed_bound", "jerk_bounds", "JerkBounds", "ERODE_REACH", "JERK_BOUND_SHARE"]

#: The erosion reaches this fraction of ``tf x speed`` on either side of a node (the filtered law
#: stands about half the filter's width behind the base law; 1.0 would be the strict bound, and
#: costs 18 % of cycle time on the finishing sample against 7 % for 0.5, the samples being
#: repaired where it is not enough).
ERODE_REACH = 0.5
#: Rounds of erosion with the reach of the eroded bound (the first reaches as far as the bound
#: before erosion would let the law go, which where a fast stretch meets slow corners is far too
#: far).
ERODE_ROUNDS = 1
#: The constant-speed jerk bound is set at this share of each jerk limit (room for the terms in
#: uddot it leaves out).
JERK_BOUND_SHARE = 0.9


def erode(u: np.ndarray, x: np.ndarray, radius: np.ndarray, breaks: np.ndarray | None = None, *,
          engine: str = "auto") -> np.ndarray:
    """At each node i of the grid u (N,), the least x[j] over the nodes j within radius[i] of
    u[i] (a range minimum, by a sparse table of minima: O(N log N)); never across the nodes
    ``breaks`` (indices, increasing: rests, where stretches planned together meet). ``engine``
    (see :data:`~orthoglide_cam.path.ENGINES`) takes the minima by the compiled kernel
    (:mod:`._grid_kernel`) or by whole arrays, the same values."""
    n = u.size
    if n == 0:
        return x.copy()
    b = np.asarray(breaks if breaks is not None else [], np.int64)
    if use_compiled(engine, erode_kernel, n):
        return erode_kernel(*(np.ascontiguousarray(a, dtype=float) for a in (u, x, radius)), np.ascontiguousarray(b))
    lo = np.searchsorted(u, u - radius, side="left")
    hi = np.searchsorted(u, u + radius, side="right") - 1
    k = np.searchsorted(b, np.arange(n), side="right")  # the section of each node
    first = np.concatenate([[0], b])[k]
    last = np.concatenate([b, [n - 1]])[k]
    lo, hi = np.maximum(lo, first), np.minimum(hi, last)
    hi = np.maximum(hi, lo)
    # The ends of the sections (rests: the law stands still there whatever their bound) bound
    # only themselves: so a section's erosion is the same planned alone or beside others.
    src = x.astype(float, copy=True)
    src[np.unique(np.concatenate([[0, n - 1], b]))] = np.inf
    return np.minimum(_range_min_numpy(src, lo, hi), x)


def _range_min_numpy(src: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Least of ``src[lo[i]:hi[i] + 1]`` for each i (``lo <= hi``), by a sparse table of minima
    on whole arrays (the reference of ``_grid_kernel._range_min``)."""
    n = src.size
    level = np.floor(np.log2(hi - lo + 1)).astype(np.int64)
    out = np.empty(n)
    table, width = src, 1
    for lev in range(int(level.max()) + 1):
        sel = np.flatnonzero(level == lev)
        if sel.size:
            out[sel] = np.minimum(table[lo[sel]], table[hi[sel] - width + 1])
        if 2 * width <= n:
            table = np.minimum(table[:-width], table[width:])
            width *= 2
    return out


def jerk_speed_bound(path: Path, u: np.ndarray, kin: Kinematics | None, lim: Limits, *,
                     engine: str = "auto") -> np.ndarray:
    """Bound on x = udot^2 at the nodes u (N,) from the jerk at constant speed: the third
    derivatives along the path of the tip, the angles and (with ``kin``) the joints, by finite
    differences of the second derivatives between nodes, each times udot^3 within
    :data:`JERK_BOUND_SHARE` of its jerk limit. ``engine``: the shares by the compiled kernel
    (:mod:`._grid_kernel`) or by whole arrays, the same values."""
    return _node_bound(u, _interval_bounds(path, u, kin, lim, engine))


def _node_bound(u: np.ndarray, per_interval: np.ndarray) -> np.ndarray:
    """Each node's bound: the least of its intervals' (:func:`_interval_bounds`)."""
    bound = np.full(u.size, np.inf)
    if per_interval.size:
        bound[:-1] = per_interval
        bound[1:] = np.minimum(bound[1:], per_interval)
    return bound


def _interval_bounds(path: Path, u: np.ndarray, kin: Kinematics | None, lim: Limits, engine: str) -> np.ndarray:
    """:func:`jerk_speed_bound`'s bound of each interval of the grid u (N - 1,): each node
    evaluated (and projected) once."""
    du = np.diff(u)
    n = du.size
    if n == 0:
        return np.zeros(0)
    own = path.locate(0.5 * (u[:-1] + u[1:]))  # both ends of an interval on its own primitive
    # An interval's end is the next one's start, on the same primitive but at primitive
    # boundaries: each point evaluated (and projected) once.
    e = np.flatnonzero(np.append(own[1:] != own[:-1], True))
    end = np.arange(1, n + 1)
    end[e] = n + np.arange(e.size)
    X, D1, D2 = path.evaluate(np.concatenate([u[:-1], u[1:][e]]), np.concatenate([own, own[e]]))
    return _bounds_of(D2, X, D1, end, du, kin, lim, engine)


def _bounds_of(D2, X, D1, end, du, kin, lim, engine) -> np.ndarray:
    """The intervals' bounds from the path's second derivatives at their starts (the first
    du.size rows of D2) and ends (rows ``end``)."""
    n = du.size
    share = JERK_BOUND_SHARE
    q2 = kin.joint_motion(X, D1, D2).qddot if kin is not None else None  # q'' along u (udot = 1, uddot = 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(du > 0, 1.0 / du, 0.0)
        if use_compiled(engine, jerk_worst, n):
            worst = jerk_worst(np.ascontiguousarray(D2), np.zeros((0, 5)) if q2 is None else np.ascontiguousarray(q2),
                               end, inv, share * lim.tip_jerk, share * lim.ang_jerk,
                               np.ascontiguousarray(share * lim.joint_jerk, dtype=float))
        else:
            d3 = (D2[end] - D2[:n]) * inv[:, None]
            tip = np.sqrt((d3[:, 0] * d3[:, 0] + d3[:, 1] * d3[:, 1]) + d3[:, 2] * d3[:, 2])  # np.linalg.norm's sum
            j_over_v3 = [tip / (share * lim.tip_jerk),
                         np.maximum(np.abs(d3[:, 3]), np.abs(d3[:, 4])) / (share * lim.ang_jerk)]
            if q2 is not None:
                j_over_v3.append(rowmax(np.abs(q2[end] - q2[:n]) * inv[:, None] / (share * lim.joint_jerk)))
            worst = np.maximum.reduce(j_over_v3)
        return np.where(worst > 0, worst ** (-2.0 / 3.0), np.inf)


def _interval_bounds_known(path: Path, u: np.ndarray, kin: Kinematics | None, lim: Limits, engine: str,
                           known: "JerkBounds") -> np.ndarray:
    """:func:`_interval_bounds` of the grid u where ``known`` (those of another grid: the grid
    before a refinement) already has some of its intervals (the same two nodes): those taken
    over, the others computed (both ends on the interval's primitive, as there: the same values)."""
    sa, sb = u[:-1], u[1:]
    n = sa.size
    out = np.empty(n)
    ku = known.u
    if n == 0:
        return out
    if ku.size >= 2:
        j = np.clip(np.searchsorted(ku, sa), 0, ku.size - 2)
        hit = (ku[j] == sa) & (ku[j + 1] == sb)
        out[hit] = known.per_interval[j[hit]]
    else:
        hit = np.zeros(n, bool)
    fresh = np.flatnonzero(~hit)
    if fresh.size:
        a, b = sa[fresh], sb[fresh]
        own = path.locate(0.5 * (a + b))
        X, D1, D2 = path.evaluate(np.concatenate([a, b]), np.concatenate([own, own]))
        out[fresh] = _bounds_of(D2, X, D1, fresh.size + np.arange(fresh.size), b - a, kin, lim, engine)
    return out


class JerkBounds:
    """The jerk bound of each interval of a grid from some node on (``u``: the nodes from there),
    as :func:`jerk_bounds` computed it: for the same grid refined (:func:`jerk_bounds`'s ``known``)."""

    def __init__(self, u: np.ndarray, per_interval: np.ndarray):
        self.u, self.per_interval = u, per_interval


def jerk_bounds(prob, path: Path, kin: Kinematics | None, lim: Limits, breaks: np.ndarray | None = None,
                first: int = 0, rounds: int | None = None, known: JerkBounds | None = None) -> JerkBounds | None:
    """Lower a grid problem's node bounds (``prob.xmax``, just built: not already lowered) to
    what the filtered law needs: the jerk bound, then the erosion over the filter's reach (never
    across the nodes ``breaks``, see :func:`erode`).

    With ``first``, only the nodes from ``first`` on are lowered (the new piece of a window, see
    :class:`~.windows.RunPlanner`), the ones before, already lowered, entering the erosion as they
    are: a piece that arrives never lowers the bounds of the part planned before it, so the speed
    where the window starts (committed) stays reachable. ``rounds``: of erosion with the reach of
    the eroded bound (default :data:`ERODE_ROUNDS`; the paper's planner, whose time scaling slows
    a whole run for one sample, takes 0: the bound eroded over the reach of the bound itself).

    Returns the intervals' jerk bounds it computed (:class:`JerkBounds`), which the call for the
    same grid refined takes as ``known``: the intervals a refinement left as they were are not
    computed again (the same values)."""
    if not lim.jerk_limited or prob.u.size < 2 or first >= prob.u.size:
        return None
    a = max(first - 1, 0)  # the interval into the first new node
    x = prob.xmax.copy()
    ua = prob.u[a:]
    per = (_interval_bounds(path, ua, kin, lim, "auto") if known is None
           else _interval_bounds_known(path, ua, kin, lim, "auto", known))
    x[a:] = np.minimum(x[a:], _node_bound(ua, per))
    if first > 0:
        x[:first] = prob.xmax[:first]
    reach = ERODE_REACH * filter_time(lim)
    speed = lambda b: np.sqrt(np.maximum(np.where(np.isfinite(b), b, 0.0), 0.0))  # noqa: E731
    eroded = erode(prob.u, x, reach * speed(x), breaks)
    for _ in range(ERODE_ROUNDS if rounds is None else rounds):  # the reach of the speed the law can have there, not of the bound's
        eroded = erode(prob.u, x, reach * speed(eroded), breaks)
    prob.xmax[first:] = eroded[first:]
    return JerkBounds(ua, per)
