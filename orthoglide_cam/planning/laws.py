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
from ..path import Stretch, StretchKind

__all__ = ["QuinticLaw", "GridLaw", "PlannedStretch", "PlanningError", "MAX_STRETCH_S", "guard_duration",
           "sample_index", "sample_times", "sample_stretch"]


class PlanningError(InputError):
    """A stretch the planner refuses (absurdly long, or degenerate): a one-line error with the
    G-code line, exit code 2. The pipeline adds the file's name."""


#: A stretch planned to last longer than this [s] is refused before its samples are made (a feed
#: of 0.00001 mm/min, a dwell of years, a path grazing a singularity).
MAX_STRETCH_S = 1e6


def guard_duration(stretch: Stretch, duration: float) -> None:
    """Refuse a stretch planned to last longer than :data:`MAX_STRETCH_S`."""
    if not duration <= MAX_STRETCH_S:
        raise PlanningError(f"the planned motion takes {duration:.3g} s (at most {MAX_STRETCH_S:.0f} s per stretch)",
                            line=stretch.first_line)


@dataclass
class QuinticLaw:
    """``u = U r(t / tf)``: the paper's rest-to-rest law over a path of length U [m]."""

    length: float
    tf: float

    @property
    def duration(self) -> float:
        return self.tf

    def sample(self, t: np.ndarray):
        tau = np.clip(t / self.tf, 0.0, 1.0)
        t2 = tau * tau
        r = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        rd = 30.0 * t2 * (1.0 - tau) ** 2 / self.tf
        rdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.tf**2
        return self.length * r, self.length * rd, self.length * rdd

    def scaled(self, k: float) -> "QuinticLaw":
        return QuinticLaw(self.length, self.tf * k)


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
        du = np.diff(self.u)
        sq = np.sqrt(np.maximum(self.x, 0.0))
        denom = sq[:-1] + sq[1:]
        if np.any(denom <= 0.0) and du.size:
            bad = np.flatnonzero(denom <= 0.0)
            raise PlanningError(f"the speed falls to zero inside the path at u = {self.u[bad[0]]:.6g} m")
        dt = 2.0 * du / denom
        self.t = np.concatenate([[0.0], np.cumsum(dt)])

    @property
    def duration(self) -> float:
        return float(self.t[-1]) * self.k

    def sample(self, t: np.ndarray):
        tt = np.asarray(t, dtype=float) / self.k
        i = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.u.size - 2)
        tau = np.clip(tt - self.t[i], 0.0, None)
        du = self.u[i + 1] - self.u[i]
        a = (self.x[i + 1] - self.x[i]) / (2.0 * du)
        v0 = np.sqrt(np.maximum(self.x[i], 0.0))
        u = np.minimum(self.u[i] + v0 * tau + 0.5 * a * tau * tau, self.u[i + 1])
        ud = np.maximum(v0 + a * tau, 0.0)
        end = tt >= self.t[-1]
        u = np.where(end, self.u[-1], u)
        ud = np.where(end, 0.0, ud)
        a = np.where(end, 0.0, a)
        return u, ud / self.k, a / self.k**2

    def scaled(self, k: float) -> "GridLaw":
        law = GridLaw.__new__(GridLaw)
        law.u, law.x, law.k, law.t = self.u, self.x, self.k * k, self.t
        return law


@dataclass
class PlannedStretch:
    """A stretch with its time law; ``gamma`` is the paper's scaling factor applied (1 if none)."""

    stretch: Stretch
    law: QuinticLaw | GridLaw | None
    duration: float
    gamma: float = 1.0
    repairs: int = 0
    samples: list | None = None  #: the checked samples of the final law, if kept (see check_samples)


def sample_index(t_s: float, rate_hz: float) -> int:
    """Index of the first controller sample at or after time t_s (to round-off: 1e-9 sample)."""
    return math.ceil(t_s * rate_hz - 1e-9)


def sample_times(t0: float, duration: float, rate_hz: float) -> np.ndarray:
    """Local times of the controller samples that fall in [t0, t0 + duration)."""
    k0 = sample_index(t0, rate_hz)
    k1 = sample_index(t0 + duration, rate_hz)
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
