"""The main job, end to end: program -> stretches -> time laws -> samples -> checks -> table.

A :class:`Pipeline` plans the stretches of a read program one after the other (each starts at
rest where the previous one ended), samples each at the controller's instants, projects the
samples through the inverse models, checks every sample, and hands the table to a sink in chunks
(:class:`~orthoglide_cam.table.Table`), so memory stays bounded however long the program runs.
:meth:`Pipeline.run` returns a :class:`Result` with the typed :class:`~.summary.Summary`.

A program without motion (no move, no dwell) is an error ("no motion in the program"). With
``max_rows``, a run refuses a table longer than that: at once when :func:`min_duration_s`, a
lower bound on the program's time, already says so, and otherwise as soon as the samples pass it
(no sink ever receives a row beyond it).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError
from ..gcode import PLANE_AXES, MoveKind, Program, arc_sweep_rad
from ..gcode.stream import ProgramStream, ReadWhole, program_blocks
from ..kinematics import Kinematics, UnreachableError
from ..limits import Limits
from ..machine import Machine, machine_to_dict
from ..path import PathBuilder, PrimKind, Stretch
from ..planning.grid import MAX_GRID_INTERVALS, rowmin
from ..planning import (PlannedStretch, PlanningError, RunPlanner, WholeRunPlanner, groupable, joins_group,
                        plan_rests, plan_within_reach, sample_index, sample_stretch)
from ..planning.checks import checked_blocks
from ..table import Table, add_jerk
from .checks import JointState, SampleChecks, Samples, table_rows
from .settings import Settings
from .summary import Corner, Summary, plan_warnings

__all__ = ["Pipeline", "Result", "run", "build_stretches", "min_duration_s", "WINDOW_ROWS", "CHUNK_SAMPLES"]

#: The program is built and planned this many rows at a time (a blended run longer than that is
#: planned window by window: see ``planning.RunPlanner``), which bounds memory on long programs.
WINDOW_ROWS = 2048
#: Rows per chunk handed to the sink at most (a checked block's, of up to 65,536 samples, made this
#: many at a time: 2 MB chunks a writer's threads free as fast as they come, not 16 MB ones).
CHUNK_SAMPLES = 8192
#: At most this many corners' positions are kept for the figures.
MAX_CORNERS = 5000

#: A sink takes the table chunk by chunk.
Sink = Callable[[Table], None]

#: :func:`min_duration_s` lets every move run this much faster than its feed (or the machine's
#: speed limit) allows, and be this many path tolerances shorter at each end (a corner blend cuts
#: less than 2.7 tolerances from each of its moves: docs/planning.md), so it never says more than
#: the planner will plan.
_SPEED_MARGIN = 1.01
_BLEND_CUT_TOLERANCES = 4.0


def min_duration_s(program: Program, machine: Machine, settings: Settings = Settings()) -> float:
    """A lower bound on the time the program's motion takes [s]: every dwell, plus every move's
    tip travel (arcs at their length) at its programmed feed, rapids at the machine's speed limit
    (both times the speed scale). Block by block, in O(rows) time and bounded memory.

    >>> from orthoglide_cam.gcode import read_program
    >>> from orthoglide_cam.machine import default_machine
    >>> p = read_program("G04 P100\\nG01 X10 F600\\n", name="p.ngc")
    >>> round(min_duration_s(p, default_machine()), 3)  # 100 s and 10 mm at 10 mm/s, less margins
    100.95
    """
    lim = Limits.from_machine(machine, settings.speed_scale)
    return sum(float(_min_times(p, lim, settings).sum()) for p in program_blocks(program, CHUNK_SAMPLES))


def _min_times(p: Program, lim: Limits, settings: Settings) -> np.ndarray:
    """:func:`min_duration_s` row by row: the lower bounds of a block's rows' times (n,)."""
    k, s, e = p.kind, p.starts, p.end
    length = np.linalg.norm(e[:, :3] - s[:, :3], axis=1)
    sweep = arc_sweep_rad(p)
    for plane, (i, j, nrm) in PLANE_AXES.items():
        arc = np.flatnonzero(~np.isnan(sweep) & (p.plane == plane))
        if arc.size:
            c = p.centre[arc]
            r = 0.5 * (np.hypot(s[arc, i] - c[:, i], s[arc, j] - c[:, j])
                       + np.hypot(e[arc, i] - c[:, i], e[arc, j] - c[:, j]))
            length[arc] = np.hypot(r * sweep[arc], e[arc, nrm] - s[arc, nrm])
    tol = np.where(np.isfinite(p.tolerance_m), p.tolerance_m, settings.tolerance_m)
    full = length
    length = np.maximum(length - 2 * _BLEND_CUT_TOLERANCES * tol, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(k == MoveKind.RAPID, lim.tip_speed, np.fmin(p.feed_m_s * lim.speed_scale, lim.tip_speed))
        # G93: the move's own length over its time (never more than the tip's limit)
        timed = np.isfinite(p.inverse_time_s) & (k != MoveKind.RAPID)
        speed = np.where(timed, np.fmin(full / p.inverse_time_s * lim.speed_scale, lim.tip_speed), speed)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(k == MoveKind.DWELL, p.dwell_s, np.where(length > 0, length / (speed * _SPEED_MARGIN), 0.0))


def _seconds(t: float) -> str:
    return f"{t:,.0f}" if t >= 100 else f"{t:.3g}"


@dataclass
class Result:
    """What a run found: the typed summary and, when it was kept, the table."""

    summary: Summary
    table: Table | None = None

    @property
    def feasible(self) -> bool:
        """Whether every sample is within every limit of the machine."""
        return self.summary.feasible


def build_stretches(program: Program, machine: Machine, settings: Settings = Settings(),
                    window_rows: int | None = None):
    """The program's stretches (path geometry with blends), as the pipeline plans them: a list,
    each run whole; with ``window_rows``, an iterator over pieces (see ``PathBuilder``)."""
    jerk = Limits.from_machine(machine, settings.speed_scale, settings.jerk_scale, settings.jerk_limit)
    jerk_args = dict(jerk_m_s3=jerk.tip_jerk, jerk_prismatic_m_s3=float(jerk.joint_jerk[2:].min()),
                     jerk_wrist_rad_s3=float(jerk.joint_jerk[:2].min())) if settings.jerk_limit else {}
    builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=settings.tolerance_m,
                          speed_scale=settings.speed_scale, default_tool_length_m=machine.tool_length_m,
                          accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                          accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2, **jerk_args)
    if window_rows is None:
        return builder.stretches(program, home_pose=machine.home_pose, approach=settings.approach)
    return builder.iter_stretches(program, home_pose=machine.home_pose, approach=settings.approach,
                                  window_rows=window_rows)


class _Chunks:
    """Rows gathered into chunks of at most CHUNK_SAMPLES for the sink: rows that would take the
    gathered ones past it go into the next chunk, so that more than half of it is handed on as
    it is, not copied into a chunk twice its size (docs/performance.md, "Memory")."""

    def __init__(self, sink: Sink | None):
        self.sink, self.rows = sink, 0
        self.parts: list[np.ndarray] = []

    def add(self, rows: np.ndarray) -> None:
        if self.parts and self.rows + rows.shape[0] > CHUNK_SAMPLES:
            self.flush()
        self.parts.append(rows)
        self.rows += rows.shape[0]
        if self.rows >= CHUNK_SAMPLES:
            self.flush()

    def flush(self) -> None:
        parts, self.parts, self.rows = self.parts, [], 0
        if parts and self.sink is not None:  # (a lone block, a chunk's size or more: as it is, no copy)
            chunk = parts[0] if len(parts) == 1 else np.concatenate(parts)
            del parts  # (before the sink: the blocks and their chunk are not held at once)
            self.sink(Table(chunk))


class _Corners:
    """Blends and slowed corners of the stretches, and the first MAX_CORNERS corners' places."""

    def __init__(self):
        self.blends = 0
        self.slowed = 0
        self.kept: list[Corner] = []

    def count(self, stretch: Stretch) -> None:
        path = stretch.path
        if path is None:
            return
        isb = path.kind == PrimKind.BLEND
        self.blends += int(isb.sum())
        self.slowed += int((isb & path.slowed).sum())
        room = MAX_CORNERS - len(self.kept)
        if isb.any() and room > 0:
            sel = np.flatnonzero(isb)[:room]
            mid = path.evaluate(0.5 * (path.u0[sel] + path.u0[sel + 1]), sel)[0]
            self.kept += [Corner(line=int(ln), x_m=float(p[0]), y_m=float(p[1]), z_m=float(p[2]), slowed=bool(sl))
                          for p, ln, sl in zip(mid, path.line[sel], path.slowed[sel])]


class Pipeline:
    """One run of a read program on a machine: plan, sample, check, and stream the table.

    ``sink`` receives the table in chunks (:class:`~orthoglide_cam.table.Table`); None checks
    only. ``progress`` receives the share of the program done, 0 to 1, never decreasing.
    ``window_rows`` and ``engine`` ("auto", "compiled", "numpy": the planner's kernels) tune the
    work, never its result; ``max_grid_intervals`` bounds a stretch's planning grid (memory).
    ``max_rows`` (None: no bound) refuses a table of more rows, with an InputError naming the
    program: before planning when :func:`min_duration_s` already says so (:meth:`check_size`),
    else when the samples pass it. A program found infeasible still streams to the sink: the
    caller discards the output (the writers do that safely). ``with_jerk``: the rows get the ten jerk columns.
    """

    def __init__(self, program: Program, machine: Machine, settings: Settings = Settings(), *,
                 sink: Sink | None = None, progress: Callable[[float], None] | None = None,
                 window_rows: int = WINDOW_ROWS, engine: str = "auto",
                 max_grid_intervals: int = MAX_GRID_INTERVALS, max_rows: int | None = None, with_jerk: bool = False):
        self.program, self.machine, self.settings = program, machine, settings
        self.with_jerk, self.last_accel = with_jerk, np.zeros(10)  #: the last row's A and q_ddot (rest before)
        self.rate = float(settings.rate_hz or machine.rate_hz)
        self.lim = Limits.from_machine(machine, settings.speed_scale, settings.jerk_scale, settings.jerk_limit)
        self.checks = SampleChecks(Limits.from_machine(machine), self.lim, self.rate)
        self.chunks = _Chunks(sink)
        self.emitting = sink is not None
        self.progress = progress
        self.window_rows = window_rows
        self.plan_args = dict(lim=self.lim, rate_hz=self.rate, leg_length_m=machine.leg_length_m, engine=engine,
                              max_grid_intervals=max_grid_intervals)
        self.t0 = 0.0  #: where the next stretch starts [s]
        self.stretch_count = 0
        self.gammas: list[float] = []  #: the paper planner's time scaling factors above 1
        self.corners = _Corners()
        self.last_pose = np.asarray(machine.home_pose, float)
        self.last_line = 0
        self.last_kin = machine.kinematics()
        self.group: list[Stretch] = []  #: rest-to-rest stretches waiting to be planned together
        self.excess: dict[str, tuple[float, int]] = {}  #: paper-literal: the Cartesian shares over 1 it keeps
        self.run_planner: RunPlanner | WholeRunPlanner | None = None
        self.done_share = 0.0
        self.last_row_line = 1  #: the program's last line (check_size)
        self.max_rows = max_rows
        self.rows_out = 0  #: samples made so far
        self.out_of_range: bool | None = None  #: a programmed pose out of range (None: not checked yet)

    # -- the run ------------------------------------------------------------------------------

    def check_size(self) -> None:
        """Before any planning: refuse a program without motion, check its programmed poses (one
        out of range makes the run infeasible, with nothing planned) and, when they are in range,
        refuse a table of more than ``max_rows`` rows by :func:`min_duration_s`. InputErrors name
        the program, and for the size the line where the bound passes ``max_rows``. A
        ProgramStream is read here (the reader's errors), then streamed into the path builder."""
        if self.out_of_range is not None:
            return
        before = self.checks.n_violating
        while True:
            try:
                rows, total, line = self._first_pass()
                break
            except ReadWhole:  # the stream read the program whole after all: its checks again, on that
                self.checks = SampleChecks(Limits.from_machine(self.machine), self.lim, self.rate)
        if isinstance(self.program, ProgramStream):
            # the builder asks for rows at most two windows behind the last it asked for
            self.program = self.program.program(keep_rows=2 * self.window_rows + 16)
        if rows == 0:
            raise InputError("no motion in the program", file=self.program.source)
        self.out_of_range = self.checks.n_violating > before
        if line is not None and not self.out_of_range:
            rows = math.floor(total * self.rate)
            raise InputError(f"the table would have at least {rows:,} rows ({_seconds(total)} s at {self.rate:g} Hz); "
                             f"--max-rows is {self.max_rows:,}", file=self.program.source, line=line)

    def _first_pass(self) -> tuple[int, float, int | None]:
        """check_size's pass over the program, block by block: the programmed poses checked (each
        move's end, the start, and where a great-circle move's beta is extreme between its ends:
        a tool axis that leaves the wrist's range between two poses within it; the records carry
        the move's line and no time) and, with ``max_rows``, the lower bound on its time: (rows,
        that bound [s], the line where it passes ``max_rows`` or None)."""
        program, machine = self.program, self.machine
        stream = isinstance(program, ProgramStream)
        builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=self.settings.tolerance_m,
                              speed_scale=self.settings.speed_scale, default_tool_length_m=machine.tool_length_m)
        lim = Limits.from_machine(machine, self.settings.speed_scale)
        self._check_poses(np.asarray(program.start, float)[None, :], np.zeros(1, np.int64), np.array([np.nan]))
        rows, total, line = 0, 0.0, None
        for p in program.blocks(CHUNK_SAMPLES) if stream else program_blocks(program, CHUNK_SAMPLES):
            rows += len(p)
            self.last_row_line = int(p.line[-1])
            moves = np.flatnonzero(np.asarray(p.kind) != MoveKind.DWELL)
            self._check_poses(p.end[moves], p.line[moves].astype(np.int64), p.tool_length_m[moves])
            if np.asarray(p.great_circle)[moves].any():
                X, lines, tool = builder.great_circle_extremes(p, moves)
                self._check_poses(X, lines.astype(np.int64), tool)
            if self.max_rows is not None:
                times = _min_times(p, lim, self.settings)
                if line is None:
                    past = np.flatnonzero(np.floor((total + np.cumsum(times)) * self.rate) > self.max_rows)
                    line = int(p.line[past[0]]) if past.size else None
                total += float(times.sum())
        return rows, total, line

    def run(self) -> Result:
        self.check_size()
        warnings: list[str] = list(self.program.warnings)  # how it was read, then how it was planned
        if self.out_of_range:
            # A programmed pose beyond the machine: infeasible before any planning. (Planning towards
            # it would be planning towards a singularity, or a pose a million kilometres away.)
            warnings.append("programmed poses out of the machine's range: nothing was planned")
            return Result(self._summary(0, warnings))
        try:
            for stretch in build_stretches(self.program, self.machine, self.settings, window_rows=self.window_rows):
                self._take(stretch)
            self._plan_group()
        except PlanningError as e:
            e.file = self.program.source
            raise
        k_end = self._rest_at_end()
        self.chunks.flush()
        self.checks.finish()
        if self.progress:
            self.progress(1.0)
        if self.settings.planner != "optimal" and self.gammas:
            warnings.append(f"{len(self.gammas)} stretch(es) slowed by the joint limits (time scaling up to "
                            f"x{max(self.gammas):.3f})")
        warnings += plan_warnings(self.checks.jerk_ratios() if self.settings.jerk_limit else {}, self.excess)
        return Result(self._summary(k_end + 1, warnings))

    def _take(self, stretch: Stretch) -> None:
        """Plan a stretch: with the group waiting, window by window, or alone."""
        if self.run_planner is None and self.settings.planner == "optimal" and groupable(stretch):
            if not joins_group(self.group, stretch):
                self._plan_group()
            self.group.append(stretch)
            return
        self._plan_group()
        if stretch.more or self.run_planner is not None:  # a piece of a long run: window by window
            new_run = self.run_planner is None
            if new_run:
                extra = {} if self.settings.planner == "optimal" else {"planner": self.settings.planner}
                kind = RunPlanner if self.settings.planner == "optimal" else WholeRunPlanner
                self.run_planner = kind(tool_length_m=stretch.tool_length_m, t0=self.t0, **self.plan_args, **extra)
            segments = self.run_planner.push(stretch)
            if not stretch.more:
                self.run_planner = None
            self._done(stretch, segments, new_run)
        else:
            self._done(stretch, [self._plan_alone(stretch)])

    def _plan_alone(self, stretch: Stretch) -> PlannedStretch:
        return plan_within_reach(stretch, planner=self.settings.planner, t0=self.t0, **self.plan_args)

    def _plan_group(self) -> None:
        if not self.group:
            return
        try:
            planned = plan_rests(self.group, t0=self.t0, **self.plan_args)
        except UnreachableError:  # one of them leaves the legs' reach: each alone, as usual
            planned = None
        if planned is None:
            for stretch in self.group:
                self._done(stretch, [self._plan_alone(stretch)])
        else:
            for stretch, ps in zip(self.group, planned):
                self._done(stretch, [ps])
        self.group.clear()

    def _done(self, stretch: Stretch, segments: list[PlannedStretch], new_stretch: bool = True) -> None:
        """Emit a stretch's planned segments, in order, and keep the books."""
        kin = Kinematics(self.machine.leg_length_m, stretch.tool_length_m)
        self.stretch_count += int(new_stretch)
        self.corners.count(stretch)
        for ps in segments:
            if ps.gamma > 1.0:
                self.gammas.append(ps.gamma)
            for share, (peak, line) in (ps.excess or {}).items():
                if peak > self.excess.get(share, (0.0, 0))[0]:
                    self.excess[share] = (peak, line)
            self._emit_planned(ps, kin)
            self.t0 += ps.duration
        path = stretch.path
        self.last_pose = path.evaluate(np.array([path.u_end]))[0][0] if path is not None else stretch.pose
        self.last_line = stretch.last_line
        self.last_kin = kin
        if self.progress:  # by program line, never backwards (the return to home has line 0)
            share = min(max(self.last_line, 0) / max(self.last_row_line, 1), 1.0)
            self.done_share = max(self.done_share, share)
            self.progress(self.done_share)

    def _rest_at_end(self) -> int:
        """Rest at the end until the next whole sample, so the last sample is at rest; returns
        the index of the last sample."""
        k_end = sample_index(self.t0, self.rate)
        k_first = k_end if self.t0 > 0 else 0
        t = np.arange(k_first, k_end + 1) / self.rate
        n = t.size
        if n:
            X = np.broadcast_to(self.last_pose, (n, 5)).copy()
            zero = np.zeros((n, 5))
            self._emit(t, np.full(n, self.last_line, dtype=np.int64), X, zero, zero, self._solve(self.last_kin, X, zero, zero),
                       np.full(n, np.inf), np.zeros(n, bool), np.zeros(n, bool))
        return k_end

    # -- samples ------------------------------------------------------------------------------

    def _emit_planned(self, ps: PlannedStretch, kin: Kinematics) -> None:
        """The samples of a planned segment: checked with the joints, those its check computed
        (see ``planning.checked_blocks``: kept up to a bound, the rest computed again alike);
        otherwise (a dwell, a stretch out of the legs' reach) sampled and projected in chunks."""
        path = ps.stretch.path
        if ps.samples is not None:  # checked with the joints: the check's samples, and the rest alike
            for t_local, X, V, A, lines, idx, jm in checked_blocks(ps, self.t0, self.rate, kin):
                margin = rowmin(jm.q[:, 2:] - jm.wrist_centre) / kin.leg_length_m
                joints = JointState(jm.q, jm.wrist_centre, np.ones(t_local.size, bool), margin, jm.qdot, jm.qddot)
                self._emit(t_local + self.t0, lines, X, V, A, joints, path.feed_tip_m_s[idx], path.cutting[idx],
                           path.kind[idx] == PrimKind.BLEND)
            return
        k0 = sample_index(self.t0, self.rate)
        k1 = sample_index(self.t0 + ps.duration, self.rate)
        for a in range(k0, k1, CHUNK_SAMPLES):
            t = np.arange(a, min(a + CHUNK_SAMPLES, k1)) / self.rate
            X, V, A, lines, idx = sample_stretch(ps, t - self.t0)
            if path is not None:
                feed, cutting, in_blend = path.feed_tip_m_s[idx], path.cutting[idx], path.kind[idx] == PrimKind.BLEND
            else:
                feed, cutting, in_blend = np.full(t.size, np.inf), np.zeros(t.size, bool), np.zeros(t.size, bool)
            self._emit(t, lines, X, V, A, self._solve(kin, X, V, A), feed, cutting, in_blend)

    @staticmethod
    def _solve(kin: Kinematics, X, V, A) -> JointState:
        """The joints at samples through the inverse models (rates zero where out of reach)."""
        sol = kin.solve_inverse(X)
        ok = sol.reachable
        qd = np.zeros((X.shape[0], 5))
        qdd = np.zeros((X.shape[0], 5))
        if ok.any():
            jm = kin.joint_motion(X[ok], V[ok], A[ok])
            qd[ok], qdd[ok] = jm.qdot, jm.qddot
        return JointState(sol.q, sol.wrist_centre, ok, sol.leg_margin, qd, qdd)

    def _emit(self, t, lines, X, V, A, joints: JointState, feed, cutting, in_blend) -> None:
        """Check a block of samples and, when there is a sink, hand its rows on."""
        if self.max_rows is not None and self.rows_out + t.size > self.max_rows:
            i = self.max_rows - self.rows_out  # the first row beyond the bound
            raise InputError(f"the table would have more than {self.max_rows:,} rows ({_seconds(t[i])} s at "
                             f"{self.rate:g} Hz reached here); --max-rows is {self.max_rows:,}",
                             file=self.program.source, line=int(lines[i]))
        self.rows_out += t.size
        self.checks.add(Samples(t, lines, X, V, A, joints, feed, cutting, in_blend))
        if not self.emitting:
            return
        for a in range(0, t.size, CHUNK_SAMPLES):  # (rows made a chunk at a time: see _Chunks)
            s = slice(a, a + CHUNK_SAMPLES)
            rows = table_rows(t[s], lines[s], X[s], V[s], A[s], joints.q[s], joints.qdot[s], joints.qddot[s])
            if self.with_jerk:
                rows, self.last_accel = add_jerk(rows, self.last_accel, self.rate)
            self.chunks.add(rows)

    # -- programmed poses -----------------------------------------------------------------------

    def _check_poses(self, X: np.ndarray, lines: np.ndarray, tool: np.ndarray) -> None:
        """Poses X (k, 5) with their lines and tool lengths [m] (NaN: the machine's) checked as
        samples with no time (positions only)."""
        machine = self.machine
        tool = np.where(np.isnan(tool), machine.tool_length_m, tool)
        for length in np.unique(tool):
            sel = tool == length
            with np.errstate(all="ignore"):
                sol = Kinematics(machine.leg_length_m, float(length)).solve_inverse(X[sel])
            zero = np.zeros((int(sel.sum()), 5))
            joints = JointState(sol.q, sol.wrist_centre, sol.reachable, sol.leg_margin, zero, zero)
            self.checks.check_positions(np.full(int(sel.sum()), np.nan), lines[sel], X[sel], joints)

    # -- the summary ----------------------------------------------------------------------------

    def _summary(self, n_samples: int, warnings: list[str]) -> Summary:
        """The summary of the run (``n_samples`` 0: nothing was planned)."""
        c, s = self.checks, self.settings
        return Summary(
            program=self.program.source,
            planner=s.planner,
            feasible=c.n_violating == 0,
            cycle_time_s=(n_samples - 1) / self.rate if n_samples else None,
            samples=n_samples,
            rate_hz=self.rate,
            speed_scale=s.speed_scale,
            tolerance_m=s.tolerance_m,
            path_length_m=c.path_length,
            cutting_length_m=c.cut_length,
            blends=self.corners.blends,
            slowed_corners=self.corners.slowed,
            feed_adherence=(c.cut_at_feed / c.cut_length) if c.cut_length > 0 else None,
            binding=c.bindings(cutting=False),
            binding_cutting=c.bindings(cutting=True),
            peak_ratio=c.peak_ratios(),
            slowed_stretches=tuple(c.slowed),
            slowed_stretch_count=c.slowed_count,
            stretches=self.stretch_count,
            time_scaled_stretches=len(self.gammas),
            violations=c.violations(),
            violating_samples=c.n_violating,
            warnings=tuple(warnings),
            corners=tuple(self.corners.kept),
            machine=machine_to_dict(self.machine),
            settings=dataclasses.replace(s, rate_hz=self.rate),
            origin_m=tuple(self.program.origin_m),
            blocks=int(self.program.blocks),
            lines=int(self.program.lines),
            jerk_ratio=c.jerk_ratios(),
        )


def run(program: Program, machine: Machine, settings: Settings = Settings(), *, sink: Sink | None = None,
        progress: Callable[[float], None] | None = None, **tuning) -> Result:
    """Plan, sample, check and (with ``sink``) stream the table of a read program: a
    :class:`Pipeline` run once (``tuning``: its ``window_rows``, ``engine``, ``max_grid_intervals``,
    ``max_rows``, ``with_jerk``)."""
    return Pipeline(program, machine, settings, sink=sink, progress=progress, **tuning).run()
