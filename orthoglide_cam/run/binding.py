"""What binds the motion, sample by sample: which limit holds it back, and for how long.

At every sample each limit has a share (|value| / limit, :func:`share_matrix`). A moving sample
is *bound* by the limit of the largest share when that share is at least :data:`BIND_SHARE`: the
programmed feed (running at it), the Cartesian speed, the tip's acceleration (in a corner blend:
the corner), an angular limit, or one joint's speed or acceleration. A moving sample that no
limit binds is on a *ramp*: speeding up or slowing down for what comes next, at a rate some
limit sets at another sample. :class:`BindingTally` counts, per limit, the time it binds and the
G-code lines where it binds most, in bounded memory.
"""

from __future__ import annotations

import numpy as np

from ..limits import JOINT_RATIOS, Limits, Ratio

__all__ = ["BIND_SHARE", "RAMP", "CORNER", "NAMES", "SHARES", "share_matrix", "binding_index", "BindingTally",
           "I_TIP_ACCEL", "I_FEED", "I_CORNER", "I_RAMP", "I_REST"]

#: A sample is bound by a limit at or above this share of it.
BIND_SHARE = 0.98
#: Moving samples that no limit binds: speeding up or slowing down for what comes next, at a rate
#: that a limit sets at another sample.
RAMP = "speed ramp"
#: The tip's acceleration binding inside a corner blend.
CORNER = f"corner ({Ratio.TIP_ACCEL.value} in a blend)"
#: The limits whose shares are compared, in the columns of :func:`share_matrix`.
SHARES = (*JOINT_RATIOS, Ratio.TIP_ACCEL.value, Ratio.ANGULAR_SPEED.value, Ratio.ANGULAR_ACCEL.value,
          Ratio.FEED.value, Ratio.TIP_SPEED.value)
#: Every name a sample's binding can take: the shares, then the corner, the ramp, and at rest.
NAMES = (*SHARES, CORNER, RAMP, "at rest")
#: Where the tip's acceleration and the feed are among the shares, and the corner, the ramp and
#: the rest among the names.
I_TIP_ACCEL, I_FEED = SHARES.index(Ratio.TIP_ACCEL.value), SHARES.index(Ratio.FEED.value)
I_CORNER, I_RAMP, I_REST = len(SHARES), len(SHARES) + 1, len(SHARES) + 2
#: Lines kept per limit before the tally drops all but the busiest.
MAX_LINES_KEPT = 4096


def share_matrix(V, A, qdot, qddot, feed_m_s, lim: Limits) -> np.ndarray:
    """Each limit's share at n samples: (n, len(SHARES)) in the order of :data:`SHARES`.

    ``feed_m_s`` (n,) is the programmed feed (inf: none, as on rapids); the feed's share is the
    tip speed over the feed times the speed scale, the Cartesian speed's over its limit.
    """
    n = V.shape[0]
    out = np.empty((n, len(SHARES)))
    nj = qdot.shape[1]
    out[:, :nj] = np.abs(qdot) / lim.joint_speed
    out[:, nj:2 * nj] = np.abs(qddot) / lim.joint_accel
    k = 2 * nj
    out[:, k] = np.sqrt(np.einsum("ij,ij->i", A[:, :3], A[:, :3])) / lim.tip_accel
    out[:, k + 1] = np.abs(V[:, 3:]).max(axis=1) / lim.ang_speed
    out[:, k + 2] = np.abs(A[:, 3:]).max(axis=1) / lim.ang_accel
    speed = np.sqrt(np.einsum("ij,ij->i", V[:, :3], V[:, :3]))
    target = feed_m_s * lim.speed_scale
    with np.errstate(divide="ignore", invalid="ignore"):
        out[:, I_FEED] = np.where(np.isfinite(target) & (target > 0), speed / target, 0.0)
    out[:, I_FEED + 1] = speed / lim.tip_speed
    return out


def binding_index(R: np.ndarray, moving: np.ndarray, in_blend: np.ndarray) -> np.ndarray:
    """Per sample, the index into :data:`NAMES` of what binds it (R from :func:`share_matrix`)."""
    best = R.argmax(axis=1) if R.shape[0] else np.zeros(0, np.int64)
    bound = R[np.arange(R.shape[0]), best] >= BIND_SHARE
    idx = np.where(bound, best, I_RAMP)
    idx[bound & (best == I_TIP_ACCEL) & in_blend] = I_CORNER
    idx[~moving] = I_REST
    return idx


class BindingTally:
    """Samples per binding (:data:`NAMES`) and, per binding, the lines where it binds most."""

    def __init__(self):
        self.counts = np.zeros(len(NAMES), np.int64)
        self.lines: list[dict[int, int]] = [{} for _ in NAMES]

    def add(self, idx: np.ndarray, lines: np.ndarray) -> None:
        """Tally a block of samples: what binds each (idx (n,), into :data:`NAMES`) and its line."""
        self.counts += np.bincount(idx, minlength=len(NAMES))
        if idx.size == 0:
            return
        order = np.argsort(np.asarray(idx, np.int8), kind="stable")  # (a radix sort: a few kinds)
        kinds, by_kind = idx[order], lines[order]
        cut = np.flatnonzero(kinds[1:] != kinds[:-1]) + 1
        for a, b in zip(np.r_[0, cut].tolist(), np.r_[cut, idx.size].tolist()):
            k, seg = int(kinds[a]), by_kind[a:b]
            if np.all(seg[1:] >= seg[:-1]):  # the usual order of a block's lines: runs, no sort
                new = np.flatnonzero(seg[1:] != seg[:-1]) + 1
                ln, c = seg[np.r_[0, new]], np.diff(np.r_[0, new, seg.size])
            else:
                ln, c = np.unique(seg, return_counts=True)
            self._merge(k, ln, c)

    def add_runs(self, kinds: np.ndarray, lines: np.ndarray, counts: np.ndarray, kind_counts: np.ndarray) -> None:
        """Tally a block of samples given as runs (``_checks_kernel._block``'s): records (m,) of a
        kind, a line and a count, each kind's lines in an order that never decreases (the kinds
        in any order), and the samples per kind (len(NAMES),): what :meth:`add` of the samples
        tallies."""
        self.counts += kind_counts
        if kinds.size == 0:
            return
        order = np.argsort(np.asarray(kinds, np.int8), kind="stable")
        kinds, lines, counts = kinds[order], lines[order], counts[order]
        new = np.flatnonzero((kinds[1:] != kinds[:-1]) | (lines[1:] != lines[:-1])) + 1  # (kind, line) pairs
        starts = np.r_[0, new]
        kinds, lines, counts = kinds[starts], lines[starts], np.add.reduceat(counts, starts)
        cut = np.flatnonzero(kinds[1:] != kinds[:-1]) + 1
        for a, b in zip(np.r_[0, cut].tolist(), np.r_[cut, kinds.size].tolist()):
            self._merge(int(kinds[a]), lines[a:b], counts[a:b])

    def _merge(self, k: int, ln: np.ndarray, c: np.ndarray) -> None:
        """Add the counts c of lines ln (increasing) to kind k's, then keep only the busiest if
        too many (ties in their first-seen order)."""
        d = self.lines[k]
        new = dict(zip(ln.tolist(), c.tolist()))
        for a in new.keys() & d.keys():  # (lines seen before keep their place: dict.update's)
            new[a] += d[a]
        d.update(new)
        if len(d) > MAX_LINES_KEPT:  # the busiest, by a stable sort of the counts (ties in order)
            keys, counts = np.fromiter(d.keys(), np.int64, len(d)), np.fromiter(d.values(), np.int64, len(d))
            top = np.argsort(-counts, kind="stable")[:MAX_LINES_KEPT // 4]
            self.lines[k] = dict(zip(keys[top].tolist(), counts[top].tolist()))

    def top(self, dt: float, total_s: float, most: int = 6, lines: int = 3) -> list[tuple[str, float, float, tuple]]:
        """The bindings of moving samples, longest first: (name, time [s], share of total_s,
        busiest lines)."""
        order = [k for k in np.argsort(-self.counts, kind="stable") if self.counts[k] and k != I_REST][:most]
        return [(NAMES[k], float(self.counts[k] * dt), float(self.counts[k] * dt / total_s) if total_s > 0 else 0.0,
                 tuple(ln for ln, _ in sorted(self.lines[k].items(), key=lambda kv: (-kv[1], kv[0]))[:lines]))
                for k in order]
