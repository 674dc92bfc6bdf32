"""Kept sampled motion (``checks.sample_block``'s tuples: times, poses and their rates, lines,
primitives, joint motion): a block's first samples as pieces, pieces joined into a block, a piece
written into a block. The planner's checks keep their samples this way (``checks.check_samples``).
"""

from __future__ import annotations

import numpy as np

from ..kinematics import JointMotion


def _prefix(block, n: int) -> list:
    """The first n samples of a kept block of sampled motion (``checks.sample_block``; or of its
    pieces, a list) as pieces: views of it, or, where they would hold on to much more than they
    show, copies."""
    out, left = [], n
    for b in (block if isinstance(block, list) else [block]):
        if left <= 0:
            break
        m = b[0].size
        out.append(b if m <= left else (*(x[:left] for x in b[:-1]), _joint_slice(b[-1], slice(0, left))))
        left -= m
    held = sum(_held(p) for p in out)
    return [_joined(out)] if held > 2 * n and len(out) > 0 else out


def _write(block: tuple, piece: tuple, r: int) -> None:
    """A piece of sampled motion written into a whole block from its row r (the times, the same
    samples', are the block's already)."""
    m = piece[0].size
    for dst, src in zip(block[1:-1], piece[1:-1]):
        dst[r:r + m] = src
    for f in ("q", "qdot", "qddot", "wrist_centre"):
        getattr(block[-1], f)[r:r + m] = getattr(piece[-1], f)


def _held(piece: tuple) -> int:
    """Samples of the arrays a piece of sampled motion holds on to (its views' bases)."""
    X = piece[1]  # (the times are views of the stretch's sample times)
    return (X.base if X.base is not None else X).size // 5


def _joint_slice(jm: JointMotion, sl: slice) -> JointMotion:
    return JointMotion(jm.q[sl], jm.qdot[sl], jm.qddot[sl], jm.wrist_centre[sl])


def _joined(pieces: list) -> tuple:
    """Consecutive pieces of sampled motion (``checks.sample_block``) as one block (a copy: its
    arrays hold nothing else)."""
    arrays = tuple(np.concatenate([p[i] for p in pieces]) for i in range(len(pieces[0]) - 1))
    js = [p[-1] for p in pieces]
    return (*arrays, JointMotion(*(np.concatenate([getattr(j, f) for j in js])
                                   for f in ("q", "qdot", "qddot", "wrist_centre"))))
