"""Time laws along the path: the paper's planner and the time-optimal one.

Both planners work on the same geometry (``path``) and produce, for every stretch, a time law
``u(t)`` with its rates ``udot`` and ``uddot``. The tip pose then follows as ``X(u)``, its velocity
``X' udot`` and its acceleration ``X' uddot + X'' udot^2``; the joints follow the same way,
``qdot = q' udot`` and ``qddot = q' uddot + q'' udot^2`` (``q'``, ``q''`` from the inverse models).

``paper`` (after Caro et al. 2015)
    Rest-to-rest moves follow the quintic ``r(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` with the
    corrected duration of the notes. Blended runs hold the programmed feed, with look-ahead over
    the whole run: the fastest speed profile under the feed, the Cartesian acceleration (tangential
    and normal together) and the angular limits. Then the paper's time scaling: where a joint's
    speed or acceleration limit is exceeded, the whole stretch is slowed by
    ``max(gamma_V, sqrt(gamma_A))``, which is exact on a fixed path.

``optimal`` (the default)
    The fastest time law under all of those limits *and* every joint's speed and acceleration,
    by reachability analysis (TOPP-RA style) on a grid of the path: a backward pass computes the
    largest controllable ``udot^2`` at each grid point, a forward pass takes the largest
    admissible ``uddot``. Each grid interval has a constant ``uddot``, and its constraints are
    imposed at its start, middle and end. The law is then sampled at the controller's instants and checked
    there; any sample over a limit tightens the grid intervals around it and the run is planned
    again, and a last exact time scaling guarantees every limit at every written sample.

See ``docs/planning.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _topp_kernel
from .errors import InputError
from .kinematics import Kinematics
from .path import Path, PrimKind, Stretch, StretchKind

__all__ = ["Limits", "QuinticLaw", "GridLaw", "PlannedStretch", "RunPlanner", "plan_stretch", "plan_rests",
           "quintic_duration", "topp"]

#: Edges of the polygon inscribed in the (tangential, normal) acceleration half-disc that stands
#: for ``|tip acceleration| <= a_max``: with 8 edges over 180 deg, at worst 1.9 % of a_max is lost
#: (the pure tangential and pure normal directions are vertices, so they keep all of it).
ACCEL_POLYGON_EDGES = 8
#: The optimal planner plans to this fraction of each acceleration limit and joint speed limit,
#: to absorb what varies between grid points; samples are then checked against the full limits.
PLAN_MARGIN = 0.998
#: And to this fraction of the programmed feed and the Cartesian speeds: what is left between
#: collocation points on a blend is a few parts in 10,000.
FEED_MARGIN = 0.9995
#: Grid spacing along u [m] and the fewest intervals per primitive kind.
GRID_STEP_M = 2e-3
MIN_INTERVALS = {PrimKind.LINE: 2, PrimKind.ARC: 4, PrimKind.BLEND: 6}
#: At most this many grid intervals per stretch (a bound on memory: about 300 bytes each).
MAX_GRID_INTERVALS = 20_000_000
#: Angular step [rad] for arcs' grids.
ARC_GRID_RAD = math.pi / 16
#: Rounds of local tightening before the exact time scaling is applied.
REPAIR_ROUNDS = 6


@dataclass(frozen=True)
class Limits:
    """What a stretch may ask, with speeds already multiplied by the speed scale.

    Joint arrays (5,) in joint order [rad/s or m/s, rad/s^2 or m/s^2]; tip [m/s, m/s^2];
    orientation per angle [rad/s, rad/s^2].
    """

    joint_speed: np.ndarray
    joint_accel: np.ndarray
    tip_speed: float
    tip_accel: float
    ang_speed: float
    ang_accel: float
    speed_scale: float = 1.0

    @classmethod
    def from_machine(cls, m, speed_scale: float = 1.0) -> "Limits":
        k = float(speed_scale)
        return cls(
            joint_speed=m.joint_speed_max * k,
            joint_accel=m.joint_accel_max.copy(),
            tip_speed=m.speed_max_m_s * k,
            tip_accel=m.accel_max_m_s2,
            ang_speed=m.angular_speed_max_rad_s * k,
            ang_accel=m.angular_accel_max_rad_s2,
            speed_scale=k,
        )


# --- time laws -----------------------------------------------------------------------------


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


class PlanningError(InputError):
    """A stretch the planner refuses (absurdly long, or degenerate): a one-line error with the
    G-code line, exit code 2. The pipeline adds the file's name."""


#: A stretch planned to last longer than this [s] is refused before its samples are made (a feed
#: of 0.00001 mm/min, a dwell of years, a path grazing a singularity).
MAX_STRETCH_S = 1e6


def _guard_duration(st: Stretch, duration: float) -> None:
    if not duration <= MAX_STRETCH_S:
        raise PlanningError(f"the planned motion takes {duration:.3g} s (at most {MAX_STRETCH_S:.0f} s per stretch)",
                            line=st.first_line)


def quintic_duration(D_T: float, D_R: float, kV_T: float, kA_T: float, kV_R: float, kA_R: float,
                     kappa_max: float = 0.0) -> float:
    """Rest-to-rest duration [s] of the quintic law within Cartesian limits (notes, corrected).

    ``t_f = max(15 D_T / (8 kV_T), 15 D_R / (8 kV_R), sqrt(10 D_T / (sqrt 3 kA_T)),
    sqrt(10 D_R / (sqrt 3 kA_R)))``, and on a curved path also ``15 D_T / 8 sqrt(kappa / kA_T)``,
    which keeps the normal acceleration at the peak speed within kA_T.

    >>> round(quintic_duration(0.2003, 0.349, 1.2, 11.77, 3.27, 270.0), 4)
    0.3135
    """
    terms = [
        15.0 * D_T / (8.0 * kV_T),
        15.0 * D_R / (8.0 * kV_R),
        math.sqrt(10.0 * D_T / (math.sqrt(3.0) * kA_T)),
        math.sqrt(10.0 * D_R / (math.sqrt(3.0) * kA_R)),
    ]
    if kappa_max > 0:
        terms.append(15.0 * D_T / 8.0 * math.sqrt(kappa_max / kA_T))
    return max(terms)


# --- the grid and its constraints ----------------------------------------------------------


def make_grid(path: Path, step_m: float = GRID_STEP_M) -> np.ndarray:
    """Grid nodes (N,) along ``u``: every primitive boundary, and at most ``step_m`` apart."""
    lengths = np.diff(path.u0)
    n = np.ceil(lengths / step_m).astype(np.int64)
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
        probe = np.linspace(0.0, 1.0, 17)
        rows = path.ref[is_blend]
        w = np.broadcast_to(probe, (rows.size, probe.size))
        c = path.blends[rows][:, None]
        ww = w[..., None]
        dX = c[:, :, 1] + ww * (2 * c[:, :, 2] + ww * (3 * c[:, :, 3] + ww * (4 * c[:, :, 4] + ww * 5 * c[:, :, 5])))
        sp = np.linalg.norm(dX, axis=2)
        ratio = sp.max(axis=1) / np.maximum(sp.min(axis=1), 1e-12 * sp.max(axis=1) + 1e-300)
        extra = np.ceil(np.log(np.maximum(ratio, 1.0)) / np.log(1.05)).astype(np.int64)
        n[is_blend] = np.maximum(n[is_blend], np.minimum(MIN_INTERVALS[PrimKind.BLEND] + extra, 96))
    total = int(n.sum())
    if total > MAX_GRID_INTERVALS:
        worst = int(np.argmax(n))
        raise PlanningError(f"a stretch of {path.length:.6g} m needs {total:,} planning grid intervals "
                            f"(at most {MAX_GRID_INTERVALS:,}): split the program", line=int(path.line[worst]))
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


def _rowmax(a: np.ndarray) -> np.ndarray:
    """Largest of each row of a narrow (n, k) array (faster than ``max(axis=1)`` for small k)."""
    return np.maximum.reduce([a[:, j] for j in range(a.shape[1])]) if a.shape[1] else np.zeros(a.shape[0])


#: Columns of the per-point quantities that the constraint rows are made of (see _point_scalars).
_S_SP, _S_G, _S_NRM, _S_TH1, _S_TH2, _S_QD, _S_QDD = 0, 1, 2, 3, 5, 7, 12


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
    sp = np.sqrt(np.einsum("ij,ij->i", p1, p1))
    xv = vel_bound(sp, np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed) * FEED_MARGIN)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(sp > 0, 1.0 / np.where(sp > 0, sp, 1.0), 0.0)
    g = np.einsum("ij,ij->i", p1, p2) * inv
    pn = p2 - (g * inv)[:, None] * p1
    S[:, _S_SP], S[:, _S_G], S[:, _S_NRM] = sp, g, np.sqrt(np.einsum("ij,ij->i", pn, pn))
    th1 = D1[:, 3:]
    S[:, _S_TH1:_S_TH1 + 2], S[:, _S_TH2:_S_TH2 + 2] = th1, D2[:, 3:]
    angr = np.sqrt(np.einsum("ij,ij->i", th1, th1))
    xv = np.minimum(xv, vel_bound(angr, path.feed_ang_rad_s[idx] * lim.speed_scale * FEED_MARGIN))
    xv = np.minimum(xv, vel_bound(_rowmax(np.abs(th1)), lim.ang_speed * FEED_MARGIN))
    # Joints, through the inverse models: q' and q'' are qdot and qddot with u for time.
    if kin is not None:
        jm = kin.joint_motion(X, D1, D2)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            r = np.abs(jm.qdot) / (lim.joint_speed * margin)
            rm = _rowmax(r)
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
    each joint's acceleration (the rows that :func:`_topp_kernel.compact_scalars` makes itself
    from the same :func:`_point_scalars`)."""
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
    the compressed arrays: the rows that can bind (:func:`_compact_rows`) of its start, middle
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


def _interval_rows(path: Path, ua: np.ndarray, ub: np.ndarray, idx: np.ndarray, kin, lim: Limits, margin: float,
                   points: bool = False):
    """Rows (A, B, C) of intervals [ua, ub] on primitives idx, and the speed bounds at both ends.

    With ``points``, returns instead what :func:`_topp_kernel.compact_scalars` reads: the
    quantities of the evaluated points (:func:`_point_scalars`) and where each interval's start,
    middle and end are among them.
    """
    n = ua.size
    du = ub - ua
    mid = 0.5 * (ua + ub)
    # An interval's end is the next one's start, on the same primitive but at primitive
    # boundaries (and gaps, when called on scattered intervals): evaluate those only.
    own_end = np.ones(n, bool)
    own_end[:-1] = (idx[1:] != idx[:-1]) | (ub[:-1] != ua[1:])
    e = np.flatnonzero(own_end)
    src = np.empty(n, np.int64)  # row of each interval's end among the evaluated points
    src[:-1] = np.arange(1, n)
    src[e] = 2 * n + np.arange(e.size)
    pts, pidx = np.concatenate([ua, mid, ub[e]]), np.concatenate([idx, idx, idx[e]])
    if points:
        S, xv = _point_scalars(path, pts, pidx, kin, lim, margin)
        allp = None
    else:
        allp = _point_rows(path, pts, pidx, kin, lim, margin)
        xv = allp.xv
    # The feed and Cartesian speed bounds at the quarters too: |X'| varies along a blend, and
    # these bounds are planned without a margin.
    q1 = np.full(n, np.inf)
    q3 = np.full(n, np.inf)
    bl = np.flatnonzero(path.kind[idx] == PrimKind.BLEND)  # |X'| is constant on lines and arcs
    if bl.size:
        q1[bl] = _feed_bound(path, ua[bl] + 0.25 * du[bl], idx[bl], lim)
        q3[bl] = _feed_bound(path, ua[bl] + 0.75 * du[bl], idx[bl], lim)
    if points:
        return S, xv, src, q1, q3, du, xv[:n], xv[src]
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


def _feed_bound(path: Path, u: np.ndarray, idx: np.ndarray, lim: Limits) -> np.ndarray:
    """Bound on x from the feed and the Cartesian and angular speeds alone at points u (n,)."""
    _, D1, _ = path.evaluate(u, idx)
    sp = np.sqrt(np.einsum("ij,ij->i", D1[:, :3], D1[:, :3]))
    ang = np.sqrt(np.einsum("ij,ij->i", D1[:, 3:], D1[:, 3:]))
    vt = np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed) * FEED_MARGIN
    va = path.feed_ang_rad_s[idx] * lim.speed_scale * FEED_MARGIN
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        b = np.where(sp > 0, (vt / np.maximum(sp, 1e-300)) ** 2, np.inf)
        b = np.minimum(b, np.where(ang > 0, (va / np.maximum(ang, 1e-300)) ** 2, np.inf))
        am = _rowmax(np.abs(D1[:, 3:]))
        b = np.minimum(b, np.where(am > 0, (lim.ang_speed * FEED_MARGIN / np.maximum(am, 1e-300)) ** 2, np.inf))
    return b


def _node_bounds(xv_start: np.ndarray, xv_end: np.ndarray) -> np.ndarray:
    xmax = np.empty(xv_start.size + 1)
    xmax[:-1] = xv_start
    xmax[-1] = xv_end[-1]
    xmax[1:-1] = np.minimum(xmax[1:-1], xv_end[:-1])
    return xmax


#: Intervals whose constraints are built at a time (bounds the temporaries).
ROW_BLOCK = 8192
#: "auto": the compiled kernels where numba is installed; "numpy": the reference everywhere.
ENGINE = "auto"


def build_problem(path: Path, u: np.ndarray, kin: Kinematics | None, lim: Limits, margin: float) -> GridProblem:
    """The constraints of every interval of the grid u (N,), compacted (see :func:`_compact_rows`)."""
    idx = path.locate(0.5 * (u[:-1] + u[1:]))
    A, B, C, ptr, xs, xe, mvc = _rows_in_blocks(path, u[:-1], u[1:], idx, kin, lim, margin)
    xmax = _node_bounds(xs, xe)
    xmax[:-1] = np.minimum(xmax[:-1], mvc)
    return GridProblem(u, np.diff(u), A, B, C, xmax, ptr, xs, xe, mvc)


def _rows_in_blocks(path, ua, ub, idx, kin, lim, margin):
    """:func:`_interval_rows` then :func:`_compact_rows`, block by block, into compressed rows:
    interval i's rows are ``A[ptr[i]:ptr[i + 1]]`` (B, C alike). Returns A, B, C, ptr and the
    speed bounds at each interval's start and end and its acceleration's speed limit."""
    n = ua.size
    xs, xe, mvc = np.empty(n), np.empty(n), np.empty(n)
    counts = np.zeros(n, np.int64)
    flat: list[list[np.ndarray]] = [[], [], []]
    compiled = _topp_kernel.compact_scalars is not None and ENGINE != "numpy"
    consts = _row_constants(lim, margin, kin is not None)
    for a in range(0, n, ROW_BLOCK):
        b = min(n, a + ROW_BLOCK)
        if compiled:
            S, xv, src, q1, q3, du, xs[a:b], xe[a:b] = _interval_rows(path, ua[a:b], ub[a:b], idx[a:b], kin, lim,
                                                                      margin, points=True)
            Af, Bf, Cf, mvc[a:b], counts[a:b] = _topp_kernel.compact_scalars(S, xv, b - a, src, q1, q3, du, xs[a:b],
                                                                             xe[a:b], *consts)
            for k, M in enumerate((Af, Bf, Cf)):
                flat[k].append(M)
            continue
        A, B, C, xs[a:b], xe[a:b] = _interval_rows(path, ua[a:b], ub[a:b], idx[a:b], kin, lim, margin)
        Ac, Bc, Cc, mvc[a:b], counts[a:b] = _compact_rows(A, B, C, xs[a:b], xe[a:b], ub[a:b] - ua[a:b])
        live = np.arange(Ac.shape[1])[None, :] < counts[a:b, None]
        for k, M in enumerate((Ac, Bc, Cc)):
            flat[k].append(M[live])
    ptr = np.concatenate([[0], np.cumsum(counts)])
    A, B, C = (np.concatenate(f) if f else np.zeros(0) for f in flat)
    return A, B, C, ptr, xs, xe, mvc


def dense_rows(prob: "GridProblem"):
    """The compressed rows of a problem as dense (n, width) arrays, padded with ``0 <= 1``."""
    counts = np.diff(prob.ptr)
    width = max(int(counts.max(initial=0)), 1)
    live = np.arange(width)[None, :] < counts[:, None]
    out = []
    for M, fill in ((prob.A, 0.0), (prob.B, 0.0), (prob.C, 1.0)):
        D = np.full((counts.size, width), fill)
        D[live] = M
        out.append(D)
    return out


def _compact_rows(A, B, C, xv_start, xv_end, du):
    """Keep only the rows that can bind, and fold what the rest imply into a speed bound.

    Rows with no ``uddot`` term bound ``x`` directly; the largest ``x`` with a non-empty
    ``uddot`` interval (the acceleration's speed limit) is computed here once. Of the others, a
    row is kept where it may be on the envelope that a pass reads: the upper rows' minimum of
    ``c - b x`` over the interval's start speeds ``x in [0, xv_start]`` (the forward pass and the
    speed limit), the lower rows' maximum of it there (the speed limit), and the lower rows'
    bound on ``x`` as a function of the next node's ``K in [0, xv_end]`` (the backward pass).
    Exact: the envelopes are unchanged on those ranges (see :func:`_keep_envelope`). Returns the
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
        mvc[sel] = np.minimum(mvc[sel], _mvc(cu[sel], bu[sel], cl[sel], bl[sel], xhi[sel]))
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


#: Where a ramp is cut short by a grid interval, that interval is split at these fractions of its
#: length from the end where the speed changes (the ramp is shorter than the interval).
REFINE_FRACTIONS = (1 / 64, 1 / 16, 1 / 4)
#: Rounds of that refinement (each reaches 64 times finer; a second round gains 0.03 % of cycle
#: time on the finishing sample for 12 % more planning time).
REFINE_ROUNDS = 1


def refine_problem(prob: GridProblem, x: np.ndarray, path: Path, kin, lim: Limits, margin: float,
                   first_interval: int = 0):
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
    A2, B2, C2, ptr2, xs2, xe2, mvc2 = _rows_in_blocks(path, sa, sb, np.repeat(owner, 4), kin, lim, margin)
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
    src = np.arange(ptr[-1]) - np.repeat(ptr[:-1], seg_len) + np.repeat(seg_start, seg_len)
    A = np.concatenate([prob.A, A2])[src]
    B = np.concatenate([prob.B, B2])[src]
    C = np.concatenate([prob.C, C2])[src]
    u = np.empty(total + 1)
    u[pos[:-1][keep]] = prob.u[:-1][keep]
    u[new_pos] = sa
    u[-1] = prob.u[-1]
    xmax = _node_bounds(xs, xe)
    xmax[:-1] = np.minimum(xmax[:-1], mvc)
    return GridProblem(u, np.diff(u), A, B, C, xmax, ptr, xs, xe, mvc)


def topp(prob: GridProblem, x_start: float = 0.0, x_end: float = 0.0, scale: np.ndarray | None = None,
         engine: str = "auto", window: bool = False):
    """Largest ``x = udot^2`` (N,) at the grid nodes: backward then forward reachability passes.

    ``scale`` (N - 1,) optionally tightens each interval's acceleration rows (C * scale) and its
    end points' speed bounds (xmax * scale^2): the planner's repair. ``engine``: "compiled" (the
    numba kernel of ``_topp_kernel``), "numpy" (the reference), or "auto" (compiled if numba is
    installed). Both give the same result to round-off.

    ``window``: the grid is a window of a longer path that is planned to end at rest here
    (``x_end`` is ignored); returns ``(x, same)`` where the first ``same`` nodes' controllable
    speeds do not depend on that end: up to there, ``x`` is the fastest law of any longer path.
    """
    du = prob.du
    A, B, C = prob.A, prob.B, prob.C
    xmax = prob.xmax.copy()
    if scale is not None:
        C = C * np.repeat(scale, np.diff(prob.ptr))
        s2 = scale**2
        xmax[:-1] = np.minimum(xmax[:-1], prob.xmax[:-1] * s2)
        xmax[1:] = np.minimum(xmax[1:], prob.xmax[1:] * s2)
    if engine == "auto" and ENGINE == "numpy":
        engine = "numpy"
    if engine == "compiled" or (engine == "auto" and _topp_kernel.kernel is not None):
        if _topp_kernel.kernel is None:
            raise RuntimeError("the compiled planner needs numba")
        if window:
            return _topp_kernel.kernel_window(A, B, C, prob.ptr, du, xmax, float(x_start))
        return _topp_kernel.kernel(A, B, C, prob.ptr, du, xmax, float(x_start), float(x_end))
    Ad, Bd, Cd = dense_rows(GridProblem(prob.u, du, A, B, C, xmax, prob.ptr, prob.xv_start, prob.xv_end, prob.mvc))
    return _topp_numpy(du, Ad, Bd, Cd, xmax, x_start, x_end, window)


def _topp_numpy(du, A, B, C, xmax, x_start, x_end, window: bool = False):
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
        xmax[sel] = np.minimum(xmax[sel], _mvc(cu[sel], bu[sel], cl[sel], bl[sel], xm0[sel, 0]))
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
    and from ``x_end = xmax_{N-1}`` (see :func:`_topp_kernel._kernel_window`).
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


def _mvc(cu, bu, cl, bl, xhi, rounds: int = 24):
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


# --- planning one stretch ------------------------------------------------------------------


@dataclass
class PlannedStretch:
    """A stretch with its time law; ``gamma`` is the paper's scaling factor applied (1 if none)."""

    stretch: Stretch
    law: object | None
    duration: float
    gamma: float = 1.0
    repairs: int = 0
    samples: list | None = None  #: the checked samples of the final law, if kept (see check_samples)


def sample_stretch(ps: PlannedStretch, t_local: np.ndarray):
    """Pose, velocity, acceleration (n, 5 each) and line (n,) at local times of a stretch."""
    st = ps.stretch
    n = t_local.shape[0]
    if st.kind == StretchKind.DWELL:
        X = np.broadcast_to(st.pose, (n, 5)).copy()
        z = np.zeros((n, 5))
        return X, z, z.copy(), np.full(n, st.line, dtype=np.int64), np.zeros(n, dtype=np.int64)
    u, ud, udd = ps.law.sample(t_local)
    idx = st.path.locate(u)
    X, D1, D2 = st.path.evaluate(u, idx)
    V = D1 * ud[:, None]
    Acc = D1 * udd[:, None] + D2 * (ud * ud)[:, None]
    return X, V, Acc, st.path.line[idx], idx


def sample_ratios(ps: PlannedStretch, t_local: np.ndarray, kin: Kinematics, lim: Limits, joints: bool = True,
                  keep: list | None = None):
    """Ratio of each limit at the samples: dict name -> (n,). ``keep``, if given, receives the
    sampled motion (t, X, V, A, lines, primitive index, joint motion) for reuse."""
    X, V, Acc, lines, idx = sample_stretch(ps, t_local)
    path = ps.stretch.path
    out = {}

    def norm(a):
        return np.sqrt(np.einsum("ij,ij->i", a, a))

    feed = np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed)
    out["tip_speed"] = norm(V[:, :3]) / feed
    out["tip_accel"] = norm(Acc[:, :3]) * (1.0 / lim.tip_accel)
    out["ang_feed"] = norm(V[:, 3:]) / (path.feed_ang_rad_s[idx] * lim.speed_scale)
    out["ang_speed"] = _rowmax(np.abs(V[:, 3:])) * (1.0 / lim.ang_speed)
    out["ang_accel"] = _rowmax(np.abs(Acc[:, 3:])) * (1.0 / lim.ang_accel)
    if joints:
        jm = kin.joint_motion(X, V, Acc)
        out["joint_speed"] = _rowmax(np.abs(jm.qdot) * (1.0 / lim.joint_speed))
        out["joint_accel"] = _rowmax(np.abs(jm.qddot) * (1.0 / lim.joint_accel))
        if keep is not None:
            keep.append((t_local, X, V, Acc, lines, idx, jm))
    return out


def _sample_times(t0: float, duration: float, rate_hz: float) -> np.ndarray:
    """Local times of the controller samples that fall in [t0, t0 + duration)."""
    k0 = math.ceil(t0 * rate_hz - 1e-9)
    k1 = math.ceil((t0 + duration) * rate_hz - 1e-9)
    return np.arange(k0, max(k1, k0)) / rate_hz - t0


#: Relative round-off allowed over a limit at a sample (the same as the output checks').
CHECK_SLACK = 1e-9
#: Samples per block when checking a stretch (bounded memory on long stretches).
CHECK_BLOCK = 65536
#: A stretch of at most this many samples keeps its checked samples for the output (about
#: 70 MB at most), so that they are not computed twice.
KEEP_SAMPLES = 4 * CHECK_BLOCK
_SPEEDS = ("tip_speed", "ang_feed", "ang_speed", "joint_speed")
_ACCELS = ("tip_accel", "ang_accel", "joint_accel")


@dataclass
class _Check:
    """Worst ratio of each limit over a stretch's samples, and the samples over a limit."""

    peak: dict
    bad_t: np.ndarray  # local times of samples over a limit
    bad_worst: np.ndarray  # their worst ratio
    samples: list | None = None  # the sampled motion, block by block, when short enough to keep

    def gamma(self) -> float:
        """The paper's factor max(gamma_V, sqrt(gamma_A)) over these samples."""
        gv = max((self.peak.get(k, 0.0) for k in _SPEEDS), default=0.0)
        ga = max((self.peak.get(k, 0.0) for k in _ACCELS), default=0.0)
        return max(gv, math.sqrt(max(ga, 0.0)))


def check_samples(ps: PlannedStretch, t0: float, rate_hz: float, kin: Kinematics, lim: Limits,
                  joints: bool = True, keep_max: int = KEEP_SAMPLES) -> _Check:
    """Every controller sample of a stretch against every limit, block by block; the samples
    are kept for the output if there are at most ``keep_max``."""
    t_all = _sample_times(t0, ps.duration, rate_hz)
    peak: dict[str, float] = {}
    bad_t, bad_w = [], []
    keep: list | None = [] if (joints and t_all.size <= keep_max) else None
    for a in range(0, t_all.size, CHECK_BLOCK):
        t = t_all[a : a + CHECK_BLOCK]
        r = sample_ratios(ps, t, kin, lim, joints, keep)
        for k, v in r.items():
            peak[k] = max(peak.get(k, 0.0), float(v.max()))
        worst = np.maximum.reduce(list(r.values()))
        bad = worst > 1.0 + CHECK_SLACK
        if bad.any():
            bad_t.append(t[bad])
            bad_w.append(worst[bad])
    cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0))
    return _Check(peak, cat(bad_t), cat(bad_w), keep)


def plan_stretch(st: Stretch, *, planner: str, lim: Limits, rate_hz: float, t0: float, leg_length_m: float,
                 joints: bool = True) -> PlannedStretch:
    """Time law of one stretch starting at global time t0, checked at its controller samples.

    ``joints=False`` plans with the Cartesian limits only (for a stretch that leaves the reach of
    the legs: it is infeasible anyway, but still gets a time law for the report).
    """
    if st.kind == StretchKind.DWELL:
        _guard_duration(st, st.dwell_s)
        return PlannedStretch(st, None, st.dwell_s)
    kin = Kinematics(leg_length_m, st.tool_length_m)
    path = st.path
    if planner == "paper":
        if st.kind == StretchKind.REST:
            law = _paper_rest_law(st, lim)
        else:
            u = make_grid(path)
            prob = build_problem(path, u, None, lim, 1.0)
            law = GridLaw(u, topp(prob))
        _guard_duration(st, law.duration)
        ps = PlannedStretch(st, law, law.duration)
        _gamma_scale(ps, kin, lim, rate_hz, t0, joints)
        _guard_duration(st, ps.duration)
        return ps
    if planner != "optimal":
        raise ValueError(f"unknown planner {planner!r}")
    k = kin if joints else None
    prob, x = _optimal_problem(path, k, lim)
    return _checked(st, prob, x, kin, lim, rate_hz, t0, joints)


def _optimal_problem(path: Path, kin: Kinematics | None, lim: Limits, rests: np.ndarray | None = None):
    """The grid problem of a path and its fastest law, refined; ``rests`` (k,) are values of u
    (grid nodes) where the law must stand still (the ends of stretches planned together)."""

    def stop(prob):
        if rests is not None:
            prob.xmax[np.searchsorted(prob.u, rests)] = 0.0
        return prob

    prob = stop(build_problem(path, make_grid(path), kin, lim, PLAN_MARGIN))
    x = topp(prob)
    for _ in range(REFINE_ROUNDS):
        finer = refine_problem(prob, x, path, kin, lim, PLAN_MARGIN)
        if finer is None:
            break
        prob = stop(finer)
        x = topp(prob)
    return prob, x


def _checked(st: Stretch, prob: GridProblem, x: np.ndarray, kin: Kinematics, lim: Limits, rate_hz: float, t0: float,
             joints: bool) -> PlannedStretch:
    """The law x of a stretch, checked at its controller samples from t0, repaired where a sample
    exceeds a limit, and time-scaled exactly if anything remains."""
    u = prob.u
    scale = np.ones(u.size - 1)
    law = GridLaw(u, x)
    _guard_duration(st, law.duration)
    ps = PlannedStretch(st, law, law.duration)
    chk = check_samples(ps, t0, rate_hz, kin, lim, joints)
    for rnd in range(REPAIR_ROUNDS):
        if chk.bad_t.size == 0:
            break
        scale = scale * _repair_factors(law, u, chk)
        law = GridLaw(u, topp(prob, scale=scale))
        ps = PlannedStretch(st, law, law.duration, repairs=rnd + 1)
        chk = check_samples(ps, t0, rate_hz, kin, lim, joints)
    _gamma_scale(ps, kin, lim, rate_hz, t0, joints, first=chk)
    _guard_duration(st, ps.duration)
    return ps


def join_paths(stretches: list[Stretch]):
    """The stretches' paths laid end to end along u, and where each starts among its primitives
    (with the total count last)."""
    pieces, first_prim, u = [], [0], 0.0
    for st in stretches:
        pieces.append(st.path.shifted(u))
        u = pieces[-1].u_end
        first_prim.append(first_prim[-1] + len(st.path))
    return Path.concat(*pieces), first_prim


#: At most this many rest-to-rest stretches, and this many primitives, are planned together.
BATCH_STRETCHES = 64
BATCH_PRIMITIVES = 4096


def plan_rests(stretches: list[Stretch], *, lim: Limits, rate_hz: float, t0: float,
               leg_length_m: float) -> list[PlannedStretch]:
    """Consecutive rest-to-rest stretches of one tool planned by the optimal planner together:
    their paths laid end to end, one grid, one set of passes with the speed held at zero where
    one ends and the next begins, so the per-stretch cost of a program of many short moves is
    paid once. Each stretch's law is then exactly the one it gets alone (the rows are the same,
    and a node at rest decouples the passes on either side); each is checked, repaired and
    scaled alone, from its own start time. Raises UnreachableError like :func:`plan_stretch`."""
    from dataclasses import replace

    kin = Kinematics(leg_length_m, stretches[0].tool_length_m)
    if len(stretches) == 1:  # alone (a whole run, often): no copies
        prob, x = _optimal_problem(stretches[0].path, kin, lim)
        return [_checked(stretches[0], prob, x, kin, lim, rate_hz, t0, True)]
    joined, first_prim = join_paths(stretches)
    bounds = joined.u0[first_prim]
    prob, x = _optimal_problem(joined, kin, lim, rests=bounds[1:-1])
    nodes = np.searchsorted(prob.u, bounds)
    out = []
    for k, st in enumerate(stretches):
        a, b = int(nodes[k]), int(nodes[k + 1])
        own = replace(st, path=joined.take(first_prim[k], first_prim[k + 1]))
        ps = _checked(own, _slice_problem(prob, a, b), x[a:b + 1].copy(), kin, lim, rate_hz, t0, True)
        out.append(ps)
        t0 += ps.duration
    return out


def _repair_factors(law: GridLaw, u: np.ndarray, chk: "_Check") -> np.ndarray:
    """Per grid interval (u.size - 1,), the factor on its limits that clears the samples over a
    limit in it (and, less, in its neighbours: a violation near a node may belong to either)."""
    uu = law.sample(chk.bad_t)[0]
    iv = np.clip(np.searchsorted(u, uu, side="right") - 1, 0, u.size - 2)
    f = np.ones(u.size - 1)
    np.minimum.at(f, iv, 1.0 / chk.bad_worst * 0.999)
    f[1:] = np.minimum(f[1:], f[:-1] ** 0.5)
    f[:-1] = np.minimum(f[:-1], f[1:] ** 0.5)
    return f


def _paper_rest_law(st: Stretch, lim: Limits) -> QuinticLaw:
    path = st.path
    uu = np.linspace(0.0, path.length, 65)
    _, D1, D2 = path.evaluate(uu)
    tip_len = float(np.trapezoid(np.linalg.norm(D1[:, :3], axis=1), uu))
    ang_len = float(np.trapezoid(np.linalg.norm(D1[:, 3:], axis=1), uu))
    from .path import tip_curvature

    kappa = float(tip_curvature(D1, D2).max())
    if st.rapid:
        vT, vR = lim.tip_speed, lim.ang_speed
    else:
        vT = min(float(path.feed_tip_m_s[0]) * lim.speed_scale, lim.tip_speed)
        vR = min(float(path.feed_ang_rad_s[0]) * lim.speed_scale, lim.ang_speed)
    tf = quintic_duration(tip_len, ang_len, vT, lim.tip_accel, vR, lim.ang_accel, kappa)
    # D_R is the norm of the angular motion: the per-angle limits then hold as well.
    return QuinticLaw(path.length, tf)


def _gamma_scale(ps: PlannedStretch, kin: Kinematics, lim: Limits, rate_hz: float, t0: float, joints: bool = True,
                 first: _Check | None = None) -> None:
    """The paper's time scaling, repeated until every sample of the stretch is within limits.

    Scaling time by k divides rates by k and accelerations by k^2 on the same path, so one step
    is exact at the old samples; the new samples fall elsewhere, hence the check again. Where the
    new samples keep landing a little higher (a peak between samples), the later rounds overshoot
    by a growing margin (1e-5, 4e-5, ... of the time), so that it ends.
    """
    chk = first
    for rnd in range(8):
        if chk is None:
            chk = check_samples(ps, t0, rate_hz, kin, lim, joints)
        gamma = chk.gamma()
        if not gamma > 1.0 + CHECK_SLACK:
            ps.samples = chk.samples  # checked at exactly the final law's samples
            return
        gamma = gamma * (1.0 + 1e-9 + (1e-5 * 4.0 ** (rnd - 2) if rnd >= 2 else 0.0)) + 1e-12
        ps.law = ps.law.scaled(gamma)
        ps.duration = ps.law.duration
        ps.gamma *= gamma
        _guard_duration(ps.stretch, ps.duration)
        chk = None
    raise PlanningError("time scaling did not converge", line=ps.stretch.first_line)


# --- long runs, window by window --------------------------------------------------------------


def _concat_problems(a: GridProblem, b: GridProblem) -> GridProblem:
    """The problem of a's grid followed by b's (``b.u[0] == a.u[-1]``)."""
    cat = np.concatenate
    xmax = cat([a.xmax[:-1], b.xmax])
    xmax[a.du.size] = min(a.xmax[-1], b.xmax[0])
    return GridProblem(cat([a.u[:-1], b.u]), cat([a.du, b.du]), cat([a.A, b.A]), cat([a.B, b.B]), cat([a.C, b.C]),
                       xmax, cat([a.ptr[:-1], b.ptr + a.ptr[-1]]), cat([a.xv_start, b.xv_start]),
                       cat([a.xv_end, b.xv_end]), cat([a.mvc, b.mvc]))


def _slice_problem(p: GridProblem, j: int, k: int | None = None) -> GridProblem:
    """The problem from node j to node k (the end by default); copies, so the rest is freed."""
    k = p.u.size - 1 if k is None else k
    r0, r1 = p.ptr[j], p.ptr[k]
    return GridProblem(p.u[j:k + 1].copy(), p.du[j:k].copy(), p.A[r0:r1].copy(), p.B[r0:r1].copy(),
                       p.C[r0:r1].copy(), p.xmax[j:k + 1].copy(), p.ptr[j:k + 1] - r0, p.xv_start[j:k].copy(),
                       p.xv_end[j:k].copy(), p.mvc[j:k].copy())


#: A window that has not committed anything after this many pieces (or that has grown to this many
#: times the largest piece) commits its first half anyway (still safe, see :class:`RunPlanner`; only
#: a run whose stopping distance is longer than that many pieces gets there).
MAX_WINDOW_PIECES = 4
#: Rounds of uniform tightening of a committed segment after the local repairs, if samples remain
#: over a limit (a window cannot be time-scaled alone: this is its last guarantee).
UNIFORM_ROUNDS = 12


@dataclass
class _Segment:
    """A committed part of a run: its law on its own grid problem, from a fixed start speed."""

    stretch: Stretch
    prob: GridProblem  #: its own intervals (sliced out of its window)
    scale: np.ndarray  #: the repairs' factors on its intervals
    x_start: float
    t0: float
    ps: PlannedStretch


class RunPlanner:
    """The optimal planner on a blended run that arrives in pieces (``Stretch.more``), with
    memory bounded by a window of a few pieces however long the run.

    Each window (what is left of the previous one, and the next piece) is planned to end at rest,
    from the speed where the previous commit ended. Its law is committed up to the last primitive
    boundary before which the controllable speeds do not depend on that rest (see :func:`topp`
    with ``window``): there the law is exactly that of the run planned whole (the same rows, the
    same passes). The rows of the rest are kept, not recomputed, for the next window: so the next
    window's controllable speed at its start is at least the committed speed there (the backward
    pass is monotone in its end value, also in floating point), and the law joins without a jump.

    What is committed is sampled, checked and repaired like a whole stretch. A repair just after
    a join may need a lower speed at the join than was committed: so a committed segment is held
    back (not written) until the next one is settled, and is then planned again to end at the
    speed the next one can take (its end speed is a bound, its start speed fixed). Instead of the
    exact time scaling of a whole stretch (a part of a run cannot be slowed alone without a jump
    at its ends), samples that the local repairs leave over a limit are cleared by tightening the
    segment's limits uniformly. The last piece's refinement applies to its new intervals only.
    """

    def __init__(self, *, lim: Limits, rate_hz: float, leg_length_m: float, tool_length_m: float, t0: float):
        self.lim, self.rate = lim, rate_hz
        self.kin = Kinematics(leg_length_m, tool_length_m)
        self.tool_length_m = tool_length_m
        self.joints = True
        self.path: Path | None = None
        self.prob: GridProblem | None = None
        self.t0 = t0  #: start time of the window
        self.pieces = 0
        self.largest_piece = 1
        self.forced = 0  #: commits forced by the window's size
        self.pending: _Segment | None = None

    @property
    def x_start(self) -> float:
        """Speed (x = udot^2) at the window's start: where the held segment ends."""
        return float(self.pending.ps.law.x[-1]) if self.pending is not None else 0.0

    def push(self, st: Stretch) -> list[PlannedStretch]:
        """Add the next piece of the run; returns the segments settled, in order (after the last
        piece: all that is left)."""
        from .kinematics import UnreachableError

        last = not st.more
        piece = st.path.shifted(self.path.u_end if self.path is not None else 0.0)
        grid = make_grid(piece)
        try:
            new = build_problem(piece, grid, self.kin if self.joints else None, self.lim, PLAN_MARGIN)
        except UnreachableError:  # out of the legs' reach: infeasible, planned on Cartesian limits
            self.joints = False
            new = build_problem(piece, grid, None, self.lim, PLAN_MARGIN)
        n_old = 0 if self.prob is None else self.prob.du.size
        prob = new if self.prob is None else _concat_problems(self.prob, new)
        path = piece if self.path is None else Path.concat(self.path, piece)
        self.pieces += 1
        self.largest_piece = max(self.largest_piece, len(piece))
        x, same = self._passes(prob, last)
        finer = refine_problem(prob, x, path, self.kin if self.joints else None, self.lim, PLAN_MARGIN,
                               first_interval=n_old)
        if finer is not None:
            prob = finer
            x, same = self._passes(prob, last)
        nodes = np.searchsorted(prob.u, path.u0)  # primitive boundaries are grid nodes
        if last:
            c = len(path)
        else:
            ok = np.flatnonzero(nodes[1:-1] < same) + 1
            c = int(ok[-1]) if ok.size else 0
            if self.pieces >= MAX_WINDOW_PIECES or len(path) > MAX_WINDOW_PIECES * self.largest_piece:
                self.forced += c < len(path) // 2
                c = max(c, len(path) // 2, 1)  # forced: the window must not grow further
            if c == 0:
                self.path, self.prob = path, prob
                return []
        self.pieces = 0
        return self._commit(path, prob, x, c, int(nodes[c]), last)

    def _passes(self, prob: GridProblem, last: bool, x_start: float | None = None, scale=None):
        x_start = self.x_start if x_start is None else x_start
        if last:
            x = topp(prob, x_start, 0.0, scale=scale)
            return x, x.size
        return topp(prob, x_start, scale=scale, window=True)

    def _check(self, ps: PlannedStretch, t0: float) -> "_Check":
        from .kinematics import UnreachableError

        try:  # (a segment is held while the next is planned: two keep theirs, so each half as many)
            return check_samples(ps, t0, self.rate, self.kin, self.lim, self.joints, keep_max=KEEP_SAMPLES // 2)
        except UnreachableError:  # samples out of the legs' reach: infeasible, checked on the rest
            self.joints = False
            return check_samples(ps, t0, self.rate, self.kin, self.lim, False)

    def _commit(self, path: Path, prob: GridProblem, x: np.ndarray, c: int, jc: int,
                last: bool) -> list[PlannedStretch]:
        """Settle the window's law x up to node jc (primitive c); returns the segments released."""
        seg = Stretch(StretchKind.RUN, path.take(0, c), self.tool_length_m, more=not last)
        scale = np.ones(prob.du.size)
        rounds = 0
        while True:
            law = GridLaw(prob.u[:jc + 1], x[:jc + 1])
            _guard_duration(seg, law.duration)
            ps = PlannedStretch(seg, law, law.duration, repairs=rounds)
            chk = self._check(ps, self.t0)
            if chk.bad_t.size == 0 or rounds >= REPAIR_ROUNDS + UNIFORM_ROUNDS:
                break
            scale[:jc] *= _tightening(law, prob.u[:jc + 1], chk, rounds)
            rounds += 1
            x = self._passes(prob, last, scale=scale)[0]
            if x[0] < self.x_start * (1.0 - 1e-12):
                # the repair needs a lower speed at the join: end the held segment there
                k0 = float(self._passes(prob, last, x_start=math.inf, scale=scale)[0][0])
                self._end_pending_below(k0)
                x = self._passes(prob, last, scale=scale)[0]
        ps.samples = chk.samples
        released = [] if self.pending is None else [self.pending.ps]
        self.pending = _Segment(seg, _slice_problem(prob, 0, jc), scale[:jc].copy(), self.x_start, self.t0, ps)
        self.t0 += ps.duration
        if last:
            released.append(ps)
            self.pending = None
            self.path = self.prob = None
        else:
            self.path = path.take(c, len(path))
            self.prob = _slice_problem(prob, jc)
        return released

    def _end_pending_below(self, x_end: float) -> None:
        """Plan the held segment again to end at x_end or below (its start speed fixed), checked
        and repaired; the window then starts where it now ends."""
        seg = self.pending
        if seg is None:
            raise PlanningError("the planner could not slow this run enough at its start",
                                line=int(self.path.line[0]) if self.path is not None else None)
        rounds = 0
        while True:
            x = topp(seg.prob, seg.x_start, x_end, scale=seg.scale)
            if x[0] < seg.x_start * (1.0 - 1e-12):
                raise PlanningError("the planner could not slow this run enough where one planning window joins "
                                    "the next", line=int(seg.stretch.path.line[-1]))
            law = GridLaw(seg.prob.u, x)
            _guard_duration(seg.stretch, law.duration)
            ps = PlannedStretch(seg.stretch, law, law.duration, repairs=seg.ps.repairs + rounds)
            chk = self._check(ps, seg.t0)
            if chk.bad_t.size == 0 or rounds >= REPAIR_ROUNDS + UNIFORM_ROUNDS:
                break
            seg.scale = seg.scale * _tightening(law, seg.prob.u, chk, rounds)
            rounds += 1
        ps.samples = chk.samples
        seg.ps = ps
        self.t0 = seg.t0 + ps.duration


def _tightening(law: GridLaw, u: np.ndarray, chk: "_Check", rounds: int) -> np.ndarray:
    """Factors on a segment's intervals: the local repair for REPAIR_ROUNDS rounds, then the whole
    segment tightened by its worst excess (what a part of a run has instead of time scaling)."""
    if rounds < REPAIR_ROUNDS:
        return _repair_factors(law, u, chk)
    return np.full(u.size - 1, 0.999 / float(chk.bad_worst.max()))
