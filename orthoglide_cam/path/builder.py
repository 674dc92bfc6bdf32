"""A read program turned into stretches: the parts of the motion between two rests.

- a rest-to-rest move (G00, a move under exact stop G61/G61.1, the approach and the return);
- a blended run: consecutive G01/G02/G03 moves under G64, with a corner blend at every corner;
- a dwell (G04), standing still.

Where a blend's size bound binds (the path tolerance, half a neighbour's length), the corner is
*slowed* to ``sqrt(a_max R)``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from ..gcode import PLANE_AXES, MoveKind
from .blends import Blends, carry_corners, size_corners
from .moves import MIN_MOVE_M, Prims, build_prims, great_circle_extremes, great_circle_feed_ratios
from .primitives import Path, PrimKind

__all__ = ["Stretch", "StretchKind", "PathBuilder"]

#: A corner turning by more than this (rad) is a reversal: no blend, the run stops there.
REVERSAL_ANGLE_RAD = math.radians(175.0)
#: A corner turning by less than this (rad) is tangent: no blend needed.
TANGENT_ANGLE_RAD = 1e-6
#: Built in windows, a window yields its moves but the last HELD_MOVES, which the next window
#: takes with the CONTEXT_MOVES before them: a corner's blend depends on the moves two away on
#: either side (``blends.carry_corners``), so the blends of the moves it yields are those of the
#: program built whole.
HELD_MOVES = 3
CONTEXT_MOVES = 2


class StretchKind(IntEnum):
    REST = 0  #: one move, rest to rest
    RUN = 1  #: blended run
    DWELL = 2  #: standing still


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
    more: bool = False  #: RUN: the next stretch continues this run (a piece of a long run)

    @property
    def first_line(self) -> int:
        return int(self.path.line[0]) if self.path is not None else self.line

    @property
    def last_line(self) -> int:
        return int(self.path.line[-1]) if self.path is not None else self.line


_BLENDS_EMPTY = np.zeros((0, 6, 5))


def _path_of(pr: Prims, idx: np.ndarray, blend_after: np.ndarray, blends: Blends | None,
             slowed: np.ndarray | None, bref: np.ndarray | None) -> Path:
    """A Path of moves idx (k,) of ``pr`` with the blends after each (``blend_after`` (k,) index
    into the blend arrays, or -1)."""
    k = idx.size
    has = blend_after >= 0
    nb = int(has.sum())
    total = k + nb
    pos_prim = np.arange(k) + np.concatenate([[0], np.cumsum(has)[:-1]])
    pos_blend = pos_prim[has] + 1
    kind = np.empty(total, np.int8)
    line = np.empty(total, np.int64)
    length = np.empty(total)
    s0 = np.zeros(total)
    ftip = np.empty(total)
    fang = np.empty(total)
    cut = np.empty(total, bool)
    slow = np.zeros(total, bool)
    ref = np.empty(total, np.int64)
    kind[pos_prim] = pr.kind[idx]
    line[pos_prim] = pr.line[idx]
    length[pos_prim] = pr.s1[idx] - pr.s0[idx]
    s0[pos_prim] = pr.s0[idx]
    ftip[pos_prim] = pr.feed_tip[idx]
    fang[pos_prim] = pr.feed_ang[idx]
    cut[pos_prim] = pr.cutting[idx]
    ref[pos_prim] = pr.ref[idx]
    if nb:
        b = blend_after[has]
        a_i = idx[has]
        n_i = a_i + 1  # (idx is contiguous; a piece's last blend leads into the held move)
        kind[pos_blend] = PrimKind.BLEND
        line[pos_blend] = pr.line[n_i]  # a blend belongs to the block it leads into
        length[pos_blend] = blends.d_in[b] + blends.d_out[b]
        ftip[pos_blend] = np.minimum(pr.feed_tip[a_i], pr.feed_tip[n_i])
        fang[pos_blend] = np.minimum(pr.feed_ang[a_i], pr.feed_ang[n_i])
        cut[pos_blend] = pr.cutting[a_i] & pr.cutting[n_i]
        slow[pos_blend] = slowed[b]
        ref[pos_blend] = bref[b]
    u0 = np.concatenate([[0.0], np.cumsum(length)])
    whole = Path(kind=kind, line=line, u0=u0, s0=s0, feed_tip_m_s=ftip, feed_ang_rad_s=fang, cutting=cut, slowed=slow,
                 ref=ref, lines_p=pr.lines_p, arcs=pr.arcs, blends=_BLENDS_EMPTY if blends is None else blends.coef,
                 blend_len=np.zeros(0) if blends is None else blends.d_in + blends.d_out, angle_scale_m=float(pr.tool[idx[0]]))
    return whole.take(0, total)  # with only the parameters of its own primitives


def _first_move(program, kind: np.ndarray, motion: np.ndarray) -> tuple[int, np.ndarray]:
    """The first program row left to plan, and the program's first pose: the end of its first
    move if that is straight (the approach brings the tool there), else the start."""
    if motion.size and kind[motion[0]] in (MoveKind.RAPID, MoveKind.LINE):
        return int(motion[0]) + 1, program.end[motion[0]].copy()
    return 0, np.asarray(program.start, float)


def _joinable(kind: np.ndarray, prow: np.ndarray, r1: int, blended: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """Whether each move (program rows ``prow``, up to row r1) joins the run of the move before:
    both blended, with no rapid, exact stop, dwell or tool change between."""
    joinable = np.zeros(prow.size, bool)
    if prow.size > 1:
        lo = int(prow[0])
        cum = np.concatenate([[0], np.cumsum(kind[lo:r1] == MoveKind.DWELL)])
        between = (cum[prow[1:] - lo] - cum[prow[:-1] + 1 - lo]) > 0
        joinable[1:] = blended[1:] & blended[:-1] & ~between & (tool[1:] == tool[:-1])
    return joinable


def inverse_time_feeds(starts: np.ndarray, ends: np.ndarray, duration_s: np.ndarray, kind: np.ndarray,
                       centre: np.ndarray, plane: np.ndarray, turns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The feeds of G93 moves (n,) that take ``duration_s`` [s] from ``starts`` to ``ends`` (n, 5):
    the tip's length over the time [m/s] (an arc's or a helix's length for G02/G03, about
    ``centre`` in ``plane``, ``turns`` whole turns) and the orientation's change
    ``|(dA, dB)|`` over the time [rad/s]; inf where the tip or the orientation does not move.
    A move at these feeds takes the time asked for, or longer where a limit binds.

    >>> tip, ang = inverse_time_feeds(np.array([[0, 0, 0, 0, 0.0]]), np.array([[0.010, 0, 0, 0.1, 0]]),
    ...                               np.array([10.0]), np.array([1]), np.full((1, 3), np.nan), np.array([17]),
    ...                               np.array([0]))
    >>> float(tip[0]), float(ang[0])  # 10 mm in 10 s; 0.1 rad in 10 s
    (0.001, 0.01)
    """
    tip = np.linalg.norm(ends[:, :3] - starts[:, :3], axis=1)
    arc = np.flatnonzero((kind == MoveKind.ARC_CW) | (kind == MoveKind.ARC_CCW))
    if arc.size:
        axes = np.array([PLANE_AXES[17], PLANE_AXES[18], PLANE_AXES[19]])[np.asarray(plane)[arc].astype(int) - 17]
        rows = np.arange(arc.size)
        s, e, c = starts[arc], ends[arc], centre[arc]
        p, q, nrm = axes[:, 0], axes[:, 1], axes[:, 2]
        a0 = np.arctan2(s[rows, q] - c[rows, q], s[rows, p] - c[rows, p])
        a1 = np.arctan2(e[rows, q] - c[rows, q], e[rows, p] - c[rows, p])
        sweep = np.mod(np.where(kind[arc] == MoveKind.ARC_CCW, a1 - a0, a0 - a1), 2 * math.pi)
        full = np.hypot(e[rows, p] - s[rows, p], e[rows, q] - s[rows, q]) < MIN_MOVE_M  # (as arc_sweep_rad)
        sweep = np.where(full | (sweep == 0), 2 * math.pi, sweep) + 2 * math.pi * (np.maximum(turns[arc], 1) - 1)
        r = 0.5 * (np.hypot(s[rows, p] - c[rows, p], s[rows, q] - c[rows, q])
                   + np.hypot(e[rows, p] - c[rows, p], e[rows, q] - c[rows, q]))
        tip[arc] = np.hypot(r * sweep, e[rows, nrm] - s[rows, nrm])
    ang = np.linalg.norm(ends[:, 3:] - starts[:, 3:], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ftip = np.where(tip > MIN_MOVE_M, tip / duration_s, np.inf)
        fang = np.where(ang > 0, ang / duration_s, np.inf)
    return ftip, fang


def great_circle_feeds(pr: Prims, duration_s: np.ndarray, translates: np.ndarray) -> np.ndarray:
    """The angular feeds (M,) [rad/s] of moves ``pr``, those of great-circle moves made a bound
    on the tool axis's rate on the sphere, ``|d theta / dt|`` (the planner bounds
    ``|(alpha dot, beta dot)|``, at least as large: :func:`~.moves.great_circle_feed_ratios`).

    ``duration_s`` (M,) the time a G93 move asks for (NaN: none), ``translates`` (M,) whether the
    tip moves. A move that only turns the tool at a feed F: ``F lo`` (the sphere's rate reaches F
    where the ratio is least, ``lo``, and stays below elsewhere). A G93 move that only turns the
    tool: the great circle's angle over the time, ``Theta / T lo`` (it takes T, or a little
    longer where the ratio exceeds lo); one that translates: ``Theta / T hi``, which never binds
    before the tip's feed (its duration is the tip's). Other moves keep their feeds.
    """
    theta, lo, hi = great_circle_feed_ratios(pr)
    fang = pr.feed_ang.copy()
    g = theta > 0
    timed = g & np.isfinite(duration_s)
    with np.errstate(divide="ignore"):
        fang[timed] = theta[timed] / duration_s[timed] * np.where(translates[timed], hi[timed], lo[timed])
    fed = g & ~timed & np.isfinite(fang)
    fang[fed] = fang[fed] * lo[fed]
    return fang


class PathBuilder:
    """Turns a read program into stretches (see module docstring)."""

    def __init__(self, *, accel_m_s2: float, tolerance_m: float, speed_scale: float, default_tool_length_m: float,
                 accel_prismatic_m_s2: float = math.inf, accel_wrist_rad_s2: float = math.inf,
                 jerk_m_s3: float = math.inf, jerk_prismatic_m_s3: float = math.inf,
                 jerk_wrist_rad_s3: float = math.inf, engine: str = "auto"):
        self.accel = accel_m_s2
        self.engine = engine  #: what sizes the blends (``path.ENGINES``): how, never what
        self.jerk_tip, self.jerk_prismatic, self.jerk_wrist = jerk_m_s3, jerk_prismatic_m_s3, jerk_wrist_rad_s3
        self.accel_prismatic = accel_prismatic_m_s2
        self.accel_wrist = accel_wrist_rad_s2
        self.tolerance = tolerance_m
        self.scale = speed_scale
        self.tool = default_tool_length_m

    def stretches(self, program, *, home_pose, approach: bool = True) -> list[Stretch]:
        """All stretches of a program, each blended run whole (see :meth:`iter_stretches`)."""
        return list(self.iter_stretches(program, home_pose=home_pose, approach=approach))

    def iter_stretches(self, program, *, home_pose, approach: bool = True, window_rows: int | None = None):
        """The stretches of a program, one after the other, with the approach from and the
        return to ``home_pose``.

        The program's first pose is the end of its first straight move: the approach brings the
        tool there from home, so that move has nothing left to do (with ``approach=False`` the
        tool is taken to be there already). The approach follows that move's own mode: a rapid
        for a G00; for a G01 a rest-to-rest feed move at its programmed feed, cutting, with its
        line (a feed move into material never runs at rapid speed). Otherwise (a first arc) it
        is a rapid to the program's start, line 0, as is the return.

        With ``window_rows``, the program is built that many rows at a time (bounded memory on
        long programs): a blended run longer than a window comes as several pieces, each but
        the last with ``more`` set; the geometry is the same as built whole (a corner's blend
        depends on the moves two away on either side: the last :data:`HELD_MOVES` moves of a
        window wait for the next one, which takes them with the :data:`CONTEXT_MOVES` before).
        """
        n = len(program)
        kind = np.asarray(program.kind)
        motion = np.flatnonzero(kind != MoveKind.DWELL)
        first, first_pose = _first_move(program, kind, motion)
        home = np.asarray(home_pose, float)
        for d in np.flatnonzero(kind[:first] == MoveKind.DWELL):
            yield self._dwell(program, int(d), np.asarray(program.start, float))
        if approach:
            yield from self._approach(program, home, first_pose, motion, first)
        window = max(int(window_rows or (n - first)), 1)
        carry: tuple[Prims, np.ndarray, int] | None = None  # the moves held from the window before
        dwells: deque[int] = deque()
        pose_before = first_pose
        for r0 in range(first, n, window):
            r1 = min(n, r0 + window)
            hold = r1 < n  # keep the last moves for the next window's corners
            rows = np.arange(r0, r1)
            dwells.extend(rows[kind[rows] == MoveKind.DWELL].tolist())
            pr, prow = self._moves(program, rows[kind[rows] != MoveKind.DWELL])
            done = 0  # the moves at the window's start already yielded (the context of the next ones)
            if carry is not None:
                pr, prow, done = carry[0].then(pr), np.concatenate([carry[1], prow]), carry[2]
            if prow.size == 0:
                continue
            M = prow.size
            end = max(done, M - HELD_MOVES) if hold else M
            pose_before = yield from self._window_stretches(program, pr, prow, r1, done, end, dwells, pose_before)
            if hold:
                k0 = max(end - CONTEXT_MOVES, 0)
                carry = (pr.take(k0, M), prow[k0:].copy(), end - k0)
            else:
                carry = None
        for r in dwells:
            yield self._dwell(program, r, pose_before)
        if approach:
            last = program.end[motion[-1]] if motion.size else first_pose
            yield from self._rest(last, home, tool=self._tool_of_row(program, n - 1))

    def _tools(self, program, rows):
        """Tool length of each program row [m] (the default where the program sets none)."""
        t = program.tool_length_m[rows]
        return np.where(np.isnan(t), self.tool, t)

    def _tool_of_row(self, program, row: int) -> float:
        return float(self._tools(program, row)) if len(program) else self.tool

    def _moves(self, program, mrows: np.ndarray) -> tuple[Prims, np.ndarray]:
        """The moves of program rows ``mrows`` (no dwells), and the program row of each (moves of
        no length are dropped)."""
        mk = np.asarray(program.kind)[mrows]
        is_arc = (mk == MoveKind.ARC_CW) | (mk == MoveKind.ARC_CCW)
        st0 = program.end[np.maximum(mrows - 1, 0)].copy()  # a row starts where the one before ends
        st0[mrows == 0] = program.start
        en0 = program.end[mrows]
        feed = program.feed_m_s[mrows]
        rapid = mk == MoveKind.RAPID
        translates = is_arc | (np.linalg.norm(en0[:, :3] - st0[:, :3], axis=1) > MIN_MOVE_M)
        ftip = np.where(rapid, np.inf, np.where(translates, feed, np.inf))
        fang = np.where(rapid, np.inf, np.where(translates, np.inf, feed))
        inverse = program.inverse_time_s[mrows]
        timed = np.isfinite(inverse) & ~rapid
        if timed.any():
            ftip, fang = ftip.copy(), fang.copy()
            ftip[timed], fang[timed] = inverse_time_feeds(st0[timed], en0[timed], inverse[timed], mk[timed],
                                                          program.centre[mrows][timed], program.plane[mrows][timed],
                                                          program.turns[mrows][timed])
        great = np.asarray(program.great_circle)[mrows]
        pr = build_prims(st0, en0, line=program.line[mrows], kind_is_arc=is_arc, clockwise=mk == MoveKind.ARC_CW,
                         centre=program.centre[mrows], plane=program.plane[mrows], turns=program.turns[mrows],
                         feed_tip=ftip, feed_ang=fang, cutting=~rapid, tool=self._tools(program, mrows),
                         great_circle=great)
        if great.any():
            pr.feed_ang = great_circle_feeds(pr, np.where(timed, inverse, np.nan)[pr.row], translates[pr.row])
        return pr, mrows[pr.row]

    def great_circle_extremes(self, program, rows: np.ndarray | None = None):
        """Where beta is extreme between the end poses of the program's great-circle moves (rows
        ``rows``, default all): the poses (k, 5) [m, rad] there, the G-code line (k,) and the
        tool length (k,) [m] of each. With the programmed end poses, what a run checks before
        planning: a move whose ends are within the wrist's range but whose great circle leaves
        it is infeasible with its line (:func:`~.moves.great_circle_extremes`: alpha is monotonic
        along a great circle, so beta's extremes are the only points to check)."""
        kind = np.asarray(program.kind)
        rows = np.arange(len(program)) if rows is None else np.asarray(rows, np.int64)
        rows = rows[np.asarray(program.great_circle)[rows] & (kind[rows] != MoveKind.DWELL)]
        if rows.size == 0:
            return np.zeros((0, 5)), np.zeros(0, np.int64), np.zeros(0)
        pr, _ = self._moves(program, rows)
        idx, s = great_circle_extremes(pr)
        return pr.evaluate(idx, s)[0], pr.line[idx], pr.tool[idx]

    def _window_stretches(self, program, pr: Prims, prow: np.ndarray, r1: int, done: int, end: int, dwells: deque,
                          pose_before: np.ndarray):
        """Yield the stretches of a window's moves ``pr`` (program rows ``prow``, up to row r1)
        from move ``done`` to move ``end`` (excluded; the moves before ``done`` were yielded by the
        window before, those from ``end`` on are left for the next one), with the dwells before
        each. Returns the pose after the last stretch yielded."""
        kind = np.asarray(program.kind)
        M = prow.size
        blended = (kind[prow] != MoveKind.RAPID) & ~np.asarray(program.exact_stop)[prow]
        joinable = _joinable(kind, prow, r1, blended, pr.tool)
        tol = program.tolerance_m[prow]
        tol = np.where(np.isnan(tol), self.tolerance, tol)
        blends, slowed, bref, blend_after, split = self._blend(pr, joinable, tol)
        bounds = np.concatenate([np.flatnonzero(~joinable | split), [M]])
        bounds[0] = 0
        for a0, b0 in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
            a, b = max(a0, done), min(b0, end)
            if b <= a:
                continue
            more = b0 > end  # the run goes on past this window's last move
            while dwells and dwells[0] < prow[a]:
                yield self._dwell(program, dwells.popleft(), pose_before)
            after = blend_after[a:b].copy()
            if not more:
                after[-1] = -1
            path = _path_of(pr, np.arange(a, b), after, blends, slowed, bref)
            if b - a == 1 and not blended[a] and not more:
                yield Stretch(StretchKind.REST, path, float(pr.tool[a]), rapid=bool(kind[prow[a]] == MoveKind.RAPID))
            else:
                yield Stretch(StretchKind.RUN if blended[a] else StretchKind.REST, path, float(pr.tool[a]), more=more)
            pose_before = program.end[prow[b - 1]]
        return pose_before

    def _blend(self, pr: Prims, joinable: np.ndarray, tol: np.ndarray):
        """Blends at every corner between joinable moves; reversals split the run instead."""
        M = pr.kind.shape[0]
        split = np.zeros(M, bool)
        blend_after = np.full(M, -1, np.int64)
        c = np.flatnonzero(joinable[1:])  # corner between move c and c + 1
        if c.size == 0:
            return None, None, None, blend_after, split
        x_out, t_out, _ = pr.evaluate(c, pr.length[c])
        _, t_in, _ = pr.evaluate(c + 1, np.zeros(c.size))
        cosang = (t_out * t_in).sum(axis=1) / (np.linalg.norm(t_out, axis=1) * np.linalg.norm(t_in, axis=1))
        ang = np.arccos(np.clip(cosang, -1.0, 1.0))
        rev = ang > REVERSAL_ANGLE_RAD
        split[c[rev] + 1] = True
        keep = (~rev) & (ang > TANGENT_ANGLE_RAD)
        c = c[keep]
        if c.size == 0:
            return None, None, None, blend_after, split
        d_max = 0.5 * np.minimum(pr.length[c], pr.length[c + 1])
        v = np.minimum(pr.feed_tip[c], pr.feed_tip[c + 1]) * self.scale
        v = np.where(np.isfinite(v), v, 0.0)
        corner = x_out[keep]
        # The tool's orientation and the wrist centre turn at the corner too: reach far enough
        # that their rates change within the wrist's and the sliders' acceleration (a quintic
        # blend changes a rate dX' over 2 d with a peak acceleration 15/8 dX' v^2 / (2 d)).
        ta, tb = t_out[keep], t_in[keep]
        tool = pr.tool[c]
        sa, ca, sb, cb = (f(corner[:, k]) for k, f in ((3, np.sin), (3, np.cos), (4, np.sin), (4, np.cos)))
        z = np.zeros_like(sa)
        d_a = np.stack([z, -ca * cb, -sa * cb], axis=1)
        d_b = np.stack([cb, sa * sb, -ca * sb], axis=1)
        dth = tb[:, 3:] - ta[:, 3:]
        dc = (tb[:, :3] - ta[:, :3]) + tool[:, None] * (d_a * dth[:, :1] + d_b * dth[:, 1:])
        v_u = v / np.maximum(np.linalg.norm(ta[:, :3], axis=1), 1e-9)
        dc_m, dth_rad = np.linalg.norm(dc, axis=1), np.abs(dth).max(axis=1)
        d_joint = 15.0 / 16.0 * v_u**2 * np.maximum(dc_m / self.accel_prismatic, dth_rad / self.accel_wrist)
        if math.isfinite(self.jerk_tip) or math.isfinite(self.jerk_prismatic) or math.isfinite(self.jerk_wrist):
            # and so that they do within the jerk limits at the feed: along a quintic blend the
            # jerk at constant speed peaks at (10 / sqrt 3) dX' v^3 / (2 d)^2
            d_jerk = np.sqrt(10.0 / math.sqrt(3.0) / 4.0 * v_u**3 * np.maximum.reduce([
                np.linalg.norm(tb[:, :3] - ta[:, :3], axis=1) / self.jerk_tip,
                dc_m / self.jerk_prismatic, dth_rad / self.jerk_wrist]))
            d_joint = np.maximum(d_joint, d_jerk)
        sym = size_corners(pr, c, corner[:, :3], v, self.accel, tol[c + 1], d_max, d_joint, engine=self.engine)
        res = carry_corners(pr, c, sym, corner[:, :3], v, self.accel, tol[c + 1], d_max, d_joint, engine=self.engine)
        slowed = res.curvature * v**2 > self.accel * (1.0 + 1e-6)
        pr.s1[c] = pr.length[c] - res.d_in
        pr.s0[c + 1] = res.d_out
        blend_after[c] = np.arange(c.size)
        return res, slowed, np.arange(c.size), blend_after, split

    def _approach(self, program, home: np.ndarray, first_pose: np.ndarray, motion: np.ndarray, first: int):
        """The move from home to the program's first pose, in the mode of its first motion block:
        a G01 is a feed move at its feed with its line, anything else a rapid (line 0); the tool
        axis turns as that block's does (on a great circle where the program gives axes)."""
        great = bool(first > 0 and np.asarray(program.great_circle)[motion[0]])
        if first > 0 and np.asarray(program.kind)[motion[0]] == MoveKind.LINE:
            row = int(motion[0])
            feed = float(program.feed_m_s[row])
            translates = np.linalg.norm(first_pose[:3] - home[:3]) > MIN_MOVE_M
            feed_tip, feed_ang = (feed, np.inf) if translates else (np.inf, feed)
            inverse = float(program.inverse_time_s[row])
            if math.isfinite(inverse):  # G93: the move from home takes the time its block asks for
                tip, ang = inverse_time_feeds(home[None], first_pose[None], np.array([inverse]),
                                              np.array([MoveKind.LINE]), np.full((1, 3), np.nan), np.array([17]),
                                              np.array([0]))
                feed_tip, feed_ang = float(tip[0]), float(ang[0])
            yield from self._rest(home, first_pose, tool=self._tool_of_row(program, row),
                                  line=int(program.line[row]), feed_tip=feed_tip, feed_ang=feed_ang, great=great,
                                  duration_s=inverse)
        else:
            yield from self._rest(home, first_pose, tool=self._tool_of_row(program, 0), great=great)

    def _rest(self, p0, p1, *, tool: float, line: int = 0, feed_tip: float = np.inf, feed_ang: float = np.inf,
              great: bool = False, duration_s: float = math.nan):
        """A straight rest-to-rest move from p0 to p1: a rapid (line 0) unless given a feed; with
        ``great``, the tool axis on the great circle (a G93 move: ``duration_s``)."""
        p0, p1 = np.asarray(p0, float)[None], np.asarray(p1, float)[None]
        rapid = not (np.isfinite(feed_tip) or np.isfinite(feed_ang))
        pr = build_prims(p0, p1, line=[line], kind_is_arc=[False], clockwise=[False], centre=np.full((1, 3), np.nan),
                         plane=[17], turns=[0], feed_tip=[feed_tip], feed_ang=[feed_ang], cutting=[not rapid],
                         tool=np.array([tool]), great_circle=[great])
        if great and pr.kind.size:
            translates = np.linalg.norm(p1[:, :3] - p0[:, :3], axis=1) > MIN_MOVE_M
            pr.feed_ang = great_circle_feeds(pr, np.array([np.nan if rapid else duration_s]), translates)
        if pr.kind.size:
            yield Stretch(StretchKind.REST, _path_of(pr, np.array([0]), np.array([-1]), None, None, None), tool,
                          rapid=rapid)

    def _dwell(self, program, k: int, pose) -> Stretch:
        return Stretch(StretchKind.DWELL, None, self._tool_of_row(program, k), pose=np.asarray(pose, float).copy(),
                       dwell_s=float(program.dwell_s[k]), line=int(program.line[k]))
