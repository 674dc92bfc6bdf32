"""Completing rows into Program columns: start poses, the feed column (tip speed, or angular speed
for rotary-only moves), arc centres from I/J/K or R, and the arc checks (radius agreement,
centre on the start, R-form full circles, R too small).

Units: metres, radians, in the machine frame (machine = program + origin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .program import ARC_CHORD_MIN_M, CENTRE_WORDS, PLANE_AXES, MoveKind, rotary_only

#: Arc radius check (same shape as LinuxCNC's, 10x tighter at the top): an arc is refused when its
#: start and end radii differ by more than ARC_TOL_MIN_M *and* (by more than ARC_TOL_REL of the
#: start radius *or* by more than ARC_TOL_MAX_M). Rounded CAM output (3 decimals in mm, 4 in
#: inch) stays below ARC_TOL_MIN_M; a wrong centre does not.
ARC_TOL_MIN_M = 0.005e-3
ARC_TOL_REL = 1e-3
ARC_TOL_MAX_M = 0.05e-3
#: Arcs whose start radius is below this are refused (centre on the start point).
ARC_RADIUS_MIN_M = 1e-9


@dataclass
class ArcFailure:
    """The first arc that fails a check: its row index, the word to point at, the message."""

    row: int
    letter: str
    message: str
    line: int = 0  #: its source line


def finish_rows(raw: dict, prev_end: np.ndarray, origin: np.ndarray) -> tuple[dict, ArcFailure | None]:
    """Complete raw rows into the Program columns.

    raw: dict of arrays from :class:`~.state.RowSink` (N rows); prev_end: (5,) pose before the first row;
    origin: (3,) [m]. Returns (columns, failure): columns has ``kind line end feed_m_s exact_stop
    tolerance_m centre plane turns dwell_s tool_length_m`` for the rows before the first failing
    arc (all rows if none fails).
    """
    kind, end = raw["kind"], raw["end"]
    n = len(kind)
    start = np.empty_like(end)
    if n:
        start[0] = prev_end
        start[1:] = end[:-1]
    feed = raw["f_lin"].copy()
    rot = rotary_only(kind, start, end)
    feed[rot] = raw["f_ang"][rot]
    centre = np.full((n, 3), np.nan)
    failure = None
    arcs = np.flatnonzero((kind == MoveKind.ARC_CW) | (kind == MoveKind.ARC_CCW))
    if arcs.size:
        centre[arcs], failure = _arc_centres(raw, arcs, start, end, origin)
    out = {"kind": kind, "line": raw["line"], "end": end, "feed_m_s": feed,
           "exact_stop": raw["exact"], "tolerance_m": raw["tol"], "centre": centre,
           "plane": raw["plane"], "turns": raw["turns"],
           "dwell_s": raw["dwell"], "tool_length_m": raw["tool"]}
    if failure is not None:
        failure.line = int(raw["line"][failure.row])
        out = {k: v[:failure.row] for k, v in out.items()}
    return out, failure


def _arc_centres(raw, arcs, start, end, origin):
    """Centres (len(arcs), 3) [m] of the arc rows, and the first failing arc (or None)."""
    centres = start[arcs, :3].copy()
    plane = raw["plane"][arcs]
    ccw = raw["kind"][arcs] == MoveKind.ARC_CCW
    r_word = raw["r"][arcs]
    ijk = raw["ijk"][arcs]
    arc_abs = raw["arc_abs"][arcs]
    # per arc: the failed check (-1: none) and the offending length [m], for the message
    failed = np.full(len(arcs), -1)
    amount = np.zeros(len(arcs))
    for pl, (p, q, _) in PLANE_AXES.items():
        sel = np.flatnonzero(plane == pl)
        if not sel.size:
            continue
        S = start[arcs[sel]][:, [p, q]]
        E = end[arcs[sel]][:, [p, q]]
        rform = ~np.isnan(r_word[sel])
        ij = ~rform
        C = np.empty_like(S)
        # I/J/K form: offsets from the start (G91.1), or absolute program coordinates (G90.1)
        off = np.nan_to_num(ijk[sel][:, [p, q]][ij])
        C[ij] = np.where(arc_abs[sel][ij, None], off + origin[[p, q]], S[ij] + off)
        # R form: the centre is on the chord's perpendicular bisector, on the side that makes
        # the arc short (R > 0) or long (R < 0) in the programmed direction
        chord = E[rform] - S[rform]
        d = np.hypot(chord[:, 0], chord[:, 1])
        R = r_word[sel][rform]
        half = 0.5 * d
        h = np.sqrt(np.maximum(R * R - half * half, 0.0))
        left = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / np.where(d > 0, d, 1.0)[:, None]
        side = np.where(ccw[sel][rform] == (R > 0), 1.0, -1.0)
        C[rform] = 0.5 * (S[rform] + E[rform]) + (side * h)[:, None] * left
        centres[sel, p], centres[sel, q] = C[:, 0], C[:, 1]

        r0 = np.hypot(*(S[ij] - C[ij]).T)
        diff = np.abs(np.hypot(*(E[ij] - C[ij]).T) - r0)
        code_ij = np.where(r0 < ARC_RADIUS_MIN_M, 1, np.where(_beyond(diff, r0), 0, -1))
        short = half - np.abs(R)  # > 0: R cannot reach the end point
        code_r = np.where(d < ARC_CHORD_MIN_M, 2, np.where(_beyond(short, np.abs(R)), 3, -1))
        failed[sel[ij]], amount[sel[ij]] = code_ij, diff
        failed[sel[rform]], amount[sel[rform]] = code_r, short
    bad = failed >= 0
    if not bad.any():
        return centres, None
    j = int(np.argmax(bad))
    letters = CENTRE_WORDS[int(plane[j])]
    mm = amount[j] * 1e3
    letter, msg = {
        0: (letters, f"arc start and end radii differ by {mm:.4g} mm (allowed: "
                     f"{ARC_TOL_MIN_M * 1e3:g} mm, or {ARC_TOL_REL:.1%} of the radius up to "
                     f"{ARC_TOL_MAX_M * 1e3:g} mm): check the centre"),
        1: (letters, "arc centre is on the start point (radius zero)"),
        2: ("R", "full circle with R: a radius cannot define a full circle, use I/J/K"),
        3: ("R", f"arc radius R is {mm:.4g} mm too small to reach the end point"),
    }[int(failed[j])]
    return centres, ArcFailure(int(arcs[j]), letter, msg)


def _beyond(diff: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """The arc tolerance test: diff [m] beyond ARC_TOL_MIN_M and (ARC_TOL_REL * radius or
    ARC_TOL_MAX_M)."""
    return (diff > ARC_TOL_MIN_M) & ((diff > ARC_TOL_REL * radius) | (diff > ARC_TOL_MAX_M))
