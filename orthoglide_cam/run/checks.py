"""Every sample against every limit, block by block: violations, peaks, lengths, slowed stretches.

:class:`SampleChecks` takes the samples of a run as they are made (:class:`Samples`, one block
at a time) and keeps, in bounded memory, what the summary reports: the worst sample of each
(line, limit) pair over a limit, each joint's peak share of its limits and its line, the path
and cutting lengths, the share of the cut at the programmed feed, and the stretches slowed below
the feed with the limit that binds there, and how long each limit binds the motion
(:mod:`.binding`). :class:`~.jerk_meter.JerkMeter` measures, between consecutive samples across blocks, the
jerk and how well the sampled accelerations explain the sampled speeds (measured, never a
violation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..limits import RESIDUAL_SHARE, Limits
from ..machine import JOINT_NAMES
from ..path.primitives import use_compiled
from ..table import JOINTS, JOINTS_DDOT, JOINTS_DOT, N_COLUMNS, POSE, POSE_DDOT, POSE_DOT
from ._checks_kernel import block as block_kernel
from ._checks_kernel import rows as rows_kernel
from .binding import (BIND_SHARE, I_CORNER, I_RAMP, I_REST, I_TIP_ACCEL, NAMES, SHARES, BindingTally, binding_index,
                      share_matrix)
from .jerk_meter import JerkMeter, first_above  # noqa: F401 (the checks' meter, and its rule's threshold)
from .jerk_meter import contiguous as _c
from .summary import Binding, JerkRatio, PeakRatio, SlowedStretch, Violation

__all__ = ["SampleChecks", "Samples", "JointState", "JerkMeter", "MAX_VIOLATIONS", "LIMIT_SLACK", "RESIDUAL_SHARE",
           "first_above"]

#: At most this many violation records are kept (the count of all is kept too).
MAX_VIOLATIONS = 200
#: A cutting sample runs "at the programmed feed" at or above this share of it.
FEED_ADHERENCE_SHARE = 0.99
#: Relative slack on speed and acceleration limits when checking samples (round-off).
LIMIT_SLACK = 1e-9
#: Absolute slack on positions [m, rad] (round-off).
POSITION_SLACK = 1e-12
DEG = 180.0 / math.pi


@dataclass
class JointState:
    """The joints at samples: ``q`` (n, 5), the wrist centre (n, 3) [m], whether the legs reach
    each pose (n,), the legs' singularity margin (n,); rates ``qdot``, ``qddot`` (n, 5), zero
    where the legs do not reach."""

    q: np.ndarray
    wrist_centre: np.ndarray
    reachable: np.ndarray
    leg_margin: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray


@dataclass
class Samples:
    """One block of controller samples: time ``t`` (n,) [s] (NaN: a programmed pose, before any
    planning), G-code ``lines`` (n,), tip pose ``X``, its rates ``V``, ``A`` (n, 5), the joints,
    the programmed ``feed`` [m/s] (inf: none), whether each sample ``cutting``, and whether it is
    ``in_blend`` (a corner blend)."""

    t: np.ndarray
    lines: np.ndarray
    X: np.ndarray
    V: np.ndarray
    A: np.ndarray
    joints: JointState
    feed: np.ndarray
    cutting: np.ndarray
    in_blend: np.ndarray


def _order(rec: dict) -> tuple:
    """A violation record's place: time (programmed poses, no time, first), line, quantity."""
    return (rec["time_s"] if rec["time_s"] is not None else -1.0, rec["line"], rec["quantity"])


def _time(t: float) -> float | None:
    return None if math.isnan(t) else float(t)


class SampleChecks:
    """Checks of a run's samples, accumulated block by block.

    ``hard``: the machine's own limits (speed scale 1), which no sample may exceed; ``planned``:
    the limits of the run (speeds scaled), against which slowed stretches are explained.
    ``engine`` (``path.ENGINES``): the compiled kernels (``_checks_kernel``) give the numpy
    code's figures bit for bit.
    """

    def __init__(self, hard: Limits, planned: Limits, rate_hz: float, engine: str = "auto"):
        self.hard, self.planned = hard, planned
        self.engine = engine
        use_compiled(engine, block_kernel, 0)  # (a known engine)
        self.dt = 1.0 / rate_hz
        self._lim_f = kernel_limits(hard, planned, self.dt)
        self.peak_v = np.zeros(5)
        self.peak_a = np.zeros(5)
        self.peak_v_line = np.zeros(5, dtype=np.int64)
        self.peak_a_line = np.zeros(5, dtype=np.int64)
        self._violations: dict[tuple[int, str], dict] = {}
        self._last: tuple[int, str] | None = None  # the latest record's key, None: to be searched
        self.n_violating = 0
        self.path_length = 0.0
        self.cut_length = 0.0
        self.cut_at_feed = 0.0
        self.slowed: list[SlowedStretch] = []
        self.slowed_count = 0
        self._open: dict | None = None
        self._scratch: tuple | None = None  # the compiled kernel's output buffers
        self.binding = BindingTally()  #: what binds every moving sample
        self.binding_cut = BindingTally()  #: and every cutting sample
        self.jerk = JerkMeter(hard, rate_hz, engine)  #: the jerk and the consistency of the samples

    # -- violations ---------------------------------------------------------------------------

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
            rec = self._violations.get(key)
            if rec is None:
                new = dict(line=int(lines[i]), quantity=quantity, value=v, limit=float(limit), unit=unit,
                           time_s=_time(t[i]))
                if len(self._violations) >= MAX_VIOLATIONS:
                    # full: the earliest are kept (the first violation is what a user reads first)
                    last = self._last_key()
                    if _order(new) >= _order(self._violations[last]):
                        continue
                    del self._violations[last]
                    self._last = None
                self._violations[key] = new
                self._follow_last(key, None)
            elif abs(v - limit) > abs(rec["value"] - limit):
                before = _order(rec)
                rec["value"], rec["time_s"] = v, _time(t[i])
                self._follow_last(key, before)

    def _last_key(self) -> tuple[int, str]:
        """The key of the latest record kept (by :func:`_order`), the one a full set gives up first."""
        if self._last is None:
            self._last = max(self._violations, key=lambda k: _order(self._violations[k]))
        return self._last

    def _follow_last(self, key: tuple[int, str], before: tuple | None) -> None:
        """Keep :meth:`_last_key`'s answer known after record ``key`` was added (``before`` None) or
        had its order changed from ``before``: known only where it follows without a search."""
        if self._last is None:
            return
        now = _order(self._violations[key])
        if key == self._last:
            if before is not None and now < before:
                self._last = None  # moved earlier: another may be the latest now
        elif now > _order(self._violations[self._last]):
            self._last = key

    def _flag_range(self, ok, quantity, value, lo, hi, scale, unit, lines, t):
        """Samples (where ``ok``) of ``value`` outside [lo, hi], reported in ``unit`` (value x scale)."""
        self._flag(ok & (value < lo - POSITION_SLACK), quantity, value * scale, lo * scale, unit, lines, t)
        self._flag(ok & (value > hi + POSITION_SLACK), quantity, value * scale, hi * scale, unit, lines, t)

    def violations(self) -> tuple[Violation, ...]:
        """The violations kept, in time (programmed poses first), then line and quantity order."""
        recs = sorted(self._violations.values(), key=_order)
        return tuple(Violation(**r) for r in recs)

    # -- checks -------------------------------------------------------------------------------

    def check_positions(self, t, lines, X, joints: JointState) -> None:
        """Where the machine is: reach, joint ranges, workspace, orientation, singularity margin.
        ``t`` may be NaN (a programmed pose, before any planning)."""
        lim = self.hard
        ok = joints.reachable
        if not ok.all():
            self._flag(~ok, "reach", np.zeros(ok.size), 0.0, "", lines, t)
        all_ok = np.ones(ok.size, bool)
        with np.errstate(invalid="ignore"):
            for j, name in enumerate(JOINT_NAMES):
                scale, unit = (DEG, "deg") if j < 2 else (1e3, "mm")
                self._flag_range(ok, f"{name} range", joints.q[:, j], lim.joint_min[j], lim.joint_max[j], scale, unit,
                                 lines, t)
            for i, ax in enumerate("xyz"):
                self._flag_range(all_ok, f"wrist centre {ax}", joints.wrist_centre[:, i], lim.wrist_centre_min_m[i],
                                 lim.wrist_centre_max_m[i], 1e3, "mm", lines, t)
            for i, (name, rng) in enumerate((("alpha", lim.alpha_range_rad), ("beta", lim.beta_range_rad))):
                self._flag_range(all_ok, name, X[:, 3 + i], rng[0], rng[1], DEG, "deg", lines, t)
            self._flag(ok & (joints.leg_margin < lim.singularity_margin_min), "singularity margin", joints.leg_margin,
                       lim.singularity_margin_min, "", lines, t)

    def add(self, s: Samples) -> None:
        """Check one block of samples."""
        n = s.t.shape[0]
        if not use_compiled(self.engine, block_kernel, n):
            return self._add_numpy(s)
        j = s.joints
        lines = _c(s.lines, np.int64)
        if self._scratch is None or self._scratch[0].size < n:  # (kept for the next blocks)
            self._scratch = (np.empty(n), np.empty(n, np.int64), np.empty(n), np.empty(n), np.empty(n, np.int64),
                             np.empty((n, len(SHARES))), np.empty((3, 2, n), np.int64))
        speed, idx, wcut, wfeed, slow, rows, rec = self._scratch
        speed, idx = speed[:n], idx[:n]
        counts, sizes = np.zeros((2, len(NAMES)), np.int64), np.zeros(6, np.int64)
        flags = block_kernel(_c(s.X), _c(s.V), _c(s.A), _c(j.qdot), _c(j.qddot), _c(j.q), _c(j.wrist_centre),
                             _c(j.leg_margin), _c(j.reachable, bool), _c(s.feed), _c(s.cutting, bool),
                             _c(s.in_blend, bool), lines, self._lim_f, speed, idx, wcut, wfeed, slow, rows, rec[0],
                             rec[1], rec[2], counts, self.peak_v, self.peak_a, self.peak_v_line, self.peak_a_line,
                             sizes)
        if flags & 1:
            self.check_positions(s.t, s.lines, s.X, j)
        if flags & 2:
            self._flag_rates(s)
        n_cut, n_feed, n_slow, n_all, n_cutrec, ordered = sizes.tolist()
        self.path_length += float(speed.sum() * self.dt)
        self.cut_length += float(wcut[:n_cut].sum())
        self.cut_at_feed += float(wfeed[:n_feed].sum())
        if ordered:  # (the runs hold a kind's lines in order only where the block's lines never decrease)
            self.binding.add_runs(rec[0, 0, :n_all], rec[1, 0, :n_all], rec[2, 0, :n_all], counts[0])
            self.binding_cut.add_runs(rec[0, 1, :n_cutrec], rec[1, 1, :n_cutrec], rec[2, 1, :n_cutrec], counts[1])
        else:
            cut = s.cutting & np.isfinite(s.feed * self.planned.speed_scale)
            self.binding.add(idx, lines)
            self.binding_cut.add(idx[cut], lines[cut])
        self._slowed(s, slow[:n_slow], idx, rows[:n_slow])
        self.jerk.add(s.lines, s.V, s.A, j.qdot, j.qddot, j.reachable)

    def _add_numpy(self, s: Samples) -> None:
        """:meth:`add` by numpy alone (the reference of the compiled kernels)."""
        self.check_positions(s.t, s.lines, s.X, s.joints)
        rv, ra = self._flag_rates(s)
        ok = s.joints.reachable
        self._peaks(np.where(ok[:, None], rv, 0.0), np.where(ok[:, None], ra, 0.0), s.lines)
        R = share_matrix(s.V, s.A, s.joints.qdot, s.joints.qddot, s.feed, self.planned)
        moving = np.any(s.V != 0, axis=1)
        self._rest(s, np.linalg.norm(s.V[:, :3], axis=1), binding_index(R, moving, s.in_blend), R)

    def _flag_rates(self, s: Samples) -> tuple[np.ndarray, np.ndarray]:
        """Flag the samples over a joint's speed or acceleration limit; the shares (n, 5) x 2."""
        ok = s.joints.reachable
        qd, qdd = s.joints.qdot, s.joints.qddot
        lim = self.hard
        with np.errstate(invalid="ignore"):
            rv = np.abs(qd) / lim.joint_speed
            ra = np.abs(qdd) / lim.joint_accel
            for j, name in enumerate(JOINT_NAMES):
                unit_v, unit_a = ("rad/s", "rad/s^2") if j < 2 else ("m/s", "m/s^2")
                self._flag(ok & (rv[:, j] > 1 + LIMIT_SLACK), f"{name} speed", np.abs(qd[:, j]), lim.joint_speed[j],
                           unit_v, s.lines, s.t)
                self._flag(ok & (ra[:, j] > 1 + LIMIT_SLACK), f"{name} acceleration", np.abs(qdd[:, j]),
                           lim.joint_accel[j], unit_a, s.lines, s.t)
        return rv, ra

    def _rest(self, s: Samples, speed: np.ndarray, idx: np.ndarray, R: np.ndarray) -> None:
        """Lengths, bindings, slowed stretches and jerks of a block whose tip speeds, bindings and
        shares R are known (the reference of ``_checks_kernel._block``'s part of them)."""
        qd, qdd, ok = s.joints.qdot, s.joints.qddot, s.joints.reachable
        self.path_length += float(speed.sum() * self.dt)
        target = s.feed * self.planned.speed_scale
        cut = s.cutting & np.isfinite(target)
        at_feed = speed >= FEED_ADHERENCE_SHARE * target
        w = speed * self.dt
        self.cut_length += float(w[cut].sum())
        self.cut_at_feed += float(w[cut & at_feed].sum())
        slow = cut & ~at_feed
        self.binding.add(idx, s.lines)
        self.binding_cut.add(idx[cut], s.lines[cut])
        self._slowed(s, np.flatnonzero(slow), idx, R[slow])
        self.jerk.add(s.lines, s.V, s.A, qd, qdd, ok)

    def _peaks(self, rv, ra, lines) -> None:
        iv, ia = rv.argmax(axis=0), ra.argmax(axis=0)
        for j in range(5):
            if rv[iv[j], j] > self.peak_v[j]:
                self.peak_v[j], self.peak_v_line[j] = rv[iv[j], j], lines[iv[j]]
            if ra[ia[j], j] > self.peak_a[j]:
                self.peak_a[j], self.peak_a_line[j] = ra[ia[j], j], lines[ia[j]]

    def bindings(self, *, cutting: bool) -> tuple[Binding, ...]:
        """What binds the moving samples (or the cutting ones), longest first."""
        tally = self.binding_cut if cutting else self.binding
        total = int(tally.counts.sum() - tally.counts[I_REST]) * self.dt
        return tuple(Binding(limit, time_s, share, lines) for limit, time_s, share, lines in tally.top(self.dt, total))

    def peak_ratios(self) -> dict[str, PeakRatio]:
        return {name: PeakRatio(speed=float(self.peak_v[j]), acceleration=float(self.peak_a[j]),
                                speed_line=int(self.peak_v_line[j]), acceleration_line=int(self.peak_a_line[j]))
                for j, name in enumerate(JOINT_NAMES)}

    # -- slowed stretches ---------------------------------------------------------------------

    def _slowed(self, s: Samples, sel: np.ndarray, idx: np.ndarray, shares: np.ndarray) -> None:
        """Group cutting samples below the feed (their indices ``sel``, increasing, and their
        shares (k, len(SHARES))) into stretches; each is named after the limit that binds most of
        its samples (:mod:`.binding`). Whole arrays: a block can hold thousands (the corners of a
        jerk-limited run); one stretch stays open across blocks."""
        if sel.size == 0:
            self._close()
            return
        new = np.flatnonzero(np.diff(sel) != 1) + 1  # (where a stretch begins, in sel)
        off = np.concatenate([[0], new])
        starts, ends = sel[off], sel[np.concatenate([new - 1, [sel.size - 1]])] + 1
        if self._open is not None and starts[0] != 0:
            self._close()
        m, lens = starts.size, ends - starts
        run = np.repeat(np.arange(m), lens)
        counts = np.bincount(run * len(NAMES) + idx[sel], minlength=m * len(NAMES)).reshape(m, len(NAMES))
        peaks = np.maximum.reduceat(shares, off, axis=0)
        lines = s.lines[sel]
        first, last = np.minimum.reduceat(lines, off), np.maximum.reduceat(lines, off)
        start_s, end_s = np.asarray(s.t, dtype=float)[starts], np.asarray(s.t, dtype=float)[ends - 1]
        if self._open is not None:  # the stretch open at the block's start goes on
            rec, self._open = self._open, None
            counts[0] += rec["counts"]
            peaks[0] = np.maximum(peaks[0], rec["peaks"])
            first[0], last[0] = min(first[0], rec["first_line"]), max(last[0], rec["last_line"])
            start_s[0] = rec["start_s"]
        n = m - 1 if ends[-1] == s.t.shape[0] else m  # (the last one may go on in the next block)
        self._close_many(first[:n], last[:n], start_s[:n], end_s[:n], counts[:n], peaks[:n])
        if n < m:
            self._open = dict(first_line=int(first[-1]), last_line=int(last[-1]), start_s=float(start_s[-1]),
                              end_s=float(end_s[-1]), counts=counts[-1].copy(), peaks=peaks[-1].copy())

    def _close(self) -> None:
        if self._open is not None:
            rec, self._open = self._open, None
            self._close_many(np.array([rec["first_line"]]), np.array([rec["last_line"]]), np.array([rec["start_s"]]),
                             np.array([rec["end_s"]]), rec["counts"][None, :], rec["peaks"][None, :])

    def _close_many(self, first, last, start_s, end_s, counts: np.ndarray, peaks: np.ndarray) -> None:
        """Record finished slowed stretches (k,): their lines, times [s], binding counts (k,
        len(NAMES)) and peak shares (k, len(SHARES)); the binding limit is the one counted most
        (at rest and on a ramp do not count)."""
        k = counts.shape[0]
        if k == 0:
            return
        bound = counts.copy()
        bound[:, I_REST] = 0
        bound[:, I_RAMP] = 0
        limit = np.where(bound.any(axis=1), bound.argmax(axis=1), I_RAMP)
        own = peaks[np.arange(k), np.minimum(limit, len(SHARES) - 1)]
        share = np.where(limit == I_CORNER, peaks[:, I_TIP_ACCEL],
                         np.where(limit < len(SHARES), own, peaks.max(axis=1)))
        self.slowed_count += k
        for r in range(min(k, MAX_VIOLATIONS - len(self.slowed))):
            self.slowed.append(SlowedStretch(int(first[r]), int(last[r]), float(start_s[r]), float(end_s[r]),
                                             NAMES[int(limit[r])], float(share[r])))

    def finish(self) -> None:
        self._close()

    def jerk_ratios(self) -> dict[str, JerkRatio]:
        return self.jerk.ratios()


def kernel_limits(hard: Limits, planned: Limits, dt: float) -> np.ndarray:
    """The limits and constants of ``_checks_kernel._block``, in its order (see there)."""
    return np.concatenate([hard.joint_speed, hard.joint_accel, hard.joint_min, hard.joint_max, hard.wrist_centre_min_m,
                           hard.wrist_centre_max_m, hard.alpha_range_rad, hard.beta_range_rad,
                           [hard.singularity_margin_min, planned.tip_accel, planned.ang_speed, planned.ang_accel,
                            planned.speed_scale, planned.tip_speed, 1 + LIMIT_SLACK, POSITION_SLACK, BIND_SHARE,
                            I_TIP_ACCEL, I_CORNER, I_RAMP, I_REST], planned.joint_speed, planned.joint_accel,
                           [np.array_equal(hard.joint_speed, planned.joint_speed)
                            and np.array_equal(hard.joint_accel, planned.joint_accel), dt,
                            FEED_ADHERENCE_SHARE]]).astype(float)


def table_rows(t, lines, X, V, A, q, qd, qdd, engine: str = "auto") -> np.ndarray:
    """A block's rows of the table (n, 32, docs/formats.md): time [s], line, the pose, its rates,
    the joints and theirs (n, 5 each); by the compiled kernel row by row (``engine``), or numpy's
    column copies: the same values."""
    n = np.shape(t)[0]
    out = np.empty((n, N_COLUMNS))
    if use_compiled(engine, rows_kernel, n):
        rows_kernel(_c(t), _c(lines, np.int64), *(_c(a) for a in (X, V, A, q, qd, qdd)), out)
        return out
    out[:, 0], out[:, 1] = t, lines
    for col, a in ((POSE, X), (POSE_DOT, V), (POSE_DDOT, A), (JOINTS, q), (JOINTS_DOT, qd), (JOINTS_DDOT, qdd)):
        out[:, col:col + 5] = a
    return out
