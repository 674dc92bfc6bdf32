"""Every controller sample of a planned stretch against every limit.

The time laws are planned on a grid; what the controller runs are its samples. So every sample
of every stretch is checked at the global time it will be written at; the planner repairs what
exceeds a limit (see :mod:`.planner`). The shares of the limits are named by
:class:`~orthoglide_cam.limits.Ratio`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import Kinematics
from ..limits import ACCEL_RATIOS, JERK_RATIOS, SPEED_RATIOS, Limits, Ratio
from .kept import _joined, _prefix, _write
from .laws import FilteredLaw, GridLaw, PlannedStretch, sample_index, sample_times
from .shares import (JOINT_SHARES, _ratio_rows, sample_block, sample_motion, sample_ratios,  # noqa: F401 (theirs)
                     sample_ratios_numpy)

__all__ = ["SampleCheck", "check_samples", "sample_ratios", "sample_ratios_numpy", "sample_motion", "sample_block",
           "checked_blocks", "CHECK_SLACK", "KEEP_SAMPLES", "JOINT_SHARES"]

#: A local repair of a sample whose sampling consistency is over its rule divides the limits
#: around it by that share to this power, not by the share itself: a blend crossed between two
#: samples leaves a residual that grows as the speed (the change of direction taken at once), but
#: that falls away once the blend takes a sample period or two, so the share overstates the
#: slowing needed (a repair by the share itself slows whole moves to a crawl around a 0.008 mm
#: blend). The rounds of repairs go on until it is clear; the last resorts (time scaling, a
#: segment's uniform tightening) take the share itself.
CONSISTENCY_REPAIR_EXPONENT = 1.0 / 3.0
#: Relative round-off allowed over a limit at a sample (the same as the output checks').
CHECK_SLACK = 1e-9
#: Samples per block when checking a stretch (bounded memory on long stretches).
CHECK_BLOCK = 65536
#: A stretch keeps its first checked samples, up to this many (whole blocks: about 70 MB at
#: most), for the output, so that they are not computed twice; the rest are computed again, in the
#: same blocks and by the same function (:func:`sample_block`), so bit for bit the same.
KEEP_SAMPLES = 4 * CHECK_BLOCK


@dataclass
class SampleCheck:
    """Worst share of each limit over a stretch's samples, and the samples over a limit."""

    peak: dict[Ratio, float]
    bad_t: np.ndarray  #: local times of samples over a limit
    bad_worst: np.ndarray  #: their worst share
    #: the first blocks of sampled motion (:func:`sample_block`), up to ``keep_max`` samples, when
    #: checked with the joints (None without: nothing to reuse); a block may be held as its
    #: consecutive pieces (a list) until :meth:`blocks` joins them
    samples: list | None = None
    #: what the check of the law repaired from this one can take over (:func:`check_samples`)
    record: "_Record | None" = None
    #: whether every sample was checked (False: the check stopped after samples over a limit,
    #: ``stop_after`` of :func:`check_samples`; its peaks are those of the samples checked)
    complete: bool = True
    #: the share a local repair divides each bad sample's limits by (:func:`_repair_share`;
    #: None: ``bad_worst``)
    bad_repair: np.ndarray | None = None

    def __post_init__(self):
        if self.bad_repair is None:
            self.bad_repair = self.bad_worst

    def blocks(self) -> list | None:
        """The kept blocks of sampled motion, each whole (its pieces joined, once)."""
        if self.samples is not None:
            self.samples = [_joined(b) if isinstance(b, list) else b for b in self.samples]
        return self.samples

    def gamma(self, joints_only: bool = False) -> float:
        """The paper's factor max(gamma_V, sqrt(gamma_A)) over these samples, and the cube root of
        the jerk shares where they are checked (time scaled by k divides jerks by k^3) and the
        sampling consistency's share (not with ``joints_only``). With
        ``joints_only``, of the joints' shares alone (the paper's own gamma: `paper-literal`)."""
        only = (lambda ks: [k for k in ks if k in JOINT_SHARES]) if joints_only else (lambda ks: ks)
        gv = max((self.peak.get(k, 0.0) for k in only(SPEED_RATIOS)), default=0.0)
        ga = max((self.peak.get(k, 0.0) for k in only(ACCEL_RATIOS)), default=0.0)
        gj = max((self.peak.get(k, 0.0) for k in only(JERK_RATIOS)), default=0.0)
        # (the consistency of a kink crossed between samples falls as 1/k: like a speed, at worst)
        gc = 0.0 if joints_only else self.peak.get(Ratio.CONSISTENCY, 0.0)
        return max(gv, math.sqrt(max(ga, 0.0)), max(gj, 0.0) ** (1.0 / 3.0), gc)


#: Samples per chunk of a check's record of its worst shares: the check of a repaired law starts
#: again at the chunk where its samples begin to differ from the law's before (see check_samples).
CHECK_CHUNK = 256
#: The pieces a check is made in (of STOP_PIECE samples, where it may stop, else to the end of
#: each block) start at a multiple of this many samples before where it starts (a multiple of
#: CHECK_CHUNK: the chunks were 1,024 samples; with chunks of 256 the repaired laws' checks
#: sample 0.1 M of 13.5 M samples fewer over the 14 programs of ``benchmarks/bench_jerk.py``, and
#: where a check stops, so which samples over a limit it finds and every law, stays the same).
PIECE_PHASE = 1024


@dataclass
class _Record:
    """A check's worst shares per chunk of :data:`CHECK_CHUNK` samples (c, k) for the ratios
    ``keys``, and what they were checked with."""

    law: object
    path: object
    t0: float
    rate_hz: float
    kin: Kinematics
    lim: Limits
    joints: bool
    keys: tuple
    chunks: np.ndarray
    times: np.ndarray | None = None  #: the local times of the samples (:func:`~.laws.sample_times`)


def _times(t0: float, duration: float, rate_hz: float, rec: "_Record | None") -> np.ndarray:
    """``sample_times(t0, duration, rate_hz)``, those of a check from the same start at the same
    rate (``rec``) taken over where it has them (each time is its own sample's: the same values)."""
    old = None if rec is None or rec.t0 != t0 or rec.rate_hz != rate_hz else rec.times
    if old is None:
        return sample_times(t0, duration, rate_hz)
    k0 = sample_index(t0, rate_hz)
    n = max(sample_index(t0 + duration, rate_hz), k0) - k0
    if n <= old.size:
        return old[:n]
    return np.concatenate([old, np.arange(k0 + old.size, k0 + n) / rate_hz - t0])


def _base(law):
    """The grid law under a law whose samples a repair can leave alone (None for the others)."""
    if isinstance(law, FilteredLaw):
        return law.base
    return law if isinstance(law, GridLaw) else None


def _same_start(old, new) -> float:
    """The local time before which two laws (the one before a repair and the one after it) take
    the same values to the bit, 0 if none: both grid laws (or both filtered, the same filter and
    history) on the same nodes at k = 1, whose speeds x agree up to node d - 1: at a time before
    node d - 1 the state comes from nodes that agree, and the filter averages times before it."""
    go, gn = _base(old), _base(new)
    if go is None or gn is None or type(old) is not type(new) or go.k != 1.0 or gn.k != 1.0:
        return 0.0
    if isinstance(new, FilteredLaw) and (new.tf != old.tf or new.tail != old.tail or len(new._chain) != len(old._chain) or any(
            a[0] is not b[0] or a[2] != b[2] for a, b in zip(new._chain, old._chain)) or new._rest_u != old._rest_u):
        return 0.0
    if go.u.size != gn.u.size or not np.array_equal(go.u, gn.u):
        return 0.0
    d = np.flatnonzero(go.x != gn.x)
    if d.size == 0:
        return math.inf
    return float(go.t[d[0] - 1]) if d[0] >= 2 else 0.0


#: Samples per piece of a check that may stop early (``stop_after``; a multiple of PIECE_PHASE).
STOP_PIECE = 8 * PIECE_PHASE


def check_samples(ps: PlannedStretch, t0: float, rate_hz: float, kin: Kinematics, lim: Limits,
                  joints: bool = True, keep_max: int = KEEP_SAMPLES, *, engine: str = "auto",
                  previous: SampleCheck | None = None, stop_after: float | None = None) -> SampleCheck:
    """Every controller sample of a stretch starting at global time t0 against every limit, in
    blocks of :data:`CHECK_BLOCK`; with ``joints``, the first blocks' samples, up to ``keep_max``,
    are kept for the output (see :func:`checked_blocks`).

    ``previous``: the check of the law this one repairs (the same stretch, start, rate, models and
    limits). A repair tightens the law where samples were over a limit; before the first node it
    changes, the new law's samples are the old one's to the bit (:func:`_same_start`), so their
    shares, and their kept motion, are taken from ``previous`` (whole chunks of
    :data:`CHECK_CHUNK`), and only the rest are computed: the same check as one made whole, the
    same blocks kept. ``previous`` is spent: a kept block of it that this check takes over is
    written over from where the laws differ (no copy of what stays, no memory for it).

    ``stop_after`` [s]: the check may stop once it has checked that long past its first new
    sample over a limit (in pieces of :data:`STOP_PIECE` samples): the law is to be repaired
    anyway, and the repair moves every later sample in time, so they would be checked again. Such
    a check is not ``complete``; one that finds no sample over a limit always is."""
    rec = None if previous is None else previous.record
    t_all = _times(t0, ps.duration, rate_hz, rec)
    n = t_all.size
    start = phase = 0
    if (rec is not None and rec.path is ps.stretch.path and rec.t0 == t0 and rec.rate_hz == rate_hz
            and rec.kin is kin and rec.lim is lim and rec.joints == joints):
        same = int(np.searchsorted(t_all, _same_start(rec.law, ps.law)))
        start = min(same // CHECK_CHUNK, rec.chunks.shape[0]) * CHECK_CHUNK
        phase = min(same // PIECE_PHASE * PIECE_PHASE, start)  # (where the pieces start: before it, the same check's)
    keys, chunks, bad_t, bad_w, bad_r = (rec.keys if start else ()), [], [], [], []
    old_blocks = list(previous.samples or []) if start and joints else []
    if start:
        chunks.append(rec.chunks[: start // CHECK_CHUNK])
        early = previous.bad_t < t_all[start] if start < n else np.ones(previous.bad_t.size, bool)
        bad_t.append(previous.bad_t[early])
        bad_w.append(previous.bad_worst[early])
        bad_r.append(previous.bad_repair[early])
    a0 = start // CHECK_BLOCK * CHECK_BLOCK
    keep: list | None = [] if joints else None
    if keep is not None:  # the previous check's whole blocks before the one the repair begins in
        keep.extend(old_blocks[: a0 // CHECK_BLOCK])
    room = keep_max - a0 if keep is not None and len(keep) * CHECK_BLOCK == a0 else -1
    piece = CHECK_BLOCK if stop_after is None else STOP_PIECE
    stop_at, end = math.inf, n  # (where the check stops: stop_after past its first new sample over a limit)
    for a in range(a0, n, CHECK_BLOCK):
        z = min(a + CHECK_BLOCK, n)
        b = max(start - a, 0)  # (the first block: its samples before `start` are the previous check's)
        old = old_blocks[a // CHECK_BLOCK] if b and a // CHECK_BLOCK < len(old_blocks) else None
        kept = z - a <= room and (b == 0 or old is not None)  # whole blocks, the first ones only
        room = room - (z - a) if kept else -1
        # the previous check's block, whole and as long: its samples from b on written over
        over = old if kept and b and isinstance(old, tuple) and old[0].size == z - a else None
        parts: list | None = None if over is not None else (_prefix(old, b) if kept and b else ([] if kept else None))
        for s0 in range(a + max(phase - a, 0), z, piece):  # (the pieces from the phase before start)
            if t_all[s0] > stop_at:
                end = s0
                break
            s, e = max(s0, a + b), min(s0 + piece, z)
            part: list | None = [] if kept else None
            keys, rows = _ratio_rows(ps, t_all[s:e], kin, lim, joints, part, engine, rate_hz,
                                     None if s == 0 else float(t_all[s - 1]))
            if over is not None:
                _write(over, part[0], s - a)
            elif kept:
                parts.append(part[0])
            chunks.append(np.maximum.reduceat(rows, np.arange(0, e - s, CHECK_CHUNK), axis=1).T)
            worst = rows.max(axis=0)
            bad = worst > 1.0 + CHECK_SLACK
            if bad.any():
                bad_t.append(t_all[s:e][bad])
                bad_w.append(worst[bad])
                bad_r.append(_repair_share(keys, rows[:, bad]))
                if stop_after is not None and stop_at == math.inf:
                    stop_at = float(bad_t[-1][0]) + stop_after
        if over is not None:
            keep.append(over)
        elif kept:
            keep.append(parts[0] if len(parts) == 1 and parts[0][0].size == z - a else parts)
        if end < n:
            break
    cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0))
    per_chunk = np.concatenate(chunks) if chunks else np.zeros((0, len(keys)))
    # (a chunk's NaN share, 0/0 at a standstill, is no peak: fmax passes over it)
    peak = dict(zip(keys, np.fmax.reduce(per_chunk, axis=0, initial=0.0).tolist())) if per_chunk.size else {}
    record = _Record(ps.law, ps.stretch.path, t0, rate_hz, kin, lim, joints, tuple(keys), per_chunk, t_all)
    return SampleCheck(peak, cat(bad_t), cat(bad_w), keep, record, end == n, cat(bad_r))


def _repair_share(keys: tuple, rows: np.ndarray) -> np.ndarray:
    """The share a local repair divides each bad sample's limits by (``rows`` (k, m): the shares
    of those samples): the worst, with the sampling consistency's taken to
    :data:`CONSISTENCY_REPAIR_EXPONENT` first."""
    if Ratio.CONSISTENCY in keys:
        c = rows[keys.index(Ratio.CONSISTENCY)]
        np.power(c, CONSISTENCY_REPAIR_EXPONENT, out=c, where=c > 1.0)
    return rows.max(axis=0)


def checked_blocks(ps: PlannedStretch, t0: float, rate_hz: float, kin: Kinematics, engine: str = "auto"):
    """The sampled motion (:func:`sample_block`) of a stretch whose final law was checked with
    the joints from global time t0 (``ps.samples`` set by the check), block by block: the blocks
    the check kept, each released once handed out, then the rest computed again in the blocks of
    :func:`check_samples` (so the same values, bit for bit, whatever was kept)."""
    kept, ps.samples = ps.samples, None
    n = 0
    while kept:
        block = kept.pop(0)
        if isinstance(block, list):  # (pieces: SampleCheck.blocks joins them first)
            block = _joined(block)
        n += block[0].size
        yield block
    t_all = sample_times(t0, ps.duration, rate_hz)
    for a in range(n, t_all.size, CHECK_BLOCK):
        yield sample_block(ps, t_all[a : a + CHECK_BLOCK], kin, engine=engine)
