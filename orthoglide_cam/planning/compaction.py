"""Compaction of the grid's constraint rows: only the rows that can bind are kept (exactly).

The numpy reference of what the compiled kernel (:func:`._kernel.compact_points`) does in its
three passes over the rows.
"""

from __future__ import annotations

import numpy as np

__all__ = ["compact_rows", "max_feasible_x"]


def compact_rows(A, B, C, xv_start, xv_end, du):
    """Keep only the rows that can bind, and fold what the rest imply into a speed bound.

    Rows with no ``uddot`` term bound ``x`` directly; the largest ``x`` with a non-empty
    ``uddot`` interval (the acceleration's speed limit) is computed here once. Of the others, a
    row is kept where it may be on the envelope that a pass reads: the upper rows' minimum of
    ``c - b x`` over the interval's start speeds ``x in [0, xv_start]`` (the forward pass and the
    speed limit), the lower rows' maximum of it there (the speed limit), and the lower rows'
    bound on ``x`` as a function of the next node's ``K in [0, xv_end]`` (the backward pass).
    Exact: the envelopes are unchanged on those ranges (see :func:`.topp._keep_envelope`). Returns the
    kept rows, padded with the inert row ``0 <= 1``, the speed limit per interval, and the count
    of rows kept per interval.
    """
    n, R = A.shape
    tiny = 1e-12
    upper, lower = A > tiny, A < -tiny
    flat = ~(upper | lower)
    with np.errstate(divide="ignore", invalid="ignore"):
        xflat = np.where(flat & (B > 0), C / np.where(B > 0, B, 1.0), np.inf).min(axis=1) if R else np.full(n, np.inf)
        den = np.where(flat, 1.0, A)
        c, b = C / den, B / den
    xhi = np.minimum(np.minimum(xv_start, xflat), 1e6)
    cu, bu = np.where(upper, c, np.inf), np.where(upper, b, 0.0)
    cl, bl = np.where(lower, c, -np.inf), np.where(lower, b, 0.0)
    mvc = xflat.copy()
    x1 = xhi[:, None]
    infeasible = (cl - bl * x1).max(axis=1, initial=-np.inf) > (cu - bu * x1).min(axis=1, initial=np.inf)
    if infeasible.any():
        sel = np.flatnonzero(infeasible)
        mvc[sel] = np.minimum(mvc[sel], max_feasible_x(cu[sel], bu[sel], cl[sel], bl[sel], xhi[sel]))
    keep = _envelope_mask(cu, cu - bu * x1) & upper
    keep |= _envelope_mask(-cl, -(cl - bl * x1)) & lower
    two = 2.0 * du[:, None]
    alpha = 1.0 - two * bl
    ok = lower & (alpha > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        G = np.where(ok, 1.0 / np.where(ok, alpha, 1.0), 0.0)
        H = np.where(ok, two * cl / np.where(ok, alpha, 1.0), -np.inf)
    k1 = np.minimum(xv_end, 1e6)[:, None]
    keep |= _envelope_mask(-H, G * k1 - H) & ok
    width = max(int(keep.sum(axis=1).max(initial=0)), 1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :width]
    rows = np.arange(n)[:, None]
    live = keep[rows, order]
    Ac = np.where(live, A[rows, order], 0.0)
    Bc = np.where(live, B[rows, order], 0.0)
    Cc = np.where(live, C[rows, order], 1.0)
    return Ac, Bc, Cc, mvc, keep.sum(axis=1)


def _envelope_mask(f0, f1):
    """Columns that may give the minimum of linear functions taking f0, f1 at an interval's ends."""
    n, r = f0.shape
    if r == 0 or n == 0:
        return np.zeros((n, r), bool)
    rows = np.arange(n)
    a, b = np.argmin(f0, axis=1), np.argmin(f1, axis=1)
    with np.errstate(invalid="ignore"):
        keep = (f1 <= f1[rows, a][:, None]) & (f0 <= f0[rows, b][:, None])
    keep &= np.isfinite(f0) | np.isfinite(f1)
    keep[rows, a] |= np.isfinite(f0[rows, a]) | np.isfinite(f1[rows, a])
    keep[rows, b] |= np.isfinite(f0[rows, b]) | np.isfinite(f1[rows, b])
    return keep


def max_feasible_x(cu, bu, cl, bl, xhi, rounds: int = 24):
    """Largest x in [0, xhi] where the uddot interval is not empty, per row.

    ``g(x) = min_k (cu_k - bu_k x) - max_m (cl_m - bl_m x)`` is concave and piecewise linear
    with g(0) > 0 and g(xhi) < 0; Newton's steps from xhi land on its root from above, exactly
    after as many steps as the envelope has kinks on the way. Rows leave as they converge.
    """
    x = xhi.astype(float).copy()
    live = np.arange(x.size)
    for _ in range(rounds):
        if live.size == 0:
            break
        xl = x[live][:, None]
        up = cu[live] - bu[live] * xl
        lo = cl[live] - bl[live] * xl
        k, m = np.argmin(up, axis=1), np.argmax(lo, axis=1)
        r = np.arange(live.size)
        g = up[r, k] - lo[r, m]
        slope = bl[live, m] - bu[live, k]
        todo = (g < 0) & (slope < 0)
        live, g, slope = live[todo], g[todo], slope[todo]
        x[live] = np.maximum(x[live] - g / slope, 0.0)
    return x
