"""The main job, end to end: program -> stretches -> time laws -> samples -> checks -> table.

:func:`run` plans the stretches one after the other (each starts at rest where the previous one
ended), samples each at the controller's instants, projects the samples through the inverse
models, checks every sample, and hands the table to a sink in chunks, so memory stays bounded
however long the program runs. It returns a :class:`Result` with the summary.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from .kinematics import Kinematics, UnreachableError
from .machine import JOINT_NAMES, Machine, machine_to_dict
from .output import COLUMNS  # the table contract lives with the writers
from .path import PathBuilder, PrimKind, Stretch, StretchKind
from .planning import (BATCH_PRIMITIVES, BATCH_STRETCHES, Limits, PlannedStretch, PlanningError, RunPlanner, plan_rests,
                       join_paths, plan_stretch, sample_stretch)

__all__ = ["Settings", "Result", "run", "build_stretches", "COLUMNS", "DEFAULT_TOLERANCE_M"]

#: Path tolerance of corner blends where the program's G64 gives no P [m].
DEFAULT_TOLERANCE_M = 0.05e-3
#: The program is built and planned this many rows at a time (a blended run longer than that is
#: planned window by window: see ``planning.RunPlanner``), which bounds memory on long programs.
WINDOW_ROWS = 2048
#: Samples per chunk handed to the sink.
CHUNK_SAMPLES = 65536
#: At most this many violation records are kept (the count of all is kept too).
MAX_VIOLATIONS = 200
#: A cutting sample runs "at the programmed feed" at or above this share of it.
FEED_ADHERENCE_SHARE = 0.99
#: Relative slack on speed and acceleration limits when checking samples (round-off).
LIMIT_SLACK = 1e-9


@dataclass(frozen=True)
class Settings:
    """Options of a conversion. Units in the names; ``rate_hz=None`` takes the machine's."""

    planner: str = "optimal"
    rate_hz: float | None = None
    speed_scale: float = 1.0
    tolerance_m: float = DEFAULT_TOLERANCE_M
    approach: bool = True


@dataclass
class Result:
    """What a run found: the summary (JSON-able) and whether the program is feasible."""

    summary: dict
    feasible: bool
    violations: list = field(default_factory=list)


def _time(t: float) -> float | None:
    return None if math.isnan(t) else float(t)


class _Checks:
    """Per-sample checks and statistics, accumulated chunk by chunk."""

    def __init__(self, m: Machine, rate_hz: float, speed_scale: float):
        self.m = m
        self.dt = 1.0 / rate_hz
        self.vmax = m.joint_speed_max
        self.amax = m.joint_accel_max
        self.qmin, self.qmax = m.joint_min, m.joint_max
        self.cmin, self.cmax = np.array(m.wrist_centre_min_m), np.array(m.wrist_centre_max_m)
        self.peak_v = np.zeros(5)
        self.peak_a = np.zeros(5)
        self.peak_v_line = np.zeros(5, dtype=np.int64)
        self.peak_a_line = np.zeros(5, dtype=np.int64)
        self.violations: dict[tuple[int, str], dict] = {}
        self.n_violating = 0
        self.path_length = 0.0
        self.cut_length = 0.0
        self.cut_at_feed = 0.0
        self.scale = speed_scale
        self.slowed: list[dict] = []
        self._open: dict | None = None

    def _flag(self, mask, quantity, value, limit, unit, lines, t):
        """Record samples over a limit: per (line, quantity), the worst one and its time."""
        if not mask.any():
            return
        self.n_violating += int(mask.sum())
        idx = np.flatnonzero(mask)
        excess = np.abs(np.asarray(value, float)[idx] - limit)
        ln = np.asarray(lines)[idx]
        order = np.lexsort((-excess, ln))  # by line, worst first
        first = np.concatenate([[True], ln[order][1:] != ln[order][:-1]])
        for i in idx[order[first]]:
            key = (int(lines[i]), quantity)
            v = float(value[i])
            rec = self.violations.get(key)
            if rec is None:
                if len(self.violations) >= MAX_VIOLATIONS:
                    continue
                self.violations[key] = dict(line=int(lines[i]), quantity=quantity, value=v, limit=float(limit),
                                            unit=unit, time_s=_time(t[i]))
            elif abs(v - limit) > abs(rec["value"] - limit):
                rec["value"], rec["time_s"] = v, _time(t[i])

    def check_positions(self, t, lines, X, sol):
        """The checks of where the machine is: reach, joint ranges, workspace, orientation,
        singularity margin. ``t`` may be NaN (a programmed pose, before any planning)."""
        m = self.m
        ok = sol.reachable
        if not ok.all():
            bad = ~ok
            self._flag(bad, "reach", np.zeros(bad.size), 0.0, "", lines, t)
        q = sol.q
        with np.errstate(invalid="ignore"):
            for j, name in enumerate(JOINT_NAMES):
                unit, k = ("deg", 180 / math.pi) if j < 2 else ("mm", 1e3)
                lo = ok & (q[:, j] < self.qmin[j] - 1e-12)
                hi = ok & (q[:, j] > self.qmax[j] + 1e-12)
                self._flag(lo, f"{name} range", q[:, j] * k, self.qmin[j] * k, unit, lines, t)
                self._flag(hi, f"{name} range", q[:, j] * k, self.qmax[j] * k, unit, lines, t)
            c = sol.wrist_centre
            for i, ax in enumerate("xyz"):
                self._flag(c[:, i] < self.cmin[i] - 1e-12, f"wrist centre {ax}", c[:, i] * 1e3, self.cmin[i] * 1e3, "mm", lines, t)
                self._flag(c[:, i] > self.cmax[i] + 1e-12, f"wrist centre {ax}", c[:, i] * 1e3, self.cmax[i] * 1e3, "mm", lines, t)
            for i, (name, rng) in enumerate((("alpha", m.alpha_range_rad), ("beta", m.beta_range_rad))):
                ang = X[:, 3 + i]
                deg = 180 / math.pi
                self._flag(ang < rng[0] - 1e-12, name, ang * deg, rng[0] * deg, "deg", lines, t)
                self._flag(ang > rng[1] + 1e-12, name, ang * deg, rng[1] * deg, "deg", lines, t)
            self._flag(ok & (sol.leg_margin < m.singularity_margin_min), "singularity margin", sol.leg_margin,
                       m.singularity_margin_min, "", lines, t)

    def add(self, t, lines, X, V, A, sol, qd, qdd, feed, cutting, ratios, in_blend=None):
        """Check one chunk of samples."""
        self.check_positions(t, lines, X, sol)
        ok = sol.reachable
        with np.errstate(invalid="ignore"):
            rv = np.abs(qd) / self.vmax
            ra = np.abs(qdd) / self.amax
            for j, name in enumerate(JOINT_NAMES):
                unit_v = "rad/s" if j < 2 else "m/s"
                unit_a = "rad/s^2" if j < 2 else "m/s^2"
                self._flag(ok & (rv[:, j] > 1 + LIMIT_SLACK), f"{name} speed", np.abs(qd[:, j]), self.vmax[j], unit_v, lines, t)
                self._flag(ok & (ra[:, j] > 1 + LIMIT_SLACK), f"{name} acceleration", np.abs(qdd[:, j]), self.amax[j], unit_a, lines, t)
        rv = np.where(ok[:, None], rv, 0.0)
        ra = np.where(ok[:, None], ra, 0.0)
        iv, ia = rv.argmax(axis=0), ra.argmax(axis=0)
        for j in range(5):
            if rv[iv[j], j] > self.peak_v[j]:
                self.peak_v[j], self.peak_v_line[j] = rv[iv[j], j], lines[iv[j]]
            if ra[ia[j], j] > self.peak_a[j]:
                self.peak_a[j], self.peak_a_line[j] = ra[ia[j], j], lines[ia[j]]
        speed = np.linalg.norm(V[:, :3], axis=1)
        self.path_length += float(speed.sum() * self.dt)
        target = feed * self.scale
        cut = cutting & np.isfinite(target)
        at_feed = speed >= FEED_ADHERENCE_SHARE * target
        w = speed * self.dt
        self.cut_length += float(w[cut].sum())
        self.cut_at_feed += float(w[cut & at_feed].sum())
        self._slowed(t, lines, cut & ~at_feed, ratios, in_blend)

    def _slowed(self, t, lines, slow, ratios, in_blend=None):
        """Group cutting samples below the feed into stretches, naming the limit that binds."""
        if not slow.any() and self._open is None:
            return
        sel = np.flatnonzero(slow)
        rat = ratios(sel) if callable(ratios) else {k: v[sel] for k, v in ratios.items()}
        names = list(rat)
        Rs = np.column_stack([rat[k] for k in names])  # rows of the slow samples only
        R = np.zeros((slow.size, len(names)))
        R[sel] = Rs
        edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        if self._open is not None and (starts.size == 0 or starts[0] != 0):
            self._close()
        for s, e in zip(starts, ends):
            seg = R[s:e]
            j, col = np.unravel_index(np.argmax(seg), seg.shape)
            peak = float(seg[j, col])
            name = names[col]
            if name == "cartesian acceleration" and in_blend is not None and in_blend[s + j]:
                name = "corner (cartesian acceleration in a blend)"
            rec = self._open if (s == 0 and self._open is not None) else None
            if rec is None:
                rec = dict(first_line=int(lines[s]), last_line=int(lines[e - 1]), start_s=float(t[s]),
                           end_s=float(t[e - 1]), limit=name, ratio=peak)
            else:
                rec["last_line"] = int(lines[e - 1])
                rec["end_s"] = float(t[e - 1])
                if peak > rec["ratio"]:
                    rec["limit"], rec["ratio"] = name, peak
            rec["first_line"] = min(rec["first_line"], int(lines[s:e].min()))
            rec["last_line"] = max(rec["last_line"], int(lines[s:e].max()))
            self._open = rec
            if e < slow.size:
                self._close()

    def _close(self):
        if self._open is not None:
            self.slowed.append(self._open)
            self._open = None

    def finish(self):
        self._close()


def _ratio_names(lim: Limits):
    return [f"{n} speed" for n in JOINT_NAMES] + [f"{n} acceleration" for n in JOINT_NAMES] + [
        "cartesian acceleration", "angular speed", "angular acceleration"]


def build_stretches(program, machine: Machine, settings: Settings = Settings(), window_rows: int | None = None):
    """The program's stretches (path geometry with blends), as :func:`run` plans them: a list,
    each run whole; with ``window_rows``, an iterator over pieces (see ``PathBuilder``)."""
    builder = PathBuilder(accel_m_s2=machine.accel_max_m_s2, tolerance_m=settings.tolerance_m,
                          speed_scale=settings.speed_scale, default_tool_length_m=machine.tool_length_m,
                          accel_prismatic_m_s2=machine.prismatic_accel_max_m_s2,
                          accel_wrist_rad_s2=machine.wrist_accel_max_rad_s2)
    if window_rows is None:
        return builder.stretches(program, home_pose=machine.home_pose, approach=settings.approach)
    return builder.iter_stretches(program, home_pose=machine.home_pose, approach=settings.approach,
                                  window_rows=window_rows)


def run(program, machine: Machine, settings: Settings = Settings(),
        sink: Callable[[np.ndarray], None] | None = None,
        progress: Callable[[float], None] | None = None) -> Result:
    """Plan, sample, check and (if ``sink`` is given) emit the table of a read program.

    ``sink`` receives chunks (n, 32) in :data:`COLUMNS` order. A program found infeasible still
    streams to the sink: the caller discards the output (the writers do that safely).
    """
    rate = float(settings.rate_hz or machine.rate_hz)
    lim = Limits.from_machine(machine, settings.speed_scale)
    checks = _Checks(machine, rate, settings.speed_scale)
    warnings: list[str] = list(getattr(program, "warnings", []) or [])
    if _check_poses(program, machine, checks):
        # A programmed pose beyond the machine: infeasible before any planning. (Planning towards
        # it would be planning towards a singularity, or a pose a million kilometres away.)
        warnings.append("programmed poses out of the machine's range: nothing was planned")
        return _result(program, machine, settings, checks, rate, 0,
                       dict(stretches=0, gammas=[], blends=0, slowed_corners=0, corners=[]), warnings)
    stretches = build_stretches(program, machine, settings, window_rows=WINDOW_ROWS)
    buf: list[np.ndarray] = []
    buffered = 0

    def emit_rows(rows: np.ndarray):
        nonlocal buffered
        buf.append(rows)
        buffered += rows.shape[0]
        if buffered >= CHUNK_SAMPLES:
            flush()

    def flush():
        nonlocal buffered
        if buf and sink is not None:
            sink(np.concatenate(buf))
        buf.clear()
        buffered = 0

    emit = emit_rows if sink is not None else None

    t0 = 0.0
    stats = dict(stretches=0, gammas=[], blends=0, slowed_corners=0, corners=[])
    last_row_line = int(program.line[-1]) if len(program) else 1
    last_pose = np.asarray(machine.home_pose, float)
    last_line = 0
    last_kin = machine.kinematics()
    run_planner: RunPlanner | None = None
    rests: list = []  # stretches (moves, whole runs) waiting to be planned together (optimal planner)
    share = [0.0]  # of the program done, for the progress callback

    def plan_one(st):
        return [_plan_reachable(st, planner=settings.planner, lim=lim, rate_hz=rate, t0=t0,
                                leg_length_m=machine.leg_length_m)]

    def done(st, segments, new_stretch=True):
        """Emit a stretch's planned segments, in order, and keep the books."""
        nonlocal t0, last_pose, last_line, last_kin
        kin = Kinematics(machine.leg_length_m, st.tool_length_m)
        stats["stretches"] += int(new_stretch)
        _count_corners(st, stats)
        for ps in segments:
            if ps.gamma > 1.0:
                stats["gammas"].append(ps.gamma)
            _emit_stretch(ps, t0, rate, kin, lim, checks, emit)
            t0 += ps.duration
        last_pose = st.path.evaluate(np.array([st.path.u_end]))[0][0] if st.path is not None else st.pose
        last_line = st.last_line
        last_kin = kin
        if progress:  # by program line, never backwards (the return to home has line 0)
            share[0] = max(share[0], min(max(last_line, 0) / max(last_row_line, 1), 1.0))
            progress(share[0])

    def plan_rests_waiting():
        if not rests:
            return
        try:
            planned = plan_rests(rests, lim=lim, rate_hz=rate, t0=t0, leg_length_m=machine.leg_length_m)
        except UnreachableError:  # one of them leaves the legs' reach: each alone, as usual
            planned = None
        if planned is None:
            for st in rests:
                done(st, plan_one(st))
        else:
            for st, ps in zip(rests, planned):
                done(st, [ps])
        rests.clear()

    try:
        for st in stretches:
            if run_planner is None and settings.planner == "optimal" and batchable(st):
                if not joins_batch(rests, st):
                    plan_rests_waiting()
                rests.append(st)
                continue
            plan_rests_waiting()
            if st.more or run_planner is not None:  # a piece of a long run: planned window by window
                new_stretch = run_planner is None
                if run_planner is None:
                    kind = RunPlanner if settings.planner == "optimal" else _WholeRun
                    run_planner = kind(lim=lim, rate_hz=rate, leg_length_m=machine.leg_length_m,
                                       tool_length_m=st.tool_length_m, t0=t0)
                segments = run_planner.push(st)
                if not st.more:
                    run_planner = None
                done(st, segments, new_stretch)
            else:
                done(st, plan_one(st))
        plan_rests_waiting()
    except PlanningError as e:
        e.file = getattr(program, "source", None)
        raise
    # Rest at the end until the next whole sample, so the last sample is at rest.
    k_end = math.ceil(t0 * rate - 1e-9)
    k_first_pad = math.ceil(t0 * rate - 1e-9) if t0 > 0 else 0
    pad_t = np.arange(k_first_pad, k_end + 1) / rate
    if pad_t.size:
        n = pad_t.size
        X = np.broadcast_to(last_pose, (n, 5)).copy()
        z = np.zeros((n, 5))
        lines = np.full(n, last_line, dtype=np.int64)
        _emit_rows(pad_t, lines, X, z, z, last_kin, checks, emit, np.full(n, np.inf), np.zeros(n, bool),
                   {k: np.zeros(n) for k in _ratio_names(lim)})
    flush()
    checks.finish()
    if progress:
        progress(1.0)
    return _result(program, machine, settings, checks, rate, k_end + 1, stats, warnings)


def batchable(st) -> bool:
    """A stretch that starts and ends at rest, planned with others (see ``planning.plan_rests``)."""
    return st.kind != StretchKind.DWELL and not st.more


def joins_batch(batch: list, st) -> bool:
    """Whether a batchable stretch joins the batch (same tool, within the batch's size)."""
    return not batch or (batch[0].tool_length_m == st.tool_length_m and len(batch) < BATCH_STRETCHES
                         and sum(len(r.path) for r in batch) + len(st.path) <= BATCH_PRIMITIVES)


class _WholeRun:
    """The pieces of a long run joined and planned whole: the paper's planner, whose time scaling
    needs the worst sample of the whole run before any of it is written (so its memory grows with
    the run, where the optimal planner's does not)."""

    def __init__(self, *, lim, rate_hz, leg_length_m, tool_length_m, t0):
        self.args = dict(planner="paper", lim=lim, rate_hz=rate_hz, t0=t0, leg_length_m=leg_length_m)
        self.tool_length_m = tool_length_m
        self.pieces: list = []

    def push(self, st) -> list:
        self.pieces.append(st)
        if st.more:
            return []
        whole = Stretch(StretchKind.RUN, join_paths(self.pieces)[0], self.tool_length_m)
        return [_plan_reachable(whole, **self.args)]


def _plan_reachable(st, **args):
    """plan_stretch within every limit; a stretch that leaves the legs' reach is planned on the
    Cartesian limits alone (it is infeasible, and still gets a time law for the report)."""
    try:
        return plan_stretch(st, joints=True, **args)
    except UnreachableError:
        return plan_stretch(st, joints=False, **args)


def _count_corners(st, stats: dict) -> None:
    """Blends and slowed corners of a stretch, and the first 5,000 corners' positions."""
    if st.path is None:
        return
    isb = st.path.kind == PrimKind.BLEND
    stats["blends"] += int(isb.sum())
    stats["slowed_corners"] += int((isb & st.path.slowed).sum())
    room = 5000 - len(stats["corners"])
    if isb.any() and room > 0:
        sel = np.flatnonzero(isb)[:room]
        ub = 0.5 * (st.path.u0[sel] + st.path.u0[sel + 1])
        Xb = st.path.evaluate(ub, sel)[0]
        for k, lno, sl in zip(range(Xb.shape[0]), st.path.line[sel], st.path.slowed[sel]):
            stats["corners"].append(dict(line=int(lno), x_m=float(Xb[k, 0]), y_m=float(Xb[k, 1]),
                                         z_m=float(Xb[k, 2]), slowed=bool(sl)))


def _check_poses(program, machine: Machine, checks: "_Checks") -> bool:
    """Check every programmed pose (each move's end, and the start) as a sample; True if any
    is out of range. The records carry the move's line and no time. Block by block."""
    from .gcode import MoveKind

    before = checks.n_violating
    n = len(program)
    for a in [-1, *range(0, n, CHUNK_SAMPLES)]:
        if a < 0:  # the start pose
            X, lines, tl = np.asarray(program.start, float)[None, :], np.zeros(1, np.int64), np.array([np.nan])
        else:
            b = min(n, a + CHUNK_SAMPLES)
            rows = a + np.flatnonzero(np.asarray(program.kind[a:b]) != MoveKind.DWELL)
            X, lines, tl = program.end[rows], program.line[rows].astype(np.int64), program.tool_length_m[rows]
        tl = np.where(np.isnan(tl), machine.tool_length_m, tl)
        for length in np.unique(tl):
            sel = tl == length
            with np.errstate(all="ignore"):
                sol = Kinematics(machine.leg_length_m, float(length)).solve_inverse(X[sel])
            checks.check_positions(np.full(int(sel.sum()), np.nan), lines[sel], X[sel], sol)
    return checks.n_violating > before


def _result(program, machine, settings, checks, rate, n_samples, stats, warnings) -> "Result":
    """The summary of a run (``n_samples`` 0: nothing was planned)."""
    viol = sorted(checks.violations.values(),
                  key=lambda r: (r["time_s"] if r["time_s"] is not None else -1.0, r["line"], r["quantity"]))
    feasible = checks.n_violating == 0
    peak = {
        name: dict(speed=float(checks.peak_v[j]), acceleration=float(checks.peak_a[j]),
                   speed_line=int(checks.peak_v_line[j]), acceleration_line=int(checks.peak_a_line[j]))
        for j, name in enumerate(JOINT_NAMES)
    }
    gammas = stats["gammas"]
    if settings.planner == "paper" and gammas:
        warnings.append(f"{len(gammas)} stretch(es) slowed by the joint limits (time scaling up to x{max(gammas):.3f})")
    summary = dict(
        program=getattr(program, "source", ""),
        planner=settings.planner,
        feasible=feasible,
        cycle_time_s=(n_samples - 1) / rate if n_samples else None,
        samples=n_samples,
        rate_hz=rate,
        speed_scale=settings.speed_scale,
        tolerance_m=settings.tolerance_m,
        path_length_m=checks.path_length,
        cutting_length_m=checks.cut_length,
        blends=stats["blends"],
        slowed_corners=stats["slowed_corners"],
        feed_adherence=(checks.cut_at_feed / checks.cut_length) if checks.cut_length > 0 else None,
        peak_ratio=peak,
        slowed_stretches=checks.slowed[:MAX_VIOLATIONS],
        slowed_stretch_count=len(checks.slowed),
        stretches=stats["stretches"],
        time_scaled_stretches=len(gammas),
        violations=viol,
        violating_samples=checks.n_violating,
        warnings=warnings,
        corners=stats["corners"],
        machine=machine_to_dict(machine),
        settings=asdict(settings),
    )
    return Result(summary=summary, feasible=feasible, violations=viol)


def _emit_stretch(ps: PlannedStretch, t0, rate, kin, lim, checks, emit):
    st = ps.stretch
    if ps.samples is not None:  # the planner's check already computed these samples
        for t_local, X, V, A, lines, idx, jm in ps.samples:
            margin = (jm.q[:, 2:] - jm.wrist_centre).min(axis=1) / kin.leg_length_m
            sol = _Solved(jm.q, jm.wrist_centre, np.ones(t_local.size, bool), margin)
            _emit_rows(t_local + t0, lines, X, V, A, kin, checks, emit, st.path.feed_tip_m_s[idx],
                       st.path.cutting[idx], None, lim, st.path.kind[idx] == PrimKind.BLEND, (sol, jm.qdot, jm.qddot))
        ps.samples = None
        return
    k0 = math.ceil(t0 * rate - 1e-9)
    k1 = math.ceil((t0 + ps.duration) * rate - 1e-9)
    for a in range(k0, k1, CHUNK_SAMPLES):
        b = min(a + CHUNK_SAMPLES, k1)
        t = np.arange(a, b) / rate
        X, V, A, lines, idx = sample_stretch(ps, t - t0)
        if st.path is not None:
            feed = st.path.feed_tip_m_s[idx]
            cutting = st.path.cutting[idx]
        else:
            feed = np.full(t.size, np.inf)
            cutting = np.zeros(t.size, bool)
        in_blend = st.path.kind[idx] == PrimKind.BLEND if st.path is not None else None
        _emit_rows(t, lines, X, V, A, kin, checks, emit, feed, cutting, None, lim, in_blend)


@dataclass
class _Solved:
    """The parts of an InverseSolution that the checks read."""

    q: np.ndarray
    wrist_centre: np.ndarray
    reachable: np.ndarray
    leg_margin: np.ndarray


def _emit_rows(t, lines, X, V, A, kin, checks, emit, feed, cutting, ratios=None, lim=None, in_blend=None,
               joints=None):
    n = t.size
    if joints is not None:
        sol, qd, qdd = joints
    else:
        sol = kin.solve_inverse(X)
        ok = sol.reachable
        qd = np.zeros((n, 5))
        qdd = np.zeros((n, 5))
        if ok.any():
            jm = kin.joint_motion(X[ok], V[ok], A[ok])
            qd[ok], qdd[ok] = jm.qdot, jm.qddot
    q = sol.q
    if ratios is None:  # only the slowed samples' ratios are ever needed: computed on demand
        def ratios(sel, V=V, A=A, qd=qd, qdd=qdd):
            return _ratios(V[sel], A[sel], qd[sel], qdd[sel], checks, lim)
    checks.add(t, lines, X, V, A, sol, qd, qdd, feed, cutting, ratios, in_blend)
    if emit is None:  # checking only: no table
        return
    rows = np.empty((n, 32))
    rows[:, 0] = t
    rows[:, 1] = lines
    rows[:, 2:7] = X
    rows[:, 7:12] = V
    rows[:, 12:17] = A
    rows[:, 17:22] = q
    rows[:, 22:27] = qd
    rows[:, 27:32] = qdd
    emit(rows)


def _ratios(V, A, qd, qdd, checks, lim):
    out = {}
    rv = np.abs(qd) / lim.joint_speed
    ra = np.abs(qdd) / lim.joint_accel
    for j, name in enumerate(JOINT_NAMES):
        out[f"{name} speed"] = rv[:, j]
    for j, name in enumerate(JOINT_NAMES):
        out[f"{name} acceleration"] = ra[:, j]
    out["cartesian acceleration"] = np.linalg.norm(A[:, :3], axis=1) / lim.tip_accel
    out["angular speed"] = np.abs(V[:, 3:]).max(axis=1) / lim.ang_speed
    out["angular acceleration"] = np.abs(A[:, 3:]).max(axis=1) / lim.ang_accel
    return out
