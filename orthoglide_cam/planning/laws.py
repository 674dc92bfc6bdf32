"""Time laws ``u(t)`` along a stretch's path, their samples at the controller's instants, and the
planner's refusals.

>>> sample_index(0.0, 1500.0), sample_index(1.0 / 1500.0, 1500.0), sample_index(0.0007, 1500.0)
(0, 1, 2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..path import Stretch, StretchKind, use_compiled
from ._check_kernel import grid_area as grid_area_kernel
from ._check_kernel import sample_times as sample_times_kernel

__all__ = ["QuinticLaw", "GridLaw", "FilteredLaw", "PlannedStretch", "PlanningError", "MAX_STRETCH_S", "guard_duration",
           "filter_time",
           "sample_index", "sample_times", "sample_stretch"]


class PlanningError(InputError):
    """A stretch the planner refuses (absurdly long, or degenerate): a one-line error with the
    G-code line, exit code 2. The pipeline adds the file's name."""


#: A stretch planned to last longer than this [s] is refused before its samples are made (a feed
#: of 0.00001 mm/min, a dwell of years, a path grazing a singularity).
MAX_STRETCH_S = 1e6


#: The limits :func:`filter_time` last saw, and their filter's width.
_LAST_FILTER: tuple = (None, 0.0)


def filter_time(lim) -> float:
    """``lim.filter_time_s`` (the limits are frozen), computed once for the limits of the run
    being planned (a repair's law asks for it again every round)."""
    global _LAST_FILTER
    last = _LAST_FILTER  # (one read: a tuple, whichever thread wrote it)
    if last[0] is not lim:
        last = _LAST_FILTER = (lim, lim.filter_time_s)
    return last[1]


def guard_duration(stretch: Stretch, duration: float) -> None:
    """Refuse a stretch planned to last longer than :data:`MAX_STRETCH_S`."""
    if not duration <= MAX_STRETCH_S:
        raise PlanningError(f"the planned motion takes {duration:.3g} s (at most {MAX_STRETCH_S:.0f} s per stretch)",
                            line=stretch.first_line)


@dataclass
class QuinticLaw:
    """``u = u0 + U r(t / tf)``: the paper's rest-to-rest law over a path of length U [m] that
    starts at u0 [m]."""

    length: float
    tf: float
    start: float = 0.0

    @property
    def duration(self) -> float:
        return self.tf

    def sample(self, t: np.ndarray):
        tau = np.clip(t / self.tf, 0.0, 1.0)
        t2 = tau * tau
        r = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        rd = 30.0 * t2 * (1.0 - tau) ** 2 / self.tf
        rdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.tf**2
        return self.start + self.length * r, self.length * rd, self.length * rdd

    def scaled(self, k: float) -> "QuinticLaw":
        return QuinticLaw(self.length, self.tf * k, self.start)


@dataclass
class GridLaw:
    """Piecewise-constant ``uddot`` on a grid: nodes ``u`` (N,) [m], ``x = udot^2`` (N,) [m^2/s^2].

    ``k`` stretches time by a factor (rates / k, accelerations / k^2).
    """

    u: np.ndarray
    x: np.ndarray
    k: float = 1.0
    t: np.ndarray = field(init=False)

    def __post_init__(self):
        self._dt = _interval_times(self.u, self.x)
        self.t = np.concatenate([[0.0], np.cumsum(self._dt)])
        self._area: np.ndarray | None = None  # (see _grid_area)
        self._like: tuple | None = None  # (the law it was made from, and the first node changed)

    def with_speeds(self, u: np.ndarray, x: np.ndarray) -> "GridLaw":
        """The law of speeds x on the same nodes (``u``, equal to this law's): the times of the
        intervals whose end speeds are this law's taken over, the others computed (the same
        values as ``GridLaw(u, x)``: each interval's own arithmetic, then the same sums)."""
        if self.k != 1.0 or u.size != self.u.size or not (u is self.u or np.array_equal(u, self.u)):
            return GridLaw(u, x)
        d = np.flatnonzero(x != self.x)
        law = GridLaw.__new__(GridLaw)
        law.u, law.x, law.k = u, x, 1.0
        law._area, law._like = None, None
        if d.size == 0:
            law._dt, law.t, law._area = self._dt, self.t, self._area
            return law
        if self._area is not None:  # (one law back at most: its own is dropped once made)
            law._like = (self, int(d[0]))
        n = u.size - 1
        touched = np.zeros(n, bool)  # the intervals either side
        touched[d[d < n]] = True
        touched[d[d > 0] - 1] = True
        iv = np.flatnonzero(touched)
        law._dt = self._dt.copy()
        law._dt[iv] = _interval_times(u, x, iv)
        i0 = int(iv[0])  # (the node times before it are this law's: the running sum goes on from there)
        if i0 == 0:
            law.t = np.concatenate([[0.0], np.cumsum(law._dt)])
        else:
            law.t = np.empty(u.size)
            law.t[:i0 + 1] = self.t[:i0 + 1]
            law.t[i0 + 1:] = np.cumsum(np.concatenate([[self.t[i0]], law._dt[i0:]]))[1:]
        return law

    @property
    def duration(self) -> float:
        return float(self.t[-1]) * self.k

    def sample(self, t: np.ndarray):
        tau, a, v0, u, end = self._state(t)
        ud = np.maximum(v0 + a * tau, 0.0)
        ud = np.where(end, 0.0, ud)
        a = np.where(end, 0.0, a)
        return u, ud / self.k, a / self.k**2

    def sample_u(self, t: np.ndarray) -> np.ndarray:
        """The u of :meth:`sample` alone (the same values)."""
        return self._state(t)[3]

    def _state(self, t: np.ndarray):
        """:meth:`sample`'s time in its interval, acceleration and start speed there (in the
        law's own time), u, and where t is past the end."""
        tt = np.asarray(t, dtype=float) / self.k
        i = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.u.size - 2)
        tau = np.clip(tt - self.t[i], 0.0, None)
        du = self.u[i + 1] - self.u[i]
        a = (self.x[i + 1] - self.x[i]) / (2.0 * du)
        v0 = np.sqrt(np.maximum(self.x[i], 0.0))
        u = np.minimum(self.u[i] + v0 * tau + 0.5 * a * tau * tau, self.u[i + 1])
        end = tt >= self.t[-1]
        return tau, a, v0, np.where(end, self.u[-1], u), end

    def scaled(self, k: float) -> "GridLaw":
        law = GridLaw.__new__(GridLaw)
        law.u, law.x, law.k, law.t = self.u, self.x, self.k * k, self.t
        law._dt, law._area, law._like = self._dt, self._area, None
        return law


def _interval_times(u: np.ndarray, x: np.ndarray, iv: np.ndarray | None = None) -> np.ndarray:
    """The time of each interval of a grid law (of the intervals ``iv``, if given) at constant
    uddot between its ends' speeds; refuses a speed that falls to zero inside the path."""
    if iv is None:
        du = np.diff(u)
        sq = np.sqrt(np.maximum(x, 0.0))
        denom = sq[:-1] + sq[1:]
    else:
        du = u[iv + 1] - u[iv]
        denom = np.sqrt(np.maximum(x[iv], 0.0)) + np.sqrt(np.maximum(x[iv + 1], 0.0))
    if np.any(denom <= 0.0) and du.size:
        bad = np.flatnonzero(denom <= 0.0)[0]
        raise PlanningError(f"the speed falls to zero inside the path at u = {u[bad if iv is None else iv[bad]]:.6g} m")
    return 2.0 * du / denom


def _grid_area(g: GridLaw, engine: str = "auto") -> np.ndarray:
    """The integral of u over a grid law's time up to each node, in its own time (k = 1). Made
    once per law; a law made from another (:meth:`GridLaw.with_speeds`) takes over its values
    up to the interval before the first node changed (the same times there) and goes on from
    there (the same sums: elementwise terms, then the running sum continued). ``engine``: the
    compiled kernel (``_check_kernel._grid_area``) gives numpy's values bit for bit."""
    if g._area is not None:
        return g._area
    like = g._like
    i0 = 0
    if like is not None and like[0]._area is not None:
        i0 = max(like[1] - 1, 0)  # the intervals before it are the other law's
    if use_compiled(engine, grid_area_kernel, g.u.size - i0):  # (the same values, one pass)
        area = np.empty(g.u.size)
        if i0:
            area[:i0] = like[0]._area[:i0]
        grid_area_kernel(_f(g.t), _f(g.u), _f(g.x), np.diff(g.t[i0:]) ** 3, i0, float(like[0]._area[i0]) if i0 else 0.0,
                         area)
        g._area, g._like = area, None
        return area
    dt = np.diff(g.t[i0:])
    du = np.diff(g.u[i0:])
    xa, xb = g.x[i0:-1], g.x[i0 + 1:]
    v0 = np.sqrt(np.maximum(xa, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(du > 0, (xb - xa) / (2.0 * du), 0.0)
    inc = g.u[i0:-1] * dt + v0 * dt * dt / 2.0 + a * dt**3 / 6.0
    if i0 == 0:
        area = np.concatenate([[0.0], np.cumsum(inc)])
    else:
        old = like[0]._area
        area = np.concatenate([old[:i0], np.cumsum(np.concatenate([[old[i0]], inc]))])
    g._area, g._like = area, None
    return area


def _f(a) -> np.ndarray:
    """``a`` as a C-contiguous float64 array (what the planning package's kernels take)."""
    return np.ascontiguousarray(a, dtype=float)


def _grid_state(g: GridLaw, area: np.ndarray, t: np.ndarray):
    """A grid law's u, udot, uddot (as :meth:`GridLaw.sample`, to the bit) and the integral of
    its u from its start [m s], at the times t (n,) in [0, its duration] (beyond: at rest at its
    end): one search for both."""
    k = g.k
    tt = t / k  # the law's own time
    i = np.clip(np.searchsorted(g.t, tt, side="right") - 1, 0, g.u.size - 2)
    tau = np.clip(tt - g.t[i], 0.0, None)
    ui, ui1, xi = g.u[i], g.u[i + 1], g.x[i]
    du = ui1 - ui
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(du > 0, (g.x[i + 1] - xi) / (2.0 * du), 0.0)
    v0 = np.sqrt(np.maximum(xi, 0.0))
    tau2 = tau * tau
    u = np.minimum(ui + v0 * tau + 0.5 * a * tau2, ui1)
    ud = np.maximum(v0 + a * tau, 0.0)
    inside = area[i] + ui * tau + v0 * tau2 / 2.0 + a * tau2 * tau / 6.0
    end = tt >= g.t[-1]
    if end.any():
        u = np.where(end, g.u[-1], u)
        ud = np.where(end, 0.0, ud)
        a = np.where(end, 0.0, a)
        inside = np.where(end, area[-1] + g.u[-1] * (tt - g.t[-1]), inside)
    return u, ud / k, a / k**2, inside * k


class FilteredLaw:
    """A law ``base`` seen through a moving average of width ``tf`` [s] in time:
    ``u_f(t) = (1/tf) * integral of u over [t - tf, t]``.

    Its speed and acceleration are averages of the base's: ``udot_f(t) = (u(t) - u(t - tf)) / tf``,
    ``uddot_f(t) = (udot(t) - udot(t - tf)) / tf``, and its jerk ``(uddot(t) - uddot(t - tf)) / tf``
    is bounded by the jumps of the base's acceleration over tf: the bang-bang law of the time-optimal
    planner becomes one of continuous, piecewise-linear acceleration, the S-curve, on the same path
    (only the time law is filtered, never the axes: Biagiotti and Melchiorri's FIR trajectory
    filters). The base is a :class:`GridLaw`.

    Rest to rest (the default), the base stands at its start before it starts and at its end after
    it ends, and the filtered law lasts ``tf`` longer. A segment of a long run planned window by
    window (:class:`~.windows.RunPlanner`) has the segments before it as ``history`` (their filtered
    laws, oldest first: enough of them to cover ``tf``; the run stands at rest before the first),
    and lasts ``tf`` longer only with ``tail`` (the run's last segment): the filter then runs across
    the joins as over the run planned whole.

    >>> base = GridLaw(np.array([0.0, 0.5, 1.0]), np.array([0.0, 1.0, 0.0]))
    >>> law = FilteredLaw(base, 0.1)
    >>> round(law.duration - base.duration, 12), [round(float(v), 12) for v in law.sample(np.array([law.duration]))[0]]
    (0.1, [1.0])
    """

    def __init__(self, base: GridLaw, tf: float, history: "list[FilteredLaw] | None" = None, tail: bool = True):
        self.base, self.tf, self.tail = base, float(tf), tail
        self._area = _grid_area(base)
        self._chain: list[tuple[GridLaw, np.ndarray, float]] = []  # (law, area, start) before this one
        self._whole: list[float] = []  # the integral of u over each of them, whole
        start = 0.0
        for h in reversed(history or []):
            if start <= -self.tf:
                break
            if not h.base.duration > 0.0:
                continue
            start -= h.base.duration
            self._chain.insert(0, (h.base, h._area, start))
            self._whole.insert(0, float(h._area[-1] * h.base.k))
        if self._chain and start > -self.tf:
            self._rest_u = float(self._chain[0][0].u[0])  # the run at rest before its first segment
        elif not self._chain:
            self._rest_u = float(base.u[0])
        else:
            self._rest_u = None

    @property
    def duration(self) -> float:
        return self.base.duration + (self.tf if self.tail else 0.0)

    @property
    def area(self) -> np.ndarray:
        """The integral of the base's u over its own time up to each node [m s] (k = 1)."""
        return self._area

    @property
    def u_lowest(self) -> float:
        """The lowest u the filtered law takes: where the run it belongs to starts [m]."""
        return float(self._chain[0][0].u[0] if self._chain else self.base.u[0])

    def _at(self, t: np.ndarray):
        """The base chain's u, udot, uddot and integral of u from this base's start, at times t."""
        t = np.asarray(t, dtype=float)
        if self.base.u.size >= 2:  # (before 0: replaced below)
            u, ud, udd, area = _grid_state(self.base, self._area, np.maximum(t, 0.0))
        else:  # a segment without length (a single node): at rest there
            u, ud, udd = np.full(t.size, float(self.base.u[0])), np.zeros(t.size), np.zeros(t.size)
            area = self.base.u[0] * np.maximum(t, 0.0)
        before = t < 0.0
        if before.any():
            tb = t[before]
            ub, udb, uddb = np.zeros(tb.size), np.zeros(tb.size), np.zeros(tb.size)
            ab = np.zeros(tb.size)
            rest = np.ones(tb.size, bool)
            for j, (law, law_area, start) in enumerate(self._chain):
                sel = (tb >= start) & (tb < start + law.duration)
                # the integral from this base's start back to tb: minus the part of law after tb,
                # and minus every later law of the chain whole
                whole, later = self._whole[j], sum(self._whole[j + 1:])
                if sel.any():
                    ub[sel], udb[sel], uddb[sel], inside = _grid_state(law, law_area, tb[sel] - start)
                    ab[sel] = -(whole - inside) - later
                    rest[sel] = False
            if rest.any():  # before the chain: at rest at the run's start
                first_start = self._chain[0][2] if self._chain else 0.0
                total = -sum(self._whole)
                r0 = self._rest_u if self._rest_u is not None else float(u[0])
                ub[rest] = r0
                ab[rest] = total - r0 * (first_start - tb[rest])
            u, ud, udd, area = (np.where(before, 0.0, w) for w in (u, ud, udd, area))
            u[before], ud[before], udd[before], area[before] = ub, udb, uddb, ab
        return u, ud, udd, area

    def sample(self, t: np.ndarray):
        t = np.asarray(t, dtype=float)
        u, ud, udd, a = self._at(t)
        u1, ud1, udd1, a1 = self._at(t - self.tf)
        inv = 1.0 / self.tf
        uf = np.clip((a - a1) * inv, self.u_lowest, self.base.u[-1])
        return uf, (u - u1) * inv, (ud - ud1) * inv

    def scaled(self, k: float) -> "FilteredLaw":
        if self._chain:
            raise ValueError("a segment of a run planned window by window cannot be time-scaled alone")
        law = FilteredLaw.__new__(FilteredLaw)
        law.base, law.tf, law.tail, law._area = self.base.scaled(k), self.tf * k, self.tail, self._area
        law._chain, law._whole, law._rest_u = [], [], self._rest_u
        return law


@dataclass
class PlannedStretch:
    """A stretch with its time law; ``gamma`` is the paper's scaling factor applied (1 if none)."""

    stretch: Stretch
    law: QuinticLaw | GridLaw | FilteredLaw | None
    duration: float
    gamma: float = 1.0
    repairs: int = 0
    samples: list | None = None  #: the checked samples of the final law, if kept (see check_samples)
    #: `paper-literal`: the Cartesian shares over 1 it keeps: share name -> (peak, line)
    excess: dict | None = None


def sample_index(t_s: float, rate_hz: float) -> int:
    """Index of the first controller sample at or after time t_s (to round-off: 1e-9 sample)."""
    return math.ceil(t_s * rate_hz - 1e-9)


def sample_times(t0: float, duration: float, rate_hz: float, engine: str = "auto") -> np.ndarray:
    """Local times of the controller samples that fall in [t0, t0 + duration); ``engine``: the
    compiled kernel (``_check_kernel._sample_times``, one pass) gives numpy's values bit for bit."""
    k0 = sample_index(t0, rate_hz)
    k1 = sample_index(t0 + duration, rate_hz)
    n = max(k1, k0) - k0
    if use_compiled(engine, sample_times_kernel, n):
        out = np.empty(n)
        sample_times_kernel(int(k0), float(rate_hz), float(t0), out)
        return out
    return np.arange(k0, max(k1, k0)) / rate_hz - t0


def sample_stretch(ps: PlannedStretch, t_local: np.ndarray):
    """Pose, velocity, acceleration (n, 5 each), line (n,) and primitive (n,) at local times of a
    planned stretch."""
    stretch = ps.stretch
    n = t_local.shape[0]
    if stretch.kind == StretchKind.DWELL:
        X = np.broadcast_to(stretch.pose, (n, 5)).copy()
        z = np.zeros((n, 5))
        return X, z, z.copy(), np.full(n, stretch.line, dtype=np.int64), np.zeros(n, dtype=np.int64)
    u, ud, udd = ps.law.sample(t_local)
    idx = stretch.path.locate(u)
    X, D1, D2 = stretch.path.evaluate(u, idx)
    V = D1 * ud[:, None]
    Acc = D1 * udd[:, None] + D2 * (ud * ud)[:, None]
    return X, V, Acc, stretch.path.line[idx], idx
