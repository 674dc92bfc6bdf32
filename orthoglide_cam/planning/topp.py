"""The reachability passes of the optimal planner (TOPP-RA style) on a grid problem.

A backward pass computes the largest controllable ``x = udot^2`` at every grid node (from the
end's), a forward pass takes, at each interval, the largest admissible ``uddot`` that stays
controllable (from the start's). :func:`topp` runs the compiled kernel (``_kernel``) or the
numpy/Python reference here (:func:`topp_numpy`), which give the same law to round-off.
"""

from __future__ import annotations

import math

import numpy as np

from ..path import use_compiled
from ._kernel import kernel, kernel_window, passes, passes_update, scaled
from .compaction import max_feasible_x
from .grid import GridProblem

__all__ = ["topp", "topp_numpy", "Passes", "head_passes"]


class Passes:
    """What :func:`topp` keeps of its last passes on a grid problem (``state``), so that the
    passes after a repair, which tightens a few intervals (``scale``), are made again only where
    they change: the scaled rows and bounds, the node bounds, the controllable speeds and the
    law. Empty until a compiled pass fills it."""

    def __init__(self):
        self.prob = None
        self.window: bool | None = None
        self.x_start = self.x_end = 0.0
        self.scale = self.C = self.xmax_in = self.xmax = self.K0 = self.K1 = self.x = None
        self.same = 0
        self.updates = 0  #: passes made by update (tests)


def topp(prob: GridProblem, x_start: float = 0.0, x_end: float = 0.0, scale: np.ndarray | None = None,
         engine: str = "auto", window: bool = False, state: Passes | None = None):
    """Largest ``x = udot^2`` (N,) at the grid nodes: backward then forward reachability passes.

    ``scale`` (N - 1,) optionally tightens each interval's acceleration rows (C * scale) and its
    end points' speed bounds (xmax * scale^2): the planner's repair. ``engine``: "compiled" (the
    numba kernel of ``planning._kernel``), "numpy" (the reference), or "auto" (compiled if numba
    is installed). Both give the same result to round-off.

    ``window``: the grid is a window of a longer path that is planned to end at rest here
    (``x_end`` is ignored); returns ``(x, same)`` where the first ``same`` nodes' controllable
    speeds do not depend on that end: up to there, ``x`` is the fastest law of any longer path.

    ``state`` (a :class:`Passes`, compiled engine): the passes are kept there, and when it holds
    those of the same problem and kind, only what the intervals whose ``scale`` changed since,
    and a new end or start speed, change is made again (``_kernel.passes_update``): the same
    result as passes from scratch, bit for bit.
    """
    if state is not None and use_compiled(engine, passes):
        return _topp_kept(prob, float(x_start), float(x_end), scale, window, state)
    du = prob.du
    A, B, C = prob.A, prob.B, prob.C
    xmax = prob.xmax.copy()
    if scale is not None:
        C = C * np.repeat(scale, np.diff(prob.ptr))
        s2 = scale**2
        xmax[:-1] = np.minimum(xmax[:-1], prob.xmax[:-1] * s2)
        xmax[1:] = np.minimum(xmax[1:], prob.xmax[1:] * s2)
    if use_compiled(engine, kernel):
        if window:
            return kernel_window(A, B, C, prob.ptr, du, xmax, float(x_start))
        return kernel(A, B, C, prob.ptr, du, xmax, float(x_start), float(x_end))
    Ad, Bd, Cd = _dense_rows(prob.ptr, A, B, C)
    return topp_numpy(du, Ad, Bd, Cd, xmax, x_start, x_end, window)


#: Kept passes are updated where at most 1/UPDATE_SHARE of the intervals changed, else made again.
UPDATE_SHARE = 4


def _topp_kept(prob: GridProblem, x_start: float, x_end: float, scale, window: bool, st: Passes):
    """:func:`topp` by the compiled passes, kept in (and, where they can be, updated from) ``st``."""
    n1 = prob.du.size
    scale = np.ones(n1) if scale is None else np.asarray(scale, dtype=float)
    x_end = 0.0 if window else x_end
    changed = np.flatnonzero(scale != st.scale) if st.prob is prob and st.window == window else None
    if changed is not None and changed.size <= n1 // UPDATE_SHARE:  # (more: the passes from scratch are quicker)
        new_end, restart = x_end != st.x_end, x_start != st.x_start
        if changed.size == 0 and not new_end and not restart:
            return (st.x.copy(), st.same) if window else st.x.copy()
        starts = prob.ptr[changed]  # (what follows costs the changed intervals, not the grid)
        counts = prob.ptr[changed + 1] - starts
        rows = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))
        st.C[rows] = prob.C[rows] * np.repeat(scale[changed], counts)
        mark = np.zeros(n1 + 1, bool)  # (the changed intervals' ends)
        mark[changed] = True
        mark[changed + 1] = True
        nodes = np.flatnonzero(mark)
        xm = prob.xmax[nodes]
        inner = nodes[nodes < n1]
        xm[:inner.size] = np.minimum(xm[:inner.size], prob.xmax[inner] * scale[inner] ** 2)  # (nodes increase)
        after = nodes > 0
        xm[after] = np.minimum(xm[after], prob.xmax[nodes[after]] * scale[nodes[after] - 1] ** 2)
        st.xmax_in[nodes] = xm
        if new_end:  # (the last node's controllable speed again, and back from it)
            mark[n1] = True
            nodes = np.flatnonzero(mark)
        passes_update(prob.A, prob.B, st.C, prob.ptr, prob.du, st.xmax_in, x_start, x_end, window, st.xmax, st.K0,
                      st.K1, st.x, np.ascontiguousarray(nodes, dtype=np.int64), restart)
        st.scale[changed] = scale[changed]  # (its own copy, made from scratch below)
        st.x_start, st.x_end = x_start, x_end
        st.updates += 1
    else:
        C, xmax = scaled_problem(prob, scale)
        x, st.xmax, st.K0, st.K1 = passes(prob.A, prob.B, C, prob.ptr, prob.du, xmax, x_start, x_end, window)
        st.prob, st.window, st.x_start, st.x_end = prob, window, x_start, x_end
        st.scale, st.C, st.xmax_in, st.x = scale.copy(), C, xmax, x
    if window:
        neq = np.flatnonzero(st.K0 != st.K1)
        st.same = int(neq[0]) if neq.size else st.K0.size
        return st.x.copy(), st.same
    return st.x.copy()


def head_passes(st: Passes, head: GridProblem, x_start: float, scale: np.ndarray) -> Passes | None:
    """The kept passes of ``head``, the first k intervals of the problem of ``st`` (a window's
    passes, see :func:`topp`), planned alone to end at the window's controllable speed there
    (``st.K0[k]``), from ``x_start`` under the same ``scale`` (k,): taken from those of ``st``
    (the same rows, node bounds, controllable speeds and law up to node k; the last node's bound,
    which has no interval after it, made as the passes make it), so that the passes of ``head``
    after a repair are updated, not made from scratch: the same values, bit for bit. None where
    ``st`` holds no such passes."""
    k = head.du.size
    if (k < 1 or st.prob is None or not st.window or st.x is None or st.x_start != x_start
            or st.scale.size < k or not np.array_equal(st.scale[:k], scale)):
        return None
    C, xmax_in = scaled_problem(head, np.asarray(scale, dtype=float))
    r = int(head.ptr[-1])
    if not (np.array_equal(C, st.C[:r]) and np.array_equal(xmax_in[:k], st.xmax_in[:k])):
        return None
    xmax = st.xmax[:k + 1].copy()
    xmax[k] = 0.0 if xmax_in[k] < 0.0 else xmax_in[k]  # (_kernel._node_bounds' last node)
    x_end = float(st.K0[k])
    kk = x_end if x_end < xmax[k] else float(xmax[k])  # (_kernel._backward's first step)
    if kk != x_end or math.copysign(1.0, kk) != math.copysign(1.0, x_end):
        return None
    out = Passes()
    out.prob, out.window, out.x_start, out.x_end = head, False, x_start, x_end
    out.scale, out.C, out.xmax_in, out.xmax = np.array(scale, dtype=float), C, xmax_in, xmax
    out.K0 = st.K0[:k + 1].copy()
    out.K1, out.x = out.K0, st.x[:k + 1].copy()
    return out


def scaled_problem(prob: GridProblem, scale: np.ndarray, engine: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """A problem's rows C and node bounds xmax tightened by a repair's ``scale`` (N - 1,) (see
    :func:`topp`): by the compiled kernel (``_kernel._scaled``), or numpy (the reference), the
    same values."""
    if use_compiled(engine, scaled) and prob.du.size:
        C, xmax = np.empty(prob.C.size), np.empty(prob.xmax.size)
        scaled(np.ascontiguousarray(prob.C, dtype=float), np.ascontiguousarray(prob.ptr, dtype=np.int64),
               np.ascontiguousarray(prob.xmax, dtype=float), np.ascontiguousarray(scale, dtype=float), C, xmax)
        return C, xmax
    C = prob.C * np.repeat(scale, np.diff(prob.ptr))
    xmax = prob.xmax.copy()
    s2 = scale**2
    xmax[:-1] = np.minimum(xmax[:-1], prob.xmax[:-1] * s2)
    xmax[1:] = np.minimum(xmax[1:], prob.xmax[1:] * s2)
    return C, xmax


def _dense_rows(ptr: np.ndarray, *rows: np.ndarray) -> list[np.ndarray]:
    """Compressed rows (A, B, C: interval i's are ``[ptr[i]:ptr[i + 1]]``) as dense (n, width)
    arrays, padded with ``0 <= 1``."""
    counts = np.diff(ptr)
    width = max(int(counts.max(initial=0)), 1)
    live = np.arange(width)[None, :] < counts[:, None]
    out = []
    for M, fill in zip(rows, (0.0, 0.0, 1.0)):
        D = np.full((counts.size, width), fill)
        D[live] = M
        out.append(D)
    return out


def topp_numpy(du, A, B, C, xmax, x_start, x_end, window: bool = False):
    """The reference implementation: vectorized preparation, pure-Python passes."""
    tiny = 1e-12
    upper = A > tiny
    lower = A < -tiny
    flat = ~(upper | lower)
    with np.errstate(divide="ignore", invalid="ignore"):
        # rows with no uddot term bound x directly
        xflat = np.where(flat & (B > 0), C / np.where(B > 0, B, 1.0), np.inf).min(axis=1)
        c = np.where(upper | lower, C / np.where(upper | lower, A, 1.0), 0.0)
        b = np.where(upper | lower, B / np.where(upper | lower, A, 1.0), 0.0)
    xmax[:-1] = np.minimum(xmax[:-1], xflat)
    # uddot bounds are w in [max_lower (c - b x), min_upper (c - b x)]; the interval is not empty
    # where x (b_k - b_m) <= c_k - c_m for every upper k and lower m.
    cu = np.where(upper, c, np.inf)
    bu = np.where(upper, b, 0.0)
    cl = np.where(lower, c, -np.inf)
    bl = np.where(lower, b, 0.0)
    # The feasible x form an interval [0, x*]: only where the speed bound itself is infeasible
    # (sharp blends, mostly) is x* worth computing.
    xm0 = np.where(np.isfinite(xmax[:-1]), xmax[:-1], 1e6)[:, None]
    infeasible = (cl - bl * xm0).max(axis=1) > (cu - bu * xm0).min(axis=1)
    if infeasible.any():
        sel = np.flatnonzero(infeasible)
        xmax[sel] = np.minimum(xmax[sel], max_feasible_x(cu[sel], bu[sel], cl[sel], bl[sel], xm0[sel, 0]))
    xmax = np.maximum(xmax, 0.0)
    # Backward pass: K_i = max x <= xmax_i with x + 2 du w_lo(x) <= K_{i+1}, i.e. for each lower
    # row: x (1 - 2 du b) <= K_{i+1} - 2 du c  ->  x <= G K_{i+1} - H.
    two = 2.0 * du[:, None]
    alpha = 1.0 - two * bl
    ok = lower & (alpha > 0)
    G = np.where(ok, 1.0 / np.where(ok, alpha, 1.0), 0.0)
    H = np.where(ok, two * cl / np.where(ok, alpha, 1.0), -np.inf)
    G, H = _compact_cols(G, H, ok)
    Gl, Hl = _pruned_lists(_prune, G, H, xmax[1:])
    # Forward pass: x_{i+1} = min(K_{i+1}, min_k (P_k x_i + Q_k)) with P = 1 - 2 du b, Q = 2 du c:
    # the largest admissible uddot that stays controllable. (Some of these maps decrease in x_i,
    # e.g. the speed bound at the middle, so the passes stay sequential.)
    cu, bu = _compact_cols(cu, bu, upper)
    P = 1.0 - 2.0 * du[:, None] * bu
    Q = 2.0 * du[:, None] * cu
    Ql, mPl = _pruned_lists(_prune_upper, Q, -P, xmax[:-1])  # lines Q - (-P) x
    return _passes(Gl, Hl, Ql, mPl, xmax.tolist(), x_start, x_end, window)


def _passes(Gl, Hl, Ql, mPl, xm, x_start, x_end, window: bool = False):
    """The backward and forward passes over rows of (ragged) Python lists.

    Backward: ``K_i = min(xmax_i, max(0, min_m (G_m K_{i+1} - H_m)))`` from ``K_{N-1} = x_end``.
    Forward: ``x_{i+1} = min(K_{i+1}, max(0, min_k (Q_k - mP_k x_i)))`` from ``x_0 = x_start``.
    With ``window``, also the number of leading nodes whose K is the same from ``x_end = 0``
    and from ``x_end = xmax_{N-1}`` (see :func:`._kernel._kernel_window`).
    """
    K = _backward_lists(Gl, Hl, xm, 0.0 if window else x_end)
    n = len(xm)
    x = min(x_start, K[0])
    out = [0.0] * n
    out[0] = x
    for i in range(n - 1):
        best = K[i + 1]
        for q, mp in zip(Ql[i], mPl[i]):
            v = q - mp * x
            if v < best:
                best = v
        x = best if best > 0.0 else 0.0
        out[i + 1] = x
    if not window:
        return np.array(out)
    K1 = _backward_lists(Gl, Hl, xm, xm[-1])
    same = 0
    while same < n and K[same] == K1[same]:
        same += 1
    return np.array(out), same


def _backward_lists(Gl, Hl, xm, x_end) -> list:
    n = len(xm)
    K = [0.0] * n
    k = min(x_end, xm[-1])
    K[-1] = k
    for i in range(n - 2, -1, -1):
        best = xm[i]
        for g, h in zip(Gl[i], Hl[i]):
            v = g * k - h
            if v < best:
                best = v
        k = best if best > 0.0 else 0.0
        K[i] = k
    return K


_CHUNK = 2048


def _compact_cols(P, Q, live):
    """Move each row's live columns first and drop the columns no row needs."""
    order = np.argsort(~live, axis=1, kind="stable")
    width = max(int(live.sum(axis=1).max()), 1) if live.size else 1
    rows = np.arange(P.shape[0])[:, None]
    take = order[:, :width]
    return P[rows, take], Q[rows, take]


def _pruned_lists(fn, *arrays):
    """Rows of fn's two outputs as Python lists, computed block by block (widths may differ)."""
    P: list = []
    Q: list = []
    n = arrays[0].shape[0]
    for i in range(0, n, _CHUNK):
        a, b, count = fn(*(x[i : i + _CHUNK] for x in arrays))
        P.extend(r[:c] for r, c in zip(a.tolist(), count.tolist()))
        Q.extend(r[:c] for r, c in zip(b.tolist(), count.tolist()))
    return P, Q



def _prune(G: np.ndarray, H: np.ndarray, kmax: np.ndarray):
    """Columns that may give the minimum of ``G K - H`` for K in [0, kmax] (exactly), compacted."""
    k1 = np.where(np.isfinite(kmax), kmax, 1e6)[:, None]
    f0 = -H  # value at K = 0
    f1 = G * k1 - H
    return _keep_envelope(f0, f1, G, H)


def _prune_upper(c: np.ndarray, b: np.ndarray, xmax: np.ndarray):
    """Same for the forward pass's ``min_k (c_k - b_k x)`` over x in [0, xmax]."""
    x1 = np.where(np.isfinite(xmax), xmax, 1e6)[:, None]
    f0 = c
    f1 = c - b * x1
    return _keep_envelope(f0, f1, c, b)


def _keep_envelope(f0, f1, P, Q):
    """Keep, per row i, the columns that may give the minimum of linear functions on an
    interval, where they take the values f0 and f1 at its ends.

    Exact: with a = argmin f0 and b = argmin f1, a column on the lower envelope somewhere must be
    at or below a there, hence at the end where a is not the minimum (f1 <= f1[a]), and likewise
    at or below b (f0 <= f0[b]). Every other column is redundant.
    Returns the compacted columns and the count kept per row.
    """
    n, r = f0.shape
    if r == 0 or n == 0:
        return P, Q, np.zeros(n, dtype=np.int64)
    rows = np.arange(n)
    a, b = np.argmin(f0, axis=1), np.argmin(f1, axis=1)
    with np.errstate(invalid="ignore"):
        keep = (f1 <= f1[rows, a][:, None]) & (f0 <= f0[rows, b][:, None])
    keep &= np.isfinite(f0) | np.isfinite(f1)
    keep[rows, a] = True
    keep[rows, b] = True
    Pc, Qc = _compact_cols(P, Q, keep)
    return Pc, Qc, keep.sum(axis=1)
