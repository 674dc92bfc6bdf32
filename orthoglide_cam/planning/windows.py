"""Long blended runs planned as they arrive in pieces: :class:`RunPlanner` (the optimal planner,
window by window, memory bounded by the window) and :class:`WholeRunPlanner` (the paper's, which
joins the pieces and plans the run whole). See ``docs/planning.md``, "Long runs, window by window".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import Kinematics, UnreachableError
from ..limits import Limits
from ..path import Path, Stretch, StretchKind
from .checks import KEEP_SAMPLES, SampleCheck, check_samples
from .grid import (MAX_GRID_INTERVALS, GridProblem, build_problem, concat_problems, make_grid, refine_problem,
                   slice_problem)
from .jerk import jerk_bounds
from .laws import FilteredLaw, GridLaw, PlannedStretch, PlanningError, filter_time, guard_duration
from .planner import PLAN_MARGIN, REPAIR_ROUNDS, join_paths, plan_within_reach, repair_factors, stop_after
from .topp import Passes, head_passes, topp

__all__ = ["RunPlanner", "WholeRunPlanner", "MAX_WINDOW_PIECES", "UNIFORM_ROUNDS", "WIDEN_ROUNDS", "SEGMENT_ROUNDS"]

#: A window that has not committed anything after this many pieces (or that has grown to this many
#: times the largest piece) commits its first half anyway (still safe, see :class:`RunPlanner`; only
#: a run whose stopping distance is longer than that many pieces gets there).
MAX_WINDOW_PIECES = 4
#: Rounds of uniform tightening of a committed segment after the local repairs, if samples remain
#: over a limit (a window cannot be time-scaled alone: this is its last guarantee).
UNIFORM_ROUNDS = 12
#: Between the local repairs and the uniform tightening, rounds that tighten the segment by its
#: worst excess around its samples over a limit only, over WIDEN_S x 2^k seconds of its base law
#: on either side (and the filter's width before), k = 0, 1, ...: the last few samples that the
#: local repairs leave a little over a limit (their time shifts land a new sample on it) need a
#: wider repair, rarely the whole segment (tens of seconds of a dense program slowed for a sample
#: 1 % over its jerk limit).
WIDEN_ROUNDS = 6
WIDEN_S = 0.1
#: A sample over a limit within 1.5 periods of one over a limit in each of the last STUCK_CHECKS
#: checks of the segment is stuck: the local repair keeps moving its share about 1 instead of
#: lowering it (LHchips4: one jerk sample at a valley of the speed through 25 stopped checks,
#: 1.004 -> 1.019 -> 1.0009, docs/planning.md); it takes the first widening round's repair at once.
STUCK_CHECKS = 3
#: All the rounds of repairs of a committed segment.
SEGMENT_ROUNDS = REPAIR_ROUNDS + WIDEN_ROUNDS + UNIFORM_ROUNDS


@dataclass
class _Segment:
    """A committed part of a run: its law on its own grid problem, from a fixed start speed."""

    stretch: Stretch
    prob: GridProblem  #: its own intervals (sliced out of its window)
    scale: np.ndarray  #: the repairs' factors on its intervals
    x_start: float
    t0: float
    ps: PlannedStretch
    own: Path | None = None  #: its own primitives (its stretch's path also holds those the filter reaches back to)
    passes: Passes | None = None  #: its last passes, when planned again (see topp's state)
    chk: SampleCheck | None = None  #: the check of its law (the check of the law planned again takes it over)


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

    def __init__(self, *, lim: Limits, rate_hz: float, leg_length_m: float, tool_length_m: float, t0: float,
                 engine: str = "auto", max_grid_intervals: int = MAX_GRID_INTERVALS):
        self.lim, self.rate = lim, rate_hz
        self.history: list[tuple[FilteredLaw, Path]] = []  #: the run's filtered segments so far, and their paths
        self.engine, self.max_grid_intervals = engine, max_grid_intervals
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
        if self.pending is None:
            return 0.0
        law = self.pending.ps.law
        return float((law.base if isinstance(law, FilteredLaw) else law).x[-1])

    def push(self, stretch: Stretch) -> list[PlannedStretch]:
        """Add the next piece of the run; returns the segments settled, in order (after the last
        piece: all that is left)."""
        last = not stretch.more
        piece = stretch.path.shifted(self.path.u_end if self.path is not None else 0.0)
        grid = make_grid(piece, max_intervals=self.max_grid_intervals)
        try:
            new = build_problem(piece, grid, self.kin if self.joints else None, self.lim, PLAN_MARGIN,
                                engine=self.engine)
        except UnreachableError:  # out of the legs' reach: infeasible, planned on Cartesian limits
            self.joints = False
            new = build_problem(piece, grid, None, self.lim, PLAN_MARGIN, engine=self.engine)
        n_old = 0 if self.prob is None else self.prob.du.size
        prob = new if self.prob is None else concat_problems(self.prob, new)
        path = piece if self.path is None else Path.concat(self.path, piece)
        first = n_old + 1 if n_old else 0  # the new piece's nodes (the join's bound is the old part's)
        rates = jerk_bounds(prob, path, self.kin if self.joints else None, self.lim, first=first)
        self.pieces += 1
        self.largest_piece = max(self.largest_piece, len(piece))
        state = Passes()  # (kept for the repairs' passes: see topp)
        x, same = self._passes(prob, last, state=state)
        finer = refine_problem(prob, x, path, self.kin if self.joints else None, self.lim, PLAN_MARGIN,
                               first_interval=n_old, engine=self.engine)
        if finer is not None:  # (its node bounds are made again: the old part's are as they were)
            finer.xmax[:first] = prob.xmax[:first]
            jerk_bounds(finer, path, self.kin if self.joints else None, self.lim, first=first, known=rates)
            prob = finer
            state = Passes()
            x, same = self._passes(prob, last, state=state)
        nodes = np.searchsorted(prob.u, path.u0)  # primitive boundaries are grid nodes
        if last:
            c = len(path)
        else:
            ok = np.flatnonzero(nodes[1:-1] < same) + 1
            c = int(ok[-1]) if ok.size else 0
            forced = self.pieces >= MAX_WINDOW_PIECES or len(path) > MAX_WINDOW_PIECES * self.largest_piece
            if forced:
                self.forced += c < len(path) // 2
                c = max(c, len(path) // 2, 1)  # forced: the window must not grow further
            c = self._long_enough(prob, x, nodes, c, forced)
            if c == 0:
                self.path, self.prob = path, prob
                return []
        self.pieces = 0
        return self._commit(path, prob, x, c, int(nodes[c]), last, state)

    def _long_enough(self, prob: GridProblem, x: np.ndarray, nodes: np.ndarray, c: int, forced: bool) -> int:
        """With the jerk limited, a segment lasts at least twice the filter's width, so that what
        the filter averages across a join is in the held segment (which can be planned again) and
        never further back: a shorter one waits for more pieces, or, forced, takes more primitives
        (never the whole window: it ends at rest)."""
        tf = filter_time(self.lim)
        if tf <= 0.0 or c == 0:
            return c
        t_nodes = GridLaw(prob.u, x).t
        if t_nodes[nodes[c]] >= 2.0 * tf:
            return c
        if not forced:
            return 0
        enough = np.flatnonzero(t_nodes[nodes[1:-1]] >= 2.0 * tf)
        return int(enough[0]) + 1 if enough.size else max(len(nodes) - 2, c)

    def _history(self, pending: bool = True) -> list[tuple[FilteredLaw, Path]]:
        """The run's filtered segments before the next one (with the held one, ``pending``)."""
        h = list(self.history)
        if pending and self.pending is not None and isinstance(self.pending.ps.law, FilteredLaw):
            h.append((self.pending.ps.law, self.pending.own))
        return h

    def _law(self, base: GridLaw, last: bool, pending: bool = True):
        """A segment's law: its grid law, filtered across the joins when the jerk is limited."""
        tf = filter_time(self.lim)
        if tf <= 0.0:
            return base
        return FilteredLaw(base, tf, history=[law for law, _ in self._history(pending)], tail=last)

    def _segment_stretch(self, own: Path, last: bool, pending: bool = True) -> Stretch:
        """The stretch of a segment of primitives ``own``: with the jerk limited, its path also
        holds the primitives of the segments before it that its filter reaches back to."""
        tf = filter_time(self.lim)
        history = self._history(pending) if tf > 0.0 else []
        reach = _reach(history, tf)
        paths = [p for _, p in history[len(history) - reach:]]
        whole = Path.concat(*paths, own) if paths else own
        return Stretch(StretchKind.RUN, whole, self.tool_length_m, more=not last)

    def _keep(self, seg: "_Segment") -> None:
        """Keep a settled segment in the history, as far back as a filter reaches."""
        if isinstance(seg.ps.law, FilteredLaw):
            self.history.append((seg.ps.law, seg.own))
            n = _reach(self.history, filter_time(self.lim)) + 1
            self.history = self.history[-n:]

    def _passes(self, prob: GridProblem, last: bool, x_start: float | None = None, scale=None,
                state: Passes | None = None):
        x_start = self.x_start if x_start is None else x_start
        if last:
            x = topp(prob, x_start, 0.0, scale=scale, engine=self.engine, state=state)
            return x, x.size
        return topp(prob, x_start, scale=scale, engine=self.engine, window=True, state=state)

    def _check(self, ps: PlannedStretch, t0: float, previous: SampleCheck | None = None,
               stop: float | None = None) -> SampleCheck:
        """Every sample of a segment's law from global time t0; ``previous``: the check of the law
        it repairs (whose first samples, where the repair changed nothing, it takes over);
        ``stop``: its ``stop_after`` (:func:`~.checks.check_samples`)."""
        try:  # (a segment is held while the next is planned: two keep theirs, so each half as many)
            return check_samples(ps, t0, self.rate, self.kin, self.lim, self.joints, keep_max=KEEP_SAMPLES // 2,
                                 previous=previous, stop_after=stop)
        except UnreachableError:  # samples out of the legs' reach: infeasible, checked on the rest
            self.joints = False
            return check_samples(ps, t0, self.rate, self.kin, self.lim, False)

    def _commit(self, path: Path, prob: GridProblem, x: np.ndarray, c: int, jc: int,
                last: bool, state: Passes | None = None) -> list[PlannedStretch]:
        """Settle the window's law x up to node jc (primitive c); returns the segments released
        (``state``: the passes that made x, for the repairs' to start from)."""
        own = path.take(0, c)
        seg = self._segment_stretch(own, last)
        scale = np.ones(prob.du.size)
        rounds = partial = 0
        chk = base = None
        seen: list = []  # (the samples over a limit of each check so far: see _stuck)
        while True:
            base = GridLaw(prob.u[:jc + 1], x[:jc + 1]) if base is None else base.with_speeds(prob.u[:jc + 1], x[:jc + 1])
            law = self._law(base, last)
            guard_duration(seg, law.duration)
            ps = PlannedStretch(seg, law, law.duration, repairs=rounds + partial)
            chk = self._check(ps, self.t0, chk, None if chk is None else stop_after(rounds, partial))
            if chk.bad_t.size == 0 or rounds >= SEGMENT_ROUNDS:
                break
            scale[:jc] *= _tightening(law, prob.u[:jc + 1], chk, rounds, _stuck(seen, chk, self.rate))
            rounds, partial = (rounds + 1, partial) if chk.complete else (rounds, partial + 1)
            self._ease_pending_end(law, chk)
            x = self._passes(prob, last, scale=scale, state=state)[0]
            if x[0] < self.x_start * (1.0 - 1e-12):
                # the repair needs a lower speed at the join: end the held segment there
                k0 = (float(state.K0[0]) if state is not None and state.prob is prob  # (x from the fastest start)
                      else float(self._passes(prob, last, x_start=math.inf, scale=scale)[0][0]))
                self._end_pending_below(k0)
                x = self._passes(prob, last, scale=scale, state=state)[0]
        ps.samples = chk.blocks()
        released = [] if self.pending is None else [self.pending.ps]
        if self.pending is not None:
            self._keep(self.pending)
        self.pending = _Segment(seg, slice_problem(prob, 0, jc), scale[:jc].copy(), self.x_start, self.t0, ps, own,
                                chk=chk)
        self.t0 += ps.duration
        if last:
            released.append(ps)
            self.pending = None
            self.path = self.prob = None
            self.history = []
        else:
            self.path = path.take(c, len(path))
            self.prob = slice_problem(prob, jc)
            if state is not None and state.prob is prob:  # (planned again, it is updated from these)
                self.pending.passes = head_passes(state, self.pending.prob, self.pending.x_start, self.pending.scale)
        return released

    def _ease_pending_end(self, law, chk: SampleCheck) -> None:
        """Samples over a limit within the filter's width after the join also average the held
        segment's end: tighten its last intervals (those of its last tf) and plan it again, to
        end at the speed of the join or below."""
        seg = self.pending
        early = chk.bad_t < getattr(law, "tf", 0.0)
        if seg is None or not early.any() or not isinstance(seg.ps.law, FilteredLaw):
            return
        base = seg.ps.law.base
        u_from = base.sample(np.array([max(base.duration - law.tf, 0.0)]))[0][0]
        iv = np.arange(np.searchsorted(seg.prob.u, u_from, side="right") - 1, seg.prob.du.size)
        seg.scale[iv[iv >= 0]] *= 0.999 / float(chk.bad_worst[early].max())
        self._end_pending_below(self.x_start)

    def _end_pending_below(self, x_end: float) -> None:
        """Plan the held segment again to end at x_end or below (its start speed fixed), checked
        and repaired; the window then starts where it now ends."""
        seg = self.pending
        if seg is None:
            raise PlanningError("the planner could not slow this run enough at its start",
                                line=int(self.path.line[0]) if self.path is not None else None)
        rounds = partial = 0
        # the check of its law so far: the new law's first samples, before its end changes, are its
        chk, base = seg.chk, (seg.ps.law.base if isinstance(seg.ps.law, FilteredLaw) else None)
        if seg.passes is None:
            seg.passes = Passes()
        state = seg.passes
        while True:
            x = topp(seg.prob, seg.x_start, x_end, scale=seg.scale, engine=self.engine, state=state)
            if x[0] < seg.x_start * (1.0 - 1e-12):
                raise PlanningError("the planner could not slow this run enough where one planning window joins "
                                    "the next", line=int(seg.stretch.path.line[-1]))
            base = GridLaw(seg.prob.u, x) if base is None else base.with_speeds(seg.prob.u, x)
            law = self._law(base, False, pending=False)
            guard_duration(seg.stretch, law.duration)
            ps = PlannedStretch(seg.stretch, law, law.duration, repairs=seg.ps.repairs + rounds + partial)
            chk = self._check(ps, seg.t0, chk, None if chk is None else stop_after(rounds, partial))
            if chk.bad_t.size == 0 or rounds >= SEGMENT_ROUNDS:
                break
            seg.scale = seg.scale * _tightening(law, seg.prob.u, chk, rounds)
            rounds, partial = (rounds + 1, partial) if chk.complete else (rounds, partial + 1)
        ps.samples = chk.blocks()
        seg.ps, seg.chk = ps, chk
        self.t0 = seg.t0 + ps.duration


def _reach(history: list, tf: float) -> int:
    """How many of the last segments of ``history`` a filter of width tf reaches back over."""
    total, n = 0.0, 0
    for law, _ in reversed(history):
        if total >= tf:
            break
        total += law.base.duration
        n += 1
    return n


def _stuck(seen: list, chk: SampleCheck, rate_hz: float) -> np.ndarray | None:
    """Which samples over a limit of a segment's check ``chk`` are stuck: within 1.5 periods of
    one over a limit in each of the last :data:`STUCK_CHECKS` checks before it (``seen``: each
    check's ``bad_t`` so far, to which ``chk``'s is added); None if none is."""
    seen.append(chk.bad_t)
    if len(seen) <= STUCK_CHECKS or chk.bad_t.size == 0:
        return None
    near = np.ones(chk.bad_t.size, bool)
    for old in seen[-STUCK_CHECKS - 1:-1]:
        if old.size == 0:
            return None
        j = np.searchsorted(old, chk.bad_t)  # (old's samples on either side of each)
        after, before = old[np.minimum(j, old.size - 1)], old[np.maximum(j - 1, 0)]
        gap = np.minimum(np.abs(after - chk.bad_t), np.abs(before - chk.bad_t))
        near &= gap < 1.5 / rate_hz
    return near if near.any() else None


def _tightening(law: GridLaw, u: np.ndarray, chk: SampleCheck, rounds: int,
                stuck: np.ndarray | None = None) -> np.ndarray:
    """Factors on a segment's intervals: the local repair for REPAIR_ROUNDS rounds, then the
    segment tightened by its worst excess around its samples over a limit, wider each round
    (WIDEN_ROUNDS), then the whole segment (what a part of a run has instead of time scaling).
    During the local repairs, the samples ``stuck`` (:func:`_stuck`) are also given the first
    widening round's (their worst excess over WIDEN_S around them)."""
    if rounds < REPAIR_ROUNDS:
        f = repair_factors(law, u, chk)
        if stuck is not None:
            sub = SampleCheck({}, chk.bad_t[stuck], chk.bad_worst[stuck])
            f = np.minimum(f, _tightening(law, u, sub, REPAIR_ROUNDS))
        return f
    factor = 0.999 / float(chk.bad_worst.max())
    if rounds >= REPAIR_ROUNDS + WIDEN_ROUNDS:
        return np.full(u.size - 1, factor)
    reach = WIDEN_S * 2.0 ** (rounds - REPAIR_ROUNDS)
    tf = getattr(law, "tf", 0.0)
    base = law.base if isinstance(law, FilteredLaw) else law
    t = chk.bad_t
    ends = np.concatenate([np.maximum(t - tf - reach, 0.0), np.minimum(t + reach, base.duration)])
    at = np.clip(np.searchsorted(u, base.sample_u(ends), side="right") - 1, 0, u.size - 2)
    marks = np.zeros(u.size, np.int64)  # (each bad sample's intervals, from lo to hi, by differences)
    np.add.at(marks, at[:t.size], 1)
    np.add.at(marks, np.maximum(at[t.size:], at[:t.size]) + 1, -1)
    return np.where(np.cumsum(marks[:-1]) > 0, factor, 1.0)


class WholeRunPlanner:
    """The pieces of a long run joined and planned whole: the paper's planner, whose time scaling
    needs the worst sample of the whole run before any of it is written (so its memory grows with
    the run, where the optimal planner's does not). The same interface as :class:`RunPlanner`."""

    def __init__(self, *, lim: Limits, rate_hz: float, leg_length_m: float, tool_length_m: float, t0: float,
                 engine: str = "auto", max_grid_intervals: int = MAX_GRID_INTERVALS, planner: str = "paper"):
        self.plan_args = dict(planner=planner, lim=lim, rate_hz=rate_hz, t0=t0, leg_length_m=leg_length_m,
                              engine=engine, max_grid_intervals=max_grid_intervals)
        self.tool_length_m = tool_length_m
        self.pieces: list[Stretch] = []

    def push(self, stretch: Stretch) -> list[PlannedStretch]:
        """Add the next piece of the run; after the last, returns the run planned whole."""
        self.pieces.append(stretch)
        if stretch.more:
            return []
        whole = Stretch(StretchKind.RUN, join_paths(self.pieces)[0], self.tool_length_m)
        return [plan_within_reach(whole, **self.plan_args)]
