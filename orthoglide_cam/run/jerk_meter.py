"""The jerk and the sampling consistency of a run's written samples, measured block by block
(:class:`JerkMeter`, what the summary's ``jerk_ratio`` reports; :class:`~.checks.SampleChecks`
holds one)."""

from __future__ import annotations

import math

import numpy as np

from ..limits import RESIDUAL_SHARE, Limits
from ..path.primitives import use_compiled
from ._checks_kernel import jerk as jerk_kernel
from .summary import JERK_RATIO_NAMES, JerkRatio

__all__ = ["JerkMeter", "first_above", "contiguous"]


def contiguous(a, dtype=float) -> np.ndarray:
    """``a`` as a C-contiguous array of ``dtype`` (what the compiled kernels take)."""
    return np.ascontiguousarray(a, dtype=dtype)


_c = contiguous


class JerkMeter:
    """The jerk and the sampling consistency of a run's samples, measured block by block.

    Over every interval between consecutive samples k, k+1 (``dt = 1 / rate_hz``), for each of
    :data:`~.summary.JERK_RATIO_NAMES` (5 joints, the tip, the orientation): the jerk
    ``|a[k+1] - a[k]| / dt`` over the jerk limit and the residual
    ``|v[k+1] - v[k] - (a[k] + a[k+1]) dt / 2|`` over (the acceleration limit x dt), where v, a
    are a joint's q_dot, q_ddot, the tip's x, y, z rates (Euclidean norm of the vector
    differences) or the orientation's alpha, beta rates (the larger of the two). The last sample
    of a block is carried to the next, so blocks and chunks do not change the figures. Joint
    intervals with a sample out of the legs' reach are left out. Limits: ``lim`` (the machine's,
    jerks times ``lim.jerk_scale``).
    """

    def __init__(self, lim: Limits, rate_hz: float, engine: str = "auto"):
        self.rate, self.dt = float(rate_hz), 1.0 / float(rate_hz)
        self.jerk_limit = np.r_[lim.joint_jerk, lim.tip_jerk, lim.ang_jerk]
        self.accel_limit = np.r_[lim.joint_accel, lim.tip_accel, lim.ang_accel]
        self.engine = engine
        use_compiled(engine, jerk_kernel, 0)  # (a known engine)
        self._scale_r = np.ascontiguousarray(self.accel_limit * self.dt, dtype=float)
        self._over_from = np.array([first_above(RESIDUAL_SHARE, s) for s in self._scale_r])
        n = len(JERK_RATIO_NAMES)
        self.peak_j, self.peak_r = np.zeros(n), np.zeros(n)
        self.line_j, self.line_r = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.over = np.zeros(n, np.int64)  #: intervals above RESIDUAL_SHARE
        self.intervals = np.zeros(n, np.int64)  #: intervals measured
        self._last: tuple | None = None  #: the previous block's last sample

    def add(self, lines, V, A, qdot, qddot, reachable) -> None:
        """A block of consecutive samples (n,), (n, 5) x 4, (n,): the first follows the previous
        block's last."""
        n = lines.shape[0]
        if n == 0:
            return
        cur = (np.asarray(lines), V, A, qdot, qddot, np.asarray(reachable, bool))
        if self._last is not None:  # the interval from the previous block's last sample to this one's first
            self._measure(*(np.concatenate([a, b[:1]]) for a, b in zip(self._last, cur)))
        self._last = tuple(a[-1:].copy() for a in cur)
        if n > 1:
            self._measure(*cur)

    def _measure(self, ln, V, A, qd, qdd, ok) -> None:
        """The intervals of consecutive samples (at least two)."""
        if use_compiled(self.engine, jerk_kernel, ln.shape[0]):
            jerk_kernel(_c(ln, np.int64), _c(V), _c(A), _c(qd), _c(qdd), _c(ok, bool),
                        np.ascontiguousarray(self.rate / self.jerk_limit, dtype=float),
                        self._scale_r, 0.5 * self.dt, self._over_from, self.peak_j, self.line_j, self.peak_r,
                        self.line_r, self.over, self.intervals)
            return
        m, half_dt = ln.shape[0] - 1, 0.5 * self.dt
        jerk, res = np.empty((m, len(JERK_RATIO_NAMES))), np.empty((m, len(JERK_RATIO_NAMES)))
        np.subtract(qdd[1:], qdd[:-1], out=jerk[:, :5])  # the change of acceleration, joints
        np.subtract(qd[1:], qd[:-1], out=res[:, :5])  # the change of speed, less the trapezoid
        res[:, :5] -= half_dt * (qdd[1:] + qdd[:-1])
        da = A[1:] - A[:-1]  # the tip and the angles
        dv = V[1:] - V[:-1]
        dv -= half_dt * (A[1:] + A[:-1])
        jerk[:, 5] = np.sqrt(np.einsum("ij,ij->i", da[:, :3], da[:, :3]))
        res[:, 5] = np.sqrt(np.einsum("ij,ij->i", dv[:, :3], dv[:, :3]))
        jerk[:, 6] = np.abs(da[:, 3:]).max(axis=1)
        res[:, 6] = np.abs(dv[:, 3:]).max(axis=1)
        np.abs(jerk[:, :5], out=jerk[:, :5])
        np.abs(res[:, :5], out=res[:, :5])
        jerk *= self.rate / self.jerk_limit
        res /= self.accel_limit * self.dt
        both = ok[1:] & ok[:-1]
        if both.all():
            self.intervals += m
        else:  # a joint interval with a sample out of reach is not measured
            jerk[~both, :5] = 0.0
            res[~both, :5] = 0.0
            self.intervals[:5] += int(both.sum())
            self.intervals[5:] += m
        self.over += np.count_nonzero(res > RESIDUAL_SHARE, axis=0)
        later = ln[1:]
        for peak, line, share in ((self.peak_j, self.line_j, jerk), (self.peak_r, self.line_r, res)):
            i = share.argmax(axis=0)
            best = share[i, np.arange(share.shape[1])]
            up = best > peak
            peak[up], line[up] = best[up], later[i[up]]

    def ratios(self) -> dict[str, JerkRatio]:
        """Per joint, the tip and the orientation: what :class:`~.summary.JerkRatio` says."""
        with np.errstate(invalid="ignore", divide="ignore"):
            over = np.where(self.intervals > 0, self.over / np.maximum(self.intervals, 1), 0.0)
        return {name: JerkRatio(jerk=float(self.peak_j[k]), jerk_line=int(self.line_j[k]),
                                residual=float(self.peak_r[k]), residual_line=int(self.line_r[k]),
                                residual_over=float(over[k]))
                for k, name in enumerate(JERK_RATIO_NAMES)}


def first_above(share: float, scale: float) -> float:
    """The smallest x >= 0 whose quotient x / scale is above ``share`` (NaN: none): for x >= 0,
    ``x >= first_above(s, c)`` exactly when ``x / c > s`` (a correctly rounded quotient by a
    positive number never decreases as x grows). Found from share x scale by a few steps of one
    float, else by bisection on the floats' bits (non-negative floats are ordered as their bits)."""
    share, scale = float(share), float(scale)
    if 0.0 < scale < math.inf and math.isfinite(share):
        x = max(share * scale, 0.0)
        for _ in range(64):
            if x / scale > share:
                down = math.nextafter(x, 0.0)
                if x == 0.0 or not down / scale > share:
                    return x
                x = down
            else:
                x = math.nextafter(x, math.inf)

    def above(bits: int) -> bool:
        with np.errstate(all="ignore"):
            return bool(np.int64(bits).view(np.float64) / np.float64(scale) > share)

    lo, hi = 0, int(np.float64(np.inf).view(np.int64))
    if not above(hi):
        return math.nan
    if above(lo):
        return 0.0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if above(mid) else (mid, hi)
    return float(np.int64(hi).view(np.float64))
